// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/tracker/pose_io.h>
#include <kinetrack/tracker/tracker.h>

#include <fstream>
#include <sstream>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;

Transform3fA TruthAt(int frame) {
  const float t = 0.07f * frame;
  return MakePose(0.3f + 0.5f * std::sin(t), -0.4f + 0.7f * std::sin(0.6f * t),
                  0.2f * std::cos(t), 0.04f * std::sin(0.8f * t),
                  0.03f * std::cos(0.5f * t), 0.55f + 0.04f * std::sin(t));
}

// Records an RGB-D sequence of a real textured object over a real photo with
// the project's renderer, in the loader cameras' layout.
void RecordSequence(const fs::path &dir, int n_frames) {
  testing::SyntheticScene scene({"kitchen_scale"}, "building.jpg");
  scene.set_depth_noise(DepthNoiseOptions{});
  for (int frame = 0; frame < n_frames; ++frame) {
    scene.Render({TruthAt(frame)});
    char name[64];
    std::snprintf(name, sizeof(name), "%04d.png", frame);
    WriteImage(dir / "color" / name, scene.color_camera().image());
    WriteImage(dir / "depth" / name, scene.depth_camera().image());
  }
  LoaderCameraOptions color;
  color.load_directory = dir / "color";
  color.intrinsics = testing::RbotIntrinsics();
  color.n_leading_zeros = 4;
  WriteOptionsToMetafile(color, dir / "color_camera.yaml");
  LoaderDepthCamera::Options depth;
  static_cast<LoaderCameraOptions &>(depth) = color;
  depth.load_directory = dir / "depth";
  depth.depth_scale = 0.001f;
  WriteOptionsToMetafile(depth, dir / "depth_camera.yaml");
}

// A complete region + depth tracker over a recorded sequence.
struct TrackingSetup {
  explicit TrackingSetup(const fs::path &sequence, const fs::path &poses_out) {
    color_camera = LoaderColorCamera::FromMetafile(
        "color_camera", sequence / "color_camera.yaml");
    depth_camera = LoaderDepthCamera::FromMetafile(
        "depth_camera", sequence / "depth_camera.yaml");
    Body::Options body_options;
    body_options.geometry_path =
        testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
    body = std::make_unique<Body>("kitchen_scale", body_options);
    region_model = std::make_unique<RegionModel>(
        "region_model", *body,
        testing::CachedModelOptions("kitchen_scale", "region"));
    depth_model = std::make_unique<DepthModel>(
        "depth_model", *body,
        testing::CachedModelOptions("kitchen_scale", "depth"));
    region = std::make_unique<RegionModality>("region", *body, *color_camera,
                                              *region_model);
    depth = std::make_unique<DepthModality>("depth", *body, *depth_camera,
                                            *depth_model);
    link = std::make_unique<Link>(
        "link", body.get(), std::vector<Modality *>{region.get(), depth.get()});
    optimizer = std::make_unique<Optimizer>("optimizer", *link);
    StaticDetector::Options detector_options;
    detector_options.link2world_pose = TruthAt(0);
    detector = std::make_unique<StaticDetector>("detector", *optimizer,
                                                detector_options);
    refiner = std::make_unique<Refiner>(
        "refiner", std::vector<Optimizer *>{optimizer.get()});
    publisher = std::make_unique<JsonPosePublisher>("poses", poses_out);
    TrackerComponents components;
    components.optimizers = {optimizer.get()};
    components.detectors = {detector.get()};
    components.refiners = {refiner.get()};
    components.publishers = {publisher.get()};
    tracker = std::make_unique<Tracker>("tracker", components);
  }
  std::unique_ptr<LoaderColorCamera> color_camera;
  std::unique_ptr<LoaderDepthCamera> depth_camera;
  std::unique_ptr<Body> body;
  std::unique_ptr<RegionModel> region_model;
  std::unique_ptr<DepthModel> depth_model;
  std::unique_ptr<RegionModality> region;
  std::unique_ptr<DepthModality> depth;
  std::unique_ptr<Link> link;
  std::unique_ptr<Optimizer> optimizer;
  std::unique_ptr<StaticDetector> detector;
  std::unique_ptr<Refiner> refiner;
  std::unique_ptr<JsonPosePublisher> publisher;
  std::unique_ptr<Tracker> tracker;
};

std::vector<Transform3fA> ReadPublishedPoses(const fs::path &path) {
  std::vector<Transform3fA> poses;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const size_t start = line.find("\"link2world_pose\": [") + 20;
    std::istringstream numbers(line.substr(start));
    Eigen::Matrix4f m;
    char comma;
    for (int i = 0; i < 16; ++i) {
      numbers >> m(i / 4, i % 4);
      if (i < 15) numbers >> comma;
    }
    poses.push_back(PoseFromMatrix(m));
  }
  return poses;
}

class TrackerProcess : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sequence_ = fs::current_path() / "test_tmp" / "tracker_sequence";
    if (!fs::exists(sequence_ / "depth_camera.yaml"))
      RecordSequence(sequence_, kFrames);
  }
  static constexpr int kFrames = 40;
  static inline fs::path sequence_;
};

TEST_F(TrackerProcess,
       TracksRecordedRgbdSequenceWithinFiveMillimetresAndTwoDegrees) {
  const fs::path dir = testing::CreateTestDir();
  TrackingSetup setup(sequence_, dir / "poses.jsonl");
  const StopReason reason = setup.tracker->RunTrackerProcess(true, true);
  EXPECT_EQ(reason, StopReason::kEndOfSequence);
  const std::vector<Transform3fA> poses =
      ReadPublishedPoses(dir / "poses.jsonl");
  ASSERT_EQ(poses.size(),
            static_cast<size_t>(kFrames));  // one record per cycle
  EXPECT_EQ(setup.publisher->n_records(), kFrames);
  float worst_rotation = 0.0f, worst_translation = 0.0f;
  for (int frame = 0; frame < kFrames; ++frame) {
    worst_rotation = std::max(worst_rotation,
                              RotationDifference(TruthAt(frame), poses[frame]));
    worst_translation = std::max(
        worst_translation, TranslationDifference(TruthAt(frame), poses[frame]));
  }
  testing::Figure("%d frames: worst %.3f deg, %.2f mm\n", kFrames,
                  worst_rotation * 180 / kPi, 1000 * worst_translation);
  EXPECT_LT(worst_rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.005f);
  EXPECT_EQ(setup.tracker->state("optimizer"), TrackingState::kTracking);
  // The last step of the structure, kept as data and in one line.
  const Optimizer &optimizer = *setup.tracker->optimizer("optimizer");
  const OptimizationSummary *summary =
      setup.tracker->last_summary(optimizer);
  ASSERT_NE(summary, nullptr);
  EXPECT_EQ(summary->status, OptimizationStatus::kStepAccepted);
  // The last update of the last frame moves by a small part of this test's
  // accuracy bounds (2 deg, 5 mm): a quarter and two fifths of them, chosen
  // as "converged", not measured (an unconverged last step would be of the
  // frame's motion, several degrees and millimetres).
  EXPECT_LT(summary->max_rotation_step, 0.5f * kPi / 180.0f);
  EXPECT_LT(summary->max_translation_step, 0.002f);
  const std::string brief = setup.tracker->BriefReport();
  EXPECT_NE(brief.find("optimizer: tracking, quality "), std::string::npos)
      << brief;
  EXPECT_NE(brief.find("step accepted: "), std::string::npos) << brief;
}

TEST_F(TrackerProcess, StatesFollowTheApiAndKeys) {
  const fs::path dir = testing::CreateTestDir();
  TrackingSetup setup(sequence_, dir / "poses.jsonl");
  Tracker &tracker = *setup.tracker;
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kIdle);
  tracker.ExecuteDetection();
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kDetecting);
  tracker.RunCycle(0);  // detects, start_tracking_after_detection is off
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kIdle);
  EXPECT_TRUE(tracker.HandleKey('t'));
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kStarting);
  tracker.RunCycle(1);
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kTracking);
  EXPECT_TRUE(tracker.HandleKey('S'));
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kIdle);
  EXPECT_TRUE(tracker.HandleKey('x'));
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kDetecting);
  tracker.RunCycle(2);  // detect, refine, start, track
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kTracking);
  EXPECT_FALSE(tracker.HandleKey('z'));
  EXPECT_TRUE(tracker.HandleKey('q'));
  EXPECT_TRUE(tracker.quit_requested());
  // A new run clears the quit request; it stops at the cycle limit, then at
  // the end of the recorded sequence.
  EXPECT_EQ(tracker.RunTrackerProcess(false, false, {}, 5),
            StopReason::kFrameLimit);
  EXPECT_EQ(tracker.RunTrackerProcess(false, false),
            StopReason::kEndOfSequence);
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { tracker.StartTracking({"optimiser"}); },
      {"no optimizer named 'optimiser'", "did you mean 'optimizer'"}));
}

TEST_F(TrackerProcess,
       DetectionFollowedByRefinementConvergesFromPerturbedPose) {
  const fs::path dir = testing::CreateTestDir();
  TrackingSetup setup(sequence_, dir / "poses.jsonl");
  setup.detector->set_link2world_pose(
      testing::Perturb(TruthAt(0), 6.0f * kPi / 180.0f, 0.015f, 7));
  setup.tracker->ExecuteDetection();
  setup.tracker->RunCycle(0);
  const Transform3fA refined = setup.body->body2world_pose();
  testing::Figure("after refinement: %.3f deg, %.2f mm\n",
                  RotationDifference(TruthAt(0), refined) * 180 / kPi,
                  1000 * TranslationDifference(TruthAt(0), refined));
  EXPECT_TRUE(
      testing::PosesNear(TruthAt(0), refined, 2.0f * kPi / 180.0f, 0.005f));
}

TEST_F(TrackerProcess, SubscriberCommandsTakeEffectInTheNextCycle) {
  const fs::path dir = testing::CreateTestDir();
  TrackingSetup setup(sequence_, dir / "poses.jsonl");
  const fs::path commands = dir / "commands.txt";
  testing::WriteTextFile(commands, "");
  CommandSubscriber subscriber("commands", commands);
  TrackerComponents components = setup.tracker->components();
  components.subscribers = {&subscriber};
  Tracker tracker("tracker", components);
  tracker.RunCycle(0);
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kIdle);
  {
    std::ofstream out(commands, std::ios::app);
    out << "detect_and_start optimizer\n";
  }
  tracker.RunCycle(1);
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kTracking);
  const Transform3fA moved = MakePose(0.1f, 0.2f, 0.3f, 0.0f, 0.0f, 0.9f);
  {
    std::ofstream out(commands, std::ios::app);
    out << "stop\nset_pose link";
    for (int i = 0; i < 16; ++i) out << " " << moved.matrix()(i / 4, i % 4);
    out << "\nbogus command\n";
  }
  tracker.RunCycle(2);
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kIdle);
  EXPECT_TRUE(
      testing::PosesNear(moved, setup.body->body2world_pose(), 1e-5f, 1e-6f));
  EXPECT_EQ(subscriber.n_commands(),
            3);  // the bogus one is skipped with a warning
  {
    std::ofstream out(commands, std::ios::app);
    out << "quit\n";
  }
  EXPECT_EQ(tracker.RunTrackerProcess(false, false), StopReason::kQuit);
}

TEST_F(TrackerProcess, ManualDetectorWithInjectedClicks) {
  const fs::path dir = testing::CreateTestDir();
  TrackingSetup setup(sequence_, dir / "poses.jsonl");
  ManualDetector::Options options;
  const Mesh &mesh = setup.body->mesh();
  for (int i : {0, 50, 300, 700, 1000, 20})
    options.reference_points.push_back(mesh.vertices[i]);
  ManualDetector manual("manual", *setup.optimizer, *setup.color_camera,
                        options);
  std::vector<cv::Point2f> clicks;
  for (const auto &p : options.reference_points) {
    const Eigen::Vector2f pixel =
        setup.color_camera->intrinsics().Project(TruthAt(0) * p);
    clicks.emplace_back(pixel.x() + 0.3f, pixel.y() - 0.2f);  // a careful user
  }
  manual.SetClicks(clicks);
  ASSERT_TRUE(manual.DetectPoses());
  EXPECT_TRUE(testing::PosesNear(TruthAt(0), setup.body->body2world_pose(),
                                 2.0f * kPi / 180.0f, 0.005f));
  ManualDetector::Options too_few;
  too_few.reference_points.resize(3);
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        ManualDetector("m", *setup.optimizer, *setup.color_camera, too_few);
      },
      {"'reference_points'", "at least four"}));
}

TEST(Tracker, RejectsComponentsOfOtherOptimizers) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  Body body("box", options);
  Link link("link", &body, {});
  Optimizer a("a", link), b("b", link);
  StaticDetector detector("detector", b, StaticDetector::Options{});
  TrackerComponents components;
  components.optimizers = {&a};
  components.detectors = {&detector};
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { Tracker("t", components); },
      {"detector 'detector'", "'b'", "does not run"}));
  components.detectors = {};
  components.optimizers = {&a, &a};
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { Tracker("t", components); },
                                             {"listed twice"}));
}

}  // namespace
}  // namespace kinetrack
