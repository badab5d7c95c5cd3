// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as an image file (the first byte picks the
// extension: png, jpg, tif, pgm, or pcd, a point cloud read into images as
// the Choi dataset's frames are), read as the cameras, the evaluators and
// the dataset readers read frames. Reading must succeed or throw
// kinetrack::Error; a crash, abort, hang or sanitizer report is a bug.
#include <kinetrack/core/error.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/pcd_file.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "stable_temp_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  static const char *kExtensions[] = {".png", ".jpg", ".tif", ".pgm", ".pcd"};
  static const std::string stem =
      kinetrack_fuzz::StableTempPath("kinetrack_image_fuzz").string();
  const int kind = data[0] % 5;
  const std::string path = stem + kExtensions[kind];
  kinetrack::WriteFileAtomically(
      path, std::string(reinterpret_cast<const char *>(data + 1), size - 1));
  try {
    if (kind == 4) {  // a point cloud, as the Choi dataset's frames
      const kinetrack::OrganizedCloudImages cloud =
          kinetrack::ReadOrganizedPcd(path);
      if (cloud.color.size() != cloud.depth.size()) __builtin_trap();
      return 0;
    }
    cv::Mat image = kinetrack::ReadImage(path);
    std::vector<unsigned char> bytes;
    kinetrack::ReadImageInto(path, &image, &bytes);
  } catch (const kinetrack::Error &) {
  }
  return 0;
}
