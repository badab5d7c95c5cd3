// SPDX-License-Identifier: MIT
// OPT's layout (as M3T's OPT evaluator reads it), written from a synthetic
// RBOT-style dataset and read back: the same camera, frames and truth, the
// same track as the RBOT evaluation of the same frames, OPT's AUC of ADD
// relative to the diameter, and bad files as one clear error.
#include <gtest/gtest.h>
#include <kinetrack/core/error.h>
#include <kinetrack/eval/opt_dataset.h>
#include <kinetrack/eval/rbot_evaluator.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/mesh.h>
#include <unistd.h>

#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

class OptLayout : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::current_path() / "test_tmp" / "opt_layout";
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
    opt_ = root_ / ("opt_" + std::to_string(::getpid()));
    sequences_ = WriteOptDatasetFromRbot(RbotDataset(root_ / "rbot"),
                                         options.variants, opt_);
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(opt_, ignored);
  }
  static constexpr int kFrames = 12;
  static inline fs::path root_, opt_;
  static inline std::vector<std::pair<std::string, std::string>> sequences_;
};

TEST_F(OptLayout, ReadsBackWhatWasWrittenAndOptsCameraByDefault) {
  const RbotDataset rbot(root_ / "rbot");
  const OptDataset opt(opt_);
  ASSERT_EQ(sequences_.size(), 1u);
  EXPECT_EQ(sequences_[0].second, "a_regular_b");
  EXPECT_EQ(opt.objects(), std::vector<std::string>{"kitchen_scale"});
  EXPECT_EQ(opt.variants(), std::vector<std::string>{"a_regular_b"});
  EXPECT_EQ(OptDataset::SequenceName("kitchen_scale", "tr_1_b"), "ki_tr_1_b");
  EXPECT_TRUE(opt.HasSequence("kitchen_scale", "a_regular_b"));
  EXPECT_FALSE(opt.HasSequence("kitchen_scale", "tr_1_b"));
  EXPECT_EQ(opt.FramePath("kitchen_scale", "a_regular_b", 0).filename(),
            "0001.png");
  EXPECT_EQ(opt.CountFrames("kitchen_scale", "a_regular_b"), kFrames);
  EXPECT_EQ(ReadFileToString(opt.FramePath("kitchen_scale", "a_regular_b", 4)),
            ReadFileToString(rbot.FramePath("kitchen_scale", "a_regular", 4)));
  const Intrinsics k = opt.SequenceIntrinsics("kitchen_scale", "a_regular_b");
  EXPECT_EQ(k.f_u, rbot.info().intrinsics.f_u);
  EXPECT_EQ(k.pp_y, rbot.info().intrinsics.pp_y);
  EXPECT_FLOAT_EQ(opt.SequenceDepthScale("kitchen_scale", "a_regular_b"),
                  rbot.info().depth_scale);
  EXPECT_TRUE(opt.SequenceDepth2ColorPose("kitchen_scale", "a_regular_b")
                  .isApprox(Transform3fA::Identity()));
  const auto truth = opt.ReadTruth("kitchen_scale", "a_regular_b");
  const auto written = rbot.ReadFirstPoses("kitchen_scale");
  ASSERT_EQ(truth.size(), static_cast<size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i)
    EXPECT_LT((truth[i].matrix() - written[i].matrix()).cwiseAbs().maxCoeff(),
              1e-6f);
  // The mesh in metres, its diameter the largest vertex distance.
  const Mesh mm = ReadMesh(rbot.MeshPath("kitchen_scale"));
  const Mesh m = ReadMesh(opt.MeshPath("kitchen_scale"));
  EXPECT_NEAR(m.Bounds().sizes().norm(), 0.001f * mm.Bounds().sizes().norm(),
              1e-6f);
  const float diameter = opt.ObjectDiameter("kitchen_scale");
  EXPECT_LE(diameter, m.Bounds().sizes().norm() + 1e-6f);
  EXPECT_GE(diameter, m.Bounds().sizes().maxCoeff());
  EXPECT_STREQ(OpenEvaluationDataset(opt_)->format(), "opt");

  // Without kinetrack_opt.yaml: OPT's camera, the depth camera 5 cm to the
  // side (its calibration, as M3T states it).
  const fs::path bare = testing::CreateTestDir() / "opt";
  fs::create_directories(bare / "Model3D" / "soda");
  fs::copy_file(opt.MeshPath("kitchen_scale"),
                bare / "Model3D" / "soda" / "soda.obj");
  fs::create_directories(bare / "3D" / "so_tr_1_b" / "color");
  const OptDataset real(bare);
  EXPECT_EQ(real.variants(), std::vector<std::string>{"tr_1_b"});
  const Intrinsics o = real.SequenceIntrinsics("soda", "tr_1_b");
  EXPECT_FLOAT_EQ(o.f_u, 1060.197f);
  EXPECT_EQ(o.width, 1920);
  EXPECT_NEAR(real.SequenceDepth2ColorPose("soda", "tr_1_b").translation().x(),
              -0.0525f, 1e-4f);
}

TEST_F(OptLayout, TracksAsTheRbotEvaluationAndScoresOptsAuc) {
  EvaluationOptions options =
      EvaluationOptions::Tuned(EvaluatedModalities::kRegion);
  options.region_model.n_divides = 2;
  options.region_model.image_size = 600;
  options.reset_on_failure = false;
  options.model_directory = root_ / "rbot_models";
  const EvaluationResult a = EvaluateRbot(
      RbotDataset(root_ / "rbot"), {"kitchen_scale"}, {"a_regular"}, options);
  options.model_directory = root_ / "opt_models";
  const OptDataset opt(opt_);
  const EvaluationResult b =
      EvaluateRbot(opt, {"kitchen_scale"}, {"a_regular_b"}, options);
  ASSERT_EQ(a.sequences.size(), 1u);
  ASSERT_EQ(b.sequences.size(), 1u);
  ASSERT_EQ(a.sequences[0].frames.size(), b.sequences[0].frames.size());
  float worst = 0.0f;
  for (size_t i = 0; i < a.sequences[0].frames.size(); ++i)
    worst =
        std::max(worst, std::abs(a.sequences[0].frames[i].error.translation -
                                 b.sequences[0].frames[i].error.translation));
  EXPECT_LT(worst, 1e-5f);
  testing::Figure("OPT vs RBOT: worst %.2g m", worst);
  EXPECT_FLOAT_EQ(b.sequences[0].diameter, opt.ObjectDiameter("kitchen_scale"));
  // OPT's AUC: the area of ADD / diameter up to 0.2, near its maximum
  // for a track within millimetres.
  const auto rows = SummarizeAverageDistances(b, 0.2f, true);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_GT(rows[0].add_auc, 0.9f);
  EXPECT_TRUE(SummarizeAverageDistances(a, 0.2f, true).empty());
  EXPECT_NE(FormatAverageDistanceTable(rows, 0.2f, true).find("OPT's AUC"),
            std::string::npos);
}

TEST_F(OptLayout, BadFilesAreOneClearError) {
  const auto expect_error = [](const std::function<void()> &f,
                               std::initializer_list<std::string> parts) {
    EXPECT_TRUE(testing::ThrowsErrorContaining(f, parts));
  };
  const fs::path copy = testing::CreateTestDir() / "opt";
  fs::copy(opt_, copy, fs::copy_options::recursive);
  const fs::path poses = copy / "3D" / "poses" / "ki_a_regular_b.txt";
  const std::string text = ReadFileToString(poses);
  {
    const OptDataset opt(copy);
    fs::remove(copy / "3D" / "ki_a_regular_b" / "color" / "0007.png");
    expect_error(
        [&] { opt.CheckSequence("kitchen_scale", "a_regular_b", -1); },
        {"0007.png", "frame 7 of kitchen_scale/a_regular_b is missing"});
    // Fewer poses than frames.
    fs::copy_file(copy / "3D" / "ki_a_regular_b" / "color" / "0008.png",
                  copy / "3D" / "ki_a_regular_b" / "color" / "0007.png");
    WriteFileAtomically(poses, text.substr(0, text.find('\n') + 1));
    expect_error([&] { opt.CheckSequence("kitchen_scale", "a_regular_b", -1); },
                 {"ki_a_regular_b.txt", "holds 1 poses, fewer than the 12"});
    WriteFileAtomically(poses, "1 0 0 0 1 0 0 0 1 0 0\n");
    expect_error([&] { opt.ReadTruth("kitchen_scale", "a_regular_b"); },
                 {"ki_a_regular_b.txt", "12 finite numbers", "line 1"});
    WriteFileAtomically(poses, "2 0 0 0 1 0 0 0 1 0 0 0.5\n");
    expect_error([&] { opt.ReadTruth("kitchen_scale", "a_regular_b"); },
                 {"the rotation on line 1 is not a rotation"});
  }
  fs::remove_all(copy / "3D");
  expect_error([&] { OptDataset{copy}; }, {"not an OPT dataset"});
}

}  // namespace
}  // namespace kinetrack
