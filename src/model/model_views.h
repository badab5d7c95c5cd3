// SPDX-License-Identifier: MIT
// The per-thread workers that render and fill one view of a RegionModel or
// a DepthModel, and the keys their caches carry: what the models' own
// generation and MakeRegionAndDepthModels (one render per view for both)
// share.
#ifndef KINETRACK_SRC_MODEL_MODEL_VIEWS_H_
#define KINETRACK_SRC_MODEL_MODEL_VIEWS_H_

#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>

#include <memory>
#include <vector>

#include "model_internal.h"

namespace kinetrack::internal {

ModelKey RegionModelKey(const Body &body, const ModelOptions &options,
                        const RegionModel::RelatedBodies &related);
ModelKey DepthModelKey(const Body &body, const ModelOptions &options,
                       const std::vector<const Body *> &occlusion_bodies);

/// Every body a region model renders besides its own (the camera's reach).
std::vector<const Body *> AllRelated(const RegionModel::RelatedBodies &related);

/// A thread's renders for region model views: the main pass (the body and
/// its fixed bodies) and the passes its other related bodies need.
class RegionViewWorker {
 public:
  RegionViewWorker(const Body &body, const RegionModel::RelatedBodies &related,
                   const ModelCamera &camera);
  RegionViewWorker(RegionViewWorker &&) noexcept;
  ~RegionViewWorker();
  /// Renders every pass from `camera2body_pose` and fills `view` from them.
  void Generate(const Transform3fA &camera2body_pose,
                const ModelOptions &options, float offset_quantum,
                uint32_t seed, RegionModel::View *view);
  /// The main pass of the last Generate.
  const ViewRenderer &main_pass() const;
  /// The renders and the mask they share (region_model.cpp).
  struct Passes;

 private:
  std::unique_ptr<Passes> passes_;
};

/// A thread's render for depth model views (the body and its occlusion
/// bodies), and the row counts its sampling reuses.
class DepthViewWorker {
 public:
  DepthViewWorker(const Body &body,
                  const std::vector<const Body *> &occlusion_bodies,
                  const ModelCamera &camera);
  /// A worker without a render of its own, for Fill only.
  DepthViewWorker() = default;
  /// Renders from `camera2body_pose` and fills `view` (not for a worker
  /// made without bodies).
  void Generate(const Transform3fA &camera2body_pose,
                const ModelOptions &options, float offset_quantum,
                uint32_t seed, DepthModel::View *view);
  /// Fills `view` from a render of the same bodies and camera that another
  /// worker made (a region model's main pass when its fixed bodies are the
  /// occlusion bodies).
  void Fill(const ViewRenderer &rendered, const Transform3fA &camera2body_pose,
            const ModelOptions &options, float offset_quantum, uint32_t seed,
            DepthModel::View *view);

 private:
  std::unique_ptr<ViewRenderer> renderer_;
  std::vector<int> rows_before_;
};

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODEL_MODEL_VIEWS_H_
