// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/optim/constraint.h>

#include <cmath>

namespace kinetrack {

Matrix6f Adjoint(const Transform3fA &a2b_pose) {
  const Eigen::Matrix3f R = a2b_pose.linear();
  Matrix6f adjoint = Matrix6f::Zero();
  adjoint.topLeftCorner<3, 3>() = R;
  adjoint.bottomRightCorner<3, 3>() = R;
  adjoint.bottomLeftCorner<3, 3>() = Skew<float>(a2b_pose.translation()) * R;
  return adjoint;
}

void ConstraintOptions::Validate() const {
  if (constraint_directions.size() != 6)
    throw Error(
        "needs six 0/1 values (rotation x, y, z, translation x, y, z), got " +
            std::to_string(constraint_directions.size()),
        {}, "constraint_directions");
  if (!IsRigid(body12joint1_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "body12joint1_pose");
  if (!IsRigid(body22joint2_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "body22joint2_pose");
}

void SoftConstraintOptions::Validate() const {
  ConstraintOptions::Validate();
  if (!(standard_deviation_rotation > 0.0f))
    throw Error("must be > 0 radians", {}, "standard_deviation_rotation");
  if (!(standard_deviation_translation > 0.0f))
    throw Error("must be > 0 metres", {}, "standard_deviation_translation");
  if (!(max_distance_rotation >= 0.0f))
    throw Error("must be >= 0 radians", {}, "max_distance_rotation");
  if (!(max_distance_translation >= 0.0f))
    throw Error("must be >= 0 metres", {}, "max_distance_translation");
}

ConstraintError EvaluateJointError(const Link &link1, const Link &link2,
                                   const Transform3fA &body12joint1_pose,
                                   const Transform3fA &body22joint2_pose) {
  const Transform3fA joint12world =
      link1.link2world_pose() * body12joint1_pose.inverse();
  const Transform3fA joint22world =
      link2.link2world_pose() * body22joint2_pose.inverse();
  const Transform3fA joint22joint1 = joint12world.inverse() * joint22world;
  const Eigen::Matrix3f R = joint22joint1.linear();
  const Eigen::Vector3f t = joint22joint1.translation();
  ConstraintError result;
  result.error.head<3>() = LogSO3<float>(R);
  result.error.tail<3>() = t;
  // Twists of the joint frames, from twists of the links (first order):
  // eta_1 = Ad(body12joint1) xi_1, eta_2 = Ad(body22joint2) xi_2. The
  // relative pose X = J1^-1 J2 changes by (I - eta_1^) X (I + eta_2^):
  // d rotation = -w_1 + R w_2, d translation = -v_1 + [t]x w_1 + R v_2.
  // (The rotation part uses the small-error approximation of d Log.)
  Matrix6f d_eta1 = Matrix6f::Zero(), d_eta2 = Matrix6f::Zero();
  d_eta1.topLeftCorner<3, 3>() = -Eigen::Matrix3f::Identity();
  d_eta1.bottomLeftCorner<3, 3>() = Skew<float>(t);
  d_eta1.bottomRightCorner<3, 3>() = -Eigen::Matrix3f::Identity();
  d_eta2.topLeftCorner<3, 3>() = R;
  d_eta2.bottomRightCorner<3, 3>() = R;
  result.d_link1 = d_eta1 * Adjoint(body12joint1_pose);
  result.d_link2 = d_eta2 * Adjoint(body22joint2_pose);
  return result;
}

template <typename Derived, typename OptionsType>
JointConstraint<Derived, OptionsType>::JointConstraint(const char *what,
                                                       std::string name,
                                                       Link &link1, Link &link2,
                                                       const Options &options)
    : name_(std::move(name)),
      link1_(&link1),
      link2_(&link2),
      options_(options) {
  try {
    options_.Validate();
  } catch (const Error &error) {
    throw error.WithContext(std::string(what) + " '" + name_ + "'");
  }
  if (&link1 == &link2)
    throw Error(std::string(what) + " '" + name_ + "' connects link '" +
                link1.name() + "' to itself");
}

template <typename Derived, typename OptionsType>
std::unique_ptr<Derived> JointConstraint<Derived, OptionsType>::FromMetafile(
    const std::string &name, const std::filesystem::path &path, Link &link1,
    Link &link2) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  return std::make_unique<Derived>(name, link1, link2, options);
}

template <typename Derived, typename OptionsType>
ConstraintError JointConstraint<Derived, OptionsType>::Evaluate() const {
  return EvaluateJointError(*link1_, *link2_, options_.body12joint1_pose,
                            options_.body22joint2_pose);
}

template class JointConstraint<Constraint, ConstraintOptions>;
template class JointConstraint<SoftConstraint, SoftConstraintOptions>;

int Constraint::n_constrained_directions() const {
  int n = 0;
  for (bool constrained : options().constraint_directions) n += constrained;
  return n;
}

}  // namespace kinetrack
