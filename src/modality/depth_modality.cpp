// SPDX-License-Identifier: MIT
// Point-to-plane likelihood (ICG, Stoiber et al., CVPR 2022): for a model
// point p with normal n and its measured correspondence c (body frame),
// epsilon = n . (p - c); a pose increment theta changes epsilon by
// [c x n; n] . theta to first order.
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/modality/depth_modality.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "depth_kernels.h"
#include "modality_internal.h"
#include "visualization.h"

namespace kinetrack {
namespace {

using internal::kMaxOcclusionStrides;
using internal::MakeWindow;
using internal::Require;
using internal::RoundToInt;
using internal::ValueForIteration;
using Window = internal::PixelWindow;

}  // namespace

void DepthModalityOptions::Validate() const {
  Require(n_points_max >= 1 && n_points_max <= 100000, "n_points_max",
          "must be in 1..100000, got " + std::to_string(n_points_max));
  Require(stride_length > 0.0f, "stride_length", "must be > 0 metres");
  Require(!considered_distances.empty(), "considered_distances",
          "needs at least one value");
  for (float d : considered_distances)
    Require(d > 0.0f, "considered_distances",
            "every distance must be > 0 metres");
  Require(!standard_deviations.empty(), "standard_deviations",
          "needs at least one value");
  for (float s : standard_deviations)
    Require(s > 0.0f, "standard_deviations",
            "every standard deviation must be > 0 metres");
  occlusion.Validate();
  internal::RequireOcclusionHandling(measured_depth_offset_radius,
                                     modeled_depth_offset_radius,
                                     n_unoccluded_iterations);
  Require(min_n_unoccluded_points >= 0, "min_n_unoccluded_points",
          "must be >= 0");
  visualization.Validate();
}

DepthModality::DepthModality(std::string name, const Body &body,
                             const DepthCamera &depth_camera,
                             const DepthModel &depth_model,
                             const Options &options, const Extras &extras)
    : Modality(std::move(name), body),
      depth_camera_(&depth_camera),
      depth_model_(&depth_model),
      options_(options),
      extras_(extras) {
  options_.Validate();
  const std::string who = "depth modality '" + this->name() + "'";
  if (&depth_model.body() != &body)
    throw Error(who + ": its depth model '" + depth_model.name() +
                "' belongs to body '" + depth_model.body().name() + "', not '" +
                body.name() + "'");
  if (extras_.model_occlusions)
    extras_.model_occlusions->RequireReferencedBody(body, who,
                                                    "occlusion renderer");
  if (extras_.silhouette_checking) {
    // Either id type serves: silhouette checking reads body ids from the
    // renderer's visibility buffer (IsOnSilhouette), whatever it draws.
    extras_.silhouette_checking->RequireReferencedBody(body, who,
                                                       "silhouette renderer");
  }
  for (int i = 0; i < depth_model.n_views(); ++i)
    max_surface_area_ =
        std::max(max_surface_area_, depth_model.surface_area(i));
  points_.reserve(options_.n_points_max);
  point_valid_.reserve(options_.n_points_max);
}

std::vector<Renderer *> DepthModality::correspondence_renderers() const {
  std::vector<Renderer *> renderers;
  if (extras_.model_occlusions) renderers.push_back(extras_.model_occlusions);
  if (extras_.silhouette_checking)
    renderers.push_back(extras_.silhouette_checking);
  return renderers;
}

void DepthModality::UpdatePoseVariables() {
  body2camera_pose_ =
      depth_camera_->world2camera_pose() * body().body2world_pose();
}

const DepthModel::View &DepthModality::DecodedView() {
  if (decoded_view_index_ != view_index_) {
    depth_model_->DecodeView(view_index_, &view_);
    decoded_view_index_ = view_index_;
  }
  return view_;
}

int DepthModality::NumberOfPoints(const DepthModel::View &view) const {
  int n = options_.n_points_max;
  if (options_.use_adaptive_coverage) {
    const float reference = options_.reference_surface_area > 0.0f
                                ? options_.reference_surface_area
                                : max_surface_area_;
    if (reference > 0.0f)
      n = static_cast<int>(options_.n_points_max *
                           std::min(1.0f, view.surface_area / reference));
  }
  return std::min(n, static_cast<int>(view.data_points.size()));
}

void DepthModality::StartModality(int iteration, int /*corr_iteration*/) {
  first_iteration_ = iteration;
  view_index_ = -1;
  quality_ = -1.0f;
}

bool DepthModality::IsOnSilhouette(
    const internal::RenderedBodyProjector &projector,
    const Eigen::Vector3f &center_f_body) const {
  float u, v, depth;
  if (!projector.Project(center_f_body, &u, &v, &depth)) return true;
  const FocusedSilhouetteRenderer &renderer = *extras_.silhouette_checking;
  return renderer.Id(Eigen::Vector2f(u, v), IDType::kBody) == body().body_id();
}

bool DepthModality::IsUnoccludedMeasured(float u, float v, float depth,
                                         float depth_offset) const {
  const Intrinsics &k = depth_camera_->intrinsics();
  float diameter = 2.0f * options_.occlusion.measured_occlusion_radius * k.f_u;
  if (!options_.use_depth_scaling) diameter /= depth;
  const Window w =
      MakeWindow(u, v, diameter, kMaxOcclusionStrides, k.width, k.height);
  float threshold = options_.occlusion.measured_occlusion_threshold;
  if (options_.use_depth_scaling) threshold *= depth;
  const float min_allowed =
      (depth - depth_offset - threshold) / depth_camera_->depth_scale();
  if (min_allowed <= 0.0f) return true;
  return !internal::AnyDepthBelow(depth_camera_->image(), w, min_allowed);
}

bool DepthModality::IsUnoccludedModeled(
    const internal::RenderedBodyProjector &projector,
    const Eigen::Vector3f &center_f_body, float depth_offset) const {
  float u, v, depth;
  if (!projector.Project(center_f_body, &u, &v, &depth)) return true;
  const FocusedRenderer &renderer = *extras_.model_occlusions;
  const VisibilityBuffer &buffer = renderer.buffer();
  if (buffer.Empty()) return true;
  float meter_to_pixel = renderer.camera_intrinsics().f_u * renderer.scale();
  if (!options_.use_depth_scaling) meter_to_pixel /= depth;
  const Eigen::Vector2f center =
      renderer.CameraToRendered(Eigen::Vector2f(u, v));
  const Window w = MakeWindow(
      center.x(), center.y(),
      2.0f * options_.occlusion.modeled_occlusion_radius * meter_to_pixel,
      kMaxOcclusionStrides, buffer.width, buffer.height);
  const float max_inverse_depth = internal::MaxInverseDepth(buffer, w);
  if (max_inverse_depth <= 0.0f) return true;
  float threshold = options_.occlusion.modeled_occlusion_threshold;
  if (options_.use_depth_scaling) threshold *= depth;
  return 1.0f / max_inverse_depth > depth - depth_offset - threshold;
}

bool DepthModality::FindCorrespondence(const Eigen::Vector3f &center_f_camera,
                                       float u, float v,
                                       Eigen::Vector3f *correspondence) const {
  const Intrinsics &k = depth_camera_->intrinsics();
  const float depth = center_f_camera.z();
  float considered = considered_distance_;
  if (options_.use_depth_scaling) considered *= depth;
  const int max_strides = std::max(
      1,
      static_cast<int>(considered_distance_ / options_.stride_length + 0.5f));
  const Window w = MakeWindow(u, v, 2.0f * considered * k.f_u / depth,
                              max_strides, k.width, k.height);
  return internal::NearestMeasuredPoint(
      depth_camera_->image(), k, depth_camera_->depth_scale(), w,
      center_f_camera, considered, correspondence);
}

void DepthModality::CalculateCorrespondences(int iteration,
                                             int corr_iteration) {
  UpdatePoseVariables();
  considered_distance_ =
      ValueForIteration(options_.considered_distances, corr_iteration);
  standard_deviation_ =
      ValueForIteration(options_.standard_deviations, corr_iteration);
  if (depth_camera_->image().empty()) {  // the camera has no image yet
    points_.clear();
    n_points_in_image_ = 0;
    return;
  }
  const Intrinsics &k = depth_camera_->intrinsics();
  view_index_ = depth_model_->ClosestViewIndex(body2camera_pose_, view_index_);
  const DepthModel::View &view = DecodedView();
  const int n_points = NumberOfPoints(view);
  const bool silhouette =
      extras_.silhouette_checking &&
      extras_.silhouette_checking->IsBodyVisible(body().name());
  const bool model_visible =
      extras_.model_occlusions &&
      extras_.model_occlusions->IsBodyVisible(body().name());
  // Renders are looked up where they drew the model point (see
  // RenderedBodyProjector).
  const internal::RenderedBodyProjector silhouette_projector(
      silhouette ? extras_.silhouette_checking : nullptr, body());
  const internal::RenderedBodyProjector model_projector(
      model_visible ? extras_.model_occlusions : nullptr, body());
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool handle_occlusions =
        attempt == 0 && !occlusion_handling_suspended_ &&
        iteration - first_iteration_ >= options_.n_unoccluded_iterations;
    n_points_in_image_ = 0;
    points_.resize(n_points);
    point_valid_.assign(n_points, 0);
    for (int i = 0; i < n_points; ++i) {
      const DepthModel::DataPoint &model_point = view.data_points[i];
      const Eigen::Vector3f center =
          body2camera_pose_ * model_point.center_f_body;
      const float depth = center.z();
      if (!(depth > 0.0f)) continue;
      const float u = center.x() * k.f_u / depth + k.pp_x;
      const float v = center.y() * k.f_v / depth + k.pp_y;
      const int iu = RoundToInt(u), iv = RoundToInt(v);
      if (iu < 0 || iv < 0 || iu >= k.width || iv >= k.height) continue;
      if (!IsOnSilhouette(silhouette_projector, model_point.center_f_body))
        continue;
      ++n_points_in_image_;
      const float scaling = options_.use_depth_scaling ? depth : 1.0f;
      if (handle_occlusions && options_.measure_occlusions &&
          !IsUnoccludedMeasured(
              u, v, depth,
              depth_model_->DepthOffset(
                  view, i, options_.measured_depth_offset_radius * scaling)))
        continue;
      if (handle_occlusions && model_projector.valid() &&
          !IsUnoccludedModeled(
              model_projector, model_point.center_f_body,
              depth_model_->DepthOffset(
                  view, i, options_.modeled_depth_offset_radius * scaling)))
        continue;
      Point &point = points_[i];
      if (!FindCorrespondence(center, u, v, &point.correspondence_f_camera))
        continue;
      point.center_f_body = model_point.center_f_body;
      point.normal_f_body = model_point.normal_f_body;
      point_valid_[i] = 1;
    }
    int n_valid = 0;
    for (int i = 0; i < n_points; ++i)
      if (point_valid_[i]) {
        if (n_valid != i) points_[n_valid] = points_[i];
        ++n_valid;
      }
    points_.resize(n_valid);
    if (n_valid >= options_.min_n_unoccluded_points || !handle_occlusions)
      break;
  }
}

void DepthModality::CalculateGradientAndHessian(int /*iteration*/,
                                                int /*corr_iteration*/,
                                                int /*opt_iteration*/) {
  UpdatePoseVariables();
  const Transform3fA camera2body = body2camera_pose_.inverse();
  Vector6f gradient = Vector6f::Zero();
  Matrix6f hessian = Matrix6f::Zero();
  for (const Point &point : points_) {
    const Eigen::Vector3f correspondence =
        camera2body * point.correspondence_f_camera;
    const float epsilon =
        point.normal_f_body.dot(point.center_f_body - correspondence);
    // The measurement noise grows with the measured depth.
    const float weight =
        1.0f / (standard_deviation_ * point.correspondence_f_camera.z());
    Vector6f jacobian;
    jacobian.head<3>() = Cross(correspondence, point.normal_f_body);
    jacobian.tail<3>() = point.normal_f_body;
    gradient -= (weight * weight * epsilon) * jacobian;
    hessian.noalias() -= (weight * weight) * jacobian * jacobian.transpose();
  }
  gradient_ = gradient;
  hessian_ = hessian;
}

float DepthModality::CalculateQuality() const {
  constexpr float kInlierDistance = 0.01f;  // m
  constexpr float kFullCoveragePoints = 30.0f;
  if (n_points_in_image_ <= 0) return 0.0f;
  const Transform3fA camera2body =
      (depth_camera_->world2camera_pose() * body().body2world_pose()).inverse();
  int n_inliers = 0;
  for (const Point &point : points_)
    if (std::abs(point.normal_f_body.dot(
            point.center_f_body -
            camera2body * point.correspondence_f_camera)) < kInlierDistance)
      ++n_inliers;
  const float fraction = static_cast<float>(n_inliers) / n_points_in_image_;
  return std::min(1.0f, fraction) *
         std::min(1.0f, n_points_in_image_ / kFullCoveragePoints);
}

void DepthModality::CalculateResults(int /*iteration*/) {
  quality_ = CalculateQuality();
}

float DepthModality::LogLikelihood(int corr_iteration) const {
  const float sigma =
      ValueForIteration(options_.standard_deviations, corr_iteration);
  const Transform3fA camera2body =
      (depth_camera_->world2camera_pose() * body().body2world_pose()).inverse();
  float sum = 0.0f;
  for (const Point &point : points_) {
    const float epsilon = point.normal_f_body.dot(
        point.center_f_body - camera2body * point.correspondence_f_camera);
    sum -= 0.5f * Square(epsilon / (sigma * point.correspondence_f_camera.z()));
  }
  return sum;
}

float DepthModality::MedianResidual() const {
  if (points_.empty()) return 0.0f;
  const Transform3fA camera2body = body2camera_pose_.inverse();
  std::vector<float> residuals;
  residuals.reserve(points_.size());
  for (const Point &point : points_)
    residuals.push_back(std::abs(point.normal_f_body.dot(
        point.center_f_body - camera2body * point.correspondence_f_camera)));
  std::nth_element(residuals.begin(), residuals.begin() + residuals.size() / 2,
                   residuals.end());
  return residuals[residuals.size() / 2];
}

cv::Mat DepthModality::DrawPoints(bool correspondences) const {
  cv::Mat image;
  cv::cvtColor(
      depth_camera_->NormalizedDepthImage(options_.visualization_min_depth,
                                          options_.visualization_max_depth),
      image, cv::COLOR_GRAY2BGR);
  const Intrinsics &k = depth_camera_->intrinsics();
  auto project = [&](const Eigen::Vector3f &p) {
    return cv::Point2f(p.x() * k.f_u / p.z() + k.pp_x,
                       p.y() * k.f_v / p.z() + k.pp_y);
  };
  for (const Point &point : points_) {
    const cv::Point2f model = project(body2camera_pose_ * point.center_f_body);
    if (correspondences) {
      const cv::Point2f measured = project(point.correspondence_f_camera);
      cv::line(image, model, measured, cv::Scalar(179, 63, 61), 1);
      cv::circle(image, measured, 1, cv::Scalar(234, 184, 24), cv::FILLED);
    }
    cv::circle(image, model, 1, cv::Scalar(0, 117, 187), cv::FILLED);
  }
  return image;
}

void DepthModality::VisualizeCorrespondences(int save_index) {
  const auto &v = options_.visualization;
  if (options_.visualize_correspondences_correspondence)
    internal::ShowOrSaveImage(v, name() + "_correspondences_correspondence",
                              save_index, DrawPoints(true));
  if (options_.visualize_points_correspondence)
    internal::ShowOrSaveImage(v, name() + "_depth_image_correspondence",
                              save_index, DrawPoints(false));
  if (options_.visualize_points_depth_rendering_correspondence &&
      extras_.model_occlusions)
    internal::ShowOrSaveImage(v, name() + "_depth_rendering_correspondence",
                              save_index,
                              extras_.model_occlusions->NormalizedDepthImage(
                                  options_.visualization_min_depth,
                                  options_.visualization_max_depth));
  if (options_.visualize_points_silhouette_rendering_correspondence &&
      extras_.silhouette_checking)
    internal::ShowOrSaveImage(
        v, name() + "_silhouette_rendering_correspondence", save_index,
        extras_.silhouette_checking->focused_silhouette_image() * 40);
}

void DepthModality::VisualizeOptimization(int save_index) {
  if (options_.visualize_points_optimization)
    internal::ShowOrSaveImage(options_.visualization,
                              name() + "_depth_image_optimization", save_index,
                              DrawPoints(false));
}

void DepthModality::VisualizeResults(int save_index) {
  if (options_.visualize_points_result)
    internal::ShowOrSaveImage(options_.visualization,
                              name() + "_depth_image_result", save_index,
                              DrawPoints(false));
}

}  // namespace kinetrack
