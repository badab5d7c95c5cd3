# SPDX-License-Identifier: MIT
# `kinetrack track --poses`: never onto the configuration or another input
# (refused before tracking, the file untouched), a failed write is an error
# (not exit 0 with the poses lost), and `--poses -` keeps standard output
# for the JSON lines alone.
# Arguments: -DKINETRACK=<binary> -DCONFIG=<tracker.yaml>
file(READ "${CONFIG}" before)
execute_process(COMMAND "${KINETRACK}" track "${CONFIG}" --headless --frames 2
                        --poses "${CONFIG}"
                RESULT_VARIABLE result ERROR_VARIABLE errors)
file(READ "${CONFIG}" after)
if(result EQUAL 0 OR NOT errors MATCHES "names the configuration file"
   OR NOT before STREQUAL after)
  message(FATAL_ERROR "--poses onto the configuration was not refused: ${errors}")
endif()
execute_process(COMMAND "${KINETRACK}" track "${CONFIG}" --headless --frames 2
                        --poses /dev/full
                RESULT_VARIABLE result ERROR_VARIABLE errors)
if(result EQUAL 0 OR NOT errors MATCHES "could not write the poses")
  message(FATAL_ERROR "a failed pose write exited ${result}: ${errors}")
endif()
execute_process(COMMAND "${KINETRACK}" track "${CONFIG}" --headless --frames 3
                        --poses -
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE errors)
string(REGEX MATCHALL "[^\n]+" lines "${output}")
list(LENGTH lines n_lines)
if(NOT result EQUAL 0 OR NOT n_lines EQUAL 3 OR NOT errors MATCHES "tracked 3 frames")
  message(FATAL_ERROR "--poses -: expected 3 JSON lines on stdout, got: ${output}")
endif()
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^{\"iteration\": [0-9]+, .*\"quality\": ")
    message(FATAL_ERROR "not a pose line on stdout: ${line}")
  endif()
endforeach()
message(STATUS "pose output checks ok")
