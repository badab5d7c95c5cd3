// SPDX-License-Identifier: MIT
// SO(3) / SE(3) helpers: skew matrices, exponential and logarithm maps, their
// Jacobians, and the pose increment that every optimizer step applies.
//
// Conventions (docs/conventions.md): a 6-vector `theta` orders rotation
// before translation, [w_x w_y w_z t_x t_y t_z], and is expressed in the body
// frame; a step updates `body2world_pose = body2world_pose *
// PoseIncrement(theta)`.
#ifndef KINETRACK_CORE_LIE_H_
#define KINETRACK_CORE_LIE_H_

#include <kinetrack/core/types.h>

#include <algorithm>
#include <cmath>

namespace kinetrack {

template <typename T>
Eigen::Matrix<T, 3, 3> Skew(const Eigen::Matrix<T, 3, 1> &v) {
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v(2), v(1), v(2), T(0), -v(0), -v(1), v(0), T(0);
  return m;
}

template <typename T>
Eigen::Matrix<T, 3, 1> Unskew(const Eigen::Matrix<T, 3, 3> &m) {
  return Eigen::Matrix<T, 3, 1>(T(0.5) * (m(2, 1) - m(1, 2)),
                                T(0.5) * (m(0, 2) - m(2, 0)),
                                T(0.5) * (m(1, 0) - m(0, 1)));
}

/// a x b, written out: Eigen's vectorized cross product of 3-vectors reads a
/// fourth lane, which GCC 12 reports as an out-of-bounds access.
inline Eigen::Vector3f Cross(const Eigen::Vector3f &a,
                             const Eigen::Vector3f &b) {
  return {a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(),
          a.x() * b.y() - a.y() * b.x()};
}

/// Rodrigues' formula, exact to rounding for every angle (series near zero).
template <typename T>
Eigen::Matrix<T, 3, 3> ExpSO3(const Eigen::Matrix<T, 3, 1> &w) {
  const T theta2 = w.squaredNorm();
  const Eigen::Matrix<T, 3, 3> W = Skew(w);
  T a, b;  // sin(theta)/theta, (1-cos(theta))/theta^2
  if (theta2 < T(1e-8)) {
    a = T(1) - theta2 / T(6);
    b = T(0.5) - theta2 / T(24);
  } else {
    const T theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (T(1) - std::cos(theta)) / theta2;
  }
  return Eigen::Matrix<T, 3, 3>::Identity() + a * W + b * W * W;
}

/// Inverse of ExpSO3 for a rotation matrix; returns the rotation vector with
/// angle in [0, pi].
template <typename T>
Eigen::Matrix<T, 3, 1> LogSO3(const Eigen::Matrix<T, 3, 3> &R) {
  // Eigen's AngleAxis is robust near 0 and pi.
  const Eigen::AngleAxis<T> angle_axis(R);
  return angle_axis.angle() * angle_axis.axis();
}

/// Right Jacobian of SO(3): Exp(w + dw) ~= Exp(w) * Exp(RightJacobianSO3(w)
/// dw).
template <typename T>
Eigen::Matrix<T, 3, 3> RightJacobianSO3(const Eigen::Matrix<T, 3, 1> &w) {
  const T theta2 = w.squaredNorm();
  const Eigen::Matrix<T, 3, 3> W = Skew(w);
  T b, c;  // (1-cos)/theta^2, (theta-sin)/theta^3
  if (theta2 < T(1e-8)) {
    b = T(0.5) - theta2 / T(24);
    c = T(1) / T(6) - theta2 / T(120);
  } else {
    const T theta = std::sqrt(theta2);
    b = (T(1) - std::cos(theta)) / theta2;
    c = (theta - std::sin(theta)) / (theta2 * theta);
  }
  return Eigen::Matrix<T, 3, 3>::Identity() - b * W + c * W * W;
}

/// Left Jacobian of SO(3): Exp(w + dw) ~= Exp(LeftJacobianSO3(w) dw) * Exp(w).
template <typename T>
Eigen::Matrix<T, 3, 3> LeftJacobianSO3(const Eigen::Matrix<T, 3, 1> &w) {
  return RightJacobianSO3<T>(-w);
}

/// Exponential map of SE(3) for xi = [w; v] (rotation first).
template <typename T>
Eigen::Transform<T, 3, Eigen::Isometry> ExpSE3(
    const Eigen::Matrix<T, 6, 1> &xi) {
  const Eigen::Matrix<T, 3, 1> w = xi.template head<3>();
  const Eigen::Matrix<T, 3, 1> v = xi.template tail<3>();
  Eigen::Transform<T, 3, Eigen::Isometry> pose;
  pose.setIdentity();
  pose.linear() = ExpSO3(w);
  pose.translation() = LeftJacobianSO3(w) * v;
  return pose;
}

/// Inverse of ExpSE3.
template <typename T>
Eigen::Matrix<T, 6, 1> LogSE3(
    const Eigen::Transform<T, 3, Eigen::Isometry> &pose) {
  const Eigen::Matrix<T, 3, 1> w = LogSO3<T>(pose.linear());
  Eigen::Matrix<T, 6, 1> xi;
  xi.template head<3>() = w;
  xi.template tail<3>() = LeftJacobianSO3(w).inverse() * pose.translation();
  return xi;
}

/// The increment an optimizer step applies in the body frame (M3T's
/// parametrization): translate by theta.tail, then rotate by Exp(theta.head).
template <typename T>
Eigen::Transform<T, 3, Eigen::Isometry> PoseIncrement(
    const Eigen::Matrix<T, 6, 1> &theta) {
  Eigen::Transform<T, 3, Eigen::Isometry> pose;
  pose.setIdentity();
  pose.linear() = ExpSO3<T>(theta.template head<3>());
  pose.translation() = theta.template tail<3>();
  return pose;
}

/// Angle in radians of the rotation R, in [0, pi].
template <typename T>
T RotationAngle(const Eigen::Matrix<T, 3, 3> &R) {
  const T cos_angle = std::clamp((R.trace() - T(1)) * T(0.5), T(-1), T(1));
  // acos is inaccurate near 0; use the skew part there.
  if (cos_angle > T(0.99)) {
    const T s = Unskew<T>(R).norm();
    return std::asin(std::min(s, T(1)));
  }
  return std::acos(cos_angle);
}

/// Rotation angle between two poses' orientations, in radians.
float RotationDifference(const Transform3fA &a, const Transform3fA &b);
/// Distance between two poses' translations, in the poses' unit (metres).
float TranslationDifference(const Transform3fA &a, const Transform3fA &b);

/// True if m is a rigid transformation: orthonormal rotation (within
/// `tolerance` per element of R^T R - I), det +1, last row [0 0 0 1].
bool IsRigid(const Eigen::Matrix4f &m, float tolerance = 1e-3f);
bool IsRigid(const Eigen::Matrix4d &m, double tolerance = 1e-3);

/// The nearest rotation to m (polar decomposition via SVD).
Eigen::Matrix3f Orthonormalize(const Eigen::Matrix3f &m);
/// The same for a matrix that is a rotation up to rounding (a pose after an
/// update step): two Newton-Schulz steps towards the polar factor, about
/// ten times cheaper than the SVD; a matrix further than 1e-4 from a
/// rotation goes through Orthonormalize. The two agree to float precision
/// (tests/core/lie_test.cpp).
Eigen::Matrix3f OrthonormalizeNearRotation(const Eigen::Matrix3f &m);

/// A pose from a 4x4 matrix, with the rotation re-orthonormalized (the
/// matrix is assumed to have passed IsRigid).
Transform3fA PoseFromMatrix(const Eigen::Matrix4f &m);

}  // namespace kinetrack

#endif  // KINETRACK_CORE_LIE_H_
