// SPDX-License-Identifier: MIT
// Helpers shared by the test executables.
#ifndef KINETRACK_TESTS_SUPPORT_TEST_SUPPORT_H_
#define KINETRACK_TESTS_SUPPORT_TEST_SUPPORT_H_

#include <gtest/gtest.h>
#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/types.h>
#include <kinetrack/geometry/body.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack::testing {

/// Central differences of `objective` at the zero pose increment, step `h`
/// (the numeric gradient that modality tests compare with the analytic one).
inline Vector6f NumericGradient(
    const std::function<double(const Vector6f &)> &objective, double h) {
  Vector6f gradient;
  for (int i = 0; i < 6; ++i) {
    Vector6f e = Vector6f::Zero();
    e(i) = static_cast<float>(h);
    gradient(i) = static_cast<float>((objective(e) - objective(-e)) / (2 * h));
  }
  return gradient;
}

/// Central differences of an analytic `gradient` (evaluated at a pose
/// increment) at the zero increment, step `h`, symmetrised: the numeric
/// Hessian that modality tests compare with their Gauss-Newton one.
inline Matrix6f NumericHessianOfGradient(
    const std::function<Vector6f(const Vector6f &)> &gradient, float h) {
  Matrix6f hessian;
  for (int i = 0; i < 6; ++i) {
    Vector6f e = Vector6f::Zero();
    e(i) = h;
    hessian.col(i) = (gradient(e) - gradient(-e)) / (2 * h);
  }
  return 0.5f * (hessian + hessian.transpose());
}

/// NumericHessianOfGradient of `modality`'s gradient (correspondence
/// iteration `corr`, first optimization iteration) as `body` moves by pose
/// increments about `start`; leaves the body at `start`.
template <typename Modality>
Matrix6f NumericModalityHessian(Body &body, const Transform3fA &start,
                                Modality &modality, int corr, float h) {
  const Matrix6f hessian = NumericHessianOfGradient(
      [&](const Vector6f &theta) {
        body.set_body2world_pose(start * PoseIncrement(theta));
        modality.CalculateGradientAndHessian(0, corr, 0);
        return Vector6f(modality.gradient());
      },
      h);
  body.set_body2world_pose(start);
  return hessian;
}

/// A figure a test measured ("worst 0.21 deg, 0.8 mm"), printf-style. It is
/// recorded as a GoogleTest property of the test (figure_1, figure_2, ...:
/// in `--gtest_output=xml` reports) and printed only when the test fails,
/// or always with KINETRACK_TEST_FIGURES=1 in the environment.
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
void Figure(const char *format, ...);

/// A fresh, empty directory for the current test, under the build tree.
std::filesystem::path CreateTestDir();

/// Runs `generate` while holding an exclusive lock on `<path>.lock`, so that
/// test processes CTest runs in parallel build a shared cached dataset one
/// after the other (the later ones find it done) instead of at once.
void WithFileLock(const std::filesystem::path &path,
                  const std::function<void()> &generate);

void WriteTextFile(const std::filesystem::path &path, const std::string &text);

/// An axis-aligned box mesh centred at the origin (counterclockwise faces
/// seen from outside), written as OBJ.
void WriteBoxObj(const std::filesystem::path &path, float size_x, float size_y,
                 float size_z);

/// The metafile text of a 4x4 pose as !!opencv-matrix (row-major).
std::string PoseYaml(const Transform3fA &pose);

/// Expects rotation and translation of two poses to agree within tolerances.
::testing::AssertionResult PosesNear(const Transform3fA &expected,
                                     const Transform3fA &actual,
                                     float max_rotation_rad,
                                     float max_translation);

/// Expects `function` to throw kinetrack::Error whose message contains every
/// one of `fragments`; returns the message.
template <typename Function>
::testing::AssertionResult ThrowsErrorContaining(
    Function &&function, std::initializer_list<std::string> fragments);

std::string ReadFileToStringForTest(const std::filesystem::path &path);
/// Replaces the first `from` in `file` by `to` (a broken copy of a
/// dataset file); a failure (`from` not there) names `from`.
void ReplaceInFile(const std::filesystem::path &file, const std::string &from,
                   const std::string &to);

/// Directory of real meshes extracted from the Debian package
/// sweethome3d-furniture by scripts/extract_objects (a CTest fixture).
std::filesystem::path ObjectsDir();
/// The mesh of one of those objects: ObjectsDir()/name/name.obj.
std::filesystem::path ObjectMesh(const std::string &name);
/// A body named `name` of that mesh, with the Body defaults.
std::unique_ptr<Body> ObjectBody(const std::string &name);

/// Distorts ideal pinhole images of a camera with OpenCV's distortion
/// `coefficients` (k1 k2 p1 p2 [k3]): each distorted pixel samples the ideal
/// image where its ray goes. The inverse of kinetrack::Undistorter; maps are
/// computed once.
class LensDistorter {
 public:
  LensDistorter(const Intrinsics &intrinsics,
                const std::vector<double> &coefficients);
  cv::Mat Apply(const cv::Mat &ideal) const;

 private:
  cv::Mat map_x_, map_y_;
};

}  // namespace kinetrack::testing

#include "test_support_inl.h"

#endif  // KINETRACK_TESTS_SUPPORT_TEST_SUPPORT_H_
