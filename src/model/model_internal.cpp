// SPDX-License-Identifier: MIT
#include "model_internal.h"

#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace kinetrack::internal {
namespace fs = std::filesystem;

ModelCamera ComputeModelCamera(const ModelOptions &options, const Body &body,
                               const std::vector<const Body *> &other_bodies) {
  const float radius = options.sphere_radius;
  const float diameter = body.maximum_body_diameter();
  if (!(diameter > 0.0f))
    throw Error("body '" + body.name() + "' has zero extent");
  if (diameter >= 1.6f * radius)
    throw Error(
        "sphere_radius " + std::to_string(radius) +
            " m is too small for body '" + body.name() + "' of diameter " +
            std::to_string(diameter) +
            " m; use sphere_radius >= " + std::to_string(0.625f * diameter),
        {}, "sphere_radius");
  // The body's bounding sphere fills the image up to a 10-pixel border.
  const float half_angle = std::asin(0.5f * diameter / radius);
  const float focal_length = 0.5f *
                             static_cast<float>(options.view_size() - 20) /
                             std::tan(half_angle);
  const float principal_point =
      0.5f * static_cast<float>(options.view_size()) - 0.5f;
  ModelCamera camera;
  camera.intrinsics = {focal_length,        focal_length,
                       principal_point,     principal_point,
                       options.view_size(), options.view_size()};
  float reach = 0.5f * diameter;
  for (const Body *other : other_bodies)
    reach = std::max(reach, 0.5f * other->maximum_body_diameter());
  camera.z_min = std::max(radius - reach, 0.05f * radius);
  camera.z_max = radius + reach;
  return camera;
}

ViewRenderer::ViewRenderer(const std::vector<LabeledBody> &bodies,
                           const ModelCamera &camera)
    : geometry_("model_view"), backend_(CreateCpuRasterBackend()) {
  for (const LabeledBody &labeled : bodies) {
    geometry_.AddBody(*labeled.body);
    slot_labels_.push_back(labeled.label);
  }
  for (size_t slot = 0; slot < bodies.size(); ++slot)
    mask_by_slot_[slot + 1] = slot_labels_[slot] == kLabelMain ? 255 : 0;
  identity_poses_.assign(bodies.size(), Transform3fA::Identity());
  view_.intrinsics = camera.intrinsics;
  view_.z_min = camera.z_min;
  view_.z_max = camera.z_max;
  view_.body2world_poses = &identity_poses_;
}

void ViewRenderer::Render(const Transform3fA &camera2body_pose) {
  view_.world2camera_pose = camera2body_pose.inverse();
  backend_->Render(geometry_, view_, &buffer_);
}

Eigen::Vector3f ViewRenderer::FaceNormal(int u, int v) const {
  const uint32_t primitive = buffer_.primitive[buffer_.Index(u, v)];
  const Body &body = *geometry_.bodies()[VisibilityBuffer::Slot(primitive)];
  const Eigen::Vector3f normal_in_geometry =
      body.mesh().face_normals[VisibilityBuffer::Triangle(primitive)];
  const Eigen::Matrix3f geometry2camera =
      view_.world2camera_pose.linear() *
      body.options().geometry2body_pose.linear();
  Eigen::Vector3f normal = geometry2camera * normal_in_geometry;
  const Eigen::Vector3f ray((u - view_.intrinsics.pp_x) / view_.intrinsics.f_u,
                            (v - view_.intrinsics.pp_y) / view_.intrinsics.f_v,
                            1.0f);
  if (normal.dot(ray) > 0.0f)
    normal = -normal;  // back face of an unculled mesh
  return normal;
}

namespace {
// The samples both forms of the depth offsets read: n_values rings of
// `stride` pixels around the point, sampled every `step` pixels out to
// `reach` along both axes.
struct OffsetGrid {
  int n_values;
  float stride, inverse_stride;
  int step, reach;
};

OffsetGrid MakeOffsetGrid(const ModelOptions &options, float pixel_to_meter) {
  OffsetGrid grid;
  grid.n_values = options.n_depth_offsets();
  grid.stride = options.stride_depth_offset / pixel_to_meter;
  grid.inverse_stride = 1.0f / grid.stride;
  grid.step = std::max(1, static_cast<int>(grid.stride + 1.0f));
  grid.reach = static_cast<int>(std::ceil(grid.n_values * grid.stride));
  return grid;
}
}  // namespace

void ComputeDepthOffsets(const ViewRenderer &renderer, int u, int v,
                         float pixel_to_meter, const ModelOptions &options,
                         float *offsets) {
  // Inverse depths instead of depths: the nearest surface of a ring is the
  // largest 1/z, background (0) never wins a maximum, and 1/max equals the
  // minimum of the 1/w the plain form takes (division rounds monotonically),
  // so there is neither a division nor a branch per sample.
  const OffsetGrid grid = MakeOffsetGrid(options, pixel_to_meter);
  const int n_values = grid.n_values, step = grid.step, reach = grid.reach;
  const float inverse_stride = grid.inverse_stride;
  const VisibilityBuffer &buffer = renderer.buffer();
  const float *inverse_depth = buffer.inverse_depth.data();
  const int size = renderer.size();
  const float center_depth = renderer.Depth(u, v);
  // Rings past n_values, which the clipped disc's margin reaches (clamped to
  // the last slot), are written and never read: no test per sample.
  // Four interleaved sets of maxima: consecutive samples of a row mostly
  // fall into one ring, and one set would chain their loads and stores.
  constexpr int kRingSlots = 96;
  float max_w[4][kRingSlots];
  for (auto &set : max_w) std::fill(set, set + kRingSlots, 0.0f);
  auto first_offset = [&](int low, int center) {
    const int needed = low - center + reach;
    return needed <= 0 ? -reach : -reach + (needed + step - 1) / step * step;
  };
  const ViewRenderer::DrawnRange drawn = renderer.drawn();
  const int du_first = first_offset(drawn.u_begin, u);
  const int du_last = std::min(reach, drawn.u_end - 1 - u);
  const int dv_first = first_offset(drawn.v_begin, v);
  const int dv_last = std::min(reach, drawn.v_end - 1 - v);
  const int max_ring = kRingSlots - 1;
  for (int dv = dv_first; dv <= dv_last; dv += step) {
    const float *row = inverse_depth + static_cast<size_t>(v + dv) * size + u;
    const int half_width = static_cast<int>(std::sqrt(
                               static_cast<float>(reach * reach - dv * dv))) +
                           step;
    const int du_begin = std::max(du_first, first_offset(u - half_width, u));
    const int du_end = std::min(du_last, half_width);
    const int dv2 = dv * dv;
    auto ring_of = [&](int du) {
      return std::min(
          max_ring,
          static_cast<int>(std::sqrt(static_cast<float>(du * du + dv2)) *
                           inverse_stride));
    };
    int du = du_begin;
#if defined(__SSE2__)
    // Four samples' rings at once (the same float operations, so the same
    // rings), then four independent maxima.
    const __m128 inverse_stride_vector = _mm_set1_ps(inverse_stride);
    const __m128i max_ring_vector = _mm_set1_epi32(max_ring);
    for (; du + 3 * step <= du_end; du += 4 * step) {
      const int du1 = du + step, du2 = du + 2 * step, du3 = du + 3 * step;
      const __m128 distance = _mm_sqrt_ps(_mm_cvtepi32_ps(_mm_setr_epi32(
          du * du + dv2, du1 * du1 + dv2, du2 * du2 + dv2, du3 * du3 + dv2)));
      __m128i rings =
          _mm_cvttps_epi32(_mm_mul_ps(distance, inverse_stride_vector));
      // min(rings, max_ring) without SSE4.1's _mm_min_epi32.
      const __m128i over = _mm_cmpgt_epi32(rings, max_ring_vector);
      rings = _mm_or_si128(_mm_and_si128(over, max_ring_vector),
                           _mm_andnot_si128(over, rings));
      alignas(16) int r[4];
      _mm_store_si128(reinterpret_cast<__m128i *>(r), rings);
      for (int lane = 0; lane < 4; ++lane) {
        float &slot = max_w[lane][r[lane]];
        slot = _mm_cvtss_f32(
            _mm_max_ss(_mm_set_ss(slot), _mm_set_ss(row[du + lane * step])));
      }
    }
#endif
    for (; du <= du_end; du += step) {
      const int r = ring_of(du);
      max_w[0][r] = std::max(max_w[0][r], row[du]);
    }
  }
  // The centre pixel is ring 0's sample at (0, 0) when the grid holds it;
  // the plain form starts ring 0 at the centre depth either way.
  float running = center_depth;
  for (int i = 0; i < n_values; ++i) {
    const float w = std::max(std::max(max_w[0][i], max_w[1][i]),
                             std::max(max_w[2][i], max_w[3][i]));
    if (w > 0.0f) running = std::min(running, 1.0f / w);
    offsets[i] = std::max(0.0f, center_depth - running);
  }
}

void ComputeDepthOffsetsPlain(const ViewRenderer &renderer, int u, int v,
                              float pixel_to_meter, const ModelOptions &options,
                              float *offsets) {
  const OffsetGrid grid = MakeOffsetGrid(options, pixel_to_meter);
  const int n_values = grid.n_values, step = grid.step, reach = grid.reach;
  const int size = renderer.size();
  const float center_depth = renderer.Depth(u, v);
  float min_depth[64];
  std::fill(min_depth, min_depth + n_values,
            std::numeric_limits<float>::infinity());
  min_depth[0] = center_depth;
  const float inverse_stride = grid.inverse_stride;
  for (int dv = -reach; dv <= reach; dv += step) {
    for (int du = -reach; du <= reach; du += step) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= size || y >= size) continue;
      const float depth = renderer.Depth(x, y);
      if (depth <= 0.0f) continue;  // background never occludes
      const int ring = static_cast<int>(
          std::sqrt(static_cast<float>(du * du + dv * dv)) * inverse_stride);
      if (ring < n_values) min_depth[ring] = std::min(min_depth[ring], depth);
    }
  }
  float running = min_depth[0];
  for (int i = 0; i < n_values; ++i) {
    running = std::min(running, min_depth[i]);
    offsets[i] = std::max(0.0f, center_depth - running);
  }
}

void ModelKey::Write(BinaryWriter *writer) const {
  writer->Write(type);
  writer->Write(options.sphere_radius);
  writer->Write(options.n_divides);
  writer->Write(options.n_points);
  writer->Write(options.max_radius_depth_offset);
  writer->Write(options.stride_depth_offset);
  writer->Write<uint8_t>(options.use_random_seed);
  writer->Write(options.view_size());
  writer->Write(options.contour_normal_radius);
  writer->Write<uint32_t>(static_cast<uint32_t>(bodies.size()));
  for (const auto &[role, name, hash] : bodies) {
    writer->Write(role);
    writer->Write(name);
    writer->Write(hash);
  }
}

std::string ModelKey::Compare(BinaryReader *reader) const {
  if (reader->Read<char>() != type) return "it holds a different kind of model";
  auto differs = [](const char *what) {
    return std::string("it was generated with another ") + what;
  };
  if (reader->Read<float>() != options.sphere_radius)
    return differs("sphere_radius");
  if (reader->Read<int>() != options.n_divides) return differs("n_divides");
  if (reader->Read<int>() != options.n_points) return differs("n_points");
  if (reader->Read<float>() != options.max_radius_depth_offset)
    return differs("max_radius_depth_offset");
  if (reader->Read<float>() != options.stride_depth_offset)
    return differs("stride_depth_offset");
  if (reader->Read<uint8_t>() != static_cast<uint8_t>(options.use_random_seed))
    return differs("use_random_seed");
  if (reader->Read<int>() != options.view_size()) return differs("image_size");
  if (reader->Read<int>() != options.contour_normal_radius)
    return differs("contour_normal_radius");
  const uint32_t n_bodies = reader->Read<uint32_t>();
  if (n_bodies != bodies.size())
    return "it was generated for another set of bodies";
  for (const auto &[role, name, hash] : bodies) {
    const char stored_role = reader->Read<char>();
    const std::string stored_name = reader->ReadString();
    const uint64_t stored_hash = reader->Read<uint64_t>();
    if (stored_role != role || stored_name != name)
      return "it was generated for another set of bodies";
    if (stored_hash != hash)
      return "the geometry of body '" + name +
             "' changed (mesh, unit, winding or geometry2body_pose)";
  }
  return {};
}

namespace {
bool HasModelMagic(const fs::path &file) {
  std::FILE *stream = std::fopen(file.c_str(), "rb");
  if (!stream) return false;
  char magic[8] = {0};
  const size_t n = std::fread(magic, 1, sizeof(magic), stream);
  std::fclose(stream);
  return n == sizeof(magic) &&
         std::memcmp(magic, kModelMagic, sizeof(magic)) == 0;
}
}  // namespace

fs::path CacheFileFor(const fs::path &model_path) {
  std::error_code error;
  if (model_path.empty() || !fs::exists(model_path, error)) return model_path;
  if (fs::is_directory(model_path, error))
    throw Error("model_path names a directory; give a file such as <name>.bin",
                model_path, "model_path");
  // Opening a FIFO or device to look for the magic would block.
  if (!fs::is_regular_file(model_path, error))
    throw Error("model_path names " + DescribeFileType(model_path) +
                    ", not a file; give a file such as <name>.bin",
                model_path, "model_path");
  if (HasModelMagic(model_path)) return model_path;
  fs::path sibling = model_path;
  sibling.replace_filename(model_path.stem().string() + ".kinetrack" +
                           model_path.extension().string());
  return sibling;
}

std::optional<std::string> ReadCache(const fs::path &file, const ModelKey &key,
                                     const std::string &model_name,
                                     bool log_reasons) {
  std::error_code error;
  if (file.empty() || !fs::exists(file, error)) return std::nullopt;
  // Not a cache to regenerate over: the key names something else.
  if (!fs::is_regular_file(file, error))
    throw Error("model_path names " + DescribeFileType(file) +
                    ", not a file; give a file such as <name>.bin",
                file, "model_path");
  try {
    std::string content = ReadFileToString(file);
    BinaryReader reader(content, file);
    char magic[8];
    for (char &c : magic) c = reader.Read<char>();
    if (std::memcmp(magic, kModelMagic, sizeof(magic)) != 0)
      throw Error("not a kinetrack model file", file);
    const uint32_t version = reader.Read<uint32_t>();
    if (version != kModelFormatVersion) {
      if (log_reasons)
        KINETRACK_LOG(kInfo)
            << "model '" << model_name << "': " << file.string()
            << " has format version " << version << ", this build writes "
            << kModelFormatVersion << "; regenerating";
      return std::nullopt;
    }
    const std::string mismatch = key.Compare(&reader);
    if (!mismatch.empty()) {
      if (log_reasons)
        KINETRACK_LOG(kInfo)
            << "model '" << model_name << "': cache " << file.string()
            << " is stale (" << mismatch << "); regenerating";
      return std::nullopt;
    }
    const uint64_t stored_checksum = reader.Read<uint64_t>();
    Hasher hasher;
    hasher.Add(content.data() + reader.offset(),
               content.size() - reader.offset());
    if (hasher.digest() != stored_checksum)
      throw Error("checksum mismatch (the file is truncated or corrupt)", file);
    content.erase(0, reader.offset());  // in place: no second buffer
    return content;
  } catch (const Error &error) {
    if (log_reasons)
      KINETRACK_LOG(kWarning)
          << "model '" << model_name << "': cache is unusable: " << error.what()
          << "; regenerating";
    return std::nullopt;
  }
}

void WriteCache(const fs::path &file, const ModelKey &key,
                const std::string &payload, const std::string &model_name) {
  if (file.empty()) return;
  BinaryWriter writer;
  for (char c : kModelMagic) writer.Write(c);
  writer.Write(kModelFormatVersion);
  key.Write(&writer);
  Hasher hasher;
  hasher.Add(payload.data(), payload.size());
  writer.Write(hasher.digest());
  try {
    WriteFileAtomically(file, writer.buffer() + payload);
  } catch (const Error &error) {
    KINETRACK_LOG(kWarning)
        << "model '" << model_name << "': could not save the cache ("
        << error.what() << "); it will be generated again next time";
  }
}

CacheLock::CacheLock(const fs::path &cache_file,
                     const std::string &model_name) {
  if (cache_file.empty()) return;  // no cache: nothing to share or wait for
  std::error_code error;
  if (!cache_file.parent_path().empty())
    fs::create_directories(cache_file.parent_path(), error);
  const std::string path = cache_file.string() + ".lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    KINETRACK_LOG(kInfo) << "model '" << model_name << "': no lock file "
                         << path << " (" << std::strerror(errno)
                         << "); generating without one";
    return;
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
  KINETRACK_LOG(kInfo) << "model '" << model_name
                       << "': another process is generating "
                       << cache_file.string() << "; waiting for it";
  while (::flock(fd_, LOCK_EX) != 0 && errno == EINTR) {
  }
}

CacheLock::~CacheLock() {
  if (fd_ >= 0) {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
}

}  // namespace kinetrack::internal
