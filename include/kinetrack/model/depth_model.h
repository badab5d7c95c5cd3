// SPDX-License-Identifier: MIT
// The sparse viewpoint model of the depth modality (ICG): per view, points
// on the visible surface with their normals.
#ifndef KINETRACK_MODEL_DEPTH_MODEL_H_
#define KINETRACK_MODEL_DEPTH_MODEL_H_

#include <kinetrack/model/model.h>

#include <memory>
#include <string>
#include <vector>

namespace kinetrack {
namespace internal {
class CompactViews;
}

class DepthModel {
 public:
  using Options = ModelOptions;

  struct DataPoint {
    Eigen::Vector3f center_f_body;  ///< point on the visible surface
    Eigen::Vector3f
        normal_f_body;  ///< unit surface normal, towards the camera side
  };

  struct View {
    Eigen::Vector3f
        orientation;  ///< unit direction from the body origin to the camera
    float surface_area =
        0.0f;  ///< visible surface area at sphere_radius, m^2 (projected)
    std::vector<DataPoint> data_points;
    /// n_depth_offsets() per point, in steps of depth_offset_quantum()
    /// (read them with DepthOffset).
    std::vector<uint8_t> depth_offsets;
  };

  /// Loads from the cache if it matches, else generates on all cores and
  /// writes the cache. `occlusion_bodies` share the body's frame and hide
  /// parts of it (M3T's occlusion_bodies).
  DepthModel(std::string name, const Body &body, const Options &options,
             const std::vector<const Body *> &occlusion_bodies = {},
             const ModelProgress &progress = {});
  ~DepthModel();
  static std::unique_ptr<DepthModel> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const Body &body, const std::vector<const Body *> &occlusion_bodies = {},
      const ModelProgress &progress = {});

  int ClosestViewIndex(const Transform3fA &body2camera_pose) const;
  /// With hysteresis around `previous_index` (see ClosestView in model.h).
  int ClosestViewIndex(const Transform3fA &body2camera_pose,
                       int previous_index) const;
  int n_views() const;
  /// Views are kept compact, as RegionModel's: this decodes one into `view`
  /// (without allocating once its vectors have grown).
  void DecodeView(int index, View *view) const;
  /// A decoded copy of one view, or of all (for tools and tests).
  View view(int index) const;
  std::vector<View> views() const;
  float surface_area(int index) const;
  float DepthOffset(const View &view, int point_index, float radius) const;
  /// Metres per step of the stored depth offsets (see RegionModel).
  float depth_offset_quantum() const { return depth_offset_quantum_; }
  /// Bytes the views take in memory.
  size_t memory_bytes() const;

  const std::string &name() const { return name_; }
  const Body &body() const { return *body_; }
  const Options &options() const { return options_; }
  ModelSource source() const { return source_; }
  const std::filesystem::path &cache_file() const { return cache_file_; }
  int n_depth_offsets() const { return options_.n_depth_offsets(); }
  /// Intrinsics of the virtual cameras that rendered the views (pose of view
  /// i: GeodesicCamera2BodyPoses(n_divides, sphere_radius)[i]).
  const Intrinsics &view_intrinsics() const { return view_intrinsics_; }

 private:
  void Generate(const std::vector<const Body *> &occlusion_bodies,
                const ModelProgress &progress);
  /// Replaces the compact form by `views`, rounded to what it stores.
  void Encode(const std::vector<View> &views);
  std::string Serialize() const;
  void Deserialize(const std::string &payload);

  std::string name_;
  const Body *body_;
  Options options_;
  std::vector<View> staging_;  ///< views before Encode (empty afterwards)
  /// The views as kept in memory (the uncompressed format-3 payload).
  std::unique_ptr<internal::CompactViews> compact_;
  ModelSource source_ = ModelSource::kGenerated;
  std::filesystem::path cache_file_;
  Intrinsics view_intrinsics_;
  float depth_offset_quantum_ = 0.0f;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_DEPTH_MODEL_H_
