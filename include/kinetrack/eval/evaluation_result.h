// SPDX-License-Identifier: MIT
// Results of an evaluation and their reports: per-frame errors, per-sequence
// rows (CSV), the JSON summary, plots and the success table; a lossless text
// form of results that shards of one evaluation (`kinetrack eval --shard`),
// Python pickles and Dask workers exchange, and the merge of such parts.
#ifndef KINETRACK_EVAL_EVALUATION_RESULT_H_
#define KINETRACK_EVAL_EVALUATION_RESULT_H_

#include <kinetrack/eval/metrics.h>
#include <kinetrack/tracker/tracker.h>

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack {

enum class EvaluatedModalities {
  kRegion,
  kDepth,
  kRegionAndDepth,
  kTexture,
  kRegionAndTexture,
  kRegionDepthAndTexture,
};
/// "region", "depth", "region_depth", "texture", "region_texture" or
/// "region_depth_texture".
const char *EvaluatedModalitiesName(EvaluatedModalities modalities);
/// Throws Error for anything but the names above.
EvaluatedModalities ParseEvaluatedModalities(const std::string &name);
/// Which modalities a combination runs.
bool UsesRegion(EvaluatedModalities modalities);
bool UsesDepth(EvaluatedModalities modalities);
bool UsesTexture(EvaluatedModalities modalities);

struct FrameResult {
  int frame = 0;
  /// The tracked pose (body2camera, or body2world of the first camera).
  Transform3fA body2camera_pose = Transform3fA::Identity();
  PoseError error;
  /// ADD and ADD-S against the truth, m (-1 where the dataset's protocol
  /// does not score them, EvaluationDataset::ScoresAverageDistances).
  float add = -1.0f, add_s = -1.0f;
  /// Errors per camera axis and Euler angle (the Choi dataset's metric).
  AxisErrors axis_errors;
  bool success = false;
  double milliseconds = 0.0;  ///< tracking step (images already loaded)
  float quality = -1.0f;      ///< the tracker's quality of the step
  bool flagged_lost = false;  ///< the tracker's state was `lost` after it
};

/// How well the tracker knows when it is lost, over sequences (frames that
/// fail the criterion count as truly lost).
struct LossDetectionSummary {
  int n_frames = 0, n_lost_frames = 0;
  /// Losses (runs of lost frames) and those flagged within 3 frames of
  /// their start, or before they ended if shorter.
  int n_losses = 0, n_losses_flagged = 0;
  /// Frames flagged lost whose pose was fine.
  int n_false_alarm_frames = 0;
  /// Mean length of the lost runs that ended in a success (frames to
  /// recover; no-reset runs only).
  double mean_frames_to_recover = 0.0;
  int n_recovered = 0;
};
LossDetectionSummary SummarizeLossDetection(
    const std::vector<struct SequenceResult> &sequences);

struct SequenceResult {
  std::string object, variant;
  /// The object is symmetric: ADD(-S) takes ADD-S (the dataset's models'
  /// symmetries, EvaluationDataset::IsSymmetric).
  bool symmetric = false;
  /// The object's diameter, m (0: not known; OPT scores ADD relative to it).
  float diameter = 0.0f;
  std::vector<FrameResult> frames;  ///< frames 1 .. n-1
  int n_success = 0;
  CycleTimings timings;  ///< per-phase sums over the tracked frames
  /// Of timings.correspondences and .results: texture keypoint detection
  /// and matching, summed over the tracked frames (0 without texture).
  double texture_detection = 0.0, texture_matching = 0.0;
  double total_milliseconds = 0.0;
  /// False for a sequence an interruption stopped before its last frame.
  bool complete = true;
  double success_rate() const {
    return frames.empty() ? 0.0
                          : static_cast<double>(n_success) / frames.size();
  }
  double mean_milliseconds() const {
    return frames.empty() ? 0.0 : total_milliseconds / frames.size();
  }
  double median_milliseconds() const;
};

struct EvaluationResult {
  EvaluatedModalities modalities = EvaluatedModalities::kRegion;
  bool model_occlusions = false;
  std::vector<SequenceResult> sequences;  ///< objects x variants, in order
  /// Stopped early (EvaluationOptions::stop_requested): `sequences` holds
  /// only the sequences tracked to their end, of `n_planned`.
  bool interrupted = false;
  int n_planned = 0;
  /// A sequence failed (a corrupt frame, say) and the evaluation kept its
  /// results (EvaluationOptions::keep_results_on_error): the first error.
  /// `interrupted` is then set too and `sequences` holds those tracked to
  /// their end.
  std::string error;
  /// Frame-weighted success over the sequences matching the filters (empty:
  /// any).
  double SuccessRate(const std::string &object = "",
                     const std::string &variant = "") const;
  double MedianMilliseconds() const;  ///< over all tracked frames
  double MeanMilliseconds() const;
};

/// Per sequence rows: success, timings.
void WriteEvaluationCsv(const EvaluationResult &result,
                        const std::filesystem::path &path);
/// Summary, per-sequence results and per-frame errors.
void WriteEvaluationJson(const EvaluationResult &result,
                         const std::filesystem::path &path);
/// A PNG of per-frame translation and rotation errors with the thresholds.
void PlotSequenceErrors(const SequenceResult &sequence,
                        const SuccessCriterion &criterion,
                        const std::filesystem::path &path);
/// A text table: objects as rows, variants as columns, success in percent
/// ("-" where an object has no sequence in a variant).
std::string FormatSuccessTable(const EvaluationResult &result);

/// Areas under the accuracy curves of ADD, ADD-S and ADD(-S) (ADD-S for
/// symmetric objects, ADD for the others) up to a threshold, as YCB-Video
/// tables report them (PoseCNN, Xiang et al. 2018: 10 cm), per object over
/// all its frames, in [0, 1].
struct AverageDistanceSummary {
  std::string object;  ///< "all" for the last row: every frame
  int n_frames = 0;
  bool symmetric = false;
  float add_auc = 0.0f, add_s_auc = 0.0f, add_or_add_s_auc = 0.0f;
  float mean_add = 0.0f, mean_add_s = 0.0f;  ///< m
};
/// One row per object in result order and "all" last; empty when no frame
/// has ADD (EvaluationDataset::ScoresAverageDistances). With
/// `relative_to_diameter`, errors are divided by each sequence's diameter
/// first (OPT: up to 0.2 diameters; empty unless every sequence has one).
std::vector<AverageDistanceSummary> SummarizeAverageDistances(
    const EvaluationResult &result, float max_threshold = 0.1f,
    bool relative_to_diameter = false);
/// Those rows as a text table (AUC in percent).
std::string FormatAverageDistanceTable(
    const std::vector<AverageDistanceSummary> &rows, float max_threshold,
    bool relative_to_diameter = false);

/// RMS errors per axis over a sequence's frames, as the Choi dataset's
/// tables report them (Choi and Christensen 2013; M3T's Choi evaluator):
/// translation along x, y, z (m) and Euler angles about x, y, z (rad), and
/// the means of the three.
struct AxisErrorSummary {
  std::string object, variant;  ///< "average" (object) for the last row
  int n_frames = 0;
  Eigen::Vector3f rms_translation = Eigen::Vector3f::Zero();
  Eigen::Vector3f rms_euler = Eigen::Vector3f::Zero();
  float mean_translation() const { return rms_translation.mean(); }
  float mean_rotation() const { return rms_euler.mean(); }
};
/// One row per sequence in result order, then "average": the mean of the
/// sequences' rows (as M3T averages its bodies). Empty without frames.
std::vector<AxisErrorSummary> SummarizeAxisErrors(
    const EvaluationResult &result);
/// Those rows as a text table (mm and degrees).
std::string FormatAxisErrorTable(const std::vector<AxisErrorSummary> &rows);

/// The CSV's columns, and its rows as text (WriteEvaluationCsv writes
/// exactly these).
const std::vector<std::string> &EvaluationCsvColumns();
std::vector<std::vector<std::string>> EvaluationCsvRows(
    const EvaluationResult &result);

/// One part of an evaluation: the results of some of its sequences, which
/// sequences the whole evaluation has, and the settings that produced them
/// (so that parts of different evaluations are never merged).
struct EvaluationPart {
  std::string settings;  ///< a description of every setting (free text)
  /// "object/variant" of every sequence of the whole evaluation, in order.
  std::vector<std::string> all_sequences;
  int shard = 1, n_shards = 1;  ///< this part is shard `shard` of `n_shards`
  EvaluationResult result;      ///< this part's sequences, in order
};
/// The file of a part in an evaluation's output folder (--shard, --merge,
/// studies, Python's EvaluationResult.write).
inline constexpr const char *kEvaluationPartFile = "part.kteval";
/// Writes `out`/results.csv, results.json and plots/ for `part.result`, and
/// with `with_part` also `out`/part.kteval, as `kinetrack eval --out` does.
void WriteEvaluationOutputs(const EvaluationPart &part,
                            const SuccessCriterion &criterion,
                            const std::filesystem::path &out, bool with_part);
/// Lossless text (numbers as hexadecimal floats): Parse(Serialize(p)) == p.
std::string SerializeEvaluationPart(const EvaluationPart &part);
/// Throws Error naming `source` for text that is not a serialized part.
EvaluationPart ParseEvaluationPart(const std::string &text,
                                   const std::filesystem::path &source);
/// The sequences of a shard of `n_shards`: every n_shards-th of `n_total`,
/// starting at shard - 1 (shard in 1..n_shards).
std::vector<int> ShardSequenceIndices(int n_total, int shard, int n_shards);
/// Joins parts into the result of the whole evaluation, sequences in the
/// evaluation's order. Every part must have the same settings, sequence list
/// and n_shards; each shard 1..n_shards must appear exactly once (or, with
/// n_shards = 0 parts, every sequence exactly once). Throws Error naming the
/// offending part (`sources`, one per part) otherwise.
EvaluationResult MergeEvaluationParts(
    const std::vector<EvaluationPart> &parts,
    const std::vector<std::filesystem::path> &sources);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_EVALUATION_RESULT_H_
