// SPDX-License-Identifier: MIT
// The RBOT dataset's folder layout (Tjaden et al., "A Region-based
// Gauss-Newton Approach to Real-Time Monocular Multiple Object Tracking",
// TPAMI 2019), read and written the same way for the real dataset and for
// the sequences `kinetrack synth` renders:
//
//   <root>/poses_first.txt           ground truth of the tracked object
//   <root>/poses_second.txt          ground truth of the occluding object
//   <root>/<object>/<object>.obj     mesh (RBOT: millimetres)
//   <root>/<object>/frames/<variant>NNNN.png   640x512 color frames
//
// Pose files: one header line, then per frame r11 r12 r13 r21 r22 r23 r31
// r32 r33 tx ty tz (tab-separated; translation in millimetres; the body in
// the camera frame). Extensions written by `kinetrack synth` and read when
// present: <root>/dataset.yaml (objects, frame count, mesh unit, occluder,
// depth scale), <root>/<object>/poses_first.txt and poses_second.txt
// (per-object trajectories, preferred over the root files),
// <root>/<object>/depth/<variant>NNNN.png (uint16 depth registered to the
// color camera) and M3T loader metafiles
// <root>/<object>/<variant>_color_camera.yaml and _depth_camera.yaml.
#ifndef KINETRACK_EVAL_RBOT_DATASET_H_
#define KINETRACK_EVAL_RBOT_DATASET_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/types.h>
#include <kinetrack/eval/evaluation_dataset.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack {

/// RBOT's four variants, in the dataset's order.
inline const std::array<std::string, 4> kRbotVariants = {
    "a_regular", "b_dynamiclight", "c_noisy", "d_occlusion"};
inline const std::string kRbotOcclusionVariant = "d_occlusion";

/// RBOT's camera as its camera_calibration.txt gives it: 640x512, fx
/// 650.048, fy 647.183, cx 324.328, cy 257.323 (`kinetrack synth` renders
/// with it, in kinetrack's convention).
Intrinsics RbotIntrinsics();
/// RBOT's calibration is in OpenGL's pixel-corner convention (pixel i spans
/// [i, i + 1)); kinetrack's pixel centres are at integers. Reading the real
/// dataset (no dataset.yaml) subtracts this from cx and cy, as M3T's RBOT
/// evaluator does.
inline constexpr float kRbotPixelCornerOffset = 0.5f;

/// Reads a pose file (header line, 12 numbers per line, millimetres) into
/// body2camera poses in metres. Throws Error naming the file and line.
std::vector<Transform3fA> ReadRbotPoses(const std::filesystem::path &path);
/// Writes poses in the same format (atomically).
void WriteRbotPoses(const std::filesystem::path &path,
                    const std::vector<Transform3fA> &body2camera_poses);

/// What a dataset folder holds. Read from dataset.yaml when present, else
/// inferred from the real RBOT dataset's conventions.
struct RbotDatasetInfo {
  std::vector<std::string> objects;  ///< sub-folders with a frames/ folder
  int n_frames = 1001;
  float geometry_unit_in_meter = 0.001f;
  /// The occluding object's mesh, relative to the root.
  std::filesystem::path occluder_path = "squirrel_small.obj";
  float depth_scale = 0.001f;  ///< m per depth image unit
  /// In kinetrack's convention (for the real RBOT layout: its
  /// camera_calibration.txt less kRbotPixelCornerOffset).
  Intrinsics intrinsics = RbotIntrinsics();
};

class RbotDataset : public EvaluationDataset {
 public:
  /// Throws Error if `root` holds no RBOT-style sequence.
  explicit RbotDataset(std::filesystem::path root);

  const RbotDatasetInfo &info() const { return info_; }

  std::filesystem::path OccluderPath() const override;
  /// Per-object file if present, else the root's.
  std::vector<Transform3fA> ReadFirstPoses(const std::string &object) const;
  std::vector<Transform3fA> ReadSecondPoses(const std::string &object) const;

  // EvaluationDataset: every object in every variant, the root's camera,
  // the RBOT protocol (restarts after failures, no ADD).
  const char *format() const override { return "rbot"; }
  const std::filesystem::path &root() const override { return root_; }
  std::vector<std::string> objects() const override { return info_.objects; }
  std::vector<std::string> variants() const override;
  bool HasSequence(const std::string &object,
                   const std::string &variant) const override;
  std::filesystem::path MeshPath(const std::string &object) const override;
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
  std::filesystem::path FramePath(const std::string &object,
                                  const std::string &variant,
                                  int index) const override;
  std::filesystem::path DepthPath(const std::string &object,
                                  const std::string &variant,
                                  int index) const override;
  bool HasDepth(const std::string &object,
                const std::string &variant) const override;
  /// Number of frames of a sequence actually on disk (stops at the first
  /// missing frame, at most info().n_frames and the pose file's length).
  int CountFrames(const std::string &object,
                  const std::string &variant) const override;
  std::vector<Transform3fA> ReadTruth(const std::string &object,
                                      const std::string &) const override {
    return ReadFirstPoses(object);
  }
  bool HasOccluder(const std::string &variant) const override {
    return variant == kRbotOcclusionVariant;
  }
  std::vector<Transform3fA> ReadOccluderTruth(
      const std::string &object, const std::string &) const override {
    return ReadSecondPoses(object);
  }
  void CheckSequence(const std::string &object, const std::string &variant,
                     int max_frames) const override;
  bool ResetsOnFailure() const override { return true; }
  bool ScoresAverageDistances() const override { return false; }

 private:
  std::filesystem::path root_;
  RbotDatasetInfo info_;
};

/// Writes `info` as `<root>/dataset.yaml`.
void WriteRbotDatasetInfo(const std::filesystem::path &root,
                          const RbotDatasetInfo &info);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_RBOT_DATASET_H_
