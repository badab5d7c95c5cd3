// SPDX-License-Identifier: MIT
// The texture modality (ICG+, Stoiber et al., "Fusing Visual Appearance and
// Geometry for Multi-Modality 6DoF Object Tracking", IROS 2023): keypoints
// detected around the body in the current image are matched to those of a
// keyframe whose 3D positions (body frame) come from the body rendered at the
// keyframe's pose; Tukey-robust reprojection residuals give the gradient and
// Hessian. A new keyframe is taken when the body has turned by more than
// max_keyframe_rotation_difference or the keyframe is max_keyframe_age
// frames old; the last n_keyframes are matched.
#ifndef KINETRACK_MODALITY_TEXTURE_MODALITY_H_
#define KINETRACK_MODALITY_TEXTURE_MODALITY_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/modality.h>
#include <kinetrack/render/renderer.h>

#include <algorithm>
#include <deque>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

namespace cv {
class Feature2D;
class DescriptorMatcher;
class KeyPoint;
}  // namespace cv

namespace kinetrack {
namespace internal {
class RenderedBodyProjector;
}  // namespace internal

/// M3T's descriptor_type numbers: detector and descriptor pairs.
enum class DescriptorType {
  kBrisk = 0,    ///< BRISK detector and descriptor
  kDaisy = 1,    ///< ORB detector, DAISY descriptor (OpenCV xfeatures2d)
  kFreak = 2,    ///< ORB detector, FREAK descriptor (OpenCV xfeatures2d)
  kSift = 3,     ///< SIFT detector and descriptor
  kOrb = 4,      ///< ORB detector and descriptor
  kOrbCuda = 5,  ///< ORB on the GPU (OpenCV built with CUDA)
  kSiftCuda = 6  ///< SIFT on the GPU (OpenCV built with CUDA)
};
/// "BRISK", "DAISY", "FREAK", "SIFT", "ORB", "ORB_CUDA", "SIFT_CUDA".
const char *DescriptorTypeName(DescriptorType type);

/// Metafiles hold M3T's numbers (or these names).
template <>
struct MetafileEnum<DescriptorType> {
  static const std::vector<MetafileEnumValue<DescriptorType>> &values() {
    static const std::vector<MetafileEnumValue<DescriptorType>> kValues = {
        {DescriptorType::kBrisk, 0, "BRISK"},
        {DescriptorType::kDaisy, 1, "DAISY"},
        {DescriptorType::kFreak, 2, "FREAK"},
        {DescriptorType::kSift, 3, "SIFT"},
        {DescriptorType::kOrb, 4, "ORB"},
        {DescriptorType::kOrbCuda, 5, "ORB_CUDA"},
        {DescriptorType::kSiftCuda, 6, "SIFT_CUDA"}};
    return kValues;
  }
};

struct TextureModalityOptions {
  /// Keypoints: 0 BRISK, 1 DAISY, 2 FREAK (xfeatures2d), 3 SIFT, 4 ORB, 5
  /// ORB_CUDA, 6 SIFT_CUDA (CUDA OpenCV).
  DescriptorType descriptor_type = DescriptorType::kOrb;
  int focused_image_size =
      200;  ///< Side of the crop around the body in which keypoints are
            ///< detected, pixels; a body larger than this in the image is
            ///< downsampled, which costs keypoint precision (400 for a body
            ///< ~350 px wide: 0.3 instead of 1 degree texture-only, +0.4 ms).
  /// Ratio test: the best match must be closer than this times the second.
  float descriptor_distance_threshold = 0.7f;
  float tukey_norm_constant = 20.0f;  ///< Reprojection error (pixels) beyond
                                      ///< which a match has no influence.
  std::vector<float> standard_deviations = {
      15.0f, 5.0f};  ///< User standard deviations per correspondence iteration,
                     ///< pixels.
  float max_keyframe_rotation_difference =
      0.174532925f;  ///< New keyframe once the body turned this much (rad)
                     ///< relative to the camera.
  int max_keyframe_age = 100;  ///< New keyframe after this many frames.
  /// Keyframes kept and matched.
  int n_keyframes = 1;
  /// ORB: keypoints per image.
  int orb_n_features = 300;
  /// ORB: pyramid scale factor.
  float orb_scale_factor = 1.2f;
  /// ORB: pyramid levels.
  int orb_n_levels = 3;
  /// BRISK: AGAST detection threshold.
  int brisk_threshold = 25;
  /// BRISK: detection octaves.
  int brisk_octave = 3;
  /// BRISK: sampling pattern scale.
  float brisk_pattern_scale = 0.6f;
  /// DAISY: descriptor radius, pixels.
  float daisy_radius = 7.0f;
  /// DAISY: radial quantization.
  int daisy_q_radius = 3;
  /// DAISY: angular quantization.
  int daisy_q_theta = 4;
  /// DAISY: histogram quantization.
  int daisy_q_hist = 8;
  /// FREAK: normalize orientation.
  bool freak_orientation_normalized = true;
  /// FREAK: normalize scale.
  bool freak_scale_normalized = true;
  /// FREAK: pattern scale.
  float freak_pattern_scale = 18.0f;
  /// FREAK: octaves covered.
  int freak_n_octaves = 4;
  /// SIFT: keypoints kept (0 all).
  int sift_n_features = 0;
  /// SIFT: layers per octave.
  int sift_n_octave_layers = 5;
  /// SIFT: contrast threshold.
  double sift_contrast_threshold = 0.04;
  /// SIFT: edge threshold.
  double sift_edge_threshold = 10.0;
  /// SIFT: Gaussian sigma of the first octave.
  double sift_sigma = 0.7;
  /// Radii and thresholds of the occlusion checks (M3T's flat keys).
  OcclusionOptions occlusion;
  /// Visualization (M3T's switch): correspondences correspondence.
  bool visualize_correspondences_correspondence = false;
  /// Visualization (M3T's switch): correspondences optimization.
  bool visualize_correspondences_optimization = false;
  /// Visualization (M3T's switch): points result.
  bool visualize_points_result = false;
  /// Visualization (M3T's switch): points depth image result.
  bool visualize_points_depth_image_result = false;
  /// Visualization (M3T's switch): points silhouette rendering result.
  bool visualize_points_silhouette_rendering_result = false;
  /// Visualization (M3T's switch): points depth rendering result.
  bool visualize_points_depth_rendering_result = false;
  /// Depth (m) shown white in visualizations.
  float visualization_min_depth = 0.0f;
  /// Depth (m) shown black in visualizations.
  float visualization_max_depth = 1.0f;
  /// Visualization keys every modality has (M3T's flat keys).
  ModalityVisualizationOptions visualization;

  /// Throws Error naming the key; also for descriptor types this build of
  /// OpenCV does not provide.
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("descriptor_type", &descriptor_type);
    v.Optional("focused_image_size", &focused_image_size);
    v.Optional("descriptor_distance_threshold", &descriptor_distance_threshold);
    v.Optional("tukey_norm_constant", &tukey_norm_constant);
    v.Optional("standard_deviations", &standard_deviations);
    v.Optional("max_keyframe_rotation_difference",
               &max_keyframe_rotation_difference);
    v.Optional("max_keyframe_age", &max_keyframe_age);
    v.Optional("n_keyframes", &n_keyframes);
    v.Optional("orb_n_features", &orb_n_features);
    v.Optional("orb_scale_factor", &orb_scale_factor);
    v.Optional("orb_n_levels", &orb_n_levels);
    v.Optional("brisk_threshold", &brisk_threshold);
    v.Optional("brisk_octave", &brisk_octave);
    v.Optional("brisk_pattern_scale", &brisk_pattern_scale);
    v.Optional("daisy_radius", &daisy_radius);
    v.Optional("daisy_q_radius", &daisy_q_radius);
    v.Optional("daisy_q_theta", &daisy_q_theta);
    v.Optional("daisy_q_hist", &daisy_q_hist);
    v.Optional("freak_orientation_normalized", &freak_orientation_normalized);
    v.Optional("freak_scale_normalized", &freak_scale_normalized);
    v.Optional("freak_pattern_scale", &freak_pattern_scale);
    v.Optional("freak_n_octaves", &freak_n_octaves);
    v.Optional("sift_n_features", &sift_n_features);
    v.Optional("sift_n_octave_layers", &sift_n_octave_layers);
    v.Optional("sift_contrast_threshold", &sift_contrast_threshold);
    v.Optional("sift_edge_threshold", &sift_edge_threshold);
    v.Optional("sift_sigma", &sift_sigma);
    occlusion.Visit(v);
    v.Optional("visualize_correspondences_correspondence",
               &visualize_correspondences_correspondence);
    v.Optional("visualize_correspondences_optimization",
               &visualize_correspondences_optimization);
    v.Optional("visualize_points_result", &visualize_points_result);
    v.Optional("visualize_points_depth_image_result",
               &visualize_points_depth_image_result);
    v.Optional("visualize_points_silhouette_rendering_result",
               &visualize_points_silhouette_rendering_result);
    v.Optional("visualize_points_depth_rendering_result",
               &visualize_points_depth_rendering_result);
    v.Optional("visualization_min_depth", &visualization_min_depth);
    v.Optional("visualization_max_depth", &visualization_max_depth);
    visualization.Visit(v);
  }
};

/// Optional inputs (M3T's measure_occlusions and model_occlusions).
struct TextureModalityExtras {
  const DepthCamera *measure_occlusions = nullptr;
  FocusedRenderer *model_occlusions = nullptr;  ///< focused depth renderer
};

class TextureModality : public Modality {
 public:
  using Options = TextureModalityOptions;
  using Extras = TextureModalityExtras;

  /// A keypoint of the current image matched to a keyframe point.
  struct Correspondence {
    Eigen::Vector3f center_f_body;  ///< keyframe point
    Eigen::Vector2f image_point;    ///< matched keypoint, camera pixels
  };
  struct Keyframe {
    std::vector<Eigen::Vector3f> points_f_body;
    cv::Mat descriptors;  ///< one row per point
    Eigen::Matrix3f body2camera_rotation;
    /// The colour camera's n_images() when the keyframe was taken.
    int image_index = 0;
  };

  /// `silhouette_renderer` (id_type body) reconstructs keyframe points; it
  /// must reference `body`. Throws Error for inconsistent references.
  TextureModality(std::string name, const Body &body,
                  const ColorCamera &color_camera,
                  FocusedSilhouetteRenderer &silhouette_renderer,
                  const Options &options = {}, const Extras &extras = {});
  ~TextureModality() override;

  void StartModality(int iteration, int corr_iteration) override;
  void CalculateCorrespondences(int iteration, int corr_iteration) override;
  void CalculateGradientAndHessian(int iteration, int corr_iteration,
                                   int opt_iteration) override;
  void CalculateResults(int iteration) override;
  void VisualizeCorrespondences(int save_index) override;
  void VisualizeOptimization(int save_index) override;
  void VisualizeResults(int save_index) override;

  std::vector<Renderer *> start_modality_renderers() const override;
  std::vector<Renderer *> correspondence_renderers() const override;
  std::vector<const Camera *> cameras() const override;
  int n_correspondences() const override {
    return static_cast<int>(valid_.size());
  }
  /// Of the matches of the last step that passed the checks, the share whose
  /// reprojection at the final pose lies within 4 pixels of its keypoint,
  /// scaled down below 20 matches; -1 while the keyframe holds fewer than
  /// 20 points, where the texture says too little to judge the pose, or
  /// was taken from the current image, whose keypoints match themselves at
  /// any pose (docs/tracker.md, "Tracking quality").
  float quality() const override { return quality_; }
  bool quality_follows_track() const override { return true; }

  const Options &options() const { return options_; }
  int n_scheduled_iterations() const override {
    return static_cast<int>(options_.standard_deviations.size());
  }
  const std::deque<Keyframe> &keyframes() const { return keyframes_; }
  /// Matches of the last correspondence step that passed the checks.
  const std::vector<Correspondence> &correspondences() const { return valid_; }
  /// Keyframes taken so far (the first one at start).
  int n_keyframes_taken() const { return n_keyframes_taken_; }
  /// Keypoint detections run so far: one per image, and one more for a
  /// keyframe only where the body moved out of the region detected in
  /// (or to another scale) during the step.
  int n_detections() const { return n_detections_; }
  /// Milliseconds spent so far detecting keypoints (current images and
  /// keyframes) and matching them; the rest of the work is optimization.
  struct Timings {
    double detection = 0.0, matching = 0.0;
  };
  const Timings &timings() const { return timings_; }
  /// Replaces the correspondences until the next correspondence step (tests,
  /// or matches found elsewhere).
  void set_correspondences(std::vector<Correspondence> correspondences) {
    matched_ = correspondences;
    valid_ = std::move(correspondences);
  }
  /// Log-likelihood of the current correspondences at the current pose:
  /// minus the Tukey losses over the variance of `corr_iteration`. Its
  /// derivative is gradient().
  float LogLikelihood(int corr_iteration) const;

 private:
  float CalculateQuality() const;
  void UpdatePoseVariables();
  bool RegionOfInterest(cv::Rect *roi, float *scale,
                        cv::Rect *sphere = nullptr) const;
  /// Keypoints and descriptors of the current image around the body, into
  /// keypoints_ and descriptors_. The last detection is kept where it was
  /// made on this image in the same region at the same scale; with
  /// `covering_is_enough` (a keyframe) also where its region covered the
  /// body's sphere at a scale within 10%.
  void DetectInCurrentImage(bool covering_is_enough);
  void TakeKeyframe();
  bool IsUnoccluded(
      const Eigen::Vector3f &center_f_body,
      const internal::RenderedBodyProjector &model_projector) const;
  void ShowOrSave(const std::string &title, int save_index,
                  const cv::Mat &image) const;

  const ColorCamera *color_camera_;
  FocusedSilhouetteRenderer *silhouette_renderer_;
  Options options_;
  Extras extras_;
  cv::Ptr<cv::Feature2D> detector_, descriptor_;
  cv::Ptr<cv::DescriptorMatcher> matcher_;
  std::deque<Keyframe> keyframes_;
  std::vector<Correspondence> matched_, valid_;
  // Per-frame buffers, kept so that their memory is reused.
  cv::Mat crop_, gray_, descriptors_;
  std::vector<cv::KeyPoint> keypoints_;
  struct Detection {
    int image_index = -1;  ///< the colour camera's n_images()
    cv::Rect roi;
    float scale = 0.0f;
  };
  Detection detection_;  ///< what keypoints_ and descriptors_ hold
  int n_detections_ = 0;
  std::vector<std::vector<cv::DMatch>> matches_;
  Eigen::Vector3f center_f_body_ =
      Eigen::Vector3f::Zero();  ///< bounding sphere
  float radius_ = 0.0f;
  Transform3fA body2camera_pose_ = Transform3fA::Identity();
  float variance_ = 1.0f;
  float quality_ = -1.0f;
  int keyframe_age_ = 0;
  int n_keyframes_taken_ = 0;
  Timings timings_;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODALITY_TEXTURE_MODALITY_H_
