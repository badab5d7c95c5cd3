// SPDX-License-Identifier: MIT
// The mean of a step's last correspondence iterations (kinetrack
// extension): a real textured object over a real photo, tracked with M3T's
// RBOT region settings (scales 5, 2, 2, 1 over 7 iterations). Once
// converged, each iteration samples its lines anew and the pose jitters
// about the optimum; the mean of the four iterations at scale 1 lies
// closer to the truth than the last one. The key is validated.
#include <gtest/gtest.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/tracker/tracker.h>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

struct TrackedErrors {
  float mean_rotation = 0.0f, mean_translation = 0.0f;  // rad, m
  int n_lost = 0;
  std::vector<Transform3fA> poses;  // after each step
};

// A body turning and moving at moderate speed, 40 frames, restarted at the
// truth after a lost frame (the RBOT protocol).
TrackedErrors Track(const std::string &object, int n_averaged) {
  testing::SyntheticScene scene({object}, "building.jpg");
  Body::Options body_options;
  body_options.geometry_path = testing::ObjectMesh(object);
  Body body(object, body_options);
  RegionModality::Options region_options;
  region_options.n_lines_max = 200;
  region_options.function_amplitude = 0.36f;
  region_options.function_slope = 0.0f;
  region_options.learning_rate = 1.3f;
  region_options.scales = {5, 2, 2, 1};
  region_options.standard_deviations = {20.0f, 7.0f, 3.0f, 1.5f};
  RegionModel model("region_model", body,
                    testing::CachedModelOptions(object, "region"));
  RegionModality region("region", body, scene.color_camera(), model,
                        region_options);
  Link link("link", &body, {&region});
  Optimizer optimizer("optimizer", link);
  TrackerOptions options;
  options.n_corr_iterations = 7;
  options.n_averaged_corr_iterations = n_averaged;
  TrackerComponents components;
  components.optimizers = {&optimizer};
  Tracker tracker("tracker", components, options);
  auto truth = [](int frame) {
    return MakePose(0.3f + 0.06f * frame, 0.8f - 0.04f * frame,
                    0.1f + 0.03f * frame, -0.06f + 0.003f * frame,
                    0.03f - 0.0015f * frame, 0.7f + 0.004f * frame);
  };
  scene.Render({truth(0)});
  optimizer.SetRootLinkPose(truth(0), true);
  tracker.StartTracking();
  tracker.ExecuteStartingStep(0);
  TrackedErrors errors;
  const SuccessCriterion criterion;
  constexpr int kFrames = 40;
  for (int frame = 1; frame < kFrames; ++frame) {
    scene.Render({truth(frame)});
    tracker.CalculateConsistentPoses();
    tracker.ExecuteTrackingStep(frame);
    errors.poses.push_back(body.body2world_pose());
    const PoseError e = ComputePoseError(body.body2world_pose(), truth(frame));
    errors.mean_rotation += e.rotation / (kFrames - 1);
    errors.mean_translation += e.translation / (kFrames - 1);
    if (!criterion(e)) {
      ++errors.n_lost;
      optimizer.SetRootLinkPose(truth(frame), true);
      tracker.StartTracking();
      tracker.ExecuteStartingStep(frame);
    }
  }
  return errors;
}

TEST(AveragedIterations, TheMeanOfTheFinestIterationsTracksCloser) {
  for (const std::string object : {"kitchen_scale", "teddy_bear"}) {
    const TrackedErrors last = Track(object, 0), mean = Track(object, 4);
    testing::Figure(
        "%s: last iteration %.3f deg / %.2f mm (%d lost), mean of the last "
        "4: %.3f deg / %.2f mm (%d lost)\n",
        object.c_str(), last.mean_rotation * 180.0f / kPi,
        1000.0f * last.mean_translation, last.n_lost,
        mean.mean_rotation * 180.0f / kPi, 1000.0f * mean.mean_translation,
        mean.n_lost);
    EXPECT_LT(mean.mean_rotation, last.mean_rotation) << object;
    EXPECT_LE(mean.n_lost, last.n_lost) << object;
  }
  // -1 finds the same 4: the region modality's scales and standard
  // deviations reach their last entries at iteration 3 of 7.
  const TrackedErrors four = Track("kitchen_scale", 4),
                      automatic = Track("kitchen_scale", -1);
  ASSERT_EQ(four.poses.size(), automatic.poses.size());
  for (size_t i = 0; i < four.poses.size(); ++i)
    EXPECT_TRUE(four.poses[i].matrix() == automatic.poses[i].matrix()) << i;
}

TEST(AveragedIterations, KeyIsValidated) {
  TrackerOptions options;
  options.n_corr_iterations = 5;
  options.n_averaged_corr_iterations = 6;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { options.Validate(); },
      {"n_averaged_corr_iterations", "up to n_corr_iterations (5"}));
  options.n_averaged_corr_iterations = -2;
  EXPECT_THROW(options.Validate(), Error);
  options.n_averaged_corr_iterations = -1;
  options.Validate();
  options.n_averaged_corr_iterations = 5;
  options.Validate();
}

}  // namespace
}  // namespace kinetrack
