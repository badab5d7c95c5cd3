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

bool FacingPixel(const Transform3fA &body2camera, const Eigen::Vector3f &point,
                 const Eigen::Vector3f &normal, const Intrinsics &k, int width,
                 int height, Eigen::Vector3f *p, Eigen::Vector3f *n, int *u,
                 int *v) {
  *p = body2camera * point;
  *n = body2camera.linear() * normal;
  if (p->z() <= 0.0f || n->dot(*p) >= 0.0f) return false;
  // Rounded as std::lround does; far outside any image (or NaN) is outside.
  const float x = p->x() * k.f_u / p->z() + k.pp_x;
  const float y = p->y() * k.f_v / p->z() + k.pp_y;
  if (!(std::abs(x) < 1e6f && std::abs(y) < 1e6f)) return false;
  *u = RoundHalfAwayFromZero(x);
  *v = RoundHalfAwayFromZero(y);
  return *u >= 0 && *v >= 0 && *u < width && *v < height;
}

}  // namespace internal
}  // namespace kinetrack
