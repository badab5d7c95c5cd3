// SPDX-License-Identifier: MIT
#include "surface_samples.h"

#include <kinetrack/core/error.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace kinetrack {
namespace internal {

void SampleSurface(const Body &body, int n,
                   std::vector<Eigen::Vector3f> *points,
                   std::vector<Eigen::Vector3f> *normals) {
  const Mesh &mesh = body.mesh();
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto &t : mesh.triangles) {
    const Eigen::Vector3f &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                          &c = mesh.vertices[t[2]];
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  if (total <= 0.0)
    throw Error("body '" + body.name() + "' has no surface to detect");
  std::mt19937 random(12345);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Transform3fA geometry2body = body.options().geometry2body_pose;
  for (int i = 0; i < n; ++i) {
    const size_t face = std::lower_bound(cumulative.begin(), cumulative.end(),
                                         uniform(random) * total) -
                        cumulative.begin();
    const auto &t = mesh.triangles[std::min(face, mesh.triangles.size() - 1)];
    double u = uniform(random), v = uniform(random);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3f p =
        mesh.vertices[t[0]] +
        static_cast<float>(u) * (mesh.vertices[t[1]] - mesh.vertices[t[0]]) +
        static_cast<float>(v) * (mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    points->push_back(geometry2body * p);
    normals->push_back(
        (geometry2body.linear() * mesh.face_normals[face]).normalized());
  }
}

}  // namespace internal
}  // namespace kinetrack
