// SPDX-License-Identifier: MIT
// End to end: two rendered bodies joined by a revolute joint, tracked with
// the region modality through the optimizer, recover the joint angle.
#include <gtest/gtest.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/optim/optimizer.h>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"
#include "../support/tracking_loop.h"

namespace kinetrack {
namespace {
using testing::MakePose;

TEST(ArticulatedTracking, RevoluteJointAngleIsRecovered) {
  testing::SyntheticScene scene({"milk_carton", "calendar"}, "home.jpg");
  Body &carton = scene.body(0), &calendar = scene.body(1);
  // The calendar hangs on a hinge (joint z axis) at the carton's side.
  LinkOptions hinge;
  hinge.free_directions = {0, 0, 1, 0, 0, 0};
  hinge.joint2parent_pose =
      MakePose(0, 0, 0, 0.06f, 0.0f, 0.0f);  // hinge at the carton's side
  hinge.body2joint_pose =
      MakePose(0, 0, 0, 0.07f, 0.0f, 0.0f);  // calendar beside the hinge
  RegionModel carton_model("carton_model", carton,
                           testing::CachedModelOptions("carton", "hinge"));
  RegionModel calendar_model("calendar_model", calendar,
                             testing::CachedModelOptions("calendar", "hinge"));
  RegionModality carton_region("carton_region", carton, scene.color_camera(),
                               carton_model);
  RegionModality calendar_region("calendar_region", calendar,
                                 scene.color_camera(), calendar_model);
  Link root("carton", &carton, {&carton_region});
  Link leaf("calendar", &calendar, {&calendar_region}, hinge);
  root.AddChildLink(leaf);
  Optimizer optimizer("hinged", root);

  // The truth: the hinge at 25 degrees.
  const Transform3fA carton_pose =
      MakePose(0.3f, -0.5f, 0.1f, -0.03f, 0.02f, 0.75f);
  const float true_angle = 25.0f * kPi / 180.0f;
  carton.set_body2world_pose(carton_pose);
  leaf.set_joint2parent_pose(hinge.joint2parent_pose *
                             MakePose(0, 0, true_angle, 0, 0, 0));
  optimizer.CalculateConsistentPoses();
  scene.Render({carton.body2world_pose(), calendar.body2world_pose()});

  // Start 8 degrees off at the hinge, slightly off for the carton.
  carton.set_body2world_pose(testing::Perturb(carton_pose, 0.03f, 0.005f, 3));
  leaf.set_joint2parent_pose(
      hinge.joint2parent_pose *
      MakePose(0, 0, true_angle + 8.0f * kPi / 180.0f, 0, 0, 0));
  optimizer.CalculateConsistentPoses();
  const std::vector<Modality *> modalities = optimizer.modalities();
  testing::StartModalities(modalities, 0);
  for (int step = 0; step < 8; ++step) {
    for (int corr = 0; corr < 5; ++corr) {
      for (Modality *m : modalities) m->CalculateCorrespondences(step, corr);
      for (int update = 0; update < 2; ++update) {
        for (Modality *m : modalities)
          m->CalculateGradientAndHessian(step, corr, update);
        ASSERT_TRUE(optimizer.CalculateOptimization().step_accepted);
      }
    }
    for (Modality *m : modalities) m->CalculateResults(step);
  }
  const Transform3fA joint_motion =
      hinge.joint2parent_pose.inverse() * leaf.joint2parent_pose();
  const float angle =
      std::atan2(joint_motion.linear()(1, 0), joint_motion.linear()(0, 0));
  testing::Figure("hinge angle %.2f deg (truth %.2f deg)\n",
                  angle * 180.0f / kPi, true_angle * 180.0f / kPi);
  EXPECT_NEAR(angle, true_angle, 1.0f * kPi / 180.0f);
  EXPECT_TRUE(testing::PosesNear(carton_pose, carton.body2world_pose(),
                                 2.0f * kPi / 180.0f, 0.005f));
}

}  // namespace
}  // namespace kinetrack
