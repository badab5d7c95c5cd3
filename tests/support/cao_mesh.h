// SPDX-License-Identifier: MIT
// A small reader for ViSP's .cao CAD models (points and polygon faces,
// with load() includes), to use the real RGB-D sequences of the Debian
// package visp-images-data.
#ifndef KINETRACK_TESTS_SUPPORT_CAO_MESH_H_
#define KINETRACK_TESTS_SUPPORT_CAO_MESH_H_

#include <kinetrack/io/obj_mesh.h>

#include <filesystem>

namespace kinetrack::testing {

/// Polygons are triangulated by ear clipping. Lines, cylinders and circles
/// are skipped. Throws Error on malformed files.
Mesh ReadCaoMesh(const std::filesystem::path &path);

}  // namespace kinetrack::testing

#endif  // KINETRACK_TESTS_SUPPORT_CAO_MESH_H_
