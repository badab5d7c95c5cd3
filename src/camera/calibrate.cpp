// SPDX-License-Identifier: MIT
#include <kinetrack/camera/calibrate.h>
#include <kinetrack/core/error.h>

#include <algorithm>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#if KINETRACK_HAVE_ARUCO
#include <opencv2/aruco/charuco.hpp>
#endif

namespace kinetrack {

bool CharucoAvailable() { return KINETRACK_HAVE_ARUCO; }

CalibrationBoard::Kind ParseBoardKind(const std::string &name) {
  if (name == "chessboard") return CalibrationBoard::Kind::kChessboard;
  if (name == "charuco") return CalibrationBoard::Kind::kCharuco;
  throw Error("unknown board '" + name + "' (expected chessboard or charuco)",
              {}, "board");
}

namespace {
#if KINETRACK_HAVE_ARUCO
const std::map<std::string, int> &Dictionaries() {
  static const std::map<std::string, int> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
  };
  return names;
}

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationBoard &b) {
  return cv::aruco::CharucoBoard::create(
      b.squares_x, b.squares_y, b.square_size, b.marker_size,
      cv::aruco::getPredefinedDictionary(Dictionaries().at(b.dictionary)));
}
#endif
}  // namespace

std::vector<std::string> ArucoDictionaryNames() {
  std::vector<std::string> names;
#if KINETRACK_HAVE_ARUCO
  for (const auto &[name, id] : Dictionaries()) names.push_back(name);
#endif
  return names;
}

bool DetectArucoMarker(const cv::Mat &image, const std::string &dictionary,
                       int marker_id, std::vector<cv::Point2f> *corners) {
#if KINETRACK_HAVE_ARUCO
  const auto it = Dictionaries().find(dictionary);
  if (it == Dictionaries().end())
    throw Error("unknown dictionary '" + dictionary + "'", {}, "dictionary");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  const auto parameters = cv::aruco::DetectorParameters::create();
  parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> found;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, cv::aruco::getPredefinedDictionary(it->second),
                           found, ids, parameters);
  for (size_t n = 0; n < ids.size(); ++n)
    if (ids[n] == marker_id) {
      *corners = found[n];
      return true;
    }
  return false;
#else
  (void)image;
  (void)dictionary;
  (void)marker_id;
  (void)corners;
  throw Error("ArUco markers need OpenCV's aruco module, which this build lacks");
#endif
}

cv::Mat DrawArucoMarker(const std::string &dictionary, int marker_id,
                        int pixels, int margin) {
#if KINETRACK_HAVE_ARUCO
  const auto it = Dictionaries().find(dictionary);
  if (it == Dictionaries().end())
    throw Error("unknown dictionary '" + dictionary + "'", {}, "dictionary");
  cv::Mat marker;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(it->second),
                        marker_id, pixels, marker, 1);
  cv::Mat image(pixels + 2 * margin, pixels + 2 * margin, CV_8UC1,
                cv::Scalar(255));
  marker.copyTo(image(cv::Rect(margin, margin, pixels, pixels)));
  return image;
#else
  (void)dictionary;
  (void)marker_id;
  (void)pixels;
  (void)margin;
  throw Error("ArUco markers need OpenCV's aruco module, which this build lacks");
#endif
}

void CalibrationBoard::Validate() const {
  if (squares_x < 3 || squares_y < 3)
    throw Error("a board needs at least 3 x 3 squares, got " +
                    std::to_string(squares_x) + " x " +
                    std::to_string(squares_y),
                {}, "squares");
  if (!(square_size > 0.0f))
    throw Error("must be > 0 metres", {}, "square_size");
  if (kind != Kind::kCharuco) return;
#if KINETRACK_HAVE_ARUCO
  if (!(marker_size > 0.0f && marker_size < square_size))
    throw Error("must be > 0 and smaller than square_size", {}, "marker_size");
  if (!Dictionaries().count(dictionary)) {
    std::string names;
    for (const auto &[name, id] : Dictionaries())
      names += (names.empty() ? "" : ", ") + name;
    throw Error("unknown dictionary '" + dictionary + "' (expected one of " +
                    names + ")",
                {}, "dictionary");
  }
#else
  throw Error(
      "ChArUco boards need OpenCV's aruco module (libopencv-contrib-dev), "
      "which this build lacks; use a chessboard",
      {}, "board");
#endif
}

cv::Mat CalibrationBoard::Draw(int pixels_per_square) const {
  Validate();
  const cv::Size size((squares_x + 2) * pixels_per_square,
                      (squares_y + 2) * pixels_per_square);
  cv::Mat image(size, CV_8UC1, cv::Scalar(255));
  if (kind == Kind::kChessboard) {
    for (int y = 0; y < squares_y; ++y)
      for (int x = 0; x < squares_x; ++x)
        if ((x + y) % 2 == 0)
          image(cv::Rect((x + 1) * pixels_per_square,
                         (y + 1) * pixels_per_square, pixels_per_square,
                         pixels_per_square))
              .setTo(0);
    return image;
  }
#if KINETRACK_HAVE_ARUCO
  MakeCharucoBoard(*this)->draw(size, image, pixels_per_square, 1);
#endif
  return image;
}

bool DetectBoard(const CalibrationBoard &board, const cv::Mat &image,
                 CalibrationView *view) {
  board.Validate();
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  view->image_points.clear();
  view->board_points.clear();
  if (board.kind == CalibrationBoard::Kind::kChessboard) {
    const cv::Size corners(board.squares_x - 1, board.squares_y - 1);
    std::vector<cv::Point2f> points;
    if (!cv::findChessboardCorners(grey, corners, points,
                                   cv::CALIB_CB_ADAPTIVE_THRESH |
                                       cv::CALIB_CB_NORMALIZE_IMAGE))
      return false;
    cv::cornerSubPix(
        grey, points, cv::Size(5, 5), cv::Size(-1, -1),
        cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50,
                         0.001));
    view->image_points = points;
    // Corner (i, j) in the board frame, x right and y down the board.
    for (int j = 0; j < corners.height; ++j)
      for (int i = 0; i < corners.width; ++i)
        view->board_points.emplace_back((i + 1) * board.square_size,
                                        (j + 1) * board.square_size, 0.0f);
    return true;
  }
#if KINETRACK_HAVE_ARUCO
  const auto charuco = MakeCharucoBoard(board);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, charuco->dictionary, marker_corners,
                           marker_ids);
  if (marker_ids.empty()) return false;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey,
                                       charuco, corners, ids);
  if (ids.size() < 6) return false;
  for (size_t n = 0; n < ids.size(); ++n) {
    view->image_points.push_back(corners[n]);
    view->board_points.push_back(charuco->chessboardCorners[ids[n]]);
  }
  return true;
#else
  return false;
#endif
}

CalibrationResult Calibrate(std::vector<CalibrationView> views,
                            const cv::Size &image_size) {
  if (views.size() < 4)
    throw Error("the board was found in " + std::to_string(views.size()) +
                    " views; calibration needs at least 4 (10-20 from "
                    "different angles and distances are better)",
                {}, "views");
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::vector<cv::Point3f>> board_points;
  for (const CalibrationView &view : views) {
    image_points.push_back(view.image_points);
    board_points.push_back(view.board_points);
  }
  cv::Mat camera_matrix, coefficients;
  std::vector<cv::Mat> rotations, translations;
  const double rms = cv::calibrateCamera(
      board_points, image_points, image_size, camera_matrix, coefficients,
      rotations, translations, 0,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100,
                       1e-9));
  CalibrationResult result;
  CameraCalibration &c = result.calibration;
  c.intrinsics.f_u = static_cast<float>(camera_matrix.at<double>(0, 0));
  c.intrinsics.f_v = static_cast<float>(camera_matrix.at<double>(1, 1));
  c.intrinsics.pp_x = static_cast<float>(camera_matrix.at<double>(0, 2));
  c.intrinsics.pp_y = static_cast<float>(camera_matrix.at<double>(1, 2));
  c.intrinsics.width = image_size.width;
  c.intrinsics.height = image_size.height;
  coefficients = coefficients.reshape(1, 1);
  for (int n = 0; n < coefficients.cols; ++n)
    c.distortion_coefficients.push_back(coefficients.at<double>(0, n));
  c.rms_reprojection_error = rms;
  std::vector<double> errors;
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(board_points[v], rotations[v], translations[v],
                      camera_matrix, coefficients, projected);
    double sum = 0.0;
    for (size_t n = 0; n < projected.size(); ++n) {
      const cv::Point2f d = projected[n] - image_points[v][n];
      sum += d.dot(d);
    }
    views[v].rms_error = std::sqrt(sum / std::max<size_t>(1, projected.size()));
    errors.push_back(views[v].rms_error);
  }
  std::vector<double> sorted = errors;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2,
                   sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double limit = std::max(2.0 * median, median + 0.5);
  for (const CalibrationView &view : views)
    if (view.rms_error > limit) result.outliers.push_back(view.name);
  result.views = std::move(views);
  return result;
}

}  // namespace kinetrack
