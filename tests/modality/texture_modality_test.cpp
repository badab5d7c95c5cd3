// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/modality/texture_modality.h>
#include <kinetrack/model/region_model.h>

#include <Eigen/Eigenvalues>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"
#include "../support/tracking_loop.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;
using testing::Perturb;
using testing::SyntheticScene;

constexpr float kDegree = kPi / 180.0f;

// The milk carton's printed label faces the camera: strong texture.
Transform3fA FrontPose() {
  return MakePose(0.15f, 0.35f, 0.05f, 0.0f, 0.01f, 0.55f);
}

struct TextureSetup {
  explicit TextureSetup(SyntheticScene &scene,
                        TextureModality::Options options = {})
      : silhouette("silhouette", scene.geometry(), scene.color_camera(),
                   {&scene.body()}),
        texture("texture", scene.body(), scene.color_camera(), silhouette,
                options) {}
  FocusedSilhouetteRenderer silhouette;
  TextureModality texture;
};

TEST(TextureModality, GradientAndHessianMatchFiniteDifferences) {
  SyntheticScene scene({"milk_carton"});
  const Transform3fA truth = FrontPose();
  scene.Render({truth});
  TextureSetup setup(scene);
  TextureModality &texture = setup.texture;
  testing::StartModalities({&texture}, 0);
  ASSERT_GT(texture.keyframes().front().points_f_body.size(), 60u);
  const int corr = 1;
  const Transform3fA start = Perturb(truth, 0.03f, 0.004f, 5);
  scene.body().set_body2world_pose(start);
  texture.CalculateCorrespondences(0, 0);
  texture.CalculateCorrespondences(0, corr);
  ASSERT_GT(texture.n_correspondences(), 40);
  texture.CalculateGradientAndHessian(0, corr, 0);
  const Vector6f gradient = texture.gradient();
  const Matrix6f hessian = texture.hessian();

  auto objective = [&](const Vector6f &theta) {
    scene.body().set_body2world_pose(start * PoseIncrement(theta));
    return static_cast<double>(texture.LogLikelihood(corr));
  };
  const Vector6f numeric_gradient = testing::NumericGradient(objective, 1e-4);
  scene.body().set_body2world_pose(start);
  EXPECT_LT((numeric_gradient - gradient).norm(), 2e-2 * gradient.norm())
      << "analytic " << gradient.transpose() << "\nnumeric  "
      << numeric_gradient.transpose();

  // The Hessian (Gauss-Newton with Tukey weights) is checked against the
  // exact second derivative where residuals vanish, in the next test; here
  // it must be symmetric and negative definite.
  EXPECT_TRUE(hessian.isApprox(hessian.transpose(), 1e-5f));
  EXPECT_LT(
      Eigen::SelfAdjointEigenSolver<Matrix6f>(hessian).eigenvalues().maxCoeff(),
      0.0f);
}

TEST(TextureModality, ExactCorrespondencesGiveZeroGradientAndTheExactHessian) {
  SyntheticScene scene({"milk_carton"});
  const Transform3fA truth = FrontPose();
  scene.Render({truth});
  TextureSetup setup(scene);
  // Points on the body projected exactly: the truth is a stationary point
  // and the Gauss-Newton Hessian is the exact one there.
  std::vector<TextureModality::Correspondence> exact;
  const Intrinsics k = scene.color_camera().intrinsics();
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3f p(0.04f * std::sin(i * 1.3f),
                            0.12f * std::cos(i * 0.7f),
                            0.04f * std::sin(i * 2.1f));
    const Eigen::Vector3f x = truth * p;
    exact.push_back({p, Eigen::Vector2f(x.x() * k.f_u / x.z() + k.pp_x,
                                        x.y() * k.f_v / x.z() + k.pp_y)});
  }
  setup.texture.set_correspondences(exact);
  scene.body().set_body2world_pose(truth);
  setup.texture.CalculateGradientAndHessian(0, 1, 0);
  EXPECT_LT(setup.texture.gradient().norm(), 1e-2f);
  const Matrix6f hessian = setup.texture.hessian();
  const double h = 1e-3;
  Matrix6f numeric;
  auto objective = [&](const Vector6f &theta) {
    scene.body().set_body2world_pose(truth * PoseIncrement(theta));
    return static_cast<double>(setup.texture.LogLikelihood(1));
  };
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      Vector6f a = Vector6f::Zero(), b = Vector6f::Zero();
      a(i) = static_cast<float>(h);
      b(j) = static_cast<float>(h);
      numeric(i, j) =
          static_cast<float>((objective(a + b) - objective(a - b) -
                              objective(b - a) + objective(-a - b)) /
                             (4 * h * h));
    }
  EXPECT_LT((numeric - hessian).norm(), 2e-2f * hessian.norm())
      << "analytic\n"
      << hessian << "\nnumeric\n"
      << numeric;
}

// Texture alone, keyframe at the start pose, the body then moved by 5
// degrees and 1 cm. ORB keypoints are located to about a pixel of their
// pyramid level in the focused crop: at M3T's default focused_image_size
// (200) this object (~350 px wide) is downsampled and texture alone recovers
// the pose to about a degree (tilt and depth are the weakly observed
// directions); with a crop at the image's resolution (400) to a few tenths.
constexpr float kStartRotation = 5.0f * kDegree;
constexpr float kStartTranslation = 0.01f;

struct TextureAloneResult {
  float worst_rotation = 0.0f, worst_translation = 0.0f;
  float mean_rotation = 0.0f, mean_translation = 0.0f;
};

TextureAloneResult TrackTextureAlone(int focused_image_size) {
  SyntheticScene scene({"milk_carton"});
  // Two printed faces of the carton towards the camera.
  const Transform3fA keyframe_pose =
      MakePose(0.15f, 0.8f, 0.05f, 0.0f, 0.01f, 0.55f);
  scene.Render({keyframe_pose});
  TextureModality::Options options;
  options.focused_image_size = focused_image_size;
  TextureSetup setup(scene, options);
  testing::StartModalities({&setup.texture}, 0);
  TextureAloneResult result;
  const int n_trials = 6;
  for (uint32_t seed = 1; seed <= n_trials; ++seed) {
    const Transform3fA truth =
        Perturb(keyframe_pose, kStartRotation, kStartTranslation, seed);
    scene.Render({truth});
    scene.body().set_body2world_pose(keyframe_pose);
    testing::LoopOptions loop;
    loop.n_corr_iterations = 4;
    for (int step = 0; step < 6; ++step)
      testing::TrackingStep(&scene.body(), {&setup.texture}, step, loop);
    const PoseError e = ComputePoseError(scene.body().body2world_pose(), truth);
    testing::Figure(
        "focused_image_size %d, trial %u: %.2f deg %.2f mm with %d "
        "correspondences\n",
        focused_image_size, seed, e.rotation / kDegree, 1000 * e.translation,
        setup.texture.n_correspondences());
    EXPECT_GT(setup.texture.n_correspondences(), 25) << "trial " << seed;
    result.worst_rotation = std::max(result.worst_rotation, e.rotation);
    result.worst_translation =
        std::max(result.worst_translation, e.translation);
    result.mean_rotation += e.rotation / n_trials;
    result.mean_translation += e.translation / n_trials;
    // Back to the keyframe for the next trial.
    scene.body().set_body2world_pose(keyframe_pose);
    scene.Render({keyframe_pose});
    testing::StartModalities({&setup.texture}, 0);
  }
  return result;
}

// "Converges" as fractions of the starting error: with the crop at image
// resolution every trial ends below a sixth of it; at M3T's crop every trial
// below half and the trials' mean below a third.
TEST(TextureModality, TextureAloneConvergesFromFiveDegreesAndOneCentimetre) {
  const TextureAloneResult native = TrackTextureAlone(400);
  EXPECT_LT(native.worst_rotation, kStartRotation / 6.0f);
  EXPECT_LT(native.worst_translation, kStartTranslation / 6.0f);
  const TextureAloneResult fallback = TrackTextureAlone(200);  // M3T default
  EXPECT_LT(fallback.worst_rotation, kStartRotation / 2.0f);
  EXPECT_LT(fallback.worst_translation, kStartTranslation / 2.0f);
  EXPECT_LT(fallback.mean_rotation, kStartRotation / 3.0f);
  EXPECT_LT(fallback.mean_translation, kStartTranslation / 3.0f);
}

// In-plane rotation of 20 degrees per frame with some tilt: RBOT-protocol
// successes (reset to the truth after a failure) of region alone and of
// region + texture.
TEST(TextureModality, FastInPlaneRotationTracksBetterWithTexture) {
  SyntheticScene scene({"milk_carton"}, "home.jpg");
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("milk_carton", "region"));
  RegionModality region("region", scene.body(), scene.color_camera(), model);
  TextureSetup setup(scene);
  const int n_frames = 80;
  auto truth = [](int frame) {
    const float t = static_cast<float>(frame);
    Transform3fA pose = FrontPose();
    pose.linear() =
        ExpSO3(Eigen::Vector3f(0.0f, 0.0f, 20.0f * kDegree * t)) *
        pose.linear() *
        ExpSO3(Eigen::Vector3f(0.1f * std::sin(t / 5.0f), 0.0f, 0.0f));
    pose.translation() +=
        Eigen::Vector3f(0.02f * std::sin(t / 7.0f), 0.0f, 0.0f);
    return pose;
  };
  const SuccessCriterion criterion;
  auto run = [&](const std::vector<Modality *> &modalities) {
    scene.Render({truth(0)});
    testing::StartModalities(modalities, 0);
    int successes = 0;
    for (int frame = 1; frame < n_frames; ++frame) {
      const Transform3fA estimate = scene.body().body2world_pose();
      scene.Render({truth(frame)});
      scene.body().set_body2world_pose(estimate);
      testing::TrackingStep(&scene.body(), modalities, frame);
      if (criterion(
              ComputePoseError(scene.body().body2world_pose(), truth(frame)))) {
        ++successes;
      } else {
        scene.body().set_body2world_pose(truth(frame));
        testing::StartModalities(modalities, frame);
      }
    }
    return successes;
  };
  const int region_only = run({&region});
  const int keyframes_before = setup.texture.n_keyframes_taken();
  const int fused = run({&region, &setup.texture});
  testing::Figure(
      "fast in-plane rotation: region %d / %d, region + texture %d / %d, "
      "%d keyframes\n",
      region_only, n_frames - 1, fused, n_frames - 1,
      setup.texture.n_keyframes_taken() - keyframes_before);
  EXPECT_GT(fused, region_only);
  EXPECT_GE(fused, n_frames - 3);
  // 20 degrees per frame and a 10 degree limit: a new keyframe at least
  // every other frame (resets start one too).
  EXPECT_GE(setup.texture.n_keyframes_taken() - keyframes_before,
            (n_frames - 1) / 2);
}

TEST(TextureModality, NoKeypointsLeaveTheOtherModalitiesInCharge) {
  SyntheticScene scene({"milk_carton"});
  // A uniform grey image has no keypoints at all.
  const Transform3fA truth = MakePose(0.15f, 0.8f, 0.05f, 0.0f, 0.01f, 0.55f);
  scene.Render({truth});
  scene.color_camera().PushImage(cv::Mat(scene.color_camera().image().size(),
                                         CV_8UC3, cv::Scalar(128, 128, 128)));
  TextureSetup setup(scene);
  testing::StartModalities({&setup.texture}, 0);
  EXPECT_TRUE(setup.texture.keyframes().front().points_f_body.empty());
  setup.texture.CalculateCorrespondences(0, 0);
  setup.texture.CalculateGradientAndHessian(0, 0, 0);
  EXPECT_EQ(setup.texture.n_correspondences(), 0);
  EXPECT_TRUE(setup.texture.gradient().isZero());
  EXPECT_TRUE(setup.texture.hessian().isZero());
  setup.texture.CalculateResults(0);

  // A camera that has not delivered an image yet: no keypoints either.
  ExternalColorCamera no_image("no_image", scene.color_camera().intrinsics());
  FocusedSilhouetteRenderer silhouette("no_image_silhouette", scene.geometry(),
                                       no_image, {&scene.body()});
  TextureModality waiting("waiting", scene.body(), no_image, silhouette);
  testing::StartModalities({&waiting}, 0);
  waiting.CalculateCorrespondences(0, 0);
  EXPECT_EQ(waiting.n_correspondences(), 0);
  EXPECT_TRUE(waiting.keyframes().front().points_f_body.empty());

  // With the region modality on the real image, tracking still converges.
  scene.Render({truth});
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("milk_carton", "region"));
  RegionModality region("region", scene.body(), scene.color_camera(), model);
  scene.body().set_body2world_pose(truth);
  testing::StartModalities({&region}, 0);
  scene.body().set_body2world_pose(Perturb(truth, 4.0f * kDegree, 0.01f, 3));
  for (int step = 0; step < 4; ++step)
    testing::TrackingStep(&scene.body(), {&region, &setup.texture}, step);
  const PoseError e = ComputePoseError(scene.body().body2world_pose(), truth);
  EXPECT_TRUE(scene.body().body2world_pose().matrix().allFinite());
  EXPECT_LT(e.rotation, 1.5f * kDegree);
  EXPECT_LT(e.translation, 0.005f);
}

// A textureless object (the coffee brewer has plain materials) over a
// textured photo: the background's keypoints are not the body's, so the
// texture modality has (almost) nothing to say and region tracking
// converges as alone.
TEST(TextureModality, TexturelessObjectLeavesRegionInCharge) {
  SyntheticScene scene({"coffee_brewer"}, "home.jpg");
  const Transform3fA truth = MakePose(0.3f, 0.6f, 0.1f, 0.0f, 0.0f, 0.6f);
  scene.Render({truth});
  TextureSetup setup(scene);
  RegionModel model("model", scene.body(),
                    testing::CachedModelOptions("coffee_brewer", "region"));
  RegionModality region("region", scene.body(), scene.color_camera(), model);
  scene.body().set_body2world_pose(truth);
  testing::StartModalities({&region, &setup.texture}, 0);
  const size_t keyframe_points =
      setup.texture.keyframes().front().points_f_body.size();
  testing::Figure("textureless body: %zu keyframe points\n", keyframe_points);
  EXPECT_LT(keyframe_points, 15u);
  scene.body().set_body2world_pose(Perturb(truth, 4.0f * kDegree, 0.01f, 2));
  for (int step = 0; step < 4; ++step)
    testing::TrackingStep(&scene.body(), {&region, &setup.texture}, step);
  EXPECT_TRUE(scene.body().body2world_pose().matrix().allFinite());
  const PoseError e = ComputePoseError(scene.body().body2world_pose(), truth);
  testing::Figure(
      "region + texture on a textureless body: %.2f deg %.2f mm, %d "
      "texture correspondences\n",
      e.rotation / kDegree, 1000 * e.translation,
      setup.texture.n_correspondences());
  EXPECT_LT(e.rotation, 1.5f * kDegree);
  EXPECT_LT(e.translation, 0.005f);
}

// A keyframe due at the end of a step takes the keypoints the step detected
// in the same image where the body stayed within the region detected in;
// it detects again where the body left it.
TEST(TextureModality, AKeyframeReusesTheStepsDetectionWhereTheBodyStayed) {
  SyntheticScene scene({"milk_carton"});
  const Transform3fA first = MakePose(0.15f, 0.8f, 0.05f, 0.0f, 0.01f, 0.55f);
  scene.Render({first});
  TextureSetup setup(scene);
  TextureModality &texture = setup.texture;
  testing::StartModalities({&texture}, 0);
  EXPECT_EQ(texture.n_detections(), 1);
  // A fresh modality's keyframe at `pose` in the current image, to compare.
  auto fresh_keyframe_points = [&](const Transform3fA &pose) {
    scene.body().set_body2world_pose(pose);
    TextureSetup fresh(scene);
    testing::StartModalities({&fresh.texture}, 0);
    return fresh.texture.keyframes().front().points_f_body.size();
  };
  // The body turned by 12 deg (more than the keyframe's 10): the step's pose
  // is the truth, and 1 mm from it at the end of the step, still inside the
  // region: one detection per image.
  Transform3fA truth = first;
  for (int frame = 1; frame <= 3; ++frame) {
    truth = truth * testing::MakePose(0.0f, 0.21f, 0.0f, 0.0f, 0.0f, 0.0f);
    scene.Render({truth});
    scene.body().set_body2world_pose(truth);
    texture.CalculateCorrespondences(frame, 0);
    const Transform3fA moved =
        testing::MakePose(0.0f, 0.0f, 0.0f, 0.001f, 0.0f, 0.0f) * truth;
    scene.body().set_body2world_pose(moved);
    texture.CalculateResults(frame);
    EXPECT_EQ(texture.n_keyframes_taken(), 1 + frame);
    EXPECT_EQ(texture.n_detections(), 1 + frame);
    const size_t reused = texture.keyframes().front().points_f_body.size();
    const size_t fresh = fresh_keyframe_points(moved);
    testing::Figure("frame %d: keyframe of %zu points, %zu detected afresh\n",
                    frame, reused, fresh);
    EXPECT_GT(reused, 40u);
    EXPECT_NEAR(static_cast<float>(reused), static_cast<float>(fresh),
                0.15f * fresh);
  }
  // The step ends 8 cm away, outside the region: the keyframe detects again.
  truth = truth * testing::MakePose(0.0f, 0.21f, 0.0f, 0.0f, 0.0f, 0.0f);
  scene.Render({truth});
  scene.body().set_body2world_pose(truth);
  texture.CalculateCorrespondences(4, 0);
  EXPECT_EQ(texture.n_detections(), 5);
  scene.body().set_body2world_pose(
      testing::MakePose(0.0f, 0.0f, 0.0f, 0.08f, 0.0f, 0.0f) * truth);
  texture.CalculateResults(4);
  EXPECT_EQ(texture.n_keyframes_taken(), 5);
  EXPECT_EQ(texture.n_detections(), 6);
}

TEST(TextureModality, RejectsUnavailableDescriptorsAndForeignRenderers) {
  TextureModality::Options options;
  options.descriptor_type = DescriptorType::kOrbCuda;
  try {
    options.Validate();
    FAIL();
  } catch (const Error &e) {
    EXPECT_NE(std::string(e.what()).find("CUDA"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("descriptor_type"), std::string::npos);
  }
  // A number M3T does not have is one error listing the valid ones; names
  // read as the numbers do.
  const std::filesystem::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "nine.yaml", "%YAML:1.2\ndescriptor_type: 9\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        ReadOptionsFromMetafile<TextureModality::Options>(dir / "nine.yaml");
      },
      {"descriptor_type",
       "expected one of 0 (BRISK), 1 (DAISY), 2 (FREAK), "
       "3 (SIFT), 4 (ORB), 5 (ORB_CUDA), 6 (SIFT_CUDA), got '9'"}));
  testing::WriteTextFile(dir / "sift.yaml",
                         "%YAML:1.2\ndescriptor_type: SIFT\n");
  EXPECT_EQ(ReadOptionsFromMetafile<TextureModality::Options>(dir / "sift.yaml")
                .descriptor_type,
            DescriptorType::kSift);
  options.descriptor_type = DescriptorType::kOrb;
  options.n_keyframes = 0;
  EXPECT_THROW(options.Validate(), Error);

  SyntheticScene scene({"milk_carton", "penbox"});
  FocusedSilhouetteRenderer other("other", scene.geometry(),
                                  scene.color_camera(), {&scene.body(1)});
  try {
    TextureModality texture("texture", scene.body(0), scene.color_camera(),
                            other);
    FAIL();
  } catch (const Error &e) {
    EXPECT_NE(std::string(e.what()).find(
                  "its silhouette renderer 'other' must reference body"),
              std::string::npos)
        << e.what();
  }
  {
    // A renderer a modality was built on keeps the modality's body.
    FocusedSilhouetteRenderer own("own", scene.geometry(), scene.color_camera(),
                                  {&scene.body(0)});
    TextureModality texture("texture", scene.body(0), scene.color_camera(),
                            own);
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { own.RemoveReferencedBody(scene.body(0).name()); },
        {"renderer 'own': body '" + scene.body(0).name() +
         "' cannot be removed, TextureModality 'texture' needs it"}));
    EXPECT_TRUE(own.IsBodyReferenced(scene.body(0).name()));
  }
  // SIFT and BRISK are built in OpenCV 4.6 and find points on the label.
  for (const DescriptorType type :
       {DescriptorType::kBrisk, DescriptorType::kSift}) {
    TextureModality::Options o;
    o.descriptor_type = type;
    scene.Render({FrontPose(), MakePose(0, 0, 0, 0.5f, 0.5f, -1.0f)});
    FocusedSilhouetteRenderer silhouette(
        "silhouette", scene.geometry(), scene.color_camera(), {&scene.body(0)});
    TextureModality texture("texture", scene.body(0), scene.color_camera(),
                            silhouette, o);
    testing::StartModalities({&texture}, 0);
    EXPECT_GT(texture.keyframes().front().points_f_body.size(), 20u)
        << "descriptor_type " << DescriptorTypeName(type);
  }
}

}  // namespace
}  // namespace kinetrack
