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

#include "m3t_model_file.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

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
  /// Face normal (camera frame, facing the camera) at a pixel with a body.
  Eigen::Vector3f FaceNormal(int u, int v) const;
  const VisibilityBuffer &buffer() const { return buffer_; }

 private:
  RendererGeometry geometry_;
  std::unique_ptr<RasterBackend> backend_;
  RasterView view_;
  std::vector<Transform3fA> identity_poses_;
  std::vector<uint8_t> slot_labels_;
  VisibilityBuffer buffer_;
};

/// Depth offsets of the point at pixel (u, v): offsets[i] = depth(u, v) minus
/// the smallest depth of `renderer` within radius (i + 1) * stride, in
/// metres (>= 0). Writes options.n_depth_offsets() values.
void ComputeDepthOffsets(const ViewRenderer &renderer, int u, int v,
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
inline constexpr uint32_t kModelFormatVersion = 3;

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
/// file (a read-only folder) it holds nothing and says so in a log line.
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

/// Fills a model's `views` from the first source that has them: the
/// kinetrack cache at `cache_file` (a bad payload is logged and the model
/// regenerated), M3T's model file at `model_path` of `m3t_type` ('r' or
/// 'd'; only when the cache lives beside it, see CacheFileFor), or
/// generation. A cache is written for the last two. `deserialize(payload)`
/// throws Error on a bad payload, `serialize()` returns one,
/// `import_m3t(&reason)` and `generate()` fill `views`.
template <typename Views, typename Deserialize, typename Serialize,
          typename Import, typename Generate>
ModelSource LoadImportOrGenerate(const char *kind, const std::string &name,
                                 const std::filesystem::path &model_path,
                                 const std::filesystem::path &cache_file,
                                 char m3t_type, const ModelKey &key,
                                 Views *views, Deserialize deserialize,
                                 Serialize serialize, Import import_m3t,
                                 Generate generate) {
  if (auto payload = ReadCache(cache_file, key, name)) {
    try {
      deserialize(*payload);
      return ModelSource::kLoadedFromCache;
    } catch (const Error &error) {
      KINETRACK_LOG(kWarning) << kind << " model '" << name
                              << "': " << error.what() << "; regenerating";
      views->clear();
    }
  }
  // Another process may be generating this cache: wait for it, then look
  // again before generating.
  const CacheLock lock(cache_file, name);
  if (auto payload = ReadCache(cache_file, key, name, false)) {
    try {
      deserialize(*payload);
      return ModelSource::kLoadedFromCache;
    } catch (const Error &) {
      views->clear();
    }
  }
  ModelSource source = ModelSource::kGenerated;
  if (cache_file != model_path &&
      ImportM3TModelFile(kind, name, model_path, m3t_type, import_m3t))
    source = ModelSource::kImportedFromM3T;
  else
    generate();
  WriteCache(cache_file, key, serialize(), name);
  return source;
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODEL_MODEL_INTERNAL_H_
