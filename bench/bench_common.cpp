// SPDX-License-Identifier: MIT
#include "bench_common.h"

#include <kinetrack/core/lie.h>
#include <kinetrack/io/obj_mesh.h>

#include <algorithm>
#include <map>

namespace kinetrack::bench {

double Median(std::vector<double> values) {
  return Percentile(std::move(values), 0.5);
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const size_t index = std::min(values.size() - 1,
                                static_cast<size_t>(fraction * values.size()));
  std::nth_element(values.begin(), values.begin() + index, values.end());
  return values[index];
}

std::filesystem::path WriteSubdividedObj(const std::filesystem::path &obj,
                                         int levels,
                                         const std::filesystem::path &out_dir) {
  Mesh mesh = ReadObjMesh(obj);
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoints;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      mesh.vertices.push_back(0.5f * (mesh.vertices[a] + mesh.vertices[b]));
      const int index = static_cast<int>(mesh.vertices.size()) - 1;
      midpoints[key] = index;
      return index;
    };
    std::vector<std::array<int, 3>> triangles;
    for (const auto &t : mesh.triangles) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]),
                ca = midpoint(t[2], t[0]);
      triangles.push_back({t[0], ab, ca});
      triangles.push_back({ab, t[1], bc});
      triangles.push_back({ca, bc, t[2]});
      triangles.push_back({ab, bc, ca});
    }
    mesh.triangles = std::move(triangles);
  }
  mesh.triangle_texcoords.clear();
  mesh.texcoords.clear();
  std::filesystem::create_directories(out_dir);
  const auto path =
      out_dir / (obj.stem().string() + "_x" + std::to_string(levels) + ".obj");
  WriteObjMesh(mesh, path);
  return path;
}

Transform3fA ViewPose(int index, float distance) {
  // A low-discrepancy walk over orientations.
  const float a = 2.399963f * index, b = 0.7f * std::sin(0.37f * index),
              c = 0.5f * index;
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() =
      ExpSO3(Eigen::Vector3f(std::sin(a) * 2.0f, b, std::cos(c) * 2.0f));
  pose.translation() << 0.02f * std::sin(0.1f * index),
      0.015f * std::cos(0.13f * index), distance;
  return pose;
}

}  // namespace kinetrack::bench
