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
#include "model_views.h"

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace kinetrack {

// The renders one view needs; the optional ones exist only for
// multi-region models.
struct internal::RegionViewWorker::Passes {
  std::unique_ptr<ViewRenderer> main;  // body + fixed bodies (occluders)
  std::unique_ptr<ViewRenderer>
      occlusion;  // movable bodies in front of the body
  std::unique_ptr<ViewRenderer>
      same_region;  // same-region bodies next to the body
  std::unique_ptr<ViewRenderer>
      foreground;  // what counts as foreground along lines
  std::unique_ptr<ViewRenderer>
      background;  // what counts as foreground beyond the contour
  // The main pass's main-label mask (255 / 0), kept between views: only
  // the rows and columns a render drew are rewritten.
  cv::Mat mask;
  ViewRenderer::DrawnRange mask_drawn;  // what the last view wrote into it
};

namespace {
using ViewPasses = internal::RegionViewWorker::Passes;
using internal::kLabelMain;
using internal::kLabelNone;
using internal::kLabelOther;
using internal::LabeledBody;
using internal::RoundHalfAwayFromZero;
using internal::ViewRenderer;

constexpr int kMinContourLength = 15;  // pixels
constexpr float kMaxSurfaceGradient =
    5.0f;  // depth step (pixels) seen as a real edge
constexpr int kMaxSamplingTries = 100;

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

// Walks from (u, v) along `direction` until `stop(x, y)` holds for the pixel
// reached; returns the distance in pixels to the crossing, or infinity if the
// image border comes first.
template <typename Stop>
float MarchToCrossing(int size, int u, int v, const Eigen::Vector2f &direction,
                      Stop stop) {
  const float scale =
      1.0f / std::max(std::abs(direction.x()), std::abs(direction.y()));
  const Eigen::Vector2f step =
      direction * scale;  // one pixel along the major axis
  const float step_length = step.norm();
  for (int k = 1;; ++k) {
    const int x = RoundHalfAwayFromZero(u + k * step.x());
    const int y = RoundHalfAwayFromZero(v + k * step.y());
    if (x < 0 || y < 0 || x >= size || y >= size)
      return std::numeric_limits<float>::infinity();
    if (stop(x, y)) return (k - 0.5f) * step_length;
  }
}

void GenerateView(ViewPasses &passes, const Transform3fA &camera2body_pose,
                  const RegionModel::Options &options, float offset_quantum,
                  uint32_t seed, RegionModel::View *view) {
  const ViewRenderer &main = *passes.main;
  const int size = main.size();
  const Intrinsics &k = main.intrinsics();
  cv::Mat &mask = passes.mask;
  if (mask.rows != size || mask.cols != size) {
    mask.create(size, size, CV_8UC1);
    mask.setTo(0);
    passes.mask_drawn = {};
  }
  const ViewRenderer::DrawnRange &old = passes.mask_drawn;
  for (int v = old.v_begin; v < old.v_end; ++v)
    std::fill(mask.ptr<uint8_t>(v) + old.u_begin,
              mask.ptr<uint8_t>(v) + old.u_end, uint8_t{0});
  passes.mask_drawn = main.drawn();
  const ViewRenderer::DrawnRange &drawn = passes.mask_drawn;
  for (int v = drawn.v_begin; v < drawn.v_end; ++v)
    main.MainMaskRow(v, drawn.u_begin, drawn.u_end,
                     mask.ptr<uint8_t>(v) + drawn.u_begin);
  // Traced inside the drawn rectangle and a margin of one pixel (zero, or
  // the image's own border): everything outside is zero, so the contours
  // are those of the whole mask, and the trace copies and scans a fraction.
  std::vector<std::vector<cv::Point>> contours;
  if (drawn.u_end > drawn.u_begin && drawn.v_end > drawn.v_begin) {
    const cv::Rect traced = cv::Rect(drawn.u_begin - 1, drawn.v_begin - 1,
                                     drawn.u_end - drawn.u_begin + 2,
                                     drawn.v_end - drawn.v_begin + 2) &
                            cv::Rect(0, 0, size, size);
    cv::findContours(mask(traced), contours, cv::RETR_LIST,
                     cv::CHAIN_APPROX_NONE, traced.tl());
  }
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

  // Whether a pass shows a main body at (x, y); without the optional pass
  // the main pass's mask says it.
  auto shows_main = [&](const std::unique_ptr<ViewRenderer> &pass, int x,
                        int y) {
    return pass ? pass->Label(x, y) == kLabelMain
                : mask.ptr<uint8_t>(y)[x] != 0;
  };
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
    const int radius = options.contour_normal_radius;  // may exceed n
    const cv::Point &before = contour[((i - radius) % n + n) % n];
    const cv::Point &after = contour[(i + radius) % n];
    const Eigen::Vector2f tangent(static_cast<float>(after.x - before.x),
                                  static_cast<float>(after.y - before.y));
    if (tangent.norm() <= static_cast<float>(radius)) continue;  // a corner
    Eigen::Vector2f normal =
        Eigen::Vector2f(-tangent.y(), tangent.x()).normalized();
    // Outwards is where the silhouette ends.
    auto label_at = [&](float du, float dv) {
      const int x = RoundHalfAwayFromZero(center.x + du);
      const int y = RoundHalfAwayFromZero(center.y + dv);
      if (x < 0 || y < 0 || x >= size || y >= size) return kLabelNone;
      return mask.ptr<uint8_t>(y)[x] != 0 ? kLabelMain : kLabelNone;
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
        MarchToCrossing(size, center.x, center.y, -normal, [&](int x, int y) {
          return !shows_main(passes.foreground, x, y);
        });
    const float background_pixels = MarchToCrossing(
        size, center.x, center.y, normal,
        [&](int x, int y) { return shows_main(passes.background, x, y); });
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

}  // namespace

std::vector<const Body *> internal::AllRelated(
    const RegionModel::RelatedBodies &related) {
  std::vector<const Body *> all;
  for (const auto *list :
       {&related.fixed_bodies, &related.movable_bodies,
        &related.fixed_same_region_bodies, &related.movable_same_region_bodies})
    all.insert(all.end(), list->begin(), list->end());
  return all;
}

internal::ModelKey internal::RegionModelKey(
    const Body &body, const ModelOptions &options,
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

RegionModel::RegionModel(std::string name, const Body &body,
                         const Options &options, const RelatedBodies &related,
                         const ModelProgress &progress)
    : RegionModel(std::move(name), body, options, related, progress, nullptr) {}

RegionModel::RegionModel(std::string name, const Body &body,
                         const Options &options, const RelatedBodies &related,
                         const ModelProgress &progress,
                         const std::vector<View> *pregenerated)
    : SparseViewModel("region", 6, std::move(name), body, options,
                      internal::AllRelated(related)) {
  std::vector<View> views;
  LoadImportOrGenerate(
      'r', internal::RegionModelKey(body, this->options(), related),
      [&](std::string *reason) {
        if (!internal::ImportM3TRegionModel(
                this->options().model_path, body, related, this->options(),
                depth_offset_quantum(), &views, reason))
          return false;
        Encode(views);
        return true;
      },
      [&] {
        if (pregenerated)
          Encode(*pregenerated);
        else
          Encode(Generate(related, progress));
      },
      pregenerated != nullptr);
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

std::vector<RegionModel::View> RegionModel::Generate(
    const RelatedBodies &related, const ModelProgress &progress) const {
  const internal::ModelCamera camera = internal::ComputeModelCamera(
      options(), body(), internal::AllRelated(related));
  return internal::GenerateViews<View>(
      kind(), name(), body(), options(),
      "has a valid contour (is the mesh empty or hidden by its related "
      "bodies?)",
      [&] { return internal::RegionViewWorker(body(), related, camera); },
      [&](internal::RegionViewWorker &worker,
          const Transform3fA &camera2body_pose, uint32_t seed, View *view) {
        worker.Generate(camera2body_pose, options(), depth_offset_quantum(),
                        seed, view);
      },
      progress);
}

internal::RegionViewWorker::RegionViewWorker(
    const Body &body, const RegionModel::RelatedBodies &related,
    const ModelCamera &camera)
    : passes_(std::make_unique<Passes>(MakePasses(body, related, camera))) {}

internal::RegionViewWorker::RegionViewWorker(RegionViewWorker &&) noexcept =
    default;
internal::RegionViewWorker::~RegionViewWorker() = default;

void internal::RegionViewWorker::Generate(const Transform3fA &camera2body_pose,
                                          const ModelOptions &options,
                                          float offset_quantum, uint32_t seed,
                                          RegionModel::View *view) {
  Passes &passes = *passes_;
  passes.main->Render(camera2body_pose);
  for (ViewRenderer *pass : {passes.occlusion.get(), passes.same_region.get(),
                             passes.foreground.get(), passes.background.get()})
    if (pass) pass->Render(camera2body_pose);
  GenerateView(passes, camera2body_pose, options, offset_quantum, seed, view);
}

const internal::ViewRenderer &internal::RegionViewWorker::main_pass() const {
  return *passes_->main;
}

// The compact form (internal::CompactViews) with three planes of its own:
// the contour normal's angle about the view direction and the foreground
// and background distances as half floats.
void RegionModel::Encode(const std::vector<View> &views) {
  SetCompact(internal::CompactViews::Encode(
      views, 6, n_depth_offsets(), depth_offset_quantum(),
      &View::contour_length,
      [](const View &view, const DataPoint &p, uint16_t *codes) {
        codes[0] =
            internal::EncodeInPlaneNormal(p.normal_f_body, view.orientation);
        codes[1] = internal::EncodeDistance(p.foreground_distance);
        codes[2] = internal::EncodeDistance(p.background_distance);
      }));
}

RegionModel::~RegionModel() = default;

float RegionModel::contour_length(int index) const {
  return compact().measure(index);
}

void RegionModel::DecodeView(int index, View *view) const {
  const internal::InPlaneNormalDecoder decode_normal(
      compact().directions()[index]);
  compact().DecodeView(
      index, &View::contour_length, view, [&](size_t k, DataPoint &p) {
        p.normal_f_body = decode_normal(compact().Code(3, k));
        p.foreground_distance = internal::DecodeDistance(compact().Code(4, k));
        p.background_distance = internal::DecodeDistance(compact().Code(5, k));
      });
}

RegionModel::View RegionModel::view(int index) const {
  View view;
  DecodeView(index, &view);
  return view;
}

std::vector<RegionModel::View> RegionModel::views() const {
  return internal::DecodeAllViews(*this);
}

}  // namespace kinetrack
