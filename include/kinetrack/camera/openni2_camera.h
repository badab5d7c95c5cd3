// SPDX-License-Identifier: MIT
// RGB-D devices through OpenNI2 (Debian libopenni2-dev): Orbbec Astra, Asus
// Xtion, PrimeSense, Kinect v1 through libfreenect's OpenNI2 driver, and
// .oni recordings. A colour and a depth camera of one device share it.
#ifndef KINETRACK_CAMERA_OPENNI2_CAMERA_H_
#define KINETRACK_CAMERA_OPENNI2_CAMERA_H_

#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/camera.h>

#include <memory>

namespace kinetrack {

/// True if this build has OpenNI2 support.
bool OpenNI2Available();

struct OpenNI2CameraOptions {
  /// Device URI (as OpenNI2 lists it); empty: the first device found.
  std::string uri;
  /// Instead of a device: an .oni recording, played frame by frame.
  std::filesystem::path oni_path;
  /// Requested stream width in pixels (a video mode the device offers).
  int width = 640;
  /// Requested stream height in pixels.
  int height = 480;
  /// Requested frames per second.
  int fps = 30;
  /// Optional: intrinsics (with distortion_coefficients) or
  /// calibration_path; without them the device's field of view gives them.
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
  /// Seconds without a frame before a device counts as gone.
  float timeout = 2.0f;
  /// Saving of the images it delivers (save_images, save_directory, ...).
  ImageSaveOptions save;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("uri", &uri);
    v.Optional("oni_path", &oni_path);
    v.Optional("width", &width);
    v.Optional("height", &height);
    v.Optional("fps", &fps);
    v.Optional("intrinsics", &intrinsics);
    v.Optional("distortion_coefficients", &distortion_coefficients);
    v.Optional("calibration_path", &calibration_path);
    v.Optional("camera2world_pose", &camera2world_pose);
    v.Optional("timeout", &timeout);
    save.Visit(v);
  }
};

namespace internal {
class OpenNI2Stream;
}

class OpenNI2ColorCamera : public ColorCamera {
 public:
  using Options = OpenNI2CameraOptions;
  /// Opens the device (shared with an OpenNI2DepthCamera of the same uri or
  /// oni_path) and takes the first frame. Throws Error naming the camera
  /// when no device is found, the mode is not supported or no frame comes.
  OpenNI2ColorCamera(std::string name, const Options &options);
  ~OpenNI2ColorCamera() override;
  static std::unique_ptr<OpenNI2ColorCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);
  bool UpdateImage(bool synchronized) override;

 private:
  OpenNI2ColorCamera(std::string name, const Options &options,
                     std::unique_ptr<internal::OpenNI2Stream> stream);
  std::unique_ptr<internal::OpenNI2Stream> stream_;
};

class OpenNI2DepthCamera : public DepthCamera {
 public:
  struct Options : OpenNI2CameraOptions {
    /// Map depth into the colour camera's image (hardware registration)
    /// where the device offers it; otherwise depth keeps its own intrinsics
    /// and camera2world_pose places it (a warning says so).
    bool register_to_color = true;
    template <typename Visitor>
    void Visit(Visitor &v) {
      OpenNI2CameraOptions::Visit(v);
      v.Optional("register_to_color", &register_to_color);
    }
  };
  OpenNI2DepthCamera(std::string name, const Options &options);
  ~OpenNI2DepthCamera() override;
  static std::unique_ptr<OpenNI2DepthCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);
  bool UpdateImage(bool synchronized) override;
  /// Whether depth is registered to the colour image.
  bool registered() const;

 private:
  OpenNI2DepthCamera(std::string name, const Options &options,
                     std::unique_ptr<internal::OpenNI2Stream> stream);
  std::unique_ptr<internal::OpenNI2Stream> stream_;
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_OPENNI2_CAMERA_H_
