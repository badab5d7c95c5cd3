// SPDX-License-Identifier: MIT
// Oriented points sampled on a body's surface, shared by the global
// detectors (internal to the tracker layer).
#ifndef KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
#define KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_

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

}  // namespace internal
}  // namespace kinetrack

#endif  // KINETRACK_SRC_TRACKER_SURFACE_SAMPLES_H_
