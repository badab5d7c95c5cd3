// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace kinetrack {

PoseError ComputePoseError(const Transform3fA &estimate,
                           const Transform3fA &truth) {
  PoseError error;
  error.translation = (estimate.translation() - truth.translation()).norm();
  error.rotation = RotationAngle(
      Eigen::Matrix3f(estimate.linear().transpose() * truth.linear()));
  return error;
}

AxisErrors ComputeAxisErrors(const Transform3fA &estimate,
                             const Transform3fA &truth) {
  AxisErrors errors;
  errors.translation = estimate.translation() - truth.translation();
  const auto wrap = [](Eigen::Vector3f v) {
    for (int i = 0; i < 3; ++i)
      v[i] -= 2.0f * kPi * std::floor((v[i] + kPi) / (2.0f * kPi));
    return v;
  };
  const Eigen::Vector3f a =
      Eigen::Matrix3f(estimate.linear()).eulerAngles(0, 1, 2);
  const Eigen::Vector3f b =
      Eigen::Matrix3f(truth.linear()).eulerAngles(0, 1, 2);
  // Eigen keeps the first angle in [0, pi], so two nearby rotations can get
  // the two equivalent triples (a1, a2, a3) and (a1 + pi, pi - a2, a3 +
  // pi): the estimate's triple nearer the truth's is compared (M3T's
  // evaluator subtracts whichever Eigen returns, so it reports up to 180
  // degrees there).
  const Eigen::Vector3f direct = wrap(a - b);
  const Eigen::Vector3f flipped =
      wrap(Eigen::Vector3f(a.x() + kPi, kPi - a.y(), a.z() + kPi) - b);
  errors.euler = flipped.cwiseAbs().maxCoeff() < direct.cwiseAbs().maxCoeff()
                     ? flipped
                     : direct;
  return errors;
}

std::vector<Eigen::Vector3f> SubsamplePoints(
    const std::vector<Eigen::Vector3f> &points, int max_points) {
  KINETRACK_CHECK(max_points > 0, "max_points must be positive");
  if (static_cast<int>(points.size()) <= max_points) return points;
  std::vector<Eigen::Vector3f> subsampled;
  subsampled.reserve(max_points);
  const double stride = static_cast<double>(points.size()) / max_points;
  for (int i = 0; i < max_points; ++i)
    subsampled.push_back(points[static_cast<size_t>(i * stride)]);
  return subsampled;
}

float AverageDistance(const std::vector<Eigen::Vector3f> &points_f_body,
                      const Transform3fA &estimate, const Transform3fA &truth) {
  if (points_f_body.empty()) return 0.0f;
  double sum = 0.0;
  for (const Eigen::Vector3f &p : points_f_body)
    sum += (estimate * p - truth * p).norm();
  return static_cast<float>(sum / points_f_body.size());
}

namespace {

// Uniform grid over a point set for exact nearest-neighbour queries.
class PointGrid {
 public:
  explicit PointGrid(const std::vector<Eigen::Vector3f> &points)
      : points_(points) {
    for (const Eigen::Vector3f &p : points) box_.extend(p);
    const Eigen::Vector3f extent =
        box_.sizes().cwiseMax(Eigen::Vector3f::Constant(1e-6f));
    // About two points per cell.
    const float volume = extent.prod();
    cell_ = std::cbrt(2.0f * volume / static_cast<float>(points.size()));
    cell_ = std::max(cell_, extent.maxCoeff() / 64.0f);
    for (int k = 0; k < 3; ++k)
      dims_[k] = std::max(1, static_cast<int>(std::ceil(extent[k] / cell_)));
    starts_.assign(static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
    std::vector<int> cell_of(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      cell_of[i] = Flat(CellOf(points[i]));
      ++starts_[cell_of[i] + 1];
    }
    for (size_t c = 1; c < starts_.size(); ++c) starts_[c] += starts_[c - 1];
    order_.resize(points.size());
    std::vector<int> fill(starts_.begin(), starts_.end() - 1);
    for (size_t i = 0; i < points.size(); ++i)
      order_[fill[cell_of[i]]++] = static_cast<int>(i);
  }

  float ClosestDistance(const Eigen::Vector3f &query) const {
    // Outside the grid the ring bound below does not hold: search all.
    if (box_.exteriorDistance(query) > 0.0f) {
      float best = std::numeric_limits<float>::max();
      for (const Eigen::Vector3f &p : points_)
        best = std::min(best, (p - query).squaredNorm());
      return std::sqrt(best);
    }
    const Eigen::Vector3i center = CellOf(query);
    float best = std::numeric_limits<float>::max();
    const int max_ring = std::max({dims_[0], dims_[1], dims_[2]});
    for (int ring = 0; ring <= max_ring; ++ring) {
      // Points in ring r are at least (r - 1) cells away from the query.
      const float ring_bound = (ring - 1) * cell_;
      if (ring > 0 && ring_bound > 0.0f && ring_bound * ring_bound > best)
        break;
      for (int x = center.x() - ring; x <= center.x() + ring; ++x)
        for (int y = center.y() - ring; y <= center.y() + ring; ++y)
          for (int z = center.z() - ring; z <= center.z() + ring; ++z) {
            if (std::max({std::abs(x - center.x()), std::abs(y - center.y()),
                          std::abs(z - center.z())}) != ring)
              continue;
            if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] ||
                z >= dims_[2])
              continue;
            const int c = Flat(Eigen::Vector3i(x, y, z));
            for (int i = starts_[c]; i < starts_[c + 1]; ++i)
              best = std::min(best, (points_[order_[i]] - query).squaredNorm());
          }
    }
    return std::sqrt(best);
  }

 private:
  Eigen::Vector3i CellOf(const Eigen::Vector3f &p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<int>((p[k] - box_.min()[k]) / cell_), 0,
                        dims_[k] - 1);
    return c;
  }
  int Flat(const Eigen::Vector3i &c) const {
    return (c.x() * dims_[1] + c.y()) * dims_[2] + c.z();
  }

  const std::vector<Eigen::Vector3f> &points_;
  Eigen::AlignedBox3f box_;
  float cell_ = 1.0f;
  int dims_[3] = {1, 1, 1};
  std::vector<int> starts_, order_;
};

}  // namespace

float AverageDistanceSymmetric(
    const std::vector<Eigen::Vector3f> &points_f_body,
    const Transform3fA &estimate, const Transform3fA &truth) {
  if (points_f_body.empty()) return 0.0f;
  // Query in the truth's body frame: points moved by truth^-1 * estimate.
  const Transform3fA relative = truth.inverse() * estimate;
  const PointGrid grid(points_f_body);
  double sum = 0.0;
  for (const Eigen::Vector3f &p : points_f_body)
    sum += grid.ClosestDistance(relative * p);
  return static_cast<float>(sum / points_f_body.size());
}

AccuracyCurve ComputeAccuracyCurve(const std::vector<float> &errors,
                                   float max_threshold, int n_steps) {
  KINETRACK_CHECK(max_threshold > 0.0f && n_steps > 0,
                  "accuracy curve: max_threshold and n_steps must be positive");
  AccuracyCurve curve;
  std::vector<float> sorted(errors);
  std::sort(sorted.begin(), sorted.end());
  double area = 0.0;
  size_t below = 0;
  for (int step = 1; step <= n_steps; ++step) {
    const float threshold = max_threshold * step / n_steps;
    while (below < sorted.size() && sorted[below] <= threshold) ++below;
    const float fraction =
        sorted.empty() ? 0.0f : static_cast<float>(below) / sorted.size();
    curve.thresholds.push_back(threshold);
    curve.fractions.push_back(fraction);
    area += fraction;
  }
  curve.area = static_cast<float>(area / n_steps);
  return curve;
}

}  // namespace kinetrack
