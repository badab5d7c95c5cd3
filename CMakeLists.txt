# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.20)
project(kinetrack VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Multi-body, multi-modality, multi-camera 6DoF tracking")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(KINETRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(KINETRACK_BUILD_APPS "Build the kinetrack command-line tool" ON)
option(KINETRACK_BUILD_PYTHON "Build the kinetrack Python module (needs pybind11-dev, python3-dev, python3-numpy)" ON)
option(KINETRACK_BUILD_BENCH "Build the benchmark programs in bench/" ON)
option(KINETRACK_WITH_OPENGL "Build the headless OpenGL (EGL + libepoxy) renderer backend" ON)
option(KINETRACK_WITH_ASSIMP "Read STL, glTF/GLB, DAE, OFF and other meshes through Assimp (needs libassimp-dev; OBJ and PLY have their own readers)" ON)
option(KINETRACK_WITH_OPENNI2 "Build the OpenNI2 RGB-D cameras (needs libopenni2-dev)" ON)
option(KINETRACK_WITH_REALSENSE "Build the Intel RealSense cameras (needs librealsense2)" ON)
option(KINETRACK_WITH_AZURE_KINECT "Build the Azure Kinect cameras (needs the k4a SDK)" ON)
option(KINETRACK_WITH_OPENMP "Parallelize hot loops with OpenMP when it is found" ON)
option(KINETRACK_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ with ASan and UBSan (clang only; scripts/fuzz)" OFF)
option(KINETRACK_MARCH_NATIVE "Compile with -march=native (binaries then only run on this CPU family)" OFF)

if(KINETRACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "KINETRACK_BUILD_FUZZERS needs clang (CXX=clang++; scripts/fuzz sets it)")
  endif()
  # Every library is instrumented for coverage and checked by the sanitizers.
  string(APPEND CMAKE_CXX_FLAGS " -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g")
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(KinetrackHelpers)
include(KinetrackDependencies)

add_subdirectory(src)
if(KINETRACK_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(KINETRACK_HAVE_PYTHON)
  add_subdirectory(python)
endif()
if(KINETRACK_BUILD_BENCH AND EXISTS "${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
if(KINETRACK_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The API reference (Doxygen, in scripts/setup): `cmake --build build
# --target doc` writes build/doc/html; documentation warnings fail it.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(KINETRACK_DOC_DIR ${PROJECT_BINARY_DIR}/doc)
  configure_file(docs/Doxyfile.in ${PROJECT_BINARY_DIR}/Doxyfile @ONLY)
  add_custom_target(doc
    COMMAND Doxygen::doxygen ${PROJECT_BINARY_DIR}/Doxyfile
    COMMENT "API reference: ${KINETRACK_DOC_DIR}/html/index.html" VERBATIM)
endif()
if(KINETRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Package config so that find_package(kinetrack) works from an install prefix.
include(CMakePackageConfigHelpers)
set(KINETRACK_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/kinetrack")
install(DIRECTORY include/kinetrack DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES "${PROJECT_BINARY_DIR}/include/kinetrack/build_config.h"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/kinetrack")
install(EXPORT kinetrackTargets NAMESPACE kinetrack:: DESTINATION "${KINETRACK_CMAKE_DIR}")
configure_package_config_file(cmake/kinetrackConfig.cmake.in
  "${PROJECT_BINARY_DIR}/kinetrackConfig.cmake"
  INSTALL_DESTINATION "${KINETRACK_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/kinetrackConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/kinetrackConfig.cmake"
              "${PROJECT_BINARY_DIR}/kinetrackConfigVersion.cmake"
        DESTINATION "${KINETRACK_CMAKE_DIR}")

message(STATUS "kinetrack ${PROJECT_VERSION}: build type ${CMAKE_BUILD_TYPE}, "
               "tests ${KINETRACK_BUILD_TESTS}, OpenGL ${KINETRACK_HAVE_OPENGL}, "
               "OpenMP ${KINETRACK_HAVE_OPENMP}, RealSense ${KINETRACK_HAVE_REALSENSE}, "
               "Azure Kinect ${KINETRACK_HAVE_AZURE_KINECT}, xfeatures2d ${KINETRACK_HAVE_XFEATURES2D}, "
               "Python ${KINETRACK_HAVE_PYTHON}, Assimp ${KINETRACK_HAVE_ASSIMP}")
