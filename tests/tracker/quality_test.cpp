// SPDX-License-Identifier: MIT
// Tracking quality and loss detection: a real textured object over a real
// photo, tracked from the true pose (never flagged) and from a wrong one
// (flagged lost within 3 frames); an object that leaves the image goes
// lost and is found again by relocalisation.
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/modality/texture_modality.h>
#include <kinetrack/render/renderer_geometry.h>
#include <kinetrack/tracker/detector.h>
#include <kinetrack/tracker/tracker.h>

#include <cstdio>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

Transform3fA TruthAt(int frame) {
  const float t = 0.15f * frame;
  return MakePose(0.4f + 0.3f * std::sin(t), -0.5f + 0.4f * std::sin(0.7f * t),
                  0.2f * std::cos(t), 0.03f * std::sin(0.8f * t),
                  0.02f * std::cos(0.5f * t), 0.6f + 0.03f * std::sin(t));
}

struct Rig {
  explicit Rig(bool with_depth)
      : scene({"kitchen_scale"}, "building.jpg"),
        body("kitchen_scale",
             [] {
               Body::Options o;
               o.geometry_path = testing::ObjectsDir() / "kitchen_scale" /
                                 "kitchen_scale.obj";
               return o;
             }()),
        region_model("region_model", body,
                     testing::CachedModelOptions("kitchen_scale", "region")),
        depth_model("depth_model", body,
                    testing::CachedModelOptions("kitchen_scale", "depth")),
        region("region", body, scene.color_camera(), region_model),
        depth("depth", body, scene.depth_camera(), depth_model),
        link("link", &body,
             with_depth ? std::vector<Modality *>{&region, &depth}
                        : std::vector<Modality *>{&region}),
        optimizer("optimizer", link),
        detector("detector", optimizer, [] {
          StaticDetector::Options o;
          o.link2world_pose = TruthAt(0);
          return o;
        }()) {
    scene.set_depth_noise(DepthNoiseOptions{});
  }
  std::unique_ptr<Tracker> MakeTracker(bool relocalize) {
    TrackerOptions options;
    options.n_corr_iterations = 7;
    options.relocalize = relocalize;
    TrackerComponents components;
    components.optimizers = {&optimizer};
    components.detectors = {&detector};
    return std::make_unique<Tracker>("tracker", components, options);
  }
  testing::SyntheticScene scene;
  Body body;
  RegionModel region_model;
  DepthModel depth_model;
  RegionModality region;
  DepthModality depth;
  Link link;
  Optimizer optimizer;
  StaticDetector detector;
};

// Tracks frames 1..n from `start`; returns the states and qualities.
struct Run {
  std::vector<TrackingState> states;
  std::vector<float> qualities;
  float worst_rotation = 0.0f;
};
Run TrackFrom(Rig &rig, Tracker &tracker, const Transform3fA &start, int n) {
  rig.scene.Render({TruthAt(0)});
  rig.optimizer.SetRootLinkPose(start, true);
  tracker.StartTracking();
  tracker.ExecuteStartingStep(0);
  Run run;
  for (int frame = 1; frame <= n; ++frame) {
    rig.scene.Render({TruthAt(frame)});
    tracker.CalculateConsistentPoses();
    tracker.ExecuteTrackingStep(frame);
    run.states.push_back(tracker.state(rig.optimizer));
    run.qualities.push_back(tracker.quality(rig.optimizer));
    run.worst_rotation =
        std::max(run.worst_rotation,
                 RotationDifference(rig.body.body2world_pose(), TruthAt(frame)));
  }
  return run;
}

void ExpectGoodTrackNotFlaggedAndWrongStartFlagged(bool with_depth) {
  Rig rig(with_depth);
  auto tracker = rig.MakeTracker(false);
  const Run good = TrackFrom(rig, *tracker, TruthAt(0), 15);
  EXPECT_LT(good.worst_rotation, 3.0f * kPi / 180.0f);
  const float threshold = tracker->options().lost_quality_threshold;
  float lowest_good = 1.0f;
  for (size_t n = 0; n < good.states.size(); ++n) {
    EXPECT_EQ(good.states[n], TrackingState::kTracking) << "frame " << n + 1;
    lowest_good = std::min(lowest_good, good.qualities[n]);
  }
  // Started 40 degrees and 6 cm off: the tracker cannot converge.
  const Run wrong =
      TrackFrom(rig, *tracker, testing::Perturb(TruthAt(0), 0.7f, 0.06f, 7), 6);
  float highest_wrong = 0.0f;
  for (float q : wrong.qualities) highest_wrong = std::max(highest_wrong, q);
  testing::Figure(
      "%s: quality on the good track >= %.2f; from a wrong start <= "
      "%.2f (threshold %.2f), lost at frame %d\n",
      with_depth ? "region + depth" : "region", lowest_good, highest_wrong,
      threshold,
      static_cast<int>(std::find(wrong.states.begin(), wrong.states.end(),
                                 TrackingState::kLost) -
                       wrong.states.begin()) +
          1);
  EXPECT_GE(lowest_good, threshold + 0.1f);
  ASSERT_GE(wrong.states.size(), 3u);
  EXPECT_EQ(wrong.states[2], TrackingState::kLost);  // within 3 frames
  EXPECT_EQ(tracker->n_losses(rig.optimizer), 1);
}

TEST(TrackingQuality, RegionFlagsAWrongStartAndNotAGoodTrack) {
  ExpectGoodTrackNotFlaggedAndWrongStartFlagged(false);
}

TEST(TrackingQuality, RegionAndDepthFlagAWrongStartAndNotAGoodTrack) {
  ExpectGoodTrackNotFlaggedAndWrongStartFlagged(true);
}

// The object slides out of the image, stays out, and comes back to where
// the detector's home pose is: the tracker goes lost, relocalises (the
// static detector, M3T's, gives the home pose each frame while lost) and
// tracks again.
TEST(TrackingQuality, ObjectLeavesTheImageGoesLostAndIsFoundAgain) {
  Rig rig(true);
  auto tracker = rig.MakeTracker(true);
  auto truth = [](int frame) {
    // 0-5 at home, 6-11 out to the right, 12-17 out of the image, 18-23 back.
    Transform3fA pose = TruthAt(0);
    const float out = 0.45f;  // m to the right: far outside the image
    float x = 0.0f;
    if (frame > 5 && frame <= 11) x = out * (frame - 5) / 6.0f;
    if (frame > 11 && frame <= 17) x = out;
    if (frame > 17 && frame <= 23) x = out * (23 - frame) / 6.0f;
    pose.translation().x() += x;
    return pose;
  };
  rig.scene.Render({truth(0)});
  rig.optimizer.SetRootLinkPose(truth(0), true);
  tracker->StartTracking();
  bool was_lost = false;
  std::string states;
  for (int frame = 0; frame <= 30; ++frame) {
    rig.scene.Render({truth(frame)});
    tracker->RunCycle(frame);
    const TrackingState state = tracker->state(rig.optimizer);
    was_lost |= state == TrackingState::kLost ||
                state == TrackingState::kDetecting;
    states += TrackingStateName(state)[0];
  }
  testing::Figure(
      "states per frame (t tracking, l lost, d detecting, s "
      "starting): %s; %d losses, %d recoveries\n",
      states.c_str(), tracker->n_losses(rig.optimizer),
      tracker->n_recoveries(rig.optimizer));
  EXPECT_TRUE(was_lost);
  EXPECT_GE(tracker->n_recoveries(rig.optimizer), 1);
  EXPECT_EQ(tracker->state(rig.optimizer), TrackingState::kTracking);
  const PoseError error =
      ComputePoseError(rig.body.body2world_pose(), truth(30));
  EXPECT_LT(error.rotation, 3.0f * kPi / 180.0f);
  EXPECT_LT(error.translation, 0.01f);
}

// Colour only, with no pose given back: the object leaves the image, the
// tracker goes lost, ColorGlobalDetector searches every frame and finds the
// object where it has come back (not where it left), and tracking goes on.
// The pose it comes back at is one the detector finds (with the body turned
// by 0.5 rad about its y axis instead, it does not: about half of all views
// are found, ColorGlobalDetector's test and bench measure the rate); what
// this checks is the way from lost through detecting back to tracking.
TEST(TrackingQuality, ColourOnlyRelocalisationFindsTheObjectElsewhere) {
  if (!ColorGlobalDetectorAvailable()) GTEST_SKIP() << "no rgbd module";
  Rig rig(false);
  ColorGlobalDetector::Options detector_options;
  detector_options.min_distance = 0.5f;
  detector_options.max_distance = 0.8f;
  // The pose below was chosen as one the detector found before it smoothed
  // the image (blur_sigma); smoothed, it finds more views over the dev sets
  // but not this one. This test is about the states, so it keeps the pose.
  detector_options.blur_sigma = 0.0f;
  ColorGlobalDetector detector("color_detector", rig.optimizer,
                               rig.scene.color_camera(), detector_options);
  TrackerOptions options;
  options.n_corr_iterations = 7;
  options.relocalize = true;
  TrackerComponents components;
  components.optimizers = {&rig.optimizer};
  components.detectors = {&detector};
  Tracker tracker("tracker", components, options);
  // 0-5 tracked, 6-11 out to the left and gone, 12-17 back at another
  // place and turned, then still.
  Transform3fA back = TruthAt(0);
  back.translation() += Eigen::Vector3f(0.06f, -0.04f, 0.08f);
  back.linear() = back.linear() * ExpSO3(Eigen::Vector3f(0.0f, 0.0f, 0.4f));
  auto truth = [&](int frame) {
    if (frame <= 5) return TruthAt(frame);
    Transform3fA pose = TruthAt(5);
    if (frame <= 11) {
      pose.translation().x() -= 0.5f * (frame - 5) / 6.0f;
      return pose;
    }
    return back;
  };
  rig.scene.Render({truth(0)});
  rig.optimizer.SetRootLinkPose(truth(0), true);
  tracker.StartTracking();
  std::string states;
  for (int frame = 0; frame <= 24; ++frame) {
    rig.scene.Render({truth(frame)});
    tracker.RunCycle(frame);
    states += TrackingStateName(tracker.state(rig.optimizer))[0];
  }
  const PoseError error = ComputePoseError(rig.body.body2world_pose(), back);
  testing::Figure(
      "colour-only relocalisation, states per frame: %s; %d losses, %d "
      "recoveries; final error %.2f deg / %.1f mm\n",
      states.c_str(), tracker.n_losses(rig.optimizer),
      tracker.n_recoveries(rig.optimizer), error.rotation * 180.0f / kPi,
      1000.0f * error.translation);
  EXPECT_NE(states.find('l'), std::string::npos);
  EXPECT_GE(tracker.n_recoveries(rig.optimizer), 1);
  EXPECT_EQ(tracker.state(rig.optimizer), TrackingState::kTracking);
  EXPECT_LT(error.rotation, 3.0f * kPi / 180.0f);
  EXPECT_LT(error.translation, 0.01f);
}

// A pose behind the camera or far outside the image gives the modalities
// nothing to go on (quality 0, or -1 where a modality has no evidence at
// all); both are lost, not "tracking" on a frozen pose.
TEST(TrackingQuality, APoseWithoutEvidenceGoesLost) {
  for (const float x : {0.0f, 3.0f}) {
    Rig rig(true);
    auto tracker = rig.MakeTracker(false);
    rig.scene.Render({TruthAt(0)});
    Transform3fA pose = TruthAt(0);
    if (x == 0.0f)
      pose.translation().z() = -0.6f;  // behind the camera
    else
      pose.translation().x() += x;  // far to the right of the image
    rig.optimizer.SetRootLinkPose(pose, true);
    tracker->StartTracking();
    std::string states;
    for (int frame = 0; frame < 5; ++frame) {
      tracker->RunCycle(frame);
      states += TrackingStateName(tracker->state(rig.optimizer))[0];
    }
    testing::Figure("x %.1f: quality %.2f, states %s\n", x,
                    tracker->quality(rig.optimizer), states.c_str());
    EXPECT_LE(tracker->quality(rig.optimizer), 0.0f);
    EXPECT_EQ(tracker->state(rig.optimizer), TrackingState::kLost) << states;
    EXPECT_EQ(tracker->n_losses(rig.optimizer), 1);
  }
}

// Two printed faces of the milk carton towards the camera, turning slowly.
Transform3fA LabelTowardsTheCameraAt(int frame) {
  const float t = 0.2f * frame;
  return MakePose(0.15f + 0.05f * std::sin(t), 0.8f + 0.1f * std::sin(t), 0.05f,
                  0.01f * std::sin(0.7f * t), 0.01f * std::cos(t), 0.55f);
}

// The texture modality judges the pose against keyframes it took at tracked
// poses: its quality counts for a body only where no other modality has
// one. Tracked alone it is the body's quality, high on a good track and 0
// once the object has gone; beside the region modality the body's quality
// is the region's, whatever the texture says; and a keyframe taken from the
// current image, whose keypoints match themselves, gives no quality.
TEST(TrackingQuality, TextureCountsOnlyWhereItIsTheOnlyEvidence) {
  for (const bool with_region : {false, true}) {
    testing::SyntheticScene scene({"milk_carton"}, "building.jpg");
    Body body("milk_carton", [] {
      Body::Options o;
      o.geometry_path =
          testing::ObjectsDir() / "milk_carton" / "milk_carton.obj";
      return o;
    }());
    RendererGeometry geometry("geometry");
    geometry.AddBody(body);
    FocusedSilhouetteRenderer silhouette("silhouette", geometry,
                                         scene.color_camera(), {&body});
    TextureModality::Options texture_options;
    texture_options.focused_image_size = 400;  // the carton's size in pixels
    TextureModality texture("texture", body, scene.color_camera(), silhouette,
                            texture_options);
    RegionModel region_model(
        "region_model", body,
        testing::CachedModelOptions("milk_carton", "region"));
    RegionModality region("region", body, scene.color_camera(), region_model);
    Link link("link", &body,
              with_region ? std::vector<Modality *>{&region, &texture}
                          : std::vector<Modality *>{&texture});
    Optimizer optimizer("optimizer", link);
    TrackerOptions options;
    options.n_corr_iterations = with_region ? 7 : 2;
    TrackerComponents components;
    components.optimizers = {&optimizer};
    Tracker tracker("tracker", components, options);

    scene.Render({LabelTowardsTheCameraAt(0)});
    optimizer.SetRootLinkPose(LabelTowardsTheCameraAt(0), true);
    tracker.StartTracking();
    tracker.ExecuteStartingStep(0);
    // The start's keyframe matched against its own image.
    texture.CalculateCorrespondences(0, 0);
    texture.CalculateResults(0);
    EXPECT_GT(texture.n_correspondences(), 20);
    EXPECT_LT(texture.quality(), 0.0f) << "keyframe of the current image";
    float lowest_texture = 1.0f, worst_rotation = 0.0f;
    int n_region_is_the_body = 0;
    const int n_tracked = 12;
    for (int frame = 1; frame <= n_tracked; ++frame) {
      scene.Render({LabelTowardsTheCameraAt(frame)});
      tracker.CalculateConsistentPoses();
      tracker.ExecuteTrackingStep(frame);
      EXPECT_EQ(tracker.state(optimizer), TrackingState::kTracking);
      lowest_texture = std::min(lowest_texture, texture.quality());
      worst_rotation = std::max(
          worst_rotation, RotationDifference(body.body2world_pose(),
                                             LabelTowardsTheCameraAt(frame)));
      // Counted only where the texture has a quality of its own that would
      // have moved a mean of the two.
      if (with_region)
        n_region_is_the_body += texture.quality() >= 0.0f &&
                                texture.quality() != region.quality() &&
                                tracker.quality(optimizer) == region.quality();
      else
        EXPECT_EQ(tracker.quality(optimizer), texture.quality());
    }
    EXPECT_LT(worst_rotation, 3.0f * kPi / 180.0f);
    EXPECT_GE(lowest_texture, 0.5f);
    if (with_region) {
      EXPECT_EQ(n_region_is_the_body, n_tracked);
      testing::Figure("region + texture: texture quality >= %.2f\n",
                      lowest_texture);
      continue;
    }
    // The carton is taken away; the photo stays.
    std::string states;
    float highest_gone = 0.0f;
    for (int frame = n_tracked + 1; frame <= n_tracked + 3; ++frame) {
      Transform3fA away = LabelTowardsTheCameraAt(frame);
      away.translation().x() += 3.0f;
      scene.Render({away});
      tracker.CalculateConsistentPoses();
      tracker.ExecuteTrackingStep(frame);
      highest_gone = std::max(highest_gone, tracker.quality(optimizer));
      states += TrackingStateName(tracker.state(optimizer))[0];
    }
    testing::Figure(
        "texture alone: quality >= %.2f while tracked, <= %.2f once the "
        "carton is gone (states %s)\n",
        lowest_texture, highest_gone, states.c_str());
    EXPECT_LT(highest_gone, tracker.options().lost_quality_threshold);
    EXPECT_EQ(tracker.state(optimizer), TrackingState::kLost) << states;
  }
}

}  // namespace
}  // namespace kinetrack
