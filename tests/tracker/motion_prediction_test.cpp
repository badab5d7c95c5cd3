// SPDX-License-Identifier: MIT
// The tracker's motion prediction (kinetrack extension): a real textured
// object over a real photo moves fast at constant velocity; the plain
// tracker starts each step at the last pose and lags, the predicting one
// starts where the body is heading.
#include <gtest/gtest.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/tracker/tracker.h>

#include <cstdio>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

struct RunErrors {
  float mean_rotation = 0.0f;     ///< rad, over the tracked frames
  float mean_translation = 0.0f;  ///< m
  int n_lost = 0;                 ///< frames beyond 5 cm / 5 deg
  std::vector<PoseError> frames;  ///< frames 1 .. n-1
};

// Tracks `truth` (frame 0 is the start pose) with the given prediction.
RunErrors Track(const std::string &object,
                const std::vector<Transform3fA> &truth,
                float motion_prediction) {
  testing::SyntheticScene scene({object}, "building.jpg");
  Body::Options body_options;
  body_options.geometry_path = testing::ObjectsDir() / object / (object + ".obj");
  Body body(object, body_options);
  RegionModel model("region_model", body,
                    testing::CachedModelOptions(object, "region"));
  RegionModality region("region", body, scene.color_camera(), model);
  Link link("link", &body, {&region});
  Optimizer optimizer("optimizer", link);
  TrackerOptions options;
  options.n_corr_iterations = 7;
  options.motion_prediction = motion_prediction;
  TrackerComponents components;
  components.optimizers = {&optimizer};
  Tracker tracker("tracker", components, options);

  scene.Render({truth[0]});
  optimizer.SetRootLinkPose(truth[0], true);
  tracker.StartTracking();
  tracker.ExecuteStartingStep(0);
  RunErrors errors;
  const SuccessCriterion criterion;
  for (size_t frame = 1; frame < truth.size(); ++frame) {
    scene.Render({truth[frame]});
    tracker.CalculateConsistentPoses();
    tracker.ExecuteTrackingStep(static_cast<int>(frame));
    const PoseError error = ComputePoseError(body.body2world_pose(), truth[frame]);
    errors.frames.push_back(error);
    errors.mean_rotation += error.rotation;
    errors.mean_translation += error.translation;
    if (!criterion(error)) {
      ++errors.n_lost;
      // Restart at the truth, as the RBOT protocol does.
      optimizer.SetRootLinkPose(truth[frame], true);
      tracker.StartTracking();
      tracker.ExecuteStartingStep(static_cast<int>(frame));
    }
  }
  const float n = static_cast<float>(truth.size() - 1);
  errors.mean_rotation /= n;
  errors.mean_translation /= n;
  return errors;
}

// Constant velocity at `distance` (m): `speed` x 9.2 deg and 24 mm per
// frame, then a sudden stop for `still` frames.
std::vector<Transform3fA> ConstantVelocityThenStop(int moving, int still,
                                                   float distance,
                                                   float speed) {
  const Transform3fA start =
      MakePose(0.4f, -0.6f, 0.2f, -0.2f * distance, 0.02f, distance);
  const Eigen::Vector3f angular =
      speed * Eigen::Vector3f(0.09f, 0.12f, -0.05f);  // rad per frame
  const Eigen::Vector3f velocity =
      speed * Eigen::Vector3f(0.022f, -0.008f, 0.004f);  // m per frame
  std::vector<Transform3fA> truth = {start};
  for (int frame = 1; frame <= moving + still; ++frame) {
    Transform3fA pose = truth.back();
    if (frame <= moving) {
      pose.linear() = ExpSO3(angular) * pose.linear();
      pose.translation() += velocity;
    }
    truth.push_back(pose);
  }
  return truth;
}

TEST(MotionPrediction, FollowsFastConstantMotionThePlainTrackerLoses) {
  // 23 deg and 60 mm per frame, as in the fastest bursts; at the dev sets'
  // mean motion (5 deg, 14 mm) both trackers converge from the last pose.
  const std::vector<Transform3fA> truth =
      ConstantVelocityThenStop(12, 0, 0.7f, 2.5f);
  const RunErrors plain = Track("kitchen_scale", truth, 0.0f);
  const RunErrors predicted = Track("kitchen_scale", truth, 0.5f);
  std::printf(
      "23 deg + 60 mm per frame: plain %.2f deg / %.1f mm mean, %d of 12 "
      "lost; prediction 0.5: %.2f deg / %.1f mm, %d lost\n",
      plain.mean_rotation * 180.0f / kPi, plain.mean_translation * 1e3f,
      plain.n_lost, predicted.mean_rotation * 180.0f / kPi,
      predicted.mean_translation * 1e3f, predicted.n_lost);
  EXPECT_GE(plain.n_lost, 3);
  EXPECT_LE(predicted.n_lost, plain.n_lost - 3);
  EXPECT_LT(predicted.mean_rotation, 0.5f * plain.mean_rotation);
}

TEST(MotionPrediction, RecoversWhenTheBodyStopsSuddenly) {
  // The first still frame is predicted half a step (11 deg, 30 mm) too
  // far; the region iterations pull it back and the next prediction is
  // near zero.
  const std::vector<Transform3fA> truth =
      ConstantVelocityThenStop(8, 6, 0.7f, 2.0f);
  const RunErrors predicted = Track("kitchen_scale", truth, 0.5f);
  for (size_t i = 8; i < predicted.frames.size(); ++i) {
    const PoseError &e = predicted.frames[i];
    std::printf("still frame %zu: %.2f deg, %.1f mm\n", i - 7,
                e.rotation * 180.0f / kPi, e.translation * 1e3f);
    EXPECT_TRUE(SuccessCriterion{}(e)) << "still frame " << i - 7;
  }
  const PoseError &last = predicted.frames.back();
  EXPECT_LT(last.rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(last.translation, 0.005f);
}

}  // namespace
}  // namespace kinetrack
