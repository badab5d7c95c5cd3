// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/model/depth_model.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>

#include "m3t_model_file.h"
#include "model_codec.h"
#include "model_internal.h"
#include "model_views.h"

namespace kinetrack {
namespace {
using internal::kLabelMain;
using internal::kLabelOther;
using internal::ViewRenderer;

// Surfaces seen this obliquely give unreliable depth; skip them.
constexpr float kMinNormalCosine = 0.1f;
constexpr int kMaxSamplingTries = 200;

// The visible pixels are counted per row, not listed: the k-th one in raster
// order is found from the rows' running counts and a walk along its row (the
// pixel a list of all of them would give, without writing millions).
void GenerateView(const ViewRenderer &renderer,
                  const Transform3fA &camera2body_pose,
                  const DepthModel::Options &options, float offset_quantum,
                  uint32_t seed, std::vector<int> *row_scratch,
                  DepthModel::View *view) {
  const Intrinsics &k = renderer.intrinsics();
  // Named copies, not a structured binding: C++17 lambdas cannot capture one.
  const ViewRenderer::DrawnRange drawn = renderer.drawn();
  const int u_begin = drawn.u_begin, u_end = drawn.u_end;
  const int v_begin = drawn.v_begin, v_end = drawn.v_end;
  // rows_before[i]: visible pixels in rows v_begin .. v_begin + i - 1.
  std::vector<int> &rows_before = *row_scratch;
  rows_before.assign(1, 0);
  for (int v = v_begin; v < v_end; ++v)
    rows_before.push_back(rows_before.back() +
                          renderer.CountMainInRow(v, u_begin, u_end));
  const size_t n_visible = static_cast<size_t>(rows_before.back());
  auto visible_pixel = [&](size_t index, int *u_out, int *v_out) {
    const int row = static_cast<int>(std::upper_bound(rows_before.begin(),
                                                      rows_before.end(),
                                                      static_cast<int>(index)) -
                                     rows_before.begin() - 1);
    int remaining = static_cast<int>(index) - rows_before[row];
    const int v = v_begin + row;
    for (int u = u_begin; u < u_end; ++u) {
      if (renderer.Label(u, v) != kLabelMain) continue;
      if (remaining-- == 0) {
        *u_out = u;
        *v_out = v;
        return;
      }
    }
  };
  view->orientation = camera2body_pose.translation().normalized();
  const float pixel_to_meter = options.sphere_radius / k.f_u;
  view->surface_area = n_visible * pixel_to_meter * pixel_to_meter;
  view->data_points.clear();
  view->depth_offsets.clear();
  if (n_visible == 0) return;
  std::mt19937 generator(seed);
  std::uniform_int_distribution<size_t> pick(0, n_visible - 1);
  const int n_offsets = options.n_depth_offsets();
  const Eigen::Matrix3f rotation = camera2body_pose.linear();
  int n_failures = 0;
  while (static_cast<int>(view->data_points.size()) < options.n_points) {
    if (n_failures++ > kMaxSamplingTries) break;  // keep what was found
    int u = 0, v = 0;
    visible_pixel(pick(generator), &u, &v);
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

}  // namespace

internal::ModelKey internal::DepthModelKey(
    const Body &body, const ModelOptions &options,
    const std::vector<const Body *> &occlusion_bodies) {
  internal::ModelKey key{'D', options, {}};
  key.bodies.emplace_back('M', body.name(), body.geometry_hash());
  for (const Body *other : occlusion_bodies)
    key.bodies.emplace_back('O', other->name(), other->geometry_hash());
  return key;
}

DepthModel::DepthModel(std::string name, const Body &body,
                       const Options &options,
                       const std::vector<const Body *> &occlusion_bodies,
                       const ModelProgress &progress)
    : DepthModel(std::move(name), body, options, occlusion_bodies, progress,
                 nullptr) {}

DepthModel::DepthModel(std::string name, const Body &body,
                       const Options &options,
                       const std::vector<const Body *> &occlusion_bodies,
                       const ModelProgress &progress,
                       const std::vector<View> *pregenerated)
    : SparseViewModel("depth", 5, std::move(name), body, options,
                      occlusion_bodies) {
  std::vector<View> views;
  LoadImportOrGenerate(
      'd', internal::DepthModelKey(body, this->options(), occlusion_bodies),
      [&](std::string *reason) {
        if (!internal::ImportM3TDepthModel(
                this->options().model_path, body, occlusion_bodies,
                this->options(), depth_offset_quantum(), &views, reason))
          return false;
        Encode(views);
        return true;
      },
      [&] {
        if (pregenerated)
          Encode(*pregenerated);
        else
          Encode(Generate(occlusion_bodies, progress));
      },
      pregenerated != nullptr);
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

std::vector<DepthModel::View> DepthModel::Generate(
    const std::vector<const Body *> &occlusion_bodies,
    const ModelProgress &progress) const {
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options(), body(), occlusion_bodies);
  return internal::GenerateViews<View>(
      kind(), name(), body(), options(), "shows any surface",
      [&] {
        return internal::DepthViewWorker(body(), occlusion_bodies, camera);
      },
      [&](internal::DepthViewWorker &worker,
          const Transform3fA &camera2body_pose, uint32_t seed, View *view) {
        worker.Generate(camera2body_pose, options(), depth_offset_quantum(),
                        seed, view);
      },
      progress);
}

internal::DepthViewWorker::DepthViewWorker(
    const Body &body, const std::vector<const Body *> &occlusion_bodies,
    const ModelCamera &camera) {
  std::vector<LabeledBody> labeled = {{&body, kLabelMain}};
  for (const Body *other : occlusion_bodies)
    labeled.push_back({other, kLabelOther});
  renderer_ = std::make_unique<ViewRenderer>(labeled, camera);
}

void internal::DepthViewWorker::Generate(const Transform3fA &camera2body_pose,
                                         const ModelOptions &options,
                                         float offset_quantum, uint32_t seed,
                                         DepthModel::View *view) {
  renderer_->Render(camera2body_pose);
  Fill(*renderer_, camera2body_pose, options, offset_quantum, seed, view);
}

void internal::DepthViewWorker::Fill(const ViewRenderer &rendered,
                                     const Transform3fA &camera2body_pose,
                                     const ModelOptions &options,
                                     float offset_quantum, uint32_t seed,
                                     DepthModel::View *view) {
  GenerateView(rendered, camera2body_pose, options, offset_quantum, seed,
               &rows_before_, view);
}

// The compact form (internal::CompactViews) with two planes of its own:
// the surface normal in octahedral coordinates.
void DepthModel::Encode(const std::vector<View> &views) {
  SetCompact(internal::CompactViews::Encode(
      views, 5, n_depth_offsets(), depth_offset_quantum(), &View::surface_area,
      [](const View &, const DataPoint &p, uint16_t *codes) {
        const std::array<uint16_t, 2> normal =
            internal::EncodeOctahedralNormal(p.normal_f_body);
        codes[0] = normal[0];
        codes[1] = normal[1];
      }));
}

DepthModel::~DepthModel() = default;

float DepthModel::surface_area(int index) const {
  return compact().measure(index);
}

void DepthModel::DecodeView(int index, View *view) const {
  compact().DecodeView(index, &View::surface_area, view,
                       [&](size_t k, DataPoint &p) {
                         p.normal_f_body = internal::DecodeOctahedralNormal(
                             {compact().Code(3, k), compact().Code(4, k)});
                       });
}

DepthModel::View DepthModel::view(int index) const {
  View view;
  DecodeView(index, &view);
  return view;
}

std::vector<DepthModel::View> DepthModel::views() const {
  return internal::DecodeAllViews(*this);
}

}  // namespace kinetrack
