// SPDX-License-Identifier: MIT
// A colour camera over OpenCV's VideoCapture: webcams and other V4L2
// devices, video files, image sequences and network streams.
#ifndef KINETRACK_CAMERA_VIDEO_CAMERA_H_
#define KINETRACK_CAMERA_VIDEO_CAMERA_H_

#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/camera.h>
#include <kinetrack/camera/frame_grabber.h>

#include <memory>

namespace cv {
class VideoCapture;
}

namespace kinetrack {

/// Exactly one source: `device` (an index, 0 for the first webcam),
/// `device_path` (/dev/video0), `video_path` (a file), `image_pattern`
/// (printf-style, e.g. frames/%04d.png, relative to the metafile) or `url`
/// (whatever OpenCV's FFmpeg or GStreamer backends open, e.g. rtsp://...).
/// Devices and streams are live: a thread grabs frames as they come and the
/// tracker takes the newest (FrameGrabber). Files and image sequences are
/// read frame by frame, so a replay is exact; `real_time: 1` plays them at
/// their frame rate instead, dropping the frames a slow tracker misses.
struct VideoColorCameraOptions {
  /// VideoColorCamera source: a device index (0: the first webcam); -1 none.
  int device = -1;
  /// VideoColorCamera source: a V4L2 device such as /dev/video0.
  std::string device_path;
  /// VideoColorCamera source: a video file (any format FFmpeg reads), relative
  /// to the metafile.
  std::filesystem::path video_path;
  /// VideoColorCamera source: printf-style image files such as frames/%04d.png,
  /// relative to the metafile.
  std::filesystem::path image_pattern;
  /// VideoColorCamera source: a stream OpenCV's FFmpeg or GStreamer backends
  /// open (rtsp://, http://, a GStreamer pipeline).
  std::string url;
  /// OpenCV backend: any, ffmpeg, gstreamer, v4l2 or images.
  std::string api = "any";
  int width = 0;     ///< requested capture width (0: the device's default)
  int height = 0;    ///< Requested capture height in pixels.
  float fps = 0.0f;  ///< requested frame rate; for real_time files, the rate
                     ///< to play at (0: the file's own)
  bool loop =
      false;  ///< Video files and image patterns: start over at the end.
  bool real_time =
      false;  ///< Video files and image patterns: play at their frame rate in a
              ///< grabber thread, dropping the frames a slow tracker misses
              ///< (otherwise every frame is read in turn, an exact replay).
  /// Seconds without a frame from a live source before it counts as gone.
  float timeout = 5.0f;
  /// Where the intrinsics come from: intrinsics (with
  /// distortion_coefficients) or calibration_path, exactly one.
  CameraIntrinsicsSource calibration;
  /// Pose of the camera in the world.
  Transform3fA camera2world_pose = Transform3fA::Identity();
  /// Saving of the images it delivers (save_images, save_directory, ...).
  ImageSaveOptions save;

  void Validate() const;
  bool live() const;
  /// The source as one phrase for messages, e.g. "video_path '/a/b.avi'".
  std::string DescribeSource() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("device", &device);
    v.Optional("device_path", &device_path);
    v.Optional("video_path", &video_path);
    v.Optional("image_pattern", &image_pattern);
    v.Optional("url", &url);
    v.Optional("api", &api);
    v.Optional("width", &width);
    v.Optional("height", &height);
    v.Optional("fps", &fps);
    v.Optional("loop", &loop);
    v.Optional("real_time", &real_time);
    v.Optional("timeout", &timeout);
    calibration.Visit(v);
    v.Optional("camera2world_pose", &camera2world_pose);
    save.Visit(v);
  }
};

class VideoColorCamera : public ColorCamera {
 public:
  using Options = VideoColorCameraOptions;
  /// Opens the source and takes the first frame; throws Error naming the
  /// camera and the key when the source cannot be opened, delivers nothing
  /// within `timeout`, or its frames do not have the intrinsics' size.
  VideoColorCamera(std::string name, const Options &options);
  ~VideoColorCamera() override;
  static std::unique_ptr<VideoColorCamera> FromMetafile(
      const std::string &name, const std::filesystem::path &path);

  /// Files: the next frame (false at the end unless `loop`). Live sources:
  /// the newest frame; with `synchronized`, waits for a fresh one. Throws
  /// Error when a live source stopped delivering.
  bool UpdateImage(bool synchronized) override;
  bool live() const override { return options_.live(); }
  /// Capture time of the current image (steady clock seconds).
  double timestamp() const override { return timestamp_; }
  bool UpdateImageNear(double timestamp) override;

  const Options &options() const { return options_; }
  /// Frames captured, delivered and dropped (live and real-time sources);
  /// for frame-by-frame files every read frame counts as delivered.
  FrameGrabberCounts counts() const;
  /// The calibration of the source's (distorted) images; intrinsics() are
  /// those of the undistorted images the camera delivers.
  const CameraCalibration &calibration() const { return calibration_; }

 private:
  VideoColorCamera(std::string name, const Options &options,
                   const CameraCalibration &calibration);
  void Open();
  void StartGrabber();
  bool ReadFrame(cv::Mat *frame, std::string *failure);
  void Deliver(cv::Mat frame);

  Options options_;
  CameraCalibration calibration_;
  Undistorter undistorter_;
  std::unique_ptr<cv::VideoCapture> capture_;
  std::unique_ptr<FrameGrabber> grabber_;
  double timestamp_ = 0.0;
  int64_t n_read_ = 0;
  int n_before_grabber_ = 0;  // frames read before the grabber started
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_VIDEO_CAMERA_H_
