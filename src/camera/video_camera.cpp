// SPDX-License-Identifier: MIT
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>

#include "camera_internal.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace kinetrack {
namespace fs = std::filesystem;

namespace {

int ApiPreference(const std::string &api) {
  if (api == "any") return cv::CAP_ANY;
  if (api == "ffmpeg") return cv::CAP_FFMPEG;
  if (api == "gstreamer") return cv::CAP_GSTREAMER;
  if (api == "v4l2") return cv::CAP_V4L2;
  if (api == "images") return cv::CAP_IMAGES;
  throw Error("unknown backend '" + api +
                  "' (expected any, ffmpeg, gstreamer, v4l2 or images)",
              {}, "api");
}

}  // namespace

void VideoColorCameraOptions::Validate() const {
  const int n_sources = (device >= 0) + !device_path.empty() +
                        !video_path.empty() + !image_pattern.empty() +
                        !url.empty();
  if (n_sources != 1)
    throw Error(
        std::string(n_sources == 0 ? "no source given" : "several sources given") +
            ": set exactly one of device (an index), device_path (/dev/videoN), "
            "video_path, image_pattern (e.g. frames/%04d.png) and url",
        {}, n_sources == 0 ? "device" : "video_path");
  if (device < -1)
    throw Error("must be >= 0 (or -1: none), got " + std::to_string(device), {},
                "device");
  ApiPreference(api);
  if (width < 0 || height < 0 || (width > 0) != (height > 0))
    throw Error("width and height must both be > 0 or both 0 (the device's "
                "default), got " +
                    std::to_string(width) + "x" + std::to_string(height),
                {}, "width");
  if (!(std::isfinite(fps) && fps >= 0.0f))
    throw Error("must be >= 0, got " + std::to_string(fps), {}, "fps");
  if (!(std::isfinite(timeout) && timeout > 0.0f))
    throw Error("must be > 0 seconds, got " + std::to_string(timeout), {},
                "timeout");
  const bool file = !video_path.empty() || !image_pattern.empty();
  if ((loop || real_time) && !file)
    throw Error("applies to video_path and image_pattern only", {},
                loop ? "loop" : "real_time");
  std::error_code error;
  if (!device_path.empty() && !fs::exists(device_path, error))
    throw Error("no such device: '" + device_path +
                    "' (is the camera connected? ls /dev/video*)",
                {}, "device_path");
  if (!video_path.empty() && !fs::is_regular_file(video_path, error))
    throw Error("video file not found: '" + video_path.string() + "'", {},
                "video_path");
  if (!image_pattern.empty()) {
    const std::string name = image_pattern.filename().string();
    if (name.find('%') == std::string::npos)
      throw Error("must hold a printf-style number such as %04d, got '" +
                      image_pattern.string() + "'",
                  {}, "image_pattern");
    if (!fs::is_directory(image_pattern.parent_path().empty()
                              ? fs::path(".")
                              : image_pattern.parent_path(),
                          error))
      throw Error("directory of the pattern not found: '" +
                      image_pattern.parent_path().string() + "'",
                  {}, "image_pattern");
  }
  calibration.Validate();
  if (!IsRigid(camera2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "camera2world_pose");
  save.Validate();
}

bool VideoColorCameraOptions::live() const {
  return device >= 0 || !device_path.empty() || !url.empty() || real_time;
}

std::string VideoColorCameraOptions::DescribeSource() const {
  if (device >= 0) return "device " + std::to_string(device);
  if (!device_path.empty()) return "device_path '" + device_path + "'";
  if (!video_path.empty()) return "video_path '" + video_path.string() + "'";
  if (!image_pattern.empty())
    return "image_pattern '" + image_pattern.string() + "'";
  return "url '" + url + "'";
}

VideoColorCamera::VideoColorCamera(std::string name, const Options &options)
    : VideoColorCamera(std::move(name), options,
                       (options.Validate(), options.calibration.Resolve())) {}

VideoColorCamera::VideoColorCamera(std::string name, const Options &options,
                                   const CameraCalibration &calibration)
    // The undistorted images keep the calibration's camera matrix and size
    // (Undistorter::output_intrinsics).
    : ColorCamera(std::move(name), calibration.intrinsics,
                  options.camera2world_pose, options.save),
      options_(options),
      calibration_(calibration),
      undistorter_(calibration, Undistorter::Interpolation::kLinear) {
  if (options_.width > 0 &&
      (options_.width != calibration_.intrinsics.width ||
       options_.height != calibration_.intrinsics.height))
    throw Error("camera '" + this->name() + "': requested " +
                    std::to_string(options_.width) + "x" +
                    std::to_string(options_.height) +
                    " frames, but the intrinsics are for " +
                    std::to_string(calibration_.intrinsics.width) + "x" +
                    std::to_string(calibration_.intrinsics.height),
                {}, "width");
  Open();
  const std::string prefix = "camera '" + this->name() + "' (" +
                             options_.DescribeSource() + ")";
  // Devices and streams grab from now on; a file played in real time starts
  // playing at the first UpdateImage after this first frame (StartGrabber),
  // so that model generation does not play it away.
  if (options_.live() && !options_.real_time) StartGrabber();
  // The first frame: a source that delivers nothing is a config error.
  if (!UpdateImage(true))
    throw Error(prefix + " delivered no frame" +
                    (grabber_ && grabber_->timed_out()
                         ? " within " + std::to_string(options_.timeout) + " s"
                         : std::string()),
                {}, options_.device >= 0 ? "device" : "video_path");
}

VideoColorCamera::~VideoColorCamera() { grabber_.reset(); }

void VideoColorCamera::StartGrabber() {
  n_before_grabber_ = n_images();
  double interval = 0.0;
  if (options_.real_time) {
    double fps =
        options_.fps > 0.0f ? options_.fps : capture_->get(cv::CAP_PROP_FPS);
    if (!(fps > 0.0 && fps < 1000.0)) fps = 30.0;
    interval = 1.0 / fps;
  }
  grabber_ = std::make_unique<FrameGrabber>(
      name(),
      [this](GrabbedFrame *frame, std::string *failure) {
        return ReadFrame(&frame->image, failure);
      },
      4, interval);
}

std::unique_ptr<VideoColorCamera> VideoColorCamera::FromMetafile(
    const std::string &name, const fs::path &path) {
  return internal::CameraFromMetafile<VideoColorCamera>(name, path);
}

void VideoColorCamera::Open() {
  const int api = ApiPreference(options_.api);
  capture_ = std::make_unique<cv::VideoCapture>();
  const int timeout_ms = static_cast<int>(options_.timeout * 1000.0f);
  const std::vector<int> params = {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms,
                                   cv::CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms};
  bool opened = false;
  try {
    if (options_.device >= 0)
      opened = capture_->open(options_.device, api);
    else if (!options_.device_path.empty())
      opened = capture_->open(options_.device_path,
                              api == cv::CAP_ANY ? cv::CAP_V4L2 : api);
    else if (!options_.video_path.empty())
      opened = capture_->open(options_.video_path.string(), api);
    else if (!options_.image_pattern.empty())
      opened = capture_->open(options_.image_pattern.string(),
                              api == cv::CAP_ANY ? cv::CAP_IMAGES : api);
    else
      opened = capture_->open(options_.url, api, params);
  } catch (const cv::Exception &exception) {
    throw Error("camera '" + name() + "': OpenCV could not open " +
                    options_.DescribeSource() + ": " + exception.err,
                {}, "api");
  }
  if (!opened)
    throw Error("camera '" + name() + "': could not open " +
                    options_.DescribeSource() +
                    (options_.device >= 0 || !options_.device_path.empty()
                         ? " (is the device connected, and readable by this "
                           "user?)"
                         : " (no OpenCV backend reads it; try api: ffmpeg or "
                           "gstreamer)"),
                {},
                options_.device >= 0            ? "device"
                : !options_.device_path.empty() ? "device_path"
                : !options_.url.empty()         ? "url"
                : !options_.video_path.empty()  ? "video_path"
                                                : "image_pattern");
  if (options_.width > 0) {
    capture_->set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
    capture_->set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
  }
  if (options_.fps > 0.0f && !options_.real_time)
    capture_->set(cv::CAP_PROP_FPS, options_.fps);
}

// Runs on the grabber's thread for live sources, on the caller's otherwise.
bool VideoColorCamera::ReadFrame(cv::Mat *frame, std::string *failure) {
  if (!capture_->read(*frame) || frame->empty()) {
    const bool file =
        !options_.video_path.empty() || !options_.image_pattern.empty();
    if (file && options_.loop && n_read_ > 0) {
      Open();
      n_read_ = 0;
      if (capture_->read(*frame) && !frame->empty()) {
        ++n_read_;
        return true;
      }
    }
    if (!file) *failure = "the source stopped delivering frames";
    return false;
  }
  ++n_read_;
  return true;
}

void VideoColorCamera::Deliver(cv::Mat frame) {
  if (frame.type() == CV_8UC1)
    cv::cvtColor(frame, frame, cv::COLOR_GRAY2BGR);
  else if (frame.type() == CV_8UC4)
    cv::cvtColor(frame, frame, cv::COLOR_BGRA2BGR);
  const fs::path source = options_.DescribeSource();
  if (frame.cols != calibration_.intrinsics.width ||
      frame.rows != calibration_.intrinsics.height)
    throw Error("camera '" + name() + "' delivers " +
                    std::to_string(frame.cols) + "x" +
                    std::to_string(frame.rows) +
                    " frames, but its intrinsics are for " +
                    std::to_string(calibration_.intrinsics.width) + "x" +
                    std::to_string(calibration_.intrinsics.height) +
                    (options_.width > 0 ? " (the device ignored the requested "
                                          "width and height)"
                                        : " (set width and height, or "
                                          "calibrate at this size)"),
                {}, "intrinsics");
  cv::Mat undistorted;
  undistorter_.Apply(frame, &undistorted);
  SetImage(std::move(undistorted), source);
}

bool VideoColorCamera::UpdateImage(bool synchronized) {
  if (!grabber_ && options_.real_time && n_images() > 0) StartGrabber();
  if (!grabber_) {
    cv::Mat frame;
    std::string failure;
    if (!ReadFrame(&frame, &failure)) return false;
    timestamp_ = SteadyClockSeconds();
    Deliver(std::move(frame));
    return true;
  }
  GrabbedFrame frame;
  const auto timeout = std::chrono::milliseconds(
      static_cast<int64_t>(options_.timeout * 1000.0f));
  if (!grabber_->TakeNewest(synchronized || n_images() == 0, timeout,
                            &frame)) {
    const std::string prefix =
        "camera '" + name() + "' (" + options_.DescribeSource() + ")";
    if (grabber_->timed_out())
      throw Error(prefix + " delivered no frame for " +
                  std::to_string(options_.timeout) + " s");
    const std::string failure = grabber_->failure();
    if (!failure.empty()) throw Error(prefix + ": " + failure);
    return false;  // end of a real-time file
  }
  timestamp_ = frame.timestamp;
  Deliver(std::move(frame.image));
  return true;
}

bool VideoColorCamera::UpdateImageNear(double timestamp) {
  if (!grabber_ && options_.real_time && n_images() > 0) StartGrabber();
  if (!grabber_) return UpdateImage(true);
  GrabbedFrame frame;
  const auto timeout = std::chrono::milliseconds(
      static_cast<int64_t>(options_.timeout * 1000.0f));
  if (!grabber_->TakeNearest(timestamp, timeout, &frame)) {
    const std::string failure = grabber_->failure();
    if (!failure.empty())
      throw Error("camera '" + name() + "' (" + options_.DescribeSource() +
                  "): " + failure);
    return false;
  }
  timestamp_ = frame.timestamp;
  Deliver(std::move(frame.image));
  return true;
}

FrameGrabberCounts VideoColorCamera::counts() const {
  if (grabber_) {
    FrameGrabberCounts counts = grabber_->counts();
    counts.captured += n_before_grabber_;
    counts.delivered += n_before_grabber_;
    return counts;
  }
  FrameGrabberCounts counts;
  counts.captured = counts.delivered = n_images();
  return counts;
}

}  // namespace kinetrack
