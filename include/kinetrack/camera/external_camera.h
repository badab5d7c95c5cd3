// SPDX-License-Identifier: MIT
// Cameras whose images the caller supplies (from a ROS topic, another
// library, a test): the tracker reads whatever image was pushed last.
#ifndef KINETRACK_CAMERA_EXTERNAL_CAMERA_H_
#define KINETRACK_CAMERA_EXTERNAL_CAMERA_H_

#include <kinetrack/camera/camera.h>

namespace kinetrack {

class ExternalColorCamera : public ColorCamera {
 public:
  ExternalColorCamera(
      std::string name, const Intrinsics &intrinsics,
      const Transform3fA &camera2world_pose = Transform3fA::Identity(),
      const ImageSaveOptions &save_options = {})
      : ColorCamera(std::move(name), intrinsics, camera2world_pose,
                    save_options) {}
  /// Checks (size, type) and stores the image; throws Error if it is wrong.
  void PushImage(const cv::Mat &image) { SetImage(image, "pushed image"); }
  /// Keeps the last pushed image; true once one was pushed.
  bool UpdateImage(bool /*synchronized*/) override { return !image().empty(); }
};

class ExternalDepthCamera : public DepthCamera {
 public:
  ExternalDepthCamera(
      std::string name, const Intrinsics &intrinsics, float depth_scale,
      const Transform3fA &camera2world_pose = Transform3fA::Identity(),
      const ImageSaveOptions &save_options = {})
      : DepthCamera(std::move(name), intrinsics, depth_scale, camera2world_pose,
                    save_options) {}
  void PushImage(const cv::Mat &image) { SetImage(image, "pushed image"); }
  bool UpdateImage(bool /*synchronized*/) override { return !image().empty(); }
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_EXTERNAL_CAMERA_H_
