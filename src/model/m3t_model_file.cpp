// SPDX-License-Identifier: MIT
#include "m3t_model_file.h"

#include <kinetrack/geometry/body.h>
#include <kinetrack/io/binary_file.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "model_codec.h"

namespace kinetrack::internal {
namespace fs = std::filesystem;
namespace {

// Raised while reading; turned into the `reason` of a rejected file.
struct Mismatch {
  std::string reason;
};

std::string Number(float value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void ExpectEqual(float file_value, float ours, const char *what) {
  if (!(std::abs(file_value - ours) <= 1e-6f * std::max(1.0f, std::abs(ours))))
    throw Mismatch{std::string(what) + " is " + Number(file_value) +
                   " in the file, " + Number(ours) + " here"};
}

bool SamePath(const fs::path &file_path, const fs::path &ours) {
  std::error_code error;
  if (fs::equivalent(file_path, ours, error)) return true;
  // A path from a corrupt file (an embedded NUL, say) cannot be made
  // absolute: it then names no file of ours.
  const fs::path file_absolute = fs::absolute(file_path, error);
  if (error) return false;
  const fs::path ours_absolute = fs::absolute(ours, error);
  if (error) return false;
  return file_absolute.lexically_normal() == ours_absolute.lexically_normal();
}

void ReadHeader(BinaryReader &reader, char type, int version,
                const ModelOptions &options, int *n_points) {
  if (reader.Read<char>() != type)
    throw Mismatch{std::string("not an M3T ") +
                   (type == 'r' ? "region" : "depth") + " model"};
  const int file_version = reader.Read<int32_t>();
  if (file_version != version)
    throw Mismatch{"M3T format version " + std::to_string(file_version) +
                   ", expected " + std::to_string(version)};
  ExpectEqual(reader.Read<float>(), options.sphere_radius, "sphere_radius");
  const int n_divides = reader.Read<int32_t>();
  if (n_divides != options.n_divides)
    throw Mismatch{"n_divides is " + std::to_string(n_divides) +
                   " in the file, " + std::to_string(options.n_divides) +
                   " here"};
  *n_points = reader.Read<int32_t>();
  if (*n_points < options.n_points || *n_points > 100000)
    throw Mismatch{"the file has " + std::to_string(*n_points) +
                   " points per view, " + std::to_string(options.n_points) +
                   " are needed"};
  ExpectEqual(reader.Read<float>(), options.max_radius_depth_offset,
              "max_radius_depth_offset");
  ExpectEqual(reader.Read<float>(), options.stride_depth_offset,
              "stride_depth_offset");
  if (reader.Read<bool>() != options.use_random_seed)
    throw Mismatch{"use_random_seed differs"};
  // image_size only says how finely the views were drawn: any size is taken
  // unless the configuration asks for one.
  const int image_size = reader.Read<int32_t>();
  if (options.image_size != 0 && image_size != options.image_size)
    throw Mismatch{"image_size is " + std::to_string(image_size) +
                   " in the file, " + std::to_string(options.image_size) +
                   " here"};
}

void ReadBody(BinaryReader &reader, const Body &body) {
  const fs::path geometry_path = reader.ReadString();
  const Body::Options &o = body.options();
  if (!SamePath(geometry_path, o.geometry_path))
    throw Mismatch{"body '" + body.name() + "': the file was made from '" +
                   geometry_path.string() + "', not '" +
                   o.geometry_path.string() + "'"};
  ExpectEqual(reader.Read<float>(), o.geometry_unit_in_meter,
              "geometry_unit_in_meter");
  if (reader.Read<bool>() != o.geometry_counterclockwise)
    throw Mismatch{"body '" + body.name() +
                   "': geometry_counterclockwise differs"};
  if (reader.Read<bool>() != o.geometry_enable_culling)
    throw Mismatch{"body '" + body.name() +
                   "': geometry_enable_culling differs"};
  const float diameter = reader.Read<float>();
  // M3T and kinetrack compute the diameter alike, up to float rounding.
  if (!(std::abs(diameter - body.maximum_body_diameter()) <=
        1e-4f * body.maximum_body_diameter()))
    throw Mismatch{"body '" + body.name() + "': its diameter is " +
                   Number(diameter) + " m in the file, " +
                   Number(body.maximum_body_diameter()) +
                   " m here (another mesh?)"};
  const Eigen::Matrix4f pose = o.geometry2body_pose.matrix();
  for (int i = 0; i < 16; ++i)
    ExpectEqual(reader.Read<float>(), pose(i % 4, i / 4), "geometry2body_pose");
}

void ReadBodies(BinaryReader &reader, const std::vector<const Body *> &bodies,
                const char *what) {
  const uint64_t count = reader.Read<uint64_t>();
  if (count != bodies.size())
    throw Mismatch{std::string("the file has ") + std::to_string(count) + " " +
                   what + ", the configuration " +
                   std::to_string(bodies.size())};
  for (const Body *body : bodies) ReadBody(reader, *body);
}

// Maps each of the file's views to kinetrack's view of the same direction.
std::vector<int> MatchViews(const std::vector<Eigen::Vector3f> &orientations,
                            int n_divides) {
  const std::vector<Eigen::Vector3f> ours = GeodesicPoints(n_divides);
  if (orientations.size() != ours.size())
    throw Mismatch{"the file has " + std::to_string(orientations.size()) +
                   " views, n_divides " + std::to_string(n_divides) +
                   " gives " + std::to_string(ours.size())};
  std::vector<int> index(orientations.size(), -1);
  std::vector<bool> taken(ours.size(), false);
  for (size_t j = 0; j < orientations.size(); ++j) {
    // M3T stores the camera-to-body direction; ours is body to camera.
    const Eigen::Vector3f direction = -orientations[j];
    if (!(std::abs(direction.norm() - 1.0f) < 1e-3f))
      throw Mismatch{"view " + std::to_string(j) + " has no unit orientation"};
    const int i = ClosestView(ours, direction);
    if (taken[i] || ours[i].dot(direction) < 0.9999f)
      throw Mismatch{"view " + std::to_string(j) +
                     " is not a geodesic view of n_divides " +
                     std::to_string(n_divides)};
    taken[i] = true;
    index[j] = i;
  }
  return index;
}

// Reads the views that follow the header and bodies: n_points points of
// `n_floats` floats each (the first `n_floats - kM3TMaxDepthOffsets` are the
// point's own, the rest its depth offsets), the orientation and one float
// (`area`); stores them in kinetrack's view order.
template <typename View, typename MakePoint>
void ReadViews(BinaryReader &reader, int n_points, const ModelOptions &options,
               float offset_quantum, int n_floats, MakePoint make_point,
               float View::*area, std::vector<View> *views) {
  const uint64_t n_views = reader.Read<uint64_t>();
  if (n_views > 100000) throw Mismatch{"implausible view count"};
  const int n_offsets = options.n_depth_offsets();
  if (n_offsets > kM3TMaxDepthOffsets)
    throw Mismatch{"more depth offsets than M3T stores"};
  const int n_own = n_floats - kM3TMaxDepthOffsets;
  std::vector<View> file_views(n_views);
  std::vector<Eigen::Vector3f> orientations(n_views);
  std::vector<float> values(n_floats);
  for (uint64_t j = 0; j < n_views; ++j) {
    View &view = file_views[j];
    for (int p = 0; p < n_points; ++p) {
      for (float &value : values) value = reader.Read<float>();
      if (p >= options.n_points) continue;  // M3T keeps the first ones
      // Centre, normal and (region) the distances the modality steps along.
      for (int k = 0; k < n_own; ++k)
        if (!std::isfinite(values[k]))
          throw Mismatch{"view " + std::to_string(j) +
                         " holds a non-finite point"};
      const auto point = make_point(values.data());
      view.data_points.push_back(point);
      const size_t start = view.depth_offsets.size();
      view.depth_offsets.resize(start + n_offsets);
      QuantizeDepthOffsets(values.data() + n_own, n_offsets, offset_quantum,
                           view.depth_offsets.data() + start);
    }
    for (int c = 0; c < 3; ++c) orientations[j][c] = reader.Read<float>();
    view.*area = reader.Read<float>();
    // Found by fuzz/model_cache_fuzzer: a NaN or negative contour length or
    // surface area was taken into the model.
    if (!std::isfinite(view.*area) || view.*area < 0.0f)
      throw Mismatch{"view " + std::to_string(j) + " has a " +
                     (std::isfinite(view.*area) ? "negative" : "non-finite") +
                     " contour length or surface area"};
  }
  if (!reader.AtEnd()) throw Mismatch{"trailing bytes after the views"};
  const std::vector<int> index = MatchViews(orientations, options.n_divides);
  const std::vector<Eigen::Vector3f> ours = GeodesicPoints(options.n_divides);
  views->assign(n_views, {});
  for (uint64_t j = 0; j < n_views; ++j) {
    file_views[j].orientation = ours[index[j]];
    (*views)[index[j]] = std::move(file_views[j]);
  }
}

// Runs an import over the file's bytes, after its header and main body; a
// mismatch or a damaged file leaves `views` empty and says why.
template <typename View, typename Import>
bool TryImport(const fs::path &path, char type, int version, const Body &body,
               const ModelOptions &options, Import import,
               std::vector<View> *views, std::string *reason) {
  try {
    const std::string bytes = ReadFileToString(path);
    BinaryReader reader(bytes, path);
    int n_points = 0;
    ReadHeader(reader, type, version, options, &n_points);
    ReadBody(reader, body);
    import(reader, n_points);
    return true;
  } catch (const Mismatch &mismatch) {
    *reason = mismatch.reason;
  } catch (const Error &error) {
    *reason = error.reason();
  }
  views->clear();
  return false;
}

}  // namespace

bool LooksLikeM3TModel(const fs::path &path, char type) {
  std::ifstream in(path, std::ios::binary);
  char first = 0;
  int32_t version = 0;
  if (!in.read(&first, 1) ||
      !in.read(reinterpret_cast<char *>(&version), sizeof(version)))
    return false;
  return first == type && version == (type == 'r' ? kM3TRegionModelVersion
                                                  : kM3TDepthModelVersion);
}

bool ImportM3TRegionModel(const fs::path &path, const Body &body,
                          const RegionModel::RelatedBodies &related,
                          const ModelOptions &options, float offset_quantum,
                          std::vector<RegionModel::View> *views,
                          std::string *reason) {
  return TryImport(
      path, 'r', kM3TRegionModelVersion, body, options,
      [&](BinaryReader &reader, int n_points) {
        const uint64_t total = reader.Read<uint64_t>();
        const size_t expected = related.fixed_bodies.size() +
                                related.fixed_same_region_bodies.size() +
                                related.movable_bodies.size() +
                                related.movable_same_region_bodies.size();
        if (total != expected)
          throw Mismatch{"the file has " + std::to_string(total) +
                         " related bodies, the configuration " +
                         std::to_string(expected)};
        ReadBodies(reader, related.fixed_bodies, "fixed_bodies");
        ReadBodies(reader, related.fixed_same_region_bodies,
                   "fixed_same_region_bodies");
        ReadBodies(reader, related.movable_bodies, "movable_bodies");
        ReadBodies(reader, related.movable_same_region_bodies,
                   "movable_same_region_bodies");
        ReadViews(
            reader, n_points, options, offset_quantum, 8 + kM3TMaxDepthOffsets,
            [](const float *v) {
              RegionModel::DataPoint point;
              point.center_f_body = {v[0], v[1], v[2]};
              point.normal_f_body = {v[3], v[4], v[5]};
              point.foreground_distance = v[6];
              point.background_distance = v[7];
              return point;
            },
            &RegionModel::View::contour_length, views);
      },
      views, reason);
}

bool ImportM3TDepthModel(const fs::path &path, const Body &body,
                         const std::vector<const Body *> &occlusion_bodies,
                         const ModelOptions &options, float offset_quantum,
                         std::vector<DepthModel::View> *views,
                         std::string *reason) {
  return TryImport(
      path, 'd', kM3TDepthModelVersion, body, options,
      [&](BinaryReader &reader, int n_points) {
        ReadBodies(reader, occlusion_bodies, "occlusion_bodies");
        ReadViews(
            reader, n_points, options, offset_quantum, 6 + kM3TMaxDepthOffsets,
            [](const float *v) {
              return DepthModel::DataPoint{{v[0], v[1], v[2]},
                                           {v[3], v[4], v[5]}};
            },
            &DepthModel::View::surface_area, views);
      },
      views, reason);
}

}  // namespace kinetrack::internal
