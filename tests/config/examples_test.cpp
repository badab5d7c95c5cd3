// SPDX-License-Identifier: MIT
// Every configuration in examples/configs/ is generated unchanged and tracks
// a sequence the project renders for it (real meshes over real photos),
// against the ground truth. The single-body example is also compared with the
// same tracker wired by hand in C++.
#include <gtest/gtest.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/model/region_model.h>
#include <kinetrack/render/renderer_geometry.h>
#include <kinetrack/render/synthetic_view.h>
#include <kinetrack/tracker/detector.h>
#include <kinetrack/tracker/tracker.h>

#include <cstdio>
#include <functional>
#include <map>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace fs = std::filesystem;

namespace kinetrack {
namespace {

constexpr int kFrames = 40;
const fs::path kExamples =
    fs::path(KINETRACK_SOURCE_DIR) / "examples" / "configs";

Transform3fA Translation(float x, float y, float z) {
  Transform3fA pose = Transform3fA::Identity();
  pose.translation() << x, y, z;
  return pose;
}

Transform3fA RotationZ(float angle) {
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(Eigen::Vector3f(0.0f, 0.0f, angle));
  return pose;
}

Transform3fA ReadPose(const fs::path &metafile, const std::string &key) {
  MetafileReader reader(metafile);
  Transform3fA pose = Transform3fA::Identity();
  EXPECT_TRUE(reader.Read(key, &pose)) << metafile << " " << key;
  return pose;
}

// A smooth motion from `start`: a slow turn about `axis` (body frame) and a
// drift of a few centimetres.
Transform3fA Moving(const Transform3fA &start, int frame,
                    const Eigen::Vector3f &axis, float phase = 0.0f) {
  const float t = static_cast<float>(frame);
  Transform3fA pose = start;
  pose.linear() =
      start.linear() * ExpSO3(Eigen::Vector3f(axis.normalized() * 0.012f * t));
  pose.translation() += Eigen::Vector3f(
      0.025f * std::sin(t / 14.0f + phase) - 0.025f * std::sin(phase),
      0.015f * std::sin(t / 19.0f), 0.03f * std::sin(t / 23.0f));
  return pose;
}

struct CameraSpec {
  std::string directory;  ///< under sequence/
  Transform3fA camera2world_pose = Transform3fA::Identity();
  bool depth = false;
};

struct Scene {
  std::vector<std::string> objects;  ///< object per body (meshes)
  std::vector<std::string> tracked;  ///< body names in the config, same order
  int n_untracked = 0;               ///< last bodies only rendered
  std::vector<CameraSpec> cameras;
  std::function<std::vector<Transform3fA>(int)> truth;  ///< per body
};

// Copies the example next to a data/objects link, so that its relative
// paths (../../../data/objects) resolve, and renders its sequence.
fs::path PrepareExample(const std::string &name, const Scene &scene) {
  const fs::path root = fs::current_path() / "test_tmp" / "examples";
  const fs::path dir = root / "examples" / "configs" / name;
  fs::create_directories(root / "data");
  if (!fs::exists(root / "data" / "objects"))
    fs::create_directory_symlink(testing::ObjectsDir(),
                                 root / "data" / "objects");
  fs::remove_all(dir / "sequence");
  fs::create_directories(dir);
  for (const auto &entry : fs::directory_iterator(kExamples / name))
    fs::copy_file(entry.path(), dir / entry.path().filename(),
                  fs::copy_options::overwrite_existing);

  std::vector<std::unique_ptr<Body>> bodies;
  RendererGeometry geometry("render");
  for (const std::string &object : scene.objects) {
    Body::Options options;
    options.geometry_path = testing::ObjectMesh(object);
    bodies.push_back(std::make_unique<Body>(
        object + std::to_string(bodies.size()), options, true));
    geometry.AddBody(*bodies.back());
  }
  SyntheticViewOptions view_options;
  view_options.supersampling = 2;
  SyntheticViewRenderer renderer(geometry, RbotIntrinsics(), view_options);
  const cv::Mat background = testing::BackgroundPhoto("home.jpg");
  for (int frame = 0; frame < kFrames; ++frame) {
    const std::vector<Transform3fA> poses = scene.truth(frame);
    for (size_t i = 0; i < bodies.size(); ++i)
      bodies[i]->set_body2world_pose(poses[i]);
    for (size_t c = 0; c < scene.cameras.size(); ++c) {
      const CameraSpec &camera = scene.cameras[c];
      cv::Mat color, depth;
      renderer.Render(camera.camera2world_pose, background, &color,
                      camera.depth ? &depth : nullptr);
      char file[32];
      std::snprintf(file, sizeof(file), "%04d.png", frame);
      const fs::path path = dir / "sequence" / camera.directory / file;
      if (camera.depth)
        WriteImage(path, SimulateDepthSensor(depth, DepthNoiseOptions{},
                                             frame * 7 + static_cast<int>(c)));
      else
        WriteImage(path, color);
    }
  }
  return dir;
}

struct Accuracy {
  float max_translation = 0.0f, max_rotation = 0.0f;
  float mean_translation = 0.0f, mean_rotation = 0.0f;
};

// Generates the example's tracker and tracks every frame.
std::map<std::string, Accuracy> TrackExample(
    const fs::path &dir, const Scene &scene,
    std::function<void(ConfiguredTracker &, int)> per_frame = {}) {
  GeneratorOptions options;
  options.headless = true;
  auto configured = GenerateConfiguredTracker(dir / "tracker.yaml", options);
  Tracker &tracker = configured->tracker();
  tracker.ExecuteDetectionAndStartTracking();
  std::map<std::string, Accuracy> accuracy;
  for (int frame = 0; frame < kFrames; ++frame) {
    const CycleReport report = tracker.RunCycle(frame);
    EXPECT_TRUE(report.images_available) << "frame " << frame;
    const std::vector<Transform3fA> truth = scene.truth(frame);
    for (size_t i = 0; i < scene.tracked.size(); ++i) {
      const Body *body = configured->body(scene.tracked[i]);
      const PoseError e = ComputePoseError(body->body2world_pose(), truth[i]);
      Accuracy &a = accuracy[scene.tracked[i]];
      a.max_translation = std::max(a.max_translation, e.translation);
      a.max_rotation = std::max(a.max_rotation, e.rotation);
      a.mean_translation += e.translation / kFrames;
      a.mean_rotation += e.rotation / kFrames;
    }
    if (per_frame) per_frame(*configured, frame);
  }
  for (const auto &[name, a] : accuracy)
    testing::Figure(
        "%-40s %-14s mean %.2f mm %.2f deg, worst %.2f mm %.2f deg\n",
        dir.filename().c_str(), name.c_str(), 1000 * a.mean_translation,
        a.mean_rotation * 57.3f, 1000 * a.max_translation,
        a.max_rotation * 57.3f);
  return accuracy;
}

void ExpectAccurate(const std::map<std::string, Accuracy> &accuracy,
                    float max_translation = 0.01f, float max_rotation = 0.05f) {
  for (const auto &[name, a] : accuracy) {
    EXPECT_LT(a.max_translation, max_translation) << name;
    EXPECT_LT(a.max_rotation, max_rotation) << name;
    EXPECT_LT(a.mean_translation, 0.4f * max_translation) << name;
    EXPECT_LT(a.mean_rotation, 0.4f * max_rotation) << name;
  }
}

// One body starting at the example's detector pose and turning about
// `axis`, seen by one color camera.
Scene SingleBodyScene(const std::string &name,
                      const std::string &object = "kitchen_scale",
                      const Eigen::Vector3f &axis = {0.3f, 1.0f, 0.2f}) {
  Scene scene;
  scene.objects = {object};
  scene.tracked = {object};
  scene.cameras = {{"color"}};
  const Transform3fA start =
      ReadPose(kExamples / name / "detector.yaml", "link2world_pose");
  scene.truth = [start, axis](int frame) {
    return std::vector<Transform3fA>{Moving(start, frame, axis)};
  };
  return scene;
}

TEST(Examples, SingleBodyRegionMatchesTheHandWiredTracker) {
  const Scene scene = SingleBodyScene("single_body_region");
  const fs::path dir = PrepareExample("single_body_region", scene);
  const auto accuracy = TrackExample(dir, scene);
  ExpectAccurate(accuracy);

  // The same tracker wired in C++ (the config's options and defaults).
  auto camera = LoaderColorCamera::FromMetafile("color_camera",
                                                dir / "color_camera.yaml");
  auto body = Body::FromMetafile("kitchen_scale", dir / "kitchen_scale.yaml");
  auto model = RegionModel::FromMetafile("region_model",
                                         dir / "region_model.yaml", *body);
  RegionModality region("region_modality", *body, *camera, *model);
  Link link("link", body.get(), {&region});
  Optimizer optimizer("optimizer", link);
  StaticDetector::Options detector_options;
  detector_options.link2world_pose =
      ReadPose(dir / "detector.yaml", "link2world_pose");
  StaticDetector detector("detector", optimizer, detector_options);
  TrackerComponents components;
  components.optimizers = {&optimizer};
  components.detectors = {&detector};
  Tracker tracker("tracker", components);
  tracker.ExecuteDetectionAndStartTracking();
  Accuracy hand;
  for (int frame = 0; frame < kFrames; ++frame) {
    tracker.RunCycle(frame);
    const PoseError e =
        ComputePoseError(body->body2world_pose(), scene.truth(frame)[0]);
    hand.mean_translation += e.translation / kFrames;
    hand.mean_rotation += e.rotation / kFrames;
  }
  const Accuracy &configured = accuracy.at("kitchen_scale");
  EXPECT_NEAR(configured.mean_translation, hand.mean_translation, 1e-5f);
  EXPECT_NEAR(configured.mean_rotation, hand.mean_rotation, 1e-5f);
}

// region_depth_occlusions' scene: its body's motion on an RGB-D camera, with
// an untracked penbox passing in front from left to right.
Scene OccludedRgbdScene() {
  Scene scene = SingleBodyScene("region_depth_occlusions");
  scene.objects.push_back("penbox");  // passes in front, not tracked
  scene.n_untracked = 1;
  scene.cameras = {{"color"}, {"depth", Transform3fA::Identity(), true}};
  const auto body_truth = scene.truth;
  scene.truth = [body_truth](int frame) {
    std::vector<Transform3fA> poses = body_truth(frame);
    const float x = -0.25f + 0.5f * frame / (kFrames - 1);
    poses.push_back(Translation(x, 0.02f, 0.45f) *
                    RotationZ(0.3f + 0.02f * frame));
    return poses;
  };
  return scene;
}

TEST(Examples, RegionDepthWithMeasuredOcclusions) {
  const Scene scene = OccludedRgbdScene();
  const fs::path dir = PrepareExample("region_depth_occlusions", scene);
  ExpectAccurate(TrackExample(dir, scene), 0.008f, 0.04f);
}

// No start pose: the ColorGlobalDetector finds the body in the first frame
// and the tracker follows it; a second start reads the templates back from
// template_path instead of rendering them.
TEST(Examples, ColdStartFindsTheBodyWithoutAStartPose) {
  if (!ColorGlobalDetectorAvailable()) GTEST_SKIP() << "no rgbd module";
  // The single-body example's motion; this example is given no pose of it.
  const Scene scene = SingleBodyScene("single_body_region");
  const fs::path dir = PrepareExample("cold_start_color", scene);
  const fs::path templates =
      dir.parent_path() / "models" / "kitchen_scale_color_templates.bin";
  fs::remove(templates);
  for (const bool second_start : {false, true}) {
    bool cached = false;
    const auto accuracy =
        TrackExample(dir, scene, [&](ConfiguredTracker &configured, int frame) {
          if (frame != 0) return;
          for (Detector *d : configured.tracker().components().detectors)
            if (auto *color = dynamic_cast<ColorGlobalDetector *>(d))
              cached = color->templates_from_cache();
        });
    EXPECT_EQ(cached, second_start);
    EXPECT_TRUE(fs::is_regular_file(templates));
    // Found in the first frame (every frame's error counts, frame 0's too).
    ExpectAccurate(accuracy);
  }
}

// No start pose on an RGB-D camera: the ColorGlobalDetector with the depth
// camera finds the body in the first frame, while the untracked penbox of
// region_depth_occlusions passes in front, and region + depth track it.
TEST(Examples, ColdStartRgbdFindsTheBodyWithoutAStartPose) {
  if (!ColorGlobalDetectorAvailable()) GTEST_SKIP() << "no rgbd module";
  // region_depth_occlusions' scene; this example is given no pose of it.
  const Scene scene = OccludedRgbdScene();
  const fs::path dir = PrepareExample("cold_start_rgbd", scene);
  bool with_depth = false;
  const auto accuracy =
      TrackExample(dir, scene, [&](ConfiguredTracker &configured, int frame) {
        if (frame != 0) return;
        for (Detector *d : configured.tracker().components().detectors)
          if (auto *color = dynamic_cast<ColorGlobalDetector *>(d))
            with_depth = color->depth_camera() != nullptr;
      });
  EXPECT_TRUE(with_depth);
  // Found in the first frame (every frame's error counts, frame 0's too).
  ExpectAccurate(accuracy, 0.008f, 0.04f);
}

// Region + depth + texture on a textured body (the milk carton's printed
// label), turning about two axes.
TEST(Examples, RegionDepthTextureOnATexturedBody) {
  Scene scene = SingleBodyScene("region_depth_texture", "milk_carton",
                                Eigen::Vector3f(0.2f, 1.0f, 0.5f));
  scene.cameras = {{"color"}, {"depth", Transform3fA::Identity(), true}};
  const fs::path dir = PrepareExample("region_depth_texture", scene);
  ExpectAccurate(TrackExample(dir, scene));
}

TEST(Examples, TwoBodiesOnOneCamera) {
  const fs::path src = kExamples / "two_bodies";
  const Transform3fA scale_start =
      ReadPose(src / "kitchen_scale_detector.yaml", "link2world_pose");
  const Transform3fA penbox_start =
      ReadPose(src / "penbox_detector.yaml", "link2world_pose");
  Scene scene;
  scene.objects = {"kitchen_scale", "penbox"};
  scene.tracked = {"kitchen_scale", "penbox"};
  scene.cameras = {{"color"}};
  scene.truth = [=](int frame) {
    return std::vector<Transform3fA>{
        Moving(scale_start, frame, Eigen::Vector3f(0.3f, 1.0f, 0.2f)),
        Moving(penbox_start, frame, Eigen::Vector3f(-1.0f, 0.2f, 0.5f), 1.0f)};
  };
  const fs::path dir = PrepareExample("two_bodies", scene);
  ExpectAccurate(TrackExample(dir, scene));
}

TEST(Examples, MultiRegionBodyWithFixedBodies) {
  const fs::path src = kExamples / "multi_region_linked_bodies";
  const Transform3fA start = ReadPose(src / "detector.yaml", "link2world_pose");
  const Transform3fA calendar2carton =
      ReadPose(src / "calendar_link.yaml", "body2joint_pose");
  Scene scene;
  scene.objects = {"milk_carton", "calendar"};
  scene.tracked = {"carton", "calendar"};
  scene.cameras = {{"color"}};
  scene.truth = [=](int frame) {
    const Transform3fA carton =
        Moving(start, frame, Eigen::Vector3f(0.2f, 1.0f, 0.4f));
    return std::vector<Transform3fA>{carton, carton * calendar2carton};
  };
  const fs::path dir = PrepareExample("multi_region_linked_bodies", scene);
  ExpectAccurate(TrackExample(dir, scene));
}

TEST(Examples, ArticulatedObjectWithAConstraint) {
  const fs::path src = kExamples / "articulated_constraint";
  const Transform3fA start = ReadPose(src / "detector.yaml", "link2world_pose");
  const Transform3fA joint1_f_carton =
      ReadPose(src / "hinge.yaml", "body12joint1_pose").inverse();
  const Transform3fA joint2_f_calendar =
      ReadPose(src / "hinge.yaml", "body22joint2_pose").inverse();
  auto angle = [](int frame) { return 0.35f * std::sin(frame / 9.0f); };
  Scene scene;
  scene.objects = {"milk_carton", "calendar"};
  scene.tracked = {"carton", "calendar"};
  scene.cameras = {{"color"}};
  scene.truth = [=](int frame) {
    const Transform3fA carton =
        Moving(start, frame, Eigen::Vector3f(0.2f, 1.0f, 0.4f));
    return std::vector<Transform3fA>{carton, carton * joint1_f_carton *
                                                 RotationZ(angle(frame)) *
                                                 joint2_f_calendar.inverse()};
  };
  const fs::path dir = PrepareExample("articulated_constraint", scene);
  float worst_angle_error = 0.0f, worst_constraint = 0.0f;
  const auto accuracy =
      TrackExample(dir, scene, [&](ConfiguredTracker &configured, int frame) {
        const Transform3fA carton =
            configured.body("carton")->body2world_pose();
        const Transform3fA calendar =
            configured.body("calendar")->body2world_pose();
        // Hinge angle from the estimate, and how well the hinge holds.
        const Transform3fA joint_motion =
            (carton * joint1_f_carton).inverse() * calendar * joint2_f_calendar;
        const float estimated = std::atan2(joint_motion.linear()(1, 0),
                                           joint_motion.linear()(0, 0));
        worst_angle_error =
            std::max(worst_angle_error, std::abs(estimated - angle(frame)));
        worst_constraint = std::max(
            worst_constraint, joint_motion.translation().norm() +
                                  std::abs(joint_motion.linear()(2, 2) - 1.0f));
      });
  testing::Figure("hinge: worst angle error %.2f deg, worst violation %.2e\n",
                  worst_angle_error * 57.3f, worst_constraint);
  ExpectAccurate(accuracy);
  EXPECT_LT(worst_angle_error, 0.05f);
  EXPECT_LT(worst_constraint, 1e-3f);
}

TEST(Examples, TwoColorCamerasAndOneDepthCamera) {
  Scene scene = SingleBodyScene("multi_camera");
  const Transform3fA right =
      ReadPose(kExamples / "multi_camera" / "right_color_camera.yaml",
               "camera2world_pose");
  scene.cameras = {
      {"left"}, {"right", right}, {"depth", Transform3fA::Identity(), true}};
  const fs::path dir = PrepareExample("multi_camera", scene);
  ExpectAccurate(TrackExample(dir, scene), 0.006f, 0.035f);
}

}  // namespace
}  // namespace kinetrack
