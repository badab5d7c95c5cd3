// SPDX-License-Identifier: MIT
// The Choi dataset (Choi and Christensen, "RGB-D Object Tracking: A
// Particle Filter Approach on GPU", IROS 2013: four synthetic sequences of
// 1000 frames, a kitchen scene, the bodies kinect_box, milk, orange_juice
// and tide) in the layout M3T's Choi evaluator reads, after its converter
// has turned each point cloud into a colour and a depth image:
//
//   <root>/ground_truth/<body>_<scene>.motion   per frame the body2camera
//                                               pose's 3x4 matrix, row by
//                                               row, metres
//   <root>/seq_synth_<body>_<scene>/color%04d.png   from color0000.png
//   <root>/seq_synth_<body>_<scene>/depth%04d.png   uint16, 0.1 mm
//   <root>/models/<body>.obj                    meshes in metres
//
// The dataset as downloaded holds point clouds instead of images
// (seq_synth_<body>_<scene>/cloud0000.pcd ..): their colour and z are then
// converted once, as M3T's converter does, into
// <root>/kinetrack_images/seq_synth_<body>_<scene>/ when a sequence is
// checked, before any tracking.
//
// A sequence is (body, scene); the real dataset's scene is "kitchen". The
// camera is the dataset's (fx = fy = 525, cx 319, cy 239, 640x480), as
// M3T's evaluator sets it; `<root>/kinetrack_choi.yaml` (written by
// `kinetrack synth --format choi`) may state other values. The protocol:
// tracking from the first frame's truth without restarts, each frame
// scored by its translation error per camera axis and the difference of
// its x-y-z Euler angles, reported as RMS errors per axis as the paper's
// tables do (SummarizeAxisErrors).
#ifndef KINETRACK_EVAL_CHOI_DATASET_H_
#define KINETRACK_EVAL_CHOI_DATASET_H_

#include <kinetrack/eval/evaluation_dataset.h>

#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace kinetrack {

/// What the layout itself does not say: the Choi dataset's camera unless
/// the dataset's kinetrack_choi.yaml states otherwise.
struct ChoiDatasetInfo {
  Intrinsics intrinsics;                ///< colour and depth (registered)
  float depth_scale = 0.0001f;          ///< m per depth unit
  float geometry_unit_in_meter = 1.0f;  ///< the converted meshes: metres
  static ChoiDatasetInfo Choi();        ///< the real dataset's values
};

class ChoiDataset : public EvaluationDataset {
 public:
  /// Throws Error naming the folder if it holds no Choi-layout sequence.
  explicit ChoiDataset(std::filesystem::path root);

  const ChoiDatasetInfo &info() const { return info_; }
  /// The folder of a sequence, e.g. seq_synth_milk_kitchen.
  static std::string SequenceFolder(const std::string &body,
                                    const std::string &scene);

  // EvaluationDataset
  const char *format() const override { return "choi"; }
  const std::filesystem::path &root() const override { return root_; }
  std::vector<std::string> objects() const override { return bodies_; }
  std::vector<std::string> variants() const override { return scenes_; }
  bool HasSequence(const std::string &body,
                   const std::string &scene) const override;
  std::filesystem::path MeshPath(const std::string &body) const override;
  float geometry_unit_in_meter(const std::string &) const override {
    return info_.geometry_unit_in_meter;
  }
  Intrinsics SequenceIntrinsics(const std::string &,
                                const std::string &) const override {
    return info_.intrinsics;
  }
  float SequenceDepthScale(const std::string &,
                           const std::string &) const override {
    return info_.depth_scale;
  }
  std::filesystem::path FramePath(const std::string &body,
                                  const std::string &scene,
                                  int index) const override;
  std::filesystem::path DepthPath(const std::string &body,
                                  const std::string &scene,
                                  int index) const override;
  bool HasDepth(const std::string &body,
                const std::string &scene) const override;
  int CountFrames(const std::string &body,
                  const std::string &scene) const override;
  std::vector<Transform3fA> ReadTruth(const std::string &body,
                                      const std::string &scene) const override;
  void CheckSequence(const std::string &body, const std::string &scene,
                     int max_frames) const override;
  bool ResetsOnFailure() const override { return false; }
  bool ScoresAverageDistances() const override { return false; }
  bool ScoresAxisErrors() const override { return true; }

 private:
  std::filesystem::path PosePath(const std::string &body,
                                 const std::string &scene) const;
  /// The sequence's folder held the dataset's point clouds
  /// (cloud0000.pcd ..) and no images when the dataset was opened.
  bool HoldsPointClouds(const std::string &body,
                        const std::string &scene) const;
  /// Where the sequence's images are: its own folder, or for point clouds
  /// `kinetrack_images/` under the root, then the sequence's folder name.
  std::filesystem::path ImageFolder(const std::string &body,
                                    const std::string &scene) const;
  /// Writes the images of the first n_frames point clouds that are not
  /// converted yet (a stamp file records a finished conversion).
  void ConvertPointClouds(const std::string &body, const std::string &scene,
                          int n_frames) const;
  std::filesystem::path root_;
  ChoiDatasetInfo info_;
  std::vector<std::string> bodies_, scenes_;
  std::set<std::string> cloud_sequences_;  ///< "body/scene" of point clouds
};

/// Reads a Choi .motion file (12 numbers per line: the 3x4 matrix row by
/// row, metres). Throws Error naming the file and line.
std::vector<Transform3fA> ReadChoiPoses(const std::filesystem::path &path);

class RbotDataset;
/// Writes an RBOT-layout dataset (e.g. `kinetrack synth`'s) in Choi's layout
/// at `choi_root`: each object as `models/<object>.obj` in metres, variant v
/// of object o as the scene v (`seq_synth_<o>_<v>/` with colour frames as
/// hard links where the file system allows and depth re-encoded in Choi's
/// 0.1 mm, `ground_truth/<o>_<v>.motion`), and kinetrack_choi.yaml with the
/// RBOT dataset's camera. Returns the (body, scene) sequences written.
std::vector<std::pair<std::string, std::string>> WriteChoiDatasetFromRbot(
    const RbotDataset &source, const std::vector<std::string> &variants,
    const std::filesystem::path &choi_root);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_CHOI_DATASET_H_
