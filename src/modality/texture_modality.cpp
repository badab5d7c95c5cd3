// SPDX-License-Identifier: MIT
// Texture modality: keyframe keypoints with rendered 3D positions, matched
// to keypoints of the current image; Tukey-robust reprojection terms.
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/modality/texture_modality.h>

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#ifdef KINETRACK_HAVE_XFEATURES2D
#include <opencv2/xfeatures2d.hpp>
#endif

#include "modality_internal.h"
#include "visualization.h"

namespace kinetrack {

namespace {

constexpr int kRegionMargin = 10;  // pixels around the body's projection
using internal::Require;
using internal::ValueForIteration;

}  // namespace

const char *DescriptorTypeName(DescriptorType type) {
  for (const auto &v : MetafileEnum<DescriptorType>::values())
    if (v.value == type) return v.name;
  return "?";
}

void TextureModalityOptions::Validate() const {
  if (descriptor_type == DescriptorType::kOrbCuda ||
      descriptor_type == DescriptorType::kSiftCuda)
    throw Error(std::string(DescriptorTypeName(descriptor_type)) +
                    " needs OpenCV built with CUDA, which this build of "
                    "OpenCV is not; use 4 (ORB) or 3 (SIFT)",
                {}, "descriptor_type");
#ifndef KINETRACK_HAVE_XFEATURES2D
  if (descriptor_type == DescriptorType::kDaisy ||
      descriptor_type == DescriptorType::kFreak)
    throw Error(std::string(DescriptorTypeName(descriptor_type)) +
                    " needs OpenCV's xfeatures2d module, which this build "
                    "lacks; use 4 (ORB), 0 (BRISK) or 3 (SIFT)",
                {}, "descriptor_type");
#endif
  Require(focused_image_size >= 32 && focused_image_size <= 4096,
          "focused_image_size", "must be in 32..4096 pixels");
  Require(descriptor_distance_threshold > 0.0f &&
              descriptor_distance_threshold <= 1.0f,
          "descriptor_distance_threshold", "must be in (0, 1]");
  Require(tukey_norm_constant > 0.0f, "tukey_norm_constant",
          "must be > 0 pixels");
  Require(!standard_deviations.empty(), "standard_deviations",
          "needs at least one value");
  for (float s : standard_deviations)
    Require(s > 0.0f, "standard_deviations", "every value must be > 0 pixels");
  Require(max_keyframe_rotation_difference > 0.0f,
          "max_keyframe_rotation_difference", "must be > 0 rad");
  Require(max_keyframe_age >= 1, "max_keyframe_age", "must be >= 1");
  Require(n_keyframes >= 1 && n_keyframes <= 100, "n_keyframes",
          "must be in 1..100");
  Require(orb_n_features >= 1, "orb_n_features", "must be >= 1");
  Require(orb_scale_factor > 1.0f, "orb_scale_factor", "must be > 1");
  Require(orb_n_levels >= 1, "orb_n_levels", "must be >= 1");
  Require(brisk_threshold >= 1, "brisk_threshold", "must be >= 1");
  Require(brisk_octave >= 0, "brisk_octave", "must be >= 0");
  Require(brisk_pattern_scale > 0.0f, "brisk_pattern_scale", "must be > 0");
  Require(daisy_radius > 0.0f, "daisy_radius", "must be > 0");
  Require(daisy_q_radius >= 1 && daisy_q_theta >= 1 && daisy_q_hist >= 1,
          "daisy_q_radius", "DAISY quantities must be >= 1");
  Require(freak_pattern_scale > 0.0f, "freak_pattern_scale", "must be > 0");
  Require(freak_n_octaves >= 1, "freak_n_octaves", "must be >= 1");
  Require(sift_n_features >= 0, "sift_n_features", "must be >= 0");
  Require(sift_n_octave_layers >= 1, "sift_n_octave_layers", "must be >= 1");
  Require(sift_contrast_threshold > 0.0, "sift_contrast_threshold",
          "must be > 0");
  Require(sift_edge_threshold > 0.0, "sift_edge_threshold", "must be > 0");
  Require(sift_sigma > 0.0, "sift_sigma", "must be > 0");
  occlusion.Validate();
  visualization.Validate();
}

TextureModality::TextureModality(std::string name, const Body &body,
                                 const ColorCamera &color_camera,
                                 FocusedSilhouetteRenderer &silhouette_renderer,
                                 const Options &options, const Extras &extras)
    : Modality(std::move(name), body),
      color_camera_(&color_camera),
      silhouette_renderer_(&silhouette_renderer),
      options_(options),
      extras_(extras) {
  try {
    options_.Validate();
  } catch (const Error &e) {
    throw e.WithContext("TextureModality '" + this->name() + "'");
  }
  const std::string who = "TextureModality '" + this->name() + "'";
  silhouette_renderer.RequireReferencedBody(body, who, "silhouette renderer");
  if (extras_.model_occlusions)
    extras_.model_occlusions->RequireReferencedBody(body, who,
                                                    "occlusion renderer");
  const Eigen::AlignedBox3f bounds = body.mesh().Bounds();
  center_f_body_ = body.options().geometry2body_pose * bounds.center();
  radius_ = 0.5f * bounds.sizes().norm();

  const Options &o = options_;
  int norm = cv::NORM_HAMMING;
  switch (o.descriptor_type) {
    case DescriptorType::kBrisk:
      detector_ = cv::BRISK::create(o.brisk_threshold, o.brisk_octave,
                                    o.brisk_pattern_scale);
      break;
    case DescriptorType::kSift:
      detector_ = cv::SIFT::create(o.sift_n_features, o.sift_n_octave_layers,
                                   o.sift_contrast_threshold,
                                   o.sift_edge_threshold, o.sift_sigma);
      norm = cv::NORM_L2;
      break;
#ifdef KINETRACK_HAVE_XFEATURES2D
    case DescriptorType::kDaisy:
      detector_ =
          cv::ORB::create(o.orb_n_features, o.orb_scale_factor, o.orb_n_levels);
      descriptor_ = cv::xfeatures2d::DAISY::create(
          o.daisy_radius, o.daisy_q_radius, o.daisy_q_theta, o.daisy_q_hist);
      norm = cv::NORM_L2;
      break;
    case DescriptorType::kFreak:
      detector_ =
          cv::ORB::create(o.orb_n_features, o.orb_scale_factor, o.orb_n_levels);
      descriptor_ = cv::xfeatures2d::FREAK::create(
          o.freak_orientation_normalized, o.freak_scale_normalized,
          o.freak_pattern_scale, o.freak_n_octaves);
      break;
#endif
    default:  // ORB (Validate rejected what this build cannot do)
      detector_ =
          cv::ORB::create(o.orb_n_features, o.orb_scale_factor, o.orb_n_levels);
      break;
  }
  if (!descriptor_) descriptor_ = detector_;
  matcher_ = cv::BFMatcher::create(norm);
}

TextureModality::~TextureModality() = default;

std::vector<Renderer *> TextureModality::start_modality_renderers() const {
  return {silhouette_renderer_};
}

std::vector<Renderer *> TextureModality::correspondence_renderers() const {
  if (extras_.model_occlusions) return {extras_.model_occlusions};
  return {};
}

std::vector<const Camera *> TextureModality::cameras() const {
  std::vector<const Camera *> cameras = {color_camera_};
  if (extras_.measure_occlusions) cameras.push_back(extras_.measure_occlusions);
  return cameras;
}

void TextureModality::UpdatePoseVariables() {
  body2camera_pose_ =
      color_camera_->world2camera_pose() * body().body2world_pose();
}

// The body's projected bounding sphere plus a margin, clipped to the image,
// and the scale that brings it to focused_image_size pixels; `sphere` (if
// given) the sphere's box without the margin, clipped.
bool TextureModality::RegionOfInterest(cv::Rect *roi, float *scale,
                                       cv::Rect *sphere) const {
  const Intrinsics &k = color_camera_->intrinsics();
  const Eigen::Vector3f center = body2camera_pose_ * center_f_body_;
  if (!(center.z() > radius_ * 0.1f)) return false;
  const float z = std::max(center.z() - radius_, 0.5f * center.z());
  const float radius_pixels = radius_ * k.f_u / z + kRegionMargin;
  const float u = center.x() * k.f_u / center.z() + k.pp_x;
  const float v = center.y() * k.f_v / center.z() + k.pp_y;
  const cv::Rect full(0, 0, k.width, k.height);
  const cv::Rect box(static_cast<int>(u - radius_pixels),
                     static_cast<int>(v - radius_pixels),
                     static_cast<int>(2.0f * radius_pixels) + 1,
                     static_cast<int>(2.0f * radius_pixels) + 1);
  *roi = box & full;
  if (roi->width < 8 || roi->height < 8) return false;
  if (sphere)
    *sphere = cv::Rect(box.x + kRegionMargin, box.y + kRegionMargin,
                       box.width - 2 * kRegionMargin,
                       box.height - 2 * kRegionMargin) &
              full;
  *scale = static_cast<float>(options_.focused_image_size) /
           static_cast<float>(std::max(box.width, box.height));
  return true;
}

void TextureModality::DetectInCurrentImage(bool covering_is_enough) {
  std::vector<cv::KeyPoint> *keypoints = &keypoints_;
  cv::Mat *descriptors = &descriptors_;
  cv::Rect roi, sphere;
  float scale;
  // Cameras hold BGR images of their intrinsics' size, or none yet.
  const cv::Mat &image = color_camera_->image();
  if (image.empty() || !RegionOfInterest(&roi, &scale, &sphere)) {
    keypoints->clear();
    descriptors->release();
    detection_ = {};
    return;
  }
  // The last detection, on this image: the same region at the same scale is
  // the same computation; one whose region covers the body's sphere at
  // nearly this scale found the keypoints a keyframe takes.
  if (detection_.image_index == color_camera_->n_images()) {
    if (detection_.roi == roi && detection_.scale == scale) return;
    if (covering_is_enough && (sphere & detection_.roi) == sphere &&
        std::abs(scale / detection_.scale - 1.0f) < 0.1f)
      return;
  }
  const Stopwatch watch;
  keypoints->clear();
  // Member images: their buffers are reused from frame to frame.
  cv::resize(image(roi), crop_, cv::Size(), scale, scale,
             scale < 1.0f ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::cvtColor(crop_, gray_, cv::COLOR_BGR2GRAY);
  const cv::Mat &gray = gray_;
  if (detector_ == descriptor_) {
    detector_->detectAndCompute(gray, cv::noArray(), *keypoints, *descriptors);
  } else {
    detector_->detect(gray, *keypoints);
    descriptor_->compute(gray, *keypoints, *descriptors);
  }
  for (cv::KeyPoint &keypoint : *keypoints) {
    // cv::resize maps pixel centres: source = (target + 0.5) / scale - 0.5.
    keypoint.pt.x =
        (keypoint.pt.x + 0.5f) / scale - 0.5f + static_cast<float>(roi.x);
    keypoint.pt.y =
        (keypoint.pt.y + 0.5f) / scale - 0.5f + static_cast<float>(roi.y);
  }
  detection_ = {color_camera_->n_images(), roi, scale};
  ++n_detections_;
  timings_.detection += watch.ms();
}

// Keypoints on the body (silhouette at the current pose) with their 3D
// positions from the rendered depth.
void TextureModality::TakeKeyframe() {
  UpdatePoseVariables();
  DetectInCurrentImage(/*covering_is_enough=*/true);
  const std::vector<cv::KeyPoint> &keypoints = keypoints_;
  const cv::Mat &descriptors = descriptors_;
  Keyframe keyframe;
  keyframe.body2camera_rotation = body2camera_pose_.linear();
  keyframe.image_index = color_camera_->n_images();
  const Transform3fA camera2body = body2camera_pose_.inverse();
  // The silhouette renderer follows its own camera; express its points in
  // the color camera's frame.
  const Transform3fA renderer2color = color_camera_->world2camera_pose() *
                                      silhouette_renderer_->camera2world_pose();
  std::vector<int> rows;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Eigen::Vector2f pixel(keypoints[i].pt.x, keypoints[i].pt.y);
    if (silhouette_renderer_->Id(pixel, IDType::kBody) != body().body_id())
      continue;
    const Eigen::Vector3f point = silhouette_renderer_->PointVector(pixel);
    if (!(point.z() > 0.0f)) continue;
    keyframe.points_f_body.push_back(camera2body * (renderer2color * point));
    rows.push_back(static_cast<int>(i));
  }
  if (!rows.empty()) {
    keyframe.descriptors.create(static_cast<int>(rows.size()), descriptors.cols,
                                descriptors.type());
    for (size_t r = 0; r < rows.size(); ++r)
      descriptors.row(rows[r]).copyTo(
          keyframe.descriptors.row(static_cast<int>(r)));
  }
  keyframes_.push_front(std::move(keyframe));
  while (static_cast<int>(keyframes_.size()) > options_.n_keyframes)
    keyframes_.pop_back();
  keyframe_age_ = 0;
  ++n_keyframes_taken_;
}

void TextureModality::StartModality(int /*iteration*/, int /*corr_iteration*/) {
  keyframes_.clear();
  quality_ = -1.0f;
  matched_.clear();
  valid_.clear();
  TakeKeyframe();
}

bool TextureModality::IsUnoccluded(
    const Eigen::Vector3f &center_f_body,
    const internal::RenderedBodyProjector &model_projector) const {
  if (occlusion_handling_suspended_) return true;
  const Eigen::Vector3f center_f_world =
      body().body2world_pose() * center_f_body;
  if (extras_.measure_occlusions) {
    const DepthCamera &depth_camera = *extras_.measure_occlusions;
    const Eigen::Vector3f p = depth_camera.world2camera_pose() * center_f_world;
    if (p.z() > 0.0f) {
      const Intrinsics &k = depth_camera.intrinsics();
      const internal::PixelWindow w = internal::MakeWindow(
          p.x() * k.f_u / p.z() + k.pp_x, p.y() * k.f_v / p.z() + k.pp_y,
          2.0f * options_.occlusion.measured_occlusion_radius * k.f_u / p.z(),
          internal::kMaxOcclusionStrides, k.width, k.height);
      const float min_allowed =
          (p.z() - options_.occlusion.measured_occlusion_threshold) /
          depth_camera.depth_scale();
      if (min_allowed > 0.0f &&
          internal::AnyDepthBelow(depth_camera.image(), w, min_allowed))
        return false;
    }
  }
  float u, v, depth;
  if (model_projector.Project(center_f_body, &u, &v, &depth)) {
    const FocusedRenderer &renderer = *extras_.model_occlusions;
    const VisibilityBuffer &buffer = renderer.buffer();
    if (!buffer.Empty()) {
      const Eigen::Vector2f center =
          renderer.CameraToRendered(Eigen::Vector2f(u, v));
      const internal::PixelWindow w = internal::MakeWindow(
          center.x(), center.y(),
          2.0f * options_.occlusion.modeled_occlusion_radius *
              renderer.camera_intrinsics().f_u * renderer.scale() / depth,
          internal::kMaxOcclusionStrides, buffer.width, buffer.height);
      const float max_inverse_depth = internal::MaxInverseDepth(buffer, w);
      if (max_inverse_depth > 0.0f &&
          1.0f / max_inverse_depth <
              depth - options_.occlusion.modeled_occlusion_threshold)
        return false;
    }
  }
  return true;
}

void TextureModality::CalculateCorrespondences(int /*iteration*/,
                                               int corr_iteration) {
  UpdatePoseVariables();
  variance_ = std::pow(
      ValueForIteration(options_.standard_deviations, corr_iteration), 2.0f);
  if (corr_iteration == 0) {
    // Detect once per frame, near the predicted pose; match every keyframe.
    matched_.clear();
    DetectInCurrentImage(/*covering_is_enough=*/false);
    const std::vector<cv::KeyPoint> &keypoints = keypoints_;
    const cv::Mat &descriptors = descriptors_;
    const Stopwatch watch;
    if (!keypoints.empty()) {
      for (const Keyframe &keyframe : keyframes_) {
        if (keyframe.descriptors.rows < 2) continue;
        matches_.clear();  // knnMatch appends
        matcher_->knnMatch(descriptors, keyframe.descriptors, matches_, 2);
        for (const std::vector<cv::DMatch> &m : matches_) {
          if (m.size() < 2 ||
              !(m[0].distance <
                options_.descriptor_distance_threshold * m[1].distance))
            continue;
          const cv::Point2f &pt = keypoints[m[0].queryIdx].pt;
          matched_.push_back({keyframe.points_f_body[m[0].trainIdx],
                              Eigen::Vector2f(pt.x, pt.y)});
        }
      }
    }
    timings_.matching += watch.ms();
  }
  valid_.clear();
  // Modeled occlusions are looked up where the last render drew the point.
  const internal::RenderedBodyProjector model_projector(
      extras_.model_occlusions, body());
  for (const Correspondence &c : matched_) {
    if ((body2camera_pose_ * c.center_f_body).z() <= 0.0f) continue;
    if (!IsUnoccluded(c.center_f_body, model_projector)) continue;
    valid_.push_back(c);
  }
}

void TextureModality::CalculateGradientAndHessian(int /*iteration*/,
                                                  int corr_iteration,
                                                  int /*opt_iteration*/) {
  UpdatePoseVariables();
  variance_ = std::pow(
      ValueForIteration(options_.standard_deviations, corr_iteration), 2.0f);
  const Intrinsics &k = color_camera_->intrinsics();
  const Eigen::Matrix3f rotation = body2camera_pose_.linear();
  const float c = options_.tukey_norm_constant;
  Vector6f gradient = Vector6f::Zero();
  Matrix6f hessian = Matrix6f::Zero();
  for (const Correspondence &corr : valid_) {
    const Eigen::Vector3f p = corr.center_f_body;
    const Eigen::Vector3f x = body2camera_pose_ * p;
    if (!(x.z() > 0.0f)) continue;
    const float inverse_z = 1.0f / x.z();
    const Eigen::Vector2f projected(x.x() * k.f_u * inverse_z + k.pp_x,
                                    x.y() * k.f_v * inverse_z + k.pp_y);
    const Eigen::Vector2f residual = projected - corr.image_point;
    const float norm = residual.norm();
    if (norm >= c) continue;
    // Tukey's biweight as iteratively reweighted least squares.
    const float tukey = 1.0f - (norm / c) * (norm / c);
    const float weight = tukey * tukey / variance_;
    Eigen::Matrix<float, 2, 3> d_projection;
    d_projection << k.f_u * inverse_z, 0.0f,
        -k.f_u * x.x() * inverse_z * inverse_z, 0.0f, k.f_v * inverse_z,
        -k.f_v * x.y() * inverse_z * inverse_z;
    // The increment moves the body point to Exp(w) p + t: dp = -[p]x w + t.
    Eigen::Matrix<float, 3, 6> d_point;
    d_point.leftCols<3>() = -Skew(p);
    d_point.rightCols<3>().setIdentity();
    const Eigen::Matrix<float, 2, 6> jacobian =
        d_projection * rotation * d_point;
    gradient.noalias() -= weight * jacobian.transpose() * residual;
    hessian.noalias() -= weight * jacobian.transpose() * jacobian;
  }
  gradient_ = gradient;
  hessian_ = hessian;
}

float TextureModality::LogLikelihood(int corr_iteration) const {
  const Intrinsics &k = color_camera_->intrinsics();
  const Transform3fA body2camera =
      color_camera_->world2camera_pose() * body().body2world_pose();
  const float variance = std::pow(
      ValueForIteration(options_.standard_deviations, corr_iteration), 2.0f);
  const float c = options_.tukey_norm_constant;
  double sum = 0.0;
  for (const Correspondence &corr : valid_) {
    const Eigen::Vector3f x = body2camera * corr.center_f_body;
    if (!(x.z() > 0.0f)) continue;
    const float e = (k.Project(x) - corr.image_point).norm() / c;
    // Tukey's biweight loss, c^2 / 6 (1 - (1 - e^2)^3), constant beyond c.
    const float loss =
        c * c / 6.0f * (e < 1.0f ? 1.0f - std::pow(1.0f - e * e, 3.0f) : 1.0f);
    sum -= loss / variance;
  }
  return static_cast<float>(sum);
}

float TextureModality::CalculateQuality() const {
  constexpr float kInlierPixels = 4.0f;
  constexpr int kMinKeyframePoints = 20;
  constexpr float kFullCoverageMatches = 20.0f;
  if (keyframes_.empty() ||
      static_cast<int>(keyframes_.front().points_f_body.size()) <
          kMinKeyframePoints ||
      keyframes_.front().image_index == color_camera_->n_images())
    return -1.0f;
  if (valid_.empty()) return 0.0f;
  const Intrinsics &k = color_camera_->intrinsics();
  int n_inliers = 0;
  for (const Correspondence &c : valid_) {
    const Eigen::Vector3f x = body2camera_pose_ * c.center_f_body;
    if (x.z() > 0.0f && (k.Project(x) - c.image_point).squaredNorm() <
                            kInlierPixels * kInlierPixels)
      ++n_inliers;
  }
  const float n = static_cast<float>(valid_.size());
  return static_cast<float>(n_inliers) / n *
         std::min(1.0f, n / kFullCoverageMatches);
}

void TextureModality::CalculateResults(int /*iteration*/) {
  UpdatePoseVariables();
  quality_ = CalculateQuality();
  ++keyframe_age_;
  const float turned =
      keyframes_.empty()
          ? 10.0f
          : RotationAngle(Eigen::Matrix3f(
                keyframes_.front().body2camera_rotation.transpose() *
                body2camera_pose_.linear()));
  if (turned > options_.max_keyframe_rotation_difference ||
      keyframe_age_ >= options_.max_keyframe_age) {
    // Rendered here, only when a keyframe is due (most frames need none).
    silhouette_renderer_->StartRendering(/*force=*/true);
    TakeKeyframe();
  }
}

void TextureModality::ShowOrSave(const std::string &title, int save_index,
                                 const cv::Mat &image) const {
  internal::ShowOrSaveImage(options_.visualization, name() + " " + title,
                            save_index, image);
}

void TextureModality::VisualizeCorrespondences(int save_index) {
  if (!options_.visualize_correspondences_correspondence) return;
  cv::Mat image = color_camera_->image().clone();
  const Intrinsics &k = color_camera_->intrinsics();
  for (const Correspondence &c : valid_) {
    const Eigen::Vector3f x = body2camera_pose_ * c.center_f_body;
    const cv::Point2f projected(x.x() * k.f_u / x.z() + k.pp_x,
                                x.y() * k.f_v / x.z() + k.pp_y);
    const cv::Point2f measured(c.image_point.x(), c.image_point.y());
    cv::line(image, projected, measured, cv::Scalar(0, 255, 255), 1,
             cv::LINE_AA);
    cv::circle(image, measured, 2, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
    cv::circle(image, projected, 2, cv::Scalar(255, 0, 0), -1, cv::LINE_AA);
  }
  ShowOrSave("correspondences", save_index, image);
}

void TextureModality::VisualizeOptimization(int save_index) {
  if (!options_.visualize_correspondences_optimization) return;
  VisualizeCorrespondences(save_index);
}

namespace {

// Draws body points projected with `body2camera` and `intrinsics`, mapped by
// `to_image` (identity for camera images, CameraToRendered for renders).
template <typename ToImage>
void DrawPoints(const std::vector<Eigen::Vector3f> &points_f_body,
                const Transform3fA &body2camera, const Intrinsics &k,
                ToImage to_image, cv::Mat *image) {
  if (image->channels() == 1) cv::cvtColor(*image, *image, cv::COLOR_GRAY2BGR);
  for (const Eigen::Vector3f &p : points_f_body) {
    const Eigen::Vector3f x = body2camera * p;
    if (x.z() <= 0.0f) continue;
    const Eigen::Vector2f pixel = to_image(Eigen::Vector2f(
        x.x() * k.f_u / x.z() + k.pp_x, x.y() * k.f_v / x.z() + k.pp_y));
    cv::circle(*image, cv::Point2f(pixel.x(), pixel.y()), 2,
               cv::Scalar(0, 255, 0), -1, cv::LINE_AA);
  }
}

}  // namespace

void TextureModality::VisualizeResults(int save_index) {
  if (keyframes_.empty()) return;
  const std::vector<Eigen::Vector3f> &points = keyframes_.front().points_f_body;
  auto identity = [](const Eigen::Vector2f &p) { return p; };
  if (options_.visualize_points_result) {
    cv::Mat image = color_camera_->image().clone();
    DrawPoints(points, body2camera_pose_, color_camera_->intrinsics(), identity,
               &image);
    ShowOrSave("keyframe points", save_index, image);
  }
  const float min_depth = options_.visualization_min_depth;
  const float max_depth = options_.visualization_max_depth;
  if (options_.visualize_points_depth_image_result &&
      extras_.measure_occlusions) {
    const DepthCamera &camera = *extras_.measure_occlusions;
    cv::Mat image = camera.NormalizedDepthImage(min_depth, max_depth);
    DrawPoints(points, camera.world2camera_pose() * body().body2world_pose(),
               camera.intrinsics(), identity, &image);
    ShowOrSave("keyframe points on the depth image", save_index, image);
  }
  auto draw_on_render = [&](const FocusedRenderer &renderer, cv::Mat image,
                            const std::string &title) {
    DrawPoints(
        points, renderer.world2camera_pose() * body().body2world_pose(),
        renderer.camera_intrinsics(),
        [&](const Eigen::Vector2f &p) { return renderer.CameraToRendered(p); },
        &image);
    ShowOrSave(title, save_index, image);
  };
  if (options_.visualize_points_silhouette_rendering_result)
    draw_on_render(*silhouette_renderer_,
                   silhouette_renderer_->IdImage(IDType::kBody) * 255,
                   "keyframe points on the silhouette");
  if (options_.visualize_points_depth_rendering_result &&
      extras_.model_occlusions)
    draw_on_render(
        *extras_.model_occlusions,
        extras_.model_occlusions->NormalizedDepthImage(min_depth, max_depth),
        "keyframe points on the depth rendering");
}

}  // namespace kinetrack
