// SPDX-License-Identifier: MIT
// Shared by the mesh readers (not installed).
#ifndef KINETRACK_SRC_IO_MESH_INTERNAL_H_
#define KINETRACK_SRC_IO_MESH_INTERNAL_H_

#include <kinetrack/io/mesh.h>

namespace kinetrack::internal {

/// Merges vertices whose positions are equal bit for bit (the first colour
/// is kept), so that normals stay smooth across texture seams; texture
/// coordinates stay per triangle corner.
void MergeVerticesByPosition(Mesh *mesh);

/// Decodes material->diffuse_texture from its diffuse_texture_path; a
/// texture that cannot be read is a warning naming the mesh file, and the
/// material's colour is used instead.
void LoadDiffuseTexture(const std::filesystem::path &mesh_path,
                        Material *material);

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_IO_MESH_INTERNAL_H_
