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

class DepthModel : public SparseViewModel {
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

  /// Views are kept compact, as RegionModel's: this decodes one into `view`
  /// (without allocating once its vectors have grown).
  void DecodeView(int index, View *view) const;
  /// A decoded copy of one view, or of all (for tools and tests).
  View view(int index) const;
  std::vector<View> views() const;
  float surface_area(int index) const;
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
  DepthModel(std::string name, const Body &body, const Options &options,
             const std::vector<const Body *> &occlusion_bodies,
             const ModelProgress &progress,
             const std::vector<View> *pregenerated);
  std::vector<View> Generate(const std::vector<const Body *> &occlusion_bodies,
                             const ModelProgress &progress) const;
  /// Replaces the compact form by `views`, rounded to what it stores.
  void Encode(const std::vector<View> &views);
};

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_DEPTH_MODEL_H_
