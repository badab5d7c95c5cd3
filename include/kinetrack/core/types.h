// SPDX-License-Identifier: MIT
// Basic types shared by every layer: poses, small vectors and matrices.
#ifndef KINETRACK_CORE_TYPES_H_
#define KINETRACK_CORE_TYPES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kinetrack {

/// A rigid transformation in single precision. Poses are named `a2b_pose`:
/// `body2world_pose * point_in_body` gives the point in the world frame.
/// Isometry (not Affine) so that `inverse()` is the cheap rigid inverse.
using Transform3fA = Eigen::Transform<float, 3, Eigen::Isometry>;

using Vector6f = Eigen::Matrix<float, 6, 1>;
using Matrix6f = Eigen::Matrix<float, 6, 6>;
using RowVector6f = Eigen::Matrix<float, 1, 6>;
using Matrix36f = Eigen::Matrix<float, 3, 6>;

constexpr float kPi = 3.14159265358979323846f;

template <typename T>
constexpr T Square(T value) {
  return value * value;
}

/// std::lround for |x| < 2^23 without the library call (x minus its integer
/// part is exact in float, so the comparison with one half is too); larger
/// or non-finite x are the caller's to exclude.
inline int RoundHalfAwayFromZero(float x) {
  const int i = static_cast<int>(x);
  const float fraction = x - static_cast<float>(i);
  return i + (fraction >= 0.5f) - (fraction <= -0.5f);
}

/// Which id of a body a silhouette renderer writes (M3T's id_type: 0 body, 1
/// region).
enum class IDType { kBody = 0, kRegion = 1 };

}  // namespace kinetrack

#endif  // KINETRACK_CORE_TYPES_H_
