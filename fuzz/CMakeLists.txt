# SPDX-License-Identifier: MIT
# libFuzzer targets (clang only; scripts/fuzz builds and runs them). The
# whole tree is then compiled with -fsanitize=fuzzer-no-link,address,undefined
# (see the top-level CMakeLists.txt).
set(kinetrack_fuzz_targets
  mesh_fuzzer:io metafile_fuzzer:io json_fuzzer:io image_fuzzer:io
  model_cache_fuzzer:model pose_file_fuzzer:eval)
foreach(entry ${kinetrack_fuzz_targets})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 target)
  list(GET parts 1 layer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE kinetrack::${layer})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
