// SPDX-License-Identifier: MIT
#include <kinetrack/camera/calibration.h>
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgproc.hpp>

namespace kinetrack {
namespace fs = std::filesystem;

const char *DistortionModelName(DistortionModel model) {
  return model == DistortionModel::kFisheye ? "fisheye" : "radial_tangential";
}

bool CameraCalibration::distorted() const {
  for (double c : distortion_coefficients)
    if (c != 0.0) return true;
  return false;
}

void CameraCalibration::Validate(const std::string &key) const {
  intrinsics.Validate();
  const size_t n = distortion_coefficients.size();
  if (distortion_model == DistortionModel::kFisheye) {
    if (n != 0 && n != 4)
      throw Error("the fisheye model has 4 coefficients k1 k2 k3 k4, got " +
                      std::to_string(n),
                  {}, key);
  } else if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    throw Error(
        "expected 4, 5, 8, 12 or 14 coefficients in OpenCV's order (k1 k2 p1 "
        "p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tau_x tau_y]]]]), got " +
            std::to_string(n),
        {}, key);
  }
  for (double c : distortion_coefficients)
    if (!std::isfinite(c))
      throw Error("coefficients must be finite numbers", {}, key);
}

namespace {

// ROS writes matrices as {rows, cols, data}; OpenCV as !!opencv-matrix.
std::vector<float> ReadMatrixValues(MetafileReader &reader,
                                    const std::string &key, int *rows,
                                    int *cols) {
  const cv::FileNode node = reader.node()[key];
  if (node.isMap() && node["dt"].empty()) {
    MetafileReader child = reader.Child(key);
    std::vector<float> data;
    child.Required("data", &data);
    child.Required("rows", rows);
    child.Required("cols", cols);
    if (static_cast<int>(data.size()) != *rows * *cols)
      reader.Fail(key, "data holds " + std::to_string(data.size()) +
                           " values, rows x cols is " +
                           std::to_string(*rows * *cols));
    return data;
  }
  Eigen::MatrixXf matrix;
  if (!reader.Read(key, &matrix))
    reader.Fail(key, "required key is missing (expected a matrix)");
  *rows = static_cast<int>(matrix.rows());
  *cols = static_cast<int>(matrix.cols());
  std::vector<float> data;
  for (int r = 0; r < *rows; ++r)
    for (int c = 0; c < *cols; ++c) data.push_back(matrix(r, c));
  return data;
}

DistortionModel ParseDistortionModel(const MetafileReader &reader) {
  std::string name;
  if (!reader.Read("distortion_model", &name)) return {};
  if (name == "plumb_bob" || name == "rational_polynomial" ||
      name == "radial_tangential" || name == "radtan")
    return DistortionModel::kRadialTangential;
  if (name == "equidistant" || name == "fisheye")
    return DistortionModel::kFisheye;
  reader.Fail("distortion_model",
              "unknown model '" + name +
                  "' (expected plumb_bob, rational_polynomial, "
                  "radial_tangential, equidistant or fisheye)");
}

}  // namespace

CameraCalibration ReadCameraCalibration(const fs::path &path) {
  MetafileReader reader(path);
  CameraCalibration calibration;
  int rows = 0, cols = 0;
  const std::vector<float> k =
      ReadMatrixValues(reader, "camera_matrix", &rows, &cols);
  if (rows != 3 || cols != 3)
    reader.Fail("camera_matrix", "expected a 3x3 matrix, found " +
                                     std::to_string(rows) + "x" +
                                     std::to_string(cols));
  if (k[1] != 0.0f || k[3] != 0.0f || k[6] != 0.0f || k[7] != 0.0f ||
      k[8] != 1.0f)
    reader.Fail("camera_matrix",
                "expected [f_u 0 pp_x; 0 f_v pp_y; 0 0 1] (no skew)");
  calibration.intrinsics.f_u = k[0];
  calibration.intrinsics.pp_x = k[2];
  calibration.intrinsics.f_v = k[4];
  calibration.intrinsics.pp_y = k[5];
  reader.Required("image_width", &calibration.intrinsics.width);
  reader.Required("image_height", &calibration.intrinsics.height);
  calibration.distortion_model = ParseDistortionModel(reader);
  if (reader.Has("distortion_coefficients")) {
    const std::vector<float> d =
        ReadMatrixValues(reader, "distortion_coefficients", &rows, &cols);
    if (rows != 1 && cols != 1)
      reader.Fail("distortion_coefficients",
                  "expected a vector (1 x N or N x 1), found " +
                      std::to_string(rows) + "x" + std::to_string(cols));
    calibration.distortion_coefficients.assign(d.begin(), d.end());
  }
  double rms = -1.0;
  if (reader.Read("avg_reprojection_error", &rms))
    calibration.rms_reprojection_error = rms;
  try {
    calibration.Validate();
  } catch (const Error &error) {
    throw error.WithFile(reader.path());
  }
  // Principal points far outside the image are typos, not calibrations.
  const Intrinsics &i = calibration.intrinsics;
  if (i.pp_x < 0.0f || i.pp_x > i.width || i.pp_y < 0.0f || i.pp_y > i.height)
    reader.Fail("camera_matrix",
                "the principal point (" + std::to_string(i.pp_x) + ", " +
                    std::to_string(i.pp_y) + ") lies outside the " +
                    std::to_string(i.width) + "x" + std::to_string(i.height) +
                    " image");
  return calibration;
}

void WriteCameraCalibration(const CameraCalibration &calibration,
                            const fs::path &path) {
  calibration.Validate();
  cv::FileStorage storage(
      "calibration.yaml",
      cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
          cv::FileStorage::FORMAT_YAML);
  const Intrinsics &i = calibration.intrinsics;
  storage << "image_width" << i.width;
  storage << "image_height" << i.height;
  const cv::Mat camera_matrix =
      (cv::Mat_<double>(3, 3) << i.f_u, 0.0, i.pp_x, 0.0, i.f_v, i.pp_y, 0.0,
       0.0, 1.0);
  storage << "camera_matrix" << camera_matrix;
  storage << "distortion_model"
          << DistortionModelName(calibration.distortion_model);
  cv::Mat coefficients(static_cast<int>(calibration.distortion_coefficients.size()),
                       1, CV_64F);
  for (size_t n = 0; n < calibration.distortion_coefficients.size(); ++n)
    coefficients.at<double>(static_cast<int>(n)) =
        calibration.distortion_coefficients[n];
  if (!coefficients.empty())
    storage << "distortion_coefficients" << coefficients;
  if (calibration.rms_reprojection_error >= 0.0)
    storage << "avg_reprojection_error" << calibration.rms_reprojection_error;
  WriteFileAtomically(path, storage.releaseAndGetString());
}

Undistorter::Undistorter(const CameraCalibration &calibration,
                         Interpolation interpolation)
    : output_intrinsics_(calibration.intrinsics), interpolation_(interpolation) {
  calibration.Validate();
  if (!calibration.distorted()) return;
  const Intrinsics &i = calibration.intrinsics;
  const cv::Matx33d camera_matrix(i.f_u, 0.0, i.pp_x, 0.0, i.f_v, i.pp_y, 0.0,
                                  0.0, 1.0);
  const cv::Mat coefficients(calibration.distortion_coefficients, true);
  const cv::Size size(i.width, i.height);
  if (calibration.distortion_model == DistortionModel::kFisheye)
    cv::fisheye::initUndistortRectifyMap(camera_matrix, coefficients,
                                         cv::Matx33d::eye(), camera_matrix,
                                         size, CV_32FC1, map_x_, map_y_);
  else
    cv::initUndistortRectifyMap(camera_matrix, coefficients, cv::Mat(),
                                camera_matrix, size, CV_32FC1, map_x_, map_y_);
}

void Undistorter::Apply(const cv::Mat &distorted, cv::Mat *undistorted) const {
  if (map_x_.empty()) {
    *undistorted = distorted;
    return;
  }
  KINETRACK_CHECK(distorted.cols == output_intrinsics_.width &&
                      distorted.rows == output_intrinsics_.height,
                  "image size differs from the calibration");
  cv::remap(distorted, *undistorted, map_x_, map_y_,
            interpolation_ == Interpolation::kNearest ? cv::INTER_NEAREST
                                                      : cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

void CameraIntrinsicsSource::Validate() const {
  const bool has_file = !calibration_path.empty();
  if (has_file && has_intrinsics())
    throw Error(
        "give either intrinsics (with distortion_coefficients) or "
        "calibration_path, not both",
        {}, "calibration_path");
  if (!has_file && !has_intrinsics())
    throw Error(
        "required key is missing: give intrinsics {f_u, f_v, pp_x, pp_y, "
        "width, height} or calibration_path (an OpenCV or ROS calibration "
        "file)",
        {}, "intrinsics");
  if (has_file) {
    if (!distortion_coefficients.empty())
      throw Error(
          "distortion_coefficients come from calibration_path; remove the key",
          {}, "distortion_coefficients");
    std::error_code error;
    if (!fs::is_regular_file(calibration_path, error))
      throw Error("calibration file not found: '" +
                      calibration_path.string() + "'",
                  {}, "calibration_path");
    return;
  }
  intrinsics.Validate();
  CameraCalibration calibration;
  calibration.intrinsics = intrinsics;
  calibration.distortion_coefficients.assign(distortion_coefficients.begin(),
                                             distortion_coefficients.end());
  calibration.Validate();
}

CameraCalibration CameraIntrinsicsSource::Resolve() const {
  Validate();
  if (!calibration_path.empty()) return ReadCameraCalibration(calibration_path);
  CameraCalibration calibration;
  calibration.intrinsics = intrinsics;
  calibration.distortion_coefficients.assign(distortion_coefficients.begin(),
                                             distortion_coefficients.end());
  return calibration;
}

}  // namespace kinetrack
