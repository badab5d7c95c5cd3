// SPDX-License-Identifier: MIT
// A minimal single-body tracking loop (the Tracker's Starting and Tracking
// steps for one rigid body), used to test modalities on their own.
#ifndef KINETRACK_TESTS_SUPPORT_TRACKING_LOOP_H_
#define KINETRACK_TESTS_SUPPORT_TRACKING_LOOP_H_

#include <kinetrack/core/lie.h>
#include <kinetrack/modality/modality.h>

#include <Eigen/Cholesky>
#include <set>
#include <vector>

namespace kinetrack::testing {

struct LoopOptions {
  int n_corr_iterations = 5;
  int n_update_iterations = 2;
  float tikhonov_rotation = 1000.0f;
  float tikhonov_translation = 30000.0f;
};

inline void RunRenderers(const std::vector<Renderer *> &renderers) {
  std::set<Renderer *> done;
  for (Renderer *renderer : renderers)
    if (done.insert(renderer).second) renderer->StartRendering();
}

inline void StartModalities(const std::vector<Modality *> &modalities,
                            int iteration) {
  for (Modality *m : modalities) RunRenderers(m->start_modality_renderers());
  for (Modality *m : modalities) m->StartModality(iteration, 0);
}

inline void NewtonStep(Body *body, const std::vector<Modality *> &modalities,
                       const LoopOptions &options) {
  Vector6f gradient = Vector6f::Zero();
  Matrix6f hessian = Matrix6f::Zero();
  for (Modality *m : modalities) {
    gradient += m->gradient();
    hessian += m->hessian();
  }
  Matrix6f a = -hessian;
  a.diagonal().head<3>().array() += options.tikhonov_rotation;
  a.diagonal().tail<3>().array() += options.tikhonov_translation;
  const Vector6f theta = a.ldlt().solve(gradient);
  if (theta.allFinite())
    body->set_body2world_pose(body->body2world_pose() * PoseIncrement(theta));
}

inline void TrackingStep(Body *body, const std::vector<Modality *> &modalities,
                         int iteration, const LoopOptions &options = {}) {
  for (int corr = 0; corr < options.n_corr_iterations; ++corr) {
    for (Modality *m : modalities) RunRenderers(m->correspondence_renderers());
    for (Modality *m : modalities) m->CalculateCorrespondences(iteration, corr);
    for (int update = 0; update < options.n_update_iterations; ++update) {
      for (Modality *m : modalities)
        m->CalculateGradientAndHessian(iteration, corr, update);
      NewtonStep(body, modalities, options);
    }
  }
  for (Modality *m : modalities) RunRenderers(m->results_renderers());
  for (Modality *m : modalities) m->CalculateResults(iteration);
}

}  // namespace kinetrack::testing

#endif  // KINETRACK_TESTS_SUPPORT_TRACKING_LOOP_H_
