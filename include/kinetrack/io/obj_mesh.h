// SPDX-License-Identifier: MIT
// Wavefront OBJ files (with MTL materials): kinetrack's own reader and writer.
#ifndef KINETRACK_IO_OBJ_MESH_H_
#define KINETRACK_IO_OBJ_MESH_H_

#include <kinetrack/io/mesh.h>

#include <filesystem>

namespace kinetrack {

using ObjReadOptions = MeshReadOptions;

/// Reads an OBJ file; polygons are triangulated. Throws Error naming the file
/// if it cannot be read, has no faces, or holds non-finite or out-of-range
/// values. Missing MTL files or textures are warnings.
Mesh ReadObjMesh(const std::filesystem::path &path,
                 const ObjReadOptions &options = {});

/// Writes vertices, texture coordinates and faces; materials, if any, to
/// `<stem>.mtl`, with their diffuse textures copied next to `path`.
void WriteObjMesh(const Mesh &mesh, const std::filesystem::path &path);

}  // namespace kinetrack

#endif  // KINETRACK_IO_OBJ_MESH_H_
