// SPDX-License-Identifier: MIT
// The region modality (SRT3D): sparse correspondence lines along the model's
// contour normals, pixel-wise posteriors from color histograms, a smoothed
// step function, a discrete distribution over contour positions at several
// scales and its Gaussian approximation.
#ifndef KINETRACK_MODALITY_REGION_MODALITY_H_
#define KINETRACK_MODALITY_REGION_MODALITY_H_

#include <kinetrack/modality/color_histograms.h>
#include <kinetrack/modality/modality.h>
#include <kinetrack/model/region_model.h>

#include <algorithm>
#include <array>
#include <memory>
#include <optional>

namespace kinetrack {
namespace internal {
class RenderedBodyProjector;
}  // namespace internal

struct RegionModalityLimits {
  static constexpr int kMaxFunctionLength = 32;
  static constexpr int kMaxDistributionLength = 64;
};

/// M3T's RegionModality keys and defaults.
struct RegionModalityOptions {
  int n_lines_max = 200;               ///< correspondence lines
  bool use_adaptive_coverage = false;  ///< Scale the number of lines or points
                                       ///< with the visible contour or surface.
  float reference_contour_length =
      0.0f;  ///< Contour length (m) that gets n_lines_max lines; <= 0: the
             ///< longest.
  float min_continuous_distance =
      3.0f;                 ///< segments the regions must extend on both sides
  int function_length = 8;  ///< segments of the smoothed step function
  int distribution_length = 12;  ///< Discrete contour positions per line.
  float function_amplitude =
      0.43f;  ///< Global uncertainty of the step function (< 0.5).
  float function_slope =
      0.5f;  ///< Local uncertainty (smoothness) of the step function.
  float learning_rate =
      1.3f;  ///< step of the local (finite-difference) iterations
  int n_global_iterations =
      1;  ///< update iterations with the Gaussian approximation
  std::vector<int> scales = {
      6, 4, 2, 1};  ///< pixels per segment, per correspondence iteration
  /// User standard deviations per correspondence iteration, pixels.
  std::vector<float> standard_deviations = {15.0f, 5.0f, 3.5f, 1.5f};
  int n_histogram_bins =
      16;  ///< Bins per channel of the modality's own histograms.
  float learning_rate_f =
      0.2f;  ///< Weight of a new frame in the foreground histogram.
  float learning_rate_b =
      0.2f;  ///< Weight of a new frame in the background histogram.
  float unconsidered_line_length =
      0.5f;  ///< pixels next to the contour not used for histograms
  float max_considered_line_length =
      20.0f;  ///< Pixels on each side used for the histograms.
  float measured_depth_offset_radius =
      0.01f;  ///< Radius (m) of the model's depth offset for measured
              ///< occlusions.
  float modeled_depth_offset_radius =
      0.01f;  ///< Radius (m) of the model's depth offset for modeled
              ///< occlusions.
  /// Radii and thresholds of the occlusion checks (M3T's flat keys).
  OcclusionOptions occlusion;
  int n_unoccluded_iterations =
      10;  ///< iterations after start without occlusion handling
  int min_n_unoccluded_lines =
      0;  ///< fewer valid lines: retry without occlusion handling
  /// Kinetrack extension: where the noise of the colour image's grey values
  /// (estimated on every 10th image) exceeds 10 grey levels, lines and
  /// histograms read the image smoothed by a Gaussian of 1 pixel: more
  /// frames tracked, less precisely (docs/eval.md, "Smoothing noisy
  /// images"). Off, as in M3T and in the evaluator's presets.
  bool smooth_noisy_images = false;
  // Visualizations (M3T's switches).
  /// Visualization (M3T's switch): lines correspondence.
  bool visualize_lines_correspondence = false;
  /// Visualization (M3T's switch): points correspondence.
  bool visualize_points_correspondence = false;
  /// Visualization (M3T's switch): points depth image correspondence.
  bool visualize_points_depth_image_correspondence = false;
  /// Visualization (M3T's switch): points depth rendering correspondence.
  bool visualize_points_depth_rendering_correspondence = false;
  /// Visualization (M3T's switch): points silhouette rendering correspondence.
  bool visualize_points_silhouette_rendering_correspondence = false;
  /// Visualization (M3T's switch): points optimization.
  bool visualize_points_optimization = false;
  /// Visualization (M3T's switch): points histogram image optimization.
  bool visualize_points_histogram_image_optimization = false;
  /// Visualization (M3T's switch): points result.
  bool visualize_points_result = false;
  /// Visualization (M3T's switch): points histogram image result.
  bool visualize_points_histogram_image_result = false;
  /// Depth (m) shown white in visualizations.
  float visualization_min_depth = 0.0f;
  /// Depth (m) shown black in visualizations.
  float visualization_max_depth = 1.0f;
  /// Visualization keys every modality has (M3T's flat keys).
  ModalityVisualizationOptions visualization;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("n_lines_max", &n_lines_max);
    v.Optional("use_adaptive_coverage", &use_adaptive_coverage);
    v.Optional("reference_contour_length", &reference_contour_length);
    v.Optional("min_continuous_distance", &min_continuous_distance);
    v.Optional("function_length", &function_length);
    v.Optional("distribution_length", &distribution_length);
    v.Optional("function_amplitude", &function_amplitude);
    v.Optional("function_slope", &function_slope);
    v.Optional("learning_rate", &learning_rate);
    v.Optional("n_global_iterations", &n_global_iterations);
    v.Optional("scales", &scales);
    v.Optional("standard_deviations", &standard_deviations);
    v.Optional("n_histogram_bins", &n_histogram_bins);
    v.Optional("learning_rate_f", &learning_rate_f);
    v.Optional("learning_rate_b", &learning_rate_b);
    v.Optional("unconsidered_line_length", &unconsidered_line_length);
    v.Optional("max_considered_line_length", &max_considered_line_length);
    v.Optional("measured_depth_offset_radius", &measured_depth_offset_radius);
    v.Optional("modeled_depth_offset_radius", &modeled_depth_offset_radius);
    occlusion.Visit(v);
    v.Optional("n_unoccluded_iterations", &n_unoccluded_iterations);
    v.Optional("min_n_unoccluded_lines", &min_n_unoccluded_lines);
    v.Optional("smooth_noisy_images", &smooth_noisy_images);
    v.Optional("visualize_lines_correspondence",
               &visualize_lines_correspondence);
    v.Optional("visualize_points_correspondence",
               &visualize_points_correspondence);
    v.Optional("visualize_points_depth_image_correspondence",
               &visualize_points_depth_image_correspondence);
    v.Optional("visualize_points_depth_rendering_correspondence",
               &visualize_points_depth_rendering_correspondence);
    v.Optional("visualize_points_silhouette_rendering_correspondence",
               &visualize_points_silhouette_rendering_correspondence);
    v.Optional("visualize_points_optimization", &visualize_points_optimization);
    v.Optional("visualize_points_histogram_image_optimization",
               &visualize_points_histogram_image_optimization);
    v.Optional("visualize_points_result", &visualize_points_result);
    v.Optional("visualize_points_histogram_image_result",
               &visualize_points_histogram_image_result);
    v.Optional("visualization_min_depth", &visualization_min_depth);
    v.Optional("visualization_max_depth", &visualization_max_depth);
    visualization.Visit(v);
  }
};

/// Optional inputs (M3T's measure_occlusions, model_occlusions,
/// use_region_checking and use_shared_color_histograms references).
struct RegionModalityExtras {
  const DepthCamera *measure_occlusions =
      nullptr;  ///< depth camera near the color camera
  FocusedRenderer *model_occlusions = nullptr;  ///< focused depth renderer
  FocusedSilhouetteRenderer *region_checking =
      nullptr;  ///< id_type must be region (1)
  ColorHistograms *shared_color_histograms = nullptr;
};

class RegionModality : public Modality {
 public:
  static constexpr int kMaxFunctionLength =
      RegionModalityLimits::kMaxFunctionLength;
  static constexpr int kMaxDistributionLength =
      RegionModalityLimits::kMaxDistributionLength;

  using Options = RegionModalityOptions;
  using Extras = RegionModalityExtras;

  /// One correspondence line (public for tests and visualization).
  struct Line {
    Eigen::Vector3f center_f_body;
    float center_u,
        center_v;  ///< projected contour point when the line was sampled
    float normal_u, normal_v;  ///< unit image normal, outwards
    float delta_r;  ///< line midpoint minus contour point, pixels along the
                    ///< normal
    float normal_component_to_scale;  ///< |major normal component| / scale
    float mean;               ///< distribution mean, segments from the midpoint
    float measured_variance;  ///< distribution variance, segments^2
    /// The line's weight in this correspondence iteration's gradient (the
    /// user's standard deviation, in segments), and that over
    /// measured_variance in its Hessian; set with the distribution.
    float weight, hessian_weight;
    /// The last update iteration's log ratio of the distribution at
    /// log_upper and the position below it (-1: none yet), which the next
    /// update iteration reuses when it looks up the same positions.
    int log_upper;
    float log_ratio;  ///< see log_upper
    std::array<float, kMaxDistributionLength> distribution;
  };

  /// Throws Error if options or references are inconsistent (the model is
  /// of another body, a renderer does not reference the body, ...).
  RegionModality(std::string name, const Body &body,
                 const ColorCamera &color_camera,
                 const RegionModel &region_model, const Options &options = {},
                 const Extras &extras = {});

  void StartModality(int iteration, int corr_iteration) override;
  void CalculateCorrespondences(int iteration, int corr_iteration) override;
  void CalculateGradientAndHessian(int iteration, int corr_iteration,
                                   int opt_iteration) override;
  void CalculateResults(int iteration) override;
  void VisualizeCorrespondences(int save_index) override;
  void VisualizeOptimization(int save_index) override;
  void VisualizeResults(int save_index) override;

  std::vector<Renderer *> start_modality_renderers() const override {
    return Renderers();
  }
  std::vector<Renderer *> correspondence_renderers() const override {
    return Renderers();
  }
  std::vector<Renderer *> results_renderers() const override {
    return Renderers();
  }
  std::vector<const Camera *> cameras() const override;
  ColorHistograms *shared_color_histograms() const override {
    return extras_.shared_color_histograms;
  }
  int n_correspondences() const override {
    return static_cast<int>(lines_.size());
  }
  /// The mean over the last step's lines of the posterior mass of the
  /// contour within 1.5 segments of where the final pose puts it (1: every
  /// line peaks there; a flat distribution scores 0), scaled down when fewer
  /// than 30 lines were found.
  float quality() const override { return quality_; }
  /// The same for the current lines and pose (computed, not cached).
  float CalculateQuality() const;

  const Options &options() const { return options_; }
  int n_scheduled_iterations() const override {
    return static_cast<int>(
        std::max(options_.scales.size(), options_.standard_deviations.size()));
  }
  const RegionModel &region_model() const { return *region_model_; }
  const ColorCamera &color_camera() const { return *color_camera_; }
  const ColorHistograms &color_histograms() const { return *histograms_; }
  const std::vector<Line> &lines() const { return lines_; }
  /// The predicted contour position on a line at the body's current pose, in
  /// segments from the line midpoint (the quantity the likelihood models).
  float PredictedContourPosition(const Line &line) const;
  /// log of the modality's likelihood at the body's current pose for the
  /// current lines under the Gaussian approximation (tests, diagnostics).
  float GaussianLogLikelihood(int corr_iteration) const;

 private:
  struct Step;  // per correspondence-iteration constants
  float PredictedContourPosition(const Line &line,
                                 const Transform3fA &body2camera) const;
  std::vector<Renderer *> Renderers() const;
  void UpdatePoseVariables();
  void SetIteration(int corr_iteration);
  int NumberOfLines(const RegionModel::View &view) const;
  // `threshold_shift` (m) moves measured_occlusion_threshold's boundary:
  // positive flags more lines occluded.
  bool IsLineUnoccludedMeasured(const Eigen::Vector3f &center_f_body,
                                float depth_offset,
                                float threshold_shift = 0.0f) const;
  // Render lookups take the model point: they look where the last render
  // drew it (and pass where the body was not rendered).
  bool IsLineUnoccludedModeled(const internal::RenderedBodyProjector &projector,
                               const Eigen::Vector3f &center_f_body,
                               float depth_offset) const;
  bool IsRegionSufficient(const internal::RenderedBodyProjector &projector,
                          const RegionModel::DataPoint &point) const;
  void DynamicRegionDistances(const internal::RenderedBodyProjector &projector,
                              const RegionModel::DataPoint &point,
                              float *foreground, float *background) const;
  bool SampleSegments(Line *line, float *segments_f, float *segments_b) const;
  void ComputeDistribution(const float *segments_f, const float *segments_b,
                           Line *line) const;
  void AddLinePixelColorsToHistograms(bool handle_occlusions);
  void ShowOrSave(const std::string &title, int save_index,
                  const cv::Mat &image) const;
  cv::Mat DrawLinesImage(bool draw_lines) const;

  const ColorCamera *color_camera_;
  const RegionModel *region_model_;
  // The model view of the last lookup: kept while still about as close as
  // the closest one (ClosestView's hysteresis), -1 after a start.
  int view_index_ = -1;
  /// The model's view view_index_, decoded (the model keeps views compact).
  RegionModel::View view_;
  int decoded_view_index_ = -1;
  const RegionModel::View &DecodedView();
  // Measured-occlusion state of the last pass, per line of view
  // measured_view_ (the hysteresis of CalculateCorrespondences).
  static constexpr float kOcclusionHysteresis = 0.25f;  // of the threshold
  int measured_view_ = -1;
  std::vector<uint8_t> measured_occluded_, occluded_now_;
  Options options_;
  Extras extras_;
  // The id that region checking expects on the body's side of the contour:
  // its region id, or its body id if the renderer draws body ids.
  uint8_t checked_silhouette_id_ = 0;
  std::unique_ptr<ColorHistograms> own_histograms_;
  ColorHistograms *histograms_;
  float max_contour_length_ = 0.0f;

  // Lookup tables and constants.
  std::array<float, kMaxFunctionLength> function_f_{}, function_b_{};
  int line_length_in_segments_ = 0;
  float min_expected_variance_ = 0.0f;

  // Per iteration.
  int scale_ = 1;
  int line_length_ = 0;    // pixels
  float variance_ = 1.0f;  // user standard deviation squared, pixels^2

  // Per pose.
  Transform3fA body2camera_pose_ = Transform3fA::Identity();
  Transform3fA body2depth_camera_pose_ = Transform3fA::Identity();
  int first_iteration_ = 0;

  std::vector<Line> lines_;
  float quality_ = -1.0f;

  // smooth_noisy_images: the image lines and histograms read (the camera's,
  // or smoothed_ where noisy), decided once per image.
  const cv::Mat &LineImage();
  int noise_image_index_ = -1, smoothed_index_ = -1;
  float image_noise_ = 0.0f;
  cv::Mat smoothed_;
  std::vector<float> noise_samples_;
  const cv::Mat *line_image_ = nullptr;

 public:
  /// smooth_noisy_images: the noise of the last image read, in grey levels
  /// (0 before the first).
  float image_noise() const { return image_noise_; }
  /// Whether the last image was read smoothed.
  bool image_smoothed() const { return line_image_ == &smoothed_; }
};

}  // namespace kinetrack

#endif  // KINETRACK_MODALITY_REGION_MODALITY_H_
