// SPDX-License-Identifier: MIT
// Reading meshes: kinetrack's OBJ loader (tinyobjloader with its own checks)
// against Assimp on the same OBJ files, and the same meshes as binary PLY
// (kinetrack's own reader) and STL (Assimp). Prints milliseconds per read
// (median of repeats), vertex and triangle counts, and whether the loaders
// agree on the surface.
//   build/bench/mesh_load_bench build/test_data/objects [repeats]
#include <kinetrack/core/error.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/obj_mesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace kinetrack;

namespace {

double MedianMs(int repeats, const std::function<void()> &read) {
  std::vector<double> times;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    read();
    times.push_back(std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now() - start)
                        .count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

double Area(const Mesh &mesh) {
  double area = 0.0;
  for (const auto &t : mesh.triangles)
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                      .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
                      .norm();
  return area;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OBJECTS_DIR [repeats]\n", argv[0]);
    return 2;
  }
  const fs::path objects = argv[1];
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  if (!HaveAssimp()) {
    std::fprintf(stderr, "built without Assimp: nothing to compare\n");
    return 1;
  }
  const fs::path scratch = fs::temp_directory_path() / "kinetrack_mesh_bench";
  fs::create_directories(scratch);
  std::printf("%-16s %8s %8s | %9s %9s | %9s %9s | %s\n", "object",
              "vertices", "faces", "obj ms", "assimp ms", "ply ms", "stl ms",
              "same surface (area, assimp/obj)");
  std::vector<fs::path> paths;
  for (const auto &entry : fs::directory_iterator(objects)) {
    const fs::path obj =
        entry.path() / (entry.path().filename().string() + ".obj");
    if (fs::exists(obj)) paths.push_back(obj);
  }
  std::sort(paths.begin(), paths.end());
  try {
    for (const fs::path &obj : paths) {
      Mesh own, assimp;
      const double own_ms = MedianMs(repeats, [&] { own = ReadObjMesh(obj); });
      const double assimp_ms =
          MedianMs(repeats, [&] { assimp = ReadAssimpMesh(obj); });
      const fs::path ply = scratch / (obj.stem().string() + ".ply");
      const fs::path stl = scratch / (obj.stem().string() + ".stl");
      WritePlyMesh(own, ply);
      WriteStlMesh(own, stl);
      Mesh from_ply, from_stl;
      const double ply_ms =
          MedianMs(repeats, [&] { from_ply = ReadMesh(ply); });
      const double stl_ms =
          MedianMs(repeats, [&] { from_stl = ReadMesh(stl); });
      std::printf("%-16s %8zu %8zu | %9.2f %9.2f | %9.2f %9.2f | %.6f (%zu vs %zu "
                  "vertices)\n",
                  obj.stem().string().c_str(), own.vertices.size(),
                  own.triangles.size(), own_ms, assimp_ms, ply_ms, stl_ms,
                  Area(assimp) / Area(own), assimp.vertices.size(),
                  own.vertices.size());
    }
  } catch (const Error &error) {
    std::fprintf(stderr, "%s\n", error.what());
    return 1;
  }
  fs::remove_all(scratch);
  return 0;
}
