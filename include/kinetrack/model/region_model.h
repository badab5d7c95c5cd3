// SPDX-License-Identifier: MIT
// The sparse viewpoint model of the region modality (SRT3D): per view,
// contour points with outward normals and the distances along each normal
// over which the silhouette stays foreground or background.
#ifndef KINETRACK_MODEL_REGION_MODEL_H_
#define KINETRACK_MODEL_REGION_MODEL_H_

#include <kinetrack/model/model.h>

#include <memory>
#include <string>
#include <vector>

namespace kinetrack {
namespace internal {
class CompactViews;
}

class RegionModel {
 public:
  using Options = ModelOptions;

  struct DataPoint {
    Eigen::Vector3f center_f_body;  ///< contour point
    Eigen::Vector3f
        normal_f_body;  ///< outward contour normal (perpendicular to the view)
    float
        foreground_distance;  ///< metres the normal stays inside the silhouette
    float background_distance;  ///< metres it stays outside (float max: to the
                                ///< border)
  };

  struct View {
    Eigen::Vector3f
        orientation;  ///< unit direction from the body origin to the camera
    float contour_length =
        0.0f;  ///< valid contour length at sphere_radius, metres
    std::vector<DataPoint> data_points;
    /// n_depth_offsets() values per data point, concatenated, in steps of
    /// depth_offset_quantum() (read them with DepthOffset).
    std::vector<uint8_t> depth_offsets;
  };

  /// Other bodies that shape the model (M3T's multi-region models). All are
  /// rendered in the main body's frame (body2world = identity).
  struct RelatedBodies {
    std::vector<const Body *>
        fixed_bodies;  ///< rigidly attached, other region: occlude
    std::vector<const Body *>
        movable_bodies;  ///< may move: points they can cover are dropped
    std::vector<const Body *>
        fixed_same_region_bodies;  ///< same region, attached
    std::vector<const Body *>
        movable_same_region_bodies;  ///< same region, movable
    bool empty() const {
      return fixed_bodies.empty() && movable_bodies.empty() &&
             fixed_same_region_bodies.empty() &&
             movable_same_region_bodies.empty();
    }
  };

  /// Loads the model from its cache if it matches the body, related bodies
  /// and options; otherwise generates it on all cores (reporting through
  /// `progress`) and writes the cache. Throws Error for invalid options.
  RegionModel(std::string name, const Body &body, const Options &options,
              const RelatedBodies &related = {},
              const ModelProgress &progress = {});
  ~RegionModel();
  static std::unique_ptr<RegionModel> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const Body &body, const RelatedBodies &related = {},
      const ModelProgress &progress = {});

  int ClosestViewIndex(const Transform3fA &body2camera_pose) const;
  /// With hysteresis around `previous_index` (see ClosestView in model.h).
  int ClosestViewIndex(const Transform3fA &body2camera_pose,
                       int previous_index) const;
  int n_views() const;
  /// Views are kept in their compact form (see docs/architecture.md, "Model
  /// files"); this decodes one into `view`, without allocating once its
  /// vectors have grown to n_points.
  void DecodeView(int index, View *view) const;
  /// A decoded copy of one view, or of all (for tools and tests).
  View view(int index) const;
  std::vector<View> views() const;
  float contour_length(int index) const;
  /// Depth offset of a data point for a radius in metres (clamped to the
  /// largest stored radius).
  float DepthOffset(const View &view, int point_index, float radius) const;
  /// Metres per step of the stored depth offsets (2 mm for bodies up to
  /// 0.5 m; see docs/architecture.md, "Model files").
  float depth_offset_quantum() const { return depth_offset_quantum_; }
  /// Bytes the views take in memory.
  size_t memory_bytes() const;

  const std::string &name() const { return name_; }
  const Body &body() const { return *body_; }
  const Options &options() const { return options_; }
  ModelSource source() const { return source_; }
  /// The cache file actually used (model_path, or a sibling; see docs).
  const std::filesystem::path &cache_file() const { return cache_file_; }
  int n_depth_offsets() const { return options_.n_depth_offsets(); }
  /// Intrinsics of the virtual cameras that rendered the views (pose of view
  /// i: GeodesicCamera2BodyPoses(n_divides, sphere_radius)[i]).
  const Intrinsics &view_intrinsics() const { return view_intrinsics_; }

 private:
  void Generate(const RelatedBodies &related, const ModelProgress &progress);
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

#endif  // KINETRACK_MODEL_REGION_MODEL_H_
