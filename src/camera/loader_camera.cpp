// SPDX-License-Identifier: MIT
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>

#include "camera_internal.h"

#include <cmath>

namespace kinetrack {
namespace fs = std::filesystem;

void LoaderCameraOptions::Validate() const {
  if (load_directory.empty())
    throw Error("must name the directory holding the images", {},
                "load_directory");
  intrinsics_source().Validate();
  if (!IsRigid(camera2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "camera2world_pose");
  if (load_index < 0)
    throw Error("must be >= 0, got " + std::to_string(load_index), {},
                "load_index");
  if (n_leading_zeros < 0 || n_leading_zeros > 16)
    throw Error("must be in 0..16, got " + std::to_string(n_leading_zeros), {},
                "n_leading_zeros");
  if (load_image_type.empty() || load_image_type.find('.') != std::string::npos)
    throw Error("must be a file extension such as png (no dot), got '" +
                    load_image_type + "'",
                {}, "load_image_type");
  save.Validate();
  if (save.save_images) {
    std::error_code error;
    const bool same_directory =
        fs::exists(save.save_directory, error) &&
        fs::equivalent(save.save_directory, load_directory, error);
    if (same_directory)
      throw Error(
          "equals load_directory: saved images could overwrite the recorded "
          "ones",
          {}, "save_directory");
  }
}

fs::path LoaderCameraOptions::ImagePath(int index) const {
  std::string number = std::to_string(index);
  if (static_cast<int>(number.size()) < n_leading_zeros)
    number.insert(0, n_leading_zeros - number.size(), '0');
  return load_directory /
         (image_name_pre + number + image_name_post + "." + load_image_type);
}

namespace {
// The first image must exist: a loader camera with no images is a config error.
cv::Mat LoadFirstImage(const LoaderCameraOptions &options,
                       const std::string &name) {
  const fs::path path = options.ImagePath(options.load_index);
  std::error_code error;
  if (!fs::is_directory(options.load_directory, error))
    throw Error("camera '" + name +
                    "': load_directory does not exist or is not a directory",
                options.load_directory, "load_directory");
  if (!fs::exists(path, error))
    throw Error(
        "camera '" + name +
            "': first image not found (check load_directory, "
            "image_name_pre, load_index, n_leading_zeros, image_name_post "
            "and load_image_type)",
        path);
  return ReadImage(path);
}

// Undistorts a loaded image (when the calibration has distortion) after
// checking its size, so that a wrong size names the image, not the maps.
cv::Mat LoadImage(const Undistorter &undistorter, cv::Mat image,
                  const Intrinsics &intrinsics) {
  if (image.cols != intrinsics.width || image.rows != intrinsics.height)
    return image;  // SetImage reports the size
  cv::Mat undistorted;
  undistorter.Apply(image, &undistorted);
  return undistorted;
}

}  // namespace

LoaderColorCamera::LoaderColorCamera(std::string name, const Options &options)
    : LoaderColorCamera(std::move(name), options,
                        (options.Validate(),
                         options.intrinsics_source().Resolve())) {}

LoaderColorCamera::LoaderColorCamera(std::string name, const Options &options,
                                     const CameraCalibration &calibration)
    : ColorCamera(std::move(name), calibration.intrinsics,
                  options.camera2world_pose, options.save),
      options_(options),
      undistorter_(calibration, Undistorter::Interpolation::kLinear),
      next_load_index_(options.load_index) {
  options_.intrinsics = calibration.intrinsics;
  SetImage(LoadImage(undistorter_, LoadFirstImage(options_, this->name()),
                     calibration.intrinsics),
           options_.ImagePath(next_load_index_));
  ++next_load_index_;
}

std::unique_ptr<LoaderColorCamera> LoaderColorCamera::FromMetafile(
    const std::string &name, const fs::path &path) {
  return internal::CameraFromMetafile<LoaderColorCamera>(name, path);
}

namespace {
// The end of a recording, or a gap in it (an error: tracking would stop
// early without a word).
bool NextImageExists(const LoaderCameraOptions &options, int index,
                     const std::string &name) {
  std::error_code error;
  if (fs::exists(options.ImagePath(index), error)) return true;
  if (fs::exists(options.ImagePath(index + 1), error))
    throw Error("camera '" + name + "': image " + std::to_string(index) +
                    " is missing in the middle of the recording (image " +
                    std::to_string(index + 1) + " exists)",
                options.ImagePath(index));
  return false;
}
}  // namespace

bool LoaderColorCamera::UpdateImage(bool /*synchronized*/) {
  const fs::path path = options_.ImagePath(next_load_index_);
  if (!NextImageExists(options_, next_load_index_, name()))
    return false;  // end of the recorded sequence
  SetImage(LoadImage(undistorter_, ReadImage(path), options_.intrinsics),
           path);
  ++next_load_index_;
  return true;
}

void LoaderDepthCamera::Options::Validate() const {
  LoaderCameraOptions::Validate();
  ValidateDepthScale(depth_scale);
}

LoaderDepthCamera::LoaderDepthCamera(std::string name, const Options &options)
    : LoaderDepthCamera(std::move(name), options,
                        (options.Validate(),
                         options.intrinsics_source().Resolve())) {}

LoaderDepthCamera::LoaderDepthCamera(std::string name, const Options &options,
                                     const CameraCalibration &calibration)
    : DepthCamera(std::move(name), calibration.intrinsics, options.depth_scale,
                  options.camera2world_pose, options.save),
      options_(options),
      undistorter_(calibration, Undistorter::Interpolation::kNearest),
      next_load_index_(options.load_index) {
  options_.intrinsics = calibration.intrinsics;
  SetImage(LoadImage(undistorter_, LoadFirstImage(options_, this->name()),
                     calibration.intrinsics),
           options_.ImagePath(next_load_index_));
  ++next_load_index_;
}

std::unique_ptr<LoaderDepthCamera> LoaderDepthCamera::FromMetafile(
    const std::string &name, const fs::path &path) {
  return internal::CameraFromMetafile<LoaderDepthCamera>(name, path);
}

bool LoaderDepthCamera::UpdateImage(bool /*synchronized*/) {
  const fs::path path = options_.ImagePath(next_load_index_);
  if (!NextImageExists(options_, next_load_index_, name())) return false;
  SetImage(LoadImage(undistorter_, ReadImage(path), options_.intrinsics),
           path);
  ++next_load_index_;
  return true;
}

}  // namespace kinetrack
