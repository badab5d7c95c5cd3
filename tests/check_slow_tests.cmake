# SPDX-License-Identifier: MIT
# Every name in slow_tests.cmake is a discovered test labelled `slow` (a
# renamed or removed case would otherwise leave a stale name, and the new
# name would run in the fast subset unnoticed).
# Arguments: -DCTEST=<ctest> -DBUILD_DIR=<build folder> -DLIST=<slow_tests.cmake>
execute_process(COMMAND "${CTEST}" --test-dir "${BUILD_DIR}" -N -L slow
                OUTPUT_VARIABLE listed RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "ctest -N -L slow failed: ${listed}")
endif()
file(STRINGS "${LIST}" lines REGEX "^  [A-Za-z0-9_]+\\.[A-Za-z0-9_]+$")
list(LENGTH lines n)
if(n LESS 10)
  message(FATAL_ERROR "expected the slow cases in ${LIST}, found ${n}")
endif()
set(missing "")
foreach(line IN LISTS lines)
  string(STRIP "${line}" name)
  if(NOT listed MATCHES ": ${name}\n")
    list(APPEND missing "${name}")
  endif()
endforeach()
if(missing)
  message(FATAL_ERROR "not discovered (renamed or removed?): ${missing}")
endif()
message(STATUS "${n} slow cases, all discovered and labelled slow")
