# SPDX-License-Identifier: MIT
# Finds every dependency once; all come from Debian 12 packages (scripts/setup).

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs highgui calib3d features2d videoio
             OPTIONAL_COMPONENTS xfeatures2d aruco surface_matching rgbd)
find_package(tinyobjloader REQUIRED)
find_package(Threads REQUIRED)
# Model files are zstd-compressed (libzstd-dev).
find_package(zstd REQUIRED CONFIG)

set(KINETRACK_HAVE_XFEATURES2D OFF)
if(TARGET opencv_xfeatures2d)
  set(KINETRACK_HAVE_XFEATURES2D ON)
endif()
set(KINETRACK_HAVE_ARUCO OFF)
if(TARGET opencv_aruco)
  set(KINETRACK_HAVE_ARUCO ON)
endif()
set(KINETRACK_HAVE_SURFACE_MATCHING OFF)
if(TARGET opencv_surface_matching)
  set(KINETRACK_HAVE_SURFACE_MATCHING ON)
endif()
# LINE-2D templates (ColorGlobalDetector).
set(KINETRACK_HAVE_RGBD OFF)
if(TARGET opencv_rgbd)
  set(KINETRACK_HAVE_RGBD ON)
endif()
set(KINETRACK_HAVE_VIDEOIO OFF)
if(TARGET opencv_videoio)
  set(KINETRACK_HAVE_VIDEOIO ON)
endif()

set(KINETRACK_HAVE_OPENMP OFF)
if(KINETRACK_WITH_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    set(KINETRACK_HAVE_OPENMP ON)
  else()
    message(STATUS "kinetrack: OpenMP not found, hot loops run single-threaded")
  endif()
endif()

set(KINETRACK_HAVE_OPENGL OFF)
if(KINETRACK_WITH_OPENGL)
  find_package(PkgConfig)
  if(PkgConfig_FOUND)
    pkg_check_modules(EPOXY IMPORTED_TARGET epoxy)
    pkg_check_modules(EGL IMPORTED_TARGET egl)
  endif()
  if(EPOXY_FOUND AND EGL_FOUND)
    set(KINETRACK_HAVE_OPENGL ON)
  else()
    message(STATUS "kinetrack: KINETRACK_WITH_OPENGL is ON but libepoxy or EGL was not found "
                   "(apt-get install libepoxy-dev libegl-dev); building the CPU renderer only")
  endif()
endif()

set(KINETRACK_HAVE_ASSIMP OFF)
if(KINETRACK_WITH_ASSIMP)
  find_package(assimp CONFIG QUIET)
  if(TARGET assimp::assimp)
    set(KINETRACK_HAVE_ASSIMP ON)
  else()
    message(STATUS "kinetrack: KINETRACK_WITH_ASSIMP is ON but libassimp-dev was not found; "
                   "meshes other than OBJ cannot be read")
  endif()
endif()

set(KINETRACK_HAVE_OPENNI2 OFF)
if(KINETRACK_WITH_OPENNI2)
  find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
  find_library(OPENNI2_LIBRARY NAMES OpenNI2)
  if(OPENNI2_INCLUDE_DIR AND OPENNI2_LIBRARY)
    set(KINETRACK_HAVE_OPENNI2 ON)
  else()
    message(STATUS "kinetrack: KINETRACK_WITH_OPENNI2 is ON but libopenni2-dev was not found; "
                   "OpenNI2 cameras report that they are not built")
  endif()
endif()

set(KINETRACK_HAVE_REALSENSE OFF)
if(KINETRACK_WITH_REALSENSE)
  find_package(realsense2 QUIET)
  if(realsense2_FOUND)
    set(KINETRACK_HAVE_REALSENSE ON)
  else()
    message(STATUS "kinetrack: KINETRACK_WITH_REALSENSE is ON but librealsense2 was not found; "
                   "RealSense cameras are not built (install librealsense2-dev to enable them)")
  endif()
endif()

set(KINETRACK_HAVE_AZURE_KINECT OFF)
if(KINETRACK_WITH_AZURE_KINECT)
  find_package(k4a QUIET)
  if(k4a_FOUND)
    set(KINETRACK_HAVE_AZURE_KINECT ON)
  else()
    message(STATUS "kinetrack: KINETRACK_WITH_AZURE_KINECT is ON but the Azure Kinect SDK (k4a) "
                   "was not found; Azure Kinect cameras are not built")
  endif()
endif()

set(KINETRACK_WARNING_FLAGS -Wall -Wextra -Wno-unknown-pragmas)
set(KINETRACK_ARCH_FLAGS "")
if(KINETRACK_MARCH_NATIVE)
  set(KINETRACK_ARCH_FLAGS -march=native)
endif()

configure_file("${PROJECT_SOURCE_DIR}/cmake/build_config.h.in"
               "${PROJECT_BINARY_DIR}/include/kinetrack/build_config.h" @ONLY)

# Python bindings: pybind11 and the interpreter it was packaged for. Debian's
# pybind11-dev is built for /usr/bin/python3, which is preferred over other
# interpreters on PATH (pyenv shims and the like) unless Python_EXECUTABLE
# is given.
set(KINETRACK_HAVE_PYTHON OFF)
if(KINETRACK_BUILD_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy"
                    RESULT_VARIABLE KINETRACK_NUMPY_MISSING OUTPUT_QUIET ERROR_QUIET)
    if(KINETRACK_NUMPY_MISSING)
      message(STATUS "kinetrack: numpy is missing for ${Python_EXECUTABLE} "
                     "(apt-get install python3-numpy); the Python module is not built")
    else()
      set(KINETRACK_HAVE_PYTHON ON)
      if(NOT KINETRACK_PYTHON_INSTALL_DIR)
        # The folder this interpreter searches under the install prefix
        # (Debian's dist-packages for /usr/local, site-packages elsewhere).
        execute_process(
          COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; v = 'python%d.%d' % sys.version_info[:2]; p = sys.argv[1]; c = [os.path.join('lib', v, d) for d in ('dist-packages', 'site-packages')]; print(next((d for d in c if os.path.join(p, d) in sys.path), c[1]))"
            "${CMAKE_INSTALL_PREFIX}"
          OUTPUT_VARIABLE KINETRACK_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
      endif()
    endif()
  else()
    message(STATUS "kinetrack: pybind11 or the Python headers were not found "
                   "(apt-get install pybind11-dev python3-dev python3-numpy); "
                   "the Python module is not built")
  endif()
endif()
