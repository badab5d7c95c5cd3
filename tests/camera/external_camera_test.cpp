// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/logging.h>

#include <opencv2/core.hpp>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

constexpr const char *kIntrinsics =
    "intrinsics: {f_u: 300.0, f_v: 300.0, pp_x: 80.0, pp_y: 60.0, "
    "width: 160, height: 120}\n";

TEST(ExternalColorCamera, FromMetafileKeepsPushedImagesWithoutACopy) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "camera.yaml", std::string("%YAML:1.2\n") + kIntrinsics);
  auto camera = ExternalColorCamera::FromMetafile("camera", dir / "camera.yaml");
  EXPECT_EQ(camera->intrinsics().width, 160);
  EXPECT_FALSE(camera->UpdateImage(true));  // nothing pushed yet
  cv::Mat image(120, 160, CV_8UC3, cv::Scalar(1, 2, 3));
  camera->PushImage(image);
  EXPECT_TRUE(camera->UpdateImage(true));
  EXPECT_EQ(camera->image().data, image.data);
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { camera->PushImage(cv::Mat(100, 160, CV_8UC3)); },
      {"camera 'camera' expects 160x120 images", "got 160x100"}));
  WriteTextFile(dir / "bad.yaml", "%YAML:1.2\nsave_images: 1\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { ExternalColorCamera::FromMetafile("camera", dir / "bad.yaml"); },
      {"bad.yaml", "intrinsics"}));
}

TEST(ExternalColorCamera, UndistortsPushedImagesLikeTheUndistorter) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "camera.yaml",
                std::string("%YAML:1.2\n") + kIntrinsics +
                    "distortion_coefficients: [ -0.2, 0.05, 0.001, 0.0 ]\n");
  auto camera = ExternalColorCamera::FromMetafile("camera", dir / "camera.yaml");
  cv::Mat image(120, 160, CV_8UC3);
  cv::randu(image, 0, 255);
  camera->PushImage(image);
  CameraCalibration calibration;
  calibration.intrinsics = camera->intrinsics();
  calibration.distortion_coefficients = {-0.2, 0.05, 0.001, 0.0};
  cv::Mat expected;
  Undistorter(calibration, Undistorter::Interpolation::kLinear)
      .Apply(image, &expected);
  EXPECT_EQ(cv::norm(camera->image(), expected, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(camera->image(), image, cv::NORM_L1), 0.0);
}

TEST(ExternalDepthCamera, WarnsAboutEmptyOrImplausiblyScaledDepth) {
  auto warnings_for = [](float depth_scale, uint16_t value) {
    std::vector<std::string> warnings;
    SetLogSink([&](LogLevel level, const std::string &message) {
      if (level == LogLevel::kWarning) warnings.push_back(message);
    });
    Intrinsics intrinsics{300.0f, 300.0f, 80.0f, 60.0f, 160, 120};
    ExternalDepthCamera camera("depth", intrinsics, depth_scale);
    camera.PushImage(cv::Mat(120, 160, CV_16UC1, cv::Scalar(value)));
    camera.PushImage(cv::Mat(120, 160, CV_16UC1, cv::Scalar(value)));
    ResetLogSink();
    return warnings;
  };
  EXPECT_TRUE(warnings_for(0.001f, 800).empty());  // 0.8 m
  const auto empty = warnings_for(0.001f, 0);
  ASSERT_EQ(empty.size(), 1u);  // once, not per image
  EXPECT_NE(empty[0].find("no valid (non-zero) pixel"), std::string::npos);
  const auto metres = warnings_for(1.0f, 800);  // 800 m: scale 1000x off
  ASSERT_EQ(metres.size(), 1u);
  EXPECT_NE(metres[0].find("is depth_scale right"), std::string::npos)
      << metres[0];
}

}  // namespace
}  // namespace kinetrack
