# SPDX-License-Identifier: MIT
# `kinetrack record` writes a configuration's camera frames with loader
# metafiles; `kinetrack track --replay` on them gives the poses the
# configuration's own cameras give; a second record into the same folder is
# refused (nothing is overwritten).
# Arguments: -DKINETRACK=<binary> -DCONFIG=<tracker.yaml> -DOUT=<folder>
file(REMOVE_RECURSE "${OUT}")
execute_process(
  COMMAND "${KINETRACK}" record "${CONFIG}" --out "${OUT}/recording" --frames 6
  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE errors)
if(NOT result EQUAL 0 OR NOT output MATCHES "recorded 6 frames")
  message(FATAL_ERROR "record failed: ${output}${errors}")
endif()
file(GLOB images "${OUT}/recording/*.png")
list(LENGTH images n_images)
if(NOT n_images EQUAL 6 OR NOT EXISTS "${OUT}/recording/color_camera.yaml")
  message(FATAL_ERROR "expected 6 images and color_camera.yaml: ${output}")
endif()
execute_process(
  COMMAND "${KINETRACK}" record "${CONFIG}" --out "${OUT}/recording" --frames 2
  RESULT_VARIABLE result ERROR_VARIABLE errors)
if(result EQUAL 0 OR NOT errors MATCHES "not an empty directory")
  message(FATAL_ERROR "a second record into the folder was not refused: ${errors}")
endif()
foreach(run live replay)
  set(extra "")
  if(run STREQUAL "replay")
    set(extra --replay "${OUT}/recording")
  endif()
  execute_process(
    COMMAND "${KINETRACK}" track "${CONFIG}" --headless --frames 6
            --poses "${OUT}/${run}.jsonl" ${extra}
    RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE errors)
  if(NOT result EQUAL 0 OR NOT output MATCHES "tracked 6 frames")
    message(FATAL_ERROR "track (${run}) failed: ${output}${errors}")
  endif()
endforeach()
file(READ "${OUT}/live.jsonl" live)
file(READ "${OUT}/replay.jsonl" replay)
if(NOT live STREQUAL replay)
  message(FATAL_ERROR "replayed poses differ from the live ones")
endif()
message(STATUS "record and replay ok: identical poses")
