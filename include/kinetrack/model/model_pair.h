// SPDX-License-Identifier: MIT
// A RegionModel and a DepthModel of the same body, generated from one render
// per view when both have to be generated.
#ifndef KINETRACK_MODEL_MODEL_PAIR_H_
#define KINETRACK_MODEL_MODEL_PAIR_H_

#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>

#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// What a RegionModel is constructed from.
struct RegionModelInputs {
  std::string name;  ///< the model's name
  ModelOptions options;  ///< its options (model_path, n_divides, ...)
  RegionModel::RelatedBodies related;  ///< other bodies that shape it
  ModelProgress progress;  ///< progress of its generation
  /// The metafile the options were read from (named in errors), if any.
  std::filesystem::path metafile;
};

/// What a DepthModel is constructed from.
struct DepthModelInputs {
  std::string name;  ///< the model's name
  ModelOptions options;  ///< its options (model_path, n_divides, ...)
  std::vector<const Body *> occlusion_bodies;  ///< bodies that hide the body
  ModelProgress progress;  ///< progress of its generation
  /// The metafile the options were read from (named in errors), if any.
  std::filesystem::path metafile;
};

/// Both models of a body, and how they were made.
struct RegionAndDepthModels {
  std::unique_ptr<RegionModel> region;  ///< the region model
  std::unique_ptr<DepthModel> depth;    ///< the depth model
  /// True when every view was rendered once for both models.
  bool shared_renders = false;
};

/// The two models, as their constructors make them: each is loaded from its
/// cache, or imported from M3T's file, when it can be. When both have to be
/// generated and their views are rendered alike (the same sphere_radius,
/// n_divides and view size, no random seed, the region model's fixed bodies
/// the depth model's occlusion bodies and the same camera reach, two cache
/// files), each view is rendered once and both models are filled from that
/// render: the views are the same, bit for bit, as those generated apart,
/// in about two thirds of the time. Both caches' locks are held while they
/// are generated. Throws what the constructors throw, with the model's
/// metafile where the inputs name one.
RegionAndDepthModels MakeRegionAndDepthModels(const Body &body,
                                              const RegionModelInputs &region,
                                              const DepthModelInputs &depth);

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_MODEL_PAIR_H_
