// SPDX-License-Identifier: MIT
// Hot loops allocate nothing: once a region + depth tracker has run a few
// frames, a whole tracking cycle (correspondences, optimization, results,
// histograms, quality) makes no heap allocation. Counted by replacing the
// global operator new for this test binary; counting is on only inside
// the measured cycles.
#include <gtest/gtest.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/tracker/tracker.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> n_allocations{0};
}  // namespace

void *operator new(std::size_t size) {
  if (counting.load(std::memory_order_relaxed))
    n_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void *p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void *operator new[](std::size_t size) { return operator new(size); }
void *operator new(std::size_t size, const std::nothrow_t &) noexcept {
  try {
    return operator new(size);
  } catch (...) {
    return nullptr;
  }
}
void *operator new[](std::size_t size, const std::nothrow_t &) noexcept {
  return operator new(size, std::nothrow);
}
void operator delete(void *p) noexcept { std::free(p); }
void operator delete[](void *p) noexcept { std::free(p); }
void operator delete(void *p, std::size_t) noexcept { std::free(p); }
void operator delete[](void *p, std::size_t) noexcept { std::free(p); }

namespace kinetrack {
namespace {
using testing::MakePose;

Transform3fA TruthAt(int frame) {
  const float t = 0.08f * frame;
  return MakePose(0.3f + 0.4f * std::sin(t), -0.4f + 0.5f * std::sin(0.6f * t),
                  0.2f * std::cos(t), 0.03f * std::sin(0.8f * t),
                  0.02f * std::cos(0.5f * t), 0.55f + 0.03f * std::sin(t));
}

TEST(HotLoops, ATrackingCycleAllocatesNothingOnceWarm) {
  testing::SyntheticScene scene({"kitchen_scale"});
  Body &body = scene.body();
  RegionModel region_model(
      "region_model", body,
      testing::CachedModelOptions("kitchen_scale", "region"));
  DepthModel depth_model("depth_model", body,
                         testing::CachedModelOptions("kitchen_scale", "depth"));
  RegionModality region("region", body, scene.color_camera(), region_model);
  DepthModality depth("depth", body, scene.depth_camera(), depth_model);
  Link link("link", &body, {&region, &depth});
  Optimizer optimizer("optimizer", link);
  StaticDetector::Options detector_options;
  detector_options.link2world_pose = TruthAt(0);
  StaticDetector detector("detector", optimizer, detector_options);
  TrackerComponents components;
  components.optimizers = {&optimizer};
  components.detectors = {&detector};
  TrackerOptions options;
  options.n_averaged_corr_iterations = 2;  // the mean pose, as kinetrack's
  Tracker tracker("tracker", components, options);

  constexpr int kWarmUp = 5, kFrames = 30;
  long counted = 0;
  float worst_translation = 0.0f;
  for (int frame = 0; frame < kFrames; ++frame) {
    // The render puts the body at the truth; the tracker goes on from
    // its own pose.
    const Transform3fA tracked = body.body2world_pose();
    scene.Render({TruthAt(frame)});
    if (frame > 0) optimizer.SetRootLinkPose(tracked, true);
    if (frame == 0) {
      tracker.ExecuteDetectionAndStartTracking();
      continue;
    }
    n_allocations = 0;
    counting = frame >= kWarmUp;
    tracker.RunCycle(frame);
    counting = false;
    if (frame >= kWarmUp) {
      counted += n_allocations;
      EXPECT_EQ(n_allocations, 0) << "frame " << frame;
    }
    worst_translation =
        std::max(worst_translation,
                 TranslationDifference(TruthAt(frame), body.body2world_pose()));
  }
  testing::Figure("%ld allocations in %d warm cycles; worst %.2f mm\n", counted,
                  kFrames - kWarmUp, 1000.0f * worst_translation);
  // The cycles measured are real tracking: the body stays on its truth.
  EXPECT_EQ(tracker.state("optimizer"), TrackingState::kTracking);
  EXPECT_LT(worst_translation, 0.005f);
}

}  // namespace
}  // namespace kinetrack
