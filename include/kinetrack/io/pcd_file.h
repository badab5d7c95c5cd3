// SPDX-License-Identifier: MIT
// Organized point clouds in PCL's PCD format (versions 0.6 and 0.7; DATA
// ascii, binary and binary_compressed), as the Choi dataset ships its
// frames: a colour image and a depth image from the cloud's rgb and z.
#ifndef KINETRACK_IO_PCD_FILE_H_
#define KINETRACK_IO_PCD_FILE_H_

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>

namespace kinetrack {

/// An organized cloud as images: `color` 8-bit BGR (black where the cloud
/// has no colour), `depth` 32-bit float z in the cloud's units (metres for
/// a Kinect's), 0 where a point is missing (NaN or infinite).
struct OrganizedCloudImages {
  cv::Mat color;
  cv::Mat depth;
};

/// Reads an organized PCD file (HEIGHT > 1, WIDTH x HEIGHT points; fields x,
/// y, z and rgb or rgba, any others skipped). Throws Error naming the file
/// and what is wrong (a missing header key, an unorganized cloud, fields
/// of unknown type, data shorter than the header says, corrupt
/// compression).
OrganizedCloudImages ReadOrganizedPcd(const std::filesystem::path &path);

/// Writes `images` as an organized PCD file (fields x y z rgb, x and y from
/// `f_u`, `f_v`, `pp_x`, `pp_y` of a pinhole camera, points without depth
/// NaN) with DATA `data` ("ascii", "binary" or "binary_compressed"; the
/// compressed form stores the bytes as literals, which any reader reads).
/// Throws Error.
void WriteOrganizedPcd(const std::filesystem::path &path,
                       const OrganizedCloudImages &images, float f_u, float f_v,
                       float pp_x, float pp_y,
                       const std::string &data = "binary");

}  // namespace kinetrack

#endif  // KINETRACK_IO_PCD_FILE_H_
