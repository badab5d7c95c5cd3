// SPDX-License-Identifier: MIT
// Oriented points sampled on a body's surface and where a camera sees them,
// shared by the global detectors (internal to the tracker layer).
#ifndef KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
#define KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/geometry/body.h>

#include <cmath>
#include <vector>

namespace kinetrack {
namespace internal {

/// `n` area-uniform samples of the body's mesh with their face normals, in
/// the body frame (seeded: the same points on every call). Throws Error for
/// a mesh without area.
void SampleSurface(const Body &body, int n,
                   std::vector<Eigen::Vector3f> *points,
                   std::vector<Eigen::Vector3f> *normals);

/// A sample (`point`, `normal`, body frame) at `body2camera`: true if it
/// faces the camera and projects into its image of `width` x `height` (at
/// the rounded pixel `u`, `v`); `p` and `n` are the point and normal in the
/// camera frame.
/// (Inline: the detector calls it for 400 points of each of thousands of
/// template matches.)
inline bool FacingPixel(const Transform3fA &body2camera,
                        const Eigen::Vector3f &point,
                        const Eigen::Vector3f &normal, const Intrinsics &k,
                        int width, int height, Eigen::Vector3f *p,
                        Eigen::Vector3f *n, int *u, int *v) {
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

#endif  // KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
