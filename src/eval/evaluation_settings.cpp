// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/eval/bop_dataset.h>
#include <kinetrack/eval/evaluation_settings.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <set>

namespace fs = std::filesystem;

namespace kinetrack {

namespace {
std::string JoinNames(const std::vector<std::string> &names) {
  std::string text;
  for (size_t i = 0; i < names.size() && i < 20; ++i)
    text += (i ? ", " : "") + names[i];
  if (names.size() > 20) text += ", ...";
  return text;
}
}  // namespace

EvaluationOptions MakeEvaluationOptions(const EvaluationSettings &settings,
                                        const fs::path &dataset_root) {
  // The preset gives every default; switches only turn things off (or the
  // silhouette checking on) relative to it.
  EvaluationOptions options =
      EvaluationOptions::Preset(ParseEvaluationPreset(settings.preset),
                                ParseEvaluatedModalities(settings.modalities));
  options.model_occlusions = settings.model_occlusions;
  options.measure_occlusions =
      options.measure_occlusions && !settings.no_measure_occlusions;
  options.region_checking =
      options.region_checking && !settings.no_region_checking;
  options.silhouette_checking =
      options.silhouette_checking || settings.silhouette_checking;
  options.n_threads = settings.threads;
  options.max_frames = settings.frames;
  options.reset_on_failure = !settings.no_reset && !settings.cold_start;
  options.cold_start = settings.cold_start;
  options.keep_results_on_error = settings.keep_results_on_error;
  options.detect_every = settings.detect_every;
  if (settings.detector == "color")
    options.detector = EvaluationOptions::Detector::kColor;
  else if (settings.detector == "depth")
    options.detector = EvaluationOptions::Detector::kDepth;
  else
    throw Error("must be color or depth, got '" + settings.detector + "'", "",
                "detector");
  options.reset_occluder_every_frame = !settings.free_occluder;
  if (settings.n_corr_iterations > 0)
    options.tracker.n_corr_iterations = settings.n_corr_iterations;
  if (settings.n_update_iterations > 0)
    options.tracker.n_update_iterations = settings.n_update_iterations;
  if (settings.motion_prediction >= 0.0f)
    options.tracker.motion_prediction = settings.motion_prediction;
  // Metafile keys override the preset's values; keys left out keep them.
  if (!settings.region_options.empty())
    options.region =
        ReadOptionsFromMetafile(settings.region_options, {}, options.region);
  if (!settings.depth_options.empty())
    options.depth =
        ReadOptionsFromMetafile(settings.depth_options, {}, options.depth);
  if (!settings.texture_options.empty())
    options.texture =
        ReadOptionsFromMetafile(settings.texture_options, {}, options.texture);
  if (!settings.tracker_options.empty())
    options.tracker =
        ReadOptionsFromMetafile(settings.tracker_options, {}, options.tracker);
  if (!settings.optimizer_options.empty())
    options.optimizer = ReadOptionsFromMetafile(settings.optimizer_options, {},
                                                options.optimizer);
  if (!settings.detector_options.empty()) {
    if (options.detector == EvaluationOptions::Detector::kColor)
      options.color_detector = ReadOptionsFromMetafile(
          settings.detector_options, {}, options.color_detector);
    else
      options.depth_detector = ReadOptionsFromMetafile(
          settings.detector_options, {}, options.depth_detector);
  }
  if (!settings.model_options.empty()) {
    options.region_model = ReadOptionsFromMetafile(settings.model_options, {},
                                                   options.region_model);
    options.depth_model = ReadOptionsFromMetafile(settings.model_options, {},
                                                  options.depth_model);
  }
  if (settings.n_divides > 0) {
    options.region_model.n_divides = settings.n_divides;
    options.depth_model.n_divides = settings.n_divides;
  }
  options.model_directory = settings.models.empty()
                                ? dataset_root / "kinetrack_models"
                                : settings.models;
  options.Validate();
  return options;
}

namespace {
std::string DescribeScoring(const EvaluationDataset &dataset) {
  const AverageDistanceScoring scoring = dataset.ScoringOfAverageDistances();
  char text[120];
  std::snprintf(text, sizeof(text),
                " add_max_threshold=%a add_relative_to_diameter=%d "
                "axis_errors=%d",
                static_cast<double>(scoring.max_threshold),
                scoring.relative_to_diameter ? 1 : 0,
                dataset.ScoresAxisErrors() ? 1 : 0);
  return text;
}

}  // namespace

bool ParseScoring(const std::string &settings, AverageDistanceScoring *scoring,
                  bool *axis_errors) {
  const size_t at = settings.find(" add_max_threshold=");
  if (at == std::string::npos) return false;
  double threshold = 0.0;
  int relative = 0, axes = 0;
  if (std::sscanf(settings.c_str() + at,
                  " add_max_threshold=%la add_relative_to_diameter=%d "
                  "axis_errors=%d",
                  &threshold, &relative, &axes) != 3 ||
      !(threshold > 0.0))
    return false;
  scoring->max_threshold = static_cast<float>(threshold);
  scoring->relative_to_diameter = relative != 0;
  *axis_errors = axes != 0;
  return true;
}

std::string DescribeEvaluationSettings(const EvaluationSettings &settings,
                                       const fs::path &dataset_root) {
  auto file = [](const char *key, const fs::path &path) -> std::string {
    if (path.empty()) return "";
    Hasher hasher;
    hasher.Add(ReadFileToString(path));
    char digest[32];
    std::snprintf(digest, sizeof(digest), "%016llx",
                  static_cast<unsigned long long>(hasher.digest()));
    return std::string(" ") + key + "=" + digest;
  };
  char numbers[160];
  std::snprintf(numbers, sizeof(numbers),
                " frames=%d n_corr_iterations=%d n_update_iterations=%d "
                "n_divides=%d motion_prediction=%a",
                settings.frames, settings.n_corr_iterations,
                settings.n_update_iterations, settings.n_divides,
                static_cast<double>(settings.motion_prediction));
  return "dataset=" + fs::weakly_canonical(dataset_root).string() +
         " preset=" + settings.preset + " modalities=" + settings.modalities +
         " model_occlusions=" + std::to_string(settings.model_occlusions) +
         " no_measure_occlusions=" +
         std::to_string(settings.no_measure_occlusions) +
         " no_region_checking=" + std::to_string(settings.no_region_checking) +
         " silhouette_checking=" +
         std::to_string(settings.silhouette_checking) +
         " no_reset=" + std::to_string(settings.no_reset) +
         " cold_start=" + std::to_string(settings.cold_start) +
         (settings.detect_every > 0
              ? " detect_every=" + std::to_string(settings.detect_every)
              : std::string()) +
         (settings.cold_start || settings.detect_every > 0
              ? " detector=" + settings.detector
              : std::string()) +
         " free_occluder=" + std::to_string(settings.free_occluder) + numbers +
         file("region_options", settings.region_options) +
         file("depth_options", settings.depth_options) +
         file("texture_options", settings.texture_options) +
         file("optimizer_options", settings.optimizer_options) +
         file("tracker_options", settings.tracker_options) +
         file("model_options", settings.model_options) +
         file("detector_options", settings.detector_options) +
         file("init_poses", settings.init_poses);
}

std::string DescribeEvaluationSettings(const EvaluationSettings &settings,
                                       const EvaluationDataset &dataset) {
  return DescribeEvaluationSettings(settings, dataset.root()) +
         DescribeScoring(dataset);
}

void ResolveStartPoses(
    const EvaluationSettings &settings, const EvaluationDataset &dataset,
    const std::vector<std::pair<std::string, std::string>> &sequences,
    EvaluationOptions *options) {
  if (settings.init_poses.empty()) return;
  const auto *bop = dynamic_cast<const BopDataset *>(&dataset);
  if (!bop)
    throw Error(std::string("start poses from a file need the BOP layout, "
                            "this is ") +
                    dataset.format(),
                settings.init_poses, "init_poses");
  options->start_poses =
      BopStartPoses(*bop, sequences, ReadBopResultsCsv(settings.init_poses),
                    settings.init_poses);
}

std::vector<std::string> EvaluationSequenceNames(
    const std::vector<std::string> &objects,
    const std::vector<std::string> &variants) {
  std::vector<std::string> names;
  for (const std::string &object : objects)
    for (const std::string &variant : variants)
      names.push_back(object + "/" + variant);
  return names;
}

void ResolveObjectsAndVariants(const EvaluationDataset &dataset,
                               std::vector<std::string> *objects,
                               std::vector<std::string> *variants) {
  if (objects->empty()) *objects = dataset.objects();
  if (variants->empty()) *variants = dataset.variants();
  const std::vector<std::string> known = dataset.objects();
  for (const std::string &object : *objects)
    if (std::find(known.begin(), known.end(), dataset.ModelName(object)) ==
        known.end())
      throw Error("the dataset has no object '" + object + "' (it has " +
                      JoinNames(known) + ")",
                  dataset.root());
  for (const auto *list : {objects, variants}) {
    std::set<std::string> seen;
    for (const std::string &name : *list)
      if (!seen.insert(name).second)
        throw Error("'" + name + "' is listed twice", dataset.root());
  }
}

EvaluationPart EvaluateShard(const EvaluationDataset &dataset,
                             std::vector<std::string> objects,
                             std::vector<std::string> variants,
                             const EvaluationSettings &settings,
                             const EvaluationProgress &progress,
                             const ModelGenerationProgress &model_progress,
                             std::function<bool()> stop_requested) {
  ResolveObjectsAndVariants(dataset, &objects, &variants);
  EvaluationOptions options = MakeEvaluationOptions(settings, dataset.root());
  options.stop_requested = std::move(stop_requested);
  // The protocol's reset rule (YCB-Video/BOP tracking never restarts).
  if (!dataset.ResetsOnFailure()) options.reset_on_failure = false;
  const std::vector<std::pair<std::string, std::string>> sequences =
      EvaluationSequences(dataset, objects, variants);
  ResolveStartPoses(settings, dataset, sequences, &options);
  EvaluationPart part;
  part.settings = DescribeEvaluationSettings(settings, dataset);
  for (const auto &[object, variant] : sequences)
    part.all_sequences.push_back(object + "/" + variant);
  part.shard = settings.shard;
  part.n_shards = settings.n_shards;
  const std::vector<int> share = ShardSequenceIndices(
      static_cast<int>(part.all_sequences.size()), settings.shard,
      settings.n_shards);
  std::vector<std::pair<std::string, std::string>> selected;
  for (int index : share) selected.push_back(sequences[index]);
  // Only this shard's objects' models are generated.
  part.result = EvaluateRbotSequences(dataset, selected, options, progress,
                                      model_progress);
  return part;
}

}  // namespace kinetrack
