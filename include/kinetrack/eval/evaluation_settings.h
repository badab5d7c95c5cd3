// SPDX-License-Identifier: MIT
// The settings of an evaluation as `kinetrack eval`, Python's kinetrack.eval
// and Dask workers name them (a preset, switches, metafiles of parameters),
// turned into EvaluationOptions in one place so that every entry point
// evaluates the same tracker for the same settings.
#ifndef KINETRACK_EVAL_EVALUATION_SETTINGS_H_
#define KINETRACK_EVAL_EVALUATION_SETTINGS_H_

#include <kinetrack/eval/rbot_evaluator.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace kinetrack {

struct EvaluationSettings {
  /// kinetrack (default), m3t-rbot, m3t-ycb or m3t-opt (M3T's RBOT,
  /// YCB-Video or OPT evaluator, key by key).
  std::string preset = "kinetrack";
  std::string modalities = "region";
  bool model_occlusions = false;
  bool no_measure_occlusions = false;
  bool no_region_checking = false;
  bool silhouette_checking = false;
  bool no_reset = false;
  /// No pose at all: detection from colour, then relocalisation (implies
  /// no_reset).
  bool cold_start = false;
  /// Detection from no pose on every Nth frame instead of tracking
  /// (`kinetrack eval --detect-every N`; 0: off).
  int detect_every = 0;
  /// The global detector of cold_start and detect_every: "color"
  /// (ColorGlobalDetector) or "depth" (DepthGlobalDetector).
  std::string detector = "color";
  bool free_occluder = false;  ///< reset the occluder only when it fails
  int threads = 1;
  int frames = -1;
  int n_corr_iterations = 0;        ///< 0: the preset's
  int n_update_iterations = 0;      ///< 0: the preset's
  int n_divides = 0;                ///< 0: the preset's
  float motion_prediction = -1.0f;  ///< < 0: the preset's
  /// M3T-format metafiles with parameters (empty: the preset's); keys they
  /// leave out keep the preset's values.
  std::filesystem::path region_options, depth_options, texture_options,
      optimizer_options, tracker_options;
  /// RegionModel / DepthModel metafile keys (e.g. image_size,
  /// contour_normal_radius, n_points) for both models; empty: the preset's.
  /// The models' cache names stay the same: a changed key regenerates them.
  std::filesystem::path model_options;
  /// Keys of the global detector of cold_start and detect_every
  /// (ColorGlobalDetector's or DepthGlobalDetector's, as `detector` says;
  /// the colour detector's distances and template_path stay the
  /// evaluation's).
  std::filesystem::path detector_options;
  /// BOP results CSV (a detector's poses, `kinetrack eval --init-poses`):
  /// each sequence starts from its object's pose in the scene's first image
  /// instead of the truth (BOP layout only; empty: the truth).
  std::filesystem::path init_poses;
  /// Model caches (empty: `<dataset>/kinetrack_models`).
  std::filesystem::path models;
  /// This run evaluates shard `shard` of `n_shards` (every n_shards-th
  /// sequence of objects x variants).
  int shard = 1, n_shards = 1;
  /// EvaluationOptions::keep_results_on_error (results are not changed by
  /// it, so it is not part of the description).
  bool keep_results_on_error = false;
};

/// The preset's options with the settings applied. Throws Error for an
/// unknown preset or modality name, an unreadable options metafile or a
/// value out of range.
EvaluationOptions MakeEvaluationOptions(
    const EvaluationSettings &settings,
    const std::filesystem::path &dataset_root);

/// One line naming every setting that changes results (not threads, shards
/// or where models are cached): options metafiles by a hash of their text.
/// Parts of one evaluation carry it so that parts of different ones are
/// never merged.
std::string DescribeEvaluationSettings(
    const EvaluationSettings &settings,
    const std::filesystem::path &dataset_root);

/// The line of an evaluation on `dataset`: the settings as above, then how
/// the dataset's protocol scores (its AUC of ADD, whether it reports
/// per-axis errors), so that `kinetrack eval --merge` prints the tables the
/// dataset's own run prints. Parts carry this line.
std::string DescribeEvaluationSettings(const EvaluationSettings &settings,
                                       const EvaluationDataset &dataset);
/// The scoring at the end of such a line; false (outputs untouched) for a
/// line without one (parts written before it).
bool ParseScoring(const std::string &settings, AverageDistanceScoring *scoring,
                  bool *axis_errors);

/// "object/variant" for objects x variants, in the evaluation's order.
std::vector<std::string> EvaluationSequenceNames(
    const std::vector<std::string> &objects,
    const std::vector<std::string> &variants);

/// The objects and variants an evaluation covers: the lists as given, or all
/// objects and the default variants of the dataset (RBOT: its four; BOP:
/// every scene) where a list is empty. Throws Error for a name listed twice
/// or an object the dataset does not have.
void ResolveObjectsAndVariants(const EvaluationDataset &dataset,
                               std::vector<std::string> *objects,
                               std::vector<std::string> *variants);

/// With settings.init_poses, each sequence's start pose from that BOP
/// results CSV (BopStartPoses) into options->start_poses, before any model
/// is generated; the evaluation and the written configurations both start
/// there. Error naming the file on another layout, or for a bad file.
void ResolveStartPoses(
    const EvaluationSettings &settings, const EvaluationDataset &dataset,
    const std::vector<std::pair<std::string, std::string>> &sequences,
    EvaluationOptions *options);

/// Evaluates this settings' shard of the sequences of objects x variants
/// (ResolveObjectsAndVariants, EvaluationSequences) under the dataset's
/// protocol and returns it as a part of the whole evaluation
/// (EvaluationPart).
EvaluationPart EvaluateShard(const EvaluationDataset &dataset,
                             std::vector<std::string> objects,
                             std::vector<std::string> variants,
                             const EvaluationSettings &settings,
                             const EvaluationProgress &progress = {},
                             const ModelGenerationProgress &model_progress = {},
                             std::function<bool()> stop_requested = {});

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_EVALUATION_SETTINGS_H_
