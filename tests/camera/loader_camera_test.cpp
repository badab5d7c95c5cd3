// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/io/image_io.h>

#include <opencv2/core.hpp>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

constexpr int kWidth = 32, kHeight = 24;

std::string IntrinsicsYaml() {
  return "intrinsics:\n  f_u: 40.0\n  f_v: 40.5\n  pp_x: 15.5\n  pp_y: 11.5\n  "
         "width: " +
         std::to_string(kWidth) + "\n  height: " + std::to_string(kHeight) +
         "\n";
}

// Writes frames <dir>/frames/a_regular0000.png ... with pixel (0,0) = index.
void WriteColorFrames(const fs::path &dir, int n) {
  for (int i = 0; i < n; ++i) {
    cv::Mat image(kHeight, kWidth, CV_8UC3, cv::Scalar(10, 20, 30));
    image.at<cv::Vec3b>(0, 0) = cv::Vec3b(i, i, i);
    char name[64];
    std::snprintf(name, sizeof(name), "a_regular%04d.png", i);
    WriteImage(dir / "frames" / name, image);
  }
}

TEST(LoaderColorCamera, ReadsM3TMetafileAndReportsEndOfSequence) {
  const fs::path dir = testing::CreateTestDir();
  WriteColorFrames(dir, 3);
  WriteTextFile(
      dir / "color_camera.yaml",
      "%YAML:1.2\nload_directory: \"frames/\"\n" + IntrinsicsYaml() +
          "camera2world_pose: " + testing::PoseYaml(Transform3fA::Identity()) +
          "image_name_pre: \"a_regular\"\nload_index: 1\nn_leading_zeros: 4\n"
          "image_name_post: \"\"\nload_image_type: \"png\"\n");
  auto camera = LoaderColorCamera::FromMetafile("color_camera",
                                                dir / "color_camera.yaml");
  EXPECT_EQ(camera->name(), "color_camera");
  EXPECT_FLOAT_EQ(camera->intrinsics().f_v, 40.5f);
  EXPECT_EQ(camera->image().type(), CV_8UC3);
  EXPECT_EQ(camera->image().at<cv::Vec3b>(0, 0)[0], 1);  // load_index 1 first
  EXPECT_TRUE(camera->UpdateImage(true));
  EXPECT_EQ(camera->image().at<cv::Vec3b>(0, 0)[0], 2);
  EXPECT_FALSE(camera->UpdateImage(true));  // no frame 3: end of sequence
  EXPECT_EQ(camera->image().at<cv::Vec3b>(0, 0)[0], 2);  // previous image kept
  EXPECT_EQ(camera->n_images(), 2);
}

// A gap in a recording is an error naming the missing image, not a silent
// end of the sequence.
TEST(LoaderColorCamera, AGapInTheRecordingIsAnError) {
  const fs::path dir = testing::CreateTestDir();
  WriteColorFrames(dir, 4);
  fs::remove(dir / "frames" / "a_regular0002.png");
  LoaderColorCamera::Options options;
  options.load_directory = dir / "frames";
  options.intrinsics = {40.0f, 40.5f, 15.5f, 11.5f, kWidth, kHeight};
  options.image_name_pre = "a_regular";
  options.n_leading_zeros = 4;
  LoaderColorCamera camera("color_camera", options);
  EXPECT_TRUE(camera.UpdateImage(true));  // image 1
  EXPECT_TRUE(ThrowsErrorContaining([&] { camera.UpdateImage(true); },
                                    {"a_regular0002.png", "image 2 is missing",
                                     "image 3 exists"}));
}

TEST(LoaderColorCamera, APrincipalPointOutsideTheImageIsAnError) {
  const fs::path dir = testing::CreateTestDir();
  WriteColorFrames(dir, 1);
  WriteTextFile(dir / "color_camera.yaml",
                "%YAML:1.2\nload_directory: frames\nimage_name_pre: "
                "a_regular\nn_leading_zeros: 4\nintrinsics: {f_u: 40, f_v: "
                "40, pp_x: 155, pp_y: 11.5, width: 32, height: 24}\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] {
        LoaderColorCamera::FromMetafile("color_camera",
                                        dir / "color_camera.yaml");
      },
      {"color_camera.yaml", "intrinsics", "principal point (155",
       "outside its 32x24 image"}));
}

TEST(LoaderColorCamera, ConvertsBgraAndRejectsWrongSizeOrChannels) {
  const fs::path dir = testing::CreateTestDir();
  LoaderColorCamera::Options options;
  options.load_directory = dir;
  options.intrinsics = {40.0f, 40.0f, 15.5f, 11.5f, kWidth, kHeight};
  WriteImage(dir / "0.png",
             cv::Mat(kHeight, kWidth, CV_8UC4, cv::Scalar(1, 2, 3, 255)));
  WriteImage(dir / "1.png",
             cv::Mat(kHeight + 1, kWidth, CV_8UC3, cv::Scalar(0)));
  WriteImage(dir / "2.png", cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(0)));
  LoaderColorCamera camera("cam", options);
  EXPECT_EQ(camera.image().type(), CV_8UC3);
  EXPECT_EQ(camera.image().at<cv::Vec3b>(3, 3), cv::Vec3b(1, 2, 3));
  EXPECT_TRUE(ThrowsErrorContaining([&] { camera.UpdateImage(true); },
                                    {"1.png", "expects 32x24", "got 32x25"}));
  options.load_index = 2;
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { LoaderColorCamera other("cam", options); },
                            {"2.png", "3-channel", "1 channel"}));
  WriteTextFile(dir / "3.png", "garbage");
  options.load_index = 3;
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { LoaderColorCamera other("cam", options); },
                            {"3.png", "cannot be decoded"}));
}

TEST(LoaderColorCamera, BadConfigNamesFileAndKey) {
  const fs::path dir = testing::CreateTestDir();
  WriteColorFrames(dir, 1);
  WriteTextFile(dir / "no_intrinsics.yaml", "load_directory: frames\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderColorCamera::FromMetafile("c", dir / "no_intrinsics.yaml"); },
      {"no_intrinsics.yaml", "'intrinsics'", "required key is missing"}));
  WriteTextFile(
      dir / "typo.yaml",
      "load_directory: frames\nimage_name_pre: a_regular\nn_leading_zero: 4\n" +
          IntrinsicsYaml());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderColorCamera::FromMetafile("c", dir / "typo.yaml"); },
      {"typo.yaml", "did you mean 'n_leading_zeros'"}));
  WriteTextFile(dir / "nodir.yaml",
                "load_directory: elsewhere\n" + IntrinsicsYaml());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderColorCamera::FromMetafile("c", dir / "nodir.yaml"); },
      {"elsewhere", "load_directory does not exist"}));
  WriteTextFile(
      dir / "noimage.yaml",
      "load_directory: frames\nimage_name_pre: b_\n" + IntrinsicsYaml());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderColorCamera::FromMetafile("c", dir / "noimage.yaml"); },
      {"b_0.png", "first image not found"}));
  WriteTextFile(
      dir / "pose.yaml",
      "load_directory: frames\n" + IntrinsicsYaml() +
          "camera2world_pose: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n"
          "  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2]\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderColorCamera::FromMetafile("c", dir / "pose.yaml"); },
      {"pose.yaml", "'camera2world_pose'", "rigid"}));
}

TEST(LoaderDepthCamera, ReadsDepthAndRejectsEightBitImages) {
  const fs::path dir = testing::CreateTestDir();
  cv::Mat depth(kHeight, kWidth, CV_16UC1, cv::Scalar(800));
  depth.at<uint16_t>(5, 6) = 0;
  WriteImage(dir / "depth" / "d_0.png", depth);
  WriteImage(dir / "depth" / "d_1.png",
             cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(80)));
  WriteTextFile(dir / "depth_camera.yaml",
                "%YAML:1.2\nload_directory: depth\nimage_name_pre: "
                "d_\ndepth_scale: 0.001\n" +
                    IntrinsicsYaml());
  auto camera = LoaderDepthCamera::FromMetafile("depth_camera",
                                                dir / "depth_camera.yaml");
  EXPECT_FLOAT_EQ(camera->depth_scale(), 0.001f);
  EXPECT_EQ(camera->image().at<uint16_t>(0, 0), 800);
  const cv::Mat normalized = camera->NormalizedDepthImage(0.5f, 1.0f);
  EXPECT_EQ(normalized.at<uint8_t>(5, 6), 0);  // invalid stays black
  EXPECT_NEAR(normalized.at<uint8_t>(0, 0), 0.4 * 255,
              1.0);  // 0.8 m in [0.5, 1]
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { camera->UpdateImage(true); },
      {"d_1.png", "16-bit unsigned, 1-channel", "8-bit"}));
  WriteTextFile(
      dir / "noscale.yaml",
      "load_directory: depth\nimage_name_pre: d_\n" + IntrinsicsYaml());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { LoaderDepthCamera::FromMetafile("d", dir / "noscale.yaml"); },
      {"noscale.yaml", "'depth_scale'", "required"}));
}

TEST(Camera, SavesImagesWithReplayMetafile) {
  const fs::path dir = testing::CreateTestDir();
  WriteColorFrames(dir, 3);
  LoaderColorCamera::Options options;
  options.load_directory = dir / "frames";
  options.image_name_pre = "a_regular";
  options.n_leading_zeros = 4;
  options.intrinsics = {40.0f, 40.0f, 15.5f, 11.5f, kWidth, kHeight};
  options.save.save_directory = dir / "saved";
  options.save.save_images = true;
  options.save.save_index = 5;
  {
    LoaderColorCamera camera("recorder", options);
    while (camera.UpdateImage(true)) {
    }
  }
  EXPECT_TRUE(fs::exists(dir / "saved" / "recorder_image_5.png"));
  EXPECT_TRUE(fs::exists(dir / "saved" / "recorder_image_7.png"));
  // The replay metafile loads the saved images in order.
  auto replay = LoaderColorCamera::FromMetafile(
      "recorder", dir / "saved" / "recorder.yaml");
  EXPECT_EQ(replay->intrinsics(), options.intrinsics);
  EXPECT_EQ(replay->image().at<cv::Vec3b>(0, 0)[0], 0);
  ASSERT_TRUE(replay->UpdateImage(true));
  ASSERT_TRUE(replay->UpdateImage(true));
  EXPECT_EQ(replay->image().at<cv::Vec3b>(0, 0)[0], 2);
  EXPECT_FALSE(replay->UpdateImage(true));

  options.save.save_directory =
      dir / "frames";  // would overwrite recorded frames
  EXPECT_TRUE(
      ThrowsErrorContaining([&] { LoaderColorCamera camera("c", options); },
                            {"'save_directory'", "overwrite"}));
}

}  // namespace
}  // namespace kinetrack
