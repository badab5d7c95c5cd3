# SPDX-License-Identifier: MIT
# `kinetrack track` on a configuration without a RendererGeometry:
# --save-overlays writes one overlay per frame; with synchronize_cameras: 0
# the tracker's cycle_duration paces the cycles (a lower bound on the run
# time, never an upper one).
# Arguments: -DKINETRACK=<binary> -DEXAMPLE=<example folder> -DOUT=<folder
# beside the example's parent, so that its relative mesh paths still hold>
file(REMOVE_RECURSE "${OUT}")
file(COPY "${EXAMPLE}/" DESTINATION "${OUT}/config")
file(READ "${OUT}/config/tracker.yaml" config)
if(config MATCHES "RendererGeometry")
  message(FATAL_ERROR "the example was meant to have no RendererGeometry")
endif()
execute_process(
  COMMAND "${KINETRACK}" track "${OUT}/config/tracker.yaml" --headless
          --frames 4 --save-overlays "${OUT}/overlays"
  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE errors)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "track failed: ${output}${errors}")
endif()
file(GLOB overlays "${OUT}/overlays/*.png")
list(LENGTH overlays n_overlays)
if(NOT n_overlays EQUAL 4)
  message(FATAL_ERROR "expected 4 overlays, found ${n_overlays}: ${output}")
endif()
# Pacing (CMake 3.23+ timestamps in microseconds): 4 cycles at 250 ms take
# at least 0.75 s.
file(READ "${OUT}/config/tracker_options.yaml" options)
string(REPLACE "synchronize_cameras: 1" "synchronize_cameras: 0\ncycle_duration: 250"
       options "${options}")
file(WRITE "${OUT}/config/tracker_options.yaml" "${options}")
string(TIMESTAMP start_ms "%s%f")
execute_process(
  COMMAND "${KINETRACK}" track "${OUT}/config/tracker.yaml" --headless
          --frames 4 RESULT_VARIABLE result OUTPUT_VARIABLE output)
string(TIMESTAMP end_ms "%s%f")
if(NOT result EQUAL 0 OR NOT output MATCHES "tracked 4 frames")
  message(FATAL_ERROR "paced track failed: ${output}")
endif()
math(EXPR elapsed_ms "(${end_ms} - ${start_ms}) / 1000")
if(elapsed_ms LESS 750)
  message(FATAL_ERROR "4 cycles at cycle_duration 250 ms took ${elapsed_ms} ms")
endif()
message(STATUS "paced: 4 cycles in ${elapsed_ms} ms")
message(STATUS "overlays and pacing ok")
