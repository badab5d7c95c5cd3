# SPDX-License-Identifier: MIT
# run(args...): runs ${KINETRACK} with the arguments; sets `result` (the exit
# status) and `output` (stdout and stderr) in the caller's scope.
function(run)
  execute_process(COMMAND "${KINETRACK}" ${ARGN}
                  RESULT_VARIABLE result OUTPUT_VARIABLE output
                  ERROR_VARIABLE errors)
  set(result "${result}" PARENT_SCOPE)
  set(output "${output}${errors}" PARENT_SCOPE)
endfunction()
