// SPDX-License-Identifier: MIT
// Detectors give a kinematic structure its pose before tracking starts:
// they set the root link's pose and the optimizer propagates it.
#ifndef KINETRACK_TRACKER_DETECTOR_H_
#define KINETRACK_TRACKER_DETECTOR_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/optim/optimizer.h>

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace kinetrack {

class Detector {
 public:
  virtual ~Detector() = default;
  /// Sets the structure's pose; false if nothing was detected.
  virtual bool DetectPoses() = 0;
  const std::string &name() const { return name_; }
  Optimizer &optimizer() const { return *optimizer_; }

 protected:
  Detector(std::string name, Optimizer &optimizer)
      : name_(std::move(name)), optimizer_(&optimizer) {}

 private:
  std::string name_;
  Optimizer *optimizer_;
};

/// M3T's StaticDetector keys.
struct StaticDetectorOptions {
  Transform3fA link2world_pose =
      Transform3fA::Identity();   ///< Pose of the optimizer's root link in the
                                  ///< world; required in metafiles.
  bool reset_joint_poses = true;  ///< also restore the joints' configured poses

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Required("link2world_pose", &link2world_pose);
    v.Optional("reset_joint_poses", &reset_joint_poses);
  }
};

/// Puts the root link at a fixed pose.
class StaticDetector : public Detector {
 public:
  using Options = StaticDetectorOptions;
  StaticDetector(std::string name, Optimizer &optimizer,
                 const Options &options);
  static std::unique_ptr<StaticDetector> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Optimizer &optimizer);
  bool DetectPoses() override;
  const Options &options() const { return options_; }
  void set_link2world_pose(const Transform3fA &pose) {
    options_.link2world_pose = pose;
  }

 private:
  Options options_;
};

/// An ArUco marker fixed on the root link's body (kinetrack extension).
struct MarkerDetectorOptions {
  std::string dictionary =
      "DICT_4X4_50";  ///< OpenCV predefined dictionary (DICT_4X4_50 ...
                      ///< DICT_7X7_1000, DICT_ARUCO_ORIGINAL).
  /// Id of the marker on the body.
  int marker_id = 0;
  float marker_size = 0.05f;  ///< Side of the marker's black square, m.
  /// Pose of the marker in the body frame: the marker frame has its origin
  /// at the marker's centre, x to the right and y up as printed, z out of
  /// the paper (OpenCV's convention).
  Transform3fA marker2body_pose = Transform3fA::Identity();
  /// Reject a detection whose corners reproject worse than this, pixels.
  float max_reprojection_error = 2.0f;
  /// Also restore the configured joint poses.
  bool reset_joint_poses = true;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("dictionary", &dictionary);
    v.Required("marker_id", &marker_id);
    v.Required("marker_size", &marker_size);
    v.Optional("marker2body_pose", &marker2body_pose);
    v.Optional("max_reprojection_error", &max_reprojection_error);
    v.Optional("reset_joint_poses", &reset_joint_poses);
  }
};

/// Finds the marker in the colour camera's image and puts the root link's
/// body where the marker says (PnP on its four corners, IPPE).
class MarkerDetector : public Detector {
 public:
  using Options = MarkerDetectorOptions;
  MarkerDetector(std::string name, Optimizer &optimizer,
                 const ColorCamera &camera, const Options &options);
  static std::unique_ptr<MarkerDetector> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Optimizer &optimizer, const ColorCamera &camera);
  /// False (the pose untouched) when the marker is not seen or its corners
  /// do not fit a square of marker_size.
  bool DetectPoses() override;
  const Options &options() const { return options_; }
  /// The marker's pose in the camera frame from the last detection.
  const Transform3fA &marker2camera_pose() const { return marker2camera_; }

 private:
  const ColorCamera *camera_;
  Options options_;
  Transform3fA marker2camera_ = Transform3fA::Identity();
};

/// True if this build has OpenCV's surface_matching module (point-pair
/// features), which DepthGlobalDetector needs.
bool DepthGlobalDetectorAvailable();

/// Keys of DepthGlobalDetector (kinetrack extension).
struct DepthGlobalDetectorOptions {
  /// Model points sampled on the mesh (area-uniform, seeded).
  int n_model_points = 3000;
  /// Point-pair feature discretisation (Drost et al. 2010; OpenCV's
  /// PPF3DDetector): sampling and distance steps relative to the model's
  /// diameter, and angle bins.
  float sampling_step = 0.07f;
  /// Point-pair distance discretisation relative to the diameter; also the
  /// scene's sampling.
  float distance_step = 0.05f;
  /// Point-pair angle bins.
  int n_angles = 30;
  /// Every scene_stride-th depth pixel (in x and y) becomes a scene point;
  /// of those, a fraction scene_reference_fraction votes as reference.
  int scene_stride = 3;
  /// Fraction of scene points that vote as references.
  float scene_reference_fraction = 0.2f;
  float max_depth = 3.0f;  ///< m; farther scene points are dropped
  /// Drop the scene's dominant plane (a table, a wall) before matching.
  bool remove_dominant_plane = true;
  /// Point-to-plane ICP of each candidate against the depth image.
  int icp_iterations = 20;
  /// Candidates verified against the depth image, best first.
  int n_candidates = 8;
  /// A model point that faces the camera and projects into the image is an
  /// inlier if its depth is within inlier_distance of the measured depth;
  /// a candidate needs at least min_inlier_fraction of such points.
  float inlier_distance = 0.01f;
  /// Confirmed over confirmed plus contradicted model points a candidate needs
  /// (occluded points count for neither).
  float min_inlier_fraction = 0.5f;
  /// Also restore the configured joint poses.
  bool reset_joint_poses = true;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("n_model_points", &n_model_points);
    v.Optional("sampling_step", &sampling_step);
    v.Optional("distance_step", &distance_step);
    v.Optional("n_angles", &n_angles);
    v.Optional("scene_stride", &scene_stride);
    v.Optional("scene_reference_fraction", &scene_reference_fraction);
    v.Optional("max_depth", &max_depth);
    v.Optional("remove_dominant_plane", &remove_dominant_plane);
    v.Optional("icp_iterations", &icp_iterations);
    v.Optional("n_candidates", &n_candidates);
    v.Optional("inlier_distance", &inlier_distance);
    v.Optional("min_inlier_fraction", &min_inlier_fraction);
    v.Optional("reset_joint_poses", &reset_joint_poses);
  }
};

namespace internal {
class PointPairModel;
}

/// Finds the root link's body in the depth image alone, without a start
/// pose or a marker: point-pair features (Drost et al. 2010) vote for
/// body2camera candidates, ICP refines the best, and each is verified
/// against the depth image (the fraction of the body's visible surface
/// that the measured depth confirms); the best verified one is set. The
/// depth modality refines it further once tracking starts.
class DepthGlobalDetector : public Detector {
 public:
  using Options = DepthGlobalDetectorOptions;
  /// Trains the point-pair model of the root link's body (about a second).
  /// Throws Error if the optimizer's root link has no body or the build has
  /// no surface_matching module.
  DepthGlobalDetector(std::string name, Optimizer &optimizer,
                      const DepthCamera &camera, const Options &options);
  ~DepthGlobalDetector() override;
  static std::unique_ptr<DepthGlobalDetector> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Optimizer &optimizer, const DepthCamera &camera);
  /// False (the pose untouched) when no candidate is verified.
  bool DetectPoses() override;
  const Options &options() const { return options_; }
  /// The last detection: its inlier fraction (0 if none) and body2camera.
  float last_inlier_fraction() const { return last_inlier_fraction_; }
  const Transform3fA &body2camera_pose() const { return body2camera_; }

 private:
  const DepthCamera *camera_;
  Options options_;
  void RemoveDominantPlane(std::vector<cv::Vec3f> *scene) const;
  Transform3fA RefineAgainstDepth(Transform3fA body2camera,
                                  const cv::Mat &depth, const Intrinsics &k,
                                  float scale) const;
  std::unique_ptr<internal::PointPairModel> model_;
  float last_inlier_fraction_ = 0.0f;
  Transform3fA body2camera_ = Transform3fA::Identity();
};

/// True if this build has OpenCV's rgbd module (LINE-2D templates), which
/// ColorGlobalDetector needs.
bool ColorGlobalDetectorAvailable();

/// Keys of ColorGlobalDetector (kinetrack extension).
struct ColorGlobalDetectorOptions {
  /// Range of distances from the camera to the body's centre that the
  /// templates cover, metres; templates are rendered at distances spaced by
  /// distance_ratio from min_distance up to max_distance.
  float min_distance = 0.4f;
  float max_distance = 1.0f;     ///< m, see min_distance
  float distance_ratio = 1.25f;  ///< between neighbouring template distances
  /// Viewpoints: a geodesic sphere (10 * 4^n + 2 views; 2: 162 views, about
  /// 17 deg apart).
  int n_divides = 2;
  /// In-plane rotation steps of the templates, degrees.
  float in_plane_step = 15.0f;
  /// Gradient features per template (LINE-2D, Hinterstoisser et al. 2012).
  int n_features = 63;
  /// Templates are rendered and matched at this fraction of the camera's
  /// resolution (refinement uses the full image); 0: automatic, the body
  /// about 160 pixels wide at the middle distance (at most 1, at least 0.25).
  float image_scale = 0.0f;
  /// The image is smoothed by a Gaussian of this standard deviation (pixels
  /// at image_scale) before matching; 0: not smoothed. Region, dev_x and
  /// dev_y_small detection from no pose: 0 -> 2 raised correct detections
  /// 36.2 -> 42.1% and 31.2 -> 34.4% (docs/eval.md).
  float blur_sigma = 2.0f;
  /// Template matches below this similarity (percent) are not candidates.
  float min_similarity = 80.0f;
  /// Threads that match the templates (the image is quantised once, each
  /// thread matches a share of the templates; the matches are the same for
  /// any number); 0: one per core.
  int n_matching_threads = 0;
  /// Candidates refined and verified per detection, best matches first, at
  /// least 20% of the template size apart or 45 deg apart in rotation.
  int n_candidates = 24;
  /// Refinement of each candidate with the optimizer's modalities (their
  /// histograms restarted each correspondence iteration, as the Refiner;
  /// occlusion handling suspended, and on again for the quality);
  /// 0: no refinement, and the best match is accepted unverified.
  int n_corr_iterations = 8;
  /// Update iterations per correspondence iteration of the refinement.
  int n_update_iterations = 2;
  /// A refined candidate is accepted if its tracking quality (the mean of
  /// its modalities' quality, docs/tracker.md) reaches this; without a
  /// modality that reports a quality, the best match is accepted unverified.
  float min_quality = 0.35f;
  /// Where the mesh has textures or vertex colours, all refined candidates
  /// are also ranked by how well the body's unlit colours rendered at them
  /// correlate with the image over the silhouette (normalised
  /// cross-correlation of grey values): the silhouette and the histograms
  /// cannot tell a box from itself turned by 180 deg, its print can.
  bool appearance_check = true;
  /// With the appearance check: the three best hypotheses (accepted or
  /// not) are also tried turned by 90, 180 and 270 deg about each principal
  /// axis of the mesh (the turns that keep a symmetric silhouette).
  bool symmetry_flips = true;
  /// Of the 9 turns of each of those hypotheses, only the n that look most
  /// like the image before refinement (their appearance at the turned
  /// pose) are refined and verified; 9: all of them.
  int n_refined_flips = 9;
  /// With the appearance check: the n best hypotheses (after the turns
  /// above) are also tried turned by 4 to 32 deg (4 deg apart) either way
  /// about each principal axis, and of each the turn that looks most like
  /// the image, if its appearance is at least 0.05 above the hypothesis's,
  /// is refined and verified: the refinement cannot turn a body about an
  /// axis its silhouette barely shows (a jug about its own), its print can.
  /// 0: off. dev_x detection, region + depth: 71.7% -> 75.8% correct
  /// (docs/eval.md).
  int n_appearance_searches = 1;
  /// With a depth camera: each template match is moved along its ray to the
  /// distance where the depth image confirms most of the body's
  /// camera-facing surface points and contradicts fewest, and dropped if
  /// that distance is more than
  /// distance_ratio away from the template's (a match at the wrong scale) or
  /// if fewer than this fraction of the surface points the depth image
  /// decides are confirmed (within depth_inlier_distance; contradicted:
  /// measured farther, where the body would hide the scene; measured nearer
  /// is an occluder and decides nothing). 0: matches kept whatever the
  /// depth says (and still moved).
  float min_depth_agreement = 0.5f;
  /// m; see min_depth_agreement.
  float depth_inlier_distance = 0.01f;
  /// With a depth camera registered with the colour camera (the same
  /// intrinsics and pose): a template is matched only where the depth image
  /// measures, within two coarse lattice cells of the template's centre, a
  /// distance within distance_ratio and the body's radius of the template's
  /// (or has too little depth there to tell).
  bool depth_gate = true;
  /// Also restore the configured joint poses.
  bool reset_joint_poses = true;
  /// Cache file of the rendered templates (INFER_FROM_NAME:
  /// `<metafile dir>/<name>.bin`): read where it was written for the same
  /// mesh, camera intrinsics and template keys (the distances, viewpoints,
  /// rotations, features and scale above), else rendered and written. A file
  /// there that is not a kinetrack template cache is an error, never
  /// overwritten. Empty: rendered at every start.
  std::filesystem::path template_path;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.InferablePath("template_path", &template_path, ".bin", false);
    v.Optional("min_distance", &min_distance);
    v.Optional("max_distance", &max_distance);
    v.Optional("distance_ratio", &distance_ratio);
    v.Optional("n_divides", &n_divides);
    v.Optional("in_plane_step", &in_plane_step);
    v.Optional("n_features", &n_features);
    v.Optional("image_scale", &image_scale);
    v.Optional("blur_sigma", &blur_sigma);
    v.Optional("min_similarity", &min_similarity);
    v.Optional("n_matching_threads", &n_matching_threads);
    v.Optional("n_candidates", &n_candidates);
    v.Optional("n_corr_iterations", &n_corr_iterations);
    v.Optional("n_update_iterations", &n_update_iterations);
    v.Optional("min_quality", &min_quality);
    v.Optional("appearance_check", &appearance_check);
    v.Optional("symmetry_flips", &symmetry_flips);
    v.Optional("n_refined_flips", &n_refined_flips);
    v.Optional("n_appearance_searches", &n_appearance_searches);
    v.Optional("min_depth_agreement", &min_depth_agreement);
    v.Optional("depth_inlier_distance", &depth_inlier_distance);
    v.Optional("depth_gate", &depth_gate);
    v.Optional("reset_joint_poses", &reset_joint_poses);
  }
};

namespace internal {
class TemplateSet;
class AppearanceCheck;
}  // namespace internal

/// Timings and counts of ColorGlobalDetector's last detection.
struct ColorDetectionReport {
  double matching_ms = 0.0;      ///< template matching
  /// Choosing the candidates among the matches: the distinct ones, each
  /// fitted to the depth image where there is one.
  double selection_ms = 0.0;
  double refinement_ms = 0.0;    ///< refining and verifying the candidates
  int n_matches = 0;             ///< template matches above min_similarity
  /// Distinct matches dropped by the depth image (wrong scale or
  /// contradicted).
  int n_depth_rejected = 0;
  int n_candidates = 0;          ///< of those, refined
  /// Hypotheses refined and verified: the candidates and their turns.
  int n_refined = 0;
  /// Of those, turns found by the appearance search (n_appearance_searches).
  int n_appearance_turns = 0;
  float best_similarity = 0.0f;  ///< of the accepted (or best) candidate
  float best_quality = -1.0f;    ///< of the accepted (or best) candidate
  /// Its appearance correlation in [-1, 1] (0 without the check).
  float best_appearance = 0.0f;
  /// The best refined candidate, accepted or not.
  Transform3fA best_body2camera_pose = Transform3fA::Identity();
};

/// Finds the root link's body in the colour image alone: gradient-orientation
/// templates (LINE-2D) of its silhouette and shading, rendered from a
/// geodesic sphere of viewpoints at several in-plane rotations and
/// distances, are matched over the image; the best distinct matches become
/// body2camera candidates, each is refined by the optimizer's modalities and
/// verified by their tracking quality, and the best verified one is set.
/// With a depth camera (optional) the matches are first put at the distance
/// the depth image measures and those it contradicts are dropped
/// (min_depth_agreement).
class ColorGlobalDetector : public Detector {
 public:
  using Options = ColorGlobalDetectorOptions;
  /// Renders the templates (a few seconds). Throws Error if the root link
  /// has no body, the camera has no intrinsics, min_distance is within the
  /// body, or the build has no rgbd module. `depth_camera` may be null.
  ColorGlobalDetector(std::string name, Optimizer &optimizer,
                      const ColorCamera &camera, const Options &options,
                      const DepthCamera *depth_camera = nullptr);
  ~ColorGlobalDetector() override;
  static std::unique_ptr<ColorGlobalDetector> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Optimizer &optimizer, const ColorCamera &camera,
      const DepthCamera *depth_camera = nullptr);
  /// False (the pose untouched) when no candidate is verified.
  bool DetectPoses() override;
  const Options &options() const { return options_; }
  int n_templates() const;
  /// Bytes held by the templates.
  size_t memory_bytes() const;
  /// True when the templates were read from template_path, not rendered.
  bool templates_from_cache() const;
  const ColorDetectionReport &last_report() const { return report_; }
  const Transform3fA &body2camera_pose() const { return body2camera_; }
  /// The depth camera that checks the matches, or null.
  const DepthCamera *depth_camera() const { return depth_camera_; }

 private:
  size_t DepthResiduals(const Transform3fA &body2camera) const;
  float DepthAgreement(const Transform3fA &body2camera) const;
  bool FitToDepth(const Eigen::Vector3f &ray, float template_distance,
                  Transform3fA *body2camera) const;
  const ColorCamera *camera_;
  const DepthCamera *depth_camera_;
  Options options_;
  std::unique_ptr<internal::TemplateSet> templates_;
  // Points and normals on the body's surface (body frame) that the depth
  // image checks; empty without a depth camera.
  std::vector<Eigen::Vector3f> depth_points_, depth_normals_;
  mutable std::vector<float> residuals_;
  std::unique_ptr<internal::AppearanceCheck> appearance_;
  bool templates_from_cache_ = false;
  cv::Mat blurred_;  // the smoothed image, reused between detections
  ColorDetectionReport report_;
  Transform3fA body2camera_ = Transform3fA::Identity();
};

/// M3T's ManualDetector keys.
struct ManualDetectorOptions {
  /// At least four points of the root link's body, in its frame (metres).
  std::vector<Eigen::Vector3f> reference_points;
  /// Image showing where the points are, displayed while clicking.
  std::filesystem::path detector_image_path;
  /// Also restore the configured joint poses.
  bool reset_joint_poses = true;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Required("reference_points", &reference_points);
    v.Optional("detector_image_path", &detector_image_path);
    v.Optional("reset_joint_poses", &reset_joint_poses);
  }
};

/// The user clicks the image positions of the reference points (in order)
/// in the current color image; the pose follows from PnP. Without a window
/// the clicks can be supplied with SetClicks (tests, scripted setups).
class ManualDetector : public Detector {
 public:
  using Options = ManualDetectorOptions;
  ManualDetector(std::string name, Optimizer &optimizer,
                 const ColorCamera &camera, const Options &options);
  static std::unique_ptr<ManualDetector> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Optimizer &optimizer, const ColorCamera &camera);
  /// Image positions for the next detection, one per reference point.
  void SetClicks(const std::vector<cv::Point2f> &clicks);
  bool DetectPoses() override;
  const Options &options() const { return options_; }

 private:
  bool CollectClicksInteractively();
  const ColorCamera *camera_;
  Options options_;
  std::vector<cv::Point2f> clicks_;
};

}  // namespace kinetrack

#endif  // KINETRACK_TRACKER_DETECTOR_H_
