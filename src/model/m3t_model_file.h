// SPDX-License-Identifier: MIT
// Reading model files that M3T wrote (its RegionModel, format version 10, and
// DepthModel, version 9), so that an M3T user's cached models are reused.
// Such a file is trusted only after every input it records has been checked
// against ours: the model parameters, the body's geometry file, unit,
// winding, culling, diameter and geometry2body_pose, the related bodies, and
// the views' directions (one per geodesic view of n_divides); otherwise it is
// ignored with the reason, and the model is generated.
//
// The layout, as M3T writes it (native byte order, 64-bit size_t):
//   char type ('r' or 'd'), int32 version,
//   float sphere_radius, int32 n_divides, int32 n_points,
//   float max_radius_depth_offset, float stride_depth_offset,
//   bool use_random_seed, int32 image_size,
//   body data of the main body:
//     uint64 n, n chars geometry_path, float geometry_unit_in_meter,
//     bool geometry_counterclockwise, bool geometry_enable_culling,
//     float maximum_body_diameter, float[16] geometry2body_pose (column-major),
//   region: uint64 total, then for fixed, fixed same-region, movable, movable
//     same-region bodies: uint64 count and each body's data;
//   depth: uint64 count and each occlusion body's data;
//   uint64 n_views, then per view n_points data points, float[3] orientation
//     (camera to body, body frame) and float contour_length (region, m) or
//     surface_area (depth, m^2).
//   Region data point: float[3] center, float[3] normal, float
//   foreground_distance, float background_distance, float[30] depth_offsets;
//   depth data point: float[3] center, float[3] normal, float[30] offsets.
#ifndef KINETRACK_SRC_MODEL_M3T_MODEL_FILE_H_
#define KINETRACK_SRC_MODEL_M3T_MODEL_FILE_H_

#include <kinetrack/core/logging.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::internal {

inline constexpr int kM3TRegionModelVersion = 10;
inline constexpr int kM3TDepthModelVersion = 9;
inline constexpr int kM3TMaxDepthOffsets = 30;

/// True if the file starts like an M3T model of `type` ('r' or 'd').
bool LooksLikeM3TModel(const std::filesystem::path &path, char type);

/// Reads an M3T region model into `views` (in kinetrack's view order; depth
/// offsets in steps of `offset_quantum`) if it
/// matches; otherwise returns false and says why in `reason`.
bool ImportM3TRegionModel(const std::filesystem::path &path, const Body &body,
                          const RegionModel::RelatedBodies &related,
                          const ModelOptions &options, float offset_quantum,
                          std::vector<RegionModel::View> *views,
                          std::string *reason);

/// The same for an M3T depth model with its occlusion bodies.
bool ImportM3TDepthModel(const std::filesystem::path &path, const Body &body,
                         const std::vector<const Body *> &occlusion_bodies,
                         const ModelOptions &options, float offset_quantum,
                         std::vector<DepthModel::View> *views,
                         std::string *reason);

/// The models' import step: if `model_path` holds an M3T model of `type`
/// ('r' or 'd'), runs `import(&reason)` and logs the outcome for the `kind`
/// ("region", "depth") model `name`; true if the views came from the file.
template <typename Import>
bool ImportM3TModelFile(const char *kind, const std::string &name,
                        const std::filesystem::path &model_path, char type,
                        Import import) {
  if (!LooksLikeM3TModel(model_path, type)) return false;
  std::string reason;
  if (import(&reason)) {
    KINETRACK_LOG(kInfo) << kind << " model '" << name << "': imported M3T's "
                         << model_path.string();
    return true;
  }
  KINETRACK_LOG(kWarning) << kind << " model '" << name
                          << "': not using M3T's model file "
                          << model_path.string() << " (" << reason
                          << "); generating the model";
  return false;
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODEL_M3T_MODEL_FILE_H_
