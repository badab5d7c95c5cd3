// SPDX-License-Identifier: MIT
// Pinhole camera intrinsics with M3T's field names (the YAML keys).
#ifndef KINETRACK_CORE_INTRINSICS_H_
#define KINETRACK_CORE_INTRINSICS_H_

#include <kinetrack/core/types.h>

#include <string>

namespace kinetrack {

/// Pixel coordinates follow OpenCV: x right, y down, integer coordinates at
/// pixel centres. The camera frame is x right, y down, z forward.
struct Intrinsics {
  float f_u = 0.0f;   ///< focal length along x, in pixels
  float f_v = 0.0f;   ///< focal length along y, in pixels
  float pp_x = 0.0f;  ///< principal point x, in pixels
  float pp_y = 0.0f;  ///< principal point y, in pixels
  int width = 0;      ///< image width, in pixels
  int height = 0;     ///< image height, in pixels

  /// Throws kinetrack::Error (key "intrinsics") if any value is degenerate.
  void Validate() const;

  Eigen::Vector2f Project(const Eigen::Vector3f &point_in_camera) const {
    return {point_in_camera.x() * f_u / point_in_camera.z() + pp_x,
            point_in_camera.y() * f_v / point_in_camera.z() + pp_y};
  }
  /// The camera-frame point at depth `depth` seen at pixel (u, v).
  Eigen::Vector3f Unproject(float u, float v, float depth) const {
    return {(u - pp_x) * depth / f_u, (v - pp_y) * depth / f_v, depth};
  }
  bool operator==(const Intrinsics &other) const;
  bool operator!=(const Intrinsics &other) const { return !(*this == other); }
  std::string ToString() const;
};

}  // namespace kinetrack

#endif  // KINETRACK_CORE_INTRINSICS_H_
