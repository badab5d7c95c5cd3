# SPDX-License-Identifier: MIT
# libFuzzer targets (clang only; scripts/fuzz builds and runs them). The
# whole tree is then compiled with -fsanitize=fuzzer-no-link,address,undefined
# (see the top-level CMakeLists.txt).
foreach(target mesh_fuzzer metafile_fuzzer json_fuzzer image_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE kinetrack::io)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
