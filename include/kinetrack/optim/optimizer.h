// SPDX-License-Identifier: MIT
// The optimizer of one kinematic structure: it maps every modality's
// gradient and Hessian (body frame) through the link Jacobians into one
// system over the structure's free directions, adds soft constraints and
// Tikhonov regularization, enforces hard constraints with Lagrange
// multipliers, solves, and updates all link and body poses.
#ifndef KINETRACK_OPTIM_OPTIMIZER_H_
#define KINETRACK_OPTIM_OPTIMIZER_H_

#include <kinetrack/optim/constraint.h>
#include <kinetrack/optim/link.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// M3T's Optimizer keys.
struct OptimizerOptions {
  float tikhonov_parameter_rotation =
      1000.0f;  ///< Regularization of rotation directions.
  float tikhonov_parameter_translation =
      30000.0f;  ///< Regularization of translation directions.

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("tikhonov_parameter_rotation", &tikhonov_parameter_rotation);
    v.Optional("tikhonov_parameter_translation",
               &tikhonov_parameter_translation);
  }
};

/// What one update step did.
/// How one optimization step ended.
enum class OptimizationStatus {
  kStepAccepted,       ///< the poses moved by the step
  kNoFreeDirections,   ///< the structure has nothing to optimize
  kNonFiniteGradient,  ///< a modality gave a NaN or infinite gradient/Hessian
  kSingularSystem,     ///< the linear system has no unique solution
  kNonFiniteStep,      ///< the solution is NaN or infinite
  kStepRejected,       ///< the step is implausible (turns more than 180 deg)
};
/// "step accepted", "no free directions", "non-finite gradient", ...
const char *OptimizationStatusName(OptimizationStatus status);

struct OptimizationSummary {
  OptimizationStatus status = OptimizationStatus::kNoFreeDirections;
  bool step_accepted = false;  ///< status == kStepAccepted
  std::string reason;          ///< why a step was not taken, in words
  /// Increase of the log-likelihood the quadratic model predicts (>= 0).
  float predicted_improvement = 0.0f;
  float max_rotation_step = 0.0f;     ///< rad, largest over links
  float max_translation_step = 0.0f;  ///< m, largest over links
  float max_constraint_error = 0.0f;  ///< of hard constraints before the step
  /// Links whose directions no modality (or constraint) informs; they only
  /// move with their parents.
  std::vector<std::string> links_without_information;
  /// One line: "step accepted: 0.31 deg, 1.20 mm, predicted improvement
  /// 12.3" or "singular system: <reason>".
  std::string BriefReport() const;
};

class Optimizer {
 public:
  using Options = OptimizerOptions;
  /// Most free directions of one structure (about ten 6-DoF links); the
  /// linear algebra then runs on fixed-capacity storage without allocating.
  static constexpr int kMaxParameters = 64;
  static constexpr int kMaxConstraintRows = 64;
  using ParameterVector =
      Eigen::Matrix<float, Eigen::Dynamic, 1, 0, kMaxParameters, 1>;
  using ParameterMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic,
                                        0, kMaxParameters, kMaxParameters>;
  using LinkJacobianMatrix =
      Eigen::Matrix<float, 6, Eigen::Dynamic, 0, 6, kMaxParameters>;

  /// Flattens the tree below `root_link`. Throws Error for a link that is
  /// its own ancestor or appears twice, or constraints on links outside it.
  Optimizer(std::string name, Link &root_link,
            std::vector<Constraint *> constraints = {},
            std::vector<SoftConstraint *> soft_constraints = {},
            const Options &options = {});
  ~Optimizer();
  Optimizer(const Optimizer &) = delete;
  Optimizer &operator=(const Optimizer &) = delete;
  static std::unique_ptr<Optimizer> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      Link &root_link, std::vector<Constraint *> constraints = {},
      std::vector<SoftConstraint *> soft_constraints = {});

  /// Sets every body and link pose from the root's pose and the joints.
  void CalculateConsistentPoses();
  /// One update: uses the modalities' current gradients and Hessians.
  OptimizationSummary CalculateOptimization();
  /// Sets the root link's pose and propagates it (detectors use this).
  void SetRootLinkPose(const Transform3fA &link2world_pose,
                       bool reset_joint_poses = false);

  const std::string &name() const { return name_; }
  const Options &options() const { return options_; }
  Link &root_link() const { return *links_.front().link; }
  /// Links in depth-first order (root first).
  std::vector<Link *> links() const;
  /// The same without a list: link(0) is the root.
  int n_links() const { return static_cast<int>(links_.size()); }
  Link &link(int index) const { return *links_[index].link; }
  /// All modalities of all links, in link order.
  const std::vector<Modality *> &modalities() const { return modalities_; }
  const std::vector<Constraint *> &constraints() const { return constraints_; }
  const std::vector<SoftConstraint *> &soft_constraints() const {
    return soft_constraints_;
  }
  int n_parameters() const { return n_parameters_; }

  /// 6 x n_parameters Jacobian of link i's frame twist (link frame) with
  /// respect to the structure's parameters, at the current poses.
  LinkJacobianMatrix LinkJacobian(int link_index);
  /// Applies a parameter vector (as a step would) and propagates poses.
  void ApplyParameterStep(const ParameterVector &theta);

 private:
  struct Node {
    Link *link;
    int parent;       // index into links_, -1 for the root
    int first_index;  // first parameter of this link's free directions
    int n_free;
    std::array<int, 6>
        directions;  // free direction indices, first n_free valid
  };
  void Flatten(Link &link, int parent, std::vector<Link *> *path);
  void ComputeJacobians();
  int NodeIndex(const Link &link) const;

  std::string name_;
  Options options_;
  std::vector<Node> links_;
  std::vector<Modality *> modalities_;
  std::vector<Constraint *> constraints_;
  std::vector<SoftConstraint *> soft_constraints_;
  int n_parameters_ = 0;
  int n_constraint_rows_ = 0;
  // Fixed-capacity scratch: no allocation per step.
  std::vector<LinkJacobianMatrix> jacobians_;
};

}  // namespace kinetrack

#endif  // KINETRACK_OPTIM_OPTIMIZER_H_
