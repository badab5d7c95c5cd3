// SPDX-License-Identifier: MIT
// Pieces the modalities share (private): option checks, per-iteration
// parameters and the sampled windows of M3T's occlusion tests.
#ifndef KINETRACK_SRC_MODALITY_MODALITY_INTERNAL_H_
#define KINETRACK_SRC_MODALITY_MODALITY_INTERNAL_H_

#include <kinetrack/core/error.h>
#include <kinetrack/render/raster.h>
#include <kinetrack/render/renderer.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

namespace kinetrack::internal {

/// The nearest integer (halves round up), as std::lround but without its
/// library call, which showed in profiles of the per-pixel loops.
inline int RoundToInt(float x) {
  const float y = x + 0.5f;
  const int i = static_cast<int>(y);
  return i - (y < static_cast<float>(i) ? 1 : 0);
}

/// Samples per side of an occlusion window (M3T's kMaxNOcclusionStrides).
constexpr int kMaxOcclusionStrides = 5;

/// Throws Error(reason) naming `key` unless `condition` holds.
inline void Require(bool condition, const char *key,
                    const std::string &reason) {
  if (!condition) throw Error(reason, {}, key);
}

/// Every value must be a finite distance >= 0 (occlusion radii and
/// thresholds, in metres).
inline void RequireDistances(
    std::initializer_list<std::pair<float, const char *>> values) {
  for (const auto &[value, key] : values)
    Require(std::isfinite(value) && value >= 0.0f, key,
            "must be a distance >= 0 in metres");
}

/// The occlusion keys the region and depth modalities add to
/// OcclusionOptions: the depth offset radii and the iterations without
/// occlusion handling.
inline void RequireOcclusionHandling(float measured_depth_offset_radius,
                                     float modeled_depth_offset_radius,
                                     int n_unoccluded_iterations) {
  RequireDistances(
      {{measured_depth_offset_radius, "measured_depth_offset_radius"},
       {modeled_depth_offset_radius, "modeled_depth_offset_radius"}});
  Require(n_unoccluded_iterations >= 0, "n_unoccluded_iterations",
          "must be >= 0");
}

/// The parameter of correspondence iteration `iteration`: the last one for
/// all iterations beyond the list (M3T's scales, standard_deviations, ...).
template <typename T>
T ValueForIteration(const std::vector<T> &values, int iteration) {
  return values[std::min<size_t>(static_cast<size_t>(std::max(iteration, 0)),
                                 values.size() - 1)];
}

/// A square window of about `diameter` pixels around (u, v), sampled with
/// at most `max_strides` steps per side, clamped to a width x height image.
struct PixelWindow {
  int u_min, u_max, v_min, v_max, stride;
};

inline PixelWindow MakeWindow(float u, float v, float diameter, int max_strides,
                              int width, int height) {
  PixelWindow w;
  w.stride = static_cast<int>(diameter / max_strides + 1.0f);
  const int rounded = static_cast<int>(diameter / w.stride + 0.5f) * w.stride;
  w.u_min = RoundToInt(u - 0.5f * rounded);
  w.v_min = RoundToInt(v - 0.5f * rounded);
  w.u_max = std::min(w.u_min + rounded, width - 1);
  w.v_max = std::min(w.v_min + rounded, height - 1);
  w.u_min = std::max(w.u_min, 0);
  w.v_min = std::max(w.v_min, 0);
  return w;
}

/// True if a sampled pixel of the uint16 depth image measures something
/// (value > 0) nearer than `min_allowed` (in the image's units).
inline bool AnyDepthBelow(const cv::Mat &depth_image, const PixelWindow &w,
                          float min_allowed) {
  if (depth_image.empty()) return false;  // nothing measured yet
  for (int y = w.v_min; y <= w.v_max; y += w.stride) {
    const uint16_t *row = depth_image.ptr<uint16_t>(y);
    for (int x = w.u_min; x <= w.u_max; x += w.stride)
      if (row[x] > 0 && row[x] < min_allowed) return true;
  }
  return false;
}

/// The nearest rendered surface among the sampled pixels, as inverse depth
/// (0: nothing rendered there).
inline float MaxInverseDepth(const VisibilityBuffer &buffer,
                             const PixelWindow &w) {
  float max_inverse_depth = 0.0f;
  for (int y = w.v_min; y <= w.v_max; y += w.stride)
    for (int x = w.u_min; x <= w.u_max; x += w.stride)
      max_inverse_depth =
          std::max(max_inverse_depth, buffer.inverse_depth[buffer.Index(x, y)]);
  return max_inverse_depth;
}

/// A body's points where the last render of a renderer drew them: the
/// camera pixel and depth at the body's pose of that render. Renderers skip
/// renders while their content only moves along with the tracked body, so
/// modalities look up renders this way rather than at the current pose.
class RenderedBodyProjector {
 public:
  /// Invalid (Project() false) without a renderer or if the body was not
  /// rendered.
  RenderedBodyProjector(const Renderer *renderer, const Body &body) {
    const Transform3fA *pose =
        renderer ? renderer->RenderedBody2CameraPose(body) : nullptr;
    if (!pose) return;
    body2camera_pose_ = *pose;
    intrinsics_ = renderer->camera_intrinsics();
    valid_ = true;
  }
  bool valid() const { return valid_; }
  /// False if invalid or the point lies behind the camera.
  bool Project(const Eigen::Vector3f &point_f_body, float *u, float *v,
               float *depth) const {
    if (!valid_) return false;
    const Eigen::Vector3f p = body2camera_pose_ * point_f_body;
    if (!(p.z() > 0.0f)) return false;
    *u = p.x() * intrinsics_.f_u / p.z() + intrinsics_.pp_x;
    *v = p.y() * intrinsics_.f_v / p.z() + intrinsics_.pp_y;
    *depth = p.z();
    return true;
  }
  /// The image direction of a body-frame direction (normalized; zero if it
  /// points along the viewing axis).
  Eigen::Vector2f ImageDirection(
      const Eigen::Vector3f &direction_f_body) const {
    const Eigen::Vector2f d =
        (body2camera_pose_.linear() * direction_f_body).head<2>();
    const float norm = d.norm();
    return norm > 1e-6f ? Eigen::Vector2f(d / norm) : Eigen::Vector2f::Zero();
  }

 private:
  Transform3fA body2camera_pose_ = Transform3fA::Identity();
  Intrinsics intrinsics_;
  bool valid_ = false;
};

/// The noise of a BGR image in grey levels (standard deviation), robust to
/// edges and texture where they are a minority of the image;
/// `samples` is scratch memory.
float EstimateImageNoise(const cv::Mat &image, std::vector<float> *samples);

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODALITY_MODALITY_INTERNAL_H_
