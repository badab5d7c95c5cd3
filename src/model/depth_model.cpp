// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/model/depth_model.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>

#include "m3t_model_file.h"
#include "model_codec.h"
#include "model_internal.h"

namespace kinetrack {
namespace {
using internal::kLabelMain;
using internal::kLabelOther;
using internal::ViewRenderer;

// Surfaces seen this obliquely give unreliable depth; skip them.
constexpr float kMinNormalCosine = 0.1f;
constexpr int kMaxSamplingTries = 200;

void GenerateView(const ViewRenderer &renderer,
                  const Transform3fA &camera2body_pose,
                  const DepthModel::Options &options, float offset_quantum,
                  uint32_t seed, std::vector<int> *visible_scratch,
                  DepthModel::View *view) {
  const int size = renderer.size();
  const Intrinsics &k = renderer.intrinsics();
  std::vector<int> &visible = *visible_scratch;
  visible.clear();
  const VisibilityBuffer &buffer = renderer.buffer();
  for (int v = std::max(buffer.dirty_v_min, 0);
       v <= std::min(buffer.dirty_v_max, size - 1); ++v)
    for (int u = std::max(buffer.dirty_u_min, 0);
         u <= std::min(buffer.dirty_u_max, size - 1); ++u)
      if (renderer.Label(u, v) == kLabelMain) visible.push_back(v * size + u);
  view->orientation = camera2body_pose.translation().normalized();
  const float pixel_to_meter = options.sphere_radius / k.f_u;
  view->surface_area = visible.size() * pixel_to_meter * pixel_to_meter;
  view->data_points.clear();
  view->depth_offsets.clear();
  if (visible.empty()) return;
  std::mt19937 generator(seed);
  std::uniform_int_distribution<size_t> pick(0, visible.size() - 1);
  const int n_offsets = options.n_depth_offsets();
  const Eigen::Matrix3f rotation = camera2body_pose.linear();
  int n_failures = 0;
  while (static_cast<int>(view->data_points.size()) < options.n_points) {
    if (n_failures++ > kMaxSamplingTries) break;  // keep what was found
    const int index = visible[pick(generator)];
    const int u = index % size, v = index / size;
    const float depth = renderer.Depth(u, v);
    const Eigen::Vector3f center_f_camera = k.Unproject(u, v, depth);
    const Eigen::Vector3f normal_f_camera = renderer.FaceNormal(u, v);
    if (-normal_f_camera.dot(center_f_camera.normalized()) < kMinNormalCosine)
      continue;
    DepthModel::DataPoint point;
    point.center_f_body = camera2body_pose * center_f_camera;
    point.normal_f_body = rotation * normal_f_camera;
    float offsets[64];
    internal::ComputeDepthOffsets(renderer, u, v, depth / k.f_u, options,
                                  offsets);
    const size_t offset_start = view->depth_offsets.size();
    view->depth_offsets.resize(offset_start + n_offsets);
    internal::QuantizeDepthOffsets(offsets, n_offsets, offset_quantum,
                                   view->depth_offsets.data() + offset_start);
    view->data_points.push_back(point);
    n_failures = 0;
  }
}

internal::ModelKey MakeKey(const Body &body, const DepthModel::Options &options,
                           const std::vector<const Body *> &occlusion_bodies) {
  internal::ModelKey key{'D', options, {}};
  key.bodies.emplace_back('M', body.name(), body.geometry_hash());
  for (const Body *other : occlusion_bodies)
    key.bodies.emplace_back('O', other->name(), other->geometry_hash());
  return key;
}

}  // namespace

DepthModel::DepthModel(std::string name, const Body &body,
                       const Options &options,
                       const std::vector<const Body *> &occlusion_bodies,
                       const ModelProgress &progress)
    : name_(std::move(name)), body_(&body), options_(options) {
  options_.Validate();
  for (const Body *other : occlusion_bodies)
    if (other == &body)
      throw Error("depth model '" + name_ + "' lists its own body '" +
                  body.name() + "' among its occlusion bodies");
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options_, body, occlusion_bodies);
  view_intrinsics_ = camera.intrinsics;
  depth_offset_quantum_ =
      internal::DepthOffsetQuantum(camera.z_max - camera.z_min);
  cache_file_ = internal::CacheFileFor(options_.model_path);
  if (cache_file_ != options_.model_path)
    KINETRACK_LOG(kInfo)
        << "depth model '" << name_ << "': " << options_.model_path.string()
        << " is not a kinetrack model; keeping it and caching in "
        << cache_file_.string();
  const internal::ModelKey key = MakeKey(body, options_, occlusion_bodies);
  source_ = internal::LoadImportOrGenerate(
      "depth", name_, options_.model_path, cache_file_, 'd', key, &staging_,
      [&](const std::string &payload) { Deserialize(payload); },
      [&] { return Serialize(); },
      [&](std::string *reason) {
        if (!internal::ImportM3TDepthModel(
                options_.model_path, body, occlusion_bodies, options_,
                depth_offset_quantum_, &staging_, reason))
          return false;
        Encode(staging_);
        return true;
      },
      [&] {
        Generate(occlusion_bodies, progress);
        Encode(staging_);
      });
  staging_.clear();
  staging_.shrink_to_fit();
}

std::unique_ptr<DepthModel> DepthModel::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const Body &body, const std::vector<const Body *> &occlusion_bodies,
    const ModelProgress &progress) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  try {
    return std::make_unique<DepthModel>(name, body, options, occlusion_bodies,
                                        progress);
  } catch (const Error &error) {
    throw error.WithFile(path);
  }
}

void DepthModel::Generate(const std::vector<const Body *> &occlusion_bodies,
                          const ModelProgress &progress) {
  const auto start = std::chrono::steady_clock::now();
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options_, *body_, occlusion_bodies);
  std::vector<internal::LabeledBody> labeled = {{body_, kLabelMain}};
  for (const Body *other : occlusion_bodies)
    labeled.push_back({other, kLabelOther});
  ViewRenderer check(labeled,
                     camera);  // fails here, not in a worker, on bad input
  const std::vector<Transform3fA> poses =
      GeodesicCamera2BodyPoses(options_.n_divides, options_.sphere_radius);
  const int n_views = static_cast<int>(poses.size());
  staging_.assign(n_views, View{});
  const uint32_t base_seed =
      options_.use_random_seed ? std::random_device{}() : 7u;
  std::atomic<int> n_done{0};
  std::mutex progress_mutex;
#pragma omp parallel
  {
    ViewRenderer renderer(labeled, camera);
    std::vector<int> visible;
#pragma omp for schedule(dynamic, 4)
    for (int i = 0; i < n_views; ++i) {
      renderer.Render(poses[i]);
      GenerateView(renderer, poses[i], options_, depth_offset_quantum_,
                   base_seed + 7919u * static_cast<uint32_t>(i), &visible,
                   &staging_[i]);
      const int done = ++n_done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(done, n_views);
      }
    }
  }
  // The exact geodesic directions, as an imported M3T model has them (the
  // normalised camera positions differ in the last bit).
  const std::vector<Eigen::Vector3f> directions =
      GeodesicPoints(options_.n_divides);
  for (int i = 0; i < n_views; ++i) staging_[i].orientation = directions[i];
  int n_empty = 0;
  for (const View &view : staging_) n_empty += view.data_points.empty();
  if (n_empty == n_views)
    throw Error("depth model '" + name_ + "': no view of body '" +
                body_->name() + "' shows any surface");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  KINETRACK_LOG(kInfo) << "depth model '" << name_ << "': generated " << n_views
                       << " views in " << seconds << " s";
}

// Format 3 (before compression; also the form kept in memory), as
// RegionModel's: view count, offset quantum, the points' grid; per view its
// orientation, surface area and point count; then planes over all points:
// grid codes x, y, z, octahedral normal u and v, and the depth offsets as
// byte differences.
void DepthModel::Encode(const std::vector<View> &views) {
  std::vector<Eigen::Vector3f> centers;
  for (const View &view : views)
    for (const DataPoint &p : view.data_points)
      centers.push_back(p.center_f_body);
  const internal::PointGrid grid = internal::PointGrid::Fit(centers);
  BinaryWriter writer;
  writer.Write<uint32_t>(static_cast<uint32_t>(views.size()));
  writer.Write(depth_offset_quantum_);
  for (int axis = 0; axis < 3; ++axis) {
    writer.Write(grid.origin[axis]);
    writer.Write(grid.step[axis]);
  }
  for (const View &view : views) {
    for (int c = 0; c < 3; ++c) writer.Write(view.orientation[c]);
    writer.Write(view.surface_area);
    writer.Write<uint32_t>(static_cast<uint32_t>(view.data_points.size()));
  }
  std::vector<uint16_t> planes[5];
  for (auto &plane : planes) plane.reserve(centers.size());
  std::vector<uint8_t> offset_deltas;
  const size_t n_offsets = static_cast<size_t>(n_depth_offsets());
  offset_deltas.reserve(centers.size() * n_offsets);
  for (const View &view : views) {
    for (size_t i = 0; i < view.data_points.size(); ++i) {
      const DataPoint &p = view.data_points[i];
      const std::array<uint16_t, 3> code = grid.Encode(p.center_f_body);
      for (int axis = 0; axis < 3; ++axis) planes[axis].push_back(code[axis]);
      const std::array<uint16_t, 2> normal =
          internal::EncodeOctahedralNormal(p.normal_f_body);
      planes[3].push_back(normal[0]);
      planes[4].push_back(normal[1]);
      uint8_t previous = 0;
      for (size_t j = 0; j < n_offsets; ++j) {
        const uint8_t value = view.depth_offsets[i * n_offsets + j];
        offset_deltas.push_back(static_cast<uint8_t>(value - previous));
        previous = value;
      }
    }
  }
  for (const auto &plane : planes) writer.WriteVector(plane);
  writer.WriteVector(offset_deltas);
  compact_ = writer.buffer();
  Index();
}

void DepthModel::Index() {
  BinaryReader reader(compact_, cache_file_);
  const uint32_t n_views = reader.Read<uint32_t>();
  if (n_views != 10u * (1u << (2 * options_.n_divides)) + 2u)
    throw Error("corrupt model: wrong number of views", cache_file_);
  if (reader.Read<float>() != depth_offset_quantum_)
    throw Error("corrupt model: unexpected depth offset step", cache_file_);
  for (int axis = 0; axis < 3; ++axis) {
    grid_origin_[axis] = reader.Read<float>();
    grid_step_[axis] = reader.Read<float>();
    if (!std::isfinite(grid_origin_[axis]) || !(grid_step_[axis] > 0.0f))
      throw Error("corrupt model: bad point grid", cache_file_);
  }
  headers_.assign(n_views, ViewHeader{});
  view_directions_.assign(n_views, Eigen::Vector3f::Zero());
  uint32_t n_points = 0;
  for (uint32_t i = 0; i < n_views; ++i) {
    for (int c = 0; c < 3; ++c) view_directions_[i][c] = reader.Read<float>();
    headers_[i].surface_area = reader.Read<float>();
    headers_[i].first_point = n_points;
    headers_[i].n_points = reader.Read<uint32_t>();
    if (headers_[i].n_points > static_cast<uint32_t>(options_.n_points) ||
        !(std::abs(view_directions_[i].norm() - 1.0f) <= 1e-3f))
      throw Error("corrupt model: inconsistent view data", cache_file_);
    n_points += headers_[i].n_points;
  }
  for (size_t &plane_offset : plane_offsets_) {
    const PlainArray<uint16_t> plane = reader.ReadArray<uint16_t>();
    if (plane.size() != n_points)
      throw Error("corrupt model: inconsistent point data", cache_file_);
    plane_offset = static_cast<size_t>(plane.data - compact_.data());
  }
  const PlainArray<uint8_t> offset_deltas = reader.ReadArray<uint8_t>();
  if (offset_deltas.size() != size_t{n_points} * n_depth_offsets())
    throw Error("corrupt model: inconsistent depth offsets", cache_file_);
  offset_deltas_offset_ =
      static_cast<size_t>(offset_deltas.data - compact_.data());
  if (!reader.AtEnd()) throw Error("corrupt model: trailing data", cache_file_);
}

std::string DepthModel::Serialize() const {
  return internal::CompressPayload(compact_);
}

void DepthModel::Deserialize(const std::string &payload) {
  compact_ = internal::DecompressPayload(payload, cache_file_);
  Index();
}

void DepthModel::DecodeView(int index, View *view) const {
  const ViewHeader &header = headers_[index];
  const size_t n_offsets = static_cast<size_t>(n_depth_offsets());
  internal::PointGrid grid;
  grid.origin = grid_origin_;
  grid.step = grid_step_;
  auto plane = [&](int k) {  // element access only: sizes were checked
    return PlainArray<uint16_t>{compact_.data() + plane_offsets_[k], 0};
  };
  const PlainArray<uint16_t> x = plane(0), y = plane(1), z = plane(2),
                             normal_u = plane(3), normal_v = plane(4);
  const auto *deltas = reinterpret_cast<const uint8_t *>(compact_.data() +
                                                         offset_deltas_offset_);
  view->orientation = view_directions_[index];
  view->surface_area = header.surface_area;
  view->data_points.resize(header.n_points);
  view->depth_offsets.resize(header.n_points * n_offsets);
  for (uint32_t i = 0; i < header.n_points; ++i) {
    const size_t k = header.first_point + i;
    DataPoint &p = view->data_points[i];
    p.center_f_body = grid.Decode({x[k], y[k], z[k]});
    p.normal_f_body =
        internal::DecodeOctahedralNormal({normal_u[k], normal_v[k]});
    uint8_t value = 0;
    for (size_t j = 0; j < n_offsets; ++j) {
      value = static_cast<uint8_t>(value + deltas[k * n_offsets + j]);
      view->depth_offsets[i * n_offsets + j] = value;
    }
  }
}

DepthModel::View DepthModel::view(int index) const {
  View view;
  DecodeView(index, &view);
  return view;
}

std::vector<DepthModel::View> DepthModel::views() const {
  std::vector<View> all(headers_.size());
  for (size_t i = 0; i < all.size(); ++i)
    DecodeView(static_cast<int>(i), &all[i]);
  return all;
}

int DepthModel::ClosestViewIndex(const Transform3fA &body2camera_pose,
                                 int previous_index) const {
  return ClosestView(view_directions_, ViewDirection(body2camera_pose),
                     previous_index, ViewHysteresisMargin(headers_.size()));
}

int DepthModel::ClosestViewIndex(const Transform3fA &body2camera_pose) const {
  return ClosestView(view_directions_, ViewDirection(body2camera_pose));
}

float DepthModel::DepthOffset(const View &view, int point_index,
                              float radius) const {
  const int n = n_depth_offsets();
  // Rounded, as M3T does: offset i holds the surface within (i + 1) strides,
  // and truncating made 0.01 / 0.002 (4.9999995 in float) read the offset
  // of 8 mm instead of 10-12 mm, so measured and modeled occlusion handling
  // took the body's own surface for occluders near depth edges.
  const int index = std::clamp(
      static_cast<int>(radius / options_.stride_depth_offset + 0.5f), 0, n - 1);
  return depth_offset_quantum_ *
         view.depth_offsets[static_cast<size_t>(point_index) * n + index];
}

}  // namespace kinetrack
