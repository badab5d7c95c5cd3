// SPDX-License-Identifier: MIT
// The RBOT evaluation protocol (Tjaden et al., TPAMI 2019, as also run by
// M3T's evaluator): each sequence starts from the ground-truth pose on
// frame 0; every later frame is tracked and counts as a success when the
// translation error is below 5 cm and the rotation error below 5 degrees;
// after a failure the body is reset to the ground truth of that frame and
// its modalities restart there. The success rate is successes over the
// frames tracked (all but the first).
#ifndef KINETRACK_EVAL_RBOT_EVALUATOR_H_
#define KINETRACK_EVAL_RBOT_EVALUATOR_H_

#include <kinetrack/eval/metrics.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/modality/texture_modality.h>
#include <kinetrack/model/model.h>
#include <kinetrack/optim/optimizer.h>
#include <kinetrack/tracker/tracker.h>

#include <filesystem>
#include <functional>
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

/// Named evaluation settings (`kinetrack eval --preset`).
enum class EvaluationPreset {
  kKinetrack,  ///< kinetrack's defaults (the classes' defaults, region checking)
  /// M3T's RBOT evaluator (examples/evaluate_rbot_dataset.cpp and
  /// rbot_evaluator.cpp of DLR-RM/3DObjectTracking), key by key: the
  /// reference run beside kinetrack's figures.
  kM3TRbot,
};
/// "kinetrack" or "m3t-rbot"; ParseEvaluationPreset throws Error naming the
/// valid names.
const char *EvaluationPresetName(EvaluationPreset preset);
EvaluationPreset ParseEvaluationPreset(const std::string &name);

struct EvaluationOptions {
  EvaluatedModalities modalities = EvaluatedModalities::kRegion;
  /// In d_occlusion, also track the occluding object and let each body's
  /// modalities know where the other one hides it (renderers of both).
  bool model_occlusions = false;
  /// With depth images, region lines whose depth shows something in front of
  /// the body are not used (M3T's measure_occlusions).
  bool measure_occlusions = true;
  /// Validate region lines against a region-id silhouette rendered close to
  /// the current estimate (M3T's use_region_checking). On by default: on the
  /// dev sets +0.6% success (+1.2% at 1.8x speed) for about 0.15 ms per
  /// frame (docs/eval.md).
  bool region_checking = true;
  /// Validate depth points against a body-id silhouette (M3T's
  /// use_silhouette_checking); off by default (+0.1% for 0.2 ms).
  bool silhouette_checking = false;
  TrackerOptions tracker;
  RegionModalityOptions region;
  DepthModalityOptions depth;
  TextureModalityOptions texture;
  OptimizerOptions optimizer;
  ModelOptions region_model, depth_model;  ///< model_path is set per object
  /// Model caches: <model_directory>/<object>_{region,depth}_model.bin.
  std::filesystem::path model_directory;
  SuccessCriterion criterion;
  /// RBOT's protocol restarts the tracker at the true pose after every
  /// failed frame; false runs each sequence from the first frame's pose
  /// only, as a robot would (`kinetrack eval --no-reset`).
  bool reset_on_failure = true;
  int n_threads = 1;    ///< sequences tracked at once; 0: one per core
  int max_frames = -1;  ///< per sequence, -1: all
  /// Defaults tuned on kinetrack's synthetic dev sets (see docs/eval.md).
  static EvaluationOptions Tuned(EvaluatedModalities modalities);
  /// The settings of a preset.
  static EvaluationOptions Preset(EvaluationPreset preset,
                                  EvaluatedModalities modalities);
  void Validate() const;
};

struct FrameResult {
  int frame = 0;
  PoseError error;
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
  std::vector<FrameResult> frames;  ///< frames 1 .. n-1
  int n_success = 0;
  CycleTimings timings;  ///< per-phase sums over the tracked frames
  /// Of timings.correspondences and .results: texture keypoint detection
  /// and matching, summed over the tracked frames (0 without texture).
  double texture_detection = 0.0, texture_matching = 0.0;
  double total_milliseconds = 0.0;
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
  /// Frame-weighted success over the sequences matching the filters (empty:
  /// any).
  double SuccessRate(const std::string &object = "",
                     const std::string &variant = "") const;
  double MedianMilliseconds() const;  ///< over all tracked frames
  double MeanMilliseconds() const;
};

using EvaluationProgress =
    std::function<void(const SequenceResult &finished, int done, int total)>;
using ModelGenerationProgress = std::function<void(
    const std::string &model_name, int views_done, int views_total)>;

/// Generates (or loads and validates) the models the evaluation needs,
/// once per object, before sequences are tracked in parallel.
void PrepareEvaluationModels(const RbotDataset &dataset,
                             const std::vector<std::string> &objects,
                             const std::vector<std::string> &variants,
                             const EvaluationOptions &options,
                             const ModelGenerationProgress &progress = {});

/// Evaluates objects x variants. Results do not depend on n_threads.
/// Throws Error for a missing sequence, mesh or (for depth) depth images.
EvaluationResult EvaluateRbot(const RbotDataset &dataset,
                              const std::vector<std::string> &objects,
                              const std::vector<std::string> &variants,
                              const EvaluationOptions &options,
                              const EvaluationProgress &progress = {});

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
/// A text table: objects as rows, variants as columns, success in percent.
std::string FormatSuccessTable(const EvaluationResult &result);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_RBOT_EVALUATOR_H_
