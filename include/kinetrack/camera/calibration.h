// SPDX-License-Identifier: MIT
// Camera calibrations (intrinsics and lens distortion) from the files users
// have: OpenCV's calibration files and ROS camera_info YAML, and the
// undistortion of images into the ideal pinhole camera the modalities assume.
#ifndef KINETRACK_CAMERA_CALIBRATION_H_
#define KINETRACK_CAMERA_CALIBRATION_H_

#include <kinetrack/core/intrinsics.h>

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

enum class DistortionModel {
  /// OpenCV's (and ROS's plumb_bob / rational_polynomial): k1 k2 p1 p2
  /// [k3 [k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]]], 4, 5, 8, 12 or 14 values.
  kRadialTangential,
  /// OpenCV's fisheye model (ROS's equidistant): k1 k2 k3 k4.
  kFisheye,
};

/// "radial_tangential" or "fisheye".
const char *DistortionModelName(DistortionModel model);

/// A camera as calibrated: the pinhole intrinsics of the distorted images
/// and the distortion coefficients (empty or all zero: no distortion).
struct CameraCalibration {
  Intrinsics intrinsics;
  DistortionModel distortion_model = DistortionModel::kRadialTangential;
  std::vector<double> distortion_coefficients;
  /// RMS reprojection error of the calibration in pixels (< 0: unknown).
  double rms_reprojection_error = -1.0;

  bool distorted() const;
  /// Throws Error (key `key`) for degenerate intrinsics or a coefficient
  /// count the model does not have.
  void Validate(const std::string &key = "distortion_coefficients") const;
};

/// Reads an OpenCV calibration file (camera_matrix and
/// distortion_coefficients as !!opencv-matrix, image_width, image_height, as
/// OpenCV's calibration sample and `kinetrack calibrate` write them) or a
/// ROS camera_info YAML (camera_matrix/distortion_coefficients with rows,
/// cols, data; distortion_model plumb_bob, rational_polynomial or
/// equidistant). The format is told by the keys. Throws Error naming the file
/// and key for anything missing or malformed.
CameraCalibration ReadCameraCalibration(const std::filesystem::path &path);

/// Writes `calibration` as an OpenCV calibration file (readable by
/// ReadCameraCalibration and by OpenCV's cv::FileStorage), crash-safely.
void WriteCameraCalibration(const CameraCalibration &calibration,
                            const std::filesystem::path &path);

/// Maps distorted images to the ideal pinhole camera `output_intrinsics()`
/// (the calibration's camera matrix and image size, so that pixel scale and
/// field of view stay those the user calibrated). The maps are computed once;
/// Apply costs one remap per image.
class Undistorter {
 public:
  enum class Interpolation { kLinear, kNearest };  ///< nearest for depth
  Undistorter(const CameraCalibration &calibration,
              Interpolation interpolation);
  const Intrinsics &output_intrinsics() const { return output_intrinsics_; }
  /// `distorted` must have the calibration's size; `undistorted` may alias
  /// nothing of it.
  void Apply(const cv::Mat &distorted, cv::Mat *undistorted) const;

 private:
  Intrinsics output_intrinsics_;
  Interpolation interpolation_;
  cv::Mat map_x_;
  cv::Mat map_y_;
};

/// Where a camera's intrinsics come from, as metafile keys: the metafile's
/// own `intrinsics` (with optional `distortion_coefficients`, OpenCV's
/// order), or `calibration_path`, an OpenCV or ROS calibration file.
struct CameraIntrinsicsSource {
  /// f_u, f_v, pp_x, pp_y in pixels; width, height.
  Intrinsics intrinsics;
  /// Lens distortion in OpenCV's order (k1 k2 p1 p2 [k3 ...]); images are
  /// undistorted to the pinhole intrinsics.
  std::vector<float> distortion_coefficients;
  /// Instead of intrinsics: an OpenCV calibration file or a ROS camera_info
  /// YAML, relative to the metafile.
  std::filesystem::path calibration_path;

  /// Exactly one of intrinsics (complete) and calibration_path.
  void Validate() const;
  /// The calibration these keys describe (reads calibration_path).
  CameraCalibration Resolve() const;
  bool has_intrinsics() const { return intrinsics.width > 0; }

  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("intrinsics", &intrinsics);
    v.Optional("distortion_coefficients", &distortion_coefficients);
    v.Optional("calibration_path", &calibration_path);
  }
};

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_CALIBRATION_H_
