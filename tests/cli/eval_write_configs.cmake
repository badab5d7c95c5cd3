# SPDX-License-Identifier: MIT
# `kinetrack eval --write-configs`: each sequence's configuration is the
# tracker the evaluation builds, and `kinetrack track` runs it as it stands
# (cameras over the sequence's frames, a start at the first true pose);
# a folder that already holds something is refused, not overwritten.
# Arguments: -DKINETRACK=<binary> -DOBJECTS=<objects folder> -DOUT=<work folder>
file(REMOVE_RECURSE "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/run_kinetrack.cmake")
run(synth "${OUT}/dataset" --objects kitchen_scale --objects-dir "${OBJECTS}"
    --variants a_regular,d_occlusion --frames 6 --supersampling 1)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "synth failed: ${output}")
endif()
run(eval "${OUT}/dataset" --modalities region_depth --model-occlusions
    --n-divides 1 --write-configs "${OUT}/configs" --variants b_dynamiclight)
if(result EQUAL 0 OR NOT output MATCHES "kitchen_scale/b_dynamiclight has no frames to track \\(variant")
  message(FATAL_ERROR "a missing variant was not one clear error: ${output}")
endif()
run(eval "${OUT}/dataset" --modalities region_depth --model-occlusions
    --n-divides 1 --write-configs "${OUT}/configs"
    --variants a_regular,d_occlusion)
if(NOT result EQUAL 0 OR NOT output MATCHES "wrote 2 configurations")
  message(FATAL_ERROR "eval --write-configs failed: ${output}")
endif()
# d_occlusion with the occluder modelled: two bodies, two optimizers.
set(config "${OUT}/configs/kitchen_scale/d_occlusion/config.yaml")
run(track "${config}" --headless --poses "${OUT}/poses.jsonl")
file(STRINGS "${OUT}/poses.jsonl" poses)
list(LENGTH poses n_poses)
if(NOT result EQUAL 0 OR NOT output MATCHES "tracked 6 frames"
   OR NOT n_poses EQUAL 6)
  message(FATAL_ERROR "track on the written configuration: ${output}")
endif()
list(GET poses 5 last)
if(NOT last MATCHES "kitchen_scale" OR NOT last MATCHES "occluder")
  message(FATAL_ERROR "the poses lack a body: ${last}")
endif()
file(READ "${config}" before)
run(eval "${OUT}/dataset" --write-configs "${OUT}/configs")
file(READ "${config}" after)
if(result EQUAL 0 OR NOT output MATCHES "new or empty folder"
   OR NOT before STREQUAL after)
  message(FATAL_ERROR "--write-configs into a full folder: ${output}")
endif()
