// SPDX-License-Identifier: MIT
// Oriented points sampled on a body's surface and where a camera sees them,
// shared by the global detectors (internal to the tracker layer).
#ifndef KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
#define KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/geometry/body.h>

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
bool FacingPixel(const Transform3fA &body2camera, const Eigen::Vector3f &point,
                 const Eigen::Vector3f &normal, const Intrinsics &k, int width,
                 int height, Eigen::Vector3f *p, Eigen::Vector3f *n, int *u,
                 int *v);

}  // namespace internal
}  // namespace kinetrack

#endif  // KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
