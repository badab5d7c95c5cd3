// SPDX-License-Identifier: MIT
// Cameras that replay recorded images from a directory.
#ifndef KINETRACK_CAMERA_LOADER_CAMERA_H_
#define KINETRACK_CAMERA_LOADER_CAMERA_H_

#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/camera.h>

#include <memory>

namespace kinetrack {

/// Keys shared by LoaderColorCamera and LoaderDepthCamera (M3T's names).
/// Image k is
/// `<load_directory>/<image_name_pre><k><image_name_post>.<load_image_type>`,
/// k zero-padded to n_leading_zeros digits.
struct LoaderCameraOptions {
  std::filesystem::path load_directory;  ///< Directory of the recorded images,
                                         ///< relative to the metafile.
  /// Required, unless calibration_path names a calibration file. With
  /// distortion (distortion_coefficients or the file's), images are
  /// undistorted to these pinhole intrinsics as they are loaded.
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
  /// File name before the image index.
  std::string image_name_pre;
  int load_index = 0;  ///< index of the first image
  /// Digits of the index (zero padded).
  int n_leading_zeros = 0;
  /// File name after the index.
  std::string image_name_post;
  /// File extension of the images.
  std::string load_image_type = "png";
  /// Saving of the images it delivers (save_images, save_directory, ...).
  ImageSaveOptions save;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Required("load_directory", &load_directory);
    v.Optional("intrinsics", &intrinsics);
    v.Optional("distortion_coefficients", &distortion_coefficients);
    v.Optional("calibration_path", &calibration_path);
    v.Optional("camera2world_pose", &camera2world_pose);
    v.Optional("image_name_pre", &image_name_pre);
    v.Optional("load_index", &load_index);
    v.Optional("n_leading_zeros", &n_leading_zeros);
    v.Optional("image_name_post", &image_name_post);
    v.Optional("load_image_type", &load_image_type);
    save.Visit(v);
  }
  /// The file of image `index`.
  std::filesystem::path ImagePath(int index) const;
  CameraIntrinsicsSource intrinsics_source() const {
    return {intrinsics, distortion_coefficients, calibration_path};
  }
};

class LoaderColorCamera : public ColorCamera {
 public:
  using Options = LoaderCameraOptions;
  /// Loads the first image; throws Error if it is missing or invalid.
  LoaderColorCamera(std::string name, const Options &options);
  static std::unique_ptr<LoaderColorCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);

  bool UpdateImage(bool synchronized) override;
  const Options &options() const { return options_; }
  /// Index of the next image to load.
  int next_load_index() const { return next_load_index_; }

 private:
  LoaderColorCamera(std::string name, const Options &options,
                    const CameraCalibration &calibration);
  Options options_;
  Undistorter undistorter_;
  int next_load_index_;
};

class LoaderDepthCamera : public DepthCamera {
 public:
  struct Options : LoaderCameraOptions {
    float depth_scale =
        0.001f;  ///< Metres per depth unit (0.001 for millimetres).
    void Validate() const;
    template <typename Visitor>
    void Visit(Visitor &v) {
      LoaderCameraOptions::Visit(v);
      v.Required("depth_scale", &depth_scale);
    }
  };
  /// Loads the first image; throws Error if it is missing or invalid.
  LoaderDepthCamera(std::string name, const Options &options);
  static std::unique_ptr<LoaderDepthCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);

  bool UpdateImage(bool synchronized) override;
  const Options &options() const { return options_; }
  int next_load_index() const { return next_load_index_; }

 private:
  LoaderDepthCamera(std::string name, const Options &options,
                    const CameraCalibration &calibration);
  Options options_;
  Undistorter undistorter_;
  int next_load_index_;
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_LOADER_CAMERA_H_
