// SPDX-License-Identifier: MIT
// Tracker::Options::n_threads: the modalities of a step run in parallel and
// give bit for bit the poses of one thread.
#include <gtest/gtest.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/modality/texture_modality.h>
#include <kinetrack/render/renderer.h>
#include <kinetrack/tracker/tracker.h>

#include <cstring>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

// Two bodies side by side, turning and moving in opposite senses.
std::vector<Transform3fA> TruthAt(int frame) {
  const float t = 0.09f * frame;
  return {MakePose(0.3f + 0.4f * std::sin(t), -0.4f + 0.3f * std::sin(0.7f * t),
                   0.2f * std::cos(t), -0.09f + 0.02f * std::sin(0.8f * t),
                   0.01f * std::cos(0.5f * t), 0.6f + 0.03f * std::sin(t)),
          MakePose(-0.2f - 0.3f * std::sin(t), 0.5f - 0.3f * std::sin(0.6f * t),
                   0.1f * std::cos(0.9f * t), 0.09f - 0.02f * std::sin(0.7f * t),
                   -0.01f * std::cos(0.4f * t), 0.62f - 0.02f * std::sin(t))};
}

struct Pass {
  std::vector<Transform3fA> poses;  // per frame, body 0 then body 1
  float worst_translation = 0.0f;
};

// Region + depth + texture on the first body, region + depth on the second,
// one optimizer each, tracked from the truth of frame 0.
Pass Track(int n_threads, int n_frames) {
  testing::SyntheticScene scene({"kitchen_scale", "milk_carton"});
  std::vector<std::unique_ptr<RegionModel>> region_models;
  std::vector<std::unique_ptr<DepthModel>> depth_models;
  std::vector<std::unique_ptr<Modality>> modalities;
  std::vector<std::unique_ptr<Link>> links;
  std::vector<std::unique_ptr<Optimizer>> optimizers;
  std::vector<std::unique_ptr<StaticDetector>> detectors;
  FocusedSilhouetteRenderer texture_renderer(
      "texture_renderer", scene.geometry(), scene.color_camera(),
      {&scene.body(0)});
  TrackerComponents components;
  for (int i = 0; i < 2; ++i) {
    Body &body = scene.body(i);
    const std::string name = body.name();
    region_models.push_back(std::make_unique<RegionModel>(
        name + "_region_model", body,
        testing::CachedModelOptions(name, "region")));
    depth_models.push_back(std::make_unique<DepthModel>(
        name + "_depth_model", body,
        testing::CachedModelOptions(name, "depth")));
    std::vector<Modality *> own;
    modalities.push_back(std::make_unique<RegionModality>(
        name + "_region", body, scene.color_camera(), *region_models.back()));
    own.push_back(modalities.back().get());
    modalities.push_back(std::make_unique<DepthModality>(
        name + "_depth", body, scene.depth_camera(), *depth_models.back()));
    own.push_back(modalities.back().get());
    if (i == 0) {
      modalities.push_back(std::make_unique<TextureModality>(
          name + "_texture", body, scene.color_camera(), texture_renderer));
      own.push_back(modalities.back().get());
    }
    links.push_back(std::make_unique<Link>(name + "_link", &body, own));
    optimizers.push_back(
        std::make_unique<Optimizer>(name + "_optimizer", *links.back()));
    StaticDetector::Options detector_options;
    detector_options.link2world_pose = TruthAt(0)[i];
    detectors.push_back(std::make_unique<StaticDetector>(
        name + "_detector", *optimizers.back(), detector_options));
    components.optimizers.push_back(optimizers.back().get());
    components.detectors.push_back(detectors.back().get());
  }
  Tracker::Options options;
  options.n_threads = n_threads;
  Tracker tracker("tracker", components, options);
  Pass pass;
  for (int frame = 0; frame < n_frames; ++frame) {
    const Transform3fA tracked[2] = {scene.body(0).body2world_pose(),
                                     scene.body(1).body2world_pose()};
    scene.Render(TruthAt(frame));
    if (frame == 0) {
      tracker.ExecuteDetectionAndStartTracking();
      continue;
    }
    for (int i = 0; i < 2; ++i) optimizers[i]->SetRootLinkPose(tracked[i], true);
    tracker.RunCycle(frame);
    for (int i = 0; i < 2; ++i) {
      pass.poses.push_back(scene.body(i).body2world_pose());
      pass.worst_translation =
          std::max(pass.worst_translation,
                   TranslationDifference(TruthAt(frame)[i],
                                         scene.body(i).body2world_pose()));
    }
  }
  return pass;
}

TEST(ParallelModalities, GiveTheSerialPosesBitForBit) {
  constexpr int kFrames = 16;
  const Pass serial = Track(1, kFrames);
  const Pass parallel = Track(2, kFrames);
  const Pass all_cores = Track(0, kFrames);
  ASSERT_EQ(serial.poses.size(), 2u * (kFrames - 1));
  for (const Pass *other : {&parallel, &all_cores}) {
    ASSERT_EQ(other->poses.size(), serial.poses.size());
    for (size_t k = 0; k < serial.poses.size(); ++k)
      EXPECT_EQ(std::memcmp(serial.poses[k].matrix().data(),
                            other->poses[k].matrix().data(),
                            sizeof(float) * 16),
                0)
          << "frame " << k / 2 + 1 << " body " << k % 2;
  }
  testing::Figure("worst translation error %.2f mm (serial), %.2f mm (2 threads)",
                  1000.0f * serial.worst_translation,
                  1000.0f * parallel.worst_translation);
  // What is compared is real tracking: both bodies stay on their truth.
  EXPECT_LT(serial.worst_translation, 0.005f);
}

TEST(ParallelModalities, BadThreadCountsAreClearErrors) {
  Tracker::Options options;
  options.n_threads = -1;
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { options.Validate(); },
                                             {"n_threads", "0..256"}));
}

}  // namespace
}  // namespace kinetrack
