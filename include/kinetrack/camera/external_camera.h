// SPDX-License-Identifier: MIT
// Cameras whose images the caller supplies (from a ROS topic, another
// library, Python, a test): the tracker reads whatever image was pushed last.
// In configuration files they are ExternalColorCamera / ExternalDepthCamera
// (kinetrack extensions) with the intrinsics in their metafile.
#ifndef KINETRACK_CAMERA_EXTERNAL_CAMERA_H_
#define KINETRACK_CAMERA_EXTERNAL_CAMERA_H_

#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/camera.h>

#include <memory>

namespace kinetrack {

/// Metafile keys of the external cameras.
struct ExternalCameraOptions {
  /// Required, unless calibration_path names a calibration file. With
  /// distortion, pushed images are undistorted to these pinhole intrinsics.
  Intrinsics intrinsics;
  /// Lens distortion in OpenCV's order (k1 k2 p1 p2 [k3 ...]); images are
  /// undistorted to the pinhole intrinsics.
  std::vector<float> distortion_coefficients;
  /// Instead of intrinsics: an OpenCV calibration file (kinetrack calibrate,
  /// OpenCV's calibration sample) or a ROS camera_info YAML, relative to the
  /// metafile; distorted images are undistorted.
  std::filesystem::path calibration_path;
  /// Pose of the camera in the world.
  Transform3fA camera2world_pose = Transform3fA::Identity();
  /// Saving of the images it delivers (save_images, save_directory, ...).
  ImageSaveOptions save;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("intrinsics", &intrinsics);
    v.Optional("distortion_coefficients", &distortion_coefficients);
    v.Optional("calibration_path", &calibration_path);
    v.Optional("camera2world_pose", &camera2world_pose);
    save.Visit(v);
  }
  CameraIntrinsicsSource intrinsics_source() const {
    return {intrinsics, distortion_coefficients, calibration_path};
  }
};

class ExternalColorCamera : public ColorCamera {
 public:
  using Options = ExternalCameraOptions;
  ExternalColorCamera(
      std::string name, const Intrinsics &intrinsics,
      const Transform3fA &camera2world_pose = Transform3fA::Identity(),
      const ImageSaveOptions &save_options = {});
  /// Throws Error for invalid options (an incomplete calibration, ...).
  ExternalColorCamera(std::string name, const Options &options);
  static std::unique_ptr<ExternalColorCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);
  /// Checks (size: the intrinsics'; type: 8-bit BGR, or BGRA whose alpha is
  /// dropped) and stores the image, undistorted if the calibration has
  /// distortion; throws Error naming the camera if it is wrong. The image is
  /// kept as given, without a copy, where no conversion is needed.
  void PushImage(const cv::Mat &image);
  /// Keeps the last pushed image; true once one was pushed.
  bool UpdateImage(bool /*synchronized*/) override { return !image().empty(); }

 private:
  ExternalColorCamera(std::string name, const Options &options,
                      const CameraCalibration &calibration);
  std::unique_ptr<Undistorter> undistorter_;  // null without distortion
};

class ExternalDepthCamera : public DepthCamera {
 public:
  struct Options : ExternalCameraOptions {
    float depth_scale =
        0.001f;  ///< Metres per depth unit (0.001 for millimetres).
    void Validate() const;
    template <typename Visitor>
    void Visit(Visitor &v) {
      ExternalCameraOptions::Visit(v);
      v.Optional("depth_scale", &depth_scale);
    }
  };
  ExternalDepthCamera(
      std::string name, const Intrinsics &intrinsics, float depth_scale,
      const Transform3fA &camera2world_pose = Transform3fA::Identity(),
      const ImageSaveOptions &save_options = {});
  ExternalDepthCamera(std::string name, const Options &options);
  static std::unique_ptr<ExternalDepthCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);
  /// 16-bit depth in units of depth_scale(); undistorted (nearest
  /// neighbour) if the calibration has distortion.
  void PushImage(const cv::Mat &image);
  bool UpdateImage(bool /*synchronized*/) override { return !image().empty(); }

 private:
  ExternalDepthCamera(std::string name, const Options &options,
                      const CameraCalibration &calibration);
  std::unique_ptr<Undistorter> undistorter_;
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_EXTERNAL_CAMERA_H_
