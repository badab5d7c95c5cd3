// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>

#include <random>

namespace kinetrack {
namespace {

using Vector3d = Eigen::Vector3d;
using Matrix3d = Eigen::Matrix3d;

std::vector<Vector3d> TestRotationVectors() {
  std::mt19937 generator(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Vector3d> vectors = {
      Vector3d::Zero(), Vector3d(1e-6, -2e-6, 3e-6), Vector3d(0.3, -0.2, 0.1),
      Vector3d(0, 0, 3.0)};
  for (int i = 0; i < 20; ++i) {
    Vector3d v(normal(generator), normal(generator), normal(generator));
    vectors.push_back(v.normalized() *
                      std::uniform_real_distribution<>(0.0, 3.0)(generator));
  }
  return vectors;
}

TEST(Skew, MatchesCrossProduct) {
  const Vector3d a(1, -2, 3), b(-0.5, 4, 2);
  EXPECT_LT((Skew(a) * b - a.cross(b)).norm(), 1e-12);
  EXPECT_LT((Unskew(Skew(a)) - a).norm(), 1e-12);
}

TEST(ExpSO3, IsRotationAndMatchesAngleAxis) {
  for (const Vector3d &w : TestRotationVectors()) {
    const Matrix3d R = ExpSO3(w);
    EXPECT_LT((R.transpose() * R - Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    const Matrix3d expected =
        w.norm() > 0
            ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
            : Matrix3d::Identity();
    EXPECT_LT((R - expected).norm(), 1e-12) << w.transpose();
  }
}

TEST(ExpSO3, DerivativeAtZeroIsSkewOfGenerators) {
  // d/dh Exp(h e_i) at h = 0 is Skew(e_i): central finite differences.
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    const Vector3d e = Vector3d::Unit(i);
    const Matrix3d numeric =
        (ExpSO3<double>(h * e) - ExpSO3<double>(-h * e)) / (2 * h);
    EXPECT_LT((numeric - Skew(e)).norm(), 1e-8);
  }
}

TEST(LogSO3, InvertsExp) {
  for (const Vector3d &w : TestRotationVectors()) {
    const Vector3d recovered = LogSO3<double>(ExpSO3(w));
    EXPECT_LT((recovered - w).norm(), 1e-9) << w.transpose();
  }
}

TEST(RightJacobianSO3, MatchesFiniteDifferences) {
  // Exp(w + h e_i) = Exp(w) Exp(h Jr(w) e_i) + O(h^2)
  const double h = 1e-6;
  for (const Vector3d &w : TestRotationVectors()) {
    if (w.norm() > 3.0) continue;  // near pi the log is not smooth
    const Matrix3d Jr = RightJacobianSO3(w);
    const Matrix3d Jl = LeftJacobianSO3(w);
    for (int i = 0; i < 3; ++i) {
      const Vector3d e = Vector3d::Unit(i);
      const Matrix3d R0 = ExpSO3(w);
      const Vector3d right =
          LogSO3<double>(R0.transpose() * ExpSO3<double>(w + h * e)) / h;
      const Vector3d left =
          LogSO3<double>(ExpSO3<double>(w + h * e) * R0.transpose()) / h;
      EXPECT_LT((right - Jr.col(i)).norm(), 1e-5) << w.transpose();
      EXPECT_LT((left - Jl.col(i)).norm(), 1e-5) << w.transpose();
    }
  }
}

TEST(ExpSE3, LogInvertsExpAndMatchesMatrixExponential) {
  std::mt19937 generator(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix<double, 6, 1> xi;
    for (int i = 0; i < 6; ++i)
      xi(i) = uniform(generator) * (i < 3 ? 2.0 : 0.5);
    const auto pose = ExpSE3(xi);
    EXPECT_LT((LogSE3(pose) - xi).norm(), 1e-9);
    // Matrix exponential of the twist by a truncated power series.
    Eigen::Matrix4d twist = Eigen::Matrix4d::Zero();
    twist.topLeftCorner<3, 3>() = Skew<double>(xi.head<3>());
    twist.topRightCorner<3, 1>() = xi.tail<3>();
    Eigen::Matrix4d series = Eigen::Matrix4d::Identity(),
                    term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * twist / k;
      series += term;
    }
    EXPECT_LT((series - pose.matrix()).norm(), 1e-9);
  }
}

TEST(PoseIncrement, TranslatesThenRotatesInBodyFrame) {
  Eigen::Matrix<float, 6, 1> theta;
  theta << 0.0f, 0.0f, kPi / 2, 0.1f, 0.0f, 0.0f;
  const Transform3fA increment = PoseIncrement(theta);
  // The body-frame point (1, 0, 0) rotates about z to (0, 1, 0), then shifts.
  const Eigen::Vector3f moved = increment * Eigen::Vector3f(1, 0, 0);
  EXPECT_LT((moved - Eigen::Vector3f(0.1f, 1.0f, 0.0f)).norm(), 1e-6f);
}

TEST(RotationAngle, AccurateForSmallAndLargeAngles) {
  for (double angle : {1e-5, 1e-3, 0.1, 1.0, 2.0, 3.1}) {
    const Matrix3d R = Eigen::AngleAxisd(angle, Vector3d(1, 2, 3).normalized())
                           .toRotationMatrix();
    EXPECT_NEAR(RotationAngle<double>(R), angle, 1e-9 + 1e-9 * angle);
  }
  Transform3fA a = Transform3fA::Identity(), b = Transform3fA::Identity();
  b.rotate(Eigen::AngleAxisf(0.2f, Eigen::Vector3f::UnitY()));
  b.translation() << 0.3f, 0.f, 0.4f;
  EXPECT_NEAR(RotationDifference(a, b), 0.2f, 1e-6f);
  EXPECT_NEAR(TranslationDifference(a, b), 0.5f, 1e-6f);
}

TEST(IsRigid, RejectsScaleShearReflectionAndBadLastRow) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  EXPECT_TRUE(IsRigid(m));
  m(0, 0) = 2.0f;
  EXPECT_FALSE(IsRigid(m));
  m = Eigen::Matrix4f::Identity();
  m(0, 1) = 0.1f;
  EXPECT_FALSE(IsRigid(m));
  m = Eigen::Matrix4f::Identity();
  m(2, 2) = -1.0f;
  EXPECT_FALSE(IsRigid(m));
  m = Eigen::Matrix4f::Identity();
  m(3, 0) = 1.0f;
  EXPECT_FALSE(IsRigid(m));
  m = Eigen::Matrix4f::Identity();
  m(1, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(IsRigid(m));
}

TEST(Orthonormalize, ReturnsNearestRotation) {
  Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.7f, Eigen::Vector3f(0, 1, 1).normalized())
          .toRotationMatrix();
  Eigen::Matrix3f noisy = R;
  noisy(0, 1) += 1e-4f;
  const Eigen::Matrix3f fixed = Orthonormalize(noisy);
  EXPECT_LT((fixed.transpose() * fixed - Eigen::Matrix3f::Identity()).norm(),
            1e-6f);
  EXPECT_LT((fixed - R).norm(), 2e-4f);
}

TEST(Orthonormalize, TheNearRotationFormAgreesWithTheSvd) {
  std::mt19937 random(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  float worst = 0.0f;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3f axis =
        Eigen::Vector3f(normal(random), normal(random), normal(random))
            .normalized();
    Eigen::Matrix3f m =
        Eigen::AngleAxisf(3.0f * normal(random), axis).toRotationMatrix();
    // As an update step leaves a pose (rounding), up to the form's limit.
    const float size = trial % 2 ? 1e-7f : 3e-5f;
    for (int i = 0; i < 9; ++i) m(i) += size * normal(random);
    const Eigen::Matrix3f svd = Orthonormalize(m);
    const Eigen::Matrix3f fast = OrthonormalizeNearRotation(m);
    worst = std::max(worst, (fast - svd).cwiseAbs().maxCoeff());
    ASSERT_LT((fast - svd).cwiseAbs().maxCoeff(), 2e-7f) << "trial " << trial;
    ASSERT_LT((fast.transpose() * fast - Eigen::Matrix3f::Identity())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-6f);
  }
  RecordProperty("worst_difference", std::to_string(worst));
  // Far from a rotation, or a reflection: the SVD's answer.
  Eigen::Matrix3f far = Eigen::Matrix3f::Identity();
  far(0, 1) = 0.3f;
  EXPECT_EQ(OrthonormalizeNearRotation(far), Orthonormalize(far));
  const Eigen::Matrix3f reflection = Eigen::Vector3f(1, 1, -1).asDiagonal();
  EXPECT_EQ(OrthonormalizeNearRotation(reflection), Orthonormalize(reflection));
}

}  // namespace
}  // namespace kinetrack
