// SPDX-License-Identifier: MIT
// Detectors give a kinematic structure its pose before tracking starts:
// they set the root link's pose and the optimizer propagates it.
#ifndef KINETRACK_TRACKER_DETECTOR_H_
#define KINETRACK_TRACKER_DETECTOR_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/optim/optimizer.h>

#include <filesystem>
#include <memory>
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
  bool FacingPixel(const Transform3fA &body2camera, size_t i,
                   const Intrinsics &k, const cv::Mat &depth,
                   Eigen::Vector3f *p, Eigen::Vector3f *n, int *u,
                   int *v) const;
  Transform3fA RefineAgainstDepth(Transform3fA body2camera,
                                  const cv::Mat &depth, const Intrinsics &k,
                                  float scale) const;
  std::unique_ptr<internal::PointPairModel> model_;
  float last_inlier_fraction_ = 0.0f;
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
