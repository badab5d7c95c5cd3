// SPDX-License-Identifier: MIT
// A small reader for ViSP's .cao CAD models (points and polygon faces,
// with load() includes), to use the real RGB-D sequences of the Debian
// package visp-images-data.
#ifndef KINETRACK_TESTS_SUPPORT_CAO_MESH_H_
#define KINETRACK_TESTS_SUPPORT_CAO_MESH_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/types.h>
#include <kinetrack/io/obj_mesh.h>

#include <filesystem>
#include <opencv2/core/mat.hpp>

namespace kinetrack::testing {

/// Polygons are triangulated by ear clipping. Lines, cylinders and circles
/// are skipped. Throws Error on malformed files.
Mesh ReadCaoMesh(const std::filesystem::path &path);

/// The RGB-D sequence mbt-depth/castel of visp-images-data (a model castle
/// filmed with an Intel SR300; colour image_NNNN.pgm and depth
/// depth_image_NNNN.bin, not registered to each other). Depth frames are a
/// little-endian uint32 height and width, then height x width little-endian
/// uint16 values in units of kCastelDepthScale (0 = no measurement). The
/// intrinsics are in chateau.xml and chateau_depth.xml (px, py, u0, v0), the
/// initial colour-camera pose of the castle in chateau.0.pos (translation,
/// then axis-angle theta-u), the colour-to-depth transformation in
/// depth_M_color.txt.
inline const std::filesystem::path kCastel =
    "/usr/share/visp-images-data/ViSP-images/mbt-depth/castel";
inline constexpr float kCastelDepthScale = 0.000124987f;
Intrinsics CastelColorIntrinsics();
Intrinsics CastelDepthIntrinsics();
cv::Mat ReadVispDepth(const std::filesystem::path &path);
/// A 4x4 matrix written as 16 numbers, row by row.
Eigen::Matrix4f ReadMatrix(const std::filesystem::path &path);
/// chateau.0.pos: the castle's pose in the colour camera.
Transform3fA CastelStartPose();

}  // namespace kinetrack::testing

#endif  // KINETRACK_TESTS_SUPPORT_CAO_MESH_H_
