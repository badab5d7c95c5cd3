// SPDX-License-Identifier: MIT
// The depth modality (ICG): sparse model surface points matched to the
// nearest measured points within a search window of the depth image, and a
// point-to-plane likelihood whose uncertainty grows with depth.
#ifndef KINETRACK_MODALITY_DEPTH_MODALITY_H_
#define KINETRACK_MODALITY_DEPTH_MODALITY_H_

#include <kinetrack/modality/modality.h>
#include <kinetrack/model/depth_model.h>

#include <algorithm>

namespace kinetrack {
namespace internal {
class RenderedBodyProjector;
}  // namespace internal

/// M3T's DepthModality keys and defaults.
struct DepthModalityOptions {
  /// Model points used per iteration.
  int n_points_max = 200;
  bool use_adaptive_coverage =
      false;  ///< scale the point count with the visible surface
  bool use_depth_scaling =
      false;  ///< distances and radii scale with depth (per metre)
  float reference_surface_area =
      0.0f;  ///< Surface area (m^2) that gets n_points_max points; <= 0: the
             ///< largest.
  float stride_length =
      0.005f;  ///< Spacing (m) of samples in the correspondence search window.
  /// Search radius (m) per correspondence iteration.
  std::vector<float> considered_distances = {0.05f, 0.02f,
                                             0.01f};  ///< m, per iteration
  /// User standard deviations per correspondence iteration, m at 1 m distance.
  std::vector<float> standard_deviations = {0.05f, 0.03f, 0.02f};
  bool measure_occlusions = false;  ///< Drop points whose measured depth shows
                                    ///< something in front of the body.
  /// Radius (m) of the model's depth offset for measured occlusions.
  float measured_depth_offset_radius = 0.01f;
  /// Radius (m) of the model's depth offset for modeled occlusions.
  float modeled_depth_offset_radius = 0.01f;
  /// Radii and thresholds of the occlusion checks (M3T's flat keys).
  OcclusionOptions occlusion;
  /// Iterations after start without occlusion handling.
  int n_unoccluded_iterations = 10;
  /// Fewer valid points: retry without occlusion handling.
  int min_n_unoccluded_points = 0;
  /// Visualization (M3T's switch): correspondences correspondence.
  bool visualize_correspondences_correspondence = false;
  /// Visualization (M3T's switch): points correspondence.
  bool visualize_points_correspondence = false;
  /// Visualization (M3T's switch): points depth rendering correspondence.
  bool visualize_points_depth_rendering_correspondence = false;
  /// Visualization (M3T's switch): points silhouette rendering correspondence.
  bool visualize_points_silhouette_rendering_correspondence = false;
  /// Visualization (M3T's switch): points optimization.
  bool visualize_points_optimization = false;
  /// Visualization (M3T's switch): points result.
  bool visualize_points_result = false;
  /// Depth (m) shown white in visualizations.
  float visualization_min_depth = 0.0f;
  /// Depth (m) shown black in visualizations.
  float visualization_max_depth = 1.0f;
  /// Visualization keys every modality has (M3T's flat keys).
  ModalityVisualizationOptions visualization;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("n_points_max", &n_points_max);
    v.Optional("use_adaptive_coverage", &use_adaptive_coverage);
    v.Optional("use_depth_scaling", &use_depth_scaling);
    v.Optional("reference_surface_area", &reference_surface_area);
    v.Optional("stride_length", &stride_length);
    v.Optional("considered_distances", &considered_distances);
    v.Optional("standard_deviations", &standard_deviations);
    v.Optional("measure_occlusions", &measure_occlusions);
    v.Optional("measured_depth_offset_radius", &measured_depth_offset_radius);
    v.Optional("modeled_depth_offset_radius", &modeled_depth_offset_radius);
    occlusion.Visit(v);
    v.Optional("n_unoccluded_iterations", &n_unoccluded_iterations);
    v.Optional("min_n_unoccluded_points", &min_n_unoccluded_points);
    v.Optional("visualize_correspondences_correspondence",
               &visualize_correspondences_correspondence);
    v.Optional("visualize_points_correspondence",
               &visualize_points_correspondence);
    v.Optional("visualize_points_depth_rendering_correspondence",
               &visualize_points_depth_rendering_correspondence);
    v.Optional("visualize_points_silhouette_rendering_correspondence",
               &visualize_points_silhouette_rendering_correspondence);
    v.Optional("visualize_points_optimization", &visualize_points_optimization);
    v.Optional("visualize_points_result", &visualize_points_result);
    v.Optional("visualization_min_depth", &visualization_min_depth);
    v.Optional("visualization_max_depth", &visualization_max_depth);
    visualization.Visit(v);
  }
};

/// Optional inputs (M3T's model_occlusions and use_silhouette_checking).
struct DepthModalityExtras {
  FocusedRenderer *model_occlusions = nullptr;  ///< focused depth renderer
  FocusedSilhouetteRenderer *silhouette_checking =
      nullptr;  ///< id_type body (0)
};

class DepthModality : public Modality {
 public:
  using Options = DepthModalityOptions;
  using Extras = DepthModalityExtras;

  struct Point {
    Eigen::Vector3f center_f_body;
    Eigen::Vector3f normal_f_body;
    Eigen::Vector3f correspondence_f_camera;  ///< measured point matched to it
  };

  DepthModality(std::string name, const Body &body,
                const DepthCamera &depth_camera, const DepthModel &depth_model,
                const Options &options = {}, const Extras &extras = {});

  void StartModality(int iteration, int corr_iteration) override;
  void CalculateCorrespondences(int iteration, int corr_iteration) override;
  void CalculateGradientAndHessian(int iteration, int corr_iteration,
                                   int opt_iteration) override;
  void CalculateResults(int iteration) override;
  void VisualizeCorrespondences(int save_index) override;
  void VisualizeOptimization(int save_index) override;
  void VisualizeResults(int save_index) override;

  std::vector<Renderer *> correspondence_renderers() const override;
  std::vector<const Camera *> cameras() const override {
    return {depth_camera_};
  }
  int n_correspondences() const override {
    return static_cast<int>(points_.size());
  }
  /// The fraction of the last step's model points inside the image whose
  /// correspondence lies within 1 cm of the surface at the final pose
  /// (occluded points and points without a correspondence count against
  /// it), scaled down when fewer than 30 points were inside the image.
  float quality() const override { return quality_; }
  float CalculateQuality() const;

  const Options &options() const { return options_; }
  int n_scheduled_iterations() const override {
    return static_cast<int>(std::max(options_.considered_distances.size(),
                                     options_.standard_deviations.size()));
  }
  const DepthModel &depth_model() const { return *depth_model_; }
  const DepthCamera &depth_camera() const { return *depth_camera_; }
  const std::vector<Point> &points() const { return points_; }
  /// -0.5 sum of weighted squared point-to-plane distances at the body's
  /// current pose for the current correspondences (tests, diagnostics).
  float LogLikelihood(int corr_iteration) const;
  /// Median |point-to-plane distance| of the current correspondences, m.
  float MedianResidual() const;

 private:
  void UpdatePoseVariables();
  int NumberOfPoints(const DepthModel::View &view) const;
  // Render lookups take the model point: they look where the last render
  // drew it (and pass where the body was not rendered).
  bool IsOnSilhouette(const internal::RenderedBodyProjector &projector,
                      const Eigen::Vector3f &center_f_body) const;
  bool IsUnoccludedMeasured(float u, float v, float depth,
                            float depth_offset) const;
  bool IsUnoccludedModeled(const internal::RenderedBodyProjector &projector,
                           const Eigen::Vector3f &center_f_body,
                           float depth_offset) const;
  bool FindCorrespondence(const Eigen::Vector3f &center_f_camera, float u,
                          float v, Eigen::Vector3f *correspondence) const;
  cv::Mat DrawPoints(bool correspondences) const;

  const DepthCamera *depth_camera_;
  const DepthModel *depth_model_;
  // The model view of the last lookup: kept while still about as close as
  // the closest one (ClosestView's hysteresis), -1 after a start.
  int view_index_ = -1;
  /// The model's view view_index_, decoded (the model keeps views compact).
  DepthModel::View view_;
  int decoded_view_index_ = -1;
  const DepthModel::View &DecodedView();
  Options options_;
  Extras extras_;
  float max_surface_area_ = 0.0f;
  float considered_distance_ = 0.05f;
  float standard_deviation_ = 0.05f;
  Transform3fA body2camera_pose_ = Transform3fA::Identity();
  int first_iteration_ = 0;
  std::vector<Point> points_;
  std::vector<uint8_t> point_valid_;
  int n_points_in_image_ = 0;
  float quality_ = -1.0f;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODALITY_DEPTH_MODALITY_H_
