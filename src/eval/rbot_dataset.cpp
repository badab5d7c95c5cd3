// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "dataset_internal.h"

namespace fs = std::filesystem;

namespace kinetrack {

Intrinsics RbotIntrinsics() {
  Intrinsics intrinsics;
  intrinsics.f_u = 650.048f;
  intrinsics.f_v = 647.183f;
  intrinsics.pp_x = 324.328f;
  intrinsics.pp_y = 257.323f;
  intrinsics.width = 640;
  intrinsics.height = 512;
  return intrinsics;
}

std::vector<Transform3fA> ReadRbotPoses(const fs::path &path) {
  // A header line, then r11 .. r33 tx ty tz per frame, translation in mm.
  const std::vector<std::array<float, 12>> rows =
      internal::ReadTwelveNumberLines(path, 1, "r11 .. r33 tx ty tz");
  std::vector<Transform3fA> poses;
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::array<float, 12> &v = rows[i];
    Eigen::Matrix3f rotation;
    for (int k = 0; k < 9; ++k) rotation(k / 3, k % 3) = v[k];
    Transform3fA pose = Transform3fA::Identity();
    pose.linear() = internal::CheckedRotation(
        rotation, path, "the rotation of pose " + std::to_string(i + 1));
    pose.translation() << v[9] * 0.001f, v[10] * 0.001f, v[11] * 0.001f;
    poses.push_back(pose);
  }
  return poses;
}

void WriteRbotPoses(const fs::path &path,
                    const std::vector<Transform3fA> &body2camera_poses) {
  std::ostringstream out;
  out << "r11\tr12\tr13\tr21\tr22\tr23\tr31\tr32\tr33\ttx\tty\ttz\n";
  char buffer[64];
  for (const Transform3fA &pose : body2camera_poses) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        std::snprintf(buffer, sizeof(buffer), "%.9g\t", pose.linear()(r, c));
        out << buffer;
      }
    for (int k = 0; k < 3; ++k) {
      std::snprintf(buffer, sizeof(buffer), "%.6f%s",
                    1000.0 * pose.translation()[k], k < 2 ? "\t" : "\n");
      out << buffer;
    }
  }
  WriteFileAtomically(path, out.str());
}

namespace {

constexpr const char *kInfoFile = "dataset.yaml";

template <typename Visitor>
void VisitInfo(Visitor &v, RbotDatasetInfo *info, std::string *occluder) {
  v.Required("objects", &info->objects);
  v.Required("n_frames", &info->n_frames);
  v.Optional("geometry_unit_in_meter", &info->geometry_unit_in_meter);
  v.Optional("occluder_path", occluder);
  v.Optional("depth_scale", &info->depth_scale);
  v.Optional("intrinsics", &info->intrinsics);
}

std::string FrameName(const std::string &variant, int index) {
  char digits[16];
  std::snprintf(digits, sizeof(digits), "%04d", index);
  return variant + digits + ".png";
}

}  // namespace

void WriteRbotDatasetInfo(const fs::path &root, const RbotDatasetInfo &info) {
  RbotDatasetInfo copy = info;
  std::string occluder = info.occluder_path.generic_string();
  MetafileWriter writer(root / kInfoFile);
  VisitInfo(writer, &copy, &occluder);
  writer.Close();
}

RbotDataset::RbotDataset(fs::path root) : root_(std::move(root)) {
  if (!fs::is_directory(root_))
    throw Error("the dataset folder does not exist", root_);
  if (fs::exists(root_ / kInfoFile)) {
    MetafileReader reader(root_ / kInfoFile);
    std::string occluder = info_.occluder_path.generic_string();
    VisitInfo(reader, &info_, &occluder);
    reader.Finish();
    info_.occluder_path = occluder;
    if (info_.n_frames < 2)
      throw Error("at least 2 frames expected", root_ / kInfoFile, "n_frames");
  } else {
    // The real RBOT dataset: every folder with frames/ and a mesh.
    for (const auto &entry : fs::directory_iterator(root_)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && fs::is_directory(entry.path() / "frames") &&
          fs::exists(entry.path() / (name + ".obj")))
        info_.objects.push_back(name);
    }
    std::sort(info_.objects.begin(), info_.objects.end());
    if (fs::exists(root_ / "camera_calibration.txt")) {
      // RBOT's calibration file: a header line, then fx fy cx cy (and
      // distortion coefficients, which the dataset's frames do not need).
      const fs::path file = root_ / "camera_calibration.txt";
      std::ifstream in(file);
      std::string header;
      std::getline(in, header);
      float fx, fy, cx, cy;
      if (!(in >> fx >> fy >> cx >> cy) || !(fx > 0.0f) || !(fy > 0.0f) ||
          !std::isfinite(cx) || !std::isfinite(cy))
        throw Error("expected a header line, then fx fy cx cy (> 0)", file);
      info_.intrinsics.f_u = fx;
      info_.intrinsics.f_v = fy;
      info_.intrinsics.pp_x = cx;
      info_.intrinsics.pp_y = cy;
    }
    // RBOT's frames were rendered with OpenGL, whose pixel (i, j) spans
    // [i, i + 1) x [j, j + 1): its principal point is in pixel-corner
    // coordinates. kinetrack (as OpenCV) puts pixel centres at integers, so
    // the same camera has its principal point half a pixel lower, as M3T's
    // RBOT evaluator sets it (docs/eval.md, "RBOT's principal point").
    info_.intrinsics.pp_x -= kRbotPixelCornerOffset;
    info_.intrinsics.pp_y -= kRbotPixelCornerOffset;
  }
  if (info_.objects.empty())
    throw Error(
        "no RBOT-style sequence found (expected <object>/frames/ and "
        "<object>/<object>.obj, or dataset.yaml)",
        root_);
}

fs::path RbotDataset::MeshPath(const std::string &object) const {
  return root_ / object / (object + ".obj");
}

fs::path RbotDataset::OccluderPath() const {
  return root_ / info_.occluder_path;
}

fs::path RbotDataset::FramePath(const std::string &object,
                                const std::string &variant, int index) const {
  return root_ / object / "frames" / FrameName(variant, index);
}

fs::path RbotDataset::DepthPath(const std::string &object,
                                const std::string &variant, int index) const {
  return root_ / object / "depth" / FrameName(variant, index);
}

bool RbotDataset::HasDepth(const std::string &object,
                           const std::string &variant) const {
  return fs::exists(DepthPath(object, variant, 0));
}

std::vector<Transform3fA> RbotDataset::ReadFirstPoses(
    const std::string &object) const {
  const fs::path own = root_ / object / "poses_first.txt";
  return ReadRbotPoses(fs::exists(own) ? own : root_ / "poses_first.txt");
}

std::vector<Transform3fA> RbotDataset::ReadSecondPoses(
    const std::string &object) const {
  const fs::path own = root_ / object / "poses_second.txt";
  return ReadRbotPoses(fs::exists(own) ? own : root_ / "poses_second.txt");
}

int RbotDataset::CountFrames(const std::string &object,
                             const std::string &variant) const {
  const int limit = std::min<int>(
      info_.n_frames, static_cast<int>(ReadFirstPoses(object).size()));
  int n = 0;
  while (n < limit && fs::exists(FramePath(object, variant, n))) ++n;
  return n;
}

std::vector<std::string> RbotDataset::variants() const {
  return {kRbotVariants.begin(), kRbotVariants.end()};
}

// Every object in every variant; a variant missing on disk is an error
// (CheckSequence), not a sequence left out.
bool RbotDataset::HasSequence(const std::string &object,
                              const std::string &) const {
  return std::find(info_.objects.begin(), info_.objects.end(), object) !=
         info_.objects.end();
}

void RbotDataset::CheckSequence(const std::string &object,
                                const std::string &variant,
                                int max_frames) const {
  const size_t n_poses = ReadFirstPoses(object).size();
  const int n = CountFrames(object, variant);
  if (n < 2)
    throw Error("sequence " + object + "/" + variant +
                    " has no frames to track (variant missing?)",
                FramePath(object, variant, n));
  if (static_cast<int>(n_poses) == n && n < info_.n_frames &&
      fs::exists(FramePath(object, variant, n)))
    throw Error("the ground truth holds " + std::to_string(n_poses) +
                    " poses, fewer than the frames of " + object + "/" +
                    variant,
                fs::exists(root_ / object / "poses_first.txt")
                    ? root_ / object / "poses_first.txt"
                    : root_ / "poses_first.txt");
  if (fs::exists(FramePath(object, variant, n + 1)))
    throw Error("frame " + std::to_string(n) + " of " + object + "/" + variant +
                    " is missing in the middle of the sequence",
                FramePath(object, variant, n));
  // A sequence that ends early (an interrupted kinetrack synth, a copy cut
  // short) would be scored on fewer frames without a word.
  const int expected = std::min(info_.n_frames, static_cast<int>(n_poses));
  const bool limited = max_frames > 0 && n >= max_frames;
  if (n < expected && !limited)
    throw Error("sequence " + object + "/" + variant + " ends after " +
                    std::to_string(n) + " of " + std::to_string(expected) +
                    " frames (frame " + std::to_string(n) +
                    " is missing); if kinetrack synth was interrupted, run "
                    "the same command again to finish the dataset, or "
                    "evaluate fewer frames with --frames",
                FramePath(object, variant, n));
}

}  // namespace kinetrack
