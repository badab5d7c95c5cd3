// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/opt_dataset.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/io/obj_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "dataset_internal.h"

namespace fs = std::filesystem;

namespace kinetrack {

namespace {

constexpr const char *kInfoFile = "kinetrack_opt.yaml";

template <typename Visitor>
void VisitInfo(Visitor &v, OptDatasetInfo *info) {
  v.Optional("intrinsics", &info->intrinsics);
  v.Optional("depth2color_pose", &info->depth2color_pose);
  v.Optional("depth_scale", &info->depth_scale);
  v.Optional("geometry_unit_in_meter", &info->geometry_unit_in_meter);
}

std::string FrameName(int index) {
  char name[16];
  std::snprintf(name, sizeof(name), "%04d.png", index + 1);  // from 0001
  return name;
}

}  // namespace

OptDatasetInfo OptDatasetInfo::Opt() {
  OptDatasetInfo info;
  info.intrinsics.f_u = 1060.197f;
  info.intrinsics.f_v = 1060.273f;
  info.intrinsics.pp_x = 964.809f;
  info.intrinsics.pp_y = 560.952f;
  info.intrinsics.width = 1920;
  info.intrinsics.height = 1080;
  // The Kinect's depth camera in the colour camera's frame (OPT's
  // calibration, as M3T's evaluator states it).
  Eigen::Matrix4f m;
  m << 0.9999788893f, -0.0052817802f, 0.0037846718f, -0.0525133559f,
      0.0052971168f, 0.9999777534f, -0.0040537989f, 0.0006022050f,
      -0.0037631764f, 0.0040737612f, 0.9999846214f, -0.0003262078f, 0.0f, 0.0f,
      0.0f, 1.0f;
  info.depth2color_pose = PoseFromMatrix(m);
  info.depth2color_pose.linear() =
      Orthonormalize(Eigen::Matrix3f(info.depth2color_pose.linear()));
  return info;
}

std::vector<Transform3fA> ReadOptPoses(const fs::path &path) {
  return internal::ReadMatrixPoseLines(path, 0, false,
                                       "the 3x4 pose column by column");
}

OptDataset::OptDataset(fs::path root)
    : root_(std::move(root)), info_(OptDatasetInfo::Opt()) {
  if (!fs::is_directory(root_ / "Model3D") || !fs::is_directory(root_ / "3D"))
    throw Error(
        "not an OPT dataset (expected Model3D/<body>/<body>.obj and "
        "3D/<sequence>/color/)",
        root_);
  if (fs::exists(root_ / kInfoFile)) {
    MetafileReader reader(root_ / kInfoFile);
    VisitInfo(reader, &info_);
    reader.Finish();
    if (!(info_.depth_scale > 0.0f))
      throw Error("must be > 0", root_ / kInfoFile, "depth_scale");
    if (!(info_.geometry_unit_in_meter > 0.0f))
      throw Error("must be > 0", root_ / kInfoFile, "geometry_unit_in_meter");
  }
  // Bodies in OPT's order first, then any other.
  const std::vector<std::string> order = {"soda",  "chest", "ironman",
                                          "house", "bike",  "jet"};
  std::vector<std::string> found;
  for (const auto &entry : fs::directory_iterator(root_ / "Model3D")) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && fs::exists(entry.path() / (name + ".obj")))
      found.push_back(name);
  }
  std::sort(found.begin(), found.end());
  for (const std::string &body : order)
    if (std::find(found.begin(), found.end(), body) != found.end())
      bodies_.push_back(body);
  for (const std::string &body : found)
    if (std::find(order.begin(), order.end(), body) == order.end())
      bodies_.push_back(body);
  std::set<std::string> prefixes;
  for (const std::string &body : bodies_)
    if (!prefixes.insert(body.substr(0, 2)).second)
      throw Error("two bodies start with '" + body.substr(0, 2) +
                      "'; OPT names sequences by the first two letters",
                  root_ / "Model3D" / body);
  std::set<std::string> variants;
  for (const auto &entry : fs::directory_iterator(root_ / "3D")) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.size() < 4 || name[2] != '_' ||
        !fs::is_directory(entry.path() / "color"))
      continue;
    if (prefixes.count(name.substr(0, 2))) variants.insert(name.substr(3));
  }
  variants_.assign(variants.begin(), variants.end());
  if (bodies_.empty() || variants_.empty())
    throw Error(
        "no OPT sequence found (expected Model3D/<body>/<body>.obj "
        "and 3D/<bo>_<motion>_<orientation>/color/0001.png)",
        root_);
}

std::string OptDataset::SequenceName(const std::string &body,
                                     const std::string &variant) {
  return body.substr(0, 2) + "_" + variant;
}

bool OptDataset::HasSequence(const std::string &body,
                             const std::string &variant) const {
  return std::find(bodies_.begin(), bodies_.end(), body) != bodies_.end() &&
         fs::is_directory(root_ / "3D" / SequenceName(body, variant) / "color");
}

fs::path OptDataset::MeshPath(const std::string &body) const {
  return root_ / "Model3D" / body / (body + ".obj");
}

float OptDataset::ObjectDiameter(const std::string &body) const {
  const auto known = diameters_.find(body);
  if (known != diameters_.end()) return known->second;
  // The largest vertex distance (M3T's evaluator uses OPT's precomputed
  // values, within 0.1%).
  float diameter = internal::MeshDiameter(ReadMesh(MeshPath(body)).vertices);
  diameter *= info_.geometry_unit_in_meter;
  diameters_[body] = diameter;
  return diameter;
}

fs::path OptDataset::FramePath(const std::string &body,
                               const std::string &variant, int index) const {
  return root_ / "3D" / SequenceName(body, variant) / "color" /
         FrameName(index);
}

fs::path OptDataset::DepthPath(const std::string &body,
                               const std::string &variant, int index) const {
  return root_ / "3D" / SequenceName(body, variant) / "depth" /
         FrameName(index);
}

bool OptDataset::HasDepth(const std::string &body,
                          const std::string &variant) const {
  return fs::exists(DepthPath(body, variant, 0));
}

fs::path OptDataset::PosePath(const std::string &body,
                              const std::string &variant) const {
  return root_ / "3D" / "poses" / (SequenceName(body, variant) + ".txt");
}

int OptDataset::CountFrames(const std::string &body,
                            const std::string &variant) const {
  int n = 0;
  while (fs::exists(FramePath(body, variant, n))) ++n;
  return n;
}

std::vector<Transform3fA> OptDataset::ReadTruth(
    const std::string &body, const std::string &variant) const {
  return ReadOptPoses(PosePath(body, variant));
}

void OptDataset::CheckSequence(const std::string &body,
                               const std::string &variant,
                               int max_frames) const {
  if (!HasSequence(body, variant))
    throw Error("sequence " + body + "/" + variant + " not found",
                root_ / "3D" / SequenceName(body, variant) / "color");
  internal::FrameFiles files;
  files.frame_path = [&](int i) { return FramePath(body, variant, i); };
  files.depth_path = [&](int i) { return DepthPath(body, variant, i); };
  files.pose_path = PosePath(body, variant);
  files.sequence = body + "/" + variant;
  files.first_number = 1;  // 0001.png
  files.has_depth = HasDepth(body, variant);
  internal::CheckFramesAgainstPoses(
      files, CountFrames(body, variant),
      static_cast<int>(ReadTruth(body, variant).size()), max_frames);
}

std::vector<std::pair<std::string, std::string>> WriteOptDatasetFromRbot(
    const RbotDataset &source, const std::vector<std::string> &variants,
    const fs::path &opt_root) {
  const RbotDatasetInfo &rbot = source.info();
  std::set<std::string> prefixes;
  std::vector<std::pair<std::string, std::string>> sequences;
  fs::create_directories(opt_root / "3D" / "poses");
  for (const std::string &object : rbot.objects) {
    if (object.size() < 2 || !prefixes.insert(object.substr(0, 2)).second)
      throw Error(
          "OPT names sequences by the first two letters of the "
          "object; '" +
              object + "' shares them with another",
          source.MeshPath(object));
    internal::WriteObjInMetres(
        source.MeshPath(object), rbot.geometry_unit_in_meter,
        opt_root / "Model3D" / object / (object + ".obj"));
    const std::vector<Transform3fA> truth = source.ReadFirstPoses(object);
    for (const std::string &rbot_variant : variants) {
      source.CheckSequence(object, rbot_variant, -1);
      const std::string variant = rbot_variant + "_b";
      const fs::path folder =
          opt_root / "3D" / OptDataset::SequenceName(object, variant);
      std::error_code error;
      fs::remove_all(folder, error);
      fs::create_directories(folder / "color");
      const bool depth = source.HasDepth(object, rbot_variant);
      if (depth) fs::create_directories(folder / "depth");
      const int n = source.CountFrames(object, rbot_variant);
      std::ostringstream poses;
      for (int i = 0; i < n; ++i) {
        internal::LinkOrCopyFile(source.FramePath(object, rbot_variant, i),
                                 folder / "color" / FrameName(i));
        if (depth)
          internal::LinkOrCopyFile(source.DepthPath(object, rbot_variant, i),
                                   folder / "depth" / FrameName(i));
        poses << internal::MatrixPoseLine(truth.at(i), false);
      }
      WriteFileAtomically(
          opt_root / "3D" / "poses" /
              (OptDataset::SequenceName(object, variant) + ".txt"),
          poses.str());
      sequences.emplace_back(object, variant);
    }
  }
  OptDatasetInfo info;
  info.intrinsics = rbot.intrinsics;
  info.depth_scale = rbot.depth_scale;
  info.geometry_unit_in_meter = 1.0f;
  MetafileWriter writer(opt_root / kInfoFile);
  VisitInfo(writer, &info);
  writer.Close();
  return sequences;
}

}  // namespace kinetrack
