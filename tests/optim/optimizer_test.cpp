// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/optim/optimizer.h>

#include <limits>
#include <random>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;

// An exact point-to-point objective: body points should lie at world targets.
class PointModality : public Modality {
 public:
  PointModality(std::string name, const Body &body,
                std::vector<Eigen::Vector3f> points_f_body,
                std::vector<Eigen::Vector3f> targets_f_world,
                float sigma = 0.01f)
      : Modality(std::move(name), body),
        points_(std::move(points_f_body)),
        targets_(std::move(targets_f_world)),
        sigma_(sigma) {}
  void SetPoints(std::vector<Eigen::Vector3f> points_f_body,
                 std::vector<Eigen::Vector3f> targets_f_world) {
    points_ = std::move(points_f_body);
    targets_ = std::move(targets_f_world);
  }
  void StartModality(int, int) override {}
  void CalculateCorrespondences(int, int) override {}
  void CalculateResults(int) override {}
  void CalculateGradientAndHessian(int, int, int) override {
    gradient_.setZero();
    hessian_.setZero();
    const Transform3fA &pose = body().body2world_pose();
    for (size_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector3f residual = pose * points_[i] - targets_[i];
      Matrix36f jacobian;
      jacobian.leftCols<3>() = -pose.linear() * Skew<float>(points_[i]);
      jacobian.rightCols<3>() = pose.linear();
      gradient_ -= jacobian.transpose() * residual / (sigma_ * sigma_);
      hessian_ -= jacobian.transpose() * jacobian / (sigma_ * sigma_);
    }
  }
  std::vector<const Camera *> cameras() const override { return {}; }
  int n_correspondences() const override {
    return static_cast<int>(points_.size());
  }

 private:
  std::vector<Eigen::Vector3f> points_, targets_;
  float sigma_;
};

class Structures : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::CreateTestDir();
    testing::WriteBoxObj(dir_ / "box.obj", 0.1f, 0.04f, 0.03f);
  }
  Body &MakeBody(const std::string &name) {
    Body::Options options;
    options.geometry_path = dir_ / "box.obj";
    bodies_.push_back(std::make_unique<Body>(name, options));
    return *bodies_.back();
  }
  static LinkOptions Joint(
      std::vector<bool> free, const Transform3fA &joint2parent,
      const Transform3fA &body2joint = Transform3fA::Identity()) {
    LinkOptions options;
    options.free_directions = std::move(free);
    options.joint2parent_pose = joint2parent;
    options.body2joint_pose = body2joint;
    return options;
  }
  // Corners of the box, in the body frame.
  static std::vector<Eigen::Vector3f> Corners() {
    std::vector<Eigen::Vector3f> corners;
    for (float x : {-0.05f, 0.05f})
      for (float y : {-0.02f, 0.02f})
        for (float z : {-0.015f, 0.015f}) corners.emplace_back(x, y, z);
    return corners;
  }
  fs::path dir_;
  std::vector<std::unique_ptr<Body>> bodies_;
};

struct Snapshot {
  std::vector<Transform3fA> link2world, joint2parent, body2joint;
};
Snapshot Save(const Optimizer &optimizer) {
  Snapshot s;
  for (Link *link : optimizer.links()) {
    s.link2world.push_back(link->link2world_pose());
    s.joint2parent.push_back(link->joint2parent_pose());
    s.body2joint.push_back(link->body2joint_pose());
  }
  return s;
}
void Restore(Optimizer *optimizer, const Snapshot &s) {
  const auto links = optimizer->links();
  for (size_t i = 0; i < links.size(); ++i) {
    links[i]->set_link2world_pose(s.link2world[i]);
    links[i]->set_joint2parent_pose(s.joint2parent[i]);
    links[i]->set_body2joint_pose(s.body2joint[i]);
  }
}

TEST_F(Structures, LinkJacobiansMatchFiniteDifferences) {
  Body &a = MakeBody("a"), &b = MakeBody("b"), &c = MakeBody("c");
  a.set_body2world_pose(MakePose(0.3f, -0.2f, 0.5f, 0.1f, 0.05f, 0.6f));
  // Root: all six directions, joint offset from the body. Child 1: revolute
  // about an offset, tilted axis. Child 2: prismatic plus one rotation.
  Link root("root", &a, {},
            Joint({1, 1, 1, 1, 1, 1}, Transform3fA::Identity(),
                  MakePose(0.1f, 0.0f, 0.2f, 0.02f, -0.01f, 0.0f)));
  Link elbow("elbow", &b, {},
             Joint({0, 0, 1, 0, 0, 0}, MakePose(0.4f, 0.1f, 0, 0.06f, 0, 0),
                   MakePose(0, 0, 0, 0.05f, 0.01f, 0)));
  Link slider(
      "slider", &c, {},
      Joint({0, 1, 0, 1, 0, 0}, MakePose(0, 0.3f, -0.2f, 0.08f, 0.02f, 0),
            MakePose(0.2f, 0, 0, 0.03f, 0, 0.01f)));
  root.AddChildLink(elbow);
  elbow.AddChildLink(slider);
  Optimizer optimizer("optimizer", root);
  ASSERT_EQ(optimizer.n_parameters(), 6 + 1 + 2);
  // Move the joints away from their defaults first.
  Optimizer::ParameterVector start = Optimizer::ParameterVector::Zero(9);
  start << 0.1f, -0.2f, 0.05f, 0.01f, 0.02f, -0.01f, 0.4f, -0.3f, 0.02f;
  optimizer.ApplyParameterStep(start);
  const Snapshot base = Save(optimizer);
  const float h = 1e-3f;
  for (int link = 0; link < 3; ++link) {
    const auto jacobian = optimizer.LinkJacobian(link);
    for (int k = 0; k < 9; ++k) {
      Optimizer::ParameterVector step = Optimizer::ParameterVector::Zero(9);
      step(k) = h;
      optimizer.ApplyParameterStep(step);
      const Transform3fA plus = optimizer.links()[link]->link2world_pose();
      Restore(&optimizer, base);
      step(k) = -h;
      optimizer.ApplyParameterStep(step);
      const Transform3fA minus = optimizer.links()[link]->link2world_pose();
      Restore(&optimizer, base);
      // Body-frame twist of the link.
      const Vector6f numeric = LogSE3<float>(minus.inverse() * plus) / (2 * h);
      EXPECT_LT((numeric - jacobian.col(k)).norm(),
                2e-3f * std::max(1.0f, jacobian.col(k).norm()))
          << "link " << link << " parameter " << k << "\nnumeric  "
          << numeric.transpose() << "\nanalytic "
          << jacobian.col(k).transpose();
    }
  }
}

// The constraint error's derivatives with respect to body-frame twists of
// either link (ConstraintError::d_link1, d_link2; a step is applied as
// link2world_pose * PoseIncrement(theta)) against central differences. The
// rotation rows take d Log as the identity (the small-error form), exact
// where the joint holds; with the joint open by an angle theta they deviate
// by about theta / 2 relative (a first-order bound of the right Jacobian of
// SO(3)): checked at a closed joint to 2e-3 and at one open by 2 degrees
// (1.7% by that bound) to 3%.
TEST_F(Structures, ConstraintJacobiansMatchFiniteDifferences) {
  Body &a = MakeBody("a"), &b = MakeBody("b");
  Link link1("link1", &a, {}), link2("link2", &b, {});
  ConstraintOptions options;
  options.body12joint1_pose = MakePose(0.3f, -0.2f, 0.1f, 0.05f, 0.1f, -0.02f);
  options.body22joint2_pose = MakePose(0.0f, 0.2f, -0.1f, -0.1f, 0.0f, 0.04f);
  const Constraint constraint("joint", link1, link2, options);
  const Transform3fA pose1 = MakePose(0.1f, 0.4f, -0.3f, 0.2f, -0.1f, 0.7f);
  const Transform3fA joint12world = pose1 * options.body12joint1_pose.inverse();
  struct Case {
    Transform3fA joint22joint1;
    float tolerance;
  };
  const float two_degrees = 2.0f * kPi / 180.0f;
  const Case cases[] = {{Transform3fA::Identity(), 2e-3f},
                        {MakePose(two_degrees * 0.6f, -two_degrees * 0.8f, 0.0f,
                                  0.004f, -0.002f, 0.003f),
                         0.03f}};
  const float h = 1e-3f;
  for (const Case &c : cases) {
    a.set_body2world_pose(pose1);
    b.set_body2world_pose(joint12world * c.joint22joint1 *
                          options.body22joint2_pose);
    const ConstraintError e = constraint.Evaluate();
    EXPECT_NEAR(e.error.tail<3>().norm(), c.joint22joint1.translation().norm(),
                1e-5f);
    for (Body *body : {&a, &b}) {
      const Transform3fA base = body->body2world_pose();
      const Matrix6f &analytic = body == &a ? e.d_link1 : e.d_link2;
      for (int k = 0; k < 6; ++k) {
        Vector6f step = Vector6f::Zero();
        step(k) = h;
        body->set_body2world_pose(base * PoseIncrement<float>(step));
        const Vector6f plus = constraint.Evaluate().error;
        body->set_body2world_pose(base * PoseIncrement<float>(-step));
        const Vector6f minus = constraint.Evaluate().error;
        body->set_body2world_pose(base);
        const Vector6f numeric = (plus - minus) / (2 * h);
        EXPECT_LT((numeric - analytic.col(k)).norm(),
                  c.tolerance * std::max(1.0f, analytic.col(k).norm()))
            << (body == &a ? "link 1" : "link 2") << " direction " << k
            << " joint open by " << c.joint22joint1.translation().norm()
            << " m\nnumeric  " << numeric.transpose() << "\nanalytic "
            << analytic.col(k).transpose();
      }
    }
  }
}

TEST_F(Structures, ArmConvergesToTrueJointValues) {
  Body &base = MakeBody("base"), &upper = MakeBody("upper"),
       &fore = MakeBody("fore"), &tool = MakeBody("tool");
  auto make_links = [&](std::vector<std::unique_ptr<Link>> *links,
                        std::vector<std::unique_ptr<PointModality>> *modalities,
                        const std::vector<Transform3fA> *truth) {
    const std::vector<Body *> bodies = {&base, &upper, &fore, &tool};
    const std::vector<LinkOptions> joints = {
        Joint({1, 1, 1, 1, 1, 1}, Transform3fA::Identity()),
        Joint({0, 0, 1, 0, 0, 0}, MakePose(0, 0, 0, 0.06f, 0, 0),
              MakePose(0, 0, 0, 0.05f, 0, 0)),
        Joint({0, 1, 0, 0, 0, 0}, MakePose(0, 0, 0, 0.05f, 0, 0),
              MakePose(0, 0, 0, 0.05f, 0, 0)),
        Joint({0, 0, 0, 1, 0, 0},
              MakePose(0, 0, 0, 0.06f, 0, 0))};  // prismatic
    for (int i = 0; i < 4; ++i) {
      std::vector<Modality *> observed;
      if (truth) {
        std::vector<Eigen::Vector3f> targets;
        for (const auto &p : Corners()) targets.push_back((*truth)[i] * p);
        modalities->push_back(std::make_unique<PointModality>(
            "points", *bodies[i], Corners(), targets));
        observed.push_back(modalities->back().get());
      }
      links->push_back(std::make_unique<Link>("link" + std::to_string(i),
                                              bodies[i], observed, joints[i]));
      if (i > 0) (*links)[i - 1]->AddChildLink(*(*links)[i]);
    }
  };
  // The truth: some joint configuration.
  std::vector<std::unique_ptr<Link>> truth_links;
  std::vector<std::unique_ptr<PointModality>> unused;
  make_links(&truth_links, &unused, nullptr);
  base.set_body2world_pose(MakePose(0.2f, 0.1f, -0.3f, 0.0f, 0.02f, 0.5f));
  Optimizer truth_optimizer("truth", *truth_links[0]);
  Optimizer::ParameterVector joints = Optimizer::ParameterVector::Zero(9);
  joints.tail<3>() << 0.7f, -0.5f, 0.015f;
  truth_optimizer.ApplyParameterStep(joints);
  const std::vector<Transform3fA> truth = {
      base.body2world_pose(), upper.body2world_pose(), fore.body2world_pose(),
      tool.body2world_pose()};
  // Track from perturbed joints.
  std::vector<std::unique_ptr<Link>> links;
  std::vector<std::unique_ptr<PointModality>> modalities;
  make_links(&links, &modalities, &truth);
  OptimizerOptions options;
  options.tikhonov_parameter_rotation = 1e-2f;
  options.tikhonov_parameter_translation = 1e-2f;
  Optimizer optimizer("arm", *links[0], {}, {}, options);
  Optimizer::ParameterVector perturbed = joints;
  perturbed.head<6>() << 0.05f, -0.04f, 0.03f, 0.01f, -0.01f, 0.005f;
  perturbed.tail<3>() += Eigen::Vector3f(0.15f, -0.12f, 0.01f);
  optimizer.ApplyParameterStep(perturbed);
  for (int iteration = 0; iteration < 20; ++iteration) {
    for (auto &m : modalities) m->CalculateGradientAndHessian(0, 0, 0);
    const OptimizationSummary summary = optimizer.CalculateOptimization();
    ASSERT_TRUE(summary.step_accepted) << summary.reason;
  }
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(
        testing::PosesNear(truth[i], links[i]->link2world_pose(), 1e-4f, 1e-5f))
        << i;
}

TEST_F(Structures, FourBarLinkageStaysClosedAndJointsKeepTheirDirections) {
  // Ground (fixed), crank and rocker hinged to it, a coupler hinged to the
  // crank and closed to the rocker with a revolute Constraint (axis z). The
  // bars are 0.1 m long; the starting angles leave the chain 3.5 cm open.
  Body &ground = MakeBody("ground"), &crank = MakeBody("crank"),
       &coupler = MakeBody("coupler"), &rocker = MakeBody("rocker");
  const float l = 0.05f;  // half a bar
  PointModality pull("pull", coupler, {}, {},
                     0.01f);  // no points yet: no information
  Link ground_link("ground", &ground, {},
                   Joint({0, 0, 0, 0, 0, 0}, Transform3fA::Identity()));
  Link crank_link("crank", &crank, {},
                  Joint({0, 0, 1, 0, 0, 0}, MakePose(0, 0, 1.4f, -0.1f, 0, 0),
                        MakePose(0, 0, 0, l, 0, 0)));
  Link coupler_link("coupler", &coupler, {&pull},
                    Joint({0, 0, 1, 0, 0, 0}, MakePose(0, 0, -1.4f, l, 0, 0),
                          MakePose(0, 0, 0, l, 0, 0)));
  Link rocker_link("rocker", &rocker, {},
                   Joint({0, 0, 1, 0, 0, 0}, MakePose(0, 0, 1.745f, 0.0f, 0, 0),
                         MakePose(0, 0, 0, l, 0, 0)));
  ground_link.AddChildLink(crank_link);
  crank_link.AddChildLink(coupler_link);
  ground_link.AddChildLink(rocker_link);
  ground.set_body2world_pose(MakePose(0, 0, 0, 0, 0, 0.5f));
  // The coupler's far end (x = +l in its frame) meets the rocker's far end.
  ConstraintOptions closure;
  closure.constraint_directions = {1, 1, 0, 1, 1, 1};
  closure.body12joint1_pose = MakePose(0, 0, 0, -l, 0, 0);
  closure.body22joint2_pose = MakePose(0, 0, 0, -l, 0, 0);
  Constraint constraint("closure", coupler_link, rocker_link, closure);
  OptimizerOptions options;
  options.tikhonov_parameter_rotation = 1.0f;
  Optimizer optimizer("four_bar", ground_link, {&constraint}, {}, options);
  EXPECT_GT(constraint.Evaluate().error.tail<3>().norm(), 0.03f);
  for (int i = 0; i < 10; ++i) {
    pull.CalculateGradientAndHessian(0, 0, 0);
    ASSERT_TRUE(optimizer.CalculateOptimization().step_accepted);
  }
  for (int d : {0, 1, 3, 4, 5})  // the hinge's own rotation (z) is free
    EXPECT_LT(std::abs(constraint.Evaluate().error(d)), 1e-6f) << d;
  // Now pull the coupler's centre towards a target: the chain moves and
  // stays closed.
  const Transform3fA crank_before = crank_link.joint2parent_pose();
  pull.SetPoints({Eigen::Vector3f::Zero()},
                 {coupler.body2world_pose().translation() +
                  Eigen::Vector3f(0.02f, 0.01f, 0.005f)});
  for (int i = 0; i < 30; ++i) {
    pull.CalculateGradientAndHessian(0, 0, 0);
    const OptimizationSummary summary = optimizer.CalculateOptimization();
    ASSERT_TRUE(summary.step_accepted) << summary.reason;
  }
  const ConstraintError e = constraint.Evaluate();
  for (int d : {0, 1, 3, 4, 5}) EXPECT_LT(std::abs(e.error(d)), 1e-6f) << d;
  EXPECT_GT(RotationDifference(crank_before, crank_link.joint2parent_pose()),
            0.01f);
  // Each joint turned only about its z axis, the root did not move at all.
  for (const Link *link : {&crank_link, &coupler_link, &rocker_link}) {
    const Transform3fA motion =
        link->options().joint2parent_pose.inverse() * link->joint2parent_pose();
    EXPECT_LT(motion.translation().norm(), 1e-6f) << link->name();
    EXPECT_LT(motion.linear().col(2).head<2>().norm(), 1e-6f) << link->name();
  }
  EXPECT_EQ(ground.body2world_pose().translation(),
            Eigen::Vector3f(0, 0, 0.5f));
}

TEST_F(Structures, SoftConstraintPullsOnlyBeyondItsTolerance) {
  Body &a = MakeBody("a"), &b = MakeBody("b");
  for (float offset : {0.01f, 0.05f}) {
    a.set_body2world_pose(MakePose(0, 0, 0, 0, 0, 0.5f));
    Link root("root", &a, {},
              Joint({0, 0, 0, 0, 0, 0}, Transform3fA::Identity()));
    Link child("child", &b, {},
               Joint({0, 0, 0, 1, 1, 1}, MakePose(0, 0, 0, offset, 0, 0)));
    root.AddChildLink(child);
    SoftConstraintOptions soft;
    soft.constraint_directions = {0, 0, 0, 1, 1, 1};
    soft.max_distance_translation = 0.02f;
    soft.standard_deviation_translation = 0.001f;
    SoftConstraint constraint("spring", root, child, soft);
    OptimizerOptions options;
    options.tikhonov_parameter_translation = 1.0f;
    Optimizer optimizer("o", root, {}, {&constraint}, options);
    for (int i = 0; i < 10; ++i) optimizer.CalculateOptimization();
    const float distance =
        (b.body2world_pose().translation() - a.body2world_pose().translation())
            .norm();
    if (offset < 0.02f)
      EXPECT_NEAR(distance, offset, 1e-6f);  // inside the tolerance: untouched
    else
      EXPECT_NEAR(distance, 0.02f, 5e-4f);  // pulled back to the tolerance
  }
}

TEST_F(Structures, SingularSystemsLeaveUninformedLinksAndReportThem) {
  Body &a = MakeBody("a"), &b = MakeBody("b");
  a.set_body2world_pose(MakePose(0.1f, 0, 0, 0, 0, 0.5f));
  std::vector<Eigen::Vector3f> targets;
  for (const auto &p : Corners())
    targets.push_back(MakePose(0.12f, 0, 0, 0.01f, 0, 0.5f) * p);
  PointModality points("points", a, Corners(), targets);
  Link root("root", &a, {&points});
  Link child("child", &b, {},
             Joint({0, 0, 1, 0, 0, 0}, MakePose(0, 0, 0.3f, 0.1f, 0, 0)));
  root.AddChildLink(child);
  {
    Optimizer optimizer("o", root);
    const Transform3fA joint = child.joint2parent_pose();
    points.CalculateGradientAndHessian(0, 0, 0);
    const OptimizationSummary summary = optimizer.CalculateOptimization();
    EXPECT_TRUE(summary.step_accepted);
    EXPECT_EQ(summary.status, OptimizationStatus::kStepAccepted);
    EXPECT_EQ(summary.BriefReport().rfind("step accepted: ", 0), 0u)
        << summary.BriefReport();
    ASSERT_EQ(summary.links_without_information,
              std::vector<std::string>{"child"});
    EXPECT_TRUE(
        child.joint2parent_pose().isApprox(joint));  // the joint did not move
  }
  {
    OptimizerOptions no_regularization;
    no_regularization.tikhonov_parameter_rotation = 0.0f;
    no_regularization.tikhonov_parameter_translation = 0.0f;
    Optimizer optimizer("o", root, {}, {}, no_regularization);
    const Transform3fA before = a.body2world_pose();
    points.CalculateGradientAndHessian(0, 0, 0);
    const OptimizationSummary summary = optimizer.CalculateOptimization();
    EXPECT_FALSE(summary.step_accepted);
    EXPECT_EQ(summary.status, OptimizationStatus::kSingularSystem);
    EXPECT_EQ(summary.BriefReport().rfind("singular system: ", 0), 0u)
        << summary.BriefReport();
    EXPECT_NE(summary.reason.find("singular"), std::string::npos)
        << summary.reason;
    EXPECT_NE(summary.reason.find("child"), std::string::npos)
        << summary.reason;
    EXPECT_TRUE(a.body2world_pose().isApprox(before));
    EXPECT_TRUE(a.body2world_pose().matrix().allFinite());
  }
}

// A modality whose evidence is not finite (a NaN in the data) makes no
// step: the status says so and the pose stays as it was.
TEST_F(Structures, NonFiniteEvidenceIsReportedAndChangesNothing) {
  Body &a = MakeBody("a");
  std::vector<Eigen::Vector3f> targets = Corners();
  targets[2].x() = std::numeric_limits<float>::quiet_NaN();
  PointModality points("points", a, Corners(), targets);
  Link root("root", &a, {&points});
  Optimizer optimizer("o", root);
  const Transform3fA before = a.body2world_pose();
  points.CalculateGradientAndHessian(0, 0, 0);
  const OptimizationSummary summary = optimizer.CalculateOptimization();
  EXPECT_FALSE(summary.step_accepted);
  EXPECT_EQ(summary.status, OptimizationStatus::kNonFiniteGradient);
  EXPECT_EQ(summary.BriefReport(),
            "non-finite gradient: link 'root' has a non-finite gradient or "
            "Hessian");
  EXPECT_TRUE(a.body2world_pose().isApprox(before));
}

// An optimizer flattens its tree when it is built: a child link added
// afterwards would silently not be optimized, so it is an error while the
// optimizer exists, and fine again once it is gone.
TEST_F(Structures, ChildLinksAfterTheOptimizerAreErrors) {
  Body &a = MakeBody("a"), &b = MakeBody("b");
  Link root("root", &a, {});
  Link child("child", &b, {});
  {
    Optimizer optimizer("o", root);
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { root.AddChildLink(child); },
        {"link 'root': child link 'child' added after optimizer 'o' was "
         "built"}));
    EXPECT_TRUE(root.child_links().empty());
  }
  root.AddChildLink(child);
  Optimizer optimizer("o2", root);
  EXPECT_EQ(optimizer.n_parameters(), 12);
}

TEST_F(Structures, BadStructuresAreClearErrors) {
  Body &a = MakeBody("a"), &b = MakeBody("b");
  Link first("first", &a, {}), second("second", &b, {});
  first.AddChildLink(second);
  second.AddChildLink(first);
  EXPECT_TRUE(testing::ThrowsErrorContaining([&] { Optimizer("o", first); },
                                             {"'first'", "its own ancestor"}));
  Link lonely("lonely", nullptr, {});
  Link root("root", &a, {});
  Constraint outside("c", lonely, root);
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { Optimizer("o", root, {&outside}); },
      {"constraint 'c'", "outside the structure"}));
  LinkOptions bad;
  bad.free_directions = {1, 1, 1};
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { Link("l", &a, {}, bad); }, {"link 'l'", "free_directions", "six"}));
  const fs::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "link.yaml",
                         "free_direction: [1, 1, 1, 0, 0, 0]\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { Link::FromMetafile("l", dir / "link.yaml", &a, {}); },
      {"link.yaml", "did you mean 'free_directions'"}));
}

}  // namespace
}  // namespace kinetrack
