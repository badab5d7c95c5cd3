// SPDX-License-Identifier: MIT
// Parameter studies (`kinetrack study GRID.yaml`, kinetrack.study in Python,
// on Dask with kinetrack.dask): the grid file names a dataset, the
// evaluation's base settings and, per class, metafile keys with the values
// to try; every combination is one evaluation. M3T's evaluators run such
// studies by editing code.
//
//   %YAML:1.2
//   dataset: "dev_x"                 # relative to this file
//   objects: [ creamer, tv_remote ]  # optional (default: all)
//   variants: [ a_regular ]          # optional (default: the four)
//   preset: kinetrack                # and the other settings of eval
//   modalities: region
//   grid:
//     RegionModality: { n_lines_max: [ 100, 200 ], function_amplitude: [ 0.36,
//     0.43 ] } Tracker: { n_corr_iterations: [ 5, 7 ] }
//
// Classes: RegionModality, DepthModality, TextureModality, Optimizer and
// Tracker (their metafile keys, docs/config.md). Every setting is checked
// before the first evaluation runs.
#ifndef KINETRACK_EVAL_STUDY_H_
#define KINETRACK_EVAL_STUDY_H_

#include <kinetrack/eval/evaluation_settings.h>

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack {

/// The base settings of a study's evaluations (the grid file's top level).
struct StudyOptions {
  std::filesystem::path dataset;      ///< required; relative to the grid file
  std::vector<std::string> objects;   ///< evaluated (empty: all)
  std::vector<std::string> variants;  ///< evaluated (empty: all)
  /// Base settings: "kinetrack" (the defaults) or "m3t-rbot".
  std::string preset = "kinetrack";
  /// region, depth, texture, region_depth, region_texture or all.
  std::string modalities = "region";
  /// {focused_depth_renderer: name}: drop points hidden behind other rendered
  /// bodies.
  bool model_occlusions = false;
  /// {depth_camera: name} (RegionModality) or 0/1 (DepthModality metafile):
  /// drop points hidden in measured depth.
  bool measure_occlusions = true;
  bool region_checking = true;       ///< EvaluationOptions::region_checking
  bool silhouette_checking = false;  ///< EvaluationOptions::silhouette_checking
  bool reset_on_failure = true;      ///< EvaluationOptions::reset_on_failure
  int frames = -1;                   ///< frames per sequence (-1: all)
  /// Icosahedron subdivisions for the views (4: 2562 views; 0: the
  /// preset's).
  int n_divides = 0;
  int threads = 1;  ///< sequences evaluated at a time
  /// Model caches (empty: `<dataset>/kinetrack_models`).
  std::filesystem::path models;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Required("dataset", &dataset);
    v.Optional("objects", &objects);
    v.Optional("variants", &variants);
    v.Optional("preset", &preset);
    v.Optional("modalities", &modalities);
    v.Optional("model_occlusions", &model_occlusions);
    v.Optional("measure_occlusions", &measure_occlusions);
    v.Optional("region_checking", &region_checking);
    v.Optional("silhouette_checking", &silhouette_checking);
    v.Optional("reset_on_failure", &reset_on_failure);
    v.Optional("frames", &frames);
    v.Optional("n_divides", &n_divides);
    v.Optional("threads", &threads);
    v.Optional("models", &models);
    v.Ignore("grid");
  }
};

/// One swept key: "RegionModality.n_lines_max" and its values as YAML text.
struct StudyParameter {
  std::string group, key;
  std::vector<std::string> values;
  std::string name() const { return group + "." + key; }
};

struct StudyPlan {
  std::filesystem::path grid_path;
  StudyOptions options;
  std::vector<StudyParameter> parameters;
  /// Per setting: the index of each parameter's value (the first parameter
  /// varies slowest).
  std::vector<std::vector<int>> combinations;
  /// Per setting: the evaluation settings, whose options metafiles hold the
  /// setting's values (written under `<out>/settings/setting_<i>/`).
  std::vector<EvaluationSettings> settings;
};

/// Reads the grid, writes every setting's option metafiles under `out` and
/// checks every setting (its options as the evaluation will read them).
/// Throws Error naming the grid file and key, or the setting and key.
StudyPlan PlanStudy(const std::filesystem::path &grid_path,
                    const std::filesystem::path &out);

/// study.csv (one row per setting: its values, success, timings), study.md
/// (the same as a table) and study.png (success against time per frame).
/// `results[i]` is setting i's.
void WriteStudyReport(const StudyPlan &plan,
                      const std::vector<EvaluationResult> &results,
                      const std::filesystem::path &out);
std::string FormatStudyTable(const StudyPlan &plan,
                             const std::vector<EvaluationResult> &results);

}  // namespace kinetrack

#endif  // KINETRACK_EVAL_STUDY_H_
