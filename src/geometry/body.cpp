// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>

#include <atomic>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace kinetrack {
namespace {

uint8_t NextAutomaticBodyId() {
  static std::atomic<unsigned> counter{0};
  return static_cast<uint8_t>(counter.fetch_add(1) % 255u + 1u);
}

std::string Metres(float value) {
  std::ostringstream out;
  out << std::setprecision(3) << value << " m";
  return out.str();
}

}  // namespace

void Body::Options::Validate() const {
  if (geometry_path.empty())
    throw Error(
        "geometry_path is empty; give the mesh file (OBJ, PLY, STL, glTF, ... or INFER_FROM_NAME)", {},
        "geometry_path");
  if (!(std::isfinite(geometry_unit_in_meter) && geometry_unit_in_meter > 0.0f))
    throw Error(
        "must be a positive number of metres per mesh unit (1 for metres, "
        "0.001 for millimetres), got " +
            std::to_string(geometry_unit_in_meter),
        {}, "geometry_unit_in_meter");
  if (!IsRigid(geometry2body_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "geometry2body_pose");
  if (!IsRigid(body2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "body2world_pose");
  if (body_id < 0 || body_id > 255)
    throw Error("must be in 1..255 (or 0 to assign one automatically), got " +
                    std::to_string(body_id),
                {}, "body_id");
  if (region_id < 0 || region_id > 255)
    throw Error("must be in 1..255 (or 0 to use the body id), got " +
                    std::to_string(region_id),
                {}, "region_id");
}

Body::Body(std::string name, const Options &options, bool load_textures)
    : name_(std::move(name)), options_(options) {
  options_.Validate();
  MeshReadOptions read_options;
  read_options.load_textures = load_textures;
  mesh_ = ReadMesh(options_.geometry_path, read_options);
  if (!options_.geometry_counterclockwise) mesh_.FlipWinding();
  if (options_.geometry_unit_in_meter != 1.0f)
    mesh_.Scale(options_.geometry_unit_in_meter);

  body_id_ = options_.body_id > 0 ? static_cast<uint8_t>(options_.body_id)
                                  : NextAutomaticBodyId();
  region_id_ = options_.region_id > 0 ? static_cast<uint8_t>(options_.region_id)
                                      : body_id_;
  set_body2world_pose(options_.body2world_pose);

  float max_radius = 0.0f;
  for (const auto &vertex : mesh_.vertices)
    max_radius =
        std::max(max_radius, (options_.geometry2body_pose * vertex).norm());
  maximum_body_diameter_ = 2.0f * max_radius;

  // Wrong units are the most common cause of 'no valid contour': say so early.
  const Eigen::Vector3f extent = mesh_.Bounds().sizes();
  const float largest_extent = extent.maxCoeff();
  const float file_extent = largest_extent / options_.geometry_unit_in_meter;
  if (largest_extent > 5.0f) {
    std::ostringstream hint;
    if (file_extent > 50.0f && file_extent < 5000.0f)
      hint << "; if the mesh is in millimetres, set geometry_unit_in_meter: "
              "0.001";
    else if (file_extent > 5.0f && file_extent <= 50.0f)
      hint
          << "; if the mesh is in centimetres, set geometry_unit_in_meter: 0.01";
    KINETRACK_LOG(kWarning)
        << "body '" << name_ << "': mesh " << options_.geometry_path.string()
        << " is " << Metres(largest_extent)
        << " across with geometry_unit_in_meter "
        << options_.geometry_unit_in_meter
        << ", which is large for a tracked object" << hint.str();
  } else if (largest_extent < 0.005f) {
    KINETRACK_LOG(kWarning)
        << "body '" << name_ << "': mesh " << options_.geometry_path.string()
        << " is only " << Metres(largest_extent)
        << " across with geometry_unit_in_meter "
        << options_.geometry_unit_in_meter
        << "; check the unit (1 for metres, 0.001 for millimetres)";
  }
  if (maximum_body_diameter_ > 4.0f * extent.norm() + 1e-6f)
    KINETRACK_LOG(kInfo)
        << "body '" << name_ << "': the body origin lies far outside the mesh ("
        << Metres(maximum_body_diameter_ / 2.0f)
        << " from the farthest vertex); rotations are about that origin";

  Hasher hasher;
  hasher.AddVector(mesh_.vertices);
  hasher.AddVector(mesh_.triangles);
  hasher.Add(options_.geometry_unit_in_meter);
  hasher.Add(options_.geometry_counterclockwise);
  const Eigen::Matrix4f geometry2body = options_.geometry2body_pose.matrix();
  hasher.Add(geometry2body);
  geometry_hash_ = hasher.digest();
}

std::unique_ptr<Body> Body::FromMetafile(const std::string &name,
                                         const std::filesystem::path &path,
                                         bool load_textures) {
  const Options options = ReadOptionsFromMetafile<Options>(path, name);
  try {
    return std::make_unique<Body>(name, options, load_textures);
  } catch (const Error &error) {
    if (error.file().empty()) throw error.WithFile(path);
    throw;
  }
}

void Body::set_body_id(uint8_t id) {
  KINETRACK_CHECK(id != 0, "body id 0 is reserved for the background");
  body_id_ = id;
}

void Body::set_region_id(uint8_t id) {
  KINETRACK_CHECK(id != 0, "region id 0 is reserved for the background");
  region_id_ = id;
}

void Body::set_body2world_pose(const Transform3fA &body2world_pose) {
  body2world_pose_ = body2world_pose;
  world2body_pose_ = body2world_pose.inverse();
}

void Body::set_world2body_pose(const Transform3fA &world2body_pose) {
  world2body_pose_ = world2body_pose;
  body2world_pose_ = world2body_pose.inverse();
}

}  // namespace kinetrack
