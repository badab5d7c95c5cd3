// SPDX-License-Identifier: MIT
// A rigid body: its mesh, its pose in the world and its ids.
#ifndef KINETRACK_GEOMETRY_BODY_H_
#define KINETRACK_GEOMETRY_BODY_H_

#include <kinetrack/core/types.h>
#include <kinetrack/io/mesh.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace kinetrack {

class Body {
 public:
  /// Metafile keys are the field names (M3T's Body metafile).
  struct Options {
    /// Mesh file: OBJ or PLY (kinetrack's own readers), or STL, glTF/GLB,
    /// DAE, OFF, ... through Assimp (ReadMesh); INFER_FROM_NAME gives
    /// `<metafile dir>/<name>.obj`.
    std::filesystem::path geometry_path;
    /// Length of one mesh unit in metres (0.001 for a mesh in millimetres).
    float geometry_unit_in_meter = 1.0f;
    /// True if front faces are counterclockwise (the OBJ convention).
    bool geometry_counterclockwise = true;
    /// Cull back faces when rendering (off for open or single-sided meshes).
    bool geometry_enable_culling = true;
    /// Pose of the mesh's frame in the body frame.
    Transform3fA geometry2body_pose = Transform3fA::Identity();
    /// Id in body-id silhouettes, 1..255; 0 assigns the next free one.
    int body_id = 0;
    /// Id in region-id silhouettes, 1..255; 0 uses the body id.
    int region_id = 0;
    /// Initial pose of the body in the world frame (kinetrack extension).
    Transform3fA body2world_pose = Transform3fA::Identity();

    /// Throws Error naming the key of the first invalid value.
    void Validate() const;

    template <typename Visitor>
    void Visit(Visitor &v) {
      v.InferablePath("geometry_path", &geometry_path, ".obj", true);
      v.Optional("geometry_unit_in_meter", &geometry_unit_in_meter);
      v.Optional("geometry_counterclockwise", &geometry_counterclockwise);
      v.Optional("geometry_enable_culling", &geometry_enable_culling);
      v.Optional("geometry2body_pose", &geometry2body_pose);
      v.Optional("body_id", &body_id);
      v.Optional("region_id", &region_id);
      v.Optional("body2world_pose", &body2world_pose);
    }
  };

  /// Loads and checks the mesh. Throws Error naming the file on bad input.
  /// `load_textures` also decodes the diffuse textures (textured rendering).
  Body(std::string name, const Options &options, bool load_textures = false);
  static std::unique_ptr<Body> FromMetafile(const std::string &name,
                                            const std::filesystem::path &path,
                                            bool load_textures = false);

  Body(const Body &) = delete;
  Body &operator=(const Body &) = delete;

  const std::string &name() const { return name_; }
  const Options &options() const { return options_; }
  /// Mesh in the geometry frame, in metres, counterclockwise front faces.
  const Mesh &mesh() const { return mesh_; }

  uint8_t body_id() const { return body_id_; }
  uint8_t region_id() const { return region_id_; }
  uint8_t id(IDType type) const {
    return type == IDType::kBody ? body_id_ : region_id_;
  }
  void set_body_id(uint8_t id);
  void set_region_id(uint8_t id);

  const Transform3fA &body2world_pose() const { return body2world_pose_; }
  const Transform3fA &world2body_pose() const { return world2body_pose_; }
  Transform3fA geometry2world_pose() const {
    return body2world_pose_ * options_.geometry2body_pose;
  }
  void set_body2world_pose(const Transform3fA &body2world_pose);
  void set_world2body_pose(const Transform3fA &world2body_pose);

  /// Twice the largest distance of a vertex from the body origin, in metres.
  float maximum_body_diameter() const { return maximum_body_diameter_; }
  /// Hash of everything that shapes the body's geometry: vertices, faces,
  /// unit, winding and geometry2body_pose. Model caches are keyed on it.
  uint64_t geometry_hash() const { return geometry_hash_; }

 private:
  std::string name_;
  Options options_;
  Mesh mesh_;
  uint8_t body_id_ = 0;
  uint8_t region_id_ = 0;
  Transform3fA body2world_pose_ = Transform3fA::Identity();
  Transform3fA world2body_pose_ = Transform3fA::Identity();
  float maximum_body_diameter_ = 0.0f;
  uint64_t geometry_hash_ = 0;
};

}  // namespace kinetrack

#endif  // KINETRACK_GEOMETRY_BODY_H_
