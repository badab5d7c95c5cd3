// SPDX-License-Identifier: MIT
// The BOP benchmark's folder layout (Hodan et al., bop.felk.cvut.cz: YCB-V,
// LM-O, T-LESS, HOPE, ...), read for tracking evaluations:
//
//   <dataset>/models/models_info.json    per object: diameter (mm),
//                                         symmetries_discrete/_continuous
//   <dataset>/models/obj_NNNNNN.ply      meshes in millimetres
//   <dataset>/<split>/<scene>/scene_camera.json   per image: cam_K (3x3,
//                                         row-major), depth_scale (depth in
//                                         mm = image value x depth_scale)
//   <dataset>/<split>/<scene>/scene_gt.json       per image: a list of
//                                         {obj_id, cam_R_m2c (row-major),
//                                         cam_t_m2c (mm)}
//   <dataset>/<split>/<scene>/rgb/NNNNNN.png|jpg  colour images
//   <dataset>/<split>/<scene>/depth/NNNNNN.png    uint16 depth (optional)
//
// A sequence is one object (instance) of one scene (the variant is the
// scene's folder name, e.g. 000048; a second instance of obj_000005 is
// obj_000005#2, the k-th entry of the object in every image), tracked through
// the scene's images in the order of their ids from the first image's ground
// truth, as in YCB-Video's tracking protocol (M3T's YCB-Video evaluator): no
// restarts after failures, frames scored by ADD and ADD-S. Everything is
// checked when the dataset is opened, so that bad files fail before any work.
#ifndef KINETRACK_EVAL_BOP_DATASET_H_
#define KINETRACK_EVAL_BOP_DATASET_H_

#include <kinetrack/eval/evaluation_dataset.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace kinetrack {

/// "obj_000001" for object id 1 (BOP's mesh file stem).
std::string BopObjectName(int obj_id);
/// The name of a scene's `instance`-th instance (1, 2, ...) of an object as
/// a sequence names it: "obj_000001" for the first, "obj_000001#2" for the
/// second (T-LESS scenes show several of one object).
std::string BopInstanceName(int obj_id, int instance);
/// "obj_000001" for "obj_000001#2".
std::string BopBaseObjectName(const std::string &sequence_object);

class BopDataset : public EvaluationDataset {
 public:
  /// `root` is the dataset folder (with models/ and the split folder) or the
  /// split folder itself; `split` names the split folder (empty: test, or
  /// the one split folder there is). Throws Error naming the file and key
  /// for anything BOP's format does not allow or tracking cannot use.
  explicit BopDataset(std::filesystem::path root, std::string split = "");

  struct Object {
    int id = 0;
    std::string name;        ///< BopObjectName(id)
    float diameter = 0.0f;   ///< m
    bool symmetric = false;  ///< has discrete or continuous symmetries
  };
  struct Scene {
    std::string name;  ///< the folder name, e.g. 000048
    std::filesystem::path folder;
    std::vector<int> image_ids;  ///< ascending
    Intrinsics intrinsics;
    float depth_scale = 0.001f;  ///< m per depth unit
    std::string color_extension = ".png";
    bool has_depth = false;
    /// Instance name (BopInstanceName) -> its pose in every image
    /// (body2camera, m), for instances annotated in the first image.
    std::map<std::string, std::vector<Transform3fA>> truth;
    /// Instances with problems found while reading (an image without
    /// them): CheckSequence reports them.
    std::map<std::string, std::string> problems;
  };

  const std::filesystem::path &dataset_folder() const { return dataset_; }
  const std::filesystem::path &split_folder() const { return split_; }
  const std::vector<Object> &object_infos() const { return objects_; }
  const Object &object(const std::string &name) const;
  const Scene &scene(const std::string &name) const;

  // EvaluationDataset
  const char *format() const override { return "bop"; }
  const std::filesystem::path &root() const override { return root_; }
  std::vector<std::string> objects() const override;
  std::vector<std::string> variants() const override;
  bool HasSequence(const std::string &object,
                   const std::string &scene) const override;
  /// Every instance of the object in the scene: "obj_000005",
  /// "obj_000005#2", ... (MeshPath, ModelName and the rest take either).
  std::vector<std::string> SequenceObjects(
      const std::string &object, const std::string &scene) const override;
  std::string ModelName(const std::string &object) const override {
    return BopBaseObjectName(object);
  }
  std::filesystem::path MeshPath(const std::string &object) const override;
  float geometry_unit_in_meter(const std::string &) const override {
    return 0.001f;
  }
  bool IsSymmetric(const std::string &object) const override;
  float ObjectDiameter(const std::string &object) const override;
  Intrinsics SequenceIntrinsics(const std::string &object,
                                const std::string &scene) const override;
  float SequenceDepthScale(const std::string &object,
                           const std::string &scene) const override;
  std::filesystem::path FramePath(const std::string &object,
                                  const std::string &scene,
                                  int index) const override;
  std::filesystem::path DepthPath(const std::string &object,
                                  const std::string &scene,
                                  int index) const override;
  bool HasDepth(const std::string &object,
                const std::string &scene) const override;
  int CountFrames(const std::string &object,
                  const std::string &scene) const override;
  std::vector<Transform3fA> ReadTruth(const std::string &object,
                                      const std::string &scene) const override;
  void CheckSequence(const std::string &object, const std::string &scene,
                     int max_frames) const override;
  bool ResetsOnFailure() const override { return false; }
  bool ScoresAverageDistances() const override { return true; }

 private:
  static int ImageIdAt(const Scene &scene, int index);
  void ReadModelsInfo();
  Scene ReadScene(const std::filesystem::path &folder) const;

  std::filesystem::path root_, dataset_, split_;
  std::vector<Object> objects_;
  std::vector<Scene> scenes_;
};

/// One row of BOP's results format (bop_toolkit's CSV: scene_id, im_id,
/// obj_id, score, R (9 values, row-major), t (3 values, mm), time (s)).
struct BopResultRow {
  int scene_id = 0, im_id = 0, obj_id = 0;
  float score = 1.0f;
  Transform3fA body2camera_pose = Transform3fA::Identity();
  double seconds = -1.0;  ///< per image; -1: not measured
};
/// The rows of an evaluation of `dataset`: every image of every sequence,
/// the first with its starting pose (the truth), score = the tracker's
/// quality (1 where it has none), time = the tracking step.
std::vector<BopResultRow> BopResultRows(const BopDataset &dataset,
                                        const struct EvaluationResult &result);
/// Writes the rows as BOP's results CSV (atomically).
void WriteBopResultsCsv(const std::filesystem::path &path,
                        const std::vector<BopResultRow> &rows);
/// Reads BOP's results CSV (as WriteBopResultsCsv and bop_toolkit write
/// it; a detector's or pose estimator's output): the header line, then one
/// row per pose. A malformed row, a non-finite number or a matrix that is
/// not a rotation is an Error naming the file and line.
std::vector<BopResultRow> ReadBopResultsCsv(const std::filesystem::path &path);
/// The start pose of each sequence (object or instance, scene) from `rows`
/// read from `path` (detections): the row of the scene's first image and
/// the object with the highest score, the k-th highest for its k-th
/// instance. Keys "object/scene". Error naming `path`, the object and the
/// image where a sequence has none.
std::map<std::string, Transform3fA> BopStartPoses(
    const BopDataset &dataset,
    const std::vector<std::pair<std::string, std::string>> &sequences,
    const std::vector<BopResultRow> &rows, const std::filesystem::path &path);

class RbotDataset;
/// Writes an RBOT-layout dataset (e.g. `kinetrack synth`'s) as a BOP
/// dataset at `bop_root`: object k of the RBOT dataset (in its order) is
/// obj_00000k (models/obj_00000k.ply in mm, models_info.json with its
/// diameter and extent, no symmetries), the occluder the object after them;
/// sequence (object k, variant v) is scene k * n_variants + v + 1 of
/// `split`, its frames images 1 .. n (hard links to the RBOT frames where
/// the file system allows, else copies), cam_K and depth_scale per image,
/// the object's pose (and the occluder's in the occlusion variant) in
/// scene_gt.json; camera.json at the root. Returns the scene names, in
/// that order. Scene folders it writes are replaced whole.
std::vector<std::string> WriteBopDatasetFromRbot(
    const RbotDataset &source, const std::vector<std::string> &variants,
    const std::filesystem::path &bop_root, const std::string &split = "test");

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_BOP_DATASET_H_
