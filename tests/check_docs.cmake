# SPDX-License-Identifier: MIT
# Builds the API reference (warnings fail), checks that every options field
# is described (scripts/check_api_docs), and that docs/config.md equals what
# scripts/make_config_doc generates from the code.
file(REMOVE_RECURSE ${DOC_DIR})
execute_process(COMMAND ${DOXYGEN} ${DOXYFILE}
                RESULT_VARIABLE result ERROR_VARIABLE errors)
if(NOT result EQUAL 0 OR errors MATCHES "warning")
  message(FATAL_ERROR "Doxygen failed or warned:\n${errors}")
endif()
execute_process(COMMAND ${PYTHON} ${SOURCE_DIR}/scripts/check_api_docs ${DOC_DIR}/xml
                RESULT_VARIABLE result OUTPUT_VARIABLE output)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "${output}")
endif()
execute_process(COMMAND ${PYTHON} ${SOURCE_DIR}/scripts/make_config_doc ${KINETRACK} ${DOC_DIR}/xml
                RESULT_VARIABLE result OUTPUT_VARIABLE generated ERROR_VARIABLE errors)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "scripts/make_config_doc failed:\n${errors}")
endif()
file(READ ${SOURCE_DIR}/docs/config.md committed)
if(NOT generated STREQUAL committed)
  file(WRITE ${DOC_DIR}/config.md "${generated}")
  message(FATAL_ERROR "docs/config.md differs from the code; the generated "
          "one is ${DOC_DIR}/config.md (diff it; regenerate with "
          "scripts/make_config_doc build/apps/kinetrack > docs/config.md)")
endif()
