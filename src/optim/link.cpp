// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/optim/link.h>

namespace kinetrack {

void LinkOptions::Validate() const {
  if (free_directions.size() != 6)
    throw Error(
        "needs six 0/1 values (rotation x, y, z, translation x, y, z), got " +
            std::to_string(free_directions.size()),
        {}, "free_directions");
  for (auto [pose, key] : {std::pair{&body2joint_pose, "body2joint_pose"},
                           {&joint2parent_pose, "joint2parent_pose"},
                           {&link2world_pose, "link2world_pose"}})
    if (!IsRigid(pose->matrix()))
      throw Error("must be a rigid transformation", {}, key);
}

int LinkOptions::n_free_directions() const {
  int n = 0;
  for (bool free : free_directions) n += free;
  return n;
}

Link::Link(std::string name, Body *body, std::vector<Modality *> modalities,
           const Options &options)
    : name_(std::move(name)),
      body_(body),
      modalities_(std::move(modalities)),
      options_(options) {
  try {
    options_.Validate();
  } catch (const Error &error) {
    throw error.WithContext("link '" + name_ + "'");
  }
  for (int i = 0; i < 6; ++i) free_[i] = options_.free_directions[i];
  for (const Modality *modality : modalities_) {
    if (!body_)
      throw Error("link '" + name_ + "' has modality '" + modality->name() +
                  "' but no body; a virtual link cannot be observed");
    if (&modality->body() != body_)
      throw Error("link '" + name_ + "' has modality '" + modality->name() +
                  "' of body '" + modality->body().name() +
                  "', not of its body '" + body_->name() + "'");
  }
  body2joint_pose_ = options_.body2joint_pose;
  joint2parent_pose_ = options_.joint2parent_pose;
  link2world_pose_ = options_.link2world_pose;
}

std::unique_ptr<Link> Link::FromMetafile(const std::string &name,
                                         const std::filesystem::path &path,
                                         Body *body,
                                         std::vector<Modality *> modalities) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  try {
    return std::make_unique<Link>(name, body, std::move(modalities), options);
  } catch (const Error &error) {
    throw error.WithFile(path);
  }
}

void Link::AddChildLink(Link &child) {
  if (n_optimizers_ > 0)
    throw Error("link '" + name_ + "': child link '" + child.name() +
                "' added after optimizer '" + optimizer_name_ +
                "' was built on this link's tree would not be optimized; add "
                "child links before building the optimizer");
  if (&child == this)
    throw Error("link '" + name_ + "' cannot be its own child");
  for (const Link *existing : children_)
    if (existing == &child) return;
  children_.push_back(&child);
}

Transform3fA Link::link2world_pose() const {
  return body_ ? body_->body2world_pose() : link2world_pose_;
}

void Link::set_link2world_pose(const Transform3fA &link2world_pose) {
  if (body_)
    body_->set_body2world_pose(link2world_pose);
  else
    link2world_pose_ = link2world_pose;
}

void Link::ResetJointPoses() {
  body2joint_pose_ = options_.body2joint_pose;
  joint2parent_pose_ = options_.joint2parent_pose;
}

}  // namespace kinetrack
