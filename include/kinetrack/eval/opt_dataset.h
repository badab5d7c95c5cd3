// SPDX-License-Identifier: MIT
// The OPT dataset (Wu et al., "A Benchmark Dataset for 6DoF Object Pose
// Tracking", ISMAR 2017) in the layout M3T's OPT evaluator reads:
//
//   <root>/Model3D/<body>/<body>.obj          meshes in metres
//   <root>/3D/<bo>_<motion>_<orientation>/color/NNNN.png   from 0001,
//                                              1920x1080
//   <root>/3D/<bo>_<motion>_<orientation>/depth/NNNN.png   uint16, mm,
//                                              from the Kinect's own pose
//   <root>/3D/poses/<bo>_<motion>_<orientation>.txt   per frame the
//                                              body2camera pose's 3x4
//                                              matrix, column by column, m
//
// (<bo>: the body's first two letters; motions tr_1..5, zo_1..5, ir_1..5,
// or_1..5, fl, ml, fm; orientations b, f, l, r). A sequence is (body,
// "<motion>_<orientation>"), e.g. (soda, tr_1_b). The camera is OPT's
// (fx 1060.197, fy 1060.273, cx 964.809, cy 560.952, the depth camera 5 cm
// beside it), as M3T's evaluator sets it; `<root>/kinetrack_opt.yaml`
// (written by `kinetrack synth --format opt`) may state other values. The
// protocol: tracking from the first frame's truth without restarts, each
// frame scored by ADD relative to the body's diameter, and the area under
// that curve up to 0.2 diameters (OPT's AUC, reported on a 0-20 scale).
#ifndef KINETRACK_EVAL_OPT_DATASET_H_
#define KINETRACK_EVAL_OPT_DATASET_H_

#include <kinetrack/eval/evaluation_dataset.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace kinetrack {

/// What the layout itself does not say: OPT's camera unless the dataset's
/// kinetrack_opt.yaml states otherwise.
struct OptDatasetInfo {
  Intrinsics intrinsics;  ///< colour and depth (OPT: the same)
  /// The depth camera's pose in the colour camera's frame.
  Transform3fA depth2color_pose = Transform3fA::Identity();
  float depth_scale = 0.001f;           ///< m per depth unit
  float geometry_unit_in_meter = 1.0f;  ///< OPT's meshes: metres
  static OptDatasetInfo Opt();          ///< the real dataset's values
};

class OptDataset : public EvaluationDataset {
 public:
  /// Throws Error naming the folder if it holds no OPT-layout sequence.
  explicit OptDataset(std::filesystem::path root);

  const OptDatasetInfo &info() const { return info_; }
  /// The folder name of a sequence, e.g. so_tr_1_b.
  static std::string SequenceName(const std::string &body,
                                  const std::string &variant);

  // EvaluationDataset
  const char *format() const override { return "opt"; }
  const std::filesystem::path &root() const override { return root_; }
  std::vector<std::string> objects() const override { return bodies_; }
  std::vector<std::string> variants() const override { return variants_; }
  bool HasSequence(const std::string &body,
                   const std::string &variant) const override;
  std::filesystem::path MeshPath(const std::string &body) const override;
  float geometry_unit_in_meter(const std::string &) const override {
    return info_.geometry_unit_in_meter;
  }
  float ObjectDiameter(const std::string &body) const override;
  Intrinsics SequenceIntrinsics(const std::string &,
                                const std::string &) const override {
    return info_.intrinsics;
  }
  float SequenceDepthScale(const std::string &,
                           const std::string &) const override {
    return info_.depth_scale;
  }
  Transform3fA SequenceDepth2ColorPose(const std::string &,
                                       const std::string &) const override {
    return info_.depth2color_pose;
  }
  std::filesystem::path FramePath(const std::string &body,
                                  const std::string &variant,
                                  int index) const override;
  std::filesystem::path DepthPath(const std::string &body,
                                  const std::string &variant,
                                  int index) const override;
  bool HasDepth(const std::string &body,
                const std::string &variant) const override;
  int CountFrames(const std::string &body,
                  const std::string &variant) const override;
  std::vector<Transform3fA> ReadTruth(
      const std::string &body, const std::string &variant) const override;
  void CheckSequence(const std::string &body, const std::string &variant,
                     int max_frames) const override;
  bool ResetsOnFailure() const override { return false; }
  bool ScoresAverageDistances() const override { return true; }
  /// OPT's AUC: ADD relative to the diameter, up to 0.2 diameters.
  AverageDistanceScoring ScoringOfAverageDistances() const override {
    return {0.2f, true};
  }

 private:
  std::filesystem::path PosePath(const std::string &body,
                                 const std::string &variant) const;
  std::filesystem::path root_;
  OptDatasetInfo info_;
  std::vector<std::string> bodies_, variants_;
  mutable std::map<std::string, float> diameters_;
};

/// Reads an OPT pose file (12 numbers per line: the 3x4 matrix column by
/// column, metres). Throws Error naming the file and line.
std::vector<Transform3fA> ReadOptPoses(const std::filesystem::path &path);

class RbotDataset;
/// Writes an RBOT-layout dataset (e.g. `kinetrack synth`'s) in OPT's layout
/// at `opt_root`: each object as `Model3D/<object>/<object>.obj` in metres,
/// variant v of object o as `3D/<oo>_<v>_b/` (frames 0001.., hard links
/// where the file system allows) with `3D/poses/<oo>_<v>_b.txt`, and
/// kinetrack_opt.yaml with the RBOT dataset's camera (depth registered).
/// Returns the (body, variant) sequences written.
std::vector<std::pair<std::string, std::string>> WriteOptDatasetFromRbot(
    const RbotDataset &source, const std::vector<std::string> &variants,
    const std::filesystem::path &opt_root);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_OPT_DATASET_H_
