// SPDX-License-Identifier: MIT
// Notation: a correspondence line is sampled along the major axis of its
// image normal with `scale` pixels per segment; positions along the line are
// measured in segments from the line's midpoint, outwards positive. The
// likelihood models the contour position on each line (SRT3D, Stoiber et al.,
// IJCV 2022).
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/modality/region_modality.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "modality_internal.h"
#include "region_kernels.h"
#include "visualization.h"

namespace kinetrack {
namespace {

using internal::kMaxOcclusionStrides;
using internal::MakeWindow;
using internal::Require;
using internal::RoundToInt;
using internal::ValueForIteration;

constexpr int kRegionStrides = 5;  // samples per side for region checking
constexpr float kRegionOffset =
    2.0f;  // focused pixels skipped next to the contour

}  // namespace

void RegionModalityOptions::Validate() const {
  Require(n_lines_max >= 1 && n_lines_max <= 100000, "n_lines_max",
          "must be in 1..100000, got " + std::to_string(n_lines_max));
  Require(min_continuous_distance >= 0.0f, "min_continuous_distance",
          "must be >= 0");
  Require(function_length >= 2 &&
              function_length <= RegionModality::kMaxFunctionLength,
          "function_length",
          "must be in 2.." +
              std::to_string(RegionModality::kMaxFunctionLength) + ", got " +
              std::to_string(function_length));
  Require(distribution_length >= 3 &&
              distribution_length <= RegionModality::kMaxDistributionLength,
          "distribution_length",
          "must be in 3.." +
              std::to_string(RegionModality::kMaxDistributionLength) +
              ", got " + std::to_string(distribution_length));
  Require(function_amplitude > 0.0f && function_amplitude < 0.5f,
          "function_amplitude",
          "must be in (0, 0.5), got " + std::to_string(function_amplitude));
  Require(function_slope >= 0.0f, "function_slope", "must be >= 0");
  Require(learning_rate > 0.0f, "learning_rate", "must be > 0");
  Require(n_global_iterations >= 0, "n_global_iterations", "must be >= 0");
  Require(!scales.empty(), "scales", "needs at least one scale");
  for (int scale : scales)
    Require(scale >= 1 && scale <= 64, "scales",
            "every scale must be in 1..64 pixels per segment, got " +
                std::to_string(scale));
  Require(!standard_deviations.empty(), "standard_deviations",
          "needs at least one value");
  for (float s : standard_deviations)
    Require(s > 0.0f, "standard_deviations",
            "every standard deviation must be > 0 pixels");
  ColorHistograms::Options histogram{n_histogram_bins, learning_rate_f,
                                     learning_rate_b};
  try {
    histogram.Validate();
  } catch (const Error &error) {
    const std::string key =
        error.key() == "n_bins" ? "n_histogram_bins" : error.key();
    throw Error(error.reason(), {}, key);
  }
  Require(unconsidered_line_length >= 0.0f, "unconsidered_line_length",
          "must be >= 0");
  Require(max_considered_line_length > 0.0f, "max_considered_line_length",
          "must be > 0");
  occlusion.Validate();
  internal::RequireOcclusionHandling(measured_depth_offset_radius,
                                     modeled_depth_offset_radius,
                                     n_unoccluded_iterations);
  Require(min_n_unoccluded_lines >= 0, "min_n_unoccluded_lines",
          "must be >= 0");
  visualization.Validate();
}

RegionModality::RegionModality(std::string name, const Body &body,
                               const ColorCamera &color_camera,
                               const RegionModel &region_model,
                               const Options &options, const Extras &extras)
    : Modality(std::move(name), body),
      color_camera_(&color_camera),
      region_model_(&region_model),
      options_(options),
      extras_(extras) {
  options_.Validate();
  const std::string who = "region modality '" + this->name() + "'";
  // A region model of another body is M3T's multi-region pattern (its pen
  // demo: the modalities of body 'stabilo' use the region models of the
  // sub-bodies 'stabilo_tip' and 'stabilo_body'): the model's points are
  // taken in this body's frame, so the sub-bodies must share its body frame.
  const float max_radius = region_model.options().max_radius_depth_offset;
  if (extras_.measure_occlusions &&
      options_.measured_depth_offset_radius > max_radius)
    throw Error(who + ": exceeds the region model's max_radius_depth_offset (" +
                    std::to_string(max_radius) + ")",
                {}, "measured_depth_offset_radius");
  if (extras_.model_occlusions) {
    if (options_.modeled_depth_offset_radius > max_radius)
      throw Error(who +
                      ": exceeds the region model's max_radius_depth_offset (" +
                      std::to_string(max_radius) + ")",
                  {}, "modeled_depth_offset_radius");
    extras_.model_occlusions->RequireReferencedBody(body, who,
                                                    "occlusion renderer");
  }
  if (extras_.region_checking) {
    // M3T warns about body ids here and carries on; so do we (the generator
    // warns), comparing the ids the renderer draws.
    checked_silhouette_id_ =
        extras_.region_checking->id_type() == IDType::kRegion
            ? static_cast<uint8_t>(body.region_id())
            : static_cast<uint8_t>(body.body_id());
    extras_.region_checking->RequireReferencedBody(body, who,
                                                   "region-checking renderer");
  }
  if (extras_.shared_color_histograms) {
    histograms_ = extras_.shared_color_histograms;
  } else {
    own_histograms_ = std::make_unique<ColorHistograms>(
        this->name() + "_histograms",
        ColorHistograms::Options{options_.n_histogram_bins,
                                 options_.learning_rate_f,
                                 options_.learning_rate_b});
    histograms_ = own_histograms_.get();
  }
  for (int i = 0; i < region_model.n_views(); ++i)
    max_contour_length_ =
        std::max(max_contour_length_, region_model.contour_length(i));

  // Smoothed step functions at the segment centres of the window.
  const int f = options_.function_length;
  for (int m = 0; m < f; ++m) {
    const float x = static_cast<float>(m) - 0.5f * static_cast<float>(f - 1);
    const float step = options_.function_slope == 0.0f
                           ? static_cast<float>((0.0f < x) - (x < 0.0f))
                           : std::tanh(x / (2.0f * options_.function_slope));
    function_f_[m] = 0.5f - options_.function_amplitude * step;
    function_b_[m] = 1.0f - function_f_[m];
  }
  line_length_in_segments_ =
      options_.function_length + options_.distribution_length - 1;
  // The narrowest distribution the step function can produce.
  const float laplace =
      1.0f / (2.0f * Square(std::atanh(2.0f * options_.function_amplitude)));
  min_expected_variance_ = std::max(laplace, options_.function_slope);
  lines_.reserve(options_.n_lines_max);
}

std::vector<Renderer *> RegionModality::Renderers() const {
  std::vector<Renderer *> renderers;
  if (extras_.model_occlusions) renderers.push_back(extras_.model_occlusions);
  if (extras_.region_checking) renderers.push_back(extras_.region_checking);
  return renderers;
}

std::vector<const Camera *> RegionModality::cameras() const {
  std::vector<const Camera *> cameras = {color_camera_};
  if (extras_.measure_occlusions) cameras.push_back(extras_.measure_occlusions);
  return cameras;
}

void RegionModality::UpdatePoseVariables() {
  body2camera_pose_ =
      color_camera_->world2camera_pose() * body().body2world_pose();
  if (extras_.measure_occlusions)
    body2depth_camera_pose_ = extras_.measure_occlusions->world2camera_pose() *
                              body().body2world_pose();
}

void RegionModality::SetIteration(int corr_iteration) {
  scale_ = ValueForIteration(options_.scales, corr_iteration);
  line_length_ = line_length_in_segments_ * scale_;
  variance_ =
      Square(ValueForIteration(options_.standard_deviations, corr_iteration));
}

const RegionModel::View &RegionModality::DecodedView() {
  if (decoded_view_index_ != view_index_) {
    region_model_->DecodeView(view_index_, &view_);
    decoded_view_index_ = view_index_;
  }
  return view_;
}

int RegionModality::NumberOfLines(const RegionModel::View &view) const {
  int n_lines = options_.n_lines_max;
  if (options_.use_adaptive_coverage) {
    const float reference = options_.reference_contour_length > 0.0f
                                ? options_.reference_contour_length
                                : max_contour_length_;
    if (reference > 0.0f)
      n_lines =
          static_cast<int>(options_.n_lines_max *
                           std::min(1.0f, view.contour_length / reference));
  }
  return std::min(n_lines, static_cast<int>(view.data_points.size()));
}

// ---------------------------------------------------------------------------
// Validity checks

bool RegionModality::IsLineUnoccludedMeasured(
    const Eigen::Vector3f &center_f_body, float depth_offset,
    float threshold_shift) const {
  const DepthCamera &camera = *extras_.measure_occlusions;
  const Intrinsics &k = camera.intrinsics();
  const Eigen::Vector3f p = body2depth_camera_pose_ * center_f_body;
  if (p.z() <= 0.0f) return true;
  const float u = p.x() * k.f_u / p.z() + k.pp_x,
              v = p.y() * k.f_v / p.z() + k.pp_y;
  const internal::PixelWindow w = MakeWindow(
      u, v, 2.0f * options_.occlusion.measured_occlusion_radius * k.f_u / p.z(),
      kMaxOcclusionStrides, k.width, k.height);
  const float min_allowed =
      (p.z() - depth_offset - options_.occlusion.measured_occlusion_threshold +
       threshold_shift) /
      camera.depth_scale();
  if (min_allowed <= 0.0f) return true;
  return !internal::AnyDepthBelow(camera.image(), w, min_allowed);
}

bool RegionModality::IsLineUnoccludedModeled(
    const internal::RenderedBodyProjector &projector,
    const Eigen::Vector3f &center_f_body, float depth_offset) const {
  float u, v, depth;
  if (!projector.Project(center_f_body, &u, &v, &depth)) return true;
  const FocusedRenderer &renderer = *extras_.model_occlusions;
  const VisibilityBuffer &buffer = renderer.buffer();
  if (buffer.Empty()) return true;
  const Eigen::Vector2f center =
      renderer.CameraToRendered(Eigen::Vector2f(u, v));
  const internal::PixelWindow w =
      MakeWindow(center.x(), center.y(),
                 2.0f * options_.occlusion.modeled_occlusion_radius *
                     color_camera_->intrinsics().f_u / depth * renderer.scale(),
                 kMaxOcclusionStrides, buffer.width, buffer.height);
  const float max_inverse_depth =
      internal::MaxInverseDepth(buffer, w);  // nearest rendered surface
  if (max_inverse_depth <= 0.0f) return true;
  return 1.0f / max_inverse_depth >
         depth - depth_offset - options_.occlusion.modeled_occlusion_threshold;
}

bool RegionModality::IsRegionSufficient(
    const internal::RenderedBodyProjector &projector,
    const RegionModel::DataPoint &point) const {
  float u, v, depth;
  if (!projector.Project(point.center_f_body, &u, &v, &depth)) return true;
  const Eigen::Vector2f normal = projector.ImageDirection(point.normal_f_body);
  const float normal_u = normal.x(), normal_v = normal.y();
  const FocusedSilhouetteRenderer &renderer = *extras_.region_checking;
  const cv::Mat &image = renderer.focused_silhouette_image();
  if (image.empty()) return true;
  const uint8_t region = checked_silhouette_id_;
  const float needed =
      options_.min_continuous_distance * scale_ * renderer.scale();
  const float stride =
      std::max((needed - kRegionOffset) / kRegionStrides, 0.0f);
  const Eigen::Vector2f center =
      renderer.CameraToRendered(Eigen::Vector2f(u, v));
  const int size = image.cols;
  auto id_at = [&](float x, float y, bool *inside) -> uint8_t {
    const int xi = RoundToInt(x), yi = RoundToInt(y);
    *inside = xi >= 0 && yi >= 0 && xi < size && yi < size;
    return *inside ? image.at<uint8_t>(yi, xi) : 0;
  };
  bool inside;
  for (int i = 0; i <= kRegionStrides;
       ++i) {  // foreground side: the body's region
    const float d = kRegionOffset + i * stride;
    if (id_at(center.x() - d * normal_u, center.y() - d * normal_v, &inside) !=
            region ||
        !inside)
      return false;
  }
  for (int i = 0; i <= kRegionStrides;
       ++i) {  // background side: not the body's region
    const float d = kRegionOffset + i * stride;
    const uint8_t id =
        id_at(center.x() + d * normal_u, center.y() + d * normal_v, &inside);
    if (!inside) break;
    if (id == region) return false;
  }
  return true;
}

void RegionModality::DynamicRegionDistances(
    const internal::RenderedBodyProjector &projector,
    const RegionModel::DataPoint &point, float *foreground,
    float *background) const {
  float u, v, depth;
  if (!projector.Project(point.center_f_body, &u, &v, &depth)) return;
  const Eigen::Vector2f normal = projector.ImageDirection(point.normal_f_body);
  const float normal_u = normal.x(), normal_v = normal.y();
  const FocusedSilhouetteRenderer &renderer = *extras_.region_checking;
  const cv::Mat &image = renderer.focused_silhouette_image();
  if (image.empty()) return;
  const uint8_t region = checked_silhouette_id_;
  const float stride =
      options_.max_considered_line_length / kRegionStrides;  // camera pixels
  const Eigen::Vector2f center =
      renderer.CameraToRendered(Eigen::Vector2f(u, v));
  const int size = image.cols;
  const float start = std::max(
      kRegionOffset / renderer.scale() - options_.unconsidered_line_length,
      0.0f);
  const int i_start = static_cast<int>(start / stride + 1.0f);
  auto id_at = [&](float d, float sign, bool *inside) -> uint8_t {
    const float focused =
        (options_.unconsidered_line_length + d) * renderer.scale();
    const int x = RoundToInt(center.x() + sign * focused * normal_u);
    const int y = RoundToInt(center.y() + sign * focused * normal_v);
    *inside = x >= 0 && y >= 0 && x < size && y < size;
    return *inside ? image.at<uint8_t>(y, x) : 0;
  };
  bool inside;
  for (int i = i_start; i <= kRegionStrides; ++i) {
    const uint8_t id = id_at(i * stride, -1.0f, &inside);
    if (!inside || id != region) {
      *foreground = std::min(*foreground, i == i_start ? 0.0f : stride * i);
      break;
    }
  }
  for (int i = i_start; i <= kRegionStrides; ++i) {
    const uint8_t id = id_at(i * stride, 1.0f, &inside);
    if (!inside) break;
    if (id == region) {
      *background = std::min(*background, i == i_start ? 0.0f : stride * i);
      break;
    }
  }
}

// ---------------------------------------------------------------------------
// Lines and distributions

// Immerkaer's noise estimate (1996) made robust: the kernel
// [1 -2 1; -2 4 -2; 1 -2 1] cancels smooth intensity and passes noise with a
// gain of 6, and the median of its absolute responses over a grid of grey
// pixels, divided by 0.6745, is the noise's standard deviation where edges
// and texture are a minority of the image.
float internal::EstimateImageNoise(const cv::Mat &image,
                                   std::vector<float> *samples) {
  constexpr int kStride = 8;
  samples->clear();
  // Grey values in fixed point (weights summing to 1024) on three rows.
  auto grey = [](const uint8_t *p) {
    return 117 * p[0] + 601 * p[1] + 306 * p[2];
  };
  for (int v = 1; v + 1 < image.rows; v += kStride) {
    const uint8_t *up = image.ptr<uint8_t>(v - 1);
    const uint8_t *row = image.ptr<uint8_t>(v);
    const uint8_t *down = image.ptr<uint8_t>(v + 1);
    for (int u = 1; u + 1 < image.cols; u += kStride) {
      const int l = 3 * (u - 1), c = 3 * u, r = 3 * (u + 1);
      const int response = grey(up + l) - 2 * grey(up + c) + grey(up + r) -
                           2 * grey(row + l) + 4 * grey(row + c) -
                           2 * grey(row + r) + grey(down + l) -
                           2 * grey(down + c) + grey(down + r);
      samples->push_back(static_cast<float>(std::abs(response)));
    }
  }
  if (samples->empty()) return 0.0f;
  auto middle = samples->begin() + samples->size() / 2;
  std::nth_element(samples->begin(), middle, samples->end());
  return *middle / 1024.0f / 0.6745f / 6.0f;
}

const cv::Mat &RegionModality::LineImage() {
  const cv::Mat &image = color_camera_->image();
  line_image_ = &image;
  if (!options_.smooth_noisy_images || image.empty()) return image;
  constexpr float kNoisyGreyLevels = 10.0f;
  constexpr double kSmoothingSigma = 1.0;  // pixels
  // A camera's noise changes slowly: estimated on every 10th image (and
  // the first), smoothed on each noisy one.
  constexpr int kEstimateEvery = 10;
  const int index = color_camera_->n_images();
  if (smoothed_index_ != index) {
    smoothed_index_ = index;
    // (n_images() only grows.)
    if (noise_image_index_ < 0 ||
        index - noise_image_index_ >= kEstimateEvery) {
      noise_image_index_ = index;
      image_noise_ = internal::EstimateImageNoise(image, &noise_samples_);
    }
    if (image_noise_ > kNoisyGreyLevels)
      cv::GaussianBlur(image, smoothed_, cv::Size(0, 0), kSmoothingSigma);
  }
  if (image_noise_ > kNoisyGreyLevels) line_image_ = &smoothed_;
  return *line_image_;
}

bool RegionModality::SampleSegments(Line *line, float *segments_f,
                                    float *segments_b) const {
  const cv::Mat &image = line_image_ ? *line_image_ : color_camera_->image();
  const internal::LineImage line_image{image.data, image.step[0], image.cols,
                                       image.rows};
  const internal::LineGeometry geometry{
      line->center_u, line->center_v, line->normal_u,
      line->normal_v, scale_,         line_length_in_segments_};
  return internal::SampleLineSegments(
      line_image, histograms_->posterior_table(), geometry, segments_f,
      segments_b, &line->normal_component_to_scale, &line->delta_r);
}

void RegionModality::ComputeDistribution(const float *segments_f,
                                         const float *segments_b,
                                         Line *line) const {
  const int d_length = options_.distribution_length,
            f_length = options_.function_length;
  internal::ContourDistribution(segments_f, segments_b, function_f_.data(),
                                function_b_.data(), d_length, f_length,
                                line->distribution.data());
  float mean, variance;
  internal::NormalizeDistribution(line->distribution.data(), d_length, &mean,
                                  &variance);
  line->mean = mean;
  line->measured_variance = std::max(variance, min_expected_variance_);
}

// ---------------------------------------------------------------------------
// Phases

void RegionModality::StartModality(int iteration, int /*corr_iteration*/) {
  first_iteration_ = iteration;
  quality_ = -1.0f;
  view_index_ = -1;
  measured_view_ = -1;
  UpdatePoseVariables();
  const bool handle_occlusions =
      options_.n_unoccluded_iterations == 0 && !occlusion_handling_suspended_;
  if (!extras_.shared_color_histograms) histograms_->ClearMemory();
  AddLinePixelColorsToHistograms(handle_occlusions);
  if (!extras_.shared_color_histograms) histograms_->InitializeHistograms();
}

void RegionModality::CalculateCorrespondences(int iteration,
                                              int corr_iteration) {
  UpdatePoseVariables();
  SetIteration(corr_iteration);
  LineImage();
  if (color_camera_->image().empty()) {  // the camera has no image yet
    lines_.clear();
    return;
  }
  const Intrinsics &k = color_camera_->intrinsics();
  view_index_ = region_model_->ClosestViewIndex(body2camera_pose_, view_index_);
  const RegionModel::View &view = DecodedView();
  const int n_lines = NumberOfLines(view);
  const bool model_visible =
      extras_.model_occlusions &&
      extras_.model_occlusions->IsBodyVisible(body().name());
  const bool region_visible =
      extras_.region_checking &&
      extras_.region_checking->IsBodyVisible(body().name());
  const float measured_radius = options_.measured_depth_offset_radius;
  const float modeled_radius = options_.modeled_depth_offset_radius;
  const Eigen::Matrix3f rotation = body2camera_pose_.linear();
  // Renders are looked up where they drew the contour point (see
  // RenderedBodyProjector).
  const internal::RenderedBodyProjector model_projector(
      model_visible ? extras_.model_occlusions : nullptr, body());
  const internal::RenderedBodyProjector region_projector(
      region_visible ? extras_.region_checking : nullptr, body());

  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool handle_occlusions =
        attempt == 0 && !occlusion_handling_suspended_ &&
        iteration - first_iteration_ >= options_.n_unoccluded_iterations;
    if (handle_occlusions && extras_.measure_occlusions)
      occluded_now_.assign(n_lines, 0);
    // Valid lines are written in model order, each where the last one
    // ended (deterministic for any thread count, no copies).
    lines_.resize(n_lines);
    int n_valid = 0;
    for (int i = 0; i < n_lines; ++i) {
      const RegionModel::DataPoint &point = view.data_points[i];
      Line &line = lines_[n_valid];
      const Eigen::Vector3f center_f_camera =
          body2camera_pose_ * point.center_f_body;
      const float z = center_f_camera.z();
      if (!(z > 0.0f)) continue;
      const Eigen::Vector2f normal = (rotation * point.normal_f_body).head<2>();
      if (!(normal.norm() > 1e-6f)) continue;  // contour seen edge-on
      const Eigen::Vector2f n = normal.normalized();
      line.center_f_body = point.center_f_body;
      line.center_u = center_f_camera.x() * k.f_u / z + k.pp_x;
      line.center_v = center_f_camera.y() * k.f_v / z + k.pp_y;
      line.normal_u = n.x();
      line.normal_v = n.y();
      const float continuous =
          std::min(point.background_distance, point.foreground_distance) *
          k.f_u / (z * scale_);
      if (continuous < options_.min_continuous_distance) continue;
      const int iu = RoundToInt(line.center_u);
      const int iv = RoundToInt(line.center_v);
      if (iu < 0 || iv < 0 || iu >= k.width || iv >= k.height) continue;
      if (!IsRegionSufficient(region_projector, point)) continue;
      if (handle_occlusions && extras_.measure_occlusions) {
        // Hysteresis: a line measured occluded at the last pass stays so
        // until the depth clears the threshold by half the band, and vice
        // versa, so that an occluder near the threshold does not flip lines
        // in and out as the pose moves by a millimetre.
        const bool was_occluded =
            measured_view_ == view_index_ &&
            i < static_cast<int>(measured_occluded_.size()) &&
            measured_occluded_[i];
        const float shift = (was_occluded ? 0.5f : -0.5f) *
                            kOcclusionHysteresis *
                            options_.occlusion.measured_occlusion_threshold;
        const bool unoccluded = IsLineUnoccludedMeasured(
            point.center_f_body,
            region_model_->DepthOffset(view, i, measured_radius), shift);
        occluded_now_[i] = !unoccluded;
        if (!unoccluded) continue;
      }
      if (handle_occlusions && model_projector.valid() &&
          !IsLineUnoccludedModeled(
              model_projector, point.center_f_body,
              region_model_->DepthOffset(view, i, modeled_radius)))
        continue;
      float segments_f[kMaxFunctionLength + kMaxDistributionLength];
      float segments_b[kMaxFunctionLength + kMaxDistributionLength];
      if (!SampleSegments(&line, segments_f, segments_b)) continue;
      ComputeDistribution(segments_f, segments_b, &line);
      const float ncs = line.normal_component_to_scale;
      line.weight = min_expected_variance_ / (ncs * ncs * variance_);
      line.hessian_weight = line.weight / line.measured_variance;
      line.log_upper = -1;
      ++n_valid;
    }
    lines_.resize(n_valid);
    if (handle_occlusions && extras_.measure_occlusions) {
      measured_occluded_.swap(occluded_now_);
      measured_view_ = view_index_;
    }
    if (n_valid >= options_.min_n_unoccluded_lines || !handle_occlusions) break;
  }
}

float RegionModality::PredictedContourPosition(const Line &line) const {
  return PredictedContourPosition(
      line, color_camera_->world2camera_pose() * body().body2world_pose());
}

float RegionModality::PredictedContourPosition(
    const Line &line, const Transform3fA &body2camera) const {
  const Intrinsics &k = color_camera_->intrinsics();
  const Eigen::Vector3f p = body2camera * line.center_f_body;
  const float u = p.x() * k.f_u / p.z() + k.pp_x;
  const float v = p.y() * k.f_v / p.z() + k.pp_y;
  return (line.normal_u * (u - line.center_u) +
          line.normal_v * (v - line.center_v) - line.delta_r) *
         line.normal_component_to_scale;
}

void RegionModality::CalculateGradientAndHessian(int /*iteration*/,
                                                 int /*corr_iteration*/,
                                                 int opt_iteration) {
  UpdatePoseVariables();
  gradient_.setZero();
  hessian_.setZero();
  const Intrinsics &k = color_camera_->intrinsics();
  const Eigen::Matrix3f rotation = body2camera_pose_.linear();
  const int d_length = options_.distribution_length;
  const bool global = opt_iteration < options_.n_global_iterations;
  float upper[21] = {};  // the Hessian's upper triangle, row by row
  for (Line &line : lines_) {
    const Eigen::Vector3f p = body2camera_pose_ * line.center_f_body;
    const float x = p.x(), y = p.y(), z = p.z();
    if (!(z > 0.0f)) continue;
    const float fu_z = k.f_u / z, fv_z = k.f_v / z;
    const float ncs = line.normal_component_to_scale;
    const float delta =
        (line.normal_u * (x * fu_z + k.pp_x - line.center_u) +
         line.normal_v * (y * fv_z + k.pp_y - line.center_v) - line.delta_r) *
        ncs;
    float dloglikelihood;
    if (global) {
      dloglikelihood = (line.mean - delta) / line.measured_variance;
    } else {
      // Finite difference of the log distribution at the predicted position.
      const int upper =
          static_cast<int>(std::floor(delta + 0.5f * (d_length + 1)));
      const int lower = upper - 1;
      if (upper <= 0 || upper >= d_length) continue;
      const float p_upper = line.distribution[upper],
                  p_lower = line.distribution[lower];
      if (!(p_upper > 0.0f && p_lower > 0.0f)) continue;
      // One logarithm of the ratio (two where the ratio overflows), once
      // per correspondence iteration where the update iterations look up
      // the same positions.
      if (line.log_upper != upper) {
        const float ratio = p_upper / p_lower;
        line.log_ratio = std::isfinite(ratio)
                             ? std::log(ratio)
                             : std::log(p_upper) - std::log(p_lower);
        line.log_upper = upper;
      }
      dloglikelihood =
          line.log_ratio * options_.learning_rate / line.measured_variance;
    }
    // d delta / d (camera point), then through the pose increment.
    const Eigen::RowVector3f ddelta_dpoint(
        ncs * line.normal_u * fu_z, ncs * line.normal_v * fv_z,
        -ncs * (line.normal_u * x * fu_z + line.normal_v * y * fv_z) / z);
    const Eigen::Vector3f ddelta_dtranslation =
        (ddelta_dpoint * rotation).transpose();
    const Eigen::Vector3f ddelta_drotation =
        Cross(line.center_f_body, ddelta_dtranslation);
    float jacobian[6];
    for (int i = 0; i < 3; ++i) {
      jacobian[i] = ddelta_drotation(i);
      jacobian[3 + i] = ddelta_dtranslation(i);
    }
    // The user's standard deviation (pixels) sets the weight of each line.
    bool finite = std::isfinite(dloglikelihood);
    for (float value : jacobian) finite = finite && std::isfinite(value);
    if (!finite) continue;
    const float gradient_weight = line.weight * dloglikelihood;
    for (int a = 0; a < 6; ++a) gradient_(a) += gradient_weight * jacobian[a];
    // The Hessian is symmetric: its upper triangle only, mirrored below.
    const float hessian_weight = line.hessian_weight;
    for (int a = 0, t = 0; a < 6; ++a) {
      const float weighted = hessian_weight * jacobian[a];
      for (int b = a; b < 6; ++b, ++t) upper[t] -= weighted * jacobian[b];
    }
  }
  for (int a = 0, t = 0; a < 6; ++a)
    for (int b = a; b < 6; ++b, ++t) hessian_(a, b) = hessian_(b, a) = upper[t];
}

float RegionModality::GaussianLogLikelihood(int corr_iteration) const {
  const float variance =
      Square(ValueForIteration(options_.standard_deviations, corr_iteration));
  float sum = 0.0f;
  for (const Line &line : lines_) {
    const float delta = PredictedContourPosition(line);
    const float ncs = line.normal_component_to_scale;
    const float weight = min_expected_variance_ / (ncs * ncs * variance);
    sum -= 0.5f * weight * Square(line.mean - delta) / line.measured_variance;
  }
  return sum;
}

float RegionModality::CalculateQuality() const {
  const int d_length = options_.distribution_length;
  if (lines_.empty() || d_length <= 0) return 0.0f;
  constexpr float kHalfWidth = 1.5f;  // segments
  constexpr float kFullCoverageLines = 30.0f;
  const float centre = 0.5f * static_cast<float>(d_length - 1);
  const Transform3fA body2camera =
      color_camera_->world2camera_pose() * body().body2world_pose();
  float sum = 0.0f;
  for (const Line &line : lines_) {
    const float predicted = PredictedContourPosition(line, body2camera);
    float mass = 0.0f;
    for (int j = 0; j < d_length; ++j) {
      const float w = 1.0f - std::abs(j - centre - predicted) / kHalfWidth;
      if (w > 0.0f) mass += w * line.distribution[j];
    }
    sum += mass;
  }
  // A flat distribution puts kHalfWidth / d_length of its mass there.
  const float flat = std::min(0.9f, kHalfWidth / d_length);
  const float agreement =
      std::clamp((sum / lines_.size() - flat) / (1.0f - flat), 0.0f, 1.0f);
  const float coverage =
      std::min(1.0f, static_cast<float>(lines_.size()) / kFullCoverageLines);
  return agreement * coverage;
}

void RegionModality::CalculateResults(int iteration) {
  UpdatePoseVariables();
  quality_ = CalculateQuality();
  if (!extras_.shared_color_histograms) histograms_->ClearMemory();
  AddLinePixelColorsToHistograms(!occlusion_handling_suspended_ &&
                                 iteration - first_iteration_ >=
                                     options_.n_unoccluded_iterations);
  if (!extras_.shared_color_histograms) histograms_->UpdateHistograms();
}

void RegionModality::AddLinePixelColorsToHistograms(bool handle_occlusions) {
  const cv::Mat &image = LineImage();
  if (image.empty()) return;  // the camera has no image yet
  const Intrinsics &k = color_camera_->intrinsics();
  view_index_ = region_model_->ClosestViewIndex(body2camera_pose_, view_index_);
  const RegionModel::View &view = DecodedView();
  const int n_lines = NumberOfLines(view);
  const bool model_visible =
      handle_occlusions && extras_.model_occlusions &&
      extras_.model_occlusions->IsBodyVisible(body().name());
  const bool region_visible =
      extras_.region_checking &&
      extras_.region_checking->IsBodyVisible(body().name());
  const Eigen::Matrix3f rotation = body2camera_pose_.linear();
  const internal::RenderedBodyProjector model_projector(
      model_visible ? extras_.model_occlusions : nullptr, body());
  const internal::RenderedBodyProjector region_projector(
      region_visible ? extras_.region_checking : nullptr, body());
  for (int i = 0; i < n_lines; ++i) {
    const RegionModel::DataPoint &point = view.data_points[i];
    const Eigen::Vector3f center_f_camera =
        body2camera_pose_ * point.center_f_body;
    const float z = center_f_camera.z();
    if (!(z > 0.0f)) continue;
    const float u = center_f_camera.x() * k.f_u / z + k.pp_x;
    const float v = center_f_camera.y() * k.f_v / z + k.pp_y;
    const int iu = RoundToInt(u), iv = RoundToInt(v);
    if (iu < 0 || iv < 0 || iu >= k.width || iv >= k.height) continue;
    if (model_projector.valid() &&
        !IsLineUnoccludedModeled(
            model_projector, point.center_f_body,
            region_model_->DepthOffset(view, i,
                                       options_.modeled_depth_offset_radius)))
      continue;
    if (handle_occlusions && extras_.measure_occlusions &&
        !IsLineUnoccludedMeasured(
            point.center_f_body,
            region_model_->DepthOffset(view, i,
                                       options_.measured_depth_offset_radius)))
      continue;
    const Eigen::Vector2f normal = (rotation * point.normal_f_body).head<2>();
    if (!(normal.norm() > 1e-6f)) continue;
    const Eigen::Vector2f n = normal.normalized();
    float length_f = options_.max_considered_line_length;
    float length_b = options_.max_considered_line_length;
    DynamicRegionDistances(region_projector, point, &length_f, &length_b);
    const float pixels_per_meter = k.f_u / z;
    length_f = std::min(length_f, point.foreground_distance * pixels_per_meter -
                                      2.0f * options_.unconsidered_line_length);
    length_b = std::min(length_b, point.background_distance * pixels_per_meter -
                                      2.0f * options_.unconsidered_line_length);
    // Walk one pixel along the major axis per step.
    const float major = std::max(std::abs(n.x()), std::abs(n.y()));
    const float step_u = n.x() / major, step_v = n.y() / major;
    const int steps_f = static_cast<int>(length_f * major + 0.5f);
    const int steps_b = static_cast<int>(length_b * major + 0.5f);
    // From the contour inwards (sign -1, the foreground) or outwards (+1),
    // rounded as RoundToInt does: a coordinate shifted by a half that is
    // not negative truncates to the same integer. (Negating is exact, so
    // both sides walk the positions they walked as two loops.)
    const uchar *const data = image.data;
    const size_t row_step = image.step[0];
    auto walk = [&](float sign, int steps, auto add) {
      float pu = u + sign * n.x() * options_.unconsidered_line_length;
      float pv = v + sign * n.y() * options_.unconsidered_line_length;
      for (int s = 0; s < steps;
           ++s, pu += sign * step_u, pv += sign * step_v) {
        const float xs = pu + 0.5f, ys = pv + 0.5f;
        if (xs < 0.0f || ys < 0.0f) break;
        const int x = static_cast<int>(xs), y = static_cast<int>(ys);
        if (x >= k.width || y >= k.height) break;
        add(*reinterpret_cast<const cv::Vec3b *>(data + y * row_step + 3 * x));
      }
    };
    walk(-1.0f, steps_f,
         [&](const cv::Vec3b &c) { histograms_->AddForegroundColor(c); });
    walk(1.0f, steps_b,
         [&](const cv::Vec3b &c) { histograms_->AddBackgroundColor(c); });
  }
}

// ---------------------------------------------------------------------------
// Visualization

void RegionModality::ShowOrSave(const std::string &title, int save_index,
                                const cv::Mat &image) const {
  internal::ShowOrSaveImage(options_.visualization, name() + "_" + title,
                            save_index, image);
}

cv::Mat RegionModality::DrawLinesImage(bool draw_lines) const {
  cv::Mat image = color_camera_->image().clone();
  const Intrinsics &k = color_camera_->intrinsics();
  for (const Line &line : lines_) {
    const Eigen::Vector3f p = body2camera_pose_ * line.center_f_body;
    const cv::Point2f center(p.x() * k.f_u / p.z() + k.pp_x,
                             p.y() * k.f_v / p.z() + k.pp_y);
    if (draw_lines) {
      const float half =
          0.5f * line_length_ /
          std::max(std::abs(line.normal_u), std::abs(line.normal_v));
      const cv::Point2f direction(line.normal_u * half, line.normal_v * half);
      cv::line(image, center - direction, center + direction,
               cv::Scalar(255, 200, 0), 1);
      const float mean_pixels =
          (line.mean * scale_) /
              std::max(std::abs(line.normal_u), std::abs(line.normal_v)) +
          line.delta_r;
      cv::circle(image,
                 cv::Point2f(line.center_u + line.normal_u * mean_pixels,
                             line.center_v + line.normal_v * mean_pixels),
                 2, cv::Scalar(0, 0, 255), cv::FILLED);
    }
    cv::circle(image, center, 1, cv::Scalar(234, 184, 24), cv::FILLED);
  }
  return image;
}

void RegionModality::VisualizeCorrespondences(int save_index) {
  if (options_.visualize_lines_correspondence)
    ShowOrSave("lines_correspondence", save_index, DrawLinesImage(true));
  if (options_.visualize_points_correspondence)
    ShowOrSave("color_image_correspondence", save_index, DrawLinesImage(false));
  if (options_.visualize_points_depth_image_correspondence &&
      extras_.measure_occlusions) {
    cv::Mat depth;
    cv::cvtColor(
        extras_.measure_occlusions->NormalizedDepthImage(
            options_.visualization_min_depth, options_.visualization_max_depth),
        depth, cv::COLOR_GRAY2BGR);
    ShowOrSave("depth_image_correspondence", save_index, depth);
  }
  if (options_.visualize_points_depth_rendering_correspondence &&
      extras_.model_occlusions) {
    cv::Mat depth;
    cv::cvtColor(
        extras_.model_occlusions->NormalizedDepthImage(
            options_.visualization_min_depth, options_.visualization_max_depth),
        depth, cv::COLOR_GRAY2BGR);
    ShowOrSave("depth_rendering_correspondence", save_index, depth);
  }
  if (options_.visualize_points_silhouette_rendering_correspondence &&
      extras_.region_checking) {
    cv::Mat silhouette;
    cv::cvtColor(extras_.region_checking->focused_silhouette_image(),
                 silhouette, cv::COLOR_GRAY2BGR);
    ShowOrSave("silhouette_rendering_correspondence", save_index,
               silhouette * 40);
  }
}

void RegionModality::VisualizeOptimization(int save_index) {
  if (options_.visualize_points_optimization)
    ShowOrSave("color_image_optimization", save_index, DrawLinesImage(false));
  if (options_.visualize_points_histogram_image_optimization) {
    const cv::Mat &color = color_camera_->image();
    cv::Mat posterior(color.size(), CV_8UC3);
    for (int v = 0; v < color.rows; ++v)
      for (int u = 0; u < color.cols; ++u) {
        float pf, pb;
        histograms_->GetPosteriors(color.at<cv::Vec3b>(v, u), &pf, &pb);
        const uint8_t value = static_cast<uint8_t>(255.0f * pf);
        posterior.at<cv::Vec3b>(v, u) = cv::Vec3b(value, value, value);
      }
    ShowOrSave("histogram_image_optimization", save_index, posterior);
  }
}

void RegionModality::VisualizeResults(int save_index) {
  if (options_.visualize_points_result)
    ShowOrSave("color_image_result", save_index, DrawLinesImage(false));
  if (options_.visualize_points_histogram_image_result)
    VisualizeOptimization(save_index);
}

}  // namespace kinetrack
