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
  static std::unique_ptr<DepthModel> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const Body &body, const std::vector<const Body *> &occlusion_bodies = {},
      const ModelProgress &progress = {});

  const View &GetClosestView(const Transform3fA &body2camera_pose) const;
  int ClosestViewIndex(const Transform3fA &body2camera_pose) const;
  /// With hysteresis around `previous_index` (see ClosestView in model.h).
  int ClosestViewIndex(const Transform3fA &body2camera_pose,
                       int previous_index) const;
  const View &view(int index) const { return views_[index]; }
  float DepthOffset(const View &view, int point_index, float radius) const;
  /// Metres per step of the stored depth offsets (see RegionModel).
  float depth_offset_quantum() const { return depth_offset_quantum_; }

  const std::string &name() const { return name_; }
  const Body &body() const { return *body_; }
  const Options &options() const { return options_; }
  const std::vector<View> &views() const { return views_; }
  ModelSource source() const { return source_; }
  const std::filesystem::path &cache_file() const { return cache_file_; }
  int n_depth_offsets() const { return options_.n_depth_offsets(); }
  /// Intrinsics of the virtual cameras that rendered the views (pose of view
  /// i: GeodesicCamera2BodyPoses(n_divides, sphere_radius)[i]).
  const Intrinsics &view_intrinsics() const { return view_intrinsics_; }

 private:
  void Generate(const std::vector<const Body *> &occlusion_bodies,
                const ModelProgress &progress);
  /// Rounds points and normals to what a model file stores.
  void Quantize();
  std::string Serialize() const;
  void Deserialize(const std::string &payload);

  std::string name_;
  const Body *body_;
  Options options_;
  std::vector<View> views_;
  std::vector<Eigen::Vector3f> view_directions_;
  ModelSource source_ = ModelSource::kGenerated;
  std::filesystem::path cache_file_;
  Intrinsics view_intrinsics_;
  float depth_offset_quantum_ = 0.0f;
  std::array<float, 3> grid_origin_{};  ///< of the points' 16-bit grid
  std::array<float, 3> grid_step_{};
};

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_DEPTH_MODEL_H_
