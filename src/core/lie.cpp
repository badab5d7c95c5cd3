// SPDX-License-Identifier: MIT
#include <kinetrack/core/lie.h>

#include <Eigen/SVD>

namespace kinetrack {

float RotationDifference(const Transform3fA &a, const Transform3fA &b) {
  const Eigen::Matrix3f relative = a.rotation().transpose() * b.rotation();
  return RotationAngle<float>(relative);
}

float TranslationDifference(const Transform3fA &a, const Transform3fA &b) {
  return (a.translation() - b.translation()).norm();
}

namespace {
template <typename Matrix, typename Scalar>
bool IsRigidImpl(const Matrix &m, Scalar tolerance) {
  if (!m.allFinite()) return false;
  const auto R = m.template topLeftCorner<3, 3>();
  const auto error = R.transpose() * R - decltype(R.eval())::Identity();
  if (error.cwiseAbs().maxCoeff() > tolerance) return false;
  if (R.determinant() < Scalar(0)) return false;
  const auto last_row = m.template bottomRows<1>();
  return std::abs(last_row(0)) <= tolerance &&
         std::abs(last_row(1)) <= tolerance &&
         std::abs(last_row(2)) <= tolerance &&
         std::abs(last_row(3) - Scalar(1)) <= tolerance;
}
}  // namespace

bool IsRigid(const Eigen::Matrix4f &m, float tolerance) {
  return IsRigidImpl(m, tolerance);
}

bool IsRigid(const Eigen::Matrix4d &m, double tolerance) {
  return IsRigidImpl(m, tolerance);
}

Eigen::Matrix3f Orthonormalize(const Eigen::Matrix3f &m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      m.cast<double>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) =
      (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return (svd.matrixU() * D * svd.matrixV().transpose()).cast<float>();
}

Eigen::Matrix3f OrthonormalizeNearRotation(const Eigen::Matrix3f &m) {
  const Eigen::Matrix3d r = m.cast<double>();
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d error = r.transpose() * r - identity;
  // Also a NaN: not near a rotation.
  if (!(error.cwiseAbs().maxCoeff() <= 1e-4) || !(r.determinant() > 0.0))
    return Orthonormalize(m);
  // Each step squares the distance from the polar factor: 1e-7 (float
  // rounding) becomes 1e-14, then below double's precision.
  Eigen::Matrix3d q = r * (1.5 * identity - 0.5 * r.transpose() * r);
  q = q * (1.5 * identity - 0.5 * q.transpose() * q);
  return q.cast<float>();
}

Transform3fA PoseFromMatrix(const Eigen::Matrix4f &m) {
  Transform3fA pose;
  pose.setIdentity();
  pose.linear() = Orthonormalize(m.topLeftCorner<3, 3>());
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

}  // namespace kinetrack
