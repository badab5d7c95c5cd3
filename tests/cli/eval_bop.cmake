# SPDX-License-Identifier: MIT
# `kinetrack synth --format bop` and `kinetrack eval` on the BOP layout:
# auto-detected, YCB-Video's tracking protocol (no restarts), ADD / ADD-S
# areas printed, BOP's results CSV written (the start and every tracked
# image of every sequence), and --write-configs gives loader cameras over
# BOP's image ids that `kinetrack track` runs.
# Arguments: -DKINETRACK=<binary> -DOBJECTS=<objects folder> -DOUT=<work folder>
file(REMOVE_RECURSE "${OUT}")
include("${CMAKE_CURRENT_LIST_DIR}/run_kinetrack.cmake")
run(synth "${OUT}/bop" --objects kitchen_scale --objects-dir "${OBJECTS}"
    --variants a_regular,d_occlusion --frames 6 --supersampling 1
    --format bop)
if(NOT result EQUAL 0 OR NOT output MATCHES "000002: kitchen_scale d_occlusion")
  message(FATAL_ERROR "synth --format bop failed: ${output}")
endif()
foreach(file models/models_info.json models/obj_000001.ply
        models/obj_000002.ply test/000002/scene_gt.json
        test/000002/scene_camera.json test/000002/rgb/000006.png
        test/000002/depth/000006.png)
  if(NOT EXISTS "${OUT}/bop/${file}")
    message(FATAL_ERROR "synth --format bop wrote no ${file}")
  endif()
endforeach()
run(eval "${OUT}/bop" --modalities region_depth --n-divides 1
    --out "${OUT}/results")
if(NOT result EQUAL 0 OR NOT output MATCHES "bop dataset \\(no restarts"
   OR NOT output MATCHES "area under the accuracy curve up to 10 cm"
   OR NOT output MATCHES "obj_000002")
  message(FATAL_ERROR "eval on the BOP layout: ${output}")
endif()
# obj_000001 in scenes 1 and 2, the occluder obj_000002 in scene 2: three
# sequences of 6 images each, and the header.
file(STRINGS "${OUT}/results/bop_results.csv" rows)
list(LENGTH rows n_rows)
list(GET rows 0 header)
list(GET rows 1 first)
if(NOT n_rows EQUAL 19 OR NOT header STREQUAL "scene_id,im_id,obj_id,score,R,t,time"
   OR NOT first MATCHES "^1,1,1,")
  message(FATAL_ERROR "bop_results.csv (${n_rows} lines): ${rows}")
endif()
run(eval "${OUT}/bop" --modalities region --n-divides 1 --objects obj_000001
    --variants 000002 --write-configs "${OUT}/configs")
if(NOT result EQUAL 0 OR NOT output MATCHES "wrote 1 configurations")
  message(FATAL_ERROR "eval --write-configs on BOP: ${output}")
endif()
run(track "${OUT}/configs/obj_000001/000002/config.yaml" --headless
    --poses "${OUT}/poses.jsonl")
if(NOT result EQUAL 0 OR NOT output MATCHES "tracked 6 frames")
  message(FATAL_ERROR "track on the written BOP configuration: ${output}")
endif()
# Start poses from a BOP results CSV (here the one just written: its first
# row of each sequence is the start), and a broken one is one clear error
# before any tracking.
run(eval "${OUT}/bop" --modalities region --n-divides 1 --objects obj_000001
    --variants 000001 --init-poses "${OUT}/results/bop_results.csv")
if(NOT result EQUAL 0 OR NOT output MATCHES "starts from .*bop_results.csv"
   OR NOT output MATCHES "obj_000001 +000001 +100.0% success")
  message(FATAL_ERROR "eval --init-poses: ${output}")
endif()
file(WRITE "${OUT}/broken.csv" "scene_id,im_id,obj_id,score,R,t,time\n1,1,1,0.5,1 0 0,0 0 500,0.1\n")
run(eval "${OUT}/bop" --modalities region --n-divides 1 --objects obj_000001
    --variants 000001 --init-poses "${OUT}/broken.csv")
if(result EQUAL 0 OR NOT output MATCHES "broken.csv: line 2: R: expected 9 numbers, found 3"
   OR output MATCHES "success")
  message(FATAL_ERROR "a broken --init-poses file was not one clear error: ${output}")
endif()
# M3T's YCB-Video evaluator settings run on the layout, all three modalities.
run(eval "${OUT}/bop" --preset m3t-ycb --modalities region_depth_texture
    --n-divides 1 --objects obj_000001 --variants 000001)
if(NOT result EQUAL 0 OR NOT output MATCHES
   "preset m3t-ycb, region_depth_texture, 4 x 2 iterations, motion prediction 0, region checking off, measured occlusions on"
   OR NOT output MATCHES "area under the accuracy curve")
  message(FATAL_ERROR "eval --preset m3t-ycb on BOP: ${output}")
endif()
run(eval "${OUT}/bop" --split val)
if(result EQUAL 0 OR NOT output MATCHES "no BOP split 'val'")
  message(FATAL_ERROR "a missing split was not one clear error: ${output}")
endif()
