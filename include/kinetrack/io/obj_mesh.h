// SPDX-License-Identifier: MIT
// Triangle meshes read from Wavefront OBJ files (with MTL materials).
#ifndef KINETRACK_IO_OBJ_MESH_H_
#define KINETRACK_IO_OBJ_MESH_H_

#include <kinetrack/core/types.h>

#include <array>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

struct Material {
  std::string name;
  Eigen::Vector3f diffuse_color{0.8f, 0.8f, 0.8f};  ///< RGB in [0, 1]
  std::filesystem::path diffuse_texture_path;       ///< empty if none
  cv::Mat diffuse_texture;  ///< BGR, CV_8UC3; empty unless textures were loaded
};

/// An indexed triangle mesh in the units of its file.
struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<int, 3>> triangles;  ///< counterclockwise = front
  /// Area-weighted vertex normals, one per vertex.
  std::vector<Eigen::Vector3f> vertex_normals;
  /// Unit face normals (counterclockwise = outwards) and plane offsets
  /// (face_normals[i] . p = face_offsets[i] on triangle i), one per triangle.
  std::vector<Eigen::Vector3f> face_normals;
  std::vector<float> face_offsets;
  std::vector<Eigen::Vector2f> texcoords;
  /// Per triangle, indices into texcoords (-1 where the file gives none);
  /// empty if the file has no texture coordinates at all.
  std::vector<std::array<int, 3>> triangle_texcoords;
  /// Per triangle, index into materials or -1.
  std::vector<int> triangle_materials;
  std::vector<Material> materials;

  /// Recomputes vertex_normals, face_normals and face_offsets.
  void ComputeNormals();
  /// Reverses the winding of every triangle (clockwise files).
  void FlipWinding();
  /// Multiplies every vertex by `factor`.
  void Scale(float factor);
  Eigen::AlignedBox3f Bounds() const;
};

struct ObjReadOptions {
  /// Decode the diffuse textures named by the MTL file (needed only for
  /// textured rendering, e.g. synthetic sequences).
  bool load_textures = false;
};

/// Reads an OBJ file; polygons are triangulated. Throws Error naming the file
/// if it cannot be read, has no faces, or holds non-finite or out-of-range
/// values. Missing MTL files or textures are warnings.
Mesh ReadObjMesh(const std::filesystem::path &path,
                 const ObjReadOptions &options = {});

/// Writes vertices, texture coordinates and faces; materials, if any, to
/// <stem>.mtl, with their diffuse textures copied next to `path`.
void WriteObjMesh(const Mesh &mesh, const std::filesystem::path &path);

}  // namespace kinetrack

#endif  // KINETRACK_IO_OBJ_MESH_H_
