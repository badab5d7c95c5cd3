// SPDX-License-Identifier: MIT
// DepthGlobalDetector: a real mesh rendered with sensor-like depth noise
// beside another object, at poses the detector is not told, is found to
// within a centimetre and a few degrees from the depth image alone; a
// scene without the body gives nothing.
#include <gtest/gtest.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/tracker/detector.h>

#include <cstdio>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

TEST(DepthGlobalDetector, FindsTheBodyInNoisyDepthWithoutAStartPose) {
  if (!DepthGlobalDetectorAvailable()) GTEST_SKIP() << "no surface_matching";
  testing::SyntheticScene scene({"teddy_bear", "wood_toy"});
  scene.set_depth_noise(DepthNoiseOptions{});
  Link link("link", &scene.body(0), {});
  Optimizer optimizer("optimizer", link);
  DepthGlobalDetector detector("detector", optimizer, scene.depth_camera(), {});
  const Transform3fA distractor = MakePose(0.4f, -0.7f, 0.2f, 0.16f, 0.05f, 0.7f);
  float worst_rotation = 0.0f, worst_translation = 0.0f;
  int n_found = 0;
  constexpr int kViews = 6;
  for (int n = 0; n < kViews; ++n) {
    const Transform3fA truth =
        MakePose(0.9f * n, 2.0f - 0.7f * n, 0.5f + 1.3f * n,
                 -0.06f + 0.02f * (n % 3), 0.03f * std::sin(1.3f * n),
                 0.5f + 0.04f * n);
    scene.Render({truth, distractor});
    // Start far from the truth: the detector must not rely on it.
    optimizer.SetRootLinkPose(MakePose(0, 0, 0, 0.5f, 0.5f, 2.0f), true);
    if (!detector.DetectPoses()) {
      ADD_FAILURE() << "view " << n << ": nothing detected (best inlier "
                    << "fraction " << detector.last_inlier_fraction() << ")";
      continue;
    }
    ++n_found;
    const PoseError error =
        ComputePoseError(scene.body(0).body2world_pose(), truth);
    worst_rotation = std::max(worst_rotation, error.rotation);
    worst_translation = std::max(worst_translation, error.translation);
  }
  testing::Figure(
      "depth global detection, %d views: %d found, worst %.2f deg, "
      "%.1f mm\n",
      kViews, n_found, worst_rotation * 180.0f / kPi,
      1000.0f * worst_translation);
  EXPECT_EQ(n_found, kViews);
  EXPECT_LT(worst_rotation, 5.0f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.01f);

  // Only the other object in view: no candidate is confirmed.
  scene.Render({MakePose(0, 0, 0, 0.0f, 0.0f, -5.0f), distractor});
  const Transform3fA before = scene.body(0).body2world_pose();
  EXPECT_FALSE(detector.DetectPoses());
  EXPECT_TRUE(scene.body(0).body2world_pose().isApprox(before));
}

TEST(DepthGlobalDetector, BadOptionsAreErrorsNamingTheKey) {
  DepthGlobalDetector::Options options;
  options.min_inlier_fraction = 1.5f;
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { options.Validate(); },
                                             {"min_inlier_fraction", "(0, 1]"}));
  options = {};
  options.n_model_points = 10;
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { options.Validate(); },
                                             {"n_model_points"}));
}

}  // namespace
}  // namespace kinetrack
