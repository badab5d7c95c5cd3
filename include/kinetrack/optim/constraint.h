// SPDX-License-Identifier: MIT
// Constraints between two links: joint frames fixed in each link's frame
// must coincide in the constrained directions. Hard constraints are enforced
// exactly in each linear system (closed kinematic chains stay closed); soft
// constraints pull only beyond a tolerance.
#ifndef KINETRACK_OPTIM_CONSTRAINT_H_
#define KINETRACK_OPTIM_CONSTRAINT_H_

#include <kinetrack/optim/link.h>

#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// M3T's Constraint keys.
struct ConstraintOptions {
  /// Constrained directions of joint 2 relative to joint 1: rotation x, y,
  /// z; translation x, y, z (joint 1 frame).
  std::vector<bool> constraint_directions = {true, true, true,
                                             true, true, true};
  Transform3fA body12joint1_pose =
      Transform3fA::Identity();  ///< Link 1's frame in joint frame 1.
  Transform3fA body22joint2_pose =
      Transform3fA::Identity();  ///< Link 2's frame in joint frame 2.

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("constraint_directions", &constraint_directions);
    v.Optional("body12joint1_pose", &body12joint1_pose);
    v.Optional("body22joint2_pose", &body22joint2_pose);
  }
};

/// M3T's SoftConstraint keys.
struct SoftConstraintOptions : ConstraintOptions {
  float standard_deviation_rotation = 0.05f;      ///< rad, beyond the tolerance
  float standard_deviation_translation = 0.002f;  ///< m, beyond the tolerance
  float max_distance_rotation =
      0.0f;  ///< Rad inside which the soft constraint does nothing.
  float max_distance_translation =
      0.0f;  ///< M inside which the soft constraint does nothing.

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    ConstraintOptions::Visit(v);
    v.Optional("standard_deviation_rotation", &standard_deviation_rotation);
    v.Optional("standard_deviation_translation",
               &standard_deviation_translation);
    v.Optional("max_distance_rotation", &max_distance_rotation);
    v.Optional("max_distance_translation", &max_distance_translation);
  }
};

/// The relative pose error of two joint frames and its derivatives with
/// respect to twists of the two links (in the links' frames).
struct ConstraintError {
  Vector6f error;    ///< rotation vector, translation of joint 2 in joint 1
  Matrix6f d_link1;  ///< d error / d twist of link 1
  Matrix6f d_link2;  ///< d error / d twist of link 2
};

/// What Constraint and SoftConstraint share: a name, two distinct links,
/// options with a joint frame in each link, and the joint error. `Derived`
/// is the constraint class (for FromMetafile), `what` its name in messages.
template <typename Derived, typename OptionsType>
class JointConstraint {
 public:
  using Options = OptionsType;
  /// Reads the options from `path` (unknown keys are errors).
  static std::unique_ptr<Derived> FromMetafile(
      const std::string &name, const std::filesystem::path &path, Link &link1,
      Link &link2);
  const std::string &name() const { return name_; }
  Link &link1() const { return *link1_; }
  Link &link2() const { return *link2_; }
  const Options &options() const { return options_; }
  /// The relative pose error of the two joint frames and its Jacobians.
  ConstraintError Evaluate() const;

 protected:
  /// Validates the options; the links must differ.
  JointConstraint(const char *what, std::string name, Link &link1, Link &link2,
                  const Options &options);

 private:
  std::string name_;
  Link *link1_, *link2_;
  Options options_;
};

/// A hard constraint: the constrained directions of joint 2 relative to
/// joint 1 are held fixed exactly in each linear system.
class Constraint : public JointConstraint<Constraint, ConstraintOptions> {
 public:
  Constraint(std::string name, Link &link1, Link &link2,
             const Options &options = {})
      : JointConstraint("constraint", std::move(name), link1, link2, options) {}
  int n_constrained_directions() const;
};

/// A soft constraint: a Gaussian pull in the constrained directions beyond
/// the tolerances max_distance_rotation / max_distance_translation.
class SoftConstraint
    : public JointConstraint<SoftConstraint, SoftConstraintOptions> {
 public:
  SoftConstraint(std::string name, Link &link1, Link &link2,
                 const Options &options = {})
      : JointConstraint("soft constraint", std::move(name), link1, link2,
                        options) {}
};

/// The error of joint frames `body12joint1` (in link 1) and `body22joint2`
/// (in link 2) and its Jacobians.
ConstraintError EvaluateJointError(const Link &link1, const Link &link2,
                                   const Transform3fA &body12joint1_pose,
                                   const Transform3fA &body22joint2_pose);

/// Adjoint of a rigid transformation a2b for twists [w; v]: twist_b =
/// Adjoint(a2b) * twist_a.
Matrix6f Adjoint(const Transform3fA &a2b_pose);

}  // namespace kinetrack

#endif  // KINETRACK_OPTIM_CONSTRAINT_H_
