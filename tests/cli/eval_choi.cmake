# SPDX-License-Identifier: MIT
# `kinetrack synth --format choi` and `kinetrack eval` on Choi's layout (as
# M3T's Choi evaluator reads it after its converter): auto-detected, no
# restarts, RMS errors per axis printed and in results.json; a broken point
# cloud of the dataset as downloaded is one clear error.
# Arguments: -DKINETRACK=<binary> -DOBJECTS=<objects folder> -DOUT=<work folder>
file(REMOVE_RECURSE "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/run_kinetrack.cmake")
run(synth "${OUT}/choi" --objects kitchen_scale --objects-dir "${OBJECTS}"
    --variants a_regular --frames 6 --supersampling 1 --format choi)
if(NOT result EQUAL 0 OR NOT output MATCHES "Choi layout")
  message(FATAL_ERROR "synth --format choi failed: ${output}")
endif()
foreach(file models/kitchen_scale.obj
        seq_synth_kitchen_scale_a_regular/color0005.png
        seq_synth_kitchen_scale_a_regular/depth0005.png
        ground_truth/kitchen_scale_a_regular.motion kinetrack_choi.yaml)
  if(NOT EXISTS "${OUT}/choi/${file}")
    message(FATAL_ERROR "synth --format choi wrote no ${file}")
  endif()
endforeach()
run(eval "${OUT}/choi" --modalities region_depth --n-divides 1
    --out "${OUT}/results")
if(NOT result EQUAL 0 OR NOT output MATCHES "choi dataset \\(no restarts"
   OR NOT output MATCHES "RMS errors per axis")
  message(FATAL_ERROR "eval on the Choi layout: ${output}")
endif()
file(READ "${OUT}/results/results.json" json)
if(NOT json MATCHES "\"rms_axis_errors\"" OR NOT json MATCHES "\"alpha_deg\"")
  message(FATAL_ERROR "results.json lacks the RMS errors per axis: ${json}")
endif()
# Merged from its part file (as shards are), the errors per axis are
# printed as the run itself prints them.
run(eval --merge "${OUT}/results")
if(NOT result EQUAL 0 OR NOT output MATCHES "RMS errors per axis")
  message(FATAL_ERROR "eval --merge of a Choi run: ${output}")
endif()
# The downloaded dataset holds point clouds; a broken one is one clear
# error naming it, before any tracking.
file(REMOVE_RECURSE "${OUT}/choi/seq_synth_kitchen_scale_a_regular")
foreach(i 0000 0001 0002 0003 0004 0005)
  file(WRITE "${OUT}/choi/seq_synth_kitchen_scale_a_regular/cloud${i}.pcd" "# .PCD v0.7\n")
endforeach()
run(eval "${OUT}/choi" --n-divides 1)
if(result EQUAL 0 OR NOT output MATCHES "cloud0000.pcd" OR NOT output MATCHES "not a PCD file")
  message(FATAL_ERROR "a broken point cloud was not one clear error: ${output}")
endif()
