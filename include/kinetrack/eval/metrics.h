// SPDX-License-Identifier: MIT
// Pose-error metrics shared by the evaluators: translation and rotation
// errors (the RBOT protocol), ADD and ADD-S (average, and average closest,
// model-point distances, Hinterstoisser et al. 2012), and accuracy curves
// with their area under the curve (as reported for YCB-Video and OPT).
#ifndef KINETRACK_EVAL_METRICS_H_
#define KINETRACK_EVAL_METRICS_H_

#include <kinetrack/core/types.h>

#include <cstdint>
#include <vector>

namespace kinetrack {

struct PoseError {
  float translation = 0.0f;  ///< m, distance between the body origins
  float rotation = 0.0f;     ///< rad, angle of the relative rotation
};

/// Errors of `estimate` against `truth` (both body2camera or both
/// body2world).
PoseError ComputePoseError(const Transform3fA &estimate,
                           const Transform3fA &truth);

/// Errors per axis, as the Choi dataset's tables report them (and M3T's
/// Choi evaluator computes them): the translation error along each camera
/// axis (estimate minus truth, m) and the difference of the x-y-z Euler
/// angles (Eigen's eulerAngles(0, 1, 2) of each rotation, estimate minus
/// truth, rad), wrapped into [-pi, pi), of the estimate's two equivalent
/// x-y-z triples the one nearer the truth's.
struct AxisErrors {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  Eigen::Vector3f euler = Eigen::Vector3f::Zero();
};
AxisErrors ComputeAxisErrors(const Transform3fA &estimate,
                             const Transform3fA &truth);

/// The RBOT success criterion: translation error below
/// `max_translation` (m) and rotation error below `max_rotation` (rad).
struct SuccessCriterion {
  float max_translation = 0.05f;
  float max_rotation = 0.0872664626f;  ///< 5 degrees
  bool operator()(const PoseError &error) const {
    return error.translation < max_translation && error.rotation < max_rotation;
  }
};

/// At most `max_points` of `points`, evenly strided (deterministic).
std::vector<Eigen::Vector3f> SubsamplePoints(
    const std::vector<Eigen::Vector3f> &points, int max_points);

/// ADD: mean distance between corresponding model points (body frame)
/// transformed by `estimate` and by `truth`. m.
float AverageDistance(const std::vector<Eigen::Vector3f> &points_f_body,
                      const Transform3fA &estimate, const Transform3fA &truth);

/// ADD-S: mean distance from each point under `estimate` to the closest
/// point under `truth` (for symmetric objects). m. Exact nearest neighbours
/// through a uniform grid, so thousands of points cost milliseconds.
float AverageDistanceSymmetric(
    const std::vector<Eigen::Vector3f> &points_f_body,
    const Transform3fA &estimate, const Transform3fA &truth);

/// Fraction of errors at or below each threshold in (0, max_threshold],
/// and the normalized area under that curve (1 = every error is zero).
struct AccuracyCurve {
  std::vector<float> thresholds;
  std::vector<float> fractions;
  float area = 0.0f;
};
AccuracyCurve ComputeAccuracyCurve(const std::vector<float> &errors,
                                   float max_threshold, int n_steps = 1000);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_METRICS_H_
