// SPDX-License-Identifier: MIT
// Triangle meshes and reading them from any common format: OBJ (with MTL
// materials) and PLY through kinetrack's own readers, STL, glTF/GLB, DAE,
// OFF, 3DS, FBX and the other formats Assimp reads.
#ifndef KINETRACK_IO_MESH_H_
#define KINETRACK_IO_MESH_H_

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
  /// Per vertex RGB in [0, 1] (PLY, OFF, glTF, DAE colours); empty if the
  /// file has none. Used for shading where a triangle has no texture.
  std::vector<Eigen::Vector3f> vertex_colors;

  /// Recomputes vertex_normals, face_normals and face_offsets.
  void ComputeNormals();
  /// Reverses the winding of every triangle (clockwise files).
  void FlipWinding();
  /// Multiplies every vertex by `factor`.
  void Scale(float factor);
  Eigen::AlignedBox3f Bounds() const;
};


struct MeshReadOptions {
  /// Decode the diffuse textures the file names or embeds (needed only for
  /// textured rendering, e.g. synthetic sequences).
  bool load_textures = false;
};

/// Reads a mesh in any supported format, chosen by the file's extension
/// (case-insensitive): .obj through ReadObjMesh, .ply through ReadPlyMesh,
/// every other through ReadAssimpMesh. Polygons are triangulated, node
/// transforms applied, points and lines dropped. Throws Error naming the file
/// if it cannot be read, has no triangles, holds non-finite values, or if its
/// format is not supported by this build (the message lists the supported
/// extensions).
Mesh ReadMesh(const std::filesystem::path &path,
              const MeshReadOptions &options = {});

/// Reads any format Assimp supports except PLY (STL, glTF/GLB, DAE, OFF,
/// 3DS, FBX, OBJ, ...; PLY content is refused: ReadPlyMesh reads it, as
/// Assimp's PLY reader hangs and crashes on malformed files). Vertices are
/// merged by position, texture coordinates and colour; normals in the file are
/// ignored (Mesh::ComputeNormals recomputes them from the triangles, as for
/// OBJ). Embedded textures (GLB) are decoded. Throws Error if kinetrack was
/// built without Assimp.
Mesh ReadAssimpMesh(const std::filesystem::path &path,
                    const MeshReadOptions &options = {});

/// Writes `mesh` as a binary little-endian PLY (BOP's model format) with its
/// vertices multiplied by `scale` (1000: metres to millimetres) and its
/// vertex colours, if any. Throws Error if the file cannot be written.
void WritePlyMesh(const Mesh &mesh, const std::filesystem::path &path,
                  float scale = 1.0f);

/// Writes `mesh` as a binary STL (a triangle soup with face normals) with its
/// vertices multiplied by `scale`.
void WriteStlMesh(const Mesh &mesh, const std::filesystem::path &path,
                  float scale = 1.0f);

/// Whether this build reads meshes through Assimp.
bool HaveAssimp();

/// The extensions ReadMesh accepts, lower case with the dot (".obj", ...).
std::vector<std::string> ReadableMeshExtensions();

}  // namespace kinetrack

#endif  // KINETRACK_IO_MESH_H_
