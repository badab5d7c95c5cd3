// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as one of the datasets' text files. The first
// byte picks the reader:
//   0: an RBOT pose file (poses_first.txt: a header line, 12 numbers per
//      line, millimetres), ReadRbotPoses;
//   1: an OPT pose file (12 numbers per line, column by column, metres),
//      ReadOptPoses, and the same bytes as a Choi .motion file (row by
//      row), ReadChoiPoses;
//   2: RBOT's camera_calibration.txt, read by RbotDataset from a dataset
//      folder without dataset.yaml;
//   3: a camera calibration file (OpenCV's or ROS's YAML),
//      ReadCameraCalibration.
// Each must return what the rest of kinetrack relies on (rotations that are
// rotations, finite translations, positive focal lengths) or throw
// kinetrack::Error; a crash, abort, hang or sanitizer report is a bug.
#include <kinetrack/camera/calibration.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/eval/choi_dataset.h>
#include <kinetrack/eval/opt_dataset.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stable_temp_path.h"

namespace fs = std::filesystem;

namespace {

fs::path folder;

void CheckPoses(const std::vector<kinetrack::Transform3fA> &poses) {
  for (const kinetrack::Transform3fA &pose : poses) {
    const Eigen::Matrix3f rotation = pose.linear();
    if (!rotation.allFinite() || !pose.translation().allFinite())
      __builtin_trap();
    if ((rotation * rotation.transpose() - Eigen::Matrix3f::Identity())
                .cwiseAbs()
                .maxCoeff() > 1e-3f ||
        !(rotation.determinant() > 0.0f))
      __builtin_trap();
  }
}

void CheckIntrinsics(const kinetrack::Intrinsics &intrinsics) {
  if (!(intrinsics.f_u > 0.0f) || !(intrinsics.f_v > 0.0f) ||
      !std::isfinite(intrinsics.f_u) || !std::isfinite(intrinsics.f_v) ||
      !std::isfinite(intrinsics.pp_x) || !std::isfinite(intrinsics.pp_y))
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  kinetrack::SetLogLevel(kinetrack::LogLevel::kError);
  folder = kinetrack_fuzz::StableTempPath("kinetrack_pose_fuzz");
  std::error_code ignored;  // what an earlier run left
  fs::remove_all(folder, ignored);
  // An RBOT-style dataset folder whose calibration the input replaces.
  fs::create_directories(folder / "rbot" / "box" / "frames");
  kinetrack::WriteFileAtomically(folder / "rbot" / "box" / "box.obj",
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const int mode = data[0] % 4;
  const std::string bytes(reinterpret_cast<const char *>(data + 1), size - 1);
  try {
    switch (mode) {
      case 0: {
        const fs::path path = folder / "poses_first.txt";
        kinetrack::WriteFileAtomically(path, bytes);
        CheckPoses(kinetrack::ReadRbotPoses(path));
        break;
      }
      case 1: {
        const fs::path path = folder / "opt_poses.txt";
        kinetrack::WriteFileAtomically(path, bytes);
        // The same lines as a Choi .motion file (row by row); a file that
        // fails one order may pass the other.
        try {
          CheckPoses(kinetrack::ReadChoiPoses(path));
        } catch (const kinetrack::Error &) {
        }
        CheckPoses(kinetrack::ReadOptPoses(path));
        break;
      }
      case 2: {
        kinetrack::WriteFileAtomically(
            folder / "rbot" / "camera_calibration.txt", bytes);
        const kinetrack::RbotDataset dataset(folder / "rbot");
        CheckIntrinsics(dataset.info().intrinsics);
        break;
      }
      case 3: {
        const fs::path path = folder / "calibration.yaml";
        kinetrack::WriteFileAtomically(path, bytes);
        const kinetrack::CameraCalibration calibration =
            kinetrack::ReadCameraCalibration(path);
        CheckIntrinsics(calibration.intrinsics);
        for (double k : calibration.distortion_coefficients)
          if (!std::isfinite(k)) __builtin_trap();
        break;
      }
    }
  } catch (const kinetrack::Error &) {
  }
  return 0;
}
