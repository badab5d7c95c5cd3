// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/evaluation_result.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>

#include <random>

#include "../support/test_support.h"

namespace kinetrack {
namespace {

Transform3fA Pose(const Eigen::Vector3f &rotation,
                  const Eigen::Vector3f &translation) {
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(rotation);
  pose.translation() = translation;
  return pose;
}

std::vector<Eigen::Vector3f> RandomPoints(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  return points;
}

TEST(Metrics, PoseErrorIsTranslationDistanceAndRotationAngle) {
  const Transform3fA truth = Pose({0.3f, -0.2f, 0.1f}, {0.1f, 0.0f, 0.6f});
  Transform3fA estimate = truth;
  estimate.translation() += Eigen::Vector3f(0.03f, -0.04f, 0.0f);
  estimate.linear() = estimate.linear() * ExpSO3(Eigen::Vector3f(0, 0, 0.07f));
  const PoseError error = ComputePoseError(estimate, truth);
  EXPECT_NEAR(error.translation, 0.05f, 1e-6f);
  EXPECT_NEAR(error.rotation, 0.07f, 1e-5f);
  const SuccessCriterion rbot;
  estimate.translation() = truth.translation() + Eigen::Vector3f(0, 0, 0.0502f);
  EXPECT_FALSE(rbot(ComputePoseError(estimate, truth)));
  estimate.translation() = truth.translation() + Eigen::Vector3f(0, 0, 0.0498f);
  EXPECT_TRUE(rbot(ComputePoseError(estimate, truth)));
  estimate.linear() = truth.linear() * ExpSO3(Eigen::Vector3f(0.09f, 0, 0));
  EXPECT_FALSE(rbot(ComputePoseError(estimate, truth)));  // 5.2 degrees
}

TEST(Metrics, AddOfAPureTranslationIsItsLength) {
  const auto points = RandomPoints(500, 1);
  const Transform3fA truth = Pose({0.1f, 0.2f, 0.3f}, {0, 0, 0.5f});
  Transform3fA estimate = truth;
  estimate.translation() += Eigen::Vector3f(0.0f, 0.012f, 0.0f);
  EXPECT_NEAR(AverageDistance(points, estimate, truth), 0.012f, 1e-6f);
  EXPECT_NEAR(AverageDistance(points, truth, truth), 0.0f, 1e-7f);
}

TEST(Metrics, AddSMatchesBruteForceAndIgnoresSymmetries) {
  const auto points = RandomPoints(800, 2);
  const Transform3fA truth = Pose({0.1f, 0.2f, 0.3f}, {0, 0, 0.5f});
  for (const float offset : {0.002f, 0.03f, 0.4f}) {
    Transform3fA estimate = truth;
    estimate.translation() += Eigen::Vector3f(offset, -offset, 0.5f * offset);
    estimate.linear() = estimate.linear() * ExpSO3(Eigen::Vector3f(0, 0.2f, 0));
    double brute = 0.0;
    for (const auto &p : points) {
      float best = 1e9f;
      for (const auto &q : points)
        best = std::min(best, (estimate * p - truth * q).norm());
      brute += best;
    }
    brute /= points.size();
    EXPECT_NEAR(AverageDistanceSymmetric(points, estimate, truth), brute, 1e-6)
        << "offset " << offset;
    EXPECT_LE(AverageDistanceSymmetric(points, estimate, truth),
              AverageDistance(points, estimate, truth) + 1e-6f);
  }
  // A cube's corners are symmetric under a quarter turn: ADD-S is zero,
  // ADD is not.
  std::vector<Eigen::Vector3f> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? 0.05f : -0.05f, i & 2 ? 0.05f : -0.05f,
                         i & 4 ? 0.05f : -0.05f);
  const Transform3fA turned =
      truth * Pose({0, 0, 1.5707963f}, Eigen::Vector3f::Zero());
  EXPECT_NEAR(AverageDistanceSymmetric(corners, turned, truth), 0.0f, 1e-5f);
  EXPECT_GT(AverageDistance(corners, turned, truth), 0.05f);
}

TEST(Metrics, AccuracyCurveAreaOfUniformErrorsIsOneHalf) {
  std::vector<float> errors;
  for (int i = 0; i < 1000; ++i) errors.push_back((i + 0.5f) / 1000.0f * 0.1f);
  const AccuracyCurve curve = ComputeAccuracyCurve(errors, 0.1f, 1000);
  EXPECT_NEAR(curve.area, 0.5f, 2e-3f);
  EXPECT_FLOAT_EQ(curve.fractions.back(), 1.0f);
  EXPECT_NEAR(curve.fractions[499], 0.5f, 2e-3f);
  const AccuracyCurve perfect =
      ComputeAccuracyCurve(std::vector<float>(10, 0.0f), 0.1f, 100);
  EXPECT_FLOAT_EQ(perfect.area, 1.0f);
}

// A constant 1 cm offset of every frame: ADD is 1 cm for any shape, ADD-S
// at most that, and the area of ADD's curve up to 10 cm is 1 - 1/10.
TEST(Metrics, AConstantOffsetGivesTheAnalyticAreaUnderTheCurve) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 500; ++i)
    points.emplace_back(0.05f * std::sin(0.37f * i), 0.03f * std::cos(1.3f * i),
                        0.0001f * i);
  EvaluationResult result;
  SequenceResult s;
  s.object = "box";
  Transform3fA truth = Transform3fA::Identity();
  truth.translation() << 0.1f, -0.05f, 0.7f;
  for (int frame = 1; frame <= 20; ++frame) {
    Transform3fA estimate = truth;
    estimate.translation() += Eigen::Vector3f(0.006f, 0.0f, 0.008f);
    FrameResult f;
    f.frame = frame;
    f.add = AverageDistance(points, estimate, truth);
    f.add_s = AverageDistanceSymmetric(points, estimate, truth);
    EXPECT_NEAR(f.add, 0.01f, 1e-6f);
    EXPECT_LE(f.add_s, f.add + 1e-6f);
    s.frames.push_back(f);
  }
  result.sequences.push_back(s);
  result.sequences.push_back(s);
  result.sequences.back().object = "bowl";
  result.sequences.back().symmetric = true;
  const std::vector<AverageDistanceSummary> rows =
      SummarizeAverageDistances(result, 0.1f);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NEAR(rows[0].add_auc, 0.9f, 1e-3f);
  EXPECT_FLOAT_EQ(rows[0].add_or_add_s_auc, rows[0].add_auc);
  EXPECT_TRUE(rows[1].symmetric);
  EXPECT_FLOAT_EQ(rows[1].add_or_add_s_auc, rows[1].add_s_auc);
  EXPECT_EQ(rows[2].object, "all");
  EXPECT_EQ(rows[2].n_frames, 40);
  EXPECT_NEAR(rows[2].mean_add, 0.01f, 1e-6f);
  EXPECT_NE(FormatAverageDistanceTable(rows, 0.1f).find("90.0%"),
            std::string::npos)
      << FormatAverageDistanceTable(rows, 0.1f);
}

TEST(RbotDataset, PoseFilesRoundTripInMillimetres) {
  const auto dir = testing::CreateTestDir();
  const std::vector<Transform3fA> poses = {
      Pose({0.1f, 0.2f, 0.3f}, {0.01f, -0.02f, 0.6f}),
      Pose({-1.0f, 0.5f, 2.0f}, {-0.1f, 0.05f, 0.45f})};
  WriteRbotPoses(dir / "poses.txt", poses);
  const std::string text = ReadFileToString(dir / "poses.txt");
  EXPECT_NE(text.find("\t600.0000"), std::string::npos) << text;
  const auto read = ReadRbotPoses(dir / "poses.txt");
  ASSERT_EQ(read.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const PoseError e = ComputePoseError(read[i], poses[i]);
    EXPECT_LT(e.translation, 1e-6f);
    EXPECT_LT(e.rotation, 1e-5f);
  }
}

TEST(RbotDataset, ReportsTheLineOfABadPose) {
  const auto dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "poses.txt",
                         "header\n1 0 0 0 1 0 0 0 1 0 0 500\n1 0 0 0 1 x\n");
  try {
    ReadRbotPoses(dir / "poses.txt");
    FAIL() << "expected an error";
  } catch (const Error &e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("poses.txt"), std::string::npos);
  }
  // A matrix that is not a rotation (issue 24: was orthonormalized without
  // a word), and inf, are errors too.
  testing::WriteTextFile(dir / "scaled.txt",
                         "header\n1 0 0 0 1 0 0 0 1 0 0 500\n"
                         "2 0 0 0 1 0 0 0 1 0 0 500\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ReadRbotPoses(dir / "scaled.txt"); },
      {"scaled.txt", "the rotation of pose 2 is not a rotation"}));
  testing::WriteTextFile(dir / "inf.txt",
                         "header\n1 0 0 0 1 0 0 0 1 0 0 inf\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ReadRbotPoses(dir / "inf.txt"); }, {"inf.txt", "line 2"}));
}

TEST(RbotDataset, RealRbotLayoutIsRecognizedWithoutDatasetYaml) {
  const auto dir = testing::CreateTestDir();
  std::filesystem::create_directories(dir / "ape" / "frames");
  testing::WriteTextFile(dir / "ape" / "ape.obj", "v 0 0 0\n");
  std::filesystem::create_directories(dir / "not_an_object");
  const RbotDataset dataset(dir);
  ASSERT_EQ(dataset.info().objects, std::vector<std::string>{"ape"});
  EXPECT_FLOAT_EQ(dataset.info().geometry_unit_in_meter, 0.001f);
  EXPECT_EQ(dataset.FramePath("ape", "a_regular", 7),
            dir / "ape" / "frames" / "a_regular0007.png");
  EXPECT_EQ(dataset.OccluderPath(), dir / "squirrel_small.obj");
  EXPECT_THROW(RbotDataset(dir / "ape"), Error);
  // RBOT's principal point is in pixel-corner coordinates: half a pixel
  // less in kinetrack's (CpuRenderer.PixelCentresAreAtIntegerCoordinates).
  EXPECT_FLOAT_EQ(dataset.info().intrinsics.pp_x, 324.328f - 0.5f);
  EXPECT_FLOAT_EQ(dataset.info().intrinsics.pp_y, 257.323f - 0.5f);
  testing::WriteTextFile(dir / "camera_calibration.txt",
                         "fx\tfy\tcx\tcy\n640.5\t641.5\t320.25\t250.75\n");
  const RbotDataset calibrated(dir);
  EXPECT_FLOAT_EQ(calibrated.info().intrinsics.f_u, 640.5f);
  EXPECT_FLOAT_EQ(calibrated.info().intrinsics.f_v, 641.5f);
  EXPECT_FLOAT_EQ(calibrated.info().intrinsics.pp_x, 319.75f);
  EXPECT_FLOAT_EQ(calibrated.info().intrinsics.pp_y, 250.25f);
  testing::WriteTextFile(dir / "camera_calibration.txt",
                         "fx fy cx cy\n650 x\n");
  EXPECT_THROW(RbotDataset{dir}, Error);
}

}  // namespace
}  // namespace kinetrack
