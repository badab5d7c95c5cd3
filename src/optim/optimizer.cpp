// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/optim/optimizer.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace kinetrack {

void OptimizerOptions::Validate() const {
  if (!(std::isfinite(tikhonov_parameter_rotation) &&
        tikhonov_parameter_rotation >= 0.0f))
    throw Error("must be >= 0", {}, "tikhonov_parameter_rotation");
  if (!(std::isfinite(tikhonov_parameter_translation) &&
        tikhonov_parameter_translation >= 0.0f))
    throw Error("must be >= 0", {}, "tikhonov_parameter_translation");
}

Optimizer::Optimizer(std::string name, Link &root_link,
                     std::vector<Constraint *> constraints,
                     std::vector<SoftConstraint *> soft_constraints,
                     const Options &options)
    : name_(std::move(name)),
      options_(options),
      constraints_(std::move(constraints)),
      soft_constraints_(std::move(soft_constraints)) {
  options_.Validate();
  std::vector<Link *> path;
  Flatten(root_link, -1, &path);
  if (n_parameters_ > kMaxParameters)
    throw Error("optimizer '" + name_ + "': the structure has " +
                std::to_string(n_parameters_) + " free directions; at most " +
                std::to_string(kMaxParameters) + " are supported");
  for (const Node &node : links_)
    modalities_.insert(modalities_.end(), node.link->modalities().begin(),
                       node.link->modalities().end());
  for (const Constraint *constraint : constraints_) {
    if (NodeIndex(constraint->link1()) < 0 ||
        NodeIndex(constraint->link2()) < 0)
      throw Error("optimizer '" + name_ + "': constraint '" +
                  constraint->name() +
                  "' connects a link outside the structure of root link '" +
                  root_link.name() + "'");
    n_constraint_rows_ += constraint->n_constrained_directions();
  }
  if (n_constraint_rows_ > kMaxConstraintRows)
    throw Error("optimizer '" + name_ + "': too many constrained directions");
  for (const SoftConstraint *constraint : soft_constraints_)
    if (NodeIndex(constraint->link1()) < 0 ||
        NodeIndex(constraint->link2()) < 0)
      throw Error("optimizer '" + name_ + "': soft constraint '" +
                  constraint->name() +
                  "' connects a link outside the structure of root link '" +
                  root_link.name() + "'");
  jacobians_.assign(links_.size(), LinkJacobianMatrix::Zero(6, n_parameters_));
  CalculateConsistentPoses();
  // Last, so that a constructor that throws leaves no link marked.
  for (const Node &node : links_) {
    ++node.link->n_optimizers_;
    node.link->optimizer_name_ = name_;
  }
}

std::unique_ptr<Optimizer> Optimizer::FromMetafile(
    const std::string &name, const std::filesystem::path &path, Link &root_link,
    std::vector<Constraint *> constraints,
    std::vector<SoftConstraint *> soft_constraints) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  return std::make_unique<Optimizer>(name, root_link, std::move(constraints),
                                     std::move(soft_constraints), options);
}

Optimizer::~Optimizer() {
  for (const Node &node : links_) --node.link->n_optimizers_;
}

void Optimizer::Flatten(Link &link, int parent, std::vector<Link *> *path) {
  for (const Link *ancestor : *path)
    if (ancestor == &link)
      throw Error("optimizer '" + name_ + "': link '" + link.name() +
                  "' is its own ancestor (the links form a cycle; close chains "
                  "with a Constraint)");
  if (NodeIndex(link) >= 0)
    throw Error("optimizer '" + name_ + "': link '" + link.name() +
                "' appears twice in the tree (a link has one parent; use a "
                "Constraint)");
  Node node;
  node.link = &link;
  node.parent = parent;
  node.first_index = n_parameters_;
  node.n_free = 0;
  for (int d = 0; d < 6; ++d)
    if (link.free_directions()[d]) node.directions[node.n_free++] = d;
  n_parameters_ += node.n_free;
  links_.push_back(node);
  const int index = static_cast<int>(links_.size()) - 1;
  path->push_back(&link);
  for (Link *child : link.child_links()) Flatten(*child, index, path);
  path->pop_back();
}

int Optimizer::NodeIndex(const Link &link) const {
  for (size_t i = 0; i < links_.size(); ++i)
    if (links_[i].link == &link) return static_cast<int>(i);
  return -1;
}

std::vector<Link *> Optimizer::links() const {
  std::vector<Link *> result;
  for (const Node &node : links_) result.push_back(node.link);
  return result;
}

void Optimizer::CalculateConsistentPoses() {
  for (const Node &node : links_) {
    if (node.parent < 0) continue;
    const Link &parent = *links_[node.parent].link;
    node.link->set_link2world_pose(parent.link2world_pose() *
                                   node.link->joint2parent_pose() *
                                   node.link->body2joint_pose());
  }
}

void Optimizer::SetRootLinkPose(const Transform3fA &link2world_pose,
                                bool reset_joint_poses) {
  if (reset_joint_poses)
    for (const Node &node : links_) node.link->ResetJointPoses();
  root_link().set_link2world_pose(link2world_pose);
  CalculateConsistentPoses();
}

void Optimizer::ComputeJacobians() {
  for (size_t i = 0; i < links_.size(); ++i) {
    const Node &node = links_[i];
    LinkJacobianMatrix &jacobian = jacobians_[i];
    const Transform3fA &body2joint = node.link->body2joint_pose();
    if (node.parent < 0) {
      jacobian.setZero();
    } else {
      // Parent twist seen in this link's frame.
      const Transform3fA body2parent =
          node.link->joint2parent_pose() * body2joint;
      jacobian.noalias() =
          Adjoint(body2parent.inverse()) * jacobians_[node.parent];
    }
    // The link's own joint directions, from the joint frame to the link frame.
    const Matrix6f joint2body = Adjoint(body2joint.inverse());
    for (int k = 0; k < node.n_free; ++k)
      jacobian.col(node.first_index + k) += joint2body.col(node.directions[k]);
  }
}

Optimizer::LinkJacobianMatrix Optimizer::LinkJacobian(int link_index) {
  ComputeJacobians();
  return jacobians_.at(link_index);
}

void Optimizer::ApplyParameterStep(const ParameterVector &theta) {
  for (const Node &node : links_) {
    Vector6f delta = Vector6f::Zero();
    for (int k = 0; k < node.n_free; ++k)
      delta(node.directions[k]) = theta(node.first_index + k);
    if (node.n_free == 0) continue;
    const Transform3fA increment = PoseIncrement(delta);
    Link &link = *node.link;
    if (node.parent < 0) {
      const Transform3fA &body2joint = link.body2joint_pose();
      Transform3fA pose = link.link2world_pose() * body2joint.inverse() *
                          increment * body2joint;
      pose.linear() = OrthonormalizeNearRotation(pose.linear());
      link.set_link2world_pose(pose);
    } else if (link.options().fixed_body2joint_pose) {
      Transform3fA joint2parent = link.joint2parent_pose() * increment;
      joint2parent.linear() = OrthonormalizeNearRotation(joint2parent.linear());
      link.set_joint2parent_pose(joint2parent);
    } else {
      Transform3fA body2joint = increment * link.body2joint_pose();
      body2joint.linear() = OrthonormalizeNearRotation(body2joint.linear());
      link.set_body2joint_pose(body2joint);
    }
  }
  CalculateConsistentPoses();
}

const char *OptimizationStatusName(OptimizationStatus status) {
  switch (status) {
    case OptimizationStatus::kStepAccepted:
      return "step accepted";
    case OptimizationStatus::kNoFreeDirections:
      return "no free directions";
    case OptimizationStatus::kNonFiniteGradient:
      return "non-finite gradient";
    case OptimizationStatus::kSingularSystem:
      return "singular system";
    case OptimizationStatus::kNonFiniteStep:
      return "non-finite step";
    case OptimizationStatus::kStepRejected:
      return "step rejected";
  }
  return "unknown";
}

std::string OptimizationSummary::BriefReport() const {
  char text[160];
  if (status == OptimizationStatus::kStepAccepted) {
    std::snprintf(text, sizeof(text),
                  "step accepted: %.3g deg, %.3g mm, predicted improvement "
                  "%.3g",
                  max_rotation_step * 180.0 / kPi, max_translation_step * 1e3,
                  predicted_improvement);
    return text;
  }
  return std::string(OptimizationStatusName(status)) +
         (reason.empty() ? "" : ": " + reason);
}

OptimizationSummary Optimizer::CalculateOptimization() {
  OptimizationSummary summary;
  const int n = n_parameters_;
  if (n == 0) {
    summary.status = OptimizationStatus::kNoFreeDirections;
    summary.reason = "the structure has no free directions";
    return summary;
  }
  ComputeJacobians();
  ParameterVector gradient = ParameterVector::Zero(n);
  ParameterMatrix hessian = ParameterMatrix::Zero(n, n);
  for (size_t i = 0; i < links_.size(); ++i) {
    const Node &node = links_[i];
    if (node.link->modalities().empty()) continue;
    Vector6f link_gradient = Vector6f::Zero();
    Matrix6f link_hessian = Matrix6f::Zero();
    for (const Modality *modality : node.link->modalities()) {
      link_gradient += modality->gradient();
      link_hessian += modality->hessian();
    }
    if (!link_gradient.allFinite() || !link_hessian.allFinite()) {
      summary.status = OptimizationStatus::kNonFiniteGradient;
      summary.reason = "link '" + node.link->name() +
                       "' has a non-finite gradient or Hessian";
      return summary;
    }
    const LinkJacobianMatrix &jacobian = jacobians_[i];
    gradient.noalias() += jacobian.transpose() * link_gradient;
    hessian.noalias() += jacobian.transpose() * link_hessian * jacobian;
  }

  // Soft constraints: a Gaussian penalty on the error beyond the tolerance.
  for (const SoftConstraint *constraint : soft_constraints_) {
    const ConstraintError e = constraint->Evaluate();
    const auto &directions = constraint->options().constraint_directions;
    const LinkJacobianMatrix c =
        e.d_link1 * jacobians_[NodeIndex(constraint->link1())] +
        e.d_link2 * jacobians_[NodeIndex(constraint->link2())];
    for (int block = 0; block < 2; ++block) {
      Eigen::Vector3f error = e.error.segment<3>(3 * block);
      for (int k = 0; k < 3; ++k)
        if (!directions[3 * block + k]) error(k) = 0.0f;
      const float norm = error.norm();
      const float tolerance =
          block == 0 ? constraint->options().max_distance_rotation
                     : constraint->options().max_distance_translation;
      if (norm <= tolerance) continue;
      const float sigma =
          block == 0 ? constraint->options().standard_deviation_rotation
                     : constraint->options().standard_deviation_translation;
      const Eigen::Vector3f excess = error * (1.0f - tolerance / norm);
      Eigen::Matrix<float, 3, Eigen::Dynamic, 0, 3, kMaxParameters> rows =
          c.middleRows<3>(3 * block);
      for (int k = 0; k < 3; ++k)
        if (!directions[3 * block + k]) rows.row(k).setZero();
      const float weight = 1.0f / (sigma * sigma);
      gradient.noalias() -= weight * rows.transpose() * excess;
      hessian.noalias() -= weight * rows.transpose() * rows;
    }
  }

  // Links that nothing informs (their own directions carry no curvature).
  for (const Node &node : links_) {
    bool informed = node.n_free == 0;
    for (int k = 0; k < node.n_free; ++k)
      informed |= hessian(node.first_index + k, node.first_index + k) != 0.0f;
    if (!informed)
      summary.links_without_information.push_back(node.link->name());
  }

  ParameterMatrix system = -hessian;
  for (const Node &node : links_)
    for (int k = 0; k < node.n_free; ++k)
      system(node.first_index + k, node.first_index + k) +=
          node.directions[k] < 3 ? options_.tikhonov_parameter_rotation
                                 : options_.tikhonov_parameter_translation;

  const Eigen::LDLT<ParameterMatrix> ldlt(system);
  const float max_pivot = ldlt.vectorD().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success ||
      !(ldlt.vectorD().minCoeff() > 1e-7f * std::max(max_pivot, 1e-30f))) {
    summary.status = OptimizationStatus::kSingularSystem;
    summary.reason = "the linear system is singular";
    if (!summary.links_without_information.empty())
      summary.reason += " (no modality informs link '" +
                        summary.links_without_information.front() +
                        "' and the Tikhonov parameters are zero)";
    return summary;
  }
  ParameterVector theta = ldlt.solve(gradient);

  // Hard constraints: Lagrange multipliers through the Schur complement.
  if (n_constraint_rows_ > 0) {
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxConstraintRows,
                  kMaxParameters>
        c(n_constraint_rows_, n);
    Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxConstraintRows, 1> error(
        n_constraint_rows_);
    int row = 0;
    for (const Constraint *constraint : constraints_) {
      const ConstraintError e = constraint->Evaluate();
      const LinkJacobianMatrix jacobian =
          e.d_link1 * jacobians_[NodeIndex(constraint->link1())] +
          e.d_link2 * jacobians_[NodeIndex(constraint->link2())];
      for (int d = 0; d < 6; ++d) {
        if (!constraint->options().constraint_directions[d]) continue;
        c.row(row) = jacobian.row(d);
        error(row) = e.error(d);
        summary.max_constraint_error =
            std::max(summary.max_constraint_error, std::abs(e.error(d)));
        ++row;
      }
    }
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0,
                        kMaxParameters, kMaxConstraintRows>
        y = ldlt.solve(c.transpose());
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, 0,
                        kMaxConstraintRows, kMaxConstraintRows>
        schur = c * y;
    // Complete orthogonal decomposition tolerates redundant constraints.
    const Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxConstraintRows, 1>
        rhs = c * theta + error;
    const Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxConstraintRows, 1>
        lambda = schur.completeOrthogonalDecomposition().solve(rhs);
    theta.noalias() -= y * lambda;
  }

  if (!theta.allFinite()) {
    summary.status = OptimizationStatus::kNonFiniteStep;
    summary.reason = "the solution is not finite";
    return summary;
  }
  for (const Node &node : links_) {
    Vector6f delta = Vector6f::Zero();
    for (int k = 0; k < node.n_free; ++k)
      delta(node.directions[k]) = theta(node.first_index + k);
    summary.max_rotation_step =
        std::max(summary.max_rotation_step, delta.head<3>().norm());
    summary.max_translation_step =
        std::max(summary.max_translation_step, delta.tail<3>().norm());
  }
  if (summary.max_rotation_step > kPi) {
    summary.status = OptimizationStatus::kStepRejected;
    summary.reason = "the step rotates by more than 180 degrees";
    return summary;
  }
  summary.predicted_improvement =
      gradient.dot(theta) + 0.5f * theta.dot(hessian * theta);
  ApplyParameterStep(theta);
  summary.status = OptimizationStatus::kStepAccepted;
  summary.step_accepted = true;
  return summary;
}

}  // namespace kinetrack
