// SPDX-License-Identifier: MIT
// Intrinsic calibration from views of a chessboard or ChArUco board
// (`kinetrack calibrate`).
#ifndef KINETRACK_CAMERA_CALIBRATE_H_
#define KINETRACK_CAMERA_CALIBRATE_H_

#include <kinetrack/camera/calibration.h>

#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

struct CalibrationBoard {
  enum class Kind { kChessboard, kCharuco };
  Kind kind = Kind::kChessboard;
  /// Squares along x and y (a chessboard of 10 x 7 squares has 9 x 6 inner
  /// corners, the numbers OpenCV's findChessboardCorners takes).
  int squares_x = 10;
  int squares_y = 7;
  float square_size = 0.025f;  ///< metres (only scales the board poses)
  float marker_size = 0.018f;  ///< ChArUco: metres
  /// ChArUco: an OpenCV predefined dictionary name, e.g. DICT_5X5_100.
  std::string dictionary = "DICT_5X5_100";

  void Validate() const;
  /// An image of the board, `pixels_per_square` pixels per square, with a
  /// white margin of one square (for printing or rendering test views).
  cv::Mat Draw(int pixels_per_square) const;
};

/// "chessboard" or "charuco".
CalibrationBoard::Kind ParseBoardKind(const std::string &name);
/// True if this build has OpenCV's aruco module (ChArUco boards, markers).
bool CharucoAvailable();
/// OpenCV's predefined ArUco dictionaries by name (DICT_4X4_50, ...); empty
/// without the aruco module.
std::vector<std::string> ArucoDictionaryNames();

/// Finds ArUco marker `marker_id` of `dictionary` in an image and returns
/// its four corners (top-left, top-right, bottom-right, bottom-left of the
/// marker as printed), refined to subpixels. False if it is not seen.
bool DetectArucoMarker(const cv::Mat &image, const std::string &dictionary,
                       int marker_id, std::vector<cv::Point2f> *corners);
/// An image of the marker, `pixels` wide including its black border, with a
/// white margin of `margin` pixels (for printing and rendering).
cv::Mat DrawArucoMarker(const std::string &dictionary, int marker_id,
                        int pixels, int margin);

struct CalibrationView {
  std::string name;  ///< file name or frame number, for messages
  std::vector<cv::Point2f> image_points;
  std::vector<cv::Point3f> board_points;
  double rms_error = -1.0;  ///< after calibration, pixels
};

struct CalibrationResult {
  CameraCalibration calibration;
  std::vector<CalibrationView> views;  ///< views whose board was found
  std::vector<std::string> views_without_board;
  /// Views whose error exceeds max(2 x the median, median + 0.5 px).
  std::vector<std::string> outliers;
};

/// Finds the board in a view (colour or grey). False if it is not seen
/// (fully for chessboards; at least 6 corners for ChArUco).
bool DetectBoard(const CalibrationBoard &board, const cv::Mat &image,
                 CalibrationView *view);

/// Calibrates from views (detected with DetectBoard) of `image_size`:
/// focal lengths, principal point and k1 k2 p1 p2 k3. Throws Error when
/// fewer than 4 views are given.
CalibrationResult Calibrate(std::vector<CalibrationView> views,
                            const cv::Size &image_size);

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_CALIBRATE_H_
