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
// A restart after a lost frame is the step's own iteration unless
// `restart_later`: then it counts as a new start, which knows no motion.
RunErrors Track(const std::string &object,
                const std::vector<Transform3fA> &truth, float motion_prediction,
                bool restart_later = false,
                bool hold_unobserved_motion = true) {
  testing::SyntheticScene scene({object}, "building.jpg");
  Body::Options body_options;
  body_options.geometry_path = testing::ObjectMesh(object);
  Body body(object, body_options);
  RegionModel model("region_model", body,
                    testing::CachedModelOptions(object, "region"));
  RegionModality region("region", body, scene.color_camera(), model);
  Link link("link", &body, {&region});
  Optimizer optimizer("optimizer", link);
  TrackerOptions options;
  options.n_corr_iterations = 7;
  options.motion_prediction = motion_prediction;
  options.hold_unobserved_motion = hold_unobserved_motion;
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
      tracker.ExecuteStartingStep(static_cast<int>(frame) +
                                  (restart_later ? 1000 : 0));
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
  // 23 deg and 60 mm per frame, faster than the dev sets' bursts (16 deg):
  // of the speeds tried (x 0.6 to 2.5 for kitchen_scale, creamer and
  // tv_remote) only such motion makes the plain tracker lose frames on
  // rendered constant motion (at x 1.6-2.0 it loses one, at the dev sets'
  // mean motion none); the dev sets' gain (docs/eval.md) comes from their
  // bursts.
  const std::vector<Transform3fA> truth =
      ConstantVelocityThenStop(12, 0, 0.7f, 2.5f);
  const RunErrors plain = Track("kitchen_scale", truth, 0.0f);
  const RunErrors predicted = Track("kitchen_scale", truth, 0.5f);
  testing::Figure(
      "23 deg + 60 mm per frame: plain %.2f deg / %.1f mm mean, %d of 12 "
      "lost; prediction 0.5: %.2f deg / %.1f mm, %d lost\n",
      plain.mean_rotation * 180.0f / kPi, plain.mean_translation * 1e3f,
      plain.n_lost, predicted.mean_rotation * 180.0f / kPi,
      predicted.mean_translation * 1e3f, predicted.n_lost);
  EXPECT_GE(plain.n_lost, 3);
  EXPECT_LE(predicted.n_lost, plain.n_lost - 3);
  EXPECT_LT(predicted.mean_rotation, 0.5f * plain.mean_rotation);
}

TEST(MotionPrediction, KeepsTheMotionThroughARestartAfterALostFrame) {
  // The creamer turns 14 deg and moves 36 mm per frame, partly about axes
  // its near-symmetric silhouette barely shows: the region modality follows
  // little of the turn, and the prediction carries it. The RBOT protocol
  // restarts a lost frame at the truth; a start that knew no motion left
  // the next frame unpredicted, so a loss was followed by another (on the
  // hard dev sets 46 of 143 failures followed a failure, docs/eval.md).
  // The speed is chosen from a grid (1.0-3.5x for kitchen_scale, creamer
  // and tv_remote, 20 frames each, measured without the hold): keeping the
  // motion never lost more frames; 1.5x on the creamer differs by 4, the
  // largest differences (5) came at 2-3.5x.
  // Four sequences, summed: one sequence's count moves by 2 with any
  // micrometre change of the model (the creamer at 1.5x: 10 against 6 lost
  // with 16-bit model codes, 10 against 8 with 12-bit ones; docs/eval.md).
  // Without holding unobserved motion, which hides part of the difference.
  int cleared_lost = 0, kept_lost = 0;
  float cleared_rotation = 0.0f, kept_rotation = 0.0f;
  for (const auto &[object, speed] :
       std::vector<std::pair<std::string, float>>{{"creamer", 1.5f},
                                                  {"creamer", 1.3f},
                                                  {"creamer", 2.0f},
                                                  {"tv_remote", 2.0f}}) {
    const std::vector<Transform3fA> truth =
        ConstantVelocityThenStop(20, 0, 0.7f, speed);
    const RunErrors cleared = Track(object, truth, 0.5f, true, false);
    const RunErrors kept = Track(object, truth, 0.5f, false, false);
    testing::Figure(
        "%s at %.1fx (%.0f deg + %.0f mm per frame), restarts after lost "
        "frames: motion cleared %d of 20 lost, %.2f deg mean; kept %d lost, "
        "%.2f deg\n",
        object.c_str(), speed, 9.2f * speed, 24.0f * speed, cleared.n_lost,
        cleared.mean_rotation * 180.0f / kPi, kept.n_lost,
        kept.mean_rotation * 180.0f / kPi);
    cleared_lost += cleared.n_lost;
    kept_lost += kept.n_lost;
    cleared_rotation += cleared.mean_rotation;
    kept_rotation += kept.mean_rotation;
  }
  // Measured: 42 against 31 lost (16-bit codes), 41 against 33 (12-bit).
  EXPECT_LE(kept_lost, cleared_lost - 5);
  EXPECT_LT(kept_rotation, 0.7f * cleared_rotation);
}

TEST(MotionPrediction, HoldsTheMotionTheModalitiesDoNotSee) {
  // The creamer at 11 deg and 28 mm per frame (restarts after lost
  // frames, as the RBOT protocol): part of its turn its silhouette barely
  // shows, and there the applied half of the velocity used to become the
  // whole velocity of the next frame. Over a grid of such rendered motions
  // (creamer, tv_remote, kitchen_scale, coffee_mug; 7-18 deg per frame,
  // 0.7-1.1 m, 28 sequences of 20 frames) holding lost 101 frames against
  // 112; this one shows it most. The hard dev sets' gain is in docs/eval.md.
  // Five sequences of that grid, summed: one sequence's count moves by 2
  // with any micrometre change of the model (the creamer at 1.2x: 5
  // against 2 lost with 16-bit model codes, 3 against 3 with 12-bit ones;
  // docs/eval.md).
  int plain_lost = 0, held_lost = 0;
  float plain_rotation = 0.0f, held_rotation = 0.0f;
  for (const auto &[object, speed] :
       std::vector<std::pair<std::string, float>>{{"creamer", 1.2f},
                                                  {"creamer", 1.0f},
                                                  {"creamer", 1.4f},
                                                  {"tv_remote", 1.2f},
                                                  {"kitchen_scale", 1.5f}}) {
    const std::vector<Transform3fA> truth =
        ConstantVelocityThenStop(20, 0, 0.7f, speed);
    const RunErrors plain = Track(object, truth, 0.5f, false, false);
    const RunErrors held = Track(object, truth, 0.5f, false, true);
    testing::Figure(
        "%s at %.1fx: velocity shrunk to the applied half %d of 20 lost, "
        "%.2f deg mean; held %d lost, %.2f deg\n",
        object.c_str(), speed, plain.n_lost, plain.mean_rotation * 180.0f / kPi,
        held.n_lost, held.mean_rotation * 180.0f / kPi);
    plain_lost += plain.n_lost;
    held_lost += held.n_lost;
    plain_rotation += plain.mean_rotation;
    held_rotation += held.mean_rotation;
  }
  // Measured: 21 against 10 lost (16-bit codes), 14 against 10 (12-bit);
  // the mean rotation error 22% and 10% lower.
  EXPECT_LE(held_lost, plain_lost - 3);
  EXPECT_LT(held_rotation, 0.95f * plain_rotation);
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
    testing::Figure("still frame %zu: %.2f deg, %.1f mm\n", i - 7,
                    e.rotation * 180.0f / kPi, e.translation * 1e3f);
    EXPECT_TRUE(SuccessCriterion{}(e)) << "still frame " << i - 7;
  }
  const PoseError &last = predicted.frames.back();
  EXPECT_LT(last.rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(last.translation, 0.005f);
}

// The prediction itself, without rendering: an optimizer without
// modalities keeps whatever pose the tracker gives it, so the pose after a
// step is exactly the prediction.
class PredictionGate : public ::testing::Test {
 protected:
  PredictionGate()
      : body_("kitchen_scale", BodyOptions()),
        link_("link", &body_, {}),
        optimizer_("optimizer", link_) {}
  static Body::Options BodyOptions() {
    Body::Options options;
    options.geometry_path =
        testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
    return options;
  }
  // Starts at `start`, is moved to `moved` (as a tracking step would), and
  // returns the pose the next step predicts.
  Transform3fA PredictAfter(const Transform3fA &start,
                            const Transform3fA &moved) {
    TrackerOptions options;
    options.motion_prediction = 0.5f;
    TrackerComponents components;
    components.optimizers = {&optimizer_};
    Tracker tracker("tracker", components, options);
    optimizer_.SetRootLinkPose(start, true);
    tracker.StartTracking();
    tracker.ExecuteStartingStep(0);
    optimizer_.SetRootLinkPose(moved);
    tracker.ExecuteTrackingStep(1);  // records start -> moved
    tracker.ExecuteTrackingStep(2);  // predicts from it
    return body_.body2world_pose();
  }
  // As PredictAfter, but the moved pose is corrected to `corrected` by a
  // start in `restart_iteration` (the step's own iteration is 1).
  Transform3fA PredictAfterRestart(const Transform3fA &start,
                                   const Transform3fA &moved,
                                   const Transform3fA &corrected,
                                   int restart_iteration) {
    TrackerOptions options;
    options.motion_prediction = 0.5f;
    TrackerComponents components;
    components.optimizers = {&optimizer_};
    Tracker tracker("tracker", components, options);
    optimizer_.SetRootLinkPose(start, true);
    tracker.StartTracking();
    tracker.ExecuteStartingStep(0);
    optimizer_.SetRootLinkPose(moved);
    tracker.ExecuteTrackingStep(1);
    optimizer_.SetRootLinkPose(corrected, true);
    tracker.StartTracking();
    tracker.ExecuteStartingStep(restart_iteration);
    tracker.ExecuteTrackingStep(restart_iteration + 1);
    return body_.body2world_pose();
  }
  Body body_;
  Link link_;
  Optimizer optimizer_;
};

// A modality with a fixed information matrix and no gradient: the step
// keeps whatever pose the prediction gives, and the tracker sees which
// directions it informs.
class FixedInformation : public Modality {
 public:
  FixedInformation(const Body &body, const Matrix6f &information)
      : Modality("fixed_information", body), information_(information) {}
  void StartModality(int, int) override {}
  void CalculateCorrespondences(int, int) override {}
  void CalculateResults(int) override {}
  void CalculateGradientAndHessian(int, int, int) override {
    gradient_.setZero();
    hessian_ = -information_;
  }
  std::vector<const Camera *> cameras() const override { return {}; }
  int n_correspondences() const override { return 1; }

 private:
  Matrix6f information_;
};

// Moves the body by `turn` (body frame) and `shift` (world frame) in step
// 1, lets the step of frame 2 keep the predicted pose, and returns the
// pose frame 3 predicts.
Transform3fA PredictThirdFrame(const Matrix6f &information, bool hold,
                               const Eigen::Vector3f &turn,
                               const Eigen::Vector3f &shift,
                               Transform3fA *second) {
  Body::Options body_options;
  body_options.geometry_path =
      testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
  Body body("kitchen_scale", body_options);
  FixedInformation modality(body, information);
  Link link("link", &body, {&modality});
  Optimizer optimizer("optimizer", link);
  TrackerOptions options;
  options.motion_prediction = 0.5f;
  options.hold_unobserved_motion = hold;
  TrackerComponents components;
  components.optimizers = {&optimizer};
  Tracker tracker("tracker", components, options);
  const Transform3fA start = MakePose(0.4f, -0.6f, 0.2f, -0.1f, 0.02f, 0.6f);
  optimizer.SetRootLinkPose(start, true);
  tracker.StartTracking();
  tracker.ExecuteStartingStep(0);
  Transform3fA moved = start;
  moved.linear() = start.linear() * ExpSO3(turn);
  moved.translation() += shift;
  optimizer.SetRootLinkPose(moved);
  tracker.ExecuteTrackingStep(1);  // records start -> moved
  tracker.ExecuteTrackingStep(2);  // predicts half of it, keeps it
  *second = body.body2world_pose();
  tracker.ExecuteTrackingStep(3);
  return body.body2world_pose();
}

TEST(HoldUnobservedMotion, KeepsTheVelocityWhereNoModalityInforms) {
  // Uninformed: the rotation about the body's z, and the translation along
  // world x (the information is in the body frame: world x at the start
  // pose's rotation). Every other direction is informed far above the
  // default Tikhonov terms (1000 / 30000). Frame 3 then predicts half the
  // whole first motion in the uninformed directions and half of the
  // applied half in the others.
  const Eigen::Vector3f turn(0.1f, -0.08f, 0.12f);
  const Eigen::Vector3f shift(0.01f, 0.0f, 0.0f);
  const Eigen::Matrix3f r =
      MakePose(0.4f, -0.6f, 0.2f, -0.1f, 0.02f, 0.6f).linear();
  Matrix6f information = Matrix6f::Zero();
  information.topLeftCorner<3, 3>().diagonal() << 1e9f, 1e9f, 0.0f;
  information.bottomRightCorner<3, 3>() =
      r.transpose() * Eigen::Vector3f(0.0f, 1e11f, 1e11f).asDiagonal() * r;
  Transform3fA second;
  const Transform3fA held =
      PredictThirdFrame(information, true, turn, shift, &second);
  const Transform3fA shrunk =
      PredictThirdFrame(information, false, turn, shift, &second);
  // Without holding: frame 3 applies half of frame 2's motion (itself half
  // of the first).
  Eigen::Vector3f quarter_turn = 0.25f * turn;
  Transform3fA expected_shrunk = second;
  expected_shrunk.linear() = second.linear() * ExpSO3(quarter_turn);
  expected_shrunk.translation() += 0.25f * shift;
  EXPECT_LT((shrunk.matrix() - expected_shrunk.matrix()).cwiseAbs().maxCoeff(),
            1e-5f);
  // Holding: the uninformed parts keep the whole velocity, so frame 3
  // applies half of it (rotation about z; world x), the informed parts a
  // quarter. The body turns between the frames, so the body frames of the
  // information and of the motions differ slightly: to 2e-3.
  const Eigen::Vector3f held_turn(0.25f * turn.x(), 0.25f * turn.y(),
                                  0.5f * turn.z());
  Transform3fA expected_held = second;
  expected_held.linear() = second.linear() * ExpSO3(held_turn);
  expected_held.translation() += 0.5f * shift;
  EXPECT_LT((held.matrix() - expected_held.matrix()).cwiseAbs().maxCoeff(),
            2e-3f);
  EXPECT_GT((held.matrix() - expected_shrunk.matrix()).cwiseAbs().maxCoeff(),
            4e-3f);
}

TEST_F(PredictionGate, HalfTheLastMotionIsAppliedBeforeTheStep) {
  const Transform3fA start = MakePose(0.4f, -0.6f, 0.2f, -0.1f, 0.02f, 0.6f);
  const Eigen::Vector3f turn(0.0f, 0.0f, 0.2f);  // body frame, rad
  const Eigen::Vector3f shift(0.01f, -0.004f, 0.002f);  // world frame, m
  Transform3fA moved = start;
  moved.linear() = start.linear() * ExpSO3(turn);
  moved.translation() += shift;
  Transform3fA expected = moved;
  expected.linear() = moved.linear() * ExpSO3(Eigen::Vector3f(0.5f * turn));
  expected.translation() += 0.5f * shift;
  const Transform3fA predicted = PredictAfter(start, moved);
  EXPECT_LT((predicted.matrix() - expected.matrix()).cwiseAbs().maxCoeff(),
            1e-5f);
}

TEST_F(PredictionGate, ARestartThatCorrectsAStepKeepsTheMotion) {
  // The step of iteration 1 found `moved`; a start in the same iteration
  // corrects it to `corrected`: the next step predicts half the motion from
  // `start` to `corrected`. A start in a later iteration predicts nothing.
  const Transform3fA start = MakePose(0.4f, -0.6f, 0.2f, -0.1f, 0.02f, 0.6f);
  const Transform3fA moved = MakePose(0.4f, -0.6f, 0.25f, -0.1f, 0.02f, 0.6f);
  const Eigen::Vector3f turn(0.1f, 0.0f, -0.15f);
  const Eigen::Vector3f shift(-0.008f, 0.006f, 0.003f);
  Transform3fA corrected = start;
  corrected.linear() = start.linear() * ExpSO3(turn);
  corrected.translation() += shift;
  Transform3fA expected = corrected;
  expected.linear() = corrected.linear() * ExpSO3(Eigen::Vector3f(0.5f * turn));
  expected.translation() += 0.5f * shift;
  const Transform3fA same = PredictAfterRestart(start, moved, corrected, 1);
  EXPECT_LT((same.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-5f);
  const Transform3fA later = PredictAfterRestart(start, moved, corrected, 2);
  EXPECT_LT((later.matrix() - corrected.matrix()).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST_F(PredictionGate, ImplausibleLastMotionsAreNotExtrapolated) {
  // Beyond the gates (0.6 rad, half the body's diameter per frame) the
  // last motion is taken for a bad step: the next step starts where it is.
  const Transform3fA start = MakePose(0.4f, -0.6f, 0.2f, -0.1f, 0.02f, 0.6f);
  Transform3fA turned = start;
  turned.linear() = start.linear() * ExpSO3(Eigen::Vector3f(0.0f, 0.65f, 0.0f));
  Transform3fA shifted = start;
  shifted.translation().x() += 0.55f * body_.maximum_body_diameter();
  for (const Transform3fA &moved : {turned, shifted}) {
    const Transform3fA predicted = PredictAfter(start, moved);
    EXPECT_LT((predicted.matrix() - moved.matrix()).cwiseAbs().maxCoeff(),
              1e-6f);
  }
}

}  // namespace
}  // namespace kinetrack
