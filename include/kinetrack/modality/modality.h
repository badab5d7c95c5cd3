// SPDX-License-Identifier: MIT
// A modality turns images into a Gaussian approximation of the likelihood of
// its body's pose: a gradient and Hessian of the log-likelihood with respect
// to the pose increment theta = [rotation; translation] in the body frame
// (see docs/conventions.md). The optimizer combines modalities; a modality
// knows nothing about links.
#ifndef KINETRACK_MODALITY_MODALITY_H_
#define KINETRACK_MODALITY_MODALITY_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/core/types.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/render/renderer.h>

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack {

class ColorHistograms;

/// Visualization keys every modality has (M3T's names).
struct ModalityVisualizationOptions {
  bool display_visualization = true;  ///< Show enabled visualizations in
                                      ///< windows (where a display exists).
  bool save_visualizations =
      false;  ///< write enabled visualizations to save_directory
  /// Where saved images go, relative to the metafile.
  std::filesystem::path save_directory;
  /// File extension of saved images.
  std::string save_image_type = "png";
  /// Print the pose after each step.
  bool visualize_pose_result = false;
  /// Print gradients.
  bool visualize_gradient_optimization = false;
  /// Print Hessians.
  bool visualize_hessian_optimization = false;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("display_visualization", &display_visualization);
    v.Optional("save_visualizations", &save_visualizations);
    v.Optional("save_directory", &save_directory);
    v.Optional("save_image_type", &save_image_type);
    v.Optional("visualize_pose_result", &visualize_pose_result);
    v.Optional("visualize_gradient_optimization",
               &visualize_gradient_optimization);
    v.Optional("visualize_hessian_optimization",
               &visualize_hessian_optimization);
  }
};

/// Occlusion radii and thresholds (M3T's names, metres), shared by the
/// region, depth and texture modalities. Measured occlusions: a point counts
/// as occluded where the depth image, within measured_occlusion_radius of
/// it, shows something more than measured_occlusion_threshold in front of
/// it. Modelled occlusions: the same against a focused depth render of the
/// other bodies (modeled_occlusion_radius, modeled_occlusion_threshold).
struct OcclusionOptions {
  /// Radius (m) of the depth-image window checked for occluders.
  float measured_occlusion_radius = 0.01f;
  /// How much nearer (m) a measurement may be before it occludes.
  float measured_occlusion_threshold = 0.03f;
  /// Radius (m) of the rendered window checked for occluders.
  float modeled_occlusion_radius = 0.01f;
  /// How much nearer (m) a rendered surface may be before it occludes.
  float modeled_occlusion_threshold = 0.03f;

  /// Each a finite distance >= 0; throws Error naming the key.
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("measured_occlusion_radius", &measured_occlusion_radius);
    v.Optional("measured_occlusion_threshold", &measured_occlusion_threshold);
    v.Optional("modeled_occlusion_radius", &modeled_occlusion_radius);
    v.Optional("modeled_occlusion_threshold", &modeled_occlusion_threshold);
  }
};

class Modality {
 public:
  virtual ~Modality() = default;
  Modality(const Modality &) = delete;
  Modality &operator=(const Modality &) = delete;

  // The phases, called by the tracker in the order of docs/tracker.md.
  /// Starting step: initialize internal state (e.g. color histograms) at the
  /// current pose.
  virtual void StartModality(int iteration, int corr_iteration) = 0;
  /// Finds correspondences at the current pose (after the renderers ran).
  virtual void CalculateCorrespondences(int iteration, int corr_iteration) = 0;
  /// Fills gradient() and hessian() for the current pose.
  virtual void CalculateGradientAndHessian(int iteration, int corr_iteration,
                                           int opt_iteration) = 0;
  /// End of a tracking step: update internal state (histograms, keyframes).
  virtual void CalculateResults(int iteration) = 0;

  virtual void VisualizeCorrespondences(int /*save_index*/) {}
  virtual void VisualizeOptimization(int /*save_index*/) {}
  virtual void VisualizeResults(int /*save_index*/) {}

  /// d log L / d theta and d^2 log L / d theta^2 (negative semidefinite).
  const Vector6f &gradient() const { return gradient_; }
  const Matrix6f &hessian() const { return hessian_; }

  /// Renderers that must have drawn the current pose before each phase.
  virtual std::vector<Renderer *> start_modality_renderers() const {
    return {};
  }
  virtual std::vector<Renderer *> correspondence_renderers() const {
    return {};
  }
  virtual std::vector<Renderer *> results_renderers() const { return {}; }
  virtual std::vector<const Camera *> cameras() const = 0;
  /// Color histograms shared with other modalities, which the tracker
  /// initializes and updates once per step (nullptr if none).
  virtual ColorHistograms *shared_color_histograms() const { return nullptr; }

  /// Correspondences (lines, points) found by the last correspondence step.
  virtual int n_correspondences() const = 0;
  /// How well the images support the body's pose after the last tracking
  /// step, in [0, 1] (1: every correspondence agrees), from this modality's
  /// own evidence (docs/tracker.md, "Tracking quality"); -1 when the
  /// modality has none (not tracked yet, or it does not estimate one).
  virtual float quality() const { return -1.0f; }
  /// True where quality() judges the pose against references the tracker
  /// itself made (the texture modality's keyframes, taken at tracked poses),
  /// so that a pose that drifted slowly scores as well as a true one. A
  /// body's quality takes such a modality only when none of its other
  /// modalities has a quality (docs/tracker.md, "Tracking quality").
  virtual bool quality_follows_track() const { return false; }
  /// Correspondence iterations over which the modality's per-iteration
  /// parameters (scales, standard deviations, considered distances) change;
  /// from iteration n_scheduled_iterations() - 1 on, each iteration is the
  /// same computation at a new pose (TrackerOptions::
  /// n_averaged_corr_iterations -1 averages those).
  virtual int n_scheduled_iterations() const { return 1; }

  /// While suspended the modality handles no occlusions, measured or
  /// modelled (region and depth: as in their first n_unoccluded_iterations
  /// after a start; texture: every keypoint is taken as unoccluded). A
  /// global detector refines its candidates so: a candidate off the body's
  /// true depth would take the body itself, measured in the depth image,
  /// for its occluder and never be pulled onto it.
  void set_occlusion_handling_suspended(bool suspended) {
    occlusion_handling_suspended_ = suspended;
  }
  bool occlusion_handling_suspended() const {
    return occlusion_handling_suspended_;
  }

  const std::string &name() const { return name_; }
  const Body &body() const { return *body_; }

 protected:
  Modality(std::string name, const Body &body)
      : name_(std::move(name)), body_(&body) {}
  Vector6f gradient_ = Vector6f::Zero();
  Matrix6f hessian_ = Matrix6f::Zero();
  bool occlusion_handling_suspended_ = false;

 private:
  std::string name_;
  const Body *body_;
};

/// The quality of a body (or of a hypothesis) from its modalities': the
/// mean of those that have one, where a modality whose quality follows the
/// track (Modality::quality_follows_track) counts only when no other has
/// one (docs/tracker.md, "Tracking quality"). -1 without any.
class QualityMean {
 public:
  void Clear() { *this = QualityMean{}; }
  void Add(const Modality &modality) {
    const float q = modality.quality();
    if (q < 0.0f) return;
    if (modality.quality_follows_track()) {
      following_sum_ += q;
      ++n_following_;
    } else {
      sum_ += q;
      ++n_;
    }
  }
  float value() const {
    if (n_ > 0) return sum_ / static_cast<float>(n_);
    if (n_following_ > 0)
      return following_sum_ / static_cast<float>(n_following_);
    return -1.0f;
  }

 private:
  float sum_ = 0.0f, following_sum_ = 0.0f;
  int n_ = 0, n_following_ = 0;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODALITY_MODALITY_H_
