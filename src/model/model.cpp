// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/model/model.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "model_codec.h"
#include "model_internal.h"

namespace kinetrack {

void ModelOptions::Validate() const {
  if (!(std::isfinite(sphere_radius) && sphere_radius > 0.0f))
    throw Error("must be a positive distance in metres, got " +
                    std::to_string(sphere_radius),
                {}, "sphere_radius");
  if (n_divides < 0 || n_divides > 6)
    throw Error("must be in 0..6 (4 gives 2562 views), got " +
                    std::to_string(n_divides),
                {}, "n_divides");
  if (n_points < 1 || n_points > 100000)
    throw Error("must be in 1..100000, got " + std::to_string(n_points), {},
                "n_points");
  if (!(std::isfinite(stride_depth_offset) && stride_depth_offset > 0.0f))
    throw Error("must be a positive distance in metres, got " +
                    std::to_string(stride_depth_offset),
                {}, "stride_depth_offset");
  if (!(std::isfinite(max_radius_depth_offset) &&
        max_radius_depth_offset >= 0.0f))
    throw Error("must be a distance >= 0 in metres, got " +
                    std::to_string(max_radius_depth_offset),
                {}, "max_radius_depth_offset");
  if (n_depth_offsets() > 64)
    throw Error(
        "max_radius_depth_offset / stride_depth_offset must be below 64 (it "
        "gives the "
        "number of depth offsets per point), got " +
            std::to_string(max_radius_depth_offset / stride_depth_offset),
        {}, "max_radius_depth_offset");
  if (image_size != 0 && (image_size < 64 || image_size > 8192))
    throw Error("must be 0 (kinetrack's " + std::to_string(kDefaultImageSize) +
                    ") or in 64..8192 pixels, got " +
                    std::to_string(image_size),
                {}, "image_size");
  if (contour_normal_radius < 1 || contour_normal_radius > 50)
    throw Error("must be in 1..50 contour pixels, got " +
                    std::to_string(contour_normal_radius),
                {}, "contour_normal_radius");
}

int ModelOptions::n_depth_offsets() const {
  return static_cast<int>(max_radius_depth_offset / stride_depth_offset + 1.0f);
}

int GeodesicViewCount(int n_divides) { return 10 * (1 << (2 * n_divides)) + 2; }

std::vector<Eigen::Vector3f> GeodesicPoints(int n_divides) {
  const float x = 0.525731112119133606f, z = 0.850650808352039932f;
  const std::vector<Eigen::Vector3f> corners = {
      {-x, 0, z}, {x, 0, z},  {-x, 0, -z}, {x, 0, -z},
      {0, z, x},  {0, z, -x}, {0, -z, x},  {0, -z, -x},
      {z, x, 0},  {-z, x, 0}, {z, -x, 0},  {-z, -x, 0}};
  std::vector<std::array<int, 3>> faces = {
      {0, 4, 1},  {0, 9, 4},  {9, 5, 4},  {4, 5, 8},  {4, 8, 1},
      {8, 10, 1}, {8, 3, 10}, {5, 3, 8},  {5, 2, 3},  {2, 7, 3},
      {7, 10, 3}, {7, 6, 10}, {7, 11, 6}, {11, 0, 6}, {0, 1, 6},
      {6, 1, 10}, {9, 0, 11}, {9, 11, 2}, {9, 2, 5},  {7, 2, 11}};
  std::vector<Eigen::Vector3f> points = corners;
  for (int level = 0; level < n_divides; ++level) {
    // Split every edge once (shared midpoints), every face into four.
    std::map<std::pair<int, int>, int> midpoints;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      points.push_back((points[a] + points[b]).normalized());
      return midpoints[key] = static_cast<int>(points.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(faces.size() * 4);
    for (const auto &f : faces) {
      const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]),
                ca = midpoint(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({ab, f[1], bc});
      next.push_back({ca, bc, f[2]});
      next.push_back({ab, bc, ca});
    }
    faces = std::move(next);
  }
  return points;
}

std::vector<Transform3fA> GeodesicCamera2BodyPoses(int n_divides,
                                                   float radius) {
  std::vector<Transform3fA> poses;
  for (const Eigen::Vector3f &direction : GeodesicPoints(n_divides)) {
    Eigen::Matrix3f rotation;
    rotation.col(2) = -direction;  // camera looks at the origin
    // Camera x perpendicular to the body's y axis where possible.
    Eigen::Vector3f x_axis = Eigen::Vector3f::UnitY().cross(-direction);
    if (x_axis.norm() < 1e-4f) x_axis = Eigen::Vector3f::UnitX();
    rotation.col(0) = x_axis.normalized();
    rotation.col(1) = rotation.col(2).cross(rotation.col(0));
    Transform3fA pose = Transform3fA::Identity();
    pose.linear() = rotation;
    pose.translation() = direction * radius;
    poses.push_back(pose);
  }
  return poses;
}

namespace {
// The hysteresis around the closest view `best`.
int KeepPrevious(const std::vector<Eigen::Vector3f> &view_directions,
                 const Eigen::Vector3f &direction, int best, int previous,
                 float margin) {
  if (previous < 0 || previous >= static_cast<int>(view_directions.size()) ||
      previous == best)
    return best;
  const float best_angle =
      std::acos(std::clamp(view_directions[best].dot(direction), -1.0f, 1.0f));
  const float previous_angle = std::acos(
      std::clamp(view_directions[previous].dot(direction), -1.0f, 1.0f));
  return previous_angle <= best_angle + margin ? previous : best;
}

// The dot product both lookups rank views by, written once so that both
// round alike.
inline float ViewDot(const Eigen::Vector3f &v, float dx, float dy, float dz) {
  return v.x() * dx + v.y() * dy + v.z() * dz;
}

// The unit direction through point (a, b) of cube face `face` (0..5: +x,
// -x, +y, -y, +z, -z), a and b in [-1, 1].
Eigen::Vector3d CubeDirection(int face, double a, double b) {
  const double sign = face % 2 == 0 ? 1.0 : -1.0;
  Eigen::Vector3d d;
  switch (face / 2) {
    case 0:
      d = {sign, a, b};
      break;
    case 1:
      d = {a, sign, b};
      break;
    default:
      d = {a, b, sign};
      break;
  }
  return d.normalized();
}
}  // namespace

int ClosestView(const std::vector<Eigen::Vector3f> &view_directions,
                const Eigen::Vector3f &direction, int previous, float margin) {
  return KeepPrevious(view_directions, direction,
                      ClosestView(view_directions, direction), previous,
                      margin);
}

ViewDirectionIndex::ViewDirectionIndex(
    std::vector<Eigen::Vector3f> view_directions)
    : directions_(std::move(view_directions)) {
  constexpr int n = kCellsPerSide;
  // Any view farther from a cell's centre c than the view closest to c plus
  // twice the cell's angular radius r is farther from every direction of
  // the cell than that view is (triangle inequality; a cell is a spherical
  // quadrilateral, farthest from its centre at a corner). The margin covers
  // float dot products near 1, which tell angles apart only down to about
  // 3.5e-4 rad: in the lookups, and again in the float dots here.
  constexpr double kMargin = 3e-3;
  // The views as columns (the dot products below vectorise).
  const size_t n_views = directions_.size();
  std::vector<float> xs(n_views), ys(n_views), zs(n_views), dots(n_views);
  for (size_t i = 0; i < n_views; ++i) {
    const Eigen::Vector3f unit = directions_[i].normalized();
    xs[i] = unit.x();
    ys[i] = unit.y();
    zs[i] = unit.z();
  }
  cell_begin_.reserve(6 * n * n + 1);
  cell_begin_.push_back(0);
  for (int face = 0; face < 6; ++face)
    for (int row = 0; row < n; ++row)
      for (int col = 0; col < n; ++col) {
        auto at = [&](double i, double j) {
          return CubeDirection(face, -1.0 + 2.0 * i / n, -1.0 + 2.0 * j / n);
        };
        const Eigen::Vector3d center = at(col + 0.5, row + 0.5);
        double radius = 0.0;
        for (const auto &corner : {at(col, row), at(col + 1, row),
                                   at(col, row + 1), at(col + 1, row + 1)})
          radius = std::max(
              radius, std::acos(std::clamp(center.dot(corner), -1.0, 1.0)));
        const float cx = static_cast<float>(center.x()),
                    cy = static_cast<float>(center.y()),
                    cz = static_cast<float>(center.z());
        for (size_t i = 0; i < n_views; ++i)
          dots[i] = cx * xs[i] + cy * ys[i] + cz * zs[i];
        // Four independent maxima, which vectorise: std::max_element's
        // one chain of comparisons takes the index of 2562 views from
        // 2.7 to 5.3 ms to build.
        float lane_max[4] = {-1.0f, -1.0f, -1.0f, -1.0f};
        size_t i = 0;
        for (; i + 4 <= n_views; i += 4)
          for (int lane = 0; lane < 4; ++lane)
            lane_max[lane] = dots[i + lane] > lane_max[lane] ? dots[i + lane]
                                                             : lane_max[lane];
        for (; i < n_views; ++i)
          lane_max[0] = dots[i] > lane_max[0] ? dots[i] : lane_max[0];
        const float nearest_dot = std::max(std::max(lane_max[0], lane_max[1]),
                                           std::max(lane_max[2], lane_max[3]));
        const double reach =
            std::acos(std::clamp(static_cast<double>(nearest_dot), -1.0, 1.0)) +
            2.0 * radius + kMargin;
        const float min_dot =
            reach >= kPi ? -2.0f : static_cast<float>(std::cos(reach));
        for (size_t k = 0; k < n_views; ++k)
          if (dots[k] >= min_dot) candidates_.push_back(static_cast<int>(k));
        cell_begin_.push_back(static_cast<int>(candidates_.size()));
      }
}

int ViewDirectionIndex::Cell(const Eigen::Vector3f &direction) const {
  const float ax = std::abs(direction.x()), ay = std::abs(direction.y()),
              az = std::abs(direction.z());
  int face;
  float a, b, major;
  if (ax >= ay && ax >= az) {
    face = direction.x() >= 0.0f ? 0 : 1;
    a = direction.y();
    b = direction.z();
    major = ax;
  } else if (ay >= az) {
    face = direction.y() >= 0.0f ? 2 : 3;
    a = direction.x();
    b = direction.z();
    major = ay;
  } else {
    face = direction.z() >= 0.0f ? 4 : 5;
    a = direction.x();
    b = direction.y();
    major = az;
  }
  constexpr int n = kCellsPerSide;
  auto bin = [&](float value) {
    return std::clamp(static_cast<int>((value / major + 1.0f) * 0.5f * n), 0,
                      n - 1);
  };
  return (face * n + bin(b)) * n + bin(a);
}

int ViewDirectionIndex::Closest(const Eigen::Vector3f &direction) const {
  if (directions_.empty()) return 0;
  // A direction no cell holds (zero, or not finite) gets the plain scan's
  // answer.
  if (!(direction.squaredNorm() > 0.0f) || !direction.allFinite())
    return ClosestView(directions_, direction);
  const int cell = Cell(direction);
  const float dx = direction.x(), dy = direction.y(), dz = direction.z();
  int best = 0;
  float best_dot = -2.0f;
  for (int k = cell_begin_[cell]; k < cell_begin_[cell + 1]; ++k) {
    const int i = candidates_[k];
    const float dot = ViewDot(directions_[i], dx, dy, dz);
    if (dot > best_dot) {
      best_dot = dot;
      best = i;
    }
  }
  return best;
}

int ViewDirectionIndex::Closest(const Eigen::Vector3f &direction, int previous,
                                float margin) const {
  return KeepPrevious(directions_, direction, Closest(direction), previous,
                      margin);
}

float ViewHysteresisMargin(size_t n_views) {
  if (n_views == 0) return 0.0f;
  // n views share the sphere's 4 pi steradians.
  return 0.3f * std::sqrt(4.0f * kPi / static_cast<float>(n_views));
}

int ClosestView(const std::vector<Eigen::Vector3f> &view_directions,
                const Eigen::Vector3f &direction) {
  // The first view of the largest dot product, as a plain scan finds it,
  // in four interleaved scans (each its own first maximum, ties to the
  // lowest index), which the processor runs side by side: this runs at
  // every correspondence iteration, over thousands of views.
  const size_t n = view_directions.size();
  const float dx = direction.x(), dy = direction.y(), dz = direction.z();
  int best[4] = {0, 0, 0, 0};
  float best_dot[4] = {-2.0f, -2.0f, -2.0f, -2.0f};
  size_t i = 0;
  for (; i + 4 <= n; i += 4)
    for (int lane = 0; lane < 4; ++lane) {
      const float dot = ViewDot(view_directions[i + lane], dx, dy, dz);
      if (dot > best_dot[lane]) {
        best_dot[lane] = dot;
        best[lane] = static_cast<int>(i + lane);
      }
    }
  for (; i < n; ++i) {
    const float dot = ViewDot(view_directions[i], dx, dy, dz);
    if (dot > best_dot[0]) {
      best_dot[0] = dot;
      best[0] = static_cast<int>(i);
    }
  }
  int result = best[0];
  float result_dot = best_dot[0];
  for (int lane = 1; lane < 4; ++lane)
    if (best_dot[lane] > result_dot ||
        (best_dot[lane] == result_dot && best[lane] < result)) {
      result_dot = best_dot[lane];
      result = best[lane];
    }
  return result;
}

Eigen::Vector3f ViewDirection(const Transform3fA &body2camera_pose) {
  // Camera centre in the body frame: -R^T t.
  const Eigen::Vector3f camera_in_body =
      -(body2camera_pose.linear().transpose() * body2camera_pose.translation());
  const float norm = camera_in_body.norm();
  return norm > 0.0f ? Eigen::Vector3f(camera_in_body / norm)
                     : Eigen::Vector3f::UnitZ();
}

SparseViewModel::SparseViewModel(const char *kind, int n_planes,
                                 std::string name, const Body &body,
                                 const ModelOptions &options,
                                 const std::vector<const Body *> &other_bodies)
    : kind_(kind),
      n_planes_(n_planes),
      name_(std::move(name)),
      body_(&body),
      options_(options) {
  options_.Validate();
  for (const Body *other : other_bodies)
    if (other == &body)
      throw Error(std::string(kind_) + " model '" + name_ +
                  "' lists its own body '" + body.name() +
                  "' among its related bodies");
  const internal::ModelCamera camera =
      internal::ComputeModelCamera(options_, body, other_bodies);
  view_intrinsics_ = camera.intrinsics;
  depth_offset_quantum_ =
      internal::DepthOffsetQuantum(camera.z_max - camera.z_min);
  cache_file_ = internal::CacheFileFor(options_.model_path);
  if (cache_file_ != options_.model_path)
    KINETRACK_LOG(kInfo)
        << kind_ << " model '" << name_ << "': " << options_.model_path.string()
        << " is not a kinetrack model; keeping it and caching in "
        << cache_file_.string();
}

SparseViewModel::~SparseViewModel() = default;

void SparseViewModel::LoadImportOrGenerate(
    char m3t_type, const internal::ModelKey &key,
    const std::function<bool(std::string *)> &import_m3t,
    const std::function<void()> &generate, bool caller_holds_lock) {
  const auto load = [&](const std::string &payload) {
    SetCompact(internal::CompactViews(
        internal::DecompressPayload(payload, cache_file_), n_planes_,
        GeodesicViewCount(options_.n_divides), options_.n_points,
        n_depth_offsets(), depth_offset_quantum_, cache_file_));
  };
  if (auto payload = internal::ReadCache(cache_file_, key, name_)) {
    try {
      load(*payload);
      source_ = ModelSource::kLoadedFromCache;
      return;
    } catch (const Error &error) {
      KINETRACK_LOG(kWarning) << kind_ << " model '" << name_
                              << "': " << error.what() << "; regenerating";
    }
  }
  // Another process may be generating this cache: wait for it, then look
  // again before generating.
  std::optional<internal::CacheLock> lock;
  if (!caller_holds_lock) lock.emplace(cache_file_, name_);
  if (auto payload = internal::ReadCache(cache_file_, key, name_, false)) {
    try {
      load(*payload);
      source_ = ModelSource::kLoadedFromCache;
      return;
    } catch (const Error &) {
    }
  }
  source_ = ModelSource::kGenerated;
  if (cache_file_ != options_.model_path &&
      internal::ImportM3TModelFile(kind_, name_, options_.model_path, m3t_type,
                                   import_m3t))
    source_ = ModelSource::kImportedFromM3T;
  else
    generate();
  internal::WriteCache(cache_file_, key,
                       internal::CompressPayload(compact_->payload()), name_);
}

void SparseViewModel::SetCompact(internal::CompactViews views) {
  compact_ = std::make_unique<internal::CompactViews>(std::move(views));
  view_index_ = std::make_unique<ViewDirectionIndex>(compact_->directions());
}

int SparseViewModel::n_views() const { return compact_->n_views(); }

size_t SparseViewModel::memory_bytes() const {
  return compact_->payload().capacity();
}

int SparseViewModel::ClosestViewIndex(const Transform3fA &body2camera_pose,
                                      int previous_index) const {
  return view_index_->Closest(
      ViewDirection(body2camera_pose), previous_index,
      ViewHysteresisMargin(compact_->directions().size()));
}

int SparseViewModel::ClosestViewIndex(
    const Transform3fA &body2camera_pose) const {
  return view_index_->Closest(ViewDirection(body2camera_pose));
}

float SparseViewModel::StoredDepthOffset(
    const std::vector<uint8_t> &depth_offsets, int point_index,
    float radius) const {
  const int n = n_depth_offsets();
  // Rounded, as M3T does: offset i holds the surface within (i + 1) strides,
  // and truncating made 0.01 / 0.002 (4.9999995 in float) read the offset
  // of 8 mm instead of 10-12 mm, so measured and modeled occlusion handling
  // took the body's own surface for occluders near depth edges.
  const int index = std::clamp(
      static_cast<int>(radius / options_.stride_depth_offset + 0.5f), 0, n - 1);
  return depth_offset_quantum_ *
         depth_offsets[static_cast<size_t>(point_index) * n + index];
}

}  // namespace kinetrack
