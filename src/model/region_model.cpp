// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/model/region_model.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <random>

#include "m3t_model_file.h"
#include "model_codec.h"
#include "model_internal.h"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace kinetrack {
namespace {
using internal::kLabelMain;
using internal::kLabelNone;
using internal::kLabelOther;
using internal::LabeledBody;
using internal::ViewRenderer;

constexpr int kNormalApproximationRadius = 3;  // contour pixels on each side
constexpr int kMinContourLength = 15;          // pixels
constexpr float kMaxSurfaceGradient =
    5.0f;  // depth step (pixels) seen as a real edge
constexpr int kMaxSamplingTries = 100;

// The renders one view needs; the optional ones exist only for
// multi-region models.
struct ViewPasses {
  std::unique_ptr<ViewRenderer> main;  // body + fixed bodies (occluders)
  std::unique_ptr<ViewRenderer>
      occlusion;  // movable bodies in front of the body
  std::unique_ptr<ViewRenderer>
      same_region;  // same-region bodies next to the body
  std::unique_ptr<ViewRenderer>
      foreground;  // what counts as foreground along lines
  std::unique_ptr<ViewRenderer>
      background;  // what counts as foreground beyond the contour
};

std::vector<LabeledBody> Label(const std::vector<const Body *> &bodies,
                               uint8_t label) {
  std::vector<LabeledBody> labeled;
  for (const Body *body : bodies) labeled.push_back({body, label});
  return labeled;
}

std::vector<LabeledBody> Concat(
    std::initializer_list<std::vector<LabeledBody>> parts) {
  std::vector<LabeledBody> all;
  for (const auto &part : parts)
    all.insert(all.end(), part.begin(), part.end());
  return all;
}

ViewPasses MakePasses(const Body &body,
                      const RegionModel::RelatedBodies &related,
                      const internal::ModelCamera &camera) {
  const auto main = Label({&body}, kLabelMain);
  const auto main_as_other = Label({&body}, kLabelOther);
  const auto fixed = Label(related.fixed_bodies, kLabelOther);
  ViewPasses passes;
  passes.main = std::make_unique<ViewRenderer>(Concat({main, fixed}), camera);
  if (!related.movable_bodies.empty())
    passes.occlusion = std::make_unique<ViewRenderer>(
        Concat(
            {main_as_other, fixed, Label(related.movable_bodies, kLabelMain)}),
        camera);
  if (!related.fixed_same_region_bodies.empty() ||
      !related.movable_same_region_bodies.empty())
    passes.same_region = std::make_unique<ViewRenderer>(
        Concat({main_as_other, fixed,
                Label(related.fixed_same_region_bodies, kLabelMain),
                Label(related.movable_same_region_bodies, kLabelMain)}),
        camera);
  if (!related.movable_bodies.empty() ||
      !related.fixed_same_region_bodies.empty() ||
      !related.movable_same_region_bodies.empty()) {
    passes.foreground = std::make_unique<ViewRenderer>(
        Concat({main, fixed, Label(related.movable_bodies, kLabelOther),
                Label(related.fixed_same_region_bodies, kLabelMain)}),
        camera);
    passes.background = std::make_unique<ViewRenderer>(
        Concat({main, fixed,
                Label(related.fixed_same_region_bodies, kLabelMain),
                Label(related.movable_same_region_bodies, kLabelMain)}),
        camera);
  }
  return passes;
}

bool IsContourPointValid(const ViewPasses &passes, int u, int v,
                         float max_depth_difference) {
  const ViewRenderer &main = *passes.main;
  const int size = main.size();
  const int neighbours[4][2] = {{u, v + 1}, {u, v - 1}, {u + 1, v}, {u - 1, v}};
  auto inside = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < size && y < size;
  };
  if (passes.same_region) {
    for (const auto &n : neighbours)
      if (inside(n[0], n[1]) &&
          passes.same_region->Label(n[0], n[1]) == kLabelMain)
        return false;
  }
  if (passes.occlusion && passes.occlusion->Label(u, v) == kLabelMain)
    return false;
  // A fixed body in front of the contour hides the true edge.
  float depth_sum = 0.0f;
  int n_fixed = 0;
  for (const auto &n : neighbours) {
    if (inside(n[0], n[1]) && main.Label(n[0], n[1]) == kLabelOther) {
      depth_sum += main.Depth(n[0], n[1]);
      ++n_fixed;
    }
  }
  return !(n_fixed > 0 &&
           depth_sum / n_fixed < main.Depth(u, v) - max_depth_difference);
}

// Walks from (u, v) along `direction` until `stop(label)` holds; returns the
// distance in pixels to the crossing, or infinity if the image border comes
// first.
template <typename Stop>
float MarchToCrossing(const ViewRenderer &renderer, int u, int v,
                      const Eigen::Vector2f &direction, Stop stop) {
  const float scale =
      1.0f / std::max(std::abs(direction.x()), std::abs(direction.y()));
  const Eigen::Vector2f step =
      direction * scale;  // one pixel along the major axis
  const float step_length = step.norm();
  const int size = renderer.size();
  for (int k = 1;; ++k) {
    const int x = static_cast<int>(std::lround(u + k * step.x()));
    const int y = static_cast<int>(std::lround(v + k * step.y()));
    if (x < 0 || y < 0 || x >= size || y >= size)
      return std::numeric_limits<float>::infinity();
    if (stop(renderer.Label(x, y))) return (k - 0.5f) * step_length;
  }
}

void GenerateView(const ViewPasses &passes,
                  const Transform3fA &camera2body_pose,
                  const RegionModel::Options &options, float offset_quantum,
                  uint32_t seed, RegionModel::View *view) {
  const ViewRenderer &main = *passes.main;
  const int size = main.size();
  const Intrinsics &k = main.intrinsics();
  cv::Mat mask(size, size, CV_8UC1, cv::Scalar(0));
  const VisibilityBuffer &buffer = main.buffer();
  for (int v = std::max(buffer.dirty_v_min, 0);
       v <= std::min(buffer.dirty_v_max, size - 1); ++v) {
    uint8_t *row = mask.ptr<uint8_t>(v);
    for (int u = std::max(buffer.dirty_u_min, 0);
         u <= std::min(buffer.dirty_u_max, size - 1); ++u)
      row[u] = main.Label(u, v) == kLabelMain ? 255 : 0;
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  contours.erase(std::remove_if(contours.begin(), contours.end(),
                                [](const auto &c) {
                                  return c.size() < kMinContourLength;
                                }),
                 contours.end());

  const float pixel_to_meter = options.sphere_radius / k.f_u;
  const float max_depth_difference = pixel_to_meter * kMaxSurfaceGradient;
  std::vector<std::pair<int, int>> valid;  // (contour, index)
  for (size_t c = 0; c < contours.size(); ++c)
    for (size_t i = 0; i < contours[c].size(); ++i)
      if (IsContourPointValid(passes, contours[c][i].x, contours[c][i].y,
                              max_depth_difference))
        valid.emplace_back(static_cast<int>(c), static_cast<int>(i));
  view->orientation =
      camera2body_pose.translation().normalized();  // origin -> camera
  view->contour_length = valid.size() * pixel_to_meter;
  view->data_points.clear();
  view->depth_offsets.clear();
  if (valid.empty()) return;

  const ViewRenderer &foreground =
      passes.foreground ? *passes.foreground : main;
  const ViewRenderer &background =
      passes.background ? *passes.background : main;
  const int n_offsets = options.n_depth_offsets();
  std::mt19937 generator(seed);
  std::uniform_int_distribution<size_t> pick(0, valid.size() - 1);
  const Eigen::Matrix3f rotation = camera2body_pose.linear();
  int n_failures = 0;
  while (static_cast<int>(view->data_points.size()) < options.n_points) {
    if (n_failures++ > kMaxSamplingTries) {
      // The contour is too fragmented to sample: no usable view.
      view->data_points.clear();
      view->depth_offsets.clear();
      view->contour_length = 0.0f;
      return;
    }
    const auto [c, i] = valid[pick(generator)];
    const std::vector<cv::Point> &contour = contours[c];
    const int n = static_cast<int>(contour.size());
    const cv::Point &center = contour[i];
    const cv::Point &before = contour[(i - kNormalApproximationRadius + n) % n];
    const cv::Point &after = contour[(i + kNormalApproximationRadius) % n];
    const Eigen::Vector2f tangent(static_cast<float>(after.x - before.x),
                                  static_cast<float>(after.y - before.y));
    if (tangent.norm() <= static_cast<float>(kNormalApproximationRadius))
      continue;  // a corner
    Eigen::Vector2f normal =
        Eigen::Vector2f(-tangent.y(), tangent.x()).normalized();
    // Outwards is where the silhouette ends.
    auto label_at = [&](float du, float dv) {
      const int x = static_cast<int>(std::lround(center.x + du));
      const int y = static_cast<int>(std::lround(center.y + dv));
      if (x < 0 || y < 0 || x >= size || y >= size) return kLabelNone;
      return main.Label(x, y) == kLabelMain ? kLabelMain : kLabelNone;
    };
    const bool ahead_inside =
        label_at(2.0f * normal.x(), 2.0f * normal.y()) == kLabelMain;
    const bool behind_inside =
        label_at(-2.0f * normal.x(), -2.0f * normal.y()) == kLabelMain;
    if (ahead_inside && !behind_inside)
      normal = -normal;
    else if (ahead_inside == behind_inside)
      continue;  // a thin part: no clear side

    const float depth = main.Depth(center.x, center.y);
    // The contour pixel lies inside the silhouette; its boundary is half a
    // pixel further out. Without this shift the model is half a model pixel
    // too small on every side, which biases the estimated distance.
    const Eigen::Vector3f center_f_camera = k.Unproject(
        center.x + 0.5f * normal.x(), center.y + 0.5f * normal.y(), depth);
    RegionModel::DataPoint point;
    point.center_f_body = camera2body_pose * center_f_camera;
    point.normal_f_body =
        rotation * Eigen::Vector3f(normal.x(), normal.y(), 0.0f);
    const float point_pixel_to_meter = depth / k.f_u;
    point.foreground_distance =
        point_pixel_to_meter *
        MarchToCrossing(foreground, center.x, center.y, -normal,
                        [](uint8_t label) { return label != kLabelMain; });
    const float background_pixels =
        MarchToCrossing(background, center.x, center.y, normal,
                        [](uint8_t label) { return label == kLabelMain; });
    point.background_distance = std::isinf(background_pixels)
                                    ? std::numeric_limits<float>::max()
                                    : point_pixel_to_meter * background_pixels;
    if (!std::isfinite(point.foreground_distance)) continue;
    float offsets[64];
    internal::ComputeDepthOffsets(main, center.x, center.y,
                                  point_pixel_to_meter, options, offsets);
    const size_t offset_start = view->depth_offsets.size();
    view->depth_offsets.resize(offset_start + n_offsets);
    internal::QuantizeDepthOffsets(offsets, n_offsets, offset_quantum,
                                   view->depth_offsets.data() + offset_start);
    view->data_points.push_back(point);
    n_failures = 0;
  }
}

std::vector<const Body *> AllRelated(
    const RegionModel::RelatedBodies &related) {
  std::vector<const Body *> all;
  for (const auto *list :
       {&related.fixed_bodies, &related.movable_bodies,
        &related.fixed_same_region_bodies, &related.movable_same_region_bodies})
    all.insert(all.end(), list->begin(), list->end());
  return all;
}

internal::ModelKey MakeKey(const Body &body,
                           const RegionModel::Options &options,
                           const RegionModel::RelatedBodies &related) {
  internal::ModelKey key{'R', options, {}};
  key.bodies.emplace_back('M', body.name(), body.geometry_hash());
  const std::pair<char, const std::vector<const Body *> *> roles[] = {
      {'F', &related.fixed_bodies},
      {'V', &related.movable_bodies},
      {'S', &related.fixed_same_region_bodies},
      {'T', &related.movable_same_region_bodies}};
  for (const auto &[role, list] : roles)
    for (const Body *other : *list)
      key.bodies.emplace_back(role, other->name(), other->geometry_hash());
  return key;
}

}  // namespace

RegionModel::RegionModel(std::string name, const Body &body,
                         const Options &options, const RelatedBodies &related,
                         const ModelProgress &progress)
    : name_(std::move(name)), body_(&body), options_(options) {
  options_.Validate();
  for (const Body *other : AllRelated(related)) {
    if (other == &body)
      throw Error("region model '" + name_ + "' lists its own body '" +
                  body.name() + "' among its related bodies");
  }
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options_, body, AllRelated(related));
  view_intrinsics_ = camera.intrinsics;
  depth_offset_quantum_ =
      internal::DepthOffsetQuantum(camera.z_max - camera.z_min);
  cache_file_ = internal::CacheFileFor(options_.model_path);
  if (cache_file_ != options_.model_path)
    KINETRACK_LOG(kInfo)
        << "region model '" << name_ << "': " << options_.model_path.string()
        << " is not a kinetrack model; keeping it and caching in "
        << cache_file_.string();
  const internal::ModelKey key = MakeKey(body, options_, related);
  source_ = internal::LoadImportOrGenerate(
      "region", name_, options_.model_path, cache_file_, 'r', key, &staging_,
      [&](const std::string &payload) { Deserialize(payload); },
      [&] { return Serialize(); },
      [&](std::string *reason) {
        if (!internal::ImportM3TRegionModel(options_.model_path, body, related,
                                            options_, depth_offset_quantum_,
                                            &staging_, reason))
          return false;
        Encode(staging_);
        return true;
      },
      [&] {
        Generate(related, progress);
        Encode(staging_);
      });
  staging_.clear();
  staging_.shrink_to_fit();
}

std::unique_ptr<RegionModel> RegionModel::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const Body &body, const RelatedBodies &related,
    const ModelProgress &progress) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  try {
    return std::make_unique<RegionModel>(name, body, options, related,
                                         progress);
  } catch (const Error &error) {
    throw error.WithFile(path);
  }
}

void RegionModel::Generate(const RelatedBodies &related,
                           const ModelProgress &progress) {
  const auto start = std::chrono::steady_clock::now();
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options_, *body_, AllRelated(related));
  const std::vector<Transform3fA> poses =
      GeodesicCamera2BodyPoses(options_.n_divides, options_.sphere_radius);
  const int n_views = static_cast<int>(poses.size());
  staging_.assign(n_views, View{});
  MakePasses(*body_, related,
             camera);  // fails here, not in a worker, on bad input
  const uint32_t base_seed =
      options_.use_random_seed ? std::random_device{}() : 7u;
  std::atomic<int> n_done{0};
  std::mutex progress_mutex;
#pragma omp parallel
  {
    ViewPasses passes = MakePasses(*body_, related, camera);
#pragma omp for schedule(dynamic, 4)
    for (int i = 0; i < n_views; ++i) {
      passes.main->Render(poses[i]);
      for (ViewRenderer *pass :
           {passes.occlusion.get(), passes.same_region.get(),
            passes.foreground.get(), passes.background.get()})
        if (pass) pass->Render(poses[i]);
      GenerateView(passes, poses[i], options_, depth_offset_quantum_,
                   base_seed + 7919u * static_cast<uint32_t>(i), &staging_[i]);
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
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  KINETRACK_LOG(kInfo) << "region model '" << name_ << "': generated "
                       << n_views << " views in " << seconds << " s";
  if (n_empty == n_views)
    throw Error("region model '" + name_ + "': no view of body '" +
                body_->name() +
                "' has a valid contour (is the mesh empty or hidden by its "
                "related bodies?)");
  if (n_empty > 0)
    KINETRACK_LOG(kInfo) << "region model '" << name_ << "': " << n_empty
                         << " views have no valid contour";
}

// Format 3 (before compression; also the form kept in memory): view count,
// offset quantum, the points' grid; per view its orientation, contour
// length and point count; then planes over all points: grid codes x, y, z,
// normal angle, foreground and background distance (half floats), and the
// depth offsets as byte differences from the point's previous offset.
void RegionModel::Encode(const std::vector<View> &views) {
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
    writer.Write(view.contour_length);
    writer.Write<uint32_t>(static_cast<uint32_t>(view.data_points.size()));
  }
  std::vector<uint16_t> planes[6];
  for (auto &plane : planes) plane.reserve(centers.size());
  std::vector<uint8_t> offset_deltas;
  const size_t n_offsets = static_cast<size_t>(n_depth_offsets());
  offset_deltas.reserve(centers.size() * n_offsets);
  for (const View &view : views) {
    for (size_t i = 0; i < view.data_points.size(); ++i) {
      const DataPoint &p = view.data_points[i];
      const std::array<uint16_t, 3> code = grid.Encode(p.center_f_body);
      for (int axis = 0; axis < 3; ++axis) planes[axis].push_back(code[axis]);
      planes[3].push_back(
          internal::EncodeInPlaneNormal(p.normal_f_body, view.orientation));
      planes[4].push_back(internal::EncodeDistance(p.foreground_distance));
      planes[5].push_back(internal::EncodeDistance(p.background_distance));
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

void RegionModel::Index() {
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
    headers_[i].contour_length = reader.Read<float>();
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

std::string RegionModel::Serialize() const {
  return internal::CompressPayload(compact_);
}

void RegionModel::Deserialize(const std::string &payload) {
  compact_ = internal::DecompressPayload(payload, cache_file_);
  Index();
}

void RegionModel::DecodeView(int index, View *view) const {
  const ViewHeader &header = headers_[index];
  const size_t n_offsets = static_cast<size_t>(n_depth_offsets());
  internal::PointGrid grid;
  grid.origin = grid_origin_;
  grid.step = grid_step_;
  auto plane = [&](int k) {  // element access only: sizes were checked
    return PlainArray<uint16_t>{compact_.data() + plane_offsets_[k], 0};
  };
  const PlainArray<uint16_t> x = plane(0), y = plane(1), z = plane(2),
                             normal = plane(3), fg = plane(4), bg = plane(5);
  const auto *deltas = reinterpret_cast<const uint8_t *>(compact_.data() +
                                                         offset_deltas_offset_);
  view->orientation = view_directions_[index];
  view->contour_length = header.contour_length;
  view->data_points.resize(header.n_points);
  view->depth_offsets.resize(header.n_points * n_offsets);
  const internal::InPlaneNormalDecoder decode_normal(view->orientation);
  for (uint32_t i = 0; i < header.n_points; ++i) {
    const size_t k = header.first_point + i;
    DataPoint &p = view->data_points[i];
    p.center_f_body = grid.Decode({x[k], y[k], z[k]});
    p.normal_f_body = decode_normal(normal[k]);
    p.foreground_distance = internal::DecodeDistance(fg[k]);
    p.background_distance = internal::DecodeDistance(bg[k]);
    uint8_t value = 0;
    for (size_t j = 0; j < n_offsets; ++j) {
      value = static_cast<uint8_t>(value + deltas[k * n_offsets + j]);
      view->depth_offsets[i * n_offsets + j] = value;
    }
  }
}

RegionModel::View RegionModel::view(int index) const {
  View view;
  DecodeView(index, &view);
  return view;
}

std::vector<RegionModel::View> RegionModel::views() const {
  std::vector<View> all(headers_.size());
  for (size_t i = 0; i < all.size(); ++i)
    DecodeView(static_cast<int>(i), &all[i]);
  return all;
}

int RegionModel::ClosestViewIndex(const Transform3fA &body2camera_pose,
                                  int previous_index) const {
  return ClosestView(view_directions_, ViewDirection(body2camera_pose),
                     previous_index, ViewHysteresisMargin(headers_.size()));
}

int RegionModel::ClosestViewIndex(const Transform3fA &body2camera_pose) const {
  return ClosestView(view_directions_, ViewDirection(body2camera_pose));
}

float RegionModel::DepthOffset(const View &view, int point_index,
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
