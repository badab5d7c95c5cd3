# SPDX-License-Identifier: MIT

# kinetrack_add_library(<layer> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Creates the target kinetrack_<layer> with alias kinetrack::<layer>, exported
# as kinetrack::<layer> in the installed package.
function(kinetrack_add_library layer)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target kinetrack_${layer})
  add_library(${target} ${ARG_SOURCES})
  add_library(kinetrack::${layer} ALIAS ${target})
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE ${KINETRACK_WARNING_FLAGS} ${KINETRACK_ARCH_FLAGS})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${layer})
  install(TARGETS ${target} EXPORT kinetrackTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# kinetrack_use_optional(<target> <FEATURE> <library>)
# Where KINETRACK_HAVE_<FEATURE> is set, links <library> privately and
# defines KINETRACK_HAVE_<FEATURE>=1; elsewhere defines it as 0 (sources
# test it with #if).
function(kinetrack_use_optional target feature library)
  if(KINETRACK_HAVE_${feature})
    target_link_libraries(${target} PRIVATE ${library})
    target_compile_definitions(${target} PRIVATE KINETRACK_HAVE_${feature}=1)
  else()
    target_compile_definitions(${target} PRIVATE KINETRACK_HAVE_${feature}=0)
  endif()
endfunction()

# kinetrack_add_test(<name> SOURCES ... DEPS ... [LABELS ...] [FIXTURES ...])
# One GoogleTest executable; every TEST in it becomes a CTest test.
function(kinetrack_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS;FIXTURES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} kinetrack_test_support GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${KINETRACK_WARNING_FLAGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(props TIMEOUT ${ARG_TIMEOUT})
  if(ARG_FIXTURES)
    list(APPEND props FIXTURES_REQUIRED "${ARG_FIXTURES}")
  endif()
  # Two discoveries: the cases KINETRACK_SLOW_TESTS names (label `slow`)
  # and all others (label `fast`, plus LABELS).
  string(REPLACE ";" ":" slow_filter "${KINETRACK_SLOW_TESTS}")
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 60
    TEST_FILTER "-${slow_filter}"
    PROPERTIES ${props} LABELS "fast;${ARG_LABELS}")
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 60
    TEST_FILTER "${slow_filter}"
    PROPERTIES ${props} LABELS "slow;${ARG_LABELS}")
endfunction()
