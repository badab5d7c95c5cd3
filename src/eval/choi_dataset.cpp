// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/eval/choi_dataset.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/io/obj_mesh.h>
#include <kinetrack/io/pcd_file.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "dataset_internal.h"

namespace fs = std::filesystem;

namespace kinetrack {

namespace {

constexpr const char *kInfoFile = "kinetrack_choi.yaml";
constexpr const char *kSequencePrefix = "seq_synth_";
constexpr const char *kMotionExtension = ".motion";
// Where the images of sequences shipped as point clouds are written.
constexpr const char *kConvertedFolder = "kinetrack_images";

template <typename Visitor>
void VisitInfo(Visitor &v, ChoiDatasetInfo *info) {
  v.Optional("intrinsics", &info->intrinsics);
  v.Optional("depth_scale", &info->depth_scale);
  v.Optional("geometry_unit_in_meter", &info->geometry_unit_in_meter);
}

std::string ImageName(const char *kind, int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "%s%04d.png", kind, index);
  return name;
}

std::string CloudName(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "cloud%04d.pcd", index);
  return name;
}

}  // namespace

ChoiDatasetInfo ChoiDatasetInfo::Choi() {
  ChoiDatasetInfo info;
  info.intrinsics.f_u = 525.0f;
  info.intrinsics.f_v = 525.0f;
  info.intrinsics.pp_x = 319.0f;
  info.intrinsics.pp_y = 239.0f;
  info.intrinsics.width = 640;
  info.intrinsics.height = 480;
  return info;
}

std::vector<Transform3fA> ReadChoiPoses(const fs::path &path) {
  return internal::ReadMatrixPoseLines(path, 0, true,
                                       "the 3x4 pose row by row");
}

ChoiDataset::ChoiDataset(fs::path root)
    : root_(std::move(root)), info_(ChoiDatasetInfo::Choi()) {
  const char *expected =
      "expected ground_truth/<body>_<scene>.motion, "
      "seq_synth_<body>_<scene>/color0000.png and models/<body>.obj";
  if (!fs::is_directory(root_ / "ground_truth"))
    throw Error(std::string("not a Choi dataset (") + expected + ")", root_);
  if (fs::exists(root_ / kInfoFile)) {
    MetafileReader reader(root_ / kInfoFile);
    VisitInfo(reader, &info_);
    reader.Finish();
    if (!(info_.depth_scale > 0.0f))
      throw Error("must be > 0", root_ / kInfoFile, "depth_scale");
    if (!(info_.geometry_unit_in_meter > 0.0f))
      throw Error("must be > 0", root_ / kInfoFile, "geometry_unit_in_meter");
  }
  // A sequence is a motion file whose name is <body>_<scene> for a body
  // with a mesh; body names hold underscores themselves (orange_juice), so
  // the body is the longest prefix that has one.
  std::set<std::string> meshes;
  if (fs::is_directory(root_ / "models"))
    for (const auto &entry : fs::directory_iterator(root_ / "models"))
      if (entry.path().extension() == ".obj" ||
          entry.path().extension() == ".ply")
        meshes.insert(entry.path().stem().string());
  std::set<std::string> bodies, scenes;
  for (const auto &entry : fs::directory_iterator(root_ / "ground_truth")) {
    if (entry.path().extension() != kMotionExtension) continue;
    const std::string name = entry.path().stem().string();
    for (size_t split = name.rfind('_'); split != std::string::npos && split;
         split = name.rfind('_', split - 1)) {
      const std::string body = name.substr(0, split);
      if (!meshes.count(body)) continue;
      bodies.insert(body);
      scenes.insert(name.substr(split + 1));
      break;
    }
  }
  // Bodies in the paper's order first, then any other.
  const std::vector<std::string> order = {"kinect_box", "milk", "orange_juice",
                                          "tide"};
  for (const std::string &body : order)
    if (bodies.count(body)) bodies_.push_back(body);
  for (const std::string &body : bodies)
    if (std::find(order.begin(), order.end(), body) == order.end())
      bodies_.push_back(body);
  scenes_.assign(scenes.begin(), scenes.end());
  if (bodies_.empty())
    throw Error(std::string("no Choi sequence found (") + expected + ")",
                root_);
  // Which sequences are point clouds is looked up once here, not on every
  // frame's FramePath and DepthPath.
  for (const std::string &body : bodies_)
    for (const std::string &scene : scenes_) {
      const fs::path folder = root_ / SequenceFolder(body, scene);
      if (!fs::exists(folder / ImageName("color", 0)) &&
          fs::exists(folder / CloudName(0)))
        cloud_sequences_.insert(body + "/" + scene);
    }
}

std::string ChoiDataset::SequenceFolder(const std::string &body,
                                        const std::string &scene) {
  return kSequencePrefix + body + "_" + scene;
}

bool ChoiDataset::HasSequence(const std::string &body,
                              const std::string &scene) const {
  return std::find(bodies_.begin(), bodies_.end(), body) != bodies_.end() &&
         fs::exists(PosePath(body, scene));
}

fs::path ChoiDataset::MeshPath(const std::string &body) const {
  const fs::path obj = root_ / "models" / (body + ".obj");
  if (fs::exists(obj)) return obj;
  const fs::path ply = root_ / "models" / (body + ".ply");
  return fs::exists(ply) ? ply : obj;
}

bool ChoiDataset::HoldsPointClouds(const std::string &body,
                                   const std::string &scene) const {
  return cloud_sequences_.count(body + "/" + scene) > 0;
}

fs::path ChoiDataset::ImageFolder(const std::string &body,
                                  const std::string &scene) const {
  return HoldsPointClouds(body, scene)
             ? root_ / kConvertedFolder / SequenceFolder(body, scene)
             : root_ / SequenceFolder(body, scene);
}

fs::path ChoiDataset::FramePath(const std::string &body,
                                const std::string &scene, int index) const {
  return ImageFolder(body, scene) / ImageName("color", index);
}

fs::path ChoiDataset::DepthPath(const std::string &body,
                                const std::string &scene, int index) const {
  return ImageFolder(body, scene) / ImageName("depth", index);
}

bool ChoiDataset::HasDepth(const std::string &body,
                           const std::string &scene) const {
  return HoldsPointClouds(body, scene) || fs::exists(DepthPath(body, scene, 0));
}

void ChoiDataset::ConvertPointClouds(const std::string &body,
                                     const std::string &scene,
                                     int n_frames) const {
  const fs::path source = root_ / SequenceFolder(body, scene);
  const fs::path target = ImageFolder(body, scene);
  const fs::path stamp = target / "converted.txt";
  const std::string done = std::to_string(n_frames) + " frames\n";
  if (fs::exists(stamp) && ReadFileToString(stamp) == done) return;
  KINETRACK_LOG(kInfo) << "choi: converting the " << n_frames
                       << " point clouds of " << source.string() << " to "
                       << target.string();
  fs::create_directories(target);
  cv::Mat depth;
  for (int i = 0; i < n_frames; ++i) {
    if (fs::exists(FramePath(body, scene, i)) &&
        fs::exists(DepthPath(body, scene, i)))
      continue;  // an earlier, interrupted conversion wrote it
    const OrganizedCloudImages cloud = ReadOrganizedPcd(source / CloudName(i));
    // As M3T's converter: z in 0.1 mm (depth beyond 6.5 m saturates).
    cloud.depth.convertTo(depth, CV_16UC1, 1.0 / info_.depth_scale);
    WriteImage(DepthPath(body, scene, i), depth);
    WriteImage(FramePath(body, scene, i), cloud.color);
  }
  WriteFileAtomically(stamp, done);
}

fs::path ChoiDataset::PosePath(const std::string &body,
                               const std::string &scene) const {
  return root_ / "ground_truth" / (body + "_" + scene + kMotionExtension);
}

int ChoiDataset::CountFrames(const std::string &body,
                             const std::string &scene) const {
  int n = 0;
  if (HoldsPointClouds(body, scene)) {
    const fs::path folder = root_ / SequenceFolder(body, scene);
    while (fs::exists(folder / CloudName(n))) ++n;
    return n;
  }
  while (fs::exists(FramePath(body, scene, n))) ++n;
  return n;
}

std::vector<Transform3fA> ChoiDataset::ReadTruth(
    const std::string &body, const std::string &scene) const {
  return ReadChoiPoses(PosePath(body, scene));
}

void ChoiDataset::CheckSequence(const std::string &body,
                                const std::string &scene,
                                int max_frames) const {
  if (!HasSequence(body, scene))
    throw Error("sequence " + body + "/" + scene + " not found",
                PosePath(body, scene));
  const int n_poses = static_cast<int>(ReadTruth(body, scene).size());
  const int n = CountFrames(body, scene);
  internal::FrameFiles files;
  const bool clouds = HoldsPointClouds(body, scene);
  files.frame_path = [&](int i) {
    return clouds ? root_ / SequenceFolder(body, scene) / CloudName(i)
                  : FramePath(body, scene, i);
  };
  files.depth_path = [&](int i) { return DepthPath(body, scene, i); };
  files.pose_path = PosePath(body, scene);
  files.pose_file_name = "motion file";
  files.sequence = body + "/" + scene;
  // A point cloud holds its depth: its depth image is made from it.
  files.has_depth = !clouds && HasDepth(body, scene);
  internal::CheckFramesAgainstPoses(files, n, n_poses, max_frames);
  if (clouds)
    ConvertPointClouds(body, scene,
                       max_frames > 0 ? std::min(n, max_frames) : n);
}

std::vector<std::pair<std::string, std::string>> WriteChoiDatasetFromRbot(
    const RbotDataset &source, const std::vector<std::string> &variants,
    const fs::path &choi_root) {
  const RbotDatasetInfo &rbot = source.info();
  const ChoiDatasetInfo choi = ChoiDatasetInfo::Choi();
  // Every frame is checked before anything is written.
  for (const std::string &object : rbot.objects)
    for (const std::string &variant : variants)
      source.CheckSequence(object, variant, -1);
  std::vector<std::pair<std::string, std::string>> sequences;
  fs::create_directories(choi_root / "ground_truth");
  fs::create_directories(choi_root / "models");
  // Ratios of float scales carry their last-bit error (0.001f / 0.0001f =
  // 10.0000003): rounded to 6 digits, so that millimetres become exactly
  // ten tenths.
  const double to_choi_units =
      std::round(1e6 * static_cast<double>(rbot.depth_scale) /
                 static_cast<double>(choi.depth_scale)) /
      1e6;
  for (const std::string &object : rbot.objects) {
    internal::WriteObjInMetres(source.MeshPath(object),
                               rbot.geometry_unit_in_meter,
                               choi_root / "models" / (object + ".obj"));
    const std::vector<Transform3fA> truth = source.ReadFirstPoses(object);
    for (const std::string &variant : variants) {
      const fs::path folder =
          choi_root / ChoiDataset::SequenceFolder(object, variant);
      std::error_code error;
      fs::remove_all(folder, error);
      fs::create_directories(folder);
      const bool depth = source.HasDepth(object, variant);
      const int n = source.CountFrames(object, variant);
      std::ostringstream poses;
      cv::Mat choi_depth;
      for (int i = 0; i < n; ++i) {
        internal::LinkOrCopyFile(source.FramePath(object, variant, i),
                                 folder / ImageName("color", i));
        if (depth) {
          const cv::Mat rbot_depth =
              ReadImage(source.DepthPath(object, variant, i));
          if (rbot_depth.type() != CV_16UC1)
            throw Error("expected a 16-bit depth image, got " +
                            DescribeImageType(rbot_depth.type()),
                        source.DepthPath(object, variant, i));
          double largest = 0.0;
          cv::minMaxLoc(rbot_depth, nullptr, &largest);
          if (largest * to_choi_units > std::numeric_limits<uint16_t>::max())
            throw Error("depth beyond " +
                            std::to_string(65535 * choi.depth_scale) +
                            " m cannot be written in Choi's 0.1 mm units",
                        source.DepthPath(object, variant, i));
          rbot_depth.convertTo(choi_depth, CV_16UC1, to_choi_units);
          WriteImage(folder / ImageName("depth", i), choi_depth);
        }
        poses << internal::MatrixPoseLine(truth.at(i), true);
      }
      WriteFileAtomically(choi_root / "ground_truth" /
                              (object + "_" + variant + kMotionExtension),
                          poses.str());
      sequences.emplace_back(object, variant);
    }
  }
  ChoiDatasetInfo info = choi;
  info.intrinsics = rbot.intrinsics;
  MetafileWriter writer(choi_root / kInfoFile);
  VisitInfo(writer, &info);
  writer.Close();
  return sequences;
}

}  // namespace kinetrack
