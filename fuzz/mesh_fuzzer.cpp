// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as a mesh file. The first byte picks the
// format (extension), the rest is the file. ReadMesh must return a mesh or
// throw kinetrack::Error; a crash, abort, hang or sanitizer report is a bug.
#include <kinetrack/core/error.h>
#include <kinetrack/io/mesh.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "stable_temp_path.h"

namespace {
const char *const kExtensions[] = {".obj", ".ply", ".stl", ".off",
                                   ".gltf", ".glb", ".dae", ".3ds"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const std::string extension =
      kExtensions[data[0] % (sizeof(kExtensions) / sizeof(kExtensions[0]))];
  static const std::string stem =
      kinetrack_fuzz::StableTempPath("kinetrack_mesh_fuzz").string();
  const std::filesystem::path path = stem + extension;
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char *>(data + 1),
              static_cast<std::streamsize>(size - 1));
  }
  try {
    kinetrack::MeshReadOptions options;
    const kinetrack::Mesh mesh = kinetrack::ReadMesh(path, options);
    // What the rest of kinetrack relies on.
    for (const auto &triangle : mesh.triangles)
      for (int index : triangle)
        if (index < 0 || static_cast<size_t>(index) >= mesh.vertices.size())
          __builtin_trap();
    for (const auto &vertex : mesh.vertices)
      if (!vertex.allFinite()) __builtin_trap();
  } catch (const kinetrack::Error &) {
  }
  std::error_code error;
  std::filesystem::remove(path, error);
  return 0;
}
