# SPDX-License-Identifier: MIT
# Benchmarks print figures; they are not tests. Run them from the repository
# root after scripts/extract_objects data/objects (scripts/demo does that).
add_executable(render_bench render_bench.cpp bench_common.cpp)
target_link_libraries(render_bench PRIVATE kinetrack::kinetrack)
target_compile_options(render_bench PRIVATE ${KINETRACK_WARNING_FLAGS})
add_executable(model_bench model_bench.cpp bench_common.cpp)
target_link_libraries(model_bench PRIVATE kinetrack::kinetrack)
target_compile_options(model_bench PRIVATE ${KINETRACK_WARNING_FLAGS})
if(KINETRACK_HAVE_OPENMP)
  target_link_libraries(model_bench PRIVATE OpenMP::OpenMP_CXX)
endif()
add_executable(tracking_bench tracking_bench.cpp)
target_link_libraries(tracking_bench PRIVATE kinetrack::kinetrack)
target_compile_options(tracking_bench PRIVATE ${KINETRACK_WARNING_FLAGS})
add_executable(live_bench live_bench.cpp)
target_link_libraries(live_bench PRIVATE kinetrack::kinetrack opencv_videoio opencv_imgcodecs)
target_compile_options(live_bench PRIVATE ${KINETRACK_WARNING_FLAGS})
