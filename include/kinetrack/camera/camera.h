// SPDX-License-Identifier: MIT
// Cameras deliver images with their intrinsics and pose in the world.
#ifndef KINETRACK_CAMERA_CAMERA_H_
#define KINETRACK_CAMERA_CAMERA_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/types.h>

#include <filesystem>
#include <functional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

/// Where and how a camera saves the images it delivers (M3T's keys).
struct ImageSaveOptions {
  std::filesystem::path
      save_directory;  ///< Where saved images go, relative to the metafile.
  int save_index = 0;  ///< index of the first saved image
  std::string save_image_type = "png";  ///< File extension of saved images.
  /// Save every image.
  bool save_images = false;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("save_directory", &save_directory);
    v.Optional("save_index", &save_index);
    v.Optional("save_image_type", &save_image_type);
    v.Optional("save_images", &save_images);
  }
};

class Camera {
 public:
  enum class Kind { kColor, kDepth };
  virtual ~Camera() = default;
  Camera(const Camera &) = delete;
  Camera &operator=(const Camera &) = delete;

  /// Fetches the next image. Returns false, keeping the previous image, when
  /// a recorded sequence has no more images; throws Error for an image that
  /// exists but is unreadable or has the wrong size or type. `synchronized`
  /// makes live cameras wait for a fresh frame.
  virtual bool UpdateImage(bool synchronized) = 0;
  /// Live cameras grab in a thread of their own (FrameGrabber).
  virtual bool live() const { return false; }
  /// Capture time of the current image in steady-clock seconds (0: unknown).
  virtual double timestamp() const { return 0.0; }
  /// Live cameras: takes the kept frame captured nearest to `timestamp`
  /// (another camera's), so that the cameras of one cycle are paired by
  /// time. Other cameras: UpdateImage(true).
  virtual bool UpdateImageNear(double /*timestamp*/) {
    return UpdateImage(true);
  }

  const std::string &name() const { return name_; }
  Kind kind() const { return kind_; }
  const Intrinsics &intrinsics() const { return intrinsics_; }
  const Transform3fA &camera2world_pose() const { return camera2world_pose_; }
  const Transform3fA &world2camera_pose() const { return world2camera_pose_; }
  void set_camera2world_pose(const Transform3fA &camera2world_pose);
  /// The current image: BGR CV_8UC3 for color cameras, CV_16UC1 for depth.
  const cv::Mat &image() const { return image_; }
  /// Number of images delivered so far.
  int n_images() const { return n_images_; }

  /// Saves every following image to `directory` as
  /// `<name>_image_<index>.<type>`, plus a loader metafile `<name>.yaml` there
  /// that replays them.
  void StartSavingImages(const std::filesystem::path &directory, int index = 0,
                         const std::string &image_type = "png");
  void StopSavingImages();
  /// Saves the current image now (while saving is on), e.g. the first image
  /// a camera took when it was constructed.
  void SaveCurrentImage() { SaveImageIfDesired(); }
  const ImageSaveOptions &save_options() const { return save_options_; }

 protected:
  Camera(std::string name, Kind kind, const Intrinsics &intrinsics,
         const Transform3fA &camera2world_pose,
         const ImageSaveOptions &save_options);

  /// Checks (and where lossless, converts) a new image, makes it current and
  /// saves it if desired. `source` names the image in error messages.
  void SetImage(cv::Mat image, const std::filesystem::path &source);
  /// Writes the loader metafile that replays the saved images.
  virtual void WriteReplayMetafile() const = 0;

  Intrinsics intrinsics_;

 private:
  void CheckAndConvert(cv::Mat *image,
                       const std::filesystem::path &source) const;
  void SaveImageIfDesired();

  std::string name_;
  Kind kind_;
  Transform3fA camera2world_pose_ = Transform3fA::Identity();
  Transform3fA world2camera_pose_ = Transform3fA::Identity();
  ImageSaveOptions save_options_;
  cv::Mat image_;
  int n_images_ = 0;
  bool depth_checked_ = false;  // plausibility of the first depth image
};

class ColorCamera : public Camera {
 protected:
  ColorCamera(std::string name, const Intrinsics &intrinsics,
              const Transform3fA &camera2world_pose,
              const ImageSaveOptions &save_options)
      : Camera(std::move(name), Kind::kColor, intrinsics, camera2world_pose,
               save_options) {}
  void WriteReplayMetafile() const override;
};

/// Throws Error (key depth_scale) unless `depth_scale` is a positive,
/// finite number of metres per depth unit.
void ValidateDepthScale(float depth_scale);

class DepthCamera : public Camera {
 public:
  /// Metres per depth unit (0.001 for millimetres).
  float depth_scale() const { return depth_scale_; }
  /// Depth mapped to 8 bits between min_depth (white) and max_depth (black);
  /// invalid pixels (0) are black.
  cv::Mat NormalizedDepthImage(float min_depth, float max_depth) const;

 protected:
  DepthCamera(std::string name, const Intrinsics &intrinsics, float depth_scale,
              const Transform3fA &camera2world_pose,
              const ImageSaveOptions &save_options)
      : Camera(std::move(name), Kind::kDepth, intrinsics, camera2world_pose,
               save_options),
        depth_scale_(depth_scale) {}
  void WriteReplayMetafile() const override;

 private:
  float depth_scale_;
};

/// Fetches the next image of each camera (Camera::UpdateImage), skipping
/// those in `skip`. With `synchronized`, the first live camera takes its
/// newest frame and every other live camera the frame captured nearest to
/// it (UpdateImageNear), so that one cycle sees one moment. False once a
/// camera has no more images.
bool UpdateCameraImages(const std::vector<Camera *> &cameras, bool synchronized,
                        const std::function<bool(const Camera &)> &skip = {});

/// Records what `cameras` deliver into `directory` (which must not exist or
/// be empty, so that nothing is overwritten): every camera's current image
/// and then up to `max_frames` - 1 more (< 0: until a camera has no more),
/// each camera's images as `<name>_image_<k>.png` with the loader metafile
/// `<name>.yaml` that replays them. Stops early when `interrupted` returns
/// true. Returns the number of frames recorded.
int RecordCameras(const std::vector<Camera *> &cameras,
                  const std::filesystem::path &directory, int max_frames,
                  const std::function<bool()> &interrupted = {});

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_CAMERA_H_
