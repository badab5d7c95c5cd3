// SPDX-License-Identifier: MIT
// Private helpers shared by RegionModel and DepthModel: labelled view
// renders, depth offsets and the cache file format.
#ifndef KINETRACK_SRC_MODEL_MODEL_INTERNAL_H_
#define KINETRACK_SRC_MODEL_MODEL_INTERNAL_H_

#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/model/model.h>
#include <kinetrack/render/raster.h>
#include <kinetrack/render/renderer_geometry.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "m3t_model_file.h"

namespace kinetrack::internal {

/// Pixel labels of a view render.
inline constexpr uint8_t kLabelNone = 0, kLabelMain = 1, kLabelOther = 2;

struct LabeledBody {
  const Body *body;
  uint8_t label;
};

/// Intrinsics and depth range of the virtual model cameras (the body of
/// `diameter` fills the image with a small margin).
struct ModelCamera {
  Intrinsics intrinsics;
  float z_min;
  float z_max;
};
ModelCamera ComputeModelCamera(const ModelOptions &options, const Body &body,
                               const std::vector<const Body *> &other_bodies);

/// Renders a set of labelled bodies, all at body2world = identity (parts of
/// one object share its frame), from a virtual camera.
class ViewRenderer {
 public:
  ViewRenderer(const std::vector<LabeledBody> &bodies,
               const ModelCamera &camera);
  void Render(const Transform3fA &camera2body_pose);
  const Intrinsics &intrinsics() const { return view_.intrinsics; }
  int size() const { return view_.intrinsics.width; }
  uint8_t Label(int u, int v) const {
    const uint32_t primitive = buffer_.primitive[buffer_.Index(u, v)];
    return primitive ? slot_labels_[VisibilityBuffer::Slot(primitive)]
                     : kLabelNone;
  }
  float Depth(int u, int v) const { return buffer_.Depth(u, v); }
  /// The pixels the last render may have drawn, as half-open ranges inside
  /// the image (empty when it drew nothing); every other pixel is
  /// background.
  struct DrawnRange {
    int u_begin = 0, u_end = 0, v_begin = 0, v_end = 0;
  };
  DrawnRange drawn() const {
    DrawnRange range;
    range.u_begin = std::max(buffer_.dirty_u_min, 0);
    range.u_end =
        std::max(range.u_begin, std::min(buffer_.dirty_u_max, size() - 1) + 1);
    range.v_begin = std::max(buffer_.dirty_v_min, 0);
    range.v_end =
        std::max(range.v_begin, std::min(buffer_.dirty_v_max, size() - 1) + 1);
    return range;
  }
  /// Row v of the main-label mask: out[i] = 255 where pixel (u_begin + i, v)
  /// shows a body labelled main, else 0, for u_begin + i < u_end.
  void MainMaskRow(int v, int u_begin, int u_end, uint8_t *out) const {
    const uint32_t *row = buffer_.primitive.data() + buffer_.Index(0, v);
    const uint8_t *mask_by_slot = mask_by_slot_.data();
    for (int u = u_begin; u < u_end; ++u)
      out[u - u_begin] = mask_by_slot[row[u] >> 24];
  }
  /// How many pixels (u_begin..u_end - 1, v) show a body labelled main.
  int CountMainInRow(int v, int u_begin, int u_end) const {
    const uint32_t *row = buffer_.primitive.data() + buffer_.Index(0, v);
    const uint8_t *mask_by_slot = mask_by_slot_.data();
    int count = 0;
    for (int u = u_begin; u < u_end; ++u) count += mask_by_slot[row[u] >> 24];
    return count / 255;
  }
  /// Face normal (camera frame, facing the camera) at a pixel with a body.
  Eigen::Vector3f FaceNormal(int u, int v) const;
  const VisibilityBuffer &buffer() const { return buffer_; }

 private:
  RendererGeometry geometry_;
  std::unique_ptr<RasterBackend> backend_;
  RasterView view_;
  std::vector<Transform3fA> identity_poses_;
  std::vector<uint8_t> slot_labels_;
  /// 255 for the primitive ids' top byte (slot + 1) of main bodies, else 0.
  std::array<uint8_t, 256> mask_by_slot_{};
  VisibilityBuffer buffer_;
};

using kinetrack::RoundHalfAwayFromZero;  // core/types.h

/// Depth offsets of the point at pixel (u, v): offsets[i] = depth(u, v) minus
/// the smallest depth of `renderer` within radius (i + 1) * stride, in
/// metres (>= 0). Writes options.n_depth_offsets() values.
void ComputeDepthOffsets(const ViewRenderer &renderer, int u, int v,
                         float pixel_to_meter, const ModelOptions &options,
                         float *offsets);
/// The same offsets from every sample of the square grid (the plain form
/// that ComputeDepthOffsets, which walks only the samples that can count,
/// is tested against).
void ComputeDepthOffsetsPlain(const ViewRenderer &renderer, int u, int v,
                              float pixel_to_meter, const ModelOptions &options,
                              float *offsets);

/// Identity of a model's inputs, stored in and compared with cache files.
struct ModelKey {
  char type;  ///< 'R' region, 'D' depth
  ModelOptions options;
  /// (role, name, geometry hash) of the main body and every related body.
  std::vector<std::tuple<char, std::string, uint64_t>> bodies;
  void Write(BinaryWriter *writer) const;
  /// Empty if the stored key equals this one, else what differs.
  std::string Compare(BinaryReader *reader) const;
};

/// Magic and format version of kinetrack model files.
inline constexpr char kModelMagic[8] = {'K', 'T', 'M', 'O',
                                        'D', 'E', 'L', '\0'};
inline constexpr uint32_t kModelFormatVersion = 5;

/// The file a cache is read from and written to. A file at model_path that
/// is not a kinetrack model (an M3T cache, say) is never overwritten: the
/// cache then lives beside it as <stem>.kinetrack<ext>.
std::filesystem::path CacheFileFor(const std::filesystem::path &model_path);

/// Reads a cache: the payload after the key (or nullopt with a logged
/// reason if it is absent, stale or corrupt).
/// `log_reasons` false: say nothing (a second look after waiting for the
/// lock, which would repeat the first look's reason).
std::optional<std::string> ReadCache(const std::filesystem::path &file,
                                     const ModelKey &key,
                                     const std::string &model_name,
                                     bool log_reasons = true);
/// Writes a cache atomically (failures are logged, not thrown: the model is
/// still valid in memory).
void WriteCache(const std::filesystem::path &file, const ModelKey &key,
                const std::string &payload, const std::string &model_name);

/// While alive, holds an exclusive lock on <cache_file>.lock (flock), so
/// that of two processes or threads that need the same missing cache one
/// generates it and the other waits, then loads it. Without a lockable
/// file (a read-only folder) it holds nothing and says so in a log line;
/// without a cache file (an empty model_path) it holds nothing and writes
/// nothing.
class CacheLock {
 public:
  CacheLock(const std::filesystem::path &cache_file,
            const std::string &model_name);
  ~CacheLock();
  CacheLock(const CacheLock &) = delete;
  CacheLock &operator=(const CacheLock &) = delete;

 private:
  int fd_ = -1;
};

/// Runs `fill(worker, camera2body_pose, seed, index)` for every geodesic
/// view of `options` on all cores. `make_worker()` builds a thread's
/// renderers (once on the calling thread first, so that bad input fails here
/// and not in a worker); `progress(done, total)` is called under a lock.
/// View i's seed is the same for every model of the same options, so that
/// models generated apart and together sample alike.
template <typename MakeWorker, typename Fill>
void ForEachView(const ModelOptions &options, MakeWorker make_worker, Fill fill,
                 const ModelProgress &progress) {
  const std::vector<Transform3fA> poses =
      GeodesicCamera2BodyPoses(options.n_divides, options.sphere_radius);
  const int n_views = static_cast<int>(poses.size());
  make_worker();
  const uint32_t base_seed =
      options.use_random_seed ? std::random_device{}() : 7u;
  std::atomic<int> n_done{0};
  std::mutex progress_mutex;
#pragma omp parallel
  {
    auto worker = make_worker();
#pragma omp for schedule(dynamic, 4)
    for (int i = 0; i < n_views; ++i) {
      fill(worker, poses[i], base_seed + 7919u * static_cast<uint32_t>(i), i);
      const int done = ++n_done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(done, n_views);
      }
    }
  }
}

/// What every generation ends with: the views get the exact geodesic
/// directions, as an imported M3T model has them (the normalised camera
/// positions differ in the last bit); a log line; an Error when every view
/// is empty (`empty_view_text` says what an empty view lacks: "shows any
/// surface").
template <typename View>
void FinishViews(const char *kind, const std::string &name, const Body &body,
                 const ModelOptions &options, const char *empty_view_text,
                 double seconds, std::vector<View> *views) {
  const std::vector<Eigen::Vector3f> directions =
      GeodesicPoints(options.n_divides);
  for (size_t i = 0; i < views->size(); ++i)
    (*views)[i].orientation = directions[i];
  int n_empty = 0;
  for (const View &view : *views) n_empty += view.data_points.empty();
  const int n_views = static_cast<int>(views->size());
  KINETRACK_LOG(kInfo) << kind << " model '" << name << "': generated "
                       << n_views << " views in " << seconds << " s";
  if (n_empty == n_views)
    throw Error(std::string(kind) + " model '" + name + "': no view of body '" +
                body.name() + "' " + empty_view_text);
  if (n_empty > 0)
    KINETRACK_LOG(kInfo) << kind << " model '" << name << "': " << n_empty
                         << " of " << n_views << " views are empty";
}

/// Generates one view per geodesic direction of `options` on all cores:
/// ForEachView with `fill(worker, camera2body_pose, seed, view)`, then
/// FinishViews.
template <typename View, typename MakeWorker, typename Fill>
std::vector<View> GenerateViews(const char *kind, const std::string &name,
                                const Body &body, const ModelOptions &options,
                                const char *empty_view_text,
                                MakeWorker make_worker, Fill fill,
                                const ModelProgress &progress) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<View> views(GeodesicViewCount(options.n_divides));
  ForEachView(
      options, make_worker,
      [&](auto &worker, const Transform3fA &pose, uint32_t seed, int i) {
        fill(worker, pose, seed, &views[i]);
      },
      progress);
  FinishViews(
      kind, name, body, options, empty_view_text,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count(),
      &views);
  return views;
}

/// The decoded copies of all of a model's views (for tools and tests).
template <typename Model>
std::vector<typename Model::View> DecodeAllViews(const Model &model) {
  std::vector<typename Model::View> all(model.n_views());
  for (size_t i = 0; i < all.size(); ++i)
    model.DecodeView(static_cast<int>(i), &all[i]);
  return all;
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODEL_MODEL_INTERNAL_H_
