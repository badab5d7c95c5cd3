// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/modality/region_modality.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>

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

// The milk carton rendered over the default photo at a fixed pose, with its
// (cached) region model: the scene of the single-frame tests.
struct RenderedMilkCarton {
  RenderedMilkCarton()
      : scene({"milk_carton"}),
        model("model", scene.body(),
              testing::CachedModelOptions("milk_carton", "region")) {
    scene.Render({truth});
  }
  SyntheticScene scene;
  const Transform3fA truth = MakePose(0.4f, 0.6f, 0.1f, 0.01f, -0.02f, 0.6f);
  RegionModel model;
};

TEST(RegionModality, GradientAndHessianMatchFiniteDifferences) {
  RenderedMilkCarton carton;
  SyntheticScene &scene = carton.scene;
  const Transform3fA &truth = carton.truth;
  const RegionModel &model = carton.model;
  RegionModality modality("region", scene.body(), scene.color_camera(), model);
  modality.StartModality(0, 0);
  const int corr = 2;
  // A pose slightly off the truth, so that residuals are not all zero.
  const Transform3fA start = Perturb(truth, 0.03f, 0.004f, 5);
  scene.body().set_body2world_pose(start);
  modality.CalculateCorrespondences(0, corr);
  ASSERT_GT(modality.n_correspondences(), 150);
  modality.CalculateGradientAndHessian(0, corr, 0);
  const Vector6f gradient = modality.gradient();
  const Matrix6f hessian = modality.hessian();

  auto objective = [&](const Vector6f &theta) {
    scene.body().set_body2world_pose(start * PoseIncrement(theta));
    return static_cast<double>(modality.GaussianLogLikelihood(corr));
  };
  const Vector6f numeric_gradient = testing::NumericGradient(objective, 1e-4);
  scene.body().set_body2world_pose(start);
  EXPECT_LT((numeric_gradient - gradient).norm(), 2e-2 * gradient.norm())
      << "analytic " << gradient.transpose() << "\nnumeric  "
      << numeric_gradient.transpose();

  // The Hessian is the Gauss-Newton one: -sum w J^T J. It equals the exact
  // second derivative up to the residual-weighted curvature of the predicted
  // positions, which is small near the truth; compare with central
  // differences of the analytic gradient.
  const Matrix6f symmetric = testing::NumericModalityHessian(
      scene.body(), start, modality, corr, 1e-3f);
  EXPECT_LT((symmetric - hessian).norm(), 0.05f * hessian.norm())
      << "analytic\n"
      << hessian << "\nnumeric\n"
      << symmetric;
  // Negative definite.
  EXPECT_LT(
      Eigen::SelfAdjointEigenSolver<Matrix6f>(hessian).eigenvalues().maxCoeff(),
      0.0f);
}

// In local iterations (opt_iteration >= n_global_iterations) SRT3D follows
// each line's discrete distribution instead of its Gaussian: the gradient is
// that of sum_l w_l lr / var_l * log p_l(delta_l), with log p_l linearly
// interpolated between the distribution's bins. Rebuild that objective from
// the lines' distributions and compare its central differences with the
// modality's gradient (observed: 0.03% apart); it must differ from the
// global (Gaussian) gradient.
TEST(RegionModality, LocalIterationsFollowTheDistribution) {
  RenderedMilkCarton carton;
  SyntheticScene &scene = carton.scene;
  const Transform3fA &truth = carton.truth;
  const RegionModel &model = carton.model;
  RegionModality modality("region", scene.body(), scene.color_camera(), model);
  const RegionModality::Options &options = modality.options();
  modality.StartModality(0, 0);
  const int corr = 1;
  const Transform3fA start = Perturb(truth, 0.02f, 0.003f, 9);
  scene.body().set_body2world_pose(start);
  modality.CalculateCorrespondences(0, corr);
  ASSERT_GT(modality.n_correspondences(), 150);
  const int local = options.n_global_iterations;  // first local iteration
  modality.CalculateGradientAndHessian(0, corr, local);
  const Vector6f gradient = modality.gradient();
  modality.CalculateGradientAndHessian(0, corr, 0);
  const Vector6f global_gradient = modality.gradient();

  // The lines' common weight factor, from the Gaussian log-likelihood: it is
  // -0.5 c sum (mean - delta)^2 / (ncs^2 var).
  double gaussian_sum = 0.0;
  for (const auto &line : modality.lines()) {
    const double ncs = line.normal_component_to_scale;
    gaussian_sum +=
        Square(line.mean - modality.PredictedContourPosition(line)) /
        (ncs * ncs * line.measured_variance);
  }
  const double c = modality.GaussianLogLikelihood(corr) / (-0.5 * gaussian_sum);
  ASSERT_GT(c, 0.0);

  const int d = options.distribution_length;
  int n_used = 0;
  auto objective = [&](const Vector6f &theta) {
    scene.body().set_body2world_pose(start * PoseIncrement(theta));
    double sum = 0.0;
    n_used = 0;
    for (const auto &line : modality.lines()) {
      const double x =
          modality.PredictedContourPosition(line) + 0.5 * (d - 1);  // bins
      const int lower = static_cast<int>(std::floor(x));
      if (lower < 0 || lower + 1 >= d) continue;
      const double p_lower = line.distribution[lower],
                   p_upper = line.distribution[lower + 1];
      if (!(p_lower > 0.0 && p_upper > 0.0)) continue;
      const double log_p =
          std::log(p_lower) +
          (x - lower) * (std::log(p_upper) - std::log(p_lower));
      const double ncs = line.normal_component_to_scale;
      sum += log_p / (ncs * ncs * line.measured_variance);
      ++n_used;
    }
    return c * options.learning_rate * sum;
  };
  objective(Vector6f::Zero());
  EXPECT_GT(n_used, 150);  // most lines lie inside their distribution
  const Vector6f numeric = testing::NumericGradient(objective, 1e-5);
  scene.body().set_body2world_pose(start);
  EXPECT_LT((numeric - gradient).norm(), 0.01f * gradient.norm())
      << "local    " << gradient.transpose() << "\nnumeric  "
      << numeric.transpose();
  EXPECT_GT((gradient - global_gradient).norm(), 0.05f * gradient.norm())
      << "the local gradient equals the global one";
}

// Region checking between renders: the renderer keeps its render while the
// body only moves across the image (the view turns by about 2 degrees), and
// the modality looks it up where it drew each contour point, so the lines it
// keeps are those a fresh render keeps. Looked up at the current pose, the
// kept render would lie about 30 pixels off and reject most lines.
TEST(RegionModality, RegionCheckingFollowsTheBodyBetweenRenders) {
  RenderedMilkCarton carton;
  SyntheticScene &scene = carton.scene;
  const Transform3fA &truth = carton.truth;
  const RegionModel &model = carton.model;
  FocusedSilhouetteRendererOptions region_ids;
  region_ids.id_type = IDType::kRegion;
  FocusedSilhouetteRenderer renderer("regions", scene.geometry(),
                                     scene.color_camera(), {&scene.body()},
                                     region_ids);
  RegionModality::Extras extras;
  extras.region_checking = &renderer;
  RegionModality modality("region", scene.body(), scene.color_camera(), model,
                          {}, extras);
  renderer.StartRendering(/*force=*/true);
  modality.StartModality(0, 0);
  Transform3fA moved = truth;
  moved.translation().x() += 0.02f;
  scene.body().set_body2world_pose(moved);
  renderer.StartRendering();
  ASSERT_EQ(renderer.n_skipped_renders(), 1);
  modality.CalculateCorrespondences(1, 0);
  std::vector<Eigen::Vector3f> kept;
  for (const auto &line : modality.lines()) kept.push_back(line.center_f_body);
  renderer.StartRendering(/*force=*/true);
  modality.CalculateCorrespondences(1, 0);
  int same = 0;
  for (const auto &line : modality.lines())
    same += std::count_if(kept.begin(), kept.end(), [&](const auto &c) {
              return c.isApprox(line.center_f_body);
            }) > 0;
  const int fresh = modality.n_correspondences();
  testing::Figure(
      "lines kept with the kept render %zu, with a fresh one %d, "
      "both %d\n",
      kept.size(), fresh, same);
  EXPECT_GT(fresh, 150);
  EXPECT_GE(same, 0.97 * fresh);
  EXPECT_LE(kept.size(), 1.03 * fresh);
}

struct ConvergenceCase {
  std::string object;
  uint32_t seed;
};

TEST(RegionModality, ConvergesFromTenDegreesAndTwoCentimetres) {
  for (const ConvergenceCase &c : {ConvergenceCase{"milk_carton", 1},
                                   {"milk_carton", 2},
                                   {"teddy_bear", 3},
                                   {"office_phone", 4}}) {
    SyntheticScene scene({c.object}, c.seed % 2 ? "building.jpg" : "home.jpg");
    const Transform3fA truth =
        MakePose(0.5f, -0.8f, 0.3f, 0.02f, 0.01f,
                 2.2f * scene.body().maximum_body_diameter());
    scene.Render({truth});
    RegionModel model("model", scene.body(),
                      testing::CachedModelOptions(c.object, "region"));
    RegionModality modality("region", scene.body(), scene.color_camera(),
                            model);
    const Transform3fA start =
        Perturb(truth, 10.0f * kPi / 180.0f, 0.02f, c.seed);
    scene.body().set_body2world_pose(start);
    testing::StartModalities({&modality}, 0);
    // Ten tracking steps on the same image (as if the object stood still).
    // Each step samples new lines, so the pose still moves about the
    // optimum by fractions of a degree at the finest scale: the error is
    // the mean over the last four steps, not the last step's draw.
    float rotation = 0.0f, translation = 0.0f;
    for (int step = 0; step < 10; ++step) {
      testing::TrackingStep(&scene.body(), {&modality}, step);
      if (step < 6) continue;
      const Transform3fA result = scene.body().body2world_pose();
      rotation += 0.25f * Degrees(RotationDifference(truth, result));
      translation += 0.25f * TranslationDifference(truth, result);
    }
    testing::Figure(
        "%s seed %u: %.3f deg, %.2f mm (mean of the last 4 steps)\n",
        c.object.c_str(), c.seed, rotation, 1000.0f * translation);
    EXPECT_LT(rotation, 1.0f) << c.object;
    EXPECT_LT(translation, 0.002f) << c.object;
  }
}

TEST(RegionModality, TracksOneHundredFramesOfSmoothMotion) {
  SyntheticScene scene({"teddy_bear"}, "fruits.jpg");
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("teddy_bear", "region"));
  RegionModality modality("region", scene.body(), scene.color_camera(), model);
  // About 2.5 degrees and 4 mm per frame, changing direction smoothly.
  auto truth_at = [](int frame) {
    const float t = 0.06f * frame;
    return MakePose(0.3f + 0.5f * std::sin(t),
                    -0.4f + 0.8f * std::sin(0.7f * t), 0.2f * std::cos(t),
                    0.06f * std::sin(0.9f * t), 0.04f * std::cos(0.6f * t),
                    1.0f + 0.1f * std::sin(0.5f * t));
  };
  scene.Render({truth_at(0)});
  testing::StartModalities({&modality}, 0);
  std::vector<float> rotations, translations;
  for (int frame = 1; frame <= 100; ++frame) {
    const Transform3fA estimate = scene.body().body2world_pose();
    scene.Render({truth_at(frame)});
    scene.body().set_body2world_pose(
        estimate);  // continue from the last estimate
    testing::TrackingStep(&scene.body(), {&modality}, frame);
    rotations.push_back(Degrees(
        RotationDifference(truth_at(frame), scene.body().body2world_pose())));
    translations.push_back(
        TranslationDifference(truth_at(frame), scene.body().body2world_pose()));
  }
  const float worst_rotation =
      *std::max_element(rotations.begin(), rotations.end());
  const float worst_translation =
      *std::max_element(translations.begin(), translations.end());
  std::nth_element(rotations.begin(), rotations.begin() + 50, rotations.end());
  std::nth_element(translations.begin(), translations.begin() + 50,
                   translations.end());
  testing::Figure(
      "100 frames: worst %.3f deg, %.2f mm; median %.3f deg, %.2f mm\n",
      worst_rotation, 1000 * worst_translation, rotations[50],
      1000 * translations[50]);
  // Never lost (RBOT's success criterion on every frame) and accurate.
  EXPECT_LT(worst_rotation, 5.0f);
  EXPECT_LT(worst_translation, 0.05f);
  EXPECT_LT(rotations[50], 1.0f);
  EXPECT_LT(translations[50], 0.003f);
}

// smooth_noisy_images: the noise estimate reads the noise added to a render
// over a photo; only an image estimated above 10 grey levels is smoothed,
// and on clean images the option changes nothing, bit for bit.
TEST(RegionModality, SmoothsOnlyImagesItMeasuresAsNoisy) {
  SyntheticScene scene({"teddy_bear"}, "fruits.jpg");
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("teddy_bear", "region"));
  auto truth_at = [](int frame) {
    const float t = 0.1f * frame;
    return MakePose(0.3f + 0.3f * std::sin(t), -0.4f + 0.4f * std::sin(t), 0.2f,
                    0.03f * std::sin(t), 0.02f * std::cos(t), 1.0f);
  };
  auto track = [&](bool smooth, float noise, std::vector<Transform3fA> *poses,
                   std::vector<float> *estimates) {
    RegionModality::Options options;
    options.smooth_noisy_images = smooth;
    RegionModality modality("region", scene.body(), scene.color_camera(), model,
                            options);
    cv::RNG rng(7);
    auto show = [&](int frame) {
      scene.Render({truth_at(frame)});
      if (noise <= 0.0f) return;
      // The same noise in each channel (a sensor's luminance noise), so
      // that the grey image carries all of it.
      cv::Mat noisy = scene.color_camera().image().clone();
      cv::Mat grey_noise(noisy.size(), CV_32FC1), gaussian;
      rng.fill(grey_noise, cv::RNG::NORMAL, 0.0, noise);
      cv::merge(std::vector<cv::Mat>(3, grey_noise), gaussian);
      cv::Mat sum;
      noisy.convertTo(sum, CV_32FC3);
      sum += gaussian;
      sum.convertTo(noisy, CV_8UC3);  // saturating
      scene.color_camera().PushImage(noisy);
    };
    show(0);
    testing::StartModalities({&modality}, 0);
    for (int frame = 1; frame <= 10; ++frame) {
      const Transform3fA estimate = scene.body().body2world_pose();
      show(frame);
      scene.body().set_body2world_pose(estimate);
      testing::TrackingStep(&scene.body(), {&modality}, frame);
      poses->push_back(scene.body().body2world_pose());
      estimates->push_back(smooth ? modality.image_noise() : -1.0f);
      EXPECT_EQ(modality.image_smoothed(), smooth && noise > 10.0f)
          << "noise " << noise << ", frame " << frame;
    }
  };
  std::vector<Transform3fA> off, on;
  std::vector<float> unused, clean;
  track(false, 0.0f, &off, &unused);
  track(true, 0.0f, &on, &clean);
  for (size_t i = 0; i < off.size(); ++i)
    EXPECT_TRUE(off[i].isApprox(on[i], 0.0f)) << "frame " << i + 1;
  for (const float noise : {5.0f, 13.0f}) {
    std::vector<Transform3fA> poses;
    std::vector<float> estimates;
    track(true, noise, &poses, &estimates);
    testing::Figure("noise %.0f grey levels: estimated %.2f (clean: %.2f)\n",
                    noise, estimates.back(), clean.back());
    for (const float e : estimates) EXPECT_NEAR(e, noise, 0.12f * noise);
  }
  for (const float e : clean) EXPECT_LT(e, 1.5f);
}

// A start a few centimetres behind the body (as a global detector's
// candidates are): with measured occlusions the depth image shows the body
// itself in front of the start's contour, so its lines are taken as
// occluded and the start is never pulled onto the body. With the
// modality's occlusion handling suspended (ColorGlobalDetector refines so)
// the same start converges.
TEST(RegionModality,
     SuspendedOcclusionHandlingLetsAStartBehindTheBodyConverge) {
  SyntheticScene scene({"milk_carton"}, "building.jpg");
  const Transform3fA truth =
      MakePose(0.5f, -0.8f, 0.3f, 0.02f, 0.01f,
               2.5f * scene.body().maximum_body_diameter());
  scene.Render({truth});
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("milk_carton", "region"));
  RegionModality::Options options;
  options.n_unoccluded_iterations = 0;  // occlusions handled at once
  RegionModality::Extras extras;
  extras.measure_occlusions = &scene.depth_camera();
  RegionModality modality("region", scene.body(), scene.color_camera(), model,
                          options, extras);
  struct Run {
    int first_lines;
    float rotation, translation;
  };
  auto run = [&](bool suspended) {
    modality.set_occlusion_handling_suspended(suspended);
    Transform3fA start = Perturb(truth, 5.0f * kPi / 180.0f, 0.01f, 3);
    start.translation().z() += 0.05f;  // behind the body
    scene.body().set_body2world_pose(start);
    testing::StartModalities({&modality}, 0);
    Run result{-1, 0.0f, 0.0f};
    for (int step = 0; step < 10; ++step) {
      testing::TrackingStep(&scene.body(), {&modality}, step);
      if (step == 0) result.first_lines = modality.n_correspondences();
    }
    result.rotation =
        Degrees(RotationDifference(truth, scene.body().body2world_pose()));
    result.translation =
        TranslationDifference(truth, scene.body().body2world_pose());
    return result;
  };
  const Run handled = run(false);
  const Run suspended = run(true);
  testing::Figure(
      "start 5 cm behind: occlusions handled %d lines at first, %.2f deg / "
      "%.1f mm after 10 steps; suspended %d lines, %.2f deg / %.1f mm\n",
      handled.first_lines, handled.rotation, 1000.0f * handled.translation,
      suspended.first_lines, suspended.rotation,
      1000.0f * suspended.translation);
  // Measured: handled 3 of 200 lines, the pose stays 56 mm off; suspended
  // 200 lines, 0.89 deg / 0.8 mm.
  EXPECT_LT(handled.first_lines, suspended.first_lines / 2);
  EXPECT_GT(handled.translation, 0.02f);
  EXPECT_LT(suspended.rotation, 1.5f);
  EXPECT_LT(suspended.translation, 0.003f);
}

TEST(RegionModality, BadInputKeepsPoseFiniteAndReportsNoLines) {
  RenderedMilkCarton carton;
  SyntheticScene &scene = carton.scene;
  const Transform3fA &truth = carton.truth;
  const RegionModel &model = carton.model;
  RegionModality modality("region", scene.body(), scene.color_camera(), model);
  testing::StartModalities({&modality}, 0);
  // A black image.
  scene.color_camera().PushImage(
      cv::Mat(512, 640, CV_8UC3, cv::Scalar(0, 0, 0)));
  testing::TrackingStep(&scene.body(), {&modality}, 1);
  EXPECT_TRUE(scene.body().body2world_pose().matrix().allFinite());
  // The body far outside the image: no valid line, zero gradient.
  scene.body().set_body2world_pose(MakePose(0, 0, 0, 5.0f, 0, 0.6f));
  modality.CalculateCorrespondences(2, 0);
  EXPECT_EQ(modality.n_correspondences(), 0);
  modality.CalculateGradientAndHessian(2, 0, 0);
  EXPECT_EQ(modality.gradient(), Vector6f::Zero());
  EXPECT_EQ(modality.hessian(), Matrix6f::Zero());
  testing::TrackingStep(&scene.body(), {&modality}, 2);
  EXPECT_TRUE(scene.body().body2world_pose().matrix().allFinite());
  // Behind the camera.
  scene.body().set_body2world_pose(MakePose(0, 0, 0, 0, 0, -0.6f));
  testing::TrackingStep(&scene.body(), {&modality}, 3);
  EXPECT_EQ(modality.n_correspondences(), 0);
  EXPECT_TRUE(scene.body().body2world_pose().matrix().allFinite());
  // A camera that has not delivered an image yet.
  ExternalColorCamera no_image("no_image", scene.color_camera().intrinsics());
  RegionModality waiting("waiting", scene.body(), no_image, model);
  scene.body().set_body2world_pose(truth);
  testing::StartModalities({&waiting}, 0);
  testing::TrackingStep(&scene.body(), {&waiting}, 0);
  EXPECT_EQ(waiting.n_correspondences(), 0);
  EXPECT_TRUE(
      testing::PosesNear(truth, scene.body().body2world_pose(), 1e-6f, 1e-6f));
  // A depth camera for measured occlusions that has no image yet: nothing
  // is measured, the lines are used.
  ExternalDepthCamera no_depth("no_depth", scene.color_camera().intrinsics(),
                               0.001f);
  RegionModality::Extras extras;
  extras.measure_occlusions = &no_depth;
  RegionModality measuring("measuring", scene.body(), scene.color_camera(),
                           model, {}, extras);
  scene.Render({truth});
  testing::StartModalities({&measuring}, 0);
  testing::TrackingStep(&scene.body(), {&measuring}, 0);
  EXPECT_GT(measuring.n_correspondences(), 100);
}

TEST(RegionModality, RejectsInconsistentConfiguration) {
  SyntheticScene scene({"milk_carton", "wood_toy"});
  RegionModel model("model", scene.body(0),
                    testing::CachedModelOptions("milk_carton", "region"));
  // A region model of another body is M3T's multi-region pattern (pen
  // demo): accepted, its points taken in the modality's body frame.
  EXPECT_NO_THROW(
      RegionModality("r", scene.body(1), scene.color_camera(), model));
  RegionModality::Options options;
  options.scales = {};
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        RegionModality("r", scene.body(0), scene.color_camera(), model,
                       options);
      },
      {"'scales'"}));
  options = {};
  options.n_histogram_bins = 10;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        RegionModality("r", scene.body(0), scene.color_camera(), model,
                       options);
      },
      {"'n_histogram_bins'", "2, 4, 8, 16, 32 or 64"}));
  RendererGeometry geometry("g");
  geometry.AddBody(scene.body(0));
  FocusedSilhouetteRenderer body_ids("s", geometry, scene.color_camera(),
                                     {&scene.body(0)});
  RegionModality::Extras extras;
  extras.region_checking = &body_ids;
  // Body ids for region checking: M3T warns and carries on, and so do we
  // (RegionCheckingWithBodyIdsComparesBodyIds).
  EXPECT_NO_THROW(RegionModality("r", scene.body(0), scene.color_camera(),
                                 model, {}, extras));
}

TEST(RegionModality, RegionCheckingWithBodyIdsComparesBodyIds) {
  RenderedMilkCarton carton;
  SyntheticScene &scene = carton.scene;
  // Region id unlike the body id, so a comparison with the wrong id fails.
  scene.body().set_region_id(static_cast<uint8_t>(scene.body().body_id() + 1));
  FocusedSilhouetteRenderer body_ids("bodies", scene.geometry(),
                                     scene.color_camera(), {&scene.body()});
  FocusedSilhouetteRendererOptions region_options;
  region_options.id_type = IDType::kRegion;
  FocusedSilhouetteRenderer region_ids("regions", scene.geometry(),
                                       scene.color_camera(), {&scene.body()},
                                       region_options);
  RegionModality::Extras by_body, by_region;
  by_body.region_checking = &body_ids;
  by_region.region_checking = &region_ids;
  RegionModality with_body_ids("b", scene.body(), scene.color_camera(),
                               carton.model, {}, by_body);
  RegionModality with_region_ids("r", scene.body(), scene.color_camera(),
                                 carton.model, {}, by_region);
  body_ids.StartRendering(/*force=*/true);
  region_ids.StartRendering(/*force=*/true);
  with_body_ids.StartModality(0, 0);
  with_region_ids.StartModality(0, 0);
  with_body_ids.CalculateCorrespondences(1, 0);
  with_region_ids.CalculateCorrespondences(1, 0);
  testing::Figure(
      "region checking: %d lines with body ids, %d with region ids\n",
      with_body_ids.n_correspondences(), with_region_ids.n_correspondences());
  // One body alone: body and region ids mark the same pixels, so the same
  // lines pass (compared with the region id, the body-id render would pass
  // none).
  EXPECT_GT(with_region_ids.n_correspondences(), 150);
  EXPECT_EQ(with_body_ids.n_correspondences(),
            with_region_ids.n_correspondences());
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// Tracks a body while a second one passes in front of it, hiding 30-50% of
// it, with no, measured (depth camera) or modeled (renderer) occlusion
// handling; returns the mean translation and rotation errors.
struct OcclusionResult {
  float mean_translation;
  float mean_rotation;
  float mean_hidden;  // over the frames in which the occluder overlaps the body
  float max_hidden;
  float worst_translation;
  float median_translation;  // over frames 15..60
  float p90_translation;
};

enum class Occlusions { kNone, kMeasured, kModeled };

OcclusionResult RunOcclusionSequence(Occlusions handling) {
  SyntheticScene scene({"teddy_bear", "teddy_bear"},
                       "home.jpg");  // a look-alike occluder
  Body &tracked = scene.body(0);
  Body &occluder = scene.body(1);
  RegionModel model("model", tracked,
                    testing::CachedModelOptions("teddy_bear", "region"));
  RendererGeometry geometry("occlusion_geometry");
  geometry.AddBody(tracked);
  geometry.AddBody(occluder);
  FocusedBasicDepthRenderer depth_renderer("depth", geometry,
                                           scene.color_camera(), {&tracked});
  RegionModality::Extras extras;
  if (handling == Occlusions::kMeasured)
    extras.measure_occlusions = &scene.depth_camera();
  if (handling == Occlusions::kModeled)
    extras.model_occlusions = &depth_renderer;
  RegionModality modality("region", tracked, scene.color_camera(), model, {},
                          extras);

  auto tracked_at = [](int frame) {
    const float t = 0.05f * frame;
    return MakePose(0.2f + 0.3f * std::sin(t),
                    -0.5f + 0.4f * std::sin(0.8f * t), 0.1f,
                    -0.1f + 0.004f * frame, 0.0f, 1.0f);
  };
  // The occluder enters after the first frames, stops in front of the body
  // and leaves again.
  auto occluder_at = [](int frame) {
    // Sweeps across, in front of the body, against its motion.
    const float x = 0.35f - 0.012f * frame;
    return MakePose(0.3f, 2.5f + 0.03f * frame, 0.0f, x, 0.05f, 0.75f);
  };
  OcclusionResult result{0, 0, 0, 0, 0, 0, 0};
  std::vector<float> translations;
  // Fraction of the body hidden at the occluder's stop: ids with and
  // without the occluder.
  int n_overlapping = 0;
  for (int frame = 15; frame <= 60; frame += 3) {
    scene.Render({tracked_at(frame), MakePose(0, 0, 0, 0, 0, -5.0f)});
    const int all = cv::countNonZero(scene.ids() == tracked.body_id());
    scene.Render({tracked_at(frame), occluder_at(frame)});
    const float hidden =
        1.0f -
        static_cast<float>(cv::countNonZero(scene.ids() == tracked.body_id())) /
            all;
    result.max_hidden = std::max(result.max_hidden, hidden);
    if (hidden > 0.05f) {
      result.mean_hidden += hidden;
      ++n_overlapping;
    }
  }
  result.mean_hidden /= std::max(n_overlapping, 1);

  scene.Render({tracked_at(0), occluder_at(0)});
  testing::StartModalities({&modality}, 0);
  int n = 0;
  for (int frame = 1; frame <= 60; ++frame) {
    const Transform3fA estimate = tracked.body2world_pose();
    scene.Render({tracked_at(frame), occluder_at(frame)});
    tracked.set_body2world_pose(
        estimate);  // the occluder keeps its true pose (known)
    testing::TrackingStep(&tracked, {&modality}, frame);
    if (frame >= 15) {
      const float t =
          TranslationDifference(tracked_at(frame), tracked.body2world_pose());
      result.mean_translation += t;
      result.worst_translation = std::max(result.worst_translation, t);
      translations.push_back(t);
      result.mean_rotation += Degrees(
          RotationDifference(tracked_at(frame), tracked.body2world_pose()));
      ++n;
    }
  }
  result.mean_translation /= n;
  result.mean_rotation /= n;
  std::sort(translations.begin(), translations.end());
  result.median_translation = translations[translations.size() / 2];
  result.p90_translation = translations[translations.size() * 9 / 10];
  return result;
}

TEST(RegionModality, MeasuredAndModeledOcclusionHandlingKeepTracking) {
  const OcclusionResult plain = RunOcclusionSequence(Occlusions::kNone);
  const OcclusionResult measured = RunOcclusionSequence(Occlusions::kMeasured);
  const OcclusionResult modeled = RunOcclusionSequence(Occlusions::kModeled);
  testing::Figure(
      "while it overlaps, the occluder hides %.0f%% of the body on average "
      "(%.0f%% at most)\n",
      100 * plain.mean_hidden, 100 * plain.max_hidden);
  for (const auto &[label, r] : {std::pair{"no occlusion handling", plain},
                                 {"measured occlusions", measured},
                                 {"modeled occlusions", modeled}})
    testing::Figure(
        "%-22s mean %.2f mm %.2f deg, median %.2f mm, p90 %.2f mm, worst "
        "%.2f mm\n",
        label, 1000 * r.mean_translation, r.mean_rotation,
        1000 * r.median_translation, 1000 * r.p90_translation,
        1000 * r.worst_translation);
  EXPECT_GE(plain.mean_hidden, 0.3f);
  EXPECT_LE(plain.mean_hidden, 0.5f);
  // The 90th percentile, not the worst frame: one frame of the 46 moves
  // by centimetres with any micrometre change of the model (measured
  // occlusions' worst was 8.7 mm with 16-bit model codes, 24.8 mm with
  // 12-bit ones; their 90th percentile 3.3 and 3.0 mm, docs/eval.md).
  for (const OcclusionResult &handled : {measured, modeled}) {
    EXPECT_LT(handled.mean_translation, plain.mean_translation);
    EXPECT_LT(handled.mean_rotation, plain.mean_rotation);
    EXPECT_LT(handled.p90_translation, 0.5f * plain.p90_translation);
  }
}

}  // namespace
}  // namespace kinetrack
