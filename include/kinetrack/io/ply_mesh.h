// SPDX-License-Identifier: MIT
// Stanford PLY files (ASCII and binary, either byte order): kinetrack's own
// reader. BOP's, M3T's and most scanners' models are PLY.
#ifndef KINETRACK_IO_PLY_MESH_H_
#define KINETRACK_IO_PLY_MESH_H_

#include <kinetrack/io/mesh.h>

#include <filesystem>

namespace kinetrack {

/// Reads a PLY file: the `vertex` element's x, y, z, its colours (red,
/// green, blue or diffuse_red, ...; integer types scaled to [0, 1]) and
/// texture coordinates (u/v, s/t, texture_u/texture_v), and the `face`
/// element's `vertex_indices` (or `vertex_index`) lists, fanned into
/// triangles, with their `texcoord` lists where given; other elements and
/// properties are skipped. A `comment TextureFile <image>` line names the
/// texture (as MeshLab and BOP write it). Vertices are merged by position
/// and normals recomputed from the triangles, as for every format. Throws
/// Error naming the file and the header line, element or value at fault
/// for a malformed header, counts the file cannot hold, a body that ends
/// early or holds non-numbers, non-finite values or out-of-range indices,
/// or a mesh without triangles.
Mesh ReadPlyMesh(const std::filesystem::path &path,
                 const MeshReadOptions &options = {});

}  // namespace kinetrack

#endif  // KINETRACK_IO_PLY_MESH_H_
