// SPDX-License-Identifier: MIT
// Links form the kinematic tree of a tracked structure: each holds an
// optional body, the modalities that observe it, its children and a joint
// with free directions. A rigid object is a single link.
//
// Frames: body2world_pose = parent_link2world * joint2parent_pose *
// J(q) * body2joint_pose, where J(q) is the joint's motion in its free
// directions (rotation x, y, z; translation x, y, z). The root link moves
// freely in its free directions, expressed in its joint frame.
#ifndef KINETRACK_OPTIM_LINK_H_
#define KINETRACK_OPTIM_LINK_H_

#include <kinetrack/geometry/body.h>
#include <kinetrack/modality/modality.h>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// M3T's Link keys.
struct LinkOptions {
  /// Which of the joint's six directions (rotation x, y, z, translation x,
  /// y, z) may vary.
  std::vector<bool> free_directions = {true, true, true, true, true, true};
  Transform3fA body2joint_pose =
      Transform3fA::Identity();  ///< Pose of the body in the joint frame.
  Transform3fA joint2parent_pose =
      Transform3fA::Identity();  ///< Pose of the joint in the parent link's
                                 ///< frame.
  /// Pose of a link without body (a body's pose comes from the body).
  Transform3fA link2world_pose = Transform3fA::Identity();
  /// true: joint motion accumulates in joint2parent_pose; false: in
  /// body2joint_pose (differs only for joints with several rotations).
  bool fixed_body2joint_pose = true;

  void Validate() const;
  int n_free_directions() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("free_directions", &free_directions);
    v.Optional("body2joint_pose", &body2joint_pose);
    v.Optional("joint2parent_pose", &joint2parent_pose);
    v.Optional("link2world_pose", &link2world_pose);
    v.Optional("fixed_body2joint_pose", &fixed_body2joint_pose);
  }
};

class Link {
 public:
  using Options = LinkOptions;

  /// `body` may be null (a virtual link); modalities must observe `body`.
  /// Children are attached with AddChildLink before the optimizer is built.
  Link(std::string name, Body *body, std::vector<Modality *> modalities,
       const Options &options = {});
  static std::unique_ptr<Link> FromMetafile(const std::string &name,
                                            const std::filesystem::path &path,
                                            Body *body,
                                            std::vector<Modality *> modalities);
  Link(const Link &) = delete;
  Link &operator=(const Link &) = delete;

  /// Throws Error once an Optimizer holds the link's tree (it flattened the
  /// tree when it was built; a child added now would not be optimized).
  void AddChildLink(Link &child);

  const std::string &name() const { return name_; }
  Body *body() const { return body_; }
  const std::vector<Modality *> &modalities() const { return modalities_; }
  const std::vector<Link *> &child_links() const { return children_; }
  const Options &options() const { return options_; }
  const std::array<bool, 6> &free_directions() const { return free_; }
  int n_free_directions() const { return options_.n_free_directions(); }

  /// The link's frame in the world (its body's pose if it has a body).
  Transform3fA link2world_pose() const;
  void set_link2world_pose(const Transform3fA &link2world_pose);
  const Transform3fA &body2joint_pose() const { return body2joint_pose_; }
  const Transform3fA &joint2parent_pose() const { return joint2parent_pose_; }
  void set_body2joint_pose(const Transform3fA &pose) {
    body2joint_pose_ = pose;
  }
  void set_joint2parent_pose(const Transform3fA &pose) {
    joint2parent_pose_ = pose;
  }
  /// Restores the joint poses of the options (undoes joint motion).
  void ResetJointPoses();

 private:
  friend class Optimizer;  // marks the links of the trees it holds
  std::string name_;
  int n_optimizers_ = 0;        // optimizers whose tree holds this link
  std::string optimizer_name_;  // the last of them, for messages
  Body *body_;
  std::vector<Modality *> modalities_;
  std::vector<Link *> children_;
  Options options_;
  std::array<bool, 6> free_;
  Transform3fA body2joint_pose_, joint2parent_pose_, link2world_pose_;
};

}  // namespace kinetrack

#endif  // KINETRACK_OPTIM_LINK_H_
