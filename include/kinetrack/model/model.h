// SPDX-License-Identifier: MIT
// Sparse viewpoint models: for many viewpoints on a sphere around a body,
// precomputed sparse sets of points that modalities use at run time instead
// of rendering (SRT3D / ICG). Shared parts of RegionModel and DepthModel.
#ifndef KINETRACK_MODEL_MODEL_H_
#define KINETRACK_MODEL_MODEL_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/geometry/body.h>

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// Keys shared by RegionModel and DepthModel metafiles (M3T's names and
/// defaults).
struct ModelOptions {
  /// Cache file; INFER_FROM_NAME gives `<metafile dir>/<name>.bin`. Empty: no
  /// cache (always generate).
  std::filesystem::path model_path;
  float sphere_radius =
      0.8f;  ///< distance of the virtual cameras from the body origin, m
  int n_divides =
      4;  ///< Icosahedron subdivisions for the views (4: 2562 views).
  int n_points = 200;  ///< Points sampled per view.
  float max_radius_depth_offset =
      0.05f;                           ///< largest radius of depth offsets, m
  float stride_depth_offset = 0.002f;  ///< radius step between depth offsets, m
  bool use_random_seed =
      false;              ///< sample points with a random (not fixed) seed
  /// Side of the rendered views, pixels; 0: kinetrack's 1000 (M3T renders
  /// 2000, which takes four times as long and tracks no better, see
  /// docs/eval.md "Models at 1000 pixels"). With 0 an M3T model file at
  /// model_path is imported whatever size it was rendered at.
  int image_size = 0;
  /// Region models: a contour point's normal is the direction across the
  /// chord between the contour pixels this many steps before and after it
  /// (M3T: 3, at 2000 pixels; kinetrack's 6 keeps normals as good at 1000).
  int contour_normal_radius = 6;
  /// kinetrack's view size when image_size is 0.
  static constexpr int kDefaultImageSize = 1000;
  /// The side the views are rendered at: image_size, or kDefaultImageSize.
  int view_size() const {
    return image_size > 0 ? image_size : kDefaultImageSize;
  }

  void Validate() const;
  /// Number of depth offsets per point.
  int n_depth_offsets() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.InferablePath("model_path", &model_path, ".bin", false);
    v.Optional("sphere_radius", &sphere_radius);
    v.Optional("n_divides", &n_divides);
    v.Optional("n_points", &n_points);
    v.Optional("max_radius_depth_offset", &max_radius_depth_offset);
    v.Optional("stride_depth_offset", &stride_depth_offset);
    v.Optional("use_random_seed", &use_random_seed);
    v.Optional("image_size", &image_size);
    v.Optional("contour_normal_radius", &contour_normal_radius);
  }
};

/// Progress of model generation: views done out of total.
using ModelProgress = std::function<void(int done, int total)>;

/// How a model was obtained (for logs and tests).
enum class ModelSource {
  kGenerated,
  kLoadedFromCache,
  /// Read from a model file that M3T wrote at model_path, after checking that
  /// it was made from the same body and parameters (then cached as ours).
  kImportedFromM3T,
};

/// Unit vectors of a geodesic sphere: an icosahedron whose triangles are
/// split into four `n_divides` times (10 * 4^n + 2 points).
std::vector<Eigen::Vector3f> GeodesicPoints(int n_divides);
/// How many points GeodesicPoints(n_divides) gives: 10 * 4^n + 2.
int GeodesicViewCount(int n_divides);

/// Camera-to-body poses of virtual cameras at `radius` on the geodesic
/// directions, looking at the body origin (camera z towards the origin).
std::vector<Transform3fA> GeodesicCamera2BodyPoses(int n_divides, float radius);

/// Index of the view whose direction is closest to `direction` (unit vector
/// from the body origin towards the camera, body frame).
int ClosestView(const std::vector<Eigen::Vector3f> &view_directions,
                const Eigen::Vector3f &direction);

/// ClosestView with hysteresis: `previous` (a view index, or -1 for none)
/// is kept while its direction is within `margin` radians of being as close
/// as the closest one. Sparse views are samples: at the border between two
/// views their point sets differ, and a tracker that switches back and forth
/// there never settles (a still image gave a 3-frame cycle of 0.2 deg).
int ClosestView(const std::vector<Eigen::Vector3f> &view_directions,
                const Eigen::Vector3f &direction, int previous, float margin);

/// ClosestView's answer, found among a few candidates: the directions are
/// binned on the six faces of a cube, and each cell keeps, in index order,
/// the views that can be the closest one to any direction inside it (with a
/// margin for float rounding), so a lookup compares some 20 views instead
/// of every one. Gives the view the plain scan gives, ties included
/// (`ViewDirectionIndex.FindsTheViewAPlainScanFinds`).
class ViewDirectionIndex {
 public:
  explicit ViewDirectionIndex(std::vector<Eigen::Vector3f> view_directions);
  /// ClosestView(view_directions, direction).
  int Closest(const Eigen::Vector3f &direction) const;
  /// ClosestView(view_directions, direction, previous, margin).
  int Closest(const Eigen::Vector3f &direction, int previous,
              float margin) const;
  const std::vector<Eigen::Vector3f> &directions() const { return directions_; }
  /// Cells per side of each cube face.
  static constexpr int kCellsPerSide = 16;

 private:
  int Cell(const Eigen::Vector3f &direction) const;
  std::vector<Eigen::Vector3f> directions_;
  /// Candidates of cell c: candidates_[cell_begin_[c] .. cell_begin_[c + 1]).
  std::vector<int> cell_begin_;
  std::vector<int> candidates_;
};

/// The hysteresis margin the modalities use: 0.3 of the mean angle between
/// neighbouring views (2.4 deg at n_divides 3, 1.2 deg at 4), so that the
/// view used is never much farther than the closest one.
float ViewHysteresisMargin(size_t n_views);

/// The body origin-to-camera direction in the body frame, for view lookup.
Eigen::Vector3f ViewDirection(const Transform3fA &body2camera_pose);

namespace internal {
class CompactViews;
struct ModelKey;
struct ModelPairAccess;
}  // namespace internal

/// What RegionModel and DepthModel share: the views in their compact form
/// (docs/architecture.md, "Model files"), view lookup with hysteresis, the
/// stored depth offsets, and the one path by which a model is loaded from
/// its cache, imported from M3T's file or generated.
class SparseViewModel {
 public:
  SparseViewModel(const SparseViewModel &) = delete;
  SparseViewModel &operator=(const SparseViewModel &) = delete;

  int ClosestViewIndex(const Transform3fA &body2camera_pose) const;
  /// With hysteresis around `previous_index` (see ClosestView).
  int ClosestViewIndex(const Transform3fA &body2camera_pose,
                       int previous_index) const;
  int n_views() const;
  /// Metres per step of the stored depth offsets (2 mm for bodies up to
  /// 0.5 m; see docs/architecture.md, "Model files").
  float depth_offset_quantum() const { return depth_offset_quantum_; }
  /// Bytes the views take in memory.
  size_t memory_bytes() const;

  const std::string &name() const { return name_; }
  const Body &body() const { return *body_; }
  const ModelOptions &options() const { return options_; }
  ModelSource source() const { return source_; }
  /// The cache file actually used (model_path, or a sibling; see docs).
  const std::filesystem::path &cache_file() const { return cache_file_; }
  int n_depth_offsets() const { return options_.n_depth_offsets(); }
  /// Intrinsics of the virtual cameras that rendered the views (pose of view
  /// i: GeodesicCamera2BodyPoses(n_divides, sphere_radius)[i]).
  const Intrinsics &view_intrinsics() const { return view_intrinsics_; }

 protected:
  /// Validates `options`; `kind` ("region", "depth") names the model in
  /// messages, `n_planes` is the number of 16-bit planes of its compact
  /// form; `other_bodies` (rendered with the body) must not hold it.
  SparseViewModel(const char *kind, int n_planes, std::string name,
                  const Body &body, const ModelOptions &options,
                  const std::vector<const Body *> &other_bodies);
  ~SparseViewModel();

  /// Fills the views from the first source that has them: the cache when
  /// its key equals `key` (a bad payload is logged and the model made
  /// again), M3T's model file at model_path of `m3t_type` ('r' or 'd'):
  /// `import_m3t(&reason)` returns false with a reason when it is not one,
  /// or `generate()`. Both of these end in SetCompact; the cache is then
  /// written. `caller_holds_lock`: the cache's lock is held already (by
  /// MakeRegionAndDepthModels), so it is not taken again.
  void LoadImportOrGenerate(
      char m3t_type, const internal::ModelKey &key,
      const std::function<bool(std::string *)> &import_m3t,
      const std::function<void()> &generate, bool caller_holds_lock = false);
  /// Depth offset `radius` metres around point `point_index` of a decoded
  /// view's `depth_offsets` (clamped to the largest stored radius).
  float StoredDepthOffset(const std::vector<uint8_t> &depth_offsets,
                          int point_index, float radius) const;
  const internal::CompactViews &compact() const { return *compact_; }
  void SetCompact(internal::CompactViews views);
  const char *kind() const { return kind_; }

 private:
  const char *kind_;
  int n_planes_;
  std::string name_;
  const Body *body_;
  ModelOptions options_;
  /// The views as kept in memory (the uncompressed format-3 payload).
  std::unique_ptr<internal::CompactViews> compact_;
  /// The views' directions for lookups.
  std::unique_ptr<ViewDirectionIndex> view_index_;
  ModelSource source_ = ModelSource::kGenerated;
  std::filesystem::path cache_file_;
  Intrinsics view_intrinsics_;
  float depth_offset_quantum_ = 0.0f;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODEL_MODEL_H_
