# SPDX-License-Identifier: MIT
find_package(CLI11 REQUIRED)
add_executable(kinetrack kinetrack_main.cpp cli_common.cpp track_command.cpp schema_command.cpp
  eval_commands.cpp demo_command.cpp camera_commands.cpp)
target_link_libraries(kinetrack PRIVATE kinetrack::kinetrack CLI11::CLI11)
target_compile_options(kinetrack PRIVATE ${KINETRACK_WARNING_FLAGS})
install(TARGETS kinetrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
target_link_libraries(kinetrack PRIVATE opencv_imgcodecs)
if(KINETRACK_HAVE_VIDEOIO)
  target_link_libraries(kinetrack PRIVATE opencv_videoio)
  target_compile_definitions(kinetrack PRIVATE KINETRACK_HAVE_VIDEOIO=1)
endif()

# The C++ example of the README, built (and run by the tests) so it stays true.
add_executable(kinetrack_example_track_region
  ${PROJECT_SOURCE_DIR}/examples/cpp/track_region.cpp)
target_link_libraries(kinetrack_example_track_region PRIVATE kinetrack::kinetrack)
target_compile_options(kinetrack_example_track_region PRIVATE ${KINETRACK_WARNING_FLAGS})
