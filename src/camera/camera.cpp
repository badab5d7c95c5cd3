// SPDX-License-Identifier: MIT
#include <kinetrack/camera/camera.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace kinetrack {
namespace fs = std::filesystem;

void ImageSaveOptions::Validate() const {
  if (save_images && save_directory.empty())
    throw Error("save_images is set but save_directory is empty", {},
                "save_directory");
  if (save_index < 0)
    throw Error("must be >= 0, got " + std::to_string(save_index), {},
                "save_index");
  if (save_image_type.empty() ||
      save_image_type.find('.') != std::string::npos ||
      save_image_type.find('/') != std::string::npos)
    throw Error("must be a file extension such as png (no dot), got '" +
                    save_image_type + "'",
                {}, "save_image_type");
}

Camera::Camera(std::string name, Kind kind, const Intrinsics &intrinsics,
               const Transform3fA &camera2world_pose,
               const ImageSaveOptions &save_options)
    : intrinsics_(intrinsics),
      name_(std::move(name)),
      kind_(kind),
      save_options_(save_options) {
  intrinsics_.Validate();
  // A principal point outside the image is a typo (pixels swapped with
  // millimetres, width with height), not a camera.
  const Intrinsics &k = intrinsics_;
  if (k.pp_x < 0.0f || k.pp_x > k.width || k.pp_y < 0.0f || k.pp_y > k.height)
    throw Error("camera '" + name_ + "': the principal point (" +
                    std::to_string(k.pp_x) + ", " + std::to_string(k.pp_y) +
                    ") lies outside its " + std::to_string(k.width) + "x" +
                    std::to_string(k.height) + " image",
                {}, "intrinsics");
  save_options_.Validate();
  set_camera2world_pose(camera2world_pose);
}

void Camera::set_camera2world_pose(const Transform3fA &camera2world_pose) {
  KINETRACK_CHECK(IsRigid(camera2world_pose.matrix()),
                  "camera2world_pose must be rigid");
  camera2world_pose_ = camera2world_pose;
  world2camera_pose_ = camera2world_pose.inverse();
}

void Camera::StartSavingImages(const fs::path &directory, int index,
                               const std::string &image_type) {
  ImageSaveOptions options;
  options.save_directory = directory;
  options.save_index = index;
  options.save_image_type = image_type;
  options.save_images = true;
  options.Validate();
  save_options_ = options;
}

void Camera::StopSavingImages() { save_options_.save_images = false; }

void Camera::CheckAndConvert(cv::Mat *image, const fs::path &source) const {
  const std::string what = kind_ == Kind::kColor ? "color" : "depth";
  if (image->empty()) throw Error(what + " image is empty", source);
  if (kind_ == Kind::kColor) {
    if (image->type() == CV_8UC4) {
      cv::cvtColor(*image, *image, cv::COLOR_BGRA2BGR);  // PNG alpha: drop it
    } else if (image->type() != CV_8UC3) {
      throw Error("camera '" + name_ +
                      "' expects an 8-bit, 3-channel color image, got " +
                      DescribeImageType(image->type()),
                  source);
    }
  } else if (image->type() != CV_16UC1) {
    throw Error("camera '" + name_ +
                    "' expects a 16-bit unsigned, 1-channel depth image, got " +
                    DescribeImageType(image->type()),
                source);
  }
  if (image->cols != intrinsics_.width || image->rows != intrinsics_.height)
    throw Error(
        "camera '" + name_ + "' expects " + std::to_string(intrinsics_.width) +
            "x" + std::to_string(intrinsics_.height) +
            " images (its intrinsics), got " + std::to_string(image->cols) +
            "x" + std::to_string(image->rows),
        source);
}

namespace {
// Depth images that cannot be what the camera's settings say: no valid
// pixel at all, or a median depth that only a depth_scale off by 1000 (or
// a colour image saved as depth) explains. Warned once per camera.
void WarnAboutImplausibleDepth(const std::string &camera, const cv::Mat &depth,
                               float depth_scale, const fs::path &source) {
  std::vector<uint16_t> samples;
  for (int y = 0; y < depth.rows; y += 4) {
    const uint16_t *row = depth.ptr<uint16_t>(y);
    for (int x = 0; x < depth.cols; x += 4)
      if (row[x]) samples.push_back(row[x]);
  }
  if (samples.empty()) {
    KINETRACK_LOG(kWarning) << "camera '" << camera << "': depth image "
                            << source.string()
                            << " has no valid (non-zero) pixel";
    return;
  }
  std::nth_element(samples.begin(), samples.begin() + samples.size() / 2,
                   samples.end());
  const float median = samples[samples.size() / 2] * depth_scale;
  if (median > 20.0f || median < 0.02f)
    KINETRACK_LOG(kWarning)
        << "camera '" << camera << "': the median depth of " << source.string()
        << " is " << median << " m with depth_scale " << depth_scale
        << " m per unit; is depth_scale right (0.001 for millimetres)?";
}
}  // namespace

void ValidateDepthScale(float depth_scale) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0f))
    throw Error(
        "must be a positive number of metres per depth unit (0.001 for "
        "millimetres), got " +
            std::to_string(depth_scale),
        {}, "depth_scale");
}

void Camera::SetImage(cv::Mat image, const fs::path &source) {
  CheckAndConvert(&image, source);
  image_ = std::move(image);
  ++n_images_;
  if (kind_ == Kind::kDepth && !depth_checked_) {
    depth_checked_ = true;
    WarnAboutImplausibleDepth(name_, image_,
                              static_cast<const DepthCamera *>(this)->depth_scale(),
                              source);
  }
  SaveImageIfDesired();
}

void Camera::SaveImageIfDesired() {
  if (!save_options_.save_images) return;
  const bool first =
      !fs::exists(save_options_.save_directory / (name_ + ".yaml"));
  fs::create_directories(save_options_.save_directory);
  const fs::path path =
      save_options_.save_directory /
      (name_ + "_image_" + std::to_string(save_options_.save_index) + "." +
       save_options_.save_image_type);
  WriteImage(path, image_);
  if (first) WriteReplayMetafile();
  ++save_options_.save_index;
}

namespace {
LoaderCameraOptions ReplayOptions(const std::string &name,
                                  const Intrinsics &intrinsics,
                                  const Transform3fA &camera2world_pose,
                                  const ImageSaveOptions &save) {
  LoaderCameraOptions options;
  options.load_directory = save.save_directory;
  options.intrinsics = intrinsics;
  options.camera2world_pose = camera2world_pose;
  options.image_name_pre = name + "_image_";
  options.load_index = save.save_index;
  options.load_image_type = save.save_image_type;
  return options;
}
}  // namespace

void ColorCamera::WriteReplayMetafile() const {
  WriteOptionsToMetafile(
      ReplayOptions(name(), intrinsics(), camera2world_pose(), save_options()),
      save_options().save_directory / (name() + ".yaml"));
}

void DepthCamera::WriteReplayMetafile() const {
  LoaderDepthCamera::Options options;
  static_cast<LoaderCameraOptions &>(options) =
      ReplayOptions(name(), intrinsics(), camera2world_pose(), save_options());
  options.depth_scale = depth_scale_;
  WriteOptionsToMetafile(options,
                         save_options().save_directory / (name() + ".yaml"));
}

cv::Mat DepthCamera::NormalizedDepthImage(float min_depth,
                                          float max_depth) const {
  KINETRACK_CHECK(max_depth > min_depth, "max_depth must exceed min_depth");
  cv::Mat normalized(image().size(), CV_8UC1);
  for (int v = 0; v < image().rows; ++v) {
    const uint16_t *in = image().ptr<uint16_t>(v);
    uint8_t *out = normalized.ptr<uint8_t>(v);
    for (int u = 0; u < image().cols; ++u) {
      if (in[u] == 0) {
        out[u] = 0;
        continue;
      }
      const float t = 1.0f - (in[u] * depth_scale_ - min_depth) *
                                 (1.0f / (max_depth - min_depth));
      out[u] = static_cast<uint8_t>(std::clamp(t, 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
  return normalized;
}

bool UpdateCameraImages(const std::vector<Camera *> &cameras,
                        bool synchronized,
                        const std::function<bool(const Camera &)> &skip) {
  double reference_time = 0.0;
  for (Camera *camera : cameras) {
    if (skip && skip(*camera)) continue;
    const bool paired = synchronized && camera->live() && reference_time > 0.0;
    if (!(paired ? camera->UpdateImageNear(reference_time)
                 : camera->UpdateImage(synchronized)))
      return false;
    if (synchronized && camera->live() && reference_time == 0.0)
      reference_time = camera->timestamp();
  }
  return true;
}

int RecordCameras(const std::vector<Camera *> &cameras,
                  const fs::path &directory, int max_frames,
                  const std::function<bool()> &interrupted) {
  if (cameras.empty()) throw Error("there is no camera to record");
  std::error_code error;
  if (fs::exists(directory, error) &&
      (!fs::is_directory(directory, error) ||
       !fs::is_empty(directory, error)))
    throw Error(
        "exists and is not an empty directory; recordings never overwrite "
        "files (choose a new folder)",
        directory);
  for (Camera *camera : cameras) {
    camera->StartSavingImages(directory, 0, "png");
    camera->SaveCurrentImage();
  }
  int n_frames = 1;
  while (max_frames < 0 || n_frames < max_frames) {
    if (interrupted && interrupted()) break;
    if (!UpdateCameraImages(cameras, true)) break;
    ++n_frames;
  }
  for (Camera *camera : cameras) camera->StopSavingImages();
  return n_frames;
}

}  // namespace kinetrack
