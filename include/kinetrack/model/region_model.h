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

class RegionModel : public SparseViewModel {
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
  float DepthOffset(const View &view, int point_index, float radius) const {
    return StoredDepthOffset(view.depth_offsets, point_index, radius);
  }

 private:
  friend struct internal::ModelPairAccess;
  /// The public constructor, or (with `pregenerated`) one whose views, where
  /// it would generate them, are those given, made while the caller holds the
  /// cache's lock (MakeRegionAndDepthModels).
  RegionModel(std::string name, const Body &body, const Options &options,
              const RelatedBodies &related, const ModelProgress &progress,
              const std::vector<View> *pregenerated);
  std::vector<View> Generate(const RelatedBodies &related,
                             const ModelProgress &progress) const;
  /// Replaces the compact form by `views`, rounded to what it stores.
  void Encode(const std::vector<View> &views);
};

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_REGION_MODEL_H_
