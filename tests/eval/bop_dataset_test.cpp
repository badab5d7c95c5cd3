// SPDX-License-Identifier: MIT
// BOP's layout, written from a synthetic RBOT-style dataset and read back:
// what the reader returns is exactly what was written, an evaluation of the
// BOP copy tracks exactly as the RBOT evaluation of the same frames, and
// bad files are one clear error naming the file and key.
#include <gtest/gtest.h>
#include <kinetrack/core/error.h>
#include <kinetrack/eval/bop_dataset.h>
#include <kinetrack/eval/evaluation_settings.h>
#include <kinetrack/eval/rbot_evaluator.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/mesh.h>
#include <unistd.h>

#include <fstream>
#include <regex>

#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

class BopLayout : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::current_path() / "test_tmp" / "bop_layout";
    SynthOptions options;
    options.objects_directory = testing::ObjectsDir();
    options.objects = {"kitchen_scale"};
    options.variants = {"a_regular", "d_occlusion"};
    options.n_frames = kFrames;
    options.supersampling = 1;
    // Cached between runs; CTest's parallel processes build it in turn.
    testing::WithFileLock(root_ / "rbot", [&] {
      GenerateRbotStyleDataset(options, root_ / "rbot");
    });
    // CTest runs each case in a process of its own, in parallel: each
    // process writes its own BOP copy (the writer replaces scene folders).
    bop_ = root_ / ("bop_" + std::to_string(::getpid()));
    scenes_ = WriteBopDatasetFromRbot(RbotDataset(root_ / "rbot"),
                                      options.variants, bop_);
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(bop_, ignored);
  }
  static EvaluationOptions Options() {
    EvaluationOptions options =
        EvaluationOptions::Tuned(EvaluatedModalities::kRegionAndDepth);
    for (ModelOptions *model : {&options.region_model, &options.depth_model}) {
      model->n_divides = 2;
      model->image_size = 600;
    }
    options.reset_on_failure = false;
    return options;
  }
  // A copy of the BOP dataset to break.
  static fs::path Copy() {
    const fs::path copy = testing::CreateTestDir() / "bop";
    fs::copy(bop_, copy, fs::copy_options::recursive);
    return copy;
  }
  static void Replace(const fs::path &file, const std::string &from,
                      const std::string &to) {
    std::string text = ReadFileToString(file);
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    WriteFileAtomically(file, text);
  }
  static constexpr int kFrames = 12;
  static inline fs::path root_, bop_;
  static inline std::vector<std::string> scenes_;
};

TEST_F(BopLayout, ReadsBackExactlyWhatWasWritten) {
  const RbotDataset rbot(root_ / "rbot");
  const BopDataset bop(bop_);
  EXPECT_STREQ(bop.format(), "bop");
  EXPECT_EQ(scenes_, (std::vector<std::string>{"000001", "000002"}));
  EXPECT_EQ(bop.variants(), scenes_);
  // The object, then the occluder of d_occlusion.
  EXPECT_EQ(bop.objects(),
            (std::vector<std::string>{"obj_000001", "obj_000002"}));
  EXPECT_TRUE(bop.HasSequence("obj_000001", "000001"));
  EXPECT_TRUE(bop.HasSequence("obj_000001", "000002"));
  EXPECT_FALSE(bop.HasSequence("obj_000002", "000001"));
  EXPECT_TRUE(bop.HasSequence("obj_000002", "000002"));
  EXPECT_FALSE(bop.ResetsOnFailure());
  EXPECT_TRUE(bop.ScoresAverageDistances());
  EXPECT_FALSE(bop.IsSymmetric("obj_000001"));

  for (int v = 0; v < 2; ++v) {
    const std::string variant = v == 0 ? "a_regular" : "d_occlusion";
    const std::string &scene = scenes_[v];
    const Intrinsics a = rbot.SequenceIntrinsics("kitchen_scale", variant);
    const Intrinsics b = bop.SequenceIntrinsics("obj_000001", scene);
    EXPECT_EQ(a.f_u, b.f_u);
    EXPECT_EQ(a.f_v, b.f_v);
    EXPECT_EQ(a.pp_x, b.pp_x);
    EXPECT_EQ(a.pp_y, b.pp_y);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_FLOAT_EQ(bop.SequenceDepthScale("obj_000001", scene),
                    rbot.SequenceDepthScale("kitchen_scale", variant));
    ASSERT_EQ(bop.CountFrames("obj_000001", scene), kFrames);
    // Image ids start at 1, as in YCB-Video; frame i is image i + 1.
    EXPECT_EQ(bop.FramePath("obj_000001", scene, 0).filename(), "000001.png");
    EXPECT_EQ(ReadFileToString(bop.FramePath("obj_000001", scene, 5)),
              ReadFileToString(rbot.FramePath("kitchen_scale", variant, 5)));
    EXPECT_EQ(ReadFileToString(bop.DepthPath("obj_000001", scene, 7)),
              ReadFileToString(rbot.DepthPath("kitchen_scale", variant, 7)));
    const auto written = rbot.ReadFirstPoses("kitchen_scale");
    const auto read = bop.ReadTruth("obj_000001", scene);
    ASSERT_EQ(read.size(), static_cast<size_t>(kFrames));
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_LT((read[i].matrix() - written[i].matrix()).cwiseAbs().maxCoeff(),
                1e-6f)
          << "frame " << i;
    }
    EXPECT_NO_THROW(bop.CheckSequence("obj_000001", scene, -1));
  }
  const auto occluder = rbot.ReadSecondPoses("kitchen_scale");
  const auto occluder_read = bop.ReadTruth("obj_000002", "000002");
  EXPECT_LT(
      (occluder_read[3].matrix() - occluder[3].matrix()).cwiseAbs().maxCoeff(),
      1e-6f);
  // The PLY model in mm is the OBJ's geometry.
  const Mesh obj = ReadMesh(rbot.MeshPath("kitchen_scale"));
  const Mesh ply = ReadMesh(bop.MeshPath("obj_000001"));
  EXPECT_EQ(ply.triangles.size(), obj.triangles.size());
  EXPECT_NEAR(ply.Bounds().sizes().norm(), obj.Bounds().sizes().norm(), 1e-3f);
  // The diameter in models_info.json is the mesh's largest vertex distance.
  const float diameter = bop.object("obj_000001").diameter;
  EXPECT_GT(diameter, 0.0f);
  EXPECT_LE(diameter, 0.001f * obj.Bounds().sizes().norm() + 1e-6f);
  EXPECT_GE(diameter, 0.001f * obj.Bounds().sizes().maxCoeff());
  // Opened from the split folder, and by the auto-detecting opener.
  EXPECT_EQ(BopDataset(bop_ / "test").variants(), scenes_);
  EXPECT_STREQ(OpenEvaluationDataset(bop_)->format(), "bop");
  EXPECT_STREQ(OpenEvaluationDataset(root_ / "rbot")->format(), "rbot");
}

TEST_F(BopLayout, TracksExactlyAsTheRbotEvaluationOfTheSameFrames) {
  const RbotDataset rbot(root_ / "rbot");
  const BopDataset bop(bop_);
  EvaluationOptions options = Options();
  options.modalities = EvaluatedModalities::kRegion;
  options.model_directory = root_ / "rbot_models";
  const EvaluationResult a =
      EvaluateRbot(rbot, {"kitchen_scale"}, {"a_regular"}, options);
  options.model_directory = root_ / "bop_models";
  const EvaluationResult b =
      EvaluateRbot(bop, {"obj_000001"}, {"000001"}, options);
  ASSERT_EQ(a.sequences.size(), 1u);
  ASSERT_EQ(b.sequences.size(), 1u);
  const SequenceResult &sa = a.sequences[0], &sb = b.sequences[0];
  ASSERT_EQ(sa.frames.size(), sb.frames.size());
  float worst_translation = 0.0f, worst_rotation = 0.0f;
  for (size_t i = 0; i < sa.frames.size(); ++i) {
    worst_translation =
        std::max(worst_translation, std::abs(sa.frames[i].error.translation -
                                             sb.frames[i].error.translation));
    worst_rotation = std::max(
        worst_rotation,
        std::abs(sa.frames[i].error.rotation - sb.frames[i].error.rotation));
    // ADD is scored on BOP only; it is at least the origin's offset less
    // the rotation's share, and small where tracking succeeds.
    EXPECT_LT(sa.frames[i].add, 0.0f);
    EXPECT_GE(sb.frames[i].add, 0.0f);
    EXPECT_LE(sb.frames[i].add_s, sb.frames[i].add + 1e-6f);
  }
  // Region only (its models come from silhouettes, which the PLY's
  // triangles render exactly as the OBJ's): the same track to float
  // rounding of the ground truth written as text (measured 2.3e-7).
  EXPECT_LT(worst_translation, 1e-5f);
  EXPECT_LT(worst_rotation, 1e-5f);
  testing::Figure("BOP vs RBOT: worst %.2g m, %.2g rad", worst_translation,
                  worst_rotation);
  EXPECT_GE(sb.success_rate(), 0.9);
  const std::vector<AverageDistanceSummary> auc =
      SummarizeAverageDistances(b, 0.1f);
  ASSERT_EQ(auc.size(), 2u);
  EXPECT_EQ(auc[0].object, "obj_000001");
  EXPECT_EQ(auc[1].object, "all");
  EXPECT_EQ(auc[0].n_frames, kFrames - 1);
  // Errors of a few millimetres: ADD's area up to 10 cm is above 90%.
  EXPECT_GT(auc[0].add_auc, 0.9f);
  EXPECT_GE(auc[0].add_s_auc, auc[0].add_auc);
  EXPECT_FLOAT_EQ(auc[0].add_or_add_s_auc, auc[0].add_auc);
  EXPECT_TRUE(SummarizeAverageDistances(a, 0.1f).empty());

  // With depth, the depth scale and the registered depth images as read:
  // the track stays within millimetres of the truth. (Not compared with
  // RBOT's frame by frame: Assimp merges the PLY's vertices, so its vertex
  // normals, which the depth model uses, differ from the OBJ's.)
  options.modalities = EvaluatedModalities::kRegionAndDepth;
  const EvaluationResult c =
      EvaluateRbot(bop, {"obj_000001"}, {"000002"}, options);
  ASSERT_EQ(c.sequences.size(), 1u);
  float worst_depth = 0.0f;
  for (const FrameResult &f : c.sequences[0].frames)
    worst_depth = std::max(worst_depth, f.error.translation);
  EXPECT_LT(worst_depth, 0.01f);
  EXPECT_DOUBLE_EQ(c.sequences[0].success_rate(), 1.0);
  EXPECT_GT(SummarizeAverageDistances(c, 0.1f).front().add_auc, 0.95f);

  // BOP's results CSV: the start (the truth) and every tracked image.
  const std::vector<BopResultRow> rows = BopResultRows(bop, b);
  ASSERT_EQ(rows.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(rows[0].scene_id, 1);
  EXPECT_EQ(rows[0].im_id, 1);
  EXPECT_EQ(rows[0].obj_id, 1);
  EXPECT_EQ(rows[5].im_id, 6);
  EXPECT_TRUE(rows[5].body2camera_pose.isApprox(sb.frames[4].body2camera_pose));
  const fs::path csv = testing::CreateTestDir() / "results.csv";
  WriteBopResultsCsv(csv, rows);
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header, "scene_id,im_id,obj_id,score,R,t,time");
  std::getline(in, line);
  EXPECT_TRUE(std::regex_match(
      line, std::regex("1,1,1,1,(-?[0-9.e-]+ ){8}-?[0-9.e-]+,(-?[0-9.]+ ){2}"
                       "-?[0-9.]+,-1.000000")))
      << line;

  // A part keeps ADD, ADD-S and the poses through its text form.
  EvaluationPart part;
  part.result = b;
  const EvaluationPart back =
      ParseEvaluationPart(SerializeEvaluationPart(part), "part");
  const FrameResult &f = back.result.sequences[0].frames[3];
  EXPECT_EQ(f.add, sb.frames[3].add);
  EXPECT_EQ(f.add_s, sb.frames[3].add_s);
  EXPECT_EQ(f.body2camera_pose.matrix(),
            sb.frames[3].body2camera_pose.matrix());
}

TEST_F(BopLayout, AnEvaluationCoversTheObjectsOfEachScene) {
  const BopDataset bop(bop_);
  std::vector<std::string> objects, variants;
  ResolveObjectsAndVariants(bop, &objects, &variants);
  const auto sequences = EvaluationSequences(bop, objects, variants);
  EXPECT_EQ(sequences, (std::vector<std::pair<std::string, std::string>>{
                           {"obj_000001", "000001"},
                           {"obj_000001", "000002"},
                           {"obj_000002", "000002"}}));
  EXPECT_THROW(EvaluationSequences(bop, {"obj_000002"}, {"000001"}), Error);
  std::vector<std::string> unknown = {"obj_000009"};
  EXPECT_THROW(ResolveObjectsAndVariants(bop, &unknown, &variants), Error);

  // Two instances of one object (as in T-LESS): the k-th entry of the
  // object in each image is its k-th instance, a sequence of its own that
  // shares the object's mesh and models.
  const fs::path copy = testing::CreateTestDir() / "bop";
  fs::copy(bop_, copy, fs::copy_options::recursive);
  const fs::path gt = copy / "test" / "000001" / "scene_gt.json";
  std::string text = ReadFileToString(gt);
  // Each image's list [entry] becomes [entry, entry shifted by 10 cm in x].
  std::string doubled;
  size_t at = 0;
  while (true) {
    const size_t open = text.find(": [{", at);
    if (open == std::string::npos) break;
    const size_t close = text.find("}]", open);
    std::string entry = text.substr(open + 3, close - open - 2);
    const size_t t = entry.find("\"cam_t_m2c\": [") + 14;
    std::string second = entry;  // the same pose, 10 cm further in x
    const size_t comma = second.find(',', t);
    const double x = std::stod(second.substr(t, comma - t));
    second =
        second.substr(0, t) + std::to_string(x + 100.0) + second.substr(comma);
    doubled += text.substr(at, open + 3 - at) + entry + ", " + second;
    at = close + 1;
  }
  doubled += text.substr(at);
  WriteFileAtomically(gt, doubled);
  const BopDataset two(copy);
  EXPECT_EQ(two.SequenceObjects("obj_000001", "000001"),
            (std::vector<std::string>{"obj_000001", "obj_000001#2"}));
  EXPECT_EQ(two.MeshPath("obj_000001#2"), two.MeshPath("obj_000001"));
  EXPECT_EQ(two.ModelName("obj_000001#2"), "obj_000001");
  const auto first = two.ReadTruth("obj_000001", "000001");
  const auto second = two.ReadTruth("obj_000001#2", "000001");
  ASSERT_EQ(second.size(), first.size());
  EXPECT_NEAR(second[3].translation().x() - first[3].translation().x(), 0.1f,
              1e-5f);
  EXPECT_NO_THROW(two.CheckSequence("obj_000001#2", "000001", -1));
  EXPECT_EQ(EvaluationSequences(two, {"obj_000001"}, {"000001"}).size(), 2u);
  // Both are evaluated, with one model cache for the object. (The second
  // instance is a phantom beside the rendered object: only that it runs
  // and is scored is checked.)
  EvaluationOptions options = Options();
  options.modalities = EvaluatedModalities::kRegion;
  options.max_frames = 4;
  options.model_directory = copy / "models_cache";
  const EvaluationResult result =
      EvaluateRbot(two, {"obj_000001"}, {"000001"}, options);
  ASSERT_EQ(result.sequences.size(), 2u);
  EXPECT_EQ(result.sequences[1].object, "obj_000001#2");
  EXPECT_EQ(result.sequences[1].frames.size(), 3u);
  EXPECT_GE(result.sequences[1].frames[0].add, 0.0f);
  int n_caches = 0;
  for (const auto &entry : fs::directory_iterator(copy / "models_cache"))
    n_caches += entry.path().extension() == ".bin";
  EXPECT_EQ(n_caches, 1);
  EXPECT_EQ(BopResultRows(two, result).back().obj_id, 1);
}

TEST_F(BopLayout, BadFilesAreOneClearErrorNamingTheFileAndKey) {
  auto expect_error = [](const std::function<void()> &f,
                         const std::vector<std::string> &parts) {
    try {
      f();
      ADD_FAILURE() << "no error";
    } catch (const Error &error) {
      for (const std::string &part : parts)
        EXPECT_NE(std::string(error.what()).find(part), std::string::npos)
            << error.what() << " lacks " << part;
    }
  };
  {  // an image missing in the middle of a scene
    const fs::path copy = Copy();
    fs::remove(copy / "test" / "000001" / "rgb" / "000005.png");
    const BopDataset bop(copy);
    expect_error([&] { bop.CheckSequence("obj_000001", "000001", -1); },
                 {"000005.png", "image 5 of scene 000001 is missing"});
  }
  {  // ground truth for an object models_info.json does not list
    const fs::path copy = Copy();
    Replace(copy / "test" / "000001" / "scene_gt.json", "\"obj_id\": 1}",
            "\"obj_id\": 7}");
    expect_error([&] { BopDataset{copy}; },
                 {"scene_gt.json", "1[0].obj_id", "object 7 is not in"});
  }
  {  // a depth scale of 0
    const fs::path copy = Copy();
    Replace(copy / "test" / "000002" / "scene_camera.json",
            "\"depth_scale\": 1}", "\"depth_scale\": 0}");
    expect_error([&] { BopDataset{copy}; },
                 {"scene_camera.json", "1.depth_scale", "must be > 0"});
  }
  {  // a rotation that is not one
    const fs::path copy = Copy();
    const fs::path gt = copy / "test" / "000001" / "scene_gt.json";
    std::string text = ReadFileToString(gt);
    text = std::regex_replace(text, std::regex("\"cam_R_m2c\": \\[[-0-9.e]+"),
                              "\"cam_R_m2c\": [3",
                              std::regex_constants::format_first_only);
    WriteFileAtomically(gt, text);
    expect_error([&] { BopDataset{copy}; },
                 {"scene_gt.json", "1[0].cam_R_m2c", "not a rotation"});
  }
  {  // an object left out of one image's ground truth
    const fs::path copy = Copy();
    const fs::path gt = copy / "test" / "000001" / "scene_gt.json";
    std::string text = ReadFileToString(gt);
    text = std::regex_replace(text, std::regex("\n \"4\": \\[[^\n]*"),
                              "\n \"4\": [],");
    WriteFileAtomically(gt, text);
    const BopDataset bop(copy);
    expect_error([&] { bop.CheckSequence("obj_000001", "000001", -1); },
                 {"scene_gt.json", "no ground truth in image 4"});
  }
  {  // a camera that changes within the scene
    const fs::path copy = Copy();
    Replace(copy / "test" / "000001" / "scene_camera.json",
            "\"3\": {\"cam_K\": [", "\"3\": {\"cam_K\": [1");
    expect_error([&] { BopDataset{copy}; },
                 {"scene_camera.json", "camera changes within the scene"});
  }
  {  // not JSON, and no models_info.json
    const fs::path copy = Copy();
    WriteFileAtomically(copy / "test" / "000002" / "scene_gt.json",
                        "{\"1\": [");
    expect_error([&] { BopDataset{copy}; },
                 {"000002/scene_gt.json", "could not parse the file as JSON"});
    fs::remove(copy / "models" / "models_info.json");
    expect_error([&] { BopDataset{copy}; }, {"not a BOP dataset"});
  }
  expect_error([&] { OpenEvaluationDataset(root_ / "rbot", "bop"); },
               {"not a BOP dataset"});
  expect_error([&] { OpenEvaluationDataset(root_ / "rbot", "xyz"); },
               {"unknown dataset format 'xyz'"});
}

}  // namespace
}  // namespace kinetrack
