// SPDX-License-Identifier: MIT
// The tracker an evaluation runs, written as a configuration in M3T's YAML
// format (config/generator.h): the evaluator builds every sequence's tracker
// from such a file through the same generator as `kinetrack track`, so the
// evaluated figures are for the code users run, and `kinetrack eval
// --write-configs` hands the same files to users.
#ifndef KINETRACK_EVAL_EVALUATION_CONFIG_H_
#define KINETRACK_EVAL_EVALUATION_CONFIG_H_

#include <kinetrack/eval/rbot_evaluator.h>

#include <filesystem>
#include <string>

namespace kinetrack {

/// Where the configuration's cameras take their images from.
enum class EvaluationCameras {
  /// ExternalColorCamera / ExternalDepthCamera: the evaluator pushes frames.
  kExternal,
  /// LoaderColorCamera / LoaderDepthCamera over the sequence's frames, and a
  /// StaticDetector at the first frame's true pose: `kinetrack track` runs it
  /// as it stands (without RBOT's restarts after failures).
  kLoader,
};

/// The entry names of an evaluation configuration (body `object`, and
/// "occluder" in d_occlusion with model_occlusions).
struct EvaluationConfigNames {
  static constexpr const char *kTracker = "rbot_evaluator";
  static constexpr const char *kColorCamera = "color_camera";
  static constexpr const char *kDepthCamera = "depth_camera";
  static constexpr const char *kOccluder = "occluder";
  static std::string Optimizer(const std::string &body) {
    return body + "_optimizer";
  }
  static std::string Texture(const std::string &body) {
    return body + "_texture";
  }
};

/// Whether the sequence is tracked with the occluder as a second body.
bool EvaluationTracksOccluder(const EvaluationDataset &dataset,
                              const EvaluationOptions &options,
                              const std::string &variant);

/// Writes `<directory>/config.yaml` and one metafile per entry that has
/// options (every key written, so the file states each value used) for
/// sequence (object, variant) of `dataset`; returns the configuration's
/// path. Model entries point at the evaluation's model caches
/// (options.model_directory). Creates `directory`; files of the same name in
/// it are replaced. Loader cameras need frames numbered consecutively
/// (`<prefix><zero-padded index>.<extension>`).
std::filesystem::path WriteEvaluationConfig(
    const EvaluationDataset &dataset, const std::string &object,
    const std::string &variant, const EvaluationOptions &options,
    EvaluationCameras cameras, const std::filesystem::path &directory);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_EVALUATION_CONFIG_H_
