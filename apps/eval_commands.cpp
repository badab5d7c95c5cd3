// SPDX-License-Identifier: MIT
// `kinetrack synth` and `kinetrack eval`.
#include <kinetrack/core/error.h>
#include <kinetrack/eval/rbot_evaluator.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/metafile.h>

#include <chrono>
#include <cstdio>
#include <mutex>

#include "cli_common.h"
#include "commands.h"

namespace fs = std::filesystem;

namespace kinetrack::cli {

int RunSynth(const SynthArguments &arguments) {
  SynthOptions options;
  options.objects_directory = arguments.objects_directory;
  options.objects = arguments.objects;
  if (!arguments.variants.empty()) options.variants = arguments.variants;
  options.occluder = arguments.occluder;
  options.n_frames = arguments.frames;
  options.seed = arguments.seed;
  options.speed = arguments.speed;
  options.burst_fraction = arguments.bursts;
  options.distance_per_diameter = arguments.distance_per_diameter;
  options.min_distance = arguments.min_distance;
  options.max_distance = arguments.max_distance;
  options.video_backgrounds = arguments.video_backgrounds;
  options.depth = !arguments.no_depth;
  options.supersampling = arguments.supersampling;
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("rendering sequences");
  GenerateRbotStyleDataset(options, arguments.output, [&](int done, int total) {
    bar.Update(done, total);
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf("synth: %zu objects x %zu variants x %d frames in %s (%.1f s)\n",
              options.objects.size(), options.variants.size(), options.n_frames,
              arguments.output.string().c_str(), seconds);
  return 0;
}

EvaluationOptions MakeEvaluationOptions(const EvalArguments &arguments,
                                        const fs::path &dataset_root) {
  // The preset gives every default; flags only switch things off (or the
  // silhouette checking on) relative to it.
  EvaluationOptions options =
      EvaluationOptions::Preset(ParseEvaluationPreset(arguments.preset),
                                ParseEvaluatedModalities(arguments.modalities));
  options.model_occlusions = arguments.model_occlusions;
  options.measure_occlusions =
      options.measure_occlusions && !arguments.no_measure_occlusions;
  options.region_checking =
      options.region_checking && !arguments.no_region_checking;
  options.silhouette_checking =
      options.silhouette_checking || arguments.silhouette_checking;
  options.n_threads = arguments.threads;
  options.max_frames = arguments.frames;
  options.reset_on_failure = !arguments.no_reset;
  if (arguments.n_corr_iterations > 0)
    options.tracker.n_corr_iterations = arguments.n_corr_iterations;
  if (arguments.n_update_iterations > 0)
    options.tracker.n_update_iterations = arguments.n_update_iterations;
  if (arguments.motion_prediction >= 0.0f)
    options.tracker.motion_prediction = arguments.motion_prediction;
  // Metafile keys override the preset's values; keys left out keep them.
  if (!arguments.region_options.empty())
    options.region =
        ReadOptionsFromMetafile(arguments.region_options, {}, options.region);
  if (!arguments.depth_options.empty())
    options.depth =
        ReadOptionsFromMetafile(arguments.depth_options, {}, options.depth);
  if (!arguments.texture_options.empty())
    options.texture = ReadOptionsFromMetafile(arguments.texture_options, {},
                                              options.texture);
  if (!arguments.tracker_options.empty())
    options.tracker = ReadOptionsFromMetafile(arguments.tracker_options, {},
                                              options.tracker);
  if (!arguments.optimizer_options.empty())
    options.optimizer = ReadOptionsFromMetafile(arguments.optimizer_options,
                                                {}, options.optimizer);
  if (arguments.n_divides > 0) {
    options.region_model.n_divides = arguments.n_divides;
    options.depth_model.n_divides = arguments.n_divides;
  }
  options.model_directory = arguments.models.empty()
                                ? dataset_root / "kinetrack_models"
                                : arguments.models;
  return options;
}

void PrintEvaluation(const EvaluationResult &result) {
  std::printf("\nsuccess rate (%s%s):\n%s",
              EvaluatedModalitiesName(result.modalities),
              result.model_occlusions ? ", occlusions modelled" : "",
              FormatSuccessTable(result).c_str());
  CycleTimings sum;
  size_t n = 0;
  for (const SequenceResult &s : result.sequences) {
    sum.rendering += s.timings.rendering;
    sum.correspondences += s.timings.correspondences;
    sum.optimization += s.timings.optimization;
    sum.results += s.timings.results;
    n += s.frames.size();
  }
  const double frames = std::max<size_t>(1, n);
  std::printf(
      "ms per frame: median %.3f, mean %.3f (rendering %.3f, correspondences "
      "%.3f, optimization %.3f, results %.3f)\n",
      result.MedianMilliseconds(), result.MeanMilliseconds(),
      sum.rendering / frames, sum.correspondences / frames,
      sum.optimization / frames, sum.results / frames);
  const LossDetectionSummary loss = SummarizeLossDetection(result.sequences);
  std::printf(
      "loss detection: %d losses (%d lost frames), %d flagged lost within 3 "
      "frames (%.0f%%); %.2f false alarms per 1000 frames; %d recovered, "
      "after %.1f frames on average\n",
      loss.n_losses, loss.n_lost_frames, loss.n_losses_flagged,
      loss.n_losses ? 100.0 * loss.n_losses_flagged / loss.n_losses : 0.0,
      loss.n_frames ? 1000.0 * loss.n_false_alarm_frames / loss.n_frames : 0.0,
      loss.n_recovered, loss.mean_frames_to_recover);
}

int RunEval(const EvalArguments &arguments) {
  // The output folder is checked before the evaluation, not after it.
  if (!arguments.output.empty()) {
    std::error_code error;
    if (fs::exists(arguments.output, error) &&
        !fs::is_directory(arguments.output, error))
      throw Error("--out must be a folder; this is an existing file",
                  arguments.output);
    fs::create_directories(arguments.output, error);
    if (error)
      throw Error("--out: cannot create the folder: " + error.message(),
                  arguments.output);
  }
  const RbotDataset dataset(arguments.dataset);
  std::vector<std::string> objects = arguments.objects;
  if (objects.empty()) objects = dataset.info().objects;
  std::vector<std::string> variants = arguments.variants;
  if (variants.empty())
    variants.assign(kRbotVariants.begin(), kRbotVariants.end());
  const EvaluationOptions options =
      MakeEvaluationOptions(arguments, dataset.root());
  std::printf(
      "eval: preset %s, %s, %d x %d iterations, motion prediction %.2g, "
      "region checking %s, measured occlusions %s\n",
      arguments.preset.c_str(), EvaluatedModalitiesName(options.modalities),
      options.tracker.n_corr_iterations, options.tracker.n_update_iterations,
      options.tracker.motion_prediction,
      options.region_checking ? "on" : "off",
      options.measure_occlusions ? "on" : "off");

  {
    std::string current;
    ProgressBar bar("models");
    std::mutex mutex;
    PrepareEvaluationModels(dataset, objects, variants, options,
                            [&](const std::string &model, int done, int total) {
                              std::lock_guard<std::mutex> lock(mutex);
                              if (model != current) {
                                current = model;
                                bar = ProgressBar(model);
                              }
                              bar.Update(done, total);
                            });
  }
  const auto start = std::chrono::steady_clock::now();
  const EvaluationResult result = EvaluateRbot(
      dataset, objects, variants, options,
      [](const SequenceResult &s, int done, int total) {
        std::printf("[%2d/%2d] %-16s %-15s %6.1f%% success  %.3f ms/frame\n",
                    done, total, s.object.c_str(), s.variant.c_str(),
                    100.0 * s.success_rate(), s.median_milliseconds());
        std::fflush(stdout);
      });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  PrintEvaluation(result);
  std::printf("evaluated %zu sequences in %.1f s with %d thread(s)\n",
              result.sequences.size(), seconds, options.n_threads);
  if (!arguments.output.empty()) {
    fs::create_directories(arguments.output);
    WriteEvaluationCsv(result, arguments.output / "results.csv");
    WriteEvaluationJson(result, arguments.output / "results.json");
    fs::create_directories(arguments.output / "plots");
    for (const SequenceResult &s : result.sequences)
      PlotSequenceErrors(
          s, options.criterion,
          arguments.output / "plots" / (s.object + "_" + s.variant + ".png"));
    std::printf("wrote results.csv, results.json and plots/ to %s\n",
                arguments.output.string().c_str());
  }
  return 0;
}

}  // namespace kinetrack::cli
