// SPDX-License-Identifier: MIT
// Trackers from YAML in M3T's format: one top-level key per class, each a
// list of entries with a name, an optional (or required) metafile_path and
// references to other entries by name. Metafile paths are relative to the
// file that names them; parameters in metafiles have the code's names.
// Missing or wrong-kind references, duplicate names, cycles and likely
// misspellings of classes and keys are errors naming the file, the entry and
// the key; keys that nothing reads are warnings (M3T ignores them), or errors
// with GeneratorOptions::unknown_keys = kStrict.
#ifndef KINETRACK_CONFIG_GENERATOR_H_
#define KINETRACK_CONFIG_GENERATOR_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/color_histograms.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>
#include <kinetrack/tracker/tracker.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

namespace internal {
struct ConfigBuildContext;
}

struct GeneratorOptions {
  /// Reports model generation (name, views done, total).
  std::function<void(const std::string &model, int done, int total)>
      model_progress;
  /// Never open windows (viewers and visualizations save or do nothing).
  bool headless = false;
  /// Keys that nothing reads: kM3T warns once per key (errors for likely
  /// misspellings), kStrict makes each one an error (docs/config.md).
  UnknownKeyPolicy unknown_keys = UnknownKeyPolicy::kM3T;
  /// Replays a recording (`kinetrack record`, `kinetrack track --replay`):
  /// every camera `<name>` of the configuration, whatever its class, becomes a
  /// LoaderColorCamera or LoaderDepthCamera over
  /// `<replay_directory>/<name>.yaml`, the loader metafile the recording wrote.
  std::filesystem::path replay_directory;
  /// Builds the bodies and cameras only (`kinetrack record`): no renderer,
  /// model, modality or tracker; tracker() must not be called.
  bool cameras_only = false;
};

/// Owns everything a configuration file describes.
class ConfiguredTracker {
 public:
  Tracker &tracker() const { return *tracker_; }
  const std::filesystem::path &config_path() const { return config_path_; }
  /// What the whole-configuration check reported without failing (keys that
  /// have no effect, M3T-compatible choices), each once, as logged.
  const std::vector<std::string> &warnings() const { return warnings_; }
  Body *body(const std::string &name) const;
  Optimizer *optimizer(const std::string &name) const;
  Camera *camera(const std::string &name) const;
  Viewer *viewer(const std::string &name) const;
  Modality *modality(const std::string &name) const;
  const std::vector<std::unique_ptr<Body>> &bodies() const { return bodies_; }
  const std::vector<std::unique_ptr<Camera>> &cameras() const {
    return cameras_;
  }
  const std::vector<std::unique_ptr<Modality>> &modalities() const {
    return modalities_;
  }
  const std::vector<std::unique_ptr<Viewer>> &viewers() const {
    return viewers_;
  }
  const std::vector<std::unique_ptr<RegionModel>> &region_models() const {
    return region_models_;
  }
  const std::vector<std::unique_ptr<DepthModel>> &depth_models() const {
    return depth_models_;
  }
  const std::vector<std::unique_ptr<RendererGeometry>> &renderer_geometries()
      const {
    return renderer_geometries_;
  }

 private:
  friend class ConfigGenerator;
  friend struct internal::ConfigBuildContext;
  std::filesystem::path config_path_;
  std::vector<std::string> warnings_;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<std::unique_ptr<ColorHistograms>> color_histograms_;
  std::vector<std::unique_ptr<RendererGeometry>> renderer_geometries_;
  std::vector<std::unique_ptr<Camera>> cameras_;
  std::vector<std::unique_ptr<Renderer>> renderers_;
  std::vector<std::unique_ptr<RegionModel>> region_models_;
  std::vector<std::unique_ptr<DepthModel>> depth_models_;
  std::vector<std::unique_ptr<Modality>> modalities_;
  std::vector<std::unique_ptr<Link>> links_;
  std::vector<std::unique_ptr<Constraint>> constraints_;
  std::vector<std::unique_ptr<SoftConstraint>> soft_constraints_;
  std::vector<std::unique_ptr<Optimizer>> optimizers_;
  std::vector<std::unique_ptr<Detector>> detectors_;
  std::vector<std::unique_ptr<Refiner>> refiners_;
  std::vector<std::unique_ptr<Publisher>> publishers_;
  std::vector<std::unique_ptr<Subscriber>> subscribers_;
  std::vector<std::unique_ptr<Viewer>> viewers_;
  std::unique_ptr<Tracker> tracker_;
};

/// Builds the tracker a configuration file describes (exactly one Tracker
/// entry). The whole configuration is checked first, without loading or
/// generating any model: every entry, reference, key and metafile value; all
/// problems found are thrown as one Error listing each of them. Only then are
/// objects built and models loaded or generated.
std::unique_ptr<ConfiguredTracker> GenerateConfiguredTracker(
    const std::filesystem::path &path, const GeneratorOptions &options = {});

/// The keys of one configuration class, for documentation and checks.
struct ConfigClassSchema {
  std::string name;
  /// "none", "optional" or "required".
  std::string metafile;
  /// Keys of entries in the main file (references), with "name".
  std::vector<std::string> entry_keys;
  /// Keys of the metafile, and their types and defaults.
  std::vector<std::string> metafile_keys;
  std::vector<KeyLister::Key> metafile_key_details;
  /// The C++ options struct whose fields the metafile keys are, e.g.
  /// "kinetrack::RegionModalityOptions" (empty without a metafile).
  std::string options_type;
  bool built = true;  ///< false: known class, not part of this build
};
std::vector<ConfigClassSchema> ConfigSchema();

}  // namespace kinetrack

#endif  // KINETRACK_CONFIG_GENERATOR_H_
