// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/obj_mesh.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../support/cao_mesh.h"
#include "../support/synthetic_scene.h"
#include "../support/test_support.h"
#include "../support/tracking_loop.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;
using testing::Perturb;
using testing::SyntheticScene;

float Degrees(float radians) { return radians * 180.0f / kPi; }

TEST(DepthModality, GradientAndHessianMatchFiniteDifferences) {
  SyntheticScene scene({"kitchen_scale"});
  const Transform3fA truth = MakePose(0.5f, 0.7f, -0.2f, 0.02f, 0.03f, 0.8f);
  scene.set_depth_noise(DepthNoiseOptions{});
  scene.Render({truth});
  DepthModel model("model", scene.body(),
                   testing::CachedModelOptions("kitchen_scale", "depth"));
  DepthModality modality("depth", scene.body(), scene.depth_camera(), model);
  const Transform3fA start = Perturb(truth, 0.04f, 0.008f, 3);
  scene.body().set_body2world_pose(start);
  const int corr = 1;
  modality.CalculateCorrespondences(0, corr);
  ASSERT_GT(modality.n_correspondences(), 150);
  modality.CalculateGradientAndHessian(0, corr, 0);
  const Vector6f gradient = modality.gradient();
  const Matrix6f hessian = modality.hessian();
  auto objective = [&](const Vector6f &theta) {
    scene.body().set_body2world_pose(start * PoseIncrement(theta));
    return static_cast<double>(modality.LogLikelihood(corr));
  };
  const Vector6f numeric = testing::NumericGradient(objective, 1e-4);
  EXPECT_LT((numeric - gradient).norm(), 1e-2f * gradient.norm())
      << "analytic " << gradient.transpose() << "\nnumeric  "
      << numeric.transpose();
  // Gauss-Newton Hessian against central differences of the gradient: they
  // differ by residual times curvature of the point-to-plane distance, small
  // near a fit.
  const Matrix6f symmetric = testing::NumericModalityHessian(
      scene.body(), start, modality, corr, 1e-3f);
  EXPECT_LT((symmetric - hessian).norm(), 0.05f * hessian.norm())
      << "analytic\n"
      << hessian << "\nnumeric\n"
      << symmetric;
}

TEST(DepthModality, ConvergesOnNoisyDepthFromTenDegreesAndThreeCentimetres) {
  for (const auto &[object, seed] :
       {std::pair{"kitchen_scale", 1u}, {"teddy_bear", 2u}, {"old_jar", 3u}}) {
    SyntheticScene scene({object});
    scene.set_depth_noise(DepthNoiseOptions{});
    const Transform3fA truth =
        MakePose(0.6f, -0.5f, 0.2f, 0.01f, -0.02f,
                 2.0f * scene.body().maximum_body_diameter());
    scene.Render({truth});
    DepthModel model("model", scene.body(),
                     testing::CachedModelOptions(object, "depth"));
    DepthModality modality("depth", scene.body(), scene.depth_camera(), model);
    scene.body().set_body2world_pose(
        Perturb(truth, 10.0f * kPi / 180.0f, 0.03f, seed));
    testing::StartModalities({&modality}, 0);
    for (int step = 0; step < 4; ++step)
      testing::TrackingStep(&scene.body(), {&modality}, step);
    const float rotation =
        Degrees(RotationDifference(truth, scene.body().body2world_pose()));
    const float translation =
        TranslationDifference(truth, scene.body().body2world_pose());
    testing::Figure("%s: %.3f deg, %.2f mm\n", object, rotation,
                    1000 * translation);
    EXPECT_LT(rotation, 1.0f) << object;
    EXPECT_LT(translation, 0.002f) << object;
  }
}

using testing::CastelStartPose;
using testing::kCastel;
using testing::ReadMatrix;
using testing::ReadVispDepth;

// The castle's CAD model as a body (open surfaces: no culling).
Body CastleBody(const fs::path &dir) {
  WriteObjMesh(testing::ReadCaoMesh(kCastel / "chateau.cao"),
               dir / "castle.obj");
  Body::Options body_options;
  body_options.geometry_path = dir / "castle.obj";
  body_options.geometry_enable_culling = false;
  return Body("castle", body_options);
}

TEST(DepthModality, TracksRealCastleSequenceFromVisp) {
  if (!fs::exists(kCastel / "castel" / "depth_image_0000.bin"))
    GTEST_SKIP()
        << kCastel
        << " is missing (install visp-images-data; scripts/setup does)";
  Body castle = CastleBody(testing::CreateTestDir());
  ExternalDepthCamera camera("depth_camera", testing::CastelDepthIntrinsics(),
                             testing::kCastelDepthScale);
  // Initial pose in the depth camera: depth_M_color * color_M_object.
  const Transform3fA color_pose = CastelStartPose();
  const Transform3fA depth_M_color =
      PoseFromMatrix(ReadMatrix(kCastel / "depth_M_color.txt"));
  castle.set_body2world_pose(depth_M_color * color_pose);
  DepthModel model("castle_model", castle,
                   testing::CachedModelOptions("castle", "depth"));
  DepthModality modality("depth", castle, camera, model);
  std::vector<Transform3fA> trajectory;
  std::vector<float> residuals;
  for (int frame = 0;; ++frame) {
    char name[64];
    std::snprintf(name, sizeof(name), "depth_image_%04d.bin", frame);
    if (!fs::exists(kCastel / "castel" / name)) break;
    camera.PushImage(ReadVispDepth(kCastel / "castel" / name));
    if (frame == 0) testing::StartModalities({&modality}, 0);
    testing::TrackingStep(&castle, {&modality}, frame);
    modality.CalculateCorrespondences(frame, 4);  // residuals at the final pose
    residuals.push_back(modality.MedianResidual());
    trajectory.push_back(castle.body2world_pose());
  }
  ASSERT_GE(trajectory.size(), 25u);
  float worst_residual = 0.0f, worst_step_rotation = 0.0f,
        worst_step_translation = 0.0f;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    worst_residual = std::max(worst_residual, residuals[i]);
    if (i == 0) continue;
    worst_step_rotation =
        std::max(worst_step_rotation,
                 RotationDifference(trajectory[i - 1], trajectory[i]));
    worst_step_translation =
        std::max(worst_step_translation,
                 TranslationDifference(trajectory[i - 1], trajectory[i]));
  }
  testing::Figure(
      "castel: %zu frames, worst median residual %.2f mm, largest "
      "frame-to-frame step "
      "%.2f deg / %.2f mm\n",
      trajectory.size(), 1000 * worst_residual, Degrees(worst_step_rotation),
      1000 * worst_step_translation);
  // The SR300's noise at 0.3 m is about 1 mm and the hand-made CAD model is
  // accurate to a millimetre or two: a tracked frame fits within 3 mm, a lost
  // one is off by centimetres.
  EXPECT_LT(worst_residual, 0.003f);
  // The castle is filmed by a hand-held camera: no jumps between frames.
  EXPECT_LT(Degrees(worst_step_rotation), 3.0f);
  EXPECT_LT(worst_step_translation, 0.01f);
}

// Region + depth on one real RGB-D frame of the castel sequence (colour
// and depth from separate cameras of an SR300, not registered to each
// other), repeated 60 times: a still image must give a still pose, also once
// measured occlusion handling starts (after n_unoccluded_iterations = 10
// frames). A wooden stick stands 4 cm in front of the castle's left wall, so
// measured occlusion handling rightly drops the ~35 lines there when it
// starts; the pose then settles again.
struct StillFrameResult {
  // Worst deviation over frames 10..59 from the pose of frame 9 (converged,
  // occlusion handling not yet started), and over frames 15..59 from the
  // pose of frame 14 (after it started; printed, not asserted: the region
  // modality's coarse first scale makes this jitter depend on details).
  float drift_rotation = 0.0f, drift_translation = 0.0f;
  float settled_rotation = 0.0f, settled_translation = 0.0f;
  float start_rotation = 0.0f, start_translation = 0.0f;  // frame 9 vs .pos
  int lines_before = 0, lines_after = 0;  // region lines at frames 9 and 59
};

StillFrameResult TrackStillCastleFrame(bool use_region,
                                       bool measure_occlusions) {
  Body castle = CastleBody(testing::CreateTestDir());
  // The colour camera is the world frame; the depth camera sits where
  // depth_M_color puts it (intrinsics from chateau.xml, chateau_depth.xml).
  const Transform3fA depth_M_color =
      PoseFromMatrix(ReadMatrix(kCastel / "depth_M_color.txt"));
  ExternalColorCamera color_camera("color_camera",
                                   testing::CastelColorIntrinsics());
  ExternalDepthCamera depth_camera("depth_camera",
                                   testing::CastelDepthIntrinsics(),
                                   testing::kCastelDepthScale,
                                   depth_M_color.inverse());
  const cv::Mat gray = cv::imread(
      (kCastel / "castel" / "image_0000.pgm").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat color;
  cv::cvtColor(gray, color, cv::COLOR_GRAY2BGR);
  color_camera.PushImage(color);
  depth_camera.PushImage(
      ReadVispDepth(kCastel / "castel" / "depth_image_0000.bin"));
  const Transform3fA start = CastelStartPose();
  castle.set_body2world_pose(start);
  RegionModel region_model("castle_region_model", castle,
                           testing::CachedModelOptions("castle", "region"));
  DepthModel depth_model("castle_depth_model", castle,
                         testing::CachedModelOptions("castle", "depth"));
  RegionModality::Extras extras;
  if (measure_occlusions) extras.measure_occlusions = &depth_camera;
  RegionModality region("region", castle, color_camera, region_model, {},
                        extras);
  DepthModality depth("depth", castle, depth_camera, depth_model);
  std::vector<Modality *> modalities = {&depth};
  if (use_region) modalities.push_back(&region);
  testing::StartModalities(modalities, 0);
  StillFrameResult result;
  Transform3fA converged, settled;
  for (int frame = 0; frame < 60; ++frame) {
    testing::TrackingStep(&castle, modalities, frame);
    const Transform3fA pose = castle.body2world_pose();
    if (frame == 9) {
      converged = pose;
      result.start_rotation = RotationDifference(start, pose);
      result.start_translation = TranslationDifference(start, pose);
      result.lines_before = region.n_correspondences();
    }
    if (frame == 14) settled = pose;
    if (frame > 9) {
      result.drift_rotation = std::max(result.drift_rotation,
                                       RotationDifference(converged, pose));
      result.drift_translation = std::max(
          result.drift_translation, TranslationDifference(converged, pose));
    }
    if (frame > 14) {
      result.settled_rotation = std::max(result.settled_rotation,
                                         RotationDifference(settled, pose));
      result.settled_translation = std::max(
          result.settled_translation, TranslationDifference(settled, pose));
    }
  }
  result.lines_after = region.n_correspondences();
  return result;
}

TEST(RegionAndDepth, StillRealFrameStaysStillWhenOcclusionHandlingStarts) {
  if (!fs::exists(kCastel / "castel" / "image_0000.pgm"))
    GTEST_SKIP() << kCastel << " is missing (install visp-images-data)";
  // Depth alone: ICP on a fixed image reaches a fixed point. (Before the
  // models' view lookup had hysteresis it cycled through three poses, 0.2
  // deg / 0.6 mm apart, switching views at a view border.)
  const StillFrameResult depth = TrackStillCastleFrame(false, false);
  testing::Figure("castel frame 0 x60, depth alone: drift %.3f deg / %.3f mm\n",
                  Degrees(depth.drift_rotation),
                  1000 * depth.drift_translation);
  EXPECT_LT(Degrees(depth.drift_rotation), 0.05f);
  EXPECT_LT(depth.drift_translation, 0.0001f);
  for (bool measure : {false, true}) {
    const StillFrameResult r = TrackStillCastleFrame(true, measure);
    testing::Figure(
        "castel frame 0 x60, region + depth, measured occlusions %s: "
        "converged %.2f deg / %.2f mm from the recorded start pose; from "
        "frame 9 on within %.3f deg / %.3f mm, from frame 14 on within %.3f "
        "deg / %.3f mm; region lines %d -> %d\n",
        measure ? "on " : "off", Degrees(r.start_rotation),
        1000 * r.start_translation, Degrees(r.drift_rotation),
        1000 * r.drift_translation, Degrees(r.settled_rotation),
        1000 * r.settled_translation, r.lines_before, r.lines_after);
    // The recorded start pose is ViSP's, with its own model fit.
    EXPECT_LT(Degrees(r.start_rotation), 2.0f);
    EXPECT_LT(r.start_translation, 0.01f);
    if (!measure) {
      EXPECT_LT(Degrees(r.drift_rotation), 0.5f);
      EXPECT_LT(r.drift_translation, 0.001f);
      EXPECT_EQ(r.lines_after, r.lines_before);
    } else {
      // The lines in front of the stick go, and only those (a fifth).
      EXPECT_LT(r.lines_after, 0.9 * r.lines_before);
      EXPECT_GT(r.lines_after, 0.7 * r.lines_before);
      // The pose moves once, by what those lines pulled, and jitters by a
      // few tenths of a degree after that (before the views' hysteresis it
      // jumped by 2.6 deg / 6.6 mm at frame 26, 3.0 deg / 7.9 mm worst).
      EXPECT_LT(Degrees(r.drift_rotation), 1.5f);
      EXPECT_LT(r.drift_translation, 0.003f);
    }
  }
}

// Region + depth on a noisy RGB-D sequence beats either alone.
struct SequenceError {
  float rotation = 0.0f, translation = 0.0f;
  float add = 0.0f;  // mean distance of the model's vertices (ADD)
};

SequenceError TrackSequence(bool use_region, bool use_depth) {
  SyntheticScene scene({"wood_toy"}, "fruits.jpg");
  scene.set_depth_noise(DepthNoiseOptions{});
  RegionModel region_model("region_model", scene.body(),
                           testing::CachedModelOptions("wood_toy", "region"));
  DepthModel depth_model("depth_model", scene.body(),
                         testing::CachedModelOptions("wood_toy", "depth"));
  RegionModality region("region", scene.body(), scene.color_camera(),
                        region_model);
  DepthModality depth("depth", scene.body(), scene.depth_camera(), depth_model);
  std::vector<Modality *> modalities;
  if (use_region) modalities.push_back(&region);
  if (use_depth) modalities.push_back(&depth);
  auto truth_at = [](int frame) {
    const float t = 0.08f * frame;
    return MakePose(0.4f + 0.6f * std::sin(t),
                    -0.3f + 0.9f * std::sin(0.6f * t), 0.3f * std::cos(t),
                    0.05f * std::sin(0.8f * t), 0.03f * std::cos(0.7f * t),
                    0.45f + 0.05f * std::sin(t));
  };
  scene.Render({truth_at(0)});
  testing::StartModalities(modalities, 0);
  SequenceError error;
  const int n = 40;
  for (int frame = 1; frame <= n; ++frame) {
    const Transform3fA estimate = scene.body().body2world_pose();
    scene.Render({truth_at(frame)});
    scene.body().set_body2world_pose(estimate);
    testing::TrackingStep(&scene.body(), modalities, frame);
    error.rotation += Degrees(RotationDifference(
                          truth_at(frame), scene.body().body2world_pose())) /
                      n;
    error.translation +=
        TranslationDifference(truth_at(frame), scene.body().body2world_pose()) /
        n;
    float add = 0.0f;
    const auto &vertices = scene.body().mesh().vertices;
    for (const Eigen::Vector3f &p : vertices)
      add += (scene.body().body2world_pose() * p - truth_at(frame) * p).norm() /
             vertices.size();
    error.add += add / n;
  }
  return error;
}

TEST(DepthModality, FusedWithRegionBeatsEitherAlone) {
  const SequenceError region = TrackSequence(true, false);
  const SequenceError depth = TrackSequence(false, true);
  const SequenceError fused = TrackSequence(true, true);
  for (const auto &[label, e] : {std::pair{"region only", region},
                                 {"depth only", depth},
                                 {"region + depth", fused}})
    testing::Figure("%-15s mean error %.3f deg, %.2f mm, ADD %.2f mm\n", label,
                    e.rotation, 1000 * e.translation, 1000 * e.add);
  // ADD combines rotation and translation errors in one distance.
  EXPECT_LT(fused.add, region.add);
  EXPECT_LT(fused.add, depth.add);
  EXPECT_LT(fused.rotation, region.rotation);
  EXPECT_LT(fused.rotation, depth.rotation);
  EXPECT_LT(fused.translation, region.translation);
}

// Silhouette checking reads body ids from the render's visibility buffer,
// so a renderer that draws region ids serves as well (M3T warns and carries
// on); the region id is set unlike the body id.
TEST(DepthModality, SilhouetteCheckingWorksWithEitherIdType) {
  SyntheticScene scene({"kitchen_scale"});
  scene.body().set_region_id(static_cast<uint8_t>(scene.body().body_id() + 1));
  scene.Render({MakePose(0.5f, 0.7f, -0.2f, 0.02f, 0.03f, 0.8f)});
  DepthModel model("model", scene.body(),
                   testing::CachedModelOptions("kitchen_scale", "depth"));
  FocusedSilhouetteRendererOptions region_options;
  region_options.id_type = IDType::kRegion;
  FocusedSilhouetteRenderer body_ids("bodies", scene.geometry(),
                                     scene.depth_camera(), {&scene.body()});
  FocusedSilhouetteRenderer region_ids("regions", scene.geometry(),
                                       scene.depth_camera(), {&scene.body()},
                                       region_options);
  DepthModality::Extras by_body, by_region;
  by_body.silhouette_checking = &body_ids;
  by_region.silhouette_checking = &region_ids;
  DepthModality a("a", scene.body(), scene.depth_camera(), model, {}, by_body);
  DepthModality b("b", scene.body(), scene.depth_camera(), model, {},
                  by_region);
  body_ids.StartRendering(/*force=*/true);
  region_ids.StartRendering(/*force=*/true);
  a.StartModality(0, 0);
  b.StartModality(0, 0);
  a.CalculateCorrespondences(1, 0);
  b.CalculateCorrespondences(1, 0);
  EXPECT_GT(a.n_correspondences(), 100);
  EXPECT_EQ(a.n_correspondences(), b.n_correspondences());
}

TEST(DepthModality, InvalidDepthAndBadConfigurationAreHandled) {
  SyntheticScene scene({"kitchen_scale", "old_jar"});
  const Transform3fA truth = MakePose(0.5f, 0.7f, -0.2f, 0.02f, 0.03f, 0.8f);
  scene.Render({truth, MakePose(0, 0, 0, 0, 0, -3)});
  DepthModel model("model", scene.body(),
                   testing::CachedModelOptions("kitchen_scale", "depth"));
  DepthModality modality("depth", scene.body(), scene.depth_camera(), model);
  // A depth camera that has not delivered an image yet.
  {
    ExternalDepthCamera no_image("no_image", scene.depth_camera().intrinsics(),
                                 scene.depth_camera().depth_scale());
    DepthModality waiting("waiting", scene.body(), no_image, model);
    testing::StartModalities({&waiting}, 0);
    testing::TrackingStep(&scene.body(), {&waiting}, 0);
    EXPECT_EQ(waiting.n_correspondences(), 0);
    EXPECT_TRUE(testing::PosesNear(truth, scene.body().body2world_pose(), 1e-6f,
                                   1e-6f));
  }
  // All depth invalid: no correspondences, zero gradient, finite pose.
  scene.depth_camera().PushImage(cv::Mat(512, 640, CV_16UC1, cv::Scalar(0)));
  testing::StartModalities({&modality}, 0);
  testing::TrackingStep(&scene.body(), {&modality}, 0);
  EXPECT_EQ(modality.n_correspondences(), 0);
  EXPECT_EQ(modality.gradient(), Vector6f::Zero());
  EXPECT_TRUE(
      testing::PosesNear(truth, scene.body().body2world_pose(), 1e-6f, 1e-6f));
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { DepthModality("d", scene.body(1), scene.depth_camera(), model); },
      {"belongs to body 'kitchen_scale'"}));
  DepthModality::Options options;
  options.considered_distances = {0.05f, -1.0f};
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        DepthModality("d", scene.body(), scene.depth_camera(), model, options);
      },
      {"'considered_distances'"}));
}

}  // namespace
}  // namespace kinetrack
