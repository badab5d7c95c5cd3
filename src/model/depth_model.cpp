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

// The compact form (internal::CompactViews) with two planes of its own:
// the surface normal in octahedral coordinates.
void DepthModel::Encode(const std::vector<View> &views) {
  compact_ =
      std::make_unique<internal::CompactViews>(internal::CompactViews::Encode(
          views, 5, n_depth_offsets(), depth_offset_quantum_,
          &View::surface_area,
          [](const View &, const DataPoint &p, uint16_t *codes) {
            const std::array<uint16_t, 2> normal =
                internal::EncodeOctahedralNormal(p.normal_f_body);
            codes[0] = normal[0];
            codes[1] = normal[1];
          }));
}

std::string DepthModel::Serialize() const {
  return internal::CompressPayload(compact_->payload());
}

void DepthModel::Deserialize(const std::string &payload) {
  compact_ = std::make_unique<internal::CompactViews>(
      internal::DecompressPayload(payload, cache_file_), 5,
      10 * (1 << (2 * options_.n_divides)) + 2, options_.n_points,
      n_depth_offsets(), depth_offset_quantum_, cache_file_);
}

DepthModel::~DepthModel() = default;

int DepthModel::n_views() const { return compact_->n_views(); }

float DepthModel::surface_area(int index) const {
  return compact_->measure(index);
}

size_t DepthModel::memory_bytes() const {
  return compact_->payload().capacity();
}

void DepthModel::DecodeView(int index, View *view) const {
  compact_->DecodeView(index, &View::surface_area, view,
                       [&](size_t k, DataPoint &p) {
                         p.normal_f_body = internal::DecodeOctahedralNormal(
                             {compact_->Code(3, k), compact_->Code(4, k)});
                       });
}

DepthModel::View DepthModel::view(int index) const {
  View view;
  DecodeView(index, &view);
  return view;
}

std::vector<DepthModel::View> DepthModel::views() const {
  std::vector<View> all(n_views());
  for (size_t i = 0; i < all.size(); ++i)
    DecodeView(static_cast<int>(i), &all[i]);
  return all;
}

int DepthModel::ClosestViewIndex(const Transform3fA &body2camera_pose,
                                 int previous_index) const {
  return ClosestView(compact_->directions(), ViewDirection(body2camera_pose),
                     previous_index,
                     ViewHysteresisMargin(compact_->directions().size()));
}

int DepthModel::ClosestViewIndex(const Transform3fA &body2camera_pose) const {
  return ClosestView(compact_->directions(), ViewDirection(body2camera_pose));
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
