// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <atomic>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

struct Motion {
  double rotation = 0.0, translation = 0.0;
};

Motion MeanMotion(const std::vector<Transform3fA> &poses) {
  Motion m;
  for (size_t i = 1; i < poses.size(); ++i) {
    const PoseError e = ComputePoseError(poses[i], poses[i - 1]);
    m.rotation += e.rotation;
    m.translation += e.translation;
  }
  m.rotation /= poses.size() - 1;
  m.translation /= poses.size() - 1;
  return m;
}

TEST(Trajectory, MeanMotionMatchesTheTargetTimesSpeedAndStaysInView) {
  const Intrinsics k = RbotIntrinsics();
  for (const float speed : {1.0f, 1.8f}) {
    TrajectoryOptions options;
    options.n_frames = 400;
    options.speed = speed;
    options.distance = 0.7f;
    const auto poses = GenerateTrajectory(options, k);
    ASSERT_EQ(poses.size(), 400u);
    const Motion m = MeanMotion(poses);
    EXPECT_NEAR(m.rotation, speed * options.mean_rotation_per_frame,
                0.01 * speed * options.mean_rotation_per_frame);
    // The exponential map composes exactly; translation is sampled in
    // scaled time, so its mean matches to a few percent.
    EXPECT_NEAR(m.translation, speed * options.mean_translation_per_frame,
                0.05 * speed * options.mean_translation_per_frame);
    for (const Transform3fA &pose : poses) {
      const Eigen::Vector3f t = pose.translation();
      EXPECT_GT(t.z(), 0.7f * (1.0f - options.depth_range) - 1e-4f);
      EXPECT_LT(t.z(), 0.7f * (1.0f + options.depth_range) + 1e-4f);
      const Eigen::Vector2f uv = k.Project(t);
      EXPECT_GT(uv.x(), 0.25f * k.width);
      EXPECT_LT(uv.x(), 0.75f * k.width);
      EXPECT_GT(uv.y(), 0.25f * k.height);
      EXPECT_LT(uv.y(), 0.75f * k.height);
    }
  }
  // Seeded: the same seed gives the same trajectory, another seed another.
  TrajectoryOptions a, b;
  b.seed = 2;
  EXPECT_TRUE(
      GenerateTrajectory(a, k)[100].isApprox(GenerateTrajectory(a, k)[100]));
  EXPECT_FALSE(GenerateTrajectory(a, k)[100].isApprox(
      GenerateTrajectory(b, k)[100], 1e-3f));
}

// Bursts: the mean motion stays the target, a tenth of the frames move
// faster, the fastest about 2.7x the mean (3x the motion outside bursts).
TEST(Trajectory, BurstsKeepTheMeanAndPeakAtAboutThreeTimesIt) {
  const Intrinsics k = RbotIntrinsics();
  TrajectoryOptions options;
  options.n_frames = 400;
  options.speed = 1.8f;
  options.burst_fraction = 0.1f;
  const std::vector<float> m = BurstSpeedMultipliers(options);
  ASSERT_EQ(m.size(), 400u);
  double sum = 0.0;
  int fast = 0;
  float peak = 0.0f, base = 1e9f;
  for (size_t i = 1; i < m.size(); ++i) {
    sum += m[i];
    fast += m[i] > 1.2f;
    peak = std::max(peak, m[i]);
    base = std::min(base, m[i]);  // outside bursts
  }
  EXPECT_NEAR(sum / 399.0, 1.0, 1e-4);
  // A burst's bump is sin^2 over its 3 to 6 frames: it reaches 1 in the
  // middle of an odd-length burst and at least sin^2(3 pi / 7) in a 6-frame
  // one, so peak / base lies in [1 + (burst_peak - 1) 0.95, burst_peak].
  const float least = std::sin(3.0f * kPi / 7.0f) * std::sin(3.0f * kPi / 7.0f);
  EXPECT_LE(peak / base, options.burst_peak + 1e-4f);
  EXPECT_GE(peak / base, 1.0f + (options.burst_peak - 1.0f) * least - 1e-4f);
  // About burst_fraction of 399 frames lie in bursts (whole bursts are
  // added, so up to one burst more); those above 1.2 are most of them.
  EXPECT_GT(fast, 0.5 * 0.1 * 399);
  EXPECT_LT(fast, 0.1 * 399 + 6);
  const auto poses = GenerateTrajectory(options, k);
  const Motion mean = MeanMotion(poses);
  EXPECT_NEAR(mean.rotation, 1.8f * options.mean_rotation_per_frame,
              0.01 * 1.8f * options.mean_rotation_per_frame);
  EXPECT_NEAR(mean.translation, 1.8f * options.mean_translation_per_frame,
              0.05 * 1.8f * options.mean_translation_per_frame);
  // The fastest frame turns about the peak times the mean.
  float fastest = 0.0f;
  for (size_t i = 1; i < poses.size(); ++i)
    fastest = std::max(fastest, RotationDifference(poses[i - 1], poses[i]));
  testing::Figure(
      "bursts: peak multiplier %.2f, fastest frame %.1f deg (mean "
      "%.1f)\n",
      peak, fastest * 180 / kPi, mean.rotation * 180 / kPi);
  EXPECT_GT(fastest, 2.0f * mean.rotation);
  // Without bursts every multiplier is 1.
  options.burst_fraction = 0.0f;
  for (size_t i = 1; i < 400; ++i)
    ASSERT_EQ(BurstSpeedMultipliers(options)[i], 1.0f);
}

TEST(Trajectory, OccluderPassesInFrontAndAlternatelyHidesAndFreesTheBody) {
  const Intrinsics k = RbotIntrinsics();
  TrajectoryOptions options;
  options.n_frames = 300;
  const auto body = GenerateTrajectory(options, k);
  const float body_radius = 0.1f, occluder_radius = 0.06f;
  const auto occluder = GenerateOccluderTrajectory(
      body, body_radius, occluder_radius, OccluderTrajectoryOptions{});
  int overlapping = 0, free = 0;
  for (size_t i = 0; i < body.size(); ++i) {
    const Eigen::Vector3f b = body[i].translation();
    const Eigen::Vector3f o = occluder[i].translation();
    EXPECT_LT(o.z() + occluder_radius, b.z() - body_radius);
    // Angular separation against the summed angular radii.
    const float separation =
        std::acos(std::clamp(b.normalized().dot(o.normalized()), -1.0f, 1.0f));
    const float reach = body_radius / b.norm() + occluder_radius / o.norm();
    if (separation < 0.8f * reach) ++overlapping;
    if (separation > reach) ++free;
  }
  EXPECT_GT(overlapping, 30);
  EXPECT_GT(free, 30);
}

class Synth : public ::testing::Test {
 protected:
  static SynthOptions SmallOptions() {
    SynthOptions options;
    options.objects_directory = testing::ObjectsDir();
    options.objects = {"kitchen_scale"};
    options.variants = {"a_regular", "d_occlusion"};
    options.n_frames = 4;
    options.supersampling = 1;
    return options;
  }
};

TEST_F(Synth, WritesTheRbotLayoutWithRegisteredDepth) {
  const fs::path root = testing::CreateTestDir();
  const SynthOptions options = SmallOptions();
  GenerateRbotStyleDataset(options, root);
  const RbotDataset dataset(root);
  EXPECT_EQ(dataset.info().objects, options.objects);
  EXPECT_EQ(dataset.CountFrames("kitchen_scale", "a_regular"), 4);
  EXPECT_TRUE(dataset.HasDepth("kitchen_scale", "d_occlusion"));
  EXPECT_TRUE(fs::exists(dataset.OccluderPath()));
  EXPECT_TRUE(fs::exists(root / "kitchen_scale" / "kitchen_scale.mtl"));
  const auto poses = dataset.ReadFirstPoses("kitchen_scale");
  const auto second = dataset.ReadSecondPoses("kitchen_scale");
  ASSERT_EQ(poses.size(), 4u);
  ASSERT_EQ(second.size(), 4u);

  const cv::Mat color =
      ReadImage(dataset.FramePath("kitchen_scale", "a_regular", 2));
  ASSERT_EQ(color.type(), CV_8UC3);
  EXPECT_EQ(color.cols, 640);
  EXPECT_EQ(color.rows, 512);
  const cv::Mat depth =
      ReadImage(dataset.DepthPath("kitchen_scale", "a_regular", 2));
  ASSERT_EQ(depth.type(), CV_16UC1);
  // At the projected body origin the sensor sees the body's near surface:
  // in front of the origin by at most the body's radius.
  const Eigen::Vector3f origin = poses[2].translation();
  const Eigen::Vector2f uv = RbotIntrinsics().Project(origin);
  int valid = 0;
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const uint16_t d = depth.at<uint16_t>(static_cast<int>(uv.y()) + dv,
                                            static_cast<int>(uv.x()) + du);
      if (d == 0) continue;
      ++valid;
      EXPECT_LT(d * 0.001f, origin.z() + 0.01f);
      EXPECT_GT(d * 0.001f, origin.z() - 0.2f);
    }
  EXPECT_GT(valid, 30);
  // A wall behind the scene: the corners measure something farther away.
  EXPECT_GT(depth.at<uint16_t>(5, 5) * 0.001f, origin.z());

  // The occluder changes the occlusion variant's frames, not the others.
  const cv::Mat occluded =
      ReadImage(dataset.FramePath("kitchen_scale", "d_occlusion", 2));
  EXPECT_GT(cv::norm(occluded, color, cv::NORM_L1), 0.0);

  // The loader metafile reads the same frames (M3T's loader keys).
  auto camera = LoaderColorCamera::FromMetafile(
      "color", root / "kitchen_scale" / "a_regular_color_camera.yaml");
  EXPECT_EQ(
      cv::norm(camera->image(),
               ReadImage(dataset.FramePath("kitchen_scale", "a_regular", 0)),
               cv::NORM_L1),
      0.0);
}

TEST_F(Synth, IsDeterministicAndKeepsFinishedSequences) {
  const fs::path a = testing::CreateTestDir() / "a";
  const fs::path b = testing::CreateTestDir() / "b";
  SynthOptions options = SmallOptions();
  options.variants = {"c_noisy"};
  GenerateRbotStyleDataset(options, a);
  GenerateRbotStyleDataset(options, b);
  const fs::path frame =
      fs::path("kitchen_scale") / "frames" / "c_noisy0003.png";
  const fs::path depth =
      fs::path("kitchen_scale") / "depth" / "c_noisy0003.png";
  EXPECT_EQ(ReadFileToString(a / frame), ReadFileToString(b / frame));
  EXPECT_EQ(ReadFileToString(a / depth), ReadFileToString(b / depth));
  // A second run finds the stamp and renders nothing.
  const auto written = fs::last_write_time(a / frame);
  int calls = 0, total = -1;
  GenerateRbotStyleDataset(options, a, [&](int, int t) {
    ++calls;
    total = t;
  });
  EXPECT_EQ(total, 0);
  EXPECT_EQ(fs::last_write_time(a / frame), written);
  // Other options render again.
  options.seed = 5;
  GenerateRbotStyleDataset(options, a, [&](int, int t) { total = t; });
  EXPECT_EQ(total, 1);
  EXPECT_NE(ReadFileToString(a / frame), ReadFileToString(b / frame));
}

// A stop (Ctrl-C) leaves unfinished sequences without their stamp; the same
// call renders them again and the dataset equals an uninterrupted one.
TEST_F(Synth, AStoppedRunIsFinishedByTheSameCall) {
  const fs::path stopped = testing::CreateTestDir() / "stopped";
  const fs::path whole = testing::CreateTestDir() / "whole";
  SynthOptions options = SmallOptions();
  GenerateRbotStyleDataset(options, whole);
  std::atomic<int> polls{0};
  options.stop_requested = [&polls] { return ++polls > 6; };  // of 8 frames
  GenerateRbotStyleDataset(options, stopped);
  auto stamps = [&] {
    int n = 0;
    for (const char *variant : {"a_regular", "d_occlusion"})
      n += fs::exists(stopped / "kitchen_scale" / "frames" /
                      (std::string(variant) + ".stamp"));
    return n;
  };
  const int finished = stamps();
  EXPECT_LT(finished, 2);
  options.stop_requested = {};
  int total = -1;
  GenerateRbotStyleDataset(options, stopped, [&](int, int t) { total = t; });
  EXPECT_EQ(total, 2 - finished);  // only the unfinished ones again
  EXPECT_EQ(stamps(), 2);
  for (const char *variant : {"a_regular", "d_occlusion"}) {
    const fs::path frame = fs::path("kitchen_scale") / "frames" /
                           (std::string(variant) + "0003.png");
    EXPECT_EQ(ReadFileToString(stopped / frame), ReadFileToString(whole / frame))
        << variant;
  }
}

// Never over a user's files; a shorter rerun leaves no stale frames of the
// longer one behind.
TEST_F(Synth, NeverOverwritesAUsersFolderAndRemovesStaleFrames) {
  const fs::path user = testing::CreateTestDir();
  testing::WriteTextFile(user / "dataset.yaml", "%YAML:1.2\nmine: 1\n");
  SynthOptions options = SmallOptions();
  options.variants = {"a_regular"};
  options.depth = false;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { GenerateRbotStyleDataset(options, user); },
      {"did not write", "new or empty folder"}));
  EXPECT_EQ(testing::ReadFileToStringForTest(user / "dataset.yaml"),
            "%YAML:1.2\nmine: 1\n");
  const fs::path root = testing::CreateTestDir() / "set";
  options.n_frames = 5;
  GenerateRbotStyleDataset(options, root);
  const fs::path frame4 = root / "kitchen_scale" / "frames" / "a_regular0004.png";
  ASSERT_TRUE(fs::exists(frame4));
  options.n_frames = 3;  // the same folder again, shorter
  GenerateRbotStyleDataset(options, root);
  EXPECT_TRUE(fs::exists(root / "kitchen_scale" / "frames" / "a_regular0002.png"));
  EXPECT_FALSE(fs::exists(root / "kitchen_scale" / "frames" / "a_regular0003.png"));
  EXPECT_FALSE(fs::exists(frame4));
  EXPECT_EQ(RbotDataset(root).CountFrames("kitchen_scale", "a_regular"), 3);
}

TEST_F(Synth, RejectsUnknownVariantsAndMissingObjects) {
  SynthOptions options = SmallOptions();
  options.variants = {"e_blurry"};
  try {
    GenerateRbotStyleDataset(options, testing::CreateTestDir());
    FAIL();
  } catch (const Error &e) {
    EXPECT_NE(std::string(e.what()).find("e_blurry"), std::string::npos);
  }
  options = SmallOptions();
  options.objects = {"no_such_object"};
  try {
    GenerateRbotStyleDataset(options, testing::CreateTestDir());
    FAIL();
  } catch (const Error &e) {
    EXPECT_NE(std::string(e.what()).find("extract_objects"), std::string::npos);
  }
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// Video backgrounds play frame by frame behind the object and loop at the
// end: a 5-frame video whose frame k is uniformly grey level 30 + 40 k shows
// that level in frame k (mod 5) of the sequence, away from the body.
TEST(SynthVideoBackgrounds, PlayTheVideoFrameByFrameAndLoop) {
  const fs::path dir = testing::CreateTestDir();
  const fs::path video = dir / "grey.avi";
  {
    cv::VideoWriter writer(video.string(),
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                           cv::Size(320, 256));
    ASSERT_TRUE(writer.isOpened());
    for (int k = 0; k < 5; ++k)
      writer.write(cv::Mat(256, 320, CV_8UC3, cv::Scalar::all(30 + 40 * k)));
  }
  SynthOptions options;
  options.objects_directory = testing::ObjectsDir();
  options.objects = {"penbox"};
  options.variants = {"a_regular"};
  options.n_frames = 12;
  options.supersampling = 1;
  options.depth = false;
  options.video_backgrounds = true;
  options.backgrounds = {video};
  GenerateRbotStyleDataset(options, dir / "video");
  const RbotDataset dataset(dir / "video");
  for (int frame = 0; frame < 12; ++frame) {
    const cv::Mat image =
        ReadImage(dataset.FramePath("penbox", "a_regular", frame));
    const cv::Scalar corner = cv::mean(image(cv::Rect(0, 0, 40, 30)));
    EXPECT_NEAR(corner[1], 30 + 40 * (frame % 5), 4.0) << "frame " << frame;
  }
  // Deterministic: a second run writes the same frames.
  GenerateRbotStyleDataset(options, dir / "again");
  for (int frame : {0, 11})
    EXPECT_EQ(
        cv::norm(ReadImage(dataset.FramePath("penbox", "a_regular", frame)),
                 ReadImage(RbotDataset(dir / "again")
                               .FramePath("penbox", "a_regular", frame)),
                 cv::NORM_L1),
        0.0);
  // A video that cannot be read is an error naming it.
  options.backgrounds = {dir / "missing.avi"};
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { GenerateRbotStyleDataset(options, dir / "bad"); },
      {"missing.avi", "cannot read the background video"}));
}

}  // namespace
}  // namespace kinetrack
