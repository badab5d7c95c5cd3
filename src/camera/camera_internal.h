// SPDX-License-Identifier: MIT
// Private helpers shared by the camera classes.
#ifndef KINETRACK_SRC_CAMERA_CAMERA_INTERNAL_H_
#define KINETRACK_SRC_CAMERA_CAMERA_INTERNAL_H_

#include <kinetrack/core/error.h>
#include <kinetrack/io/metafile.h>

#include <filesystem>
#include <memory>
#include <string>

namespace kinetrack::internal {

/// Reads Camera::Options from a metafile and builds the camera; errors of
/// the options name the metafile, errors of images keep naming the image.
template <typename Camera>
std::unique_ptr<Camera> CameraFromMetafile(const std::string &name,
                                           const std::filesystem::path &path) {
  const auto options =
      ReadOptionsFromMetafile<typename Camera::Options>(path, name);
  try {
    return std::make_unique<Camera>(name, options);
  } catch (const Error &error) {
    throw error.WithFile(path);
  }
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_CAMERA_CAMERA_INTERNAL_H_
