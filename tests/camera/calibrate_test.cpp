// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/calibrate.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/image_io.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "../support/test_support.h"

namespace kinetrack {
namespace {

constexpr int kPixelsPerSquare = 60;

// A view of the board's image as a camera with `k` sees it with the board's
// centre `distance` metres away, turned by (rx, ry, rz). Rendered at twice
// the resolution and averaged down, as a sensor integrates light.
cv::Mat ViewOfBoard(const CalibrationBoard &board, const cv::Mat &board_image,
                    const Intrinsics &k, float rx, float ry, float rz,
                    float dx, float dy, float distance) {
  const float s = board.square_size / kPixelsPerSquare;  // metres per pixel
  const float half_w = 0.5f * board.squares_x * board.square_size;
  const float half_h = 0.5f * board.squares_y * board.square_size;
  // Board image pixel -> plane point (metres, centred).
  cv::Matx33d plane(s, 0, (0.5 - kPixelsPerSquare) * s - half_w, 0, s,
                    (0.5 - kPixelsPerSquare) * s - half_h, 0, 0, 1);
  const Eigen::Matrix3f r =
      (Eigen::AngleAxisf(rz, Eigen::Vector3f::UnitZ()) *
       Eigen::AngleAxisf(ry, Eigen::Vector3f::UnitY()) *
       Eigen::AngleAxisf(rx, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  cv::Matx33d pose(r(0, 0), r(0, 1), dx, r(1, 0), r(1, 1), dy, r(2, 0),
                   r(2, 1), distance);
  const cv::Matx33d high(2.0 * k.f_u, 0, 2.0 * k.pp_x + 0.5, 0, 2.0 * k.f_v,
                         2.0 * k.pp_y + 0.5, 0, 0, 1);
  cv::Mat view_high;
  cv::warpPerspective(board_image, view_high, high * pose * plane,
                      cv::Size(2 * k.width, 2 * k.height), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(140));
  cv::Mat view;
  cv::resize(view_high, view, cv::Size(k.width, k.height), 0, 0,
             cv::INTER_AREA);
  return view;
}

Intrinsics TrueIntrinsics() {
  Intrinsics k;
  k.f_u = 600.0f;
  k.f_v = 598.0f;
  k.pp_x = 322.5f;
  k.pp_y = 237.25f;
  k.width = 640;
  k.height = 480;
  return k;
}

// Also writes the views into `views_dir` when given (for the CLI test).
void CalibrateFromRenderedViews(const CalibrationBoard &board,
                                const std::filesystem::path *views_dir =
                                    nullptr) {
  const cv::Mat board_image = board.Draw(kPixelsPerSquare);
  const Intrinsics truth = TrueIntrinsics();
  std::vector<CalibrationView> views;
  const float tilts[][3] = {{0.0f, 0.0f, 0.0f},     {0.5f, 0.0f, 0.1f},
                            {-0.5f, 0.1f, -0.1f},   {0.0f, 0.55f, 0.2f},
                            {0.1f, -0.55f, -0.2f},  {0.4f, 0.4f, 0.5f},
                            {-0.4f, 0.4f, -0.4f},   {0.4f, -0.4f, 1.2f},
                            {-0.35f, -0.45f, 0.3f}, {0.2f, 0.3f, -1.0f},
                            {0.6f, -0.1f, 0.0f},    {-0.1f, 0.6f, 0.7f}};
  int n = 0;
  for (const auto &t : tilts) {
    const float dx = 0.04f * std::sin(1.7f * n), dy = 0.03f * std::cos(1.3f * n);
    const float distance = 0.45f + 0.03f * (n % 5);
    CalibrationView view;
    view.name = "view" + std::to_string(n++);
    const cv::Mat image =
        ViewOfBoard(board, board_image, truth, t[0], t[1], t[2], dx, dy, distance);
    ASSERT_TRUE(DetectBoard(board, image, &view)) << view.name;
    views.push_back(view);
    if (views_dir) WriteImage(*views_dir / (view.name + ".png"), image);
  }
  // One view from another camera (a 15% longer lens): an outlier.
  Intrinsics other = truth;
  other.f_u *= 1.15f;
  other.f_v *= 1.15f;
  CalibrationView odd;
  odd.name = "odd_view";
  ASSERT_TRUE(DetectBoard(
      board, ViewOfBoard(board, board_image, other, 0.45f, 0.3f, 0.2f, 0.0f, 0.0f, 0.6f),
      &odd));
  views.push_back(odd);
  CalibrationResult with_outlier = Calibrate(views, cv::Size(640, 480));
  ASSERT_EQ(with_outlier.outliers.size(), 1u);
  EXPECT_EQ(with_outlier.outliers[0], "odd_view");

  views.pop_back();
  const CalibrationResult result = Calibrate(views, cv::Size(640, 480));
  const Intrinsics &k = result.calibration.intrinsics;
  testing::Figure(
      "%s: f %.2f %.2f (true %.1f %.1f), pp %.2f %.2f (true %.2f "
      "%.2f), RMS %.3f px; with the odd view RMS %.3f px\n",
      board.kind == CalibrationBoard::Kind::kCharuco ? "charuco" : "chessboard",
      k.f_u, k.f_v, truth.f_u, truth.f_v, k.pp_x, k.pp_y, truth.pp_x,
      truth.pp_y, result.calibration.rms_reprojection_error,
      with_outlier.calibration.rms_reprojection_error);
  EXPECT_NEAR(k.f_u, truth.f_u, 0.005f * truth.f_u);
  EXPECT_NEAR(k.f_v, truth.f_v, 0.005f * truth.f_v);
  EXPECT_NEAR(k.pp_x, truth.pp_x, 1.0f);
  EXPECT_NEAR(k.pp_y, truth.pp_y, 1.0f);
  EXPECT_LT(result.calibration.rms_reprojection_error, 0.3);
  EXPECT_TRUE(result.outliers.empty());
  EXPECT_EQ(k.width, 640);
}

TEST(Calibrate, ChessboardViewsRecoverTheIntrinsics) {
  CalibrationBoard board;
  board.squares_x = 10;
  board.squares_y = 7;
  board.square_size = 0.03f;
  // The views are kept for `kinetrack calibrate` (test cli.calibrate).
  const std::filesystem::path views_dir =
      std::filesystem::current_path() / "test_tmp" / "calibration_views";
  std::filesystem::remove_all(views_dir);
  std::filesystem::create_directories(views_dir);
  CalibrateFromRenderedViews(board, &views_dir);
}

TEST(Calibrate, CharucoViewsRecoverTheIntrinsics) {
  if (!CharucoAvailable()) GTEST_SKIP() << "no OpenCV aruco module";
  CalibrationBoard board;
  board.kind = CalibrationBoard::Kind::kCharuco;
  board.squares_x = 10;
  board.squares_y = 7;
  board.square_size = 0.03f;
  board.marker_size = 0.022f;
  CalibrateFromRenderedViews(board);
}

TEST(Calibrate, TooFewViewsAndBadBoardsAreErrors) {
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [] { Calibrate({CalibrationView{}}, cv::Size(640, 480)); },
      {"found in 1 views", "at least 4"}));
  CalibrationBoard board;
  board.squares_x = 2;
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { board.Validate(); },
                                             {"squares", "at least 3 x 3"}));
  board.squares_x = 8;
  board.kind = CalibrationBoard::Kind::kCharuco;
  board.dictionary = "DICT_9X9_1";
  if (CharucoAvailable()) {
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { board.Validate(); }, {"dictionary", "DICT_5X5_100"}));
  }
  // No board in the image.
  CalibrationView view;
  EXPECT_FALSE(DetectBoard(CalibrationBoard{},
                           cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), &view));
}

}  // namespace
}  // namespace kinetrack
