// SPDX-License-Identifier: MIT
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/metafile.h>

#include <cmath>

#include "camera_internal.h"

namespace kinetrack {

void ExternalCameraOptions::Validate() const {
  intrinsics_source().Validate();
  if (!IsRigid(camera2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "camera2world_pose");
  save.Validate();
}

namespace {
std::unique_ptr<Undistorter> MakeUndistorter(
    const CameraCalibration &calibration,
    Undistorter::Interpolation interpolation) {
  if (!calibration.distorted()) return nullptr;
  return std::make_unique<Undistorter>(calibration, interpolation);
}

// Undistorts an image of the calibration's size; other sizes are left for
// SetImage to report with the camera's name.
cv::Mat Undistort(const Undistorter *undistorter, const cv::Mat &image) {
  if (!undistorter || image.cols != undistorter->output_intrinsics().width ||
      image.rows != undistorter->output_intrinsics().height)
    return image;
  cv::Mat undistorted;
  undistorter->Apply(image, &undistorted);
  return undistorted;
}
}  // namespace

ExternalColorCamera::ExternalColorCamera(std::string name,
                                         const Intrinsics &intrinsics,
                                         const Transform3fA &camera2world_pose,
                                         const ImageSaveOptions &save_options)
    : ColorCamera(std::move(name), intrinsics, camera2world_pose,
                  save_options) {}

ExternalColorCamera::ExternalColorCamera(std::string name,
                                         const Options &options)
    : ExternalColorCamera(
          std::move(name), options,
          (options.Validate(), options.intrinsics_source().Resolve())) {}

ExternalColorCamera::ExternalColorCamera(std::string name,
                                         const Options &options,
                                         const CameraCalibration &calibration)
    : ColorCamera(std::move(name), calibration.intrinsics,
                  options.camera2world_pose, options.save),
      undistorter_(
          MakeUndistorter(calibration, Undistorter::Interpolation::kLinear)) {}

std::unique_ptr<ExternalColorCamera> ExternalColorCamera::FromMetafile(
    const std::string &name, const std::filesystem::path &path) {
  return internal::CameraFromMetafile<ExternalColorCamera>(name, path);
}

void ExternalColorCamera::PushImage(const cv::Mat &image) {
  SetImage(Undistort(undistorter_.get(), image), "pushed image");
}

void ExternalDepthCamera::Options::Validate() const {
  ExternalCameraOptions::Validate();
  ValidateDepthScale(depth_scale);
}

ExternalDepthCamera::ExternalDepthCamera(std::string name,
                                         const Intrinsics &intrinsics,
                                         float depth_scale,
                                         const Transform3fA &camera2world_pose,
                                         const ImageSaveOptions &save_options)
    : DepthCamera(std::move(name), intrinsics, depth_scale, camera2world_pose,
                  save_options) {}

ExternalDepthCamera::ExternalDepthCamera(std::string name,
                                         const Options &options)
    : ExternalDepthCamera(
          std::move(name), options,
          (options.Validate(), options.intrinsics_source().Resolve())) {}

ExternalDepthCamera::ExternalDepthCamera(std::string name,
                                         const Options &options,
                                         const CameraCalibration &calibration)
    : DepthCamera(std::move(name), calibration.intrinsics, options.depth_scale,
                  options.camera2world_pose, options.save),
      undistorter_(
          MakeUndistorter(calibration, Undistorter::Interpolation::kNearest)) {}

std::unique_ptr<ExternalDepthCamera> ExternalDepthCamera::FromMetafile(
    const std::string &name, const std::filesystem::path &path) {
  return internal::CameraFromMetafile<ExternalDepthCamera>(name, path);
}

void ExternalDepthCamera::PushImage(const cv::Mat &image) {
  SetImage(Undistort(undistorter_.get(), image), "pushed image");
}

}  // namespace kinetrack
