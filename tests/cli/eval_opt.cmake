# SPDX-License-Identifier: MIT
# `kinetrack synth --format opt` and `kinetrack eval` on OPT's layout (as
# M3T's OPT evaluator reads it): auto-detected, no restarts, OPT's AUC of
# ADD relative to the diameter printed and in results.json.
# Arguments: -DKINETRACK=<binary> -DOBJECTS=<objects folder> -DOUT=<work folder>
file(REMOVE_RECURSE "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/run_kinetrack.cmake")
run(synth "${OUT}/opt" --objects kitchen_scale --objects-dir "${OBJECTS}"
    --variants a_regular --frames 6 --supersampling 1 --format opt)
if(NOT result EQUAL 0 OR NOT output MATCHES "OPT layout")
  message(FATAL_ERROR "synth --format opt failed: ${output}")
endif()
foreach(file Model3D/kitchen_scale/kitchen_scale.obj
        3D/ki_a_regular_b/color/0006.png 3D/ki_a_regular_b/depth/0006.png
        3D/poses/ki_a_regular_b.txt kinetrack_opt.yaml)
  if(NOT EXISTS "${OUT}/opt/${file}")
    message(FATAL_ERROR "synth --format opt wrote no ${file}")
  endif()
endforeach()
run(eval "${OUT}/opt" --modalities region_depth --n-divides 1
    --out "${OUT}/results")
if(NOT result EQUAL 0 OR NOT output MATCHES "opt dataset \\(no restarts"
   OR NOT output MATCHES "OPT's AUC, 0-20")
  message(FATAL_ERROR "eval on the OPT layout: ${output}")
endif()
file(READ "${OUT}/results/results.json" json)
if(NOT json MATCHES "\"auc_0.2d\"" OR NOT json MATCHES "\"opt_auc\"")
  message(FATAL_ERROR "results.json lacks OPT's AUC: ${json}")
endif()
# Merged from its part file (as shards are), OPT's AUC relative to the
# diameter is printed as the run itself prints it.
run(eval --merge "${OUT}/results")
if(NOT result EQUAL 0 OR NOT output MATCHES "OPT's AUC, 0-20")
  message(FATAL_ERROR "eval --merge of an OPT run: ${output}")
endif()
# M3T's OPT evaluator settings run on the layout.
run(eval "${OUT}/opt" --preset m3t-opt --modalities region_depth --n-divides 1)
if(NOT result EQUAL 0 OR NOT output MATCHES
   "preset m3t-opt, region_depth, 4 x 2 iterations, motion prediction 0, region checking off, measured occlusions off"
   OR NOT output MATCHES "OPT's AUC, 0-20")
  message(FATAL_ERROR "eval --preset m3t-opt on OPT: ${output}")
endif()
run(eval "${OUT}/opt" --init-poses "${OUT}/missing.csv")
if(result EQUAL 0 OR NOT output MATCHES "start poses from a file need the BOP layout, this is opt")
  message(FATAL_ERROR "--init-poses on OPT was not one clear error: ${output}")
endif()
run(eval "${OUT}/opt" --variants tr_1_b)
if(result EQUAL 0 OR NOT output MATCHES "none of the objects")
  message(FATAL_ERROR "a missing sequence was not one clear error: ${output}")
endif()
