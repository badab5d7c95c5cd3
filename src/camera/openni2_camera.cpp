// SPDX-License-Identifier: MIT
#include <kinetrack/camera/openni2_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>

#include "camera_internal.h"

#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#if KINETRACK_HAVE_OPENNI2
#include <OpenNI.h>
#endif

namespace kinetrack {
namespace fs = std::filesystem;

bool OpenNI2Available() { return KINETRACK_HAVE_OPENNI2; }

void OpenNI2CameraOptions::Validate() const {
  if (!uri.empty() && !oni_path.empty())
    throw Error("give a device uri or an oni_path, not both", {}, "oni_path");
  std::error_code error;
  if (!oni_path.empty() && !fs::is_regular_file(oni_path, error))
    throw Error("recording not found: '" + oni_path.string() + "'", {},
                "oni_path");
  if (width <= 0 || height <= 0)
    throw Error("must be > 0, got " + std::to_string(width) + "x" +
                    std::to_string(height),
                {}, "width");
  if (fps <= 0) throw Error("must be > 0", {}, "fps");
  if (!(std::isfinite(timeout) && timeout > 0.0f))
    throw Error("must be > 0 seconds", {}, "timeout");
  if (intrinsics.width > 0 || !calibration_path.empty()) {
    CameraIntrinsicsSource source{intrinsics, distortion_coefficients,
                                  calibration_path};
    source.Validate();
  } else if (!distortion_coefficients.empty()) {
    throw Error("distortion_coefficients need intrinsics", {},
                "distortion_coefficients");
  }
  if (!IsRigid(camera2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "camera2world_pose");
  save.Validate();
}

namespace internal {

#if KINETRACK_HAVE_OPENNI2
namespace {

// One OpenNI2 device per uri (or recording), shared by the cameras on it.
struct SharedDevice {
  openni::Device device;
  bool has_color_fov = false;
  float color_fov_x = 0.0f, color_fov_y = 0.0f;
  bool recording = false;
};

std::mutex &DeviceMutex() {
  static std::mutex mutex;
  return mutex;
}

std::shared_ptr<SharedDevice> AcquireDevice(const std::string &label,
                                            const OpenNI2CameraOptions &o) {
  std::lock_guard<std::mutex> lock(DeviceMutex());
  static bool initialized = false;
  if (!initialized) {
    if (openni::OpenNI::initialize() != openni::STATUS_OK)
      throw Error(label + ": OpenNI2 did not initialise: " +
                  openni::OpenNI::getExtendedError());
    initialized = true;
  }
  static std::map<std::string, std::weak_ptr<SharedDevice>> devices;
  const std::string key =
      o.oni_path.empty() ? "uri:" + o.uri : "oni:" + o.oni_path.string();
  if (auto existing = devices[key].lock()) return existing;
  auto shared = std::make_shared<SharedDevice>();
  const std::string target = o.oni_path.empty() ? o.uri : o.oni_path.string();
  if (o.oni_path.empty()) {
    openni::Array<openni::DeviceInfo> list;
    openni::OpenNI::enumerateDevices(&list);
    if (list.getSize() == 0)
      throw Error(label +
                      ": no OpenNI2 device found (is it connected and "
                      "readable by this user? The udev rules of libopenni2-0 "
                      "or libfreenect's OpenNI2 driver must be installed)",
                  {}, "uri");
  }
  if (shared->device.open(target.empty() ? openni::ANY_DEVICE
                                         : target.c_str()) != openni::STATUS_OK)
    throw Error(label + ": could not open " +
                    (target.empty() ? std::string("the first OpenNI2 device")
                                    : "'" + target + "'") +
                    ": " + openni::OpenNI::getExtendedError(),
                {}, o.oni_path.empty() ? "uri" : "oni_path");
  if (!o.oni_path.empty()) {
    shared->recording = true;
    if (openni::PlaybackControl *playback =
            shared->device.getPlaybackControl()) {
      playback->setSpeed(-1.0f);  // a frame per read: an exact replay
      playback->setRepeatEnabled(false);
    }
  }
  devices[key] = shared;
  return shared;
}

}  // namespace
#endif

class OpenNI2Stream {
 public:
  static std::unique_ptr<OpenNI2Stream> Open(const std::string &label,
                                             const OpenNI2CameraOptions &o,
                                             bool color,
                                             bool register_to_color) {
    o.Validate();
    auto stream = std::unique_ptr<OpenNI2Stream>(new OpenNI2Stream());
    stream->label_ = label;
    stream->timeout_ms_ = static_cast<int>(o.timeout * 1000.0f);
#if KINETRACK_HAVE_OPENNI2
    stream->device_ = AcquireDevice(label, o);
    openni::Device &device = stream->device_->device;
    const openni::SensorType sensor =
        color ? openni::SENSOR_COLOR : openni::SENSOR_DEPTH;
    if (!device.hasSensor(sensor))
      throw Error(label + ": the device has no " +
                  (color ? "colour" : "depth") + " sensor");
    if (stream->stream_.create(device, sensor) != openni::STATUS_OK)
      throw Error(label + ": could not create the stream: " +
                  openni::OpenNI::getExtendedError());
    const openni::PixelFormat format =
        color ? openni::PIXEL_FORMAT_RGB888 : openni::PIXEL_FORMAT_DEPTH_1_MM;
    if (!stream->device_->recording) {
      const auto &modes = device.getSensorInfo(sensor)->getSupportedVideoModes();
      int chosen = -1;
      std::string supported;
      for (int n = 0; n < modes.getSize(); ++n) {
        if (modes[n].getPixelFormat() != format) continue;
        supported += (supported.empty() ? "" : ", ") +
                     std::to_string(modes[n].getResolutionX()) + "x" +
                     std::to_string(modes[n].getResolutionY()) + "@" +
                     std::to_string(modes[n].getFps());
        if (modes[n].getResolutionX() == o.width &&
            modes[n].getResolutionY() == o.height &&
            modes[n].getFps() == o.fps)
          chosen = n;
      }
      if (chosen < 0)
        throw Error(label + ": the device has no " + std::to_string(o.width) +
                        "x" + std::to_string(o.height) + "@" +
                        std::to_string(o.fps) + " mode (it offers " +
                        (supported.empty() ? "none" : supported) + ")",
                    {}, "width");
      stream->stream_.setVideoMode(modes[chosen]);
    }
    stream->stream_.setMirroringEnabled(false);
    if (color) {
      stream->device_->has_color_fov = true;
      stream->device_->color_fov_x = stream->stream_.getHorizontalFieldOfView();
      stream->device_->color_fov_y = stream->stream_.getVerticalFieldOfView();
    } else if (register_to_color) {
      if (device.isImageRegistrationModeSupported(
              openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) &&
          device.setImageRegistrationMode(
              openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) == openni::STATUS_OK) {
        stream->registered_ = true;
        device.setDepthColorSyncEnabled(true);
      } else {
        KINETRACK_LOG(kWarning)
            << label
            << ": the device cannot register depth to colour; depth keeps its "
               "own intrinsics (set camera2world_pose relative to the colour "
               "camera)";
      }
    }
    if (stream->stream_.start() != openni::STATUS_OK)
      throw Error(label + ": could not start the stream: " +
                  openni::OpenNI::getExtendedError());
    const openni::VideoMode mode = stream->stream_.getVideoMode();
    // Intrinsics: given, or from the field of view (of the colour sensor
    // for registered depth).
    CameraCalibration &c = stream->calibration_;
    if (o.intrinsics.width > 0 || !o.calibration_path.empty()) {
      c = CameraIntrinsicsSource{o.intrinsics, o.distortion_coefficients,
                                 o.calibration_path}
              .Resolve();
    } else {
      float fov_x = stream->stream_.getHorizontalFieldOfView();
      float fov_y = stream->stream_.getVerticalFieldOfView();
      if (stream->registered_) {
        if (!stream->device_->has_color_fov) {
          openni::VideoStream probe;
          if (probe.create(device, openni::SENSOR_COLOR) == openni::STATUS_OK) {
            stream->device_->has_color_fov = true;
            stream->device_->color_fov_x = probe.getHorizontalFieldOfView();
            stream->device_->color_fov_y = probe.getVerticalFieldOfView();
            probe.destroy();
          }
        }
        fov_x = stream->device_->color_fov_x;
        fov_y = stream->device_->color_fov_y;
      }
      c.intrinsics.width = mode.getResolutionX();
      c.intrinsics.height = mode.getResolutionY();
      c.intrinsics.f_u = 0.5f * c.intrinsics.width / std::tan(0.5f * fov_x);
      c.intrinsics.f_v = 0.5f * c.intrinsics.height / std::tan(0.5f * fov_y);
      c.intrinsics.pp_x = 0.5f * (c.intrinsics.width - 1);
      c.intrinsics.pp_y = 0.5f * (c.intrinsics.height - 1);
      c.Validate("intrinsics");
    }
#else
    (void)color;
    (void)register_to_color;
    throw Error(label +
                ": this build of kinetrack has no OpenNI2 support (apt-get "
                "install libopenni2-dev, then configure and build again)");
#endif
    stream->undistorter_ = std::make_unique<Undistorter>(
        stream->calibration_, color ? Undistorter::Interpolation::kLinear
                                    : Undistorter::Interpolation::kNearest);
    return stream;
  }

  ~OpenNI2Stream() {
#if KINETRACK_HAVE_OPENNI2
    stream_.stop();
    stream_.destroy();
#endif
  }

  const Intrinsics &intrinsics() const {
    return undistorter_->output_intrinsics();
  }
  bool registered() const { return registered_; }

  /// False at the end of a recording; throws when a device goes silent.
  bool Read(cv::Mat *image) {
#if KINETRACK_HAVE_OPENNI2
    openni::VideoStream *streams[] = {&stream_};
    int ready = -1;
    if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, timeout_ms_) !=
        openni::STATUS_OK) {
      if (device_->recording) return false;
      throw Error(label_ + ": no frame for " + std::to_string(timeout_ms_) +
                  " ms (the device was unplugged or stopped)");
    }
    openni::VideoFrameRef frame;
    if (stream_.readFrame(&frame) != openni::STATUS_OK || !frame.isValid()) {
      if (device_->recording) return false;
      throw Error(label_ + ": could not read a frame: " +
                  openni::OpenNI::getExtendedError());
    }
    const int type = frame.getVideoMode().getPixelFormat() ==
                             openni::PIXEL_FORMAT_RGB888
                         ? CV_8UC3
                         : CV_16UC1;
    const cv::Mat view(frame.getHeight(), frame.getWidth(), type,
                       const_cast<void *>(frame.getData()),
                       frame.getStrideInBytes());
    cv::Mat converted;
    if (type == CV_8UC3)
      cv::cvtColor(view, converted, cv::COLOR_RGB2BGR);
    else
      converted = view.clone();
    undistorter_->Apply(converted, image);
    return true;
#else
    (void)image;
    return false;
#endif
  }

 private:
  OpenNI2Stream() = default;
  std::string label_;
  int timeout_ms_ = 2000;
  bool registered_ = false;
  CameraCalibration calibration_;
  std::unique_ptr<Undistorter> undistorter_;
#if KINETRACK_HAVE_OPENNI2
  std::shared_ptr<SharedDevice> device_;
  openni::VideoStream stream_;
#endif
};

}  // namespace internal

OpenNI2ColorCamera::OpenNI2ColorCamera(std::string name, const Options &options)
    : OpenNI2ColorCamera(
          name, options,
          internal::OpenNI2Stream::Open("OpenNI2ColorCamera '" + name + "'",
                                        options, true, false)) {}

OpenNI2ColorCamera::OpenNI2ColorCamera(
    std::string name, const Options &options,
    std::unique_ptr<internal::OpenNI2Stream> stream)
    : ColorCamera(std::move(name), stream->intrinsics(),
                  options.camera2world_pose, options.save),
      stream_(std::move(stream)) {
  if (!UpdateImage(true))
    throw Error("OpenNI2ColorCamera '" + this->name() +
                "': the recording holds no colour frame");
}

OpenNI2ColorCamera::~OpenNI2ColorCamera() = default;

std::unique_ptr<OpenNI2ColorCamera> OpenNI2ColorCamera::FromMetafile(
    const std::string &name, const fs::path &path) {
  return internal::CameraFromMetafile<OpenNI2ColorCamera>(name, path);
}

bool OpenNI2ColorCamera::UpdateImage(bool /*synchronized*/) {
  cv::Mat image;
  if (!stream_->Read(&image)) return false;
  SetImage(std::move(image), "OpenNI2 colour frame");
  return true;
}

OpenNI2DepthCamera::OpenNI2DepthCamera(std::string name, const Options &options)
    : OpenNI2DepthCamera(name, options,
                         internal::OpenNI2Stream::Open(
                             "OpenNI2DepthCamera '" + name + "'", options,
                             false, options.register_to_color)) {}

OpenNI2DepthCamera::OpenNI2DepthCamera(
    std::string name, const Options &options,
    std::unique_ptr<internal::OpenNI2Stream> stream)
    : DepthCamera(std::move(name), stream->intrinsics(), 0.001f,
                  options.camera2world_pose, options.save),
      stream_(std::move(stream)) {
  if (!UpdateImage(true))
    throw Error("OpenNI2DepthCamera '" + this->name() +
                "': the recording holds no depth frame");
}

OpenNI2DepthCamera::~OpenNI2DepthCamera() = default;

std::unique_ptr<OpenNI2DepthCamera> OpenNI2DepthCamera::FromMetafile(
    const std::string &name, const fs::path &path) {
  return internal::CameraFromMetafile<OpenNI2DepthCamera>(name, path);
}

bool OpenNI2DepthCamera::UpdateImage(bool /*synchronized*/) {
  cv::Mat image;
  if (!stream_->Read(&image)) return false;
  SetImage(std::move(image), "OpenNI2 depth frame");
  return true;
}

bool OpenNI2DepthCamera::registered() const { return stream_->registered(); }

}  // namespace kinetrack
