// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as a JSON file (BOP's scene_camera.json,
// scene_gt.json, models_info.json) through JsonFile and the accessors the
// BOP reader uses on every node. Each must succeed or throw
// kinetrack::Error; a crash, abort, hang or sanitizer report is a bug.
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/json_file.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "stable_temp_path.h"

namespace {
// Every accessor on a node and its children, two levels down (BOP's files
// nest image -> list -> entry -> values).
void Walk(const kinetrack::JsonFile &file, const cv::FileNode &node,
          int depth) {
  for (auto access : {0, 1, 2, 3, 4}) {
    try {
      switch (access) {
        case 0:
          file.Number(node, "k");
          break;
        case 1:
          file.Integer(node, "k");
          break;
        case 2:
          file.Numbers(node, 9, "k");
          break;
        case 3:
          file.Numbers(node, 3, "k");
          break;
        case 4:
          for (const std::string &key : file.Keys(node, "k"))
            if (depth < 3) Walk(file, node[key], depth + 1);
          break;
      }
    } catch (const kinetrack::Error &) {
    }
  }
  if (node.isSeq() && depth < 3)
    for (size_t i = 0; i < node.size() && i < 16; ++i)
      Walk(file, node[static_cast<int>(i)], depth + 1);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static const std::string path =
      kinetrack_fuzz::StableTempPath("kinetrack_json_fuzz").string() + ".json";
  kinetrack::WriteFileAtomically(
      path, std::string(reinterpret_cast<const char *>(data), size));
  try {
    const kinetrack::JsonFile file(path);
    Walk(file, file.root(), 0);
  } catch (const kinetrack::Error &) {
  }
  return 0;
}
