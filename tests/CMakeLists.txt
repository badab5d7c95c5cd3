# SPDX-License-Identifier: MIT
find_package(GTest REQUIRED)
include(GoogleTest)

include(${CMAKE_CURRENT_SOURCE_DIR}/slow_tests.cmake)  # KINETRACK_SLOW_TESTS
set(KINETRACK_TEST_DATA_DIR "${PROJECT_BINARY_DIR}/test_data")
set(KINETRACK_TEST_OBJECTS_DIR "${KINETRACK_TEST_DATA_DIR}/objects")

add_library(kinetrack_test_support STATIC support/test_support.cpp support/synthetic_scene.cpp
            support/cao_mesh.cpp)
target_link_libraries(kinetrack_test_support PUBLIC kinetrack::render kinetrack::eval GTest::gtest
                      PRIVATE opencv_imgcodecs opencv_imgproc opencv_calib3d)
target_include_directories(kinetrack_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(kinetrack_test_support PRIVATE
  KINETRACK_TEST_OBJECTS_DIR="${KINETRACK_TEST_OBJECTS_DIR}")

# Real meshes from the Debian package sweethome3d-furniture, extracted once.
add_test(NAME fixture.extract_objects
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/extract_objects ${KINETRACK_TEST_OBJECTS_DIR})
set_tests_properties(fixture.extract_objects PROPERTIES FIXTURES_SETUP objects)

kinetrack_add_test(kinetrack_core_tests
  SOURCES core/lie_test.cpp core/core_test.cpp
  DEPS kinetrack::core)
kinetrack_add_test(kinetrack_io_tests
  SOURCES io/metafile_test.cpp io/io_test.cpp io/mesh_test.cpp io/pcd_file_test.cpp
  DEPS kinetrack::io opencv_imgcodecs)
kinetrack_add_test(kinetrack_geometry_tests
  SOURCES geometry/body_test.cpp
  DEPS kinetrack::geometry
  FIXTURES objects)
kinetrack_add_test(kinetrack_camera_tests
  SOURCES camera/loader_camera_test.cpp camera/video_camera_test.cpp camera/calibrate_test.cpp
          camera/external_camera_test.cpp
  DEPS kinetrack::camera opencv_imgcodecs opencv_videoio opencv_calib3d)

kinetrack_add_test(kinetrack_render_tests
  SOURCES render/renderer_test.cpp render/backend_agreement_test.cpp
          render/cpu_raster_test.cpp
  DEPS kinetrack::render opencv_imgcodecs opencv_imgproc
  FIXTURES objects)

kinetrack_add_test(kinetrack_model_tests
  SOURCES model/model_test.cpp model/model_codec_test.cpp model/model_pair_test.cpp
  DEPS kinetrack::model
  FIXTURES objects)

kinetrack_add_test(kinetrack_modality_tests
  SOURCES modality/region_modality_test.cpp modality/region_kernels_test.cpp
          modality/depth_modality_test.cpp modality/depth_kernels_test.cpp
          modality/texture_modality_test.cpp modality/m3t_model_import_test.cpp
  DEPS kinetrack::modality
  FIXTURES objects
  TIMEOUT 600)

kinetrack_add_test(kinetrack_optim_tests
  SOURCES optim/optimizer_test.cpp optim/articulated_tracking_test.cpp
  DEPS kinetrack::optim
  FIXTURES objects
  TIMEOUT 600)

kinetrack_add_test(kinetrack_tracker_tests
  SOURCES tracker/tracker_test.cpp tracker/motion_prediction_test.cpp tracker/quality_test.cpp
          tracker/marker_detector_test.cpp tracker/depth_global_detector_test.cpp
          tracker/color_global_detector_test.cpp tracker/parallel_modalities_test.cpp
          tracker/averaged_iterations_test.cpp tracker/line_matcher_test.cpp
  DEPS kinetrack::tracker kinetrack::eval
  FIXTURES objects
  TIMEOUT 600)
# The template matcher's test compares it with OpenCV's, where there is one.
kinetrack_use_optional(kinetrack_tracker_tests RGBD opencv_rgbd)

# Its own binary: it replaces the global operator new to count allocations.
kinetrack_add_test(kinetrack_allocation_tests
  SOURCES tracker/allocation_test.cpp
  DEPS kinetrack::tracker
  FIXTURES objects)

kinetrack_add_test(kinetrack_config_tests
  SOURCES config/generator_test.cpp config/examples_test.cpp
  DEPS kinetrack::config opencv_videoio opencv_calib3d
  FIXTURES objects
  TIMEOUT 600)
target_compile_definitions(kinetrack_config_tests PRIVATE KINETRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

kinetrack_add_test(kinetrack_eval_tests
  SOURCES eval/metrics_test.cpp eval/synth_test.cpp eval/rbot_evaluator_test.cpp
          eval/bop_dataset_test.cpp eval/opt_dataset_test.cpp eval/choi_dataset_test.cpp
          eval/rtb_test.cpp
  DEPS kinetrack::eval opencv_videoio
  FIXTURES objects
  TIMEOUT 600)

# find_package(kinetrack) from an install prefix: install, then build and run
# a tiny consumer project against it.
add_test(NAME install.consumer_project
         COMMAND ${CMAKE_COMMAND}
           -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
           -DWORK_DIR=${PROJECT_BINARY_DIR}/test_install
           -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install.consumer_project PROPERTIES TIMEOUT 600 LABELS "install;slow")

if(KINETRACK_BUILD_APPS)
  add_test(NAME cli.frames_zero_is_an_error
           COMMAND kinetrack track nothing.yaml --frames 0)
  set_tests_properties(cli.frames_zero_is_an_error PROPERTIES
    PASS_REGULAR_EXPRESSION "--frames: Value 0 not in range 1" LABELS fast)
  add_test(NAME cli.help COMMAND kinetrack --help)
  set_tests_properties(cli.help PROPERTIES PASS_REGULAR_EXPRESSION "demo" LABELS fast)
  add_test(NAME cli.bad_config_is_one_clear_line
           COMMAND kinetrack body ${CMAKE_CURRENT_SOURCE_DIR}/consumer/does_not_exist.yaml)
  set_tests_properties(cli.bad_config_is_one_clear_line PROPERTIES
    WILL_FAIL TRUE LABELS fast)
  # `kinetrack track` on an example whose sequence the examples test renders.
  add_test(NAME fixture.example_sequence
           COMMAND kinetrack_config_tests --gtest_filter=Examples.SingleBody*
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fixture.example_sequence PROPERTIES
    FIXTURES_SETUP example_sequence FIXTURES_REQUIRED objects TIMEOUT 300)
  add_test(NAME cli.track_example
           COMMAND kinetrack track
             ${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/configs/single_body_region/tracker.yaml
             --headless --frames 12
             --poses ${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_track_poses.jsonl)
  set_tests_properties(cli.track_example PROPERTIES
    FIXTURES_REQUIRED example_sequence
    PASS_REGULAR_EXPRESSION "tracked 12 frames")
  add_test(NAME cli.track_overlays_and_pacing
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DEXAMPLE=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/configs/single_body_region
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/cli_track_overlays
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/track_overlays_and_pacing.cmake)
  set_tests_properties(cli.track_overlays_and_pacing PROPERTIES
    FIXTURES_REQUIRED example_sequence TIMEOUT 120)
  # Its own working folder: the same gtest, discovered as a test of its own,
  # may rewrite test_tmp/calibration_views while cli.calibrate reads it.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/calibration_fixture)
  add_test(NAME fixture.calibration_views
           COMMAND kinetrack_camera_tests --gtest_filter=Calibrate.Chessboard*
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/calibration_fixture)
  set_tests_properties(fixture.calibration_views PROPERTIES
    FIXTURES_SETUP calibration_views)
  add_test(NAME cli.calibrate
           COMMAND kinetrack calibrate ${CMAKE_CURRENT_BINARY_DIR}/calibration_fixture/test_tmp/calibration_views
             --squares-x 10 --squares-y 7 --square-size 0.03 --overwrite
             --out ${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_calibration.yaml)
  set_tests_properties(cli.calibrate PROPERTIES
    FIXTURES_REQUIRED calibration_views
    PASS_REGULAR_EXPRESSION "board found in 12 of 12 views.*RMS reprojection error 0\\.0.*f_u 600\\.")
  add_test(NAME cli.poses_output_is_checked
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DCONFIG=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/configs/single_body_region/tracker.yaml
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/poses_output.cmake)
  set_tests_properties(cli.poses_output_is_checked PROPERTIES
    FIXTURES_REQUIRED example_sequence TIMEOUT 120)
  add_test(NAME cli.eval_write_configs
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DOBJECTS=${KINETRACK_TEST_OBJECTS_DIR}
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_eval_write_configs
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_write_configs.cmake)
  set_tests_properties(cli.eval_write_configs PROPERTIES
    FIXTURES_REQUIRED objects TIMEOUT 300)
  # SIGINT / SIGTERM end synth, eval (during model generation) and track
  # within a second, leaving no partial file; track flushes its poses.
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    add_test(NAME cli.signals_end_commands_cleanly
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/signals_test.py
               $<TARGET_FILE:kinetrack> ${KINETRACK_TEST_OBJECTS_DIR}
               ${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_signals)
    set_tests_properties(cli.signals_end_commands_cleanly PROPERTIES
      FIXTURES_REQUIRED objects TIMEOUT 300)
  endif()
  add_test(NAME cli.eval_bop
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DOBJECTS=${KINETRACK_TEST_OBJECTS_DIR}
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_eval_bop
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_bop.cmake)
  set_tests_properties(cli.eval_bop PROPERTIES
    FIXTURES_REQUIRED objects TIMEOUT 300)
  add_test(NAME cli.eval_opt
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DOBJECTS=${KINETRACK_TEST_OBJECTS_DIR}
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_eval_opt
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_opt.cmake)
  set_tests_properties(cli.eval_opt PROPERTIES
    FIXTURES_REQUIRED objects TIMEOUT 300)
  add_test(NAME cli.eval_rtb
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DOBJECTS=${KINETRACK_TEST_OBJECTS_DIR}
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_eval_rtb
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_rtb.cmake)
  set_tests_properties(cli.eval_rtb PROPERTIES
    FIXTURES_REQUIRED objects TIMEOUT 300)
  add_test(NAME cli.eval_choi
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DOBJECTS=${KINETRACK_TEST_OBJECTS_DIR}
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_eval_choi
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_choi.cmake)
  set_tests_properties(cli.eval_choi PROPERTIES
    FIXTURES_REQUIRED objects TIMEOUT 300)
  add_test(NAME cli.record_and_replay
           COMMAND ${CMAKE_COMMAND} -DKINETRACK=$<TARGET_FILE:kinetrack>
             -DCONFIG=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/configs/single_body_region/tracker.yaml
             -DOUT=${CMAKE_CURRENT_BINARY_DIR}/test_tmp/cli_record
             -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/record_and_replay.cmake)
  set_tests_properties(cli.record_and_replay PROPERTIES
    FIXTURES_REQUIRED example_sequence TIMEOUT 120)
  # The README's C++ example on the same sequence.
  add_test(NAME example.cpp_track_region
           COMMAND kinetrack_example_track_region
             ${CMAKE_CURRENT_BINARY_DIR}/test_tmp/examples/examples/configs/single_body_region
             12)
  set_tests_properties(example.cpp_track_region PROPERTIES
    FIXTURES_REQUIRED example_sequence
    PASS_REGULAR_EXPRESSION "tracked 12 frames")
endif()

# The Python module's tests (unittest), one CTest test per file. Under
# `scripts/test --sanitize` the interpreter is not instrumented: the
# sanitizer runtimes are preloaded into it (KINETRACK_SANITIZER_PRELOAD),
# Python allocates with malloc so that ASan sees its objects, and leaks are
# not checked (CPython frees little at exit).
set(KINETRACK_SANITIZER_PRELOAD "" CACHE STRING
    "Sanitizer runtimes to preload into python3 for the Python tests (scripts/test --sanitize)")
set(kinetrack_python_test_env "")
set(kinetrack_python_test_timeout 600)
if(KINETRACK_SANITIZER_PRELOAD)
  # The tracker tests took 442 s under the sanitizers (2 busy cores).
  set(kinetrack_python_test_timeout 1800)
  set(kinetrack_python_test_env
      ";LD_PRELOAD=${KINETRACK_SANITIZER_PRELOAD};PYTHONMALLOC=malloc;ASAN_OPTIONS=detect_leaks=0:strict_string_checks=1:detect_stack_use_after_return=1")
endif()
if(KINETRACK_HAVE_PYTHON AND KINETRACK_BUILD_APPS)
  foreach(python_test tracker eval dask)
    add_test(NAME python.${python_test}
             COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${python_test}.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${python_test} PROPERTIES
      FIXTURES_REQUIRED objects TIMEOUT ${kinetrack_python_test_timeout} LABELS "python;slow"
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}/python;KINETRACK_CLI=$<TARGET_FILE:kinetrack>;KINETRACK_TEST_OBJECTS_DIR=${KINETRACK_TEST_OBJECTS_DIR};PYTHONDONTWRITEBYTECODE=1${kinetrack_python_test_env}")
  endforeach()
endif()

# The command-line runs and the README's example track sequences: slow.
if(KINETRACK_BUILD_APPS)
  set_tests_properties(cli.track_example cli.track_overlays_and_pacing
    cli.calibrate cli.poses_output_is_checked cli.eval_write_configs cli.eval_bop cli.eval_opt
    cli.eval_choi cli.eval_rtb
    cli.signals_end_commands_cleanly
    cli.record_and_replay example.cpp_track_region PROPERTIES LABELS slow)
endif()
# The API reference builds without a warning, every options field is
# described, and docs/config.md is what scripts/make_config_doc makes of the
# code (keys, types, defaults and the fields' descriptions).
if(DOXYGEN_FOUND AND KINETRACK_BUILD_APPS)
  find_package(Python3 COMPONENTS Interpreter QUIET)
  add_test(NAME docs.api_reference_and_config_keys
           COMMAND ${CMAKE_COMMAND}
             -DDOXYGEN=$<TARGET_FILE:Doxygen::doxygen>
             -DDOXYFILE=${PROJECT_BINARY_DIR}/Doxyfile
             -DDOC_DIR=${KINETRACK_DOC_DIR}
             -DPYTHON=${Python3_EXECUTABLE}
             -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
             -DKINETRACK=$<TARGET_FILE:kinetrack>
             -P ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.cmake)
  set_tests_properties(docs.api_reference_and_config_keys PROPERTIES
    LABELS fast TIMEOUT 120)
endif()
# `ctest.slow_tests_exist` keeps slow_tests.cmake's names real.
add_test(NAME ctest.slow_tests_exist
         COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND}
           -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DLIST=${CMAKE_CURRENT_SOURCE_DIR}/slow_tests.cmake
           -P ${CMAKE_CURRENT_SOURCE_DIR}/check_slow_tests.cmake)
set_tests_properties(ctest.slow_tests_exist PROPERTIES LABELS fast)
