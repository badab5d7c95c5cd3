// SPDX-License-Identifier: MIT
// Choi's layout (as M3T's Choi evaluator reads it after its converter),
// written from a synthetic RBOT-style dataset and read back: the same
// camera, frames, depth in 0.1 mm and truth; the same track as the RBOT
// evaluation of the same frames; RMS errors per axis against a hand-made
// example; and bad files as one clear error.
#include <gtest/gtest.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/choi_dataset.h>
#include <kinetrack/eval/rbot_evaluator.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/pcd_file.h>
#include <unistd.h>


#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

class ChoiLayout : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::current_path() / "test_tmp" / "choi_layout";
    SynthOptions options;
    options.objects_directory = testing::ObjectsDir();
    options.objects = {"kitchen_scale"};
    options.variants = {"a_regular"};
    options.n_frames = kFrames;
    options.supersampling = 1;
    // Cached between runs; CTest's parallel processes build it in turn.
    testing::WithFileLock(root_ / "rbot", [&] {
      GenerateRbotStyleDataset(options, root_ / "rbot");
    });
    // One copy per test process (CTest runs cases in parallel).
    choi_ = root_ / ("choi_" + std::to_string(::getpid()));
    sequences_ = WriteChoiDatasetFromRbot(RbotDataset(root_ / "rbot"),
                                          options.variants, choi_);
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(choi_, ignored);
  }
  // The evaluator's defaults with small models, no restarts (Choi's
  // protocol).
  static EvaluationOptions Options(EvaluatedModalities modalities) {
    EvaluationOptions options = EvaluationOptions::Tuned(modalities);
    for (ModelOptions *model : {&options.region_model, &options.depth_model}) {
      model->n_divides = 2;
      model->image_size = 600;
    }
    options.reset_on_failure = false;
    return options;
  }
  static constexpr int kFrames = 12;
  static inline fs::path root_, choi_;
  static inline std::vector<std::pair<std::string, std::string>> sequences_;
};

TEST_F(ChoiLayout, ReadsBackWhatWasWrittenAndChoisCameraByDefault) {
  const RbotDataset rbot(root_ / "rbot");
  const ChoiDataset choi(choi_);
  ASSERT_EQ(sequences_.size(), 1u);
  EXPECT_EQ(sequences_[0].second, "a_regular");
  EXPECT_EQ(choi.objects(), std::vector<std::string>{"kitchen_scale"});
  EXPECT_EQ(choi.variants(), std::vector<std::string>{"a_regular"});
  EXPECT_EQ(ChoiDataset::SequenceFolder("milk", "kitchen"),
            "seq_synth_milk_kitchen");
  EXPECT_TRUE(choi.HasSequence("kitchen_scale", "a_regular"));
  EXPECT_FALSE(choi.HasSequence("kitchen_scale", "kitchen"));
  EXPECT_EQ(choi.FramePath("kitchen_scale", "a_regular", 3).filename(),
            "color0003.png");
  EXPECT_EQ(choi.CountFrames("kitchen_scale", "a_regular"), kFrames);
  EXPECT_EQ(ReadFileToString(choi.FramePath("kitchen_scale", "a_regular", 4)),
            ReadFileToString(rbot.FramePath("kitchen_scale", "a_regular", 4)));
  const Intrinsics k = choi.SequenceIntrinsics("kitchen_scale", "a_regular");
  EXPECT_EQ(k.f_u, rbot.info().intrinsics.f_u);
  EXPECT_EQ(k.pp_y, rbot.info().intrinsics.pp_y);
  EXPECT_EQ(k.width, rbot.info().intrinsics.width);
  // Depth in Choi's 0.1 mm: the same metres.
  EXPECT_FLOAT_EQ(choi.SequenceDepthScale("kitchen_scale", "a_regular"),
                  0.0001f);
  const cv::Mat a = ReadImage(rbot.DepthPath("kitchen_scale", "a_regular", 5));
  const cv::Mat b = ReadImage(choi.DepthPath("kitchen_scale", "a_regular", 5));
  ASSERT_EQ(b.type(), CV_16UC1);
  ASSERT_FLOAT_EQ(rbot.info().depth_scale, 0.001f);
  cv::Mat a_tenths;
  a.convertTo(a_tenths, CV_16UC1, 10.0);
  EXPECT_EQ(cv::norm(a_tenths, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(b), b.total() / 10);
  const auto truth = choi.ReadTruth("kitchen_scale", "a_regular");
  const auto written = rbot.ReadFirstPoses("kitchen_scale");
  ASSERT_EQ(truth.size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i)
    EXPECT_LT((truth[i].matrix() - written[i].matrix()).cwiseAbs().maxCoeff(),
              1e-6f);
  // The mesh in metres.
  const Mesh mm = ReadMesh(rbot.MeshPath("kitchen_scale"));
  const Mesh m = ReadMesh(choi.MeshPath("kitchen_scale"));
  EXPECT_NEAR(m.Bounds().sizes().norm(), 0.001f * mm.Bounds().sizes().norm(),
              1e-6f);
  EXPECT_STREQ(OpenEvaluationDataset(choi_)->format(), "choi");

  // Without kinetrack_choi.yaml: the dataset's camera; a body whose name
  // holds underscores is found from its mesh.
  const fs::path bare = testing::CreateTestDir() / "choi";
  fs::create_directories(bare / "models");
  fs::create_directories(bare / "ground_truth");
  fs::copy_file(choi.MeshPath("kitchen_scale"),
                bare / "models" / "orange_juice.obj");
  WriteFileAtomically(bare / "ground_truth" / "orange_juice_kitchen.motion",
                      "1 0 0 0.1 0 1 0 0.2 0 0 1 0.8\n");
  const ChoiDataset real(bare);
  EXPECT_EQ(real.objects(), std::vector<std::string>{"orange_juice"});
  EXPECT_EQ(real.variants(), std::vector<std::string>{"kitchen"});
  const Intrinsics c = real.SequenceIntrinsics("orange_juice", "kitchen");
  EXPECT_FLOAT_EQ(c.f_u, 525.0f);
  EXPECT_FLOAT_EQ(c.pp_x, 319.0f);
  EXPECT_EQ(c.height, 480);
  // Row by row: the translation is the fourth column.
  const auto poses = real.ReadTruth("orange_juice", "kitchen");
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_FLOAT_EQ(poses[0].translation().y(), 0.2f);
  EXPECT_FLOAT_EQ(poses[0].translation().z(), 0.8f);
}

TEST_F(ChoiLayout, TracksAsTheRbotEvaluationAndScoresRmsPerAxis) {
  // Region only: the same frames and truth give the same track. (With
  // depth the two layouts' metres differ in the last float bit, 0.001 x v
  // against 0.0001 x 10 v, which a few discrete decisions over 12 frames
  // make a few tenths of a millimetre.)
  EvaluationOptions options = Options(EvaluatedModalities::kRegion);
  options.model_directory = root_ / "rbot_models";
  const EvaluationResult a = EvaluateRbot(
      RbotDataset(root_ / "rbot"), {"kitchen_scale"}, {"a_regular"}, options);
  options.model_directory = root_ / "choi_models";
  const ChoiDataset choi(choi_);
  EvaluationResult b =
      EvaluateRbot(choi, {"kitchen_scale"}, {"a_regular"}, options);
  ASSERT_EQ(a.sequences.size(), 1u);
  ASSERT_EQ(b.sequences.size(), 1u);
  ASSERT_EQ(a.sequences[0].frames.size(), b.sequences[0].frames.size());
  float worst = 0.0f;
  for (size_t i = 0; i < a.sequences[0].frames.size(); ++i)
    worst =
        std::max(worst, std::abs(a.sequences[0].frames[i].error.translation -
                                 b.sequences[0].frames[i].error.translation));
  testing::Figure("Choi vs RBOT layout, region: worst %.2g m\n", worst);
  EXPECT_LT(worst, 1e-5f);
  // Region + depth on Choi's layout, scored per axis.
  options = Options(EvaluatedModalities::kRegionAndDepth);
  options.model_directory = root_ / "choi_models";
  b = EvaluateRbot(choi, {"kitchen_scale"}, {"a_regular"}, options);
  ASSERT_EQ(b.sequences.size(), 1u);
  const auto rows = SummarizeAxisErrors(b);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].object, "average");
  testing::Figure(
      "Choi RMS: %.2f %.2f %.2f mm, %.2f %.2f %.2f deg\n",
      1e3f * rows[0].rms_translation.x(), 1e3f * rows[0].rms_translation.y(),
      1e3f * rows[0].rms_translation.z(), rows[0].rms_euler.x() * 180.0f / kPi,
      rows[0].rms_euler.y() * 180.0f / kPi,
      rows[0].rms_euler.z() * 180.0f / kPi);
  // A track within millimetres and a degree on clean rendered frames.
  EXPECT_LT(rows[0].mean_translation(), 0.005f);
  EXPECT_LT(rows[0].mean_rotation(), 2.0f * kPi / 180.0f);
  EXPECT_GT(rows[0].mean_translation(), 0.0f);
  EXPECT_NE(FormatAxisErrorTable(rows).find("kitchen_scale"),
            std::string::npos);
}

TEST_F(ChoiLayout, PointCloudsAsDownloadedAreConvertedOnceAndTrackTheSame) {
  // The sequence as the dataset ships it: cloud%04d.pcd (here in each of
  // PCD's DATA forms) instead of images.
  const fs::path copy = testing::CreateTestDir() / "choi";
  fs::copy(choi_, copy, fs::copy_options::recursive);
  const ChoiDataset images(choi_);
  const fs::path folder = copy / "seq_synth_kitchen_scale_a_regular";
  fs::remove_all(folder);
  fs::create_directories(folder);
  const Intrinsics k = images.SequenceIntrinsics("kitchen_scale", "a_regular");
  const char *forms[] = {"binary", "binary_compressed", "ascii"};
  for (int i = 0; i < kFrames; ++i) {
    OrganizedCloudImages cloud;
    cloud.color = ReadImage(images.FramePath("kitchen_scale", "a_regular", i));
    ReadImage(images.DepthPath("kitchen_scale", "a_regular", i))
        .convertTo(cloud.depth, CV_32FC1, 0.0001);
    char name[32];
    std::snprintf(name, sizeof(name), "cloud%04d.pcd", i);
    WriteOrganizedPcd(folder / name, cloud, k.f_u, k.f_v, k.pp_x, k.pp_y,
                      forms[i % 3]);
  }
  const ChoiDataset clouds(copy);
  EXPECT_EQ(clouds.CountFrames("kitchen_scale", "a_regular"), kFrames);
  EXPECT_TRUE(clouds.HasDepth("kitchen_scale", "a_regular"));
  clouds.CheckSequence("kitchen_scale", "a_regular", -1);
  const fs::path converted =
      copy / "kinetrack_images" / "seq_synth_kitchen_scale_a_regular";
  EXPECT_EQ(clouds.FramePath("kitchen_scale", "a_regular", 2),
            converted / "color0002.png");
  for (int i = 0; i < kFrames; ++i) {
    const cv::Mat a =
        ReadImage(images.FramePath("kitchen_scale", "a_regular", i));
    const cv::Mat b =
        ReadImage(clouds.FramePath("kitchen_scale", "a_regular", i));
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "colour " << i;
    const cv::Mat c =
        ReadImage(images.DepthPath("kitchen_scale", "a_regular", i));
    const cv::Mat d =
        ReadImage(clouds.DepthPath("kitchen_scale", "a_regular", i));
    EXPECT_EQ(cv::norm(c, d, cv::NORM_INF), 0.0) << "depth " << i;
  }
  // Converted once: a second check reads no cloud again.
  WriteFileAtomically(folder / "cloud0005.pcd", "not read again");
  clouds.CheckSequence("kitchen_scale", "a_regular", -1);
  // The same track as from the images.
  EvaluationOptions options = Options(EvaluatedModalities::kRegionAndDepth);
  options.model_directory = root_ / "choi_models";
  const EvaluationResult a =
      EvaluateRbot(images, {"kitchen_scale"}, {"a_regular"}, options);
  const EvaluationResult b =
      EvaluateRbot(clouds, {"kitchen_scale"}, {"a_regular"}, options);
  ASSERT_EQ(a.sequences.size(), 1u);
  ASSERT_EQ(b.sequences.size(), 1u);
  ASSERT_EQ(a.sequences[0].frames.size(), b.sequences[0].frames.size());
  for (size_t i = 0; i < a.sequences[0].frames.size(); ++i)
    EXPECT_EQ(a.sequences[0].frames[i].error.translation,
              b.sequences[0].frames[i].error.translation);
}

TEST(AxisErrors, RmsPerAxisOfAHandMadeExample) {
  // Two frames: translation errors (+3, 0, -4) mm and (-1, 2, 0) mm, and a
  // rotation error of 2 then 4 deg about x only (away from Euler
  // singularities). RMS x = sqrt((9 + 1) / 2), y = sqrt(4 / 2), z =
  // sqrt(16 / 2); alpha = sqrt((4 + 16) / 2) deg.
  const Transform3fA truth =
      testing::MakePose(0.3f, -0.2f, 0.1f, 0.0f, 0.0f, 0.8f);
  EvaluationResult result;
  SequenceResult s;
  s.object = "box";
  s.variant = "kitchen";
  const float deg = kPi / 180.0f;
  const Eigen::Vector3f shifts[2] = {{0.003f, 0.0f, -0.004f},
                                     {-0.001f, 0.002f, 0.0f}};
  const float turns[2] = {2.0f * deg, 4.0f * deg};
  const Eigen::Vector3f truth_euler =
      Eigen::Matrix3f(truth.linear()).eulerAngles(0, 1, 2);
  for (int i = 0; i < 2; ++i) {
    // The estimate's Euler angles: the truth's with alpha turned.
    Eigen::Vector3f euler = truth_euler;
    euler.x() += turns[i];
    Transform3fA estimate = truth;
    estimate.linear() =
        (Eigen::AngleAxisf(euler.x(), Eigen::Vector3f::UnitX()) *
         Eigen::AngleAxisf(euler.y(), Eigen::Vector3f::UnitY()) *
         Eigen::AngleAxisf(euler.z(), Eigen::Vector3f::UnitZ()))
            .toRotationMatrix();
    estimate.translation() += shifts[i];
    FrameResult f;
    f.axis_errors = ComputeAxisErrors(estimate, truth);
    EXPECT_NEAR(f.axis_errors.euler.x(), turns[i], 1e-4f);
    EXPECT_NEAR(f.axis_errors.euler.y(), 0.0f, 1e-4f);
    s.frames.push_back(f);
  }
  result.sequences.push_back(s);
  const auto rows = SummarizeAxisErrors(result);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(rows[0].rms_translation.x(), std::sqrt(10.0f / 2) * 1e-3f, 1e-6f);
  EXPECT_NEAR(rows[0].rms_translation.y(), std::sqrt(4.0f / 2) * 1e-3f, 1e-6f);
  EXPECT_NEAR(rows[0].rms_translation.z(), std::sqrt(16.0f / 2) * 1e-3f, 1e-6f);
  EXPECT_NEAR(rows[0].rms_euler.x(), std::sqrt(20.0f / 2) * deg, 1e-4f);
  EXPECT_NEAR(rows[0].rms_euler.z(), 0.0f, 1e-4f);
  EXPECT_FLOAT_EQ(rows[1].mean_translation(), rows[0].mean_translation());
  // A difference across the +-pi seam is wrapped: 179 deg against -179 deg
  // is 2 deg, not 358.
  Transform3fA a = Transform3fA::Identity(), b = Transform3fA::Identity();
  a.linear() = Eigen::AngleAxisf(179.0f * deg, Eigen::Vector3f::UnitZ())
                   .toRotationMatrix();
  b.linear() = Eigen::AngleAxisf(-179.0f * deg, Eigen::Vector3f::UnitZ())
                   .toRotationMatrix();
  const AxisErrors wrapped = ComputeAxisErrors(a, b);
  EXPECT_LT(wrapped.euler.cwiseAbs().maxCoeff(), 2.0f * deg + 1e-3f);
  // Two rotations 1 deg apart about y either side of where Eigen's first
  // angle jumps by pi (its range is [0, pi]): 1 deg, not 180.
  for (float beta : {30.0f, 120.0f}) {
    const Eigen::Matrix3f base =
        (Eigen::AngleAxisf(beta * deg, Eigen::Vector3f::UnitY()) *
         Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitZ()))
            .toRotationMatrix();
    a.linear() = Eigen::AngleAxisf(0.5f * deg, Eigen::Vector3f::UnitX()) * base;
    b.linear() =
        Eigen::AngleAxisf(-0.5f * deg, Eigen::Vector3f::UnitX()) * base;
    const Eigen::Vector3f ea = Eigen::Matrix3f(a.linear()).eulerAngles(0, 1, 2);
    const Eigen::Vector3f eb = Eigen::Matrix3f(b.linear()).eulerAngles(0, 1, 2);
    testing::Figure("beta %.0f: Eigen's first angles %.1f and %.1f deg\n", beta,
                    ea.x() / deg, eb.x() / deg);
    EXPECT_LT(ComputeAxisErrors(a, b).euler.cwiseAbs().maxCoeff(), 1.5f * deg);
  }
}

TEST_F(ChoiLayout, BadFilesAreOneClearError) {
  const fs::path copy = testing::CreateTestDir() / "choi";
  fs::copy(choi_, copy, fs::copy_options::recursive);
  const fs::path motion =
      copy / "ground_truth" / "kitchen_scale_a_regular.motion";
  const fs::path folder = copy / "seq_synth_kitchen_scale_a_regular";
  const std::string text = ReadFileToString(motion);
  {
    const ChoiDataset choi(copy);
    fs::remove(folder / "color0006.png");
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { choi.CheckSequence("kitchen_scale", "a_regular", -1); },
        {"color0006.png", "frame 6 of kitchen_scale/a_regular is missing"}));
    fs::copy_file(folder / "color0007.png", folder / "color0006.png");
    fs::remove(folder / "depth0003.png");
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { choi.CheckSequence("kitchen_scale", "a_regular", -1); },
        {"depth0003.png", "depth frame 3"}));
    fs::copy_file(folder / "depth0004.png", folder / "depth0003.png");
    WriteFileAtomically(motion, text.substr(0, text.find('\n') + 1));
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { choi.CheckSequence("kitchen_scale", "a_regular", -1); },
        {"kitchen_scale_a_regular.motion",
         "holds 1 poses, fewer than the 12"}));
    WriteFileAtomically(motion, "1 0 0 0 0 1 0 0 0 0 1\n");
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { choi.ReadTruth("kitchen_scale", "a_regular"); },
        {"kitchen_scale_a_regular.motion", "12 finite numbers", "line 1"}));
    WriteFileAtomically(motion, "2 0 0 0 0 1 0 0 0 0 1 0.5\n");
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { choi.ReadTruth("kitchen_scale", "a_regular"); },
        {"the rotation on line 1 is not a rotation"}));
    // The dataset as downloaded, point clouds, with a broken one.
    fs::remove_all(folder);
    fs::create_directories(folder);
    for (int i = 0; i < kFrames; ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "cloud%04d.pcd", i);
      WriteFileAtomically(folder / name, "# .PCD v0.7\n");
    }
    WriteFileAtomically(motion, text);
    // Opened again: a dataset finds its point-cloud sequences when opened.
    const ChoiDataset clouds(copy);
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { clouds.CheckSequence("kitchen_scale", "a_regular", -1); },
        {"cloud0000.pcd", "not a PCD file"}));
    // A cloud missing is a missing frame, named before any conversion.
    fs::remove(folder / "cloud0004.pcd");
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { clouds.CheckSequence("kitchen_scale", "a_regular", -1); },
        {"cloud0004.pcd", "frame 4 of kitchen_scale/a_regular is missing"}));
  }
  WriteFileAtomically(copy / "kinetrack_choi.yaml",
                      "%YAML:1.0\ndepth_scale: 0\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ChoiDataset{copy}; }, {"kinetrack_choi.yaml", "depth_scale"}));
  fs::remove(copy / "kinetrack_choi.yaml");
  fs::remove_all(copy / "models");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ChoiDataset{copy}; },
                                             {"no Choi sequence found"}));
  fs::remove_all(copy / "ground_truth");
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { ChoiDataset{copy}; },
                                             {"not a Choi dataset"}));
}

}  // namespace
}  // namespace kinetrack
