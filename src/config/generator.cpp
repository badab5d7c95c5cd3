// SPDX-License-Identifier: MIT
// The generator is data driven: every class declares its entry keys once
// (kClasses below); the same table checks configuration files, resolves
// references and documents the format (ConfigSchema).
#include <kinetrack/build_config.h>
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/camera/openni2_camera.h>
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/text.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/modality/texture_modality.h>
#include <kinetrack/tracker/pose_io.h>

#include <functional>
#include <set>

namespace kinetrack {
namespace fs = std::filesystem;

// What a referenced entry must be.
enum Category : uint32_t {
  kBody = 1u << 0,
  kRendererGeometry = 1u << 1,
  kColorHistograms = 1u << 2,
  kColorCamera = 1u << 3,
  kDepthCamera = 1u << 4,
  kCamera = 1u << 5,
  kRenderer = 1u << 6,
  kFocusedRenderer = 1u << 7,
  kFocusedSilhouetteRenderer = 1u << 8,
  kRegionModel = 1u << 9,
  kDepthModel = 1u << 10,
  kModality = 1u << 11,
  kLink = 1u << 12,
  kConstraint = 1u << 13,
  kSoftConstraint = 1u << 14,
  kOptimizer = 1u << 15,
  kDetector = 1u << 16,
  kRefiner = 1u << 17,
  kPublisher = 1u << 18,
  kSubscriber = 1u << 19,
  kViewer = 1u << 20,
};

const char *CategoryName(Category category) {
  switch (category) {
    case kBody:
      return "Body";
    case kRendererGeometry:
      return "RendererGeometry";
    case kColorHistograms:
      return "ColorHistograms";
    case kColorCamera:
      return "color camera";
    case kDepthCamera:
      return "depth camera";
    case kCamera:
      return "camera";
    case kRenderer:
      return "renderer";
    case kFocusedRenderer:
      return "focused renderer";
    case kFocusedSilhouetteRenderer:
      return "FocusedSilhouetteRenderer";
    case kRegionModel:
      return "RegionModel";
    case kDepthModel:
      return "DepthModel";
    case kModality:
      return "modality";
    case kLink:
      return "Link";
    case kConstraint:
      return "Constraint";
    case kSoftConstraint:
      return "SoftConstraint";
    case kOptimizer:
      return "Optimizer";
    case kDetector:
      return "detector";
    case kRefiner:
      return "Refiner";
    case kPublisher:
      return "publisher";
    case kSubscriber:
      return "subscriber";
    case kViewer:
      return "viewer";
  }
  return "object";
}

enum class Metafile { kNone, kOptional, kRequired };
enum class Shape { kOne, kList, kNested };

struct RefSpec {
  const char *key;
  Shape shape;
  Category target;
  bool required;
  const char *inner_key = nullptr;  // for kNested: {inner_key: name}
};

struct ClassSpec {
  const char *name;
  Metafile metafile;
  std::vector<RefSpec> refs;
  std::vector<KeyLister::Key> (*metafile_keys)();
  bool built = true;
};

template <typename Options>
std::vector<KeyLister::Key> KeysOf() {
  return OptionKeys<Options>();
}
std::vector<KeyLister::Key> NoKeys() { return {}; }

const std::vector<ClassSpec> &Classes() {
  static const std::vector<ClassSpec> classes = {
      {"Body", Metafile::kRequired, {}, KeysOf<Body::Options>},
      {"ColorHistograms",
       Metafile::kOptional,
       {},
       KeysOf<ColorHistograms::Options>},
      {"RendererGeometry",
       Metafile::kNone,
       {{"bodies", Shape::kList, kBody, false}},
       NoKeys},
      {"LoaderColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<LoaderColorCamera::Options>},
      {"LoaderDepthCamera",
       Metafile::kRequired,
       {},
       KeysOf<LoaderDepthCamera::Options>},
      {"VideoColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<VideoColorCamera::Options>},
      {"ExternalColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<ExternalColorCamera::Options>},
      {"ExternalDepthCamera",
       Metafile::kRequired,
       {},
       KeysOf<ExternalDepthCamera::Options>},
      {"OpenNI2ColorCamera",
       Metafile::kOptional,
       {},
       KeysOf<OpenNI2ColorCamera::Options>},
      {"OpenNI2DepthCamera",
       Metafile::kOptional,
       {},
       KeysOf<OpenNI2DepthCamera::Options>},
      {"RealSenseColorCamera", Metafile::kOptional, {}, NoKeys, false},
      {"RealSenseDepthCamera", Metafile::kOptional, {}, NoKeys, false},
      {"AzureKinectColorCamera", Metafile::kOptional, {}, NoKeys, false},
      {"AzureKinectDepthCamera", Metafile::kOptional, {}, NoKeys, false},
      {"FocusedBasicDepthRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true},
        {"referenced_bodies", Shape::kList, kBody, false}},
       KeysOf<FocusedBasicDepthRenderer::Options>},
      {"FullBasicDepthRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true}},
       KeysOf<FullBasicDepthRenderer::Options>},
      {"FocusedSilhouetteRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true},
        {"referenced_bodies", Shape::kList, kBody, false}},
       KeysOf<FocusedSilhouetteRenderer::Options>},
      {"FullSilhouetteRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true}},
       KeysOf<FullSilhouetteRenderer::Options>},
      {"FocusedNormalRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true},
        {"referenced_bodies", Shape::kList, kBody, false}},
       KeysOf<FocusedNormalRenderer::Options>},
      {"FullNormalRenderer",
       Metafile::kOptional,
       {{"renderer_geometry", Shape::kOne, kRendererGeometry, true},
        {"camera", Shape::kOne, kCamera, true}},
       KeysOf<FullNormalRenderer::Options>},
      {"RegionModel",
       Metafile::kRequired,
       {{"body", Shape::kOne, kBody, true},
        {"fixed_bodies", Shape::kList, kBody, false},
        {"movable_bodies", Shape::kList, kBody, false},
        {"fixed_same_region_bodies", Shape::kList, kBody, false},
        {"movable_same_region_bodies", Shape::kList, kBody, false}},
       KeysOf<RegionModel::Options>},
      {"DepthModel",
       Metafile::kRequired,
       {{"body", Shape::kOne, kBody, true},
        {"occlusion_bodies", Shape::kList, kBody, false}},
       KeysOf<DepthModel::Options>},
      {"RegionModality",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, true},
        {"color_camera", Shape::kOne, kColorCamera, true},
        {"region_model", Shape::kOne, kRegionModel, true},
        {"measure_occlusions", Shape::kNested, kDepthCamera, false,
         "depth_camera"},
        {"model_occlusions", Shape::kNested, kFocusedRenderer, false,
         "focused_depth_renderer"},
        {"use_region_checking", Shape::kNested, kFocusedSilhouetteRenderer,
         false, "focused_silhouette_renderer"},
        {"use_shared_color_histograms", Shape::kNested, kColorHistograms, false,
         "color_histograms"}},
       KeysOf<RegionModality::Options>},
      {"DepthModality",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, true},
        {"depth_camera", Shape::kOne, kDepthCamera, true},
        {"depth_model", Shape::kOne, kDepthModel, true},
        {"model_occlusions", Shape::kNested, kFocusedRenderer, false,
         "focused_depth_renderer"},
        {"use_silhouette_checking", Shape::kNested, kFocusedSilhouetteRenderer,
         false, "focused_silhouette_renderer"}},
       KeysOf<DepthModality::Options>},
      {"TextureModality",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, true},
        {"color_camera", Shape::kOne, kColorCamera, true},
        {"focused_silhouette_renderer", Shape::kOne, kFocusedSilhouetteRenderer,
         true},
        {"measure_occlusions", Shape::kNested, kDepthCamera, false,
         "depth_camera"},
        {"model_occlusions", Shape::kNested, kFocusedRenderer, false,
         "focused_depth_renderer"}},
       KeysOf<TextureModality::Options>},
      {"Link",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, false},
        {"modalities", Shape::kList, kModality, false},
        {"child_links", Shape::kList, kLink, false}},
       KeysOf<Link::Options>},
      {"Constraint",
       Metafile::kOptional,
       {{"link1", Shape::kOne, kLink, true},
        {"link2", Shape::kOne, kLink, true}},
       KeysOf<Constraint::Options>},
      {"SoftConstraint",
       Metafile::kOptional,
       {{"link1", Shape::kOne, kLink, true},
        {"link2", Shape::kOne, kLink, true}},
       KeysOf<SoftConstraint::Options>},
      {"Optimizer",
       Metafile::kOptional,
       {{"root_link", Shape::kOne, kLink, true},
        {"constraints", Shape::kList, kConstraint, false},
        {"soft_constraints", Shape::kList, kSoftConstraint, false}},
       KeysOf<Optimizer::Options>},
      {"StaticDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true}},
       KeysOf<StaticDetector::Options>},
      {"MarkerDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<MarkerDetector::Options>},
      {"DepthGlobalDetector",
       Metafile::kOptional,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"depth_camera", Shape::kOne, kDepthCamera, true}},
       KeysOf<DepthGlobalDetector::Options>},
      {"ManualDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<ManualDetector::Options>},
      {"Refiner",
       Metafile::kOptional,
       {{"optimizers", Shape::kList, kOptimizer, true}},
       KeysOf<Refiner::Options>},
      {"ImageColorViewer",
       Metafile::kOptional,
       {{"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<ImageColorViewer::Options>},
      {"ImageDepthViewer",
       Metafile::kOptional,
       {{"depth_camera", Shape::kOne, kDepthCamera, true}},
       KeysOf<ImageDepthViewer::Options>},
      {"NormalColorViewer",
       Metafile::kOptional,
       {{"color_camera", Shape::kOne, kColorCamera, true},
        {"renderer_geometry", Shape::kOne, kRendererGeometry, true}},
       KeysOf<NormalColorViewer::Options>},
      {"NormalDepthViewer",
       Metafile::kOptional,
       {{"depth_camera", Shape::kOne, kDepthCamera, true},
        {"renderer_geometry", Shape::kOne, kRendererGeometry, true}},
       KeysOf<NormalDepthViewer::Options>},
      // kinetrack extensions: a JSON-lines pose publisher and a command
      // subscriber, with their file given inline ("path", relative to the
      // configuration file; "-" is standard output).
      {"JsonPosePublisher", Metafile::kNone, {}, NoKeys},
      {"CommandSubscriber", Metafile::kNone, {}, NoKeys},
      {"Tracker",
       Metafile::kOptional,
       {{"optimizers", Shape::kList, kOptimizer, true},
        {"detectors", Shape::kList, kDetector, false},
        {"publishers", Shape::kList, kPublisher, false},
        {"subscribers", Shape::kList, kSubscriber, false},
        {"refiners", Shape::kList, kRefiner, false},
        {"viewers", Shape::kList, kViewer, false}},
       KeysOf<Tracker::Options>},
  };
  return classes;
}

// Extra inline keys of the extension classes.
const std::vector<std::string> &InlineKeys(const std::string &class_name) {
  static const std::vector<std::string> path_key = {"path"};
  static const std::vector<std::string> none;
  return class_name == "JsonPosePublisher" || class_name == "CommandSubscriber"
             ? path_key
             : none;
}

// What each class's entries can be referenced as, and how its metafile is
// checked without building anything (read and validate the Options).
struct ClassTraits {
  uint32_t categories;
  void (*check_metafile)(const fs::path &path, const std::string &name);
};

template <typename Options>
void CheckMetafile(const fs::path &path, const std::string &name) {
  ReadOptionsFromMetafile<Options>(path, name);
}
void CheckBodyMetafile(const fs::path &path, const std::string &name) {
  const auto options = ReadOptionsFromMetafile<Body::Options>(path, name);
  std::error_code error;
  if (!fs::is_regular_file(options.geometry_path, error))
    throw Error("geometry file '" + options.geometry_path.string() +
                    "' does not exist",
                path, "geometry_path");
}

const ClassTraits &TraitsOf(const std::string &class_name) {
  static const std::map<std::string, ClassTraits> traits = {
      {"Body", {kBody, CheckBodyMetafile}},
      {"ColorHistograms",
       {kColorHistograms, CheckMetafile<ColorHistograms::Options>}},
      {"RendererGeometry", {kRendererGeometry, nullptr}},
      {"LoaderColorCamera",
       {kColorCamera | kCamera, CheckMetafile<LoaderColorCamera::Options>}},
      {"LoaderDepthCamera",
       {kDepthCamera | kCamera, CheckMetafile<LoaderDepthCamera::Options>}},
      {"VideoColorCamera",
       {kColorCamera | kCamera, CheckMetafile<VideoColorCamera::Options>}},
      {"ExternalColorCamera",
       {kColorCamera | kCamera, CheckMetafile<ExternalColorCamera::Options>}},
      {"ExternalDepthCamera",
       {kDepthCamera | kCamera, CheckMetafile<ExternalDepthCamera::Options>}},
      {"OpenNI2ColorCamera",
       {kColorCamera | kCamera, CheckMetafile<OpenNI2ColorCamera::Options>}},
      {"OpenNI2DepthCamera",
       {kDepthCamera | kCamera, CheckMetafile<OpenNI2DepthCamera::Options>}},
      {"RealSenseColorCamera", {kColorCamera | kCamera, nullptr}},
      {"RealSenseDepthCamera", {kDepthCamera | kCamera, nullptr}},
      {"AzureKinectColorCamera", {kColorCamera | kCamera, nullptr}},
      {"AzureKinectDepthCamera", {kDepthCamera | kCamera, nullptr}},
      {"FocusedBasicDepthRenderer",
       {kRenderer | kFocusedRenderer, CheckMetafile<FocusedRendererOptions>}},
      {"FullBasicDepthRenderer", {kRenderer, CheckMetafile<RendererOptions>}},
      {"FocusedSilhouetteRenderer",
       {kRenderer | kFocusedRenderer | kFocusedSilhouetteRenderer,
        CheckMetafile<FocusedSilhouetteRenderer::Options>}},
      {"FullSilhouetteRenderer",
       {kRenderer, CheckMetafile<FullSilhouetteRenderer::Options>}},
      {"FocusedNormalRenderer",
       {kRenderer | kFocusedRenderer, CheckMetafile<FocusedRendererOptions>}},
      {"FullNormalRenderer", {kRenderer, CheckMetafile<RendererOptions>}},
      {"RegionModel", {kRegionModel, CheckMetafile<RegionModel::Options>}},
      {"DepthModel", {kDepthModel, CheckMetafile<DepthModel::Options>}},
      {"RegionModality",
       {kModality, CheckMetafile<RegionModality::Options>}},
      {"DepthModality", {kModality, CheckMetafile<DepthModality::Options>}},
      {"TextureModality",
       {kModality, CheckMetafile<TextureModality::Options>}},
      {"Link", {kLink, CheckMetafile<Link::Options>}},
      {"Constraint", {kConstraint, CheckMetafile<Constraint::Options>}},
      {"SoftConstraint",
       {kSoftConstraint, CheckMetafile<SoftConstraint::Options>}},
      {"Optimizer", {kOptimizer, CheckMetafile<Optimizer::Options>}},
      {"StaticDetector", {kDetector, CheckMetafile<StaticDetector::Options>}},
      {"MarkerDetector", {kDetector, CheckMetafile<MarkerDetector::Options>}},
      {"DepthGlobalDetector",
       {kDetector, CheckMetafile<DepthGlobalDetector::Options>}},
      {"ManualDetector", {kDetector, CheckMetafile<ManualDetector::Options>}},
      {"Refiner", {kRefiner, CheckMetafile<Refiner::Options>}},
      {"ImageColorViewer",
       {kViewer, CheckMetafile<ImageColorViewer::Options>}},
      {"ImageDepthViewer",
       {kViewer, CheckMetafile<ImageDepthViewer::Options>}},
      {"NormalColorViewer",
       {kViewer, CheckMetafile<NormalColorViewer::Options>}},
      {"NormalDepthViewer",
       {kViewer, CheckMetafile<NormalDepthViewer::Options>}},
      {"JsonPosePublisher", {kPublisher, nullptr}},
      {"CommandSubscriber", {kSubscriber, nullptr}},
      {"Tracker", {0, CheckMetafile<Tracker::Options>}},
  };
  return traits.at(class_name);
}

std::vector<ConfigClassSchema> ConfigSchema() {
  std::vector<ConfigClassSchema> schema;
  for (const ClassSpec &spec : Classes()) {
    ConfigClassSchema entry;
    entry.name = spec.name;
    entry.metafile = spec.metafile == Metafile::kNone       ? "none"
                     : spec.metafile == Metafile::kOptional ? "optional"
                                                            : "required";
    entry.entry_keys.push_back("name");
    if (spec.metafile != Metafile::kNone)
      entry.entry_keys.push_back("metafile_path");
    for (const RefSpec &ref : spec.refs) entry.entry_keys.push_back(ref.key);
    for (const std::string &key : InlineKeys(spec.name))
      entry.entry_keys.push_back(key);
    entry.metafile_key_details = spec.metafile_keys();
    for (const auto &key : entry.metafile_key_details)
      entry.metafile_keys.push_back(key.name);
    entry.built = spec.built;
    schema.push_back(entry);
  }
  return schema;
}

// ---------------------------------------------------------------------------

class ConfigGenerator {
 public:
  ConfigGenerator(const fs::path &path, const GeneratorOptions &options)
      : options_(options), reader_(path) {}
  std::unique_ptr<ConfiguredTracker> Generate();

 private:
  struct Object {
    std::string class_name;
    uint32_t categories = 0;
    std::map<uint32_t, void *> pointers;  // per category, converted
  };
  // Resolved references of one entry.
  struct Refs {
    std::map<std::string, std::vector<const Object *>> values;
    template <typename T>
    T *One(const std::string &key, Category category) const {
      const auto it = values.find(key);
      if (it == values.end() || it->second.empty()) return nullptr;
      return static_cast<T *>(it->second.front()->pointers.at(category));
    }
    template <typename T>
    std::vector<T *> List(const std::string &key, Category category) const {
      std::vector<T *> list;
      const auto it = values.find(key);
      if (it == values.end()) return list;
      for (const Object *object : it->second)
        list.push_back(static_cast<T *>(object->pointers.at(category)));
      return list;
    }
  };
  struct Entry {
    std::string label;  // "RegionModality 'region'"
    std::string name;
    fs::path metafile;
    // Reference key -> names, as written.
    std::map<std::string, std::vector<std::string>> ref_names;
    Refs refs;
    MetafileReader *reader;
  };
  // What the check pass knows of an entry (nothing is built then).
  struct Declared {
    std::string class_name;
    uint32_t categories = 0;
    std::map<std::string, std::vector<std::string>> ref_names;
    int id_type = -1;  // focused silhouette renderers
  };

  // `categories` pairs each category the object can be referenced as with
  // the object's pointer converted to that category's type.
  void Register(const std::string &class_name, const std::string &name,
                const void * /*object*/,
                std::initializer_list<std::pair<Category, void *>> categories) {
    Object entry;
    entry.class_name = class_name;
    for (const auto &[category, pointer] : categories) {
      entry.categories |= category;
      entry.pointers[category] = pointer;
    }
    objects_.emplace(name, std::move(entry));
  }
  // The name table both passes resolve against: class and categories.
  const Declared *Find(const std::string &name, Category category,
                       const std::string &label, const std::string &key) const;
  const Object *Resolve(const std::string &name, Category category,
                        const std::string &label, const std::string &key) const;
  [[noreturn]] void Fail(const std::string &label, const std::string &key,
                         const std::string &reason) const;
  void ParseEntry(const ClassSpec &spec, MetafileReader &item,
                  std::set<std::string> *names, Entry *entry) const;
  void ConfigureClass(const ClassSpec &spec,
                      const std::function<void(Entry &)> &build);
  // The check pass: every entry, reference, key and metafile of the whole
  // configuration, before anything is built; throws one Error listing all.
  void CheckConfiguration();
  void CheckEntry(const ClassSpec &spec, const Entry &entry);
  void Declare(const ClassSpec &spec, const Entry &entry, Declared declared);
  void Warn(const std::string &message);
  ModelProgress Progress(const std::string &model) const;

  GeneratorOptions options_;
  MetafileReader reader_;
  std::multimap<std::string, Declared> declared_;
  std::map<std::string, std::string> entry_labels_;  // key prefix -> label
  std::vector<std::string> problems_;
  std::vector<std::string> warnings_;
  std::multimap<std::string, Object> objects_;
  std::unique_ptr<ConfiguredTracker> result_;
};

void ConfigGenerator::Fail(const std::string &label, const std::string &key,
                           const std::string &reason) const {
  throw Error(
      label + (key.empty() ? "" : ", key '" + key + "'") + ": " + reason,
      reader_.path());
}

void ConfigGenerator::Warn(const std::string &message) {
  if (std::find(warnings_.begin(), warnings_.end(), message) !=
      warnings_.end())
    return;
  warnings_.push_back(message);
  KINETRACK_LOG(kWarning) << message;
}

const ConfigGenerator::Declared *ConfigGenerator::Find(
    const std::string &name, Category category, const std::string &label,
    const std::string &key) const {
  std::vector<std::string> candidates;
  std::string wrong_kind;
  const auto range = declared_.equal_range(name);
  for (auto it = range.first; it != range.second; ++it) {
    if (it->second.categories & category) return &it->second;
    wrong_kind = it->second.class_name;
  }
  if (!wrong_kind.empty())
    Fail(label, key,
         "'" + name + "' is a " + wrong_kind + ", not a " +
             CategoryName(category));
  for (const auto &[candidate, object] : declared_)
    if (object.categories & category) candidates.push_back(candidate);
  Fail(label, key,
       std::string("no ") + CategoryName(category) + " named '" + name + "'" +
           DidYouMean(name, candidates) +
           (candidates.empty() ? " (none is defined before this entry)"
                               : "; defined: " + Join(candidates)));
}

const ConfigGenerator::Object *ConfigGenerator::Resolve(
    const std::string &name, Category category, const std::string &label,
    const std::string &key) const {
  const auto range = objects_.equal_range(name);
  for (auto it = range.first; it != range.second; ++it)
    if (it->second.categories & category) return &it->second;
  Find(name, category, label, key);  // throws the same message as the check
  Fail(label, key, "'" + name + "' was not built");
}

ModelProgress ConfigGenerator::Progress(const std::string &model) const {
  if (!options_.model_progress) return {};
  auto callback = options_.model_progress;
  return
      [callback, model](int done, int total) { callback(model, done, total); };
}

void ConfigGenerator::ParseEntry(const ClassSpec &spec, MetafileReader &item,
                                 std::set<std::string> *names,
                                 Entry *entry) const {
  entry->reader = &item;
  std::string name;
  try {
    item.Required("name", &name);
  } catch (const Error &) {
    Fail(std::string(spec.name) + " entry", "name",
         "every entry needs a name");
  }
  entry->name = name;
  entry->label = std::string(spec.name) + " '" + name + "'";
  if (!spec.built) {
    const std::string class_name = spec.name;
    const bool realsense = class_name.find("RealSense") != std::string::npos;
    const bool azure = class_name.find("Azure") != std::string::npos;
    const bool depth = class_name.find("Depth") != std::string::npos;
    std::string hint = " (it arrives with a later version)";
    if (realsense || azure)
      hint = std::string(" (its SDK, ") +
             (realsense ? "librealsense2" : "the Azure Kinect SDK k4a") +
             ", is not in Debian; build with it and " +
             (realsense ? "KINETRACK_WITH_REALSENSE" : "KINETRACK_WITH_AZURE_KINECT") +
             "=ON, or use " +
             (depth ? "OpenNI2DepthCamera for OpenNI2 RGB-D devices"
                    : "VideoColorCamera for its colour stream (a UVC/V4L2 "
                      "device) or OpenNI2ColorCamera") +
             ", or push images from ROS or Python into an External" +
             (depth ? "Depth" : "Color") + "Camera)";
    Fail(entry->label, "",
         "class " + class_name + " is not available in this build of kinetrack" +
             hint);
  }
  if (!names->insert(name).second)
    Fail(entry->label, "name",
         "another " + std::string(spec.name) + " has this name");
  if (spec.metafile != Metafile::kNone) {
    std::filesystem::path metafile;
    item.Optional("metafile_path", &metafile);
    if (spec.metafile == Metafile::kRequired && metafile.empty())
      Fail(entry->label, "metafile_path",
           "is required for " + std::string(spec.name));
    entry->metafile = metafile;
  }
  for (const std::string &key : InlineKeys(spec.name)) item.Ignore(key.c_str());
  for (const RefSpec &ref : spec.refs) {
    std::vector<std::string> targets;
    if (ref.shape == Shape::kNested) {
      item.Ignore(ref.key);
      if (!item.Has(ref.key)) {
        if (ref.required) Fail(entry->label, ref.key, "is required");
        continue;
      }
      MetafileReader nested = item.Child(ref.key);
      std::string target;
      try {
        nested.Required(ref.inner_key, &target);
        nested.Finish();
      } catch (const Error &error) {
        Fail(entry->label, error.key(),
             error.reason() + " (expected " + ref.key + ": {" + ref.inner_key +
                 ": <name>})");
      }
      targets.push_back(target);
    } else {
      try {
        if (ref.shape == Shape::kOne) {
          std::string target;
          if (ref.required)
            item.Required(ref.key, &target);
          else
            item.Optional(ref.key, &target);
          if (!target.empty()) targets.push_back(target);
        } else {
          if (ref.required)
            item.Required(ref.key, &targets);
          else
            item.Optional(ref.key, &targets);
        }
      } catch (const Error &error) {
        Fail(entry->label, ref.key, error.reason());
      }
    }
    entry->ref_names[ref.key] = targets;
  }
  item.Finish();  // judged by the audit (CheckConfiguration)
}

void ConfigGenerator::ConfigureClass(
    const ClassSpec &spec, const std::function<void(Entry &)> &build) {
  std::set<std::string> names;
  for (MetafileReader &item : reader_.Items(spec.name)) {
    Entry entry;
    ParseEntry(spec, item, &names, &entry);
    for (const RefSpec &ref : spec.refs)
      for (const std::string &target : entry.ref_names[ref.key])
        entry.refs.values[ref.key].push_back(
            Resolve(target, ref.target, entry.label, ref.key));
    try {
      build(entry);
    } catch (const Error &error) {
      if (!error.file().empty() && error.file() != reader_.path())
        throw;  // names its metafile
      // Objects name themselves ("tracker 't': ..."); the label does that.
      std::string reason = error.reason();
      const std::string own = entry.name.empty() ? "" : "'" + entry.name + "': ";
      const size_t at = own.empty() ? std::string::npos : reason.find(own);
      if (at != std::string::npos && at < 40 &&
          reason.find(' ') == reason.rfind(' ', at))
        reason.erase(0, at + own.size());
      Fail(entry.label, error.key(), reason);
    }
  }
}

// ---------------------------------------------------------------------------
// The check pass

void ConfigGenerator::CheckEntry(const ClassSpec &spec, const Entry &e) {
  const std::string class_name = spec.name;
  const ClassTraits &traits = TraitsOf(class_name);
  Declared declared;
  declared.class_name = class_name;
  declared.categories = traits.categories;
  declared.ref_names = e.ref_names;
  // Each check that fails is noted and the next one runs, so that one entry
  // reports all of its problems; the entry is declared in any case, so that
  // entries naming it do not report it again.
  auto attempt = [&](const std::function<void()> &check) {
    try {
      check();
    } catch (const Error &error) {
      if (!error.file().empty() && error.file() != reader_.path())
        problems_.push_back(error.WithContext(e.label).what());
      else
        problems_.push_back(error.what());
    }
  };
  // References: each must name an entry of the right kind defined before.
  std::map<std::string, const Declared *> one;
  for (const RefSpec &ref : spec.refs) {
    const auto it = e.ref_names.find(ref.key);
    if (it == e.ref_names.end()) continue;
    for (const std::string &target : it->second)
      attempt([&] { one[ref.key] = Find(target, ref.target, e.label, ref.key); });
  }
  auto name_of = [&](const char *key) -> std::string {
    const auto it = e.ref_names.find(key);
    return it == e.ref_names.end() || it->second.empty() ? ""
                                                         : it->second.front();
  };
  // The metafile's keys and values (a focused silhouette renderer's id type
  // is kept: region checking wants region ids).
  if (class_name == "FocusedSilhouetteRenderer") declared.id_type = 0;
  const bool replayed_camera =
      !options_.replay_directory.empty() && (traits.categories & kCamera);
  if (replayed_camera)
    attempt([&] {
      const fs::path replay = options_.replay_directory / (e.name + ".yaml");
      if (traits.categories & kDepthCamera)
        ReadOptionsFromMetafile<LoaderDepthCamera::Options>(replay, e.name);
      else
        ReadOptionsFromMetafile<LoaderColorCamera::Options>(replay, e.name);
    });
  else if (traits.check_metafile && !e.metafile.empty())
    attempt([&] {
      try {
        if (class_name == "FocusedSilhouetteRenderer")
          declared.id_type =
              ReadOptionsFromMetafile<FocusedSilhouetteRenderer::Options>(
                  e.metafile, e.name)
                  .id_type;
        else
          traits.check_metafile(e.metafile, e.name);
      } catch (const Error &error) {
        throw error.file().empty() ? error.WithFile(e.metafile) : error;
      }
    });
  // Relations the constructors check, checked here by name so that they
  // are reported before any model is loaded or generated.
  const std::string body = name_of("body");
  auto references_body = [&](const char *key) {
    const auto it = one.find(key);
    if (it == one.end() || body.empty()) return;
    const auto &list = it->second->ref_names;
    const auto bodies = list.find("referenced_bodies");
    if (bodies == list.end() ||
        std::find(bodies->second.begin(), bodies->second.end(), body) ==
            bodies->second.end())
      Fail(e.label, key,
           "renderer '" + name_of(key) + "' must reference body '" + body +
               "' (add it to its referenced_bodies)");
  };
  if (class_name == "RegionModality" || class_name == "DepthModality" ||
      class_name == "TextureModality")
    for (const char *key : {"model_occlusions", "use_region_checking",
                            "use_silhouette_checking",
                            "focused_silhouette_renderer"})
      attempt([&] { references_body(key); });
  if (class_name == "RegionModality" && one.count("use_region_checking") &&
      one["use_region_checking"]->id_type == 0)
    Warn(reader_.path().string() + ": " + e.label +
         ", key 'use_region_checking': renderer '" +
         name_of("use_region_checking") +
         "' renders body ids (id_type: 0), not region ids; region checking "
         "compares body ids (M3T warns the same way; set id_type: 1)");
  if (class_name == "Link") attempt([&] {
    const std::string link_body = name_of("body");
    const auto modalities = e.ref_names.find("modalities");
    if (modalities != e.ref_names.end()) {
      std::set<std::string> seen;
      for (const std::string &modality : modalities->second) {
        if (!seen.insert(modality).second)
          Fail(e.label, "modalities",
               "modality '" + modality + "' is listed twice");
        const Declared *m = Find(modality, kModality, e.label, "modalities");
        const auto b = m->ref_names.find("body");
        const std::string modality_body =
            b == m->ref_names.end() || b->second.empty() ? ""
                                                         : b->second.front();
        if (link_body.empty())
          Fail(e.label, "modalities",
               "modality '" + modality +
                   "' needs a body, but the link has none (a virtual link "
                   "cannot be observed)");
        if (modality_body != link_body)
          Fail(e.label, "modalities",
               "modality '" + modality + "' is of body '" + modality_body +
                   "', not of the link's body '" + link_body + "'");
      }
    }
  });
  Declare(spec, e, std::move(declared));
}

void ConfigGenerator::Declare(const ClassSpec &spec, const Entry &entry,
                              Declared declared) {
  const auto range = declared_.equal_range(entry.name);
  for (auto it = range.first; it != range.second; ++it)
    if (it->second.class_name == spec.name) return;
  declared.class_name = spec.name;
  declared.categories = TraitsOf(spec.name).categories;
  declared.ref_names = entry.ref_names;
  declared_.emplace(entry.name, std::move(declared));
}

void ConfigGenerator::CheckConfiguration() {
  auto note = [&](const Error &error) { problems_.push_back(error.what()); };
  for (const ClassSpec &spec : Classes()) reader_.Ignore(spec.name);
  reader_.Finish();  // top-level keys go to the audit
  int n_trackers = 0;
  for (const ClassSpec &spec : Classes()) {
    std::vector<MetafileReader> items;
    try {
      items = reader_.Items(spec.name);
    } catch (const Error &error) {
      note(error);
      continue;
    }
    std::set<std::string> names;
    for (size_t i = 0; i < items.size(); ++i) {
      Entry entry;
      try {
        ParseEntry(spec, items[i], &names, &entry);
        entry_labels_[std::string(spec.name) + "[" + std::to_string(i) +
                      "]."] = entry.label;
        if (std::string(spec.name) == "Tracker" && ++n_trackers > 1)
          Fail(entry.label, "", "a configuration holds exactly one Tracker");
        CheckEntry(spec, entry);
      } catch (const Error &error) {
        if (!error.file().empty() && error.file() != reader_.path())
          note(entry.label.empty() ? error : error.WithContext(entry.label));
        else
          note(error);
        // Declared all the same: entries naming it report nothing more.
        if (!entry.name.empty()) Declare(spec, entry, {});
      }
    }
  }
  if (n_trackers == 0)
    problems_.push_back(
        Error("the configuration has no Tracker entry", reader_.path()).what());
  // Keys that nothing read, each once.
  std::vector<std::string> known_classes;
  for (const ClassSpec &spec : Classes()) known_classes.push_back(spec.name);
  const fs::path config = reader_.path();
  for (const UnknownKey &unknown : MetafileKeyAudit::Current()->Findings()) {
    std::error_code ec;
    const bool in_config = fs::equivalent(unknown.file, config, ec);
    std::string text;
    const size_t dot = unknown.key.rfind('.');
    const std::string prefix =
        dot == std::string::npos ? "" : unknown.key.substr(0, dot + 1);
    const std::string key = unknown.key.substr(prefix.size());
    if (in_config && prefix.empty()) {
      // A top-level key of the configuration: a class, or an M3T-style
      // parameter for entries that name this file as their metafile.
      const bool near_class =
          std::find(known_classes.begin(), known_classes.end(),
                    unknown.nearest) != known_classes.end() ||
          !DidYouMean(key, known_classes).empty();
      if (unknown.error && (near_class || unknown.nearest.empty()))
        text = config.string() + ": unknown class '" + key + "'" +
               (near_class ? DidYouMean(key, known_classes)
                           : "; known classes: " + Join(known_classes));
      else if (unknown.error)
        text = config.string() + ": top-level " + unknown.Reason();
      else
        text = config.string() + ": top-level " + unknown.Reason() +
               "; it is neither a class nor read by an entry that names this "
               "file as its metafile";
    } else if (in_config && entry_labels_.count(prefix)) {
      UnknownKey local = unknown;
      local.key = key;
      text = config.string() + ": " + entry_labels_[prefix] + ", " +
             local.Reason();
    } else {
      text = unknown.file.string() + ": " + unknown.Reason();
    }
    if (unknown.error)
      problems_.push_back(text);
    else
      Warn(text);
  }
  if (problems_.size() == 1) throw Error(problems_.front());
  if (!problems_.empty()) {
    std::string report = std::to_string(problems_.size()) +
                         " problems (nothing was built or generated):";
    for (const std::string &problem : problems_) report += "\n  - " + problem;
    throw Error(report);
  }
}

std::unique_ptr<ConfiguredTracker> ConfigGenerator::Generate() {
  // One audit for both passes; only the check pass reports its findings.
  MetafileKeyAudit audit(options_.unknown_keys);
  CheckConfiguration();
  result_.reset(new ConfiguredTracker());
  ConfiguredTracker &r = *result_;
  r.config_path_ = reader_.path();
  r.warnings_ = warnings_;
  const auto &classes = Classes();
  auto spec = [&](const char *name) -> const ClassSpec & {
    for (const ClassSpec &c : classes)
      if (std::string(c.name) == name) return c;
    throw Error(std::string("internal: no class ") + name);
  };
  const bool headless = options_.headless;

  ConfigureClass(spec("Body"), [&](Entry &e) {
    r.bodies_.push_back(Body::FromMetafile(e.name, e.metafile));
    Body *body = r.bodies_.back().get();
    Register("Body", e.name, body, {{kBody, body}});
  });

  ConfigureClass(spec("ColorHistograms"), [&](Entry &e) {
    const ColorHistograms::Options options =
        e.metafile.empty() ? ColorHistograms::Options{}
                           : ReadOptionsFromMetafile<ColorHistograms::Options>(
                                 e.metafile, e.name);
    r.color_histograms_.push_back(
        std::make_unique<ColorHistograms>(e.name, options));
    Register("ColorHistograms", e.name, r.color_histograms_.back().get(),
             {{kColorHistograms, r.color_histograms_.back().get()}});
  });
  ConfigureClass(spec("RendererGeometry"), [&](Entry &e) {
    r.renderer_geometries_.push_back(
        std::make_unique<RendererGeometry>(e.name));
    RendererGeometry *geometry = r.renderer_geometries_.back().get();
    std::map<int, std::string> ids;
    for (Body *body : e.refs.List<Body>("bodies", kBody)) {
      geometry->AddBody(*body);
      const auto [it, inserted] = ids.emplace(body->body_id(), body->name());
      if (!inserted)
        Fail(e.label, "bodies",
             "bodies '" + it->second + "' and '" + body->name() +
                 "' have the same body_id " + std::to_string(body->body_id()) +
                 "; silhouettes could not tell them apart (set body_id)");
    }
    Register("RendererGeometry", e.name, geometry,
             {{kRendererGeometry, geometry}});
  });
  // Cameras, or the recordings that replace them.
  auto add_camera = [&](const char *class_name, bool color,
                        const std::function<std::unique_ptr<Camera>(Entry &)>
                            &make) {
    ConfigureClass(spec(class_name), [&, class_name, color](Entry &e) {
      const fs::path replay = options_.replay_directory / (e.name + ".yaml");
      if (options_.replay_directory.empty())
        r.cameras_.push_back(make(e));
      else if (color)
        r.cameras_.push_back(LoaderColorCamera::FromMetafile(e.name, replay));
      else
        r.cameras_.push_back(LoaderDepthCamera::FromMetafile(e.name, replay));
      Camera *camera = r.cameras_.back().get();
      if (color)
        Register(class_name, e.name, camera,
                 {{kColorCamera, static_cast<ColorCamera *>(camera)},
                  {kCamera, camera}});
      else
        Register(class_name, e.name, camera,
                 {{kDepthCamera, static_cast<DepthCamera *>(camera)},
                  {kCamera, camera}});
    });
  };
  add_camera("LoaderColorCamera", true, [](Entry &e) {
    return LoaderColorCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("LoaderDepthCamera", false, [](Entry &e) {
    return LoaderDepthCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("VideoColorCamera", true, [](Entry &e) {
    return VideoColorCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("ExternalColorCamera", true, [](Entry &e) {
    return ExternalColorCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("ExternalDepthCamera", false, [](Entry &e) {
    return ExternalDepthCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("OpenNI2ColorCamera", true, [](Entry &e) -> std::unique_ptr<Camera> {
    return e.metafile.empty()
               ? std::make_unique<OpenNI2ColorCamera>(
                     e.name, OpenNI2ColorCamera::Options{})
               : OpenNI2ColorCamera::FromMetafile(e.name, e.metafile);
  });
  add_camera("OpenNI2DepthCamera", false, [](Entry &e) -> std::unique_ptr<Camera> {
    return e.metafile.empty()
               ? std::make_unique<OpenNI2DepthCamera>(
                     e.name, OpenNI2DepthCamera::Options{})
               : OpenNI2DepthCamera::FromMetafile(e.name, e.metafile);
  });
  for (const char *name : {"RealSenseColorCamera", "RealSenseDepthCamera",
                           "AzureKinectColorCamera", "AzureKinectDepthCamera"})
    ConfigureClass(spec(name), [](Entry &) {});
  if (options_.cameras_only) return std::move(result_);

  // Renderers.
  auto full = [&](const char *class_name, RenderOutput output) {
    ConfigureClass(spec(class_name), [&, output, class_name](Entry &e) {
      RendererGeometry &geometry =
          *e.refs.One<RendererGeometry>("renderer_geometry", kRendererGeometry);
      Camera &camera = *e.refs.One<Camera>("camera", kCamera);
      std::unique_ptr<FullRenderer> renderer;
      if (output == RenderOutput::kSilhouette) {
        const auto options =
            e.metafile.empty()
                ? FullSilhouetteRenderer::Options{}
                : ReadOptionsFromMetafile<FullSilhouetteRenderer::Options>(
                      e.metafile, e.name);
        renderer = std::make_unique<FullSilhouetteRenderer>(e.name, geometry,
                                                            camera, options);
      } else {
        const auto options =
            e.metafile.empty()
                ? RendererOptions{}
                : ReadOptionsFromMetafile<RendererOptions>(e.metafile, e.name);
        if (output == RenderOutput::kNormal)
          renderer = std::make_unique<FullNormalRenderer>(e.name, geometry,
                                                          camera, options);
        else
          renderer = std::make_unique<FullBasicDepthRenderer>(e.name, geometry,
                                                              camera, options);
      }
      Renderer *pointer = renderer.get();
      r.renderers_.push_back(std::move(renderer));
      Register(class_name, e.name, pointer, {{kRenderer, pointer}});
    });
  };
  auto focused = [&](const char *class_name, RenderOutput output) {
    ConfigureClass(spec(class_name), [&, output, class_name](Entry &e) {
      RendererGeometry &geometry =
          *e.refs.One<RendererGeometry>("renderer_geometry", kRendererGeometry);
      Camera &camera = *e.refs.One<Camera>("camera", kCamera);
      std::vector<const Body *> referenced;
      for (Body *body : e.refs.List<Body>("referenced_bodies", kBody))
        referenced.push_back(body);
      if (output == RenderOutput::kSilhouette) {
        const auto options =
            e.metafile.empty()
                ? FocusedSilhouetteRenderer::Options{}
                : ReadOptionsFromMetafile<FocusedSilhouetteRenderer::Options>(
                      e.metafile, e.name);
        auto renderer = std::make_unique<FocusedSilhouetteRenderer>(
            e.name, geometry, camera, referenced, options);
        FocusedSilhouetteRenderer *pointer = renderer.get();
        r.renderers_.push_back(std::move(renderer));
        Register(class_name, e.name, pointer,
                 {{kRenderer, static_cast<Renderer *>(pointer)},
                  {kFocusedRenderer, static_cast<FocusedRenderer *>(pointer)},
                  {kFocusedSilhouetteRenderer, pointer}});
        return;
      }
      const auto options =
          e.metafile.empty() ? FocusedRendererOptions{}
                             : ReadOptionsFromMetafile<FocusedRendererOptions>(
                                   e.metafile, e.name);
      std::unique_ptr<FocusedRenderer> renderer;
      if (output == RenderOutput::kNormal)
        renderer = std::make_unique<FocusedNormalRenderer>(
            e.name, geometry, camera, referenced, options);
      else
        renderer = std::make_unique<FocusedBasicDepthRenderer>(
            e.name, geometry, camera, referenced, options);
      FocusedRenderer *pointer = renderer.get();
      r.renderers_.push_back(std::move(renderer));
      Register(class_name, e.name, pointer,
               {{kRenderer, static_cast<Renderer *>(pointer)},
                {kFocusedRenderer, pointer}});
    });
  };
  focused("FocusedBasicDepthRenderer", RenderOutput::kDepth);
  full("FullBasicDepthRenderer", RenderOutput::kDepth);
  focused("FocusedSilhouetteRenderer", RenderOutput::kSilhouette);
  full("FullSilhouetteRenderer", RenderOutput::kSilhouette);
  focused("FocusedNormalRenderer", RenderOutput::kNormal);
  full("FullNormalRenderer", RenderOutput::kNormal);

  // Models.
  auto constant = [](std::vector<Body *> bodies) {
    return std::vector<const Body *>(bodies.begin(), bodies.end());
  };
  ConfigureClass(spec("RegionModel"), [&](Entry &e) {
    RegionModel::RelatedBodies related;
    related.fixed_bodies = constant(e.refs.List<Body>("fixed_bodies", kBody));
    related.movable_bodies =
        constant(e.refs.List<Body>("movable_bodies", kBody));
    related.fixed_same_region_bodies =
        constant(e.refs.List<Body>("fixed_same_region_bodies", kBody));
    related.movable_same_region_bodies =
        constant(e.refs.List<Body>("movable_same_region_bodies", kBody));
    r.region_models_.push_back(RegionModel::FromMetafile(
        e.name, e.metafile, *e.refs.One<Body>("body", kBody), related,
        Progress(e.name)));
    Register("RegionModel", e.name, r.region_models_.back().get(),
             {{kRegionModel, r.region_models_.back().get()}});
  });
  ConfigureClass(spec("DepthModel"), [&](Entry &e) {
    r.depth_models_.push_back(DepthModel::FromMetafile(
        e.name, e.metafile, *e.refs.One<Body>("body", kBody),
        constant(e.refs.List<Body>("occlusion_bodies", kBody)),
        Progress(e.name)));
    Register("DepthModel", e.name, r.depth_models_.back().get(),
             {{kDepthModel, r.depth_models_.back().get()}});
  });

  // Modalities.
  ConfigureClass(spec("RegionModality"), [&](Entry &e) {
    RegionModality::Options options =
        e.metafile.empty() ? RegionModality::Options{}
                           : ReadOptionsFromMetafile<RegionModality::Options>(
                                 e.metafile, e.name);
    if (headless) options.visualization.display_visualization = false;
    RegionModality::Extras extras;
    extras.measure_occlusions =
        e.refs.One<DepthCamera>("measure_occlusions", kDepthCamera);
    extras.model_occlusions =
        e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
    extras.region_checking = e.refs.One<FocusedSilhouetteRenderer>(
        "use_region_checking", kFocusedSilhouetteRenderer);
    extras.shared_color_histograms = e.refs.One<ColorHistograms>(
        "use_shared_color_histograms", kColorHistograms);
    auto modality = std::make_unique<RegionModality>(
        e.name, *e.refs.One<Body>("body", kBody),
        *e.refs.One<ColorCamera>("color_camera", kColorCamera),
        *e.refs.One<RegionModel>("region_model", kRegionModel), options,
        extras);
    Modality *pointer = modality.get();
    r.modalities_.push_back(std::move(modality));
    Register("RegionModality", e.name, pointer, {{kModality, pointer}});
  });
  ConfigureClass(spec("DepthModality"), [&](Entry &e) {
    DepthModality::Options options =
        e.metafile.empty() ? DepthModality::Options{}
                           : ReadOptionsFromMetafile<DepthModality::Options>(
                                 e.metafile, e.name);
    if (headless) options.visualization.display_visualization = false;
    DepthModality::Extras extras;
    extras.model_occlusions =
        e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
    extras.silhouette_checking = e.refs.One<FocusedSilhouetteRenderer>(
        "use_silhouette_checking", kFocusedSilhouetteRenderer);
    auto modality = std::make_unique<DepthModality>(
        e.name, *e.refs.One<Body>("body", kBody),
        *e.refs.One<DepthCamera>("depth_camera", kDepthCamera),
        *e.refs.One<DepthModel>("depth_model", kDepthModel), options, extras);
    Modality *pointer = modality.get();
    r.modalities_.push_back(std::move(modality));
    Register("DepthModality", e.name, pointer, {{kModality, pointer}});
  });
  ConfigureClass(spec("TextureModality"), [&](Entry &e) {
    TextureModality::Options options =
        e.metafile.empty() ? TextureModality::Options{}
                           : ReadOptionsFromMetafile<TextureModality::Options>(
                                 e.metafile, e.name);
    if (headless) options.visualization.display_visualization = false;
    TextureModality::Extras extras;
    extras.measure_occlusions =
        e.refs.One<DepthCamera>("measure_occlusions", kDepthCamera);
    extras.model_occlusions =
        e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
    auto modality = std::make_unique<TextureModality>(
        e.name, *e.refs.One<Body>("body", kBody),
        *e.refs.One<ColorCamera>("color_camera", kColorCamera),
        *e.refs.One<FocusedSilhouetteRenderer>("focused_silhouette_renderer",
                                               kFocusedSilhouetteRenderer),
        options, extras);
    Modality *pointer = modality.get();
    r.modalities_.push_back(std::move(modality));
    Register("TextureModality", e.name, pointer, {{kModality, pointer}});
  });

  // Links: children must be defined before the link naming them.
  ConfigureClass(spec("Link"), [&](Entry &e) {
    const Link::Options options =
        e.metafile.empty()
            ? Link::Options{}
            : ReadOptionsFromMetafile<Link::Options>(e.metafile, e.name);
    auto link = std::make_unique<Link>(
        e.name, e.refs.One<Body>("body", kBody),
        e.refs.List<Modality>("modalities", kModality), options);
    for (Link *child : e.refs.List<Link>("child_links", kLink))
      link->AddChildLink(*child);
    Link *pointer = link.get();
    r.links_.push_back(std::move(link));
    Register("Link", e.name, pointer, {{kLink, pointer}});
  });
  ConfigureClass(spec("Constraint"), [&](Entry &e) {
    const Constraint::Options options =
        e.metafile.empty()
            ? Constraint::Options{}
            : ReadOptionsFromMetafile<Constraint::Options>(e.metafile, e.name);
    r.constraints_.push_back(std::make_unique<Constraint>(
        e.name, *e.refs.One<Link>("link1", kLink),
        *e.refs.One<Link>("link2", kLink), options));
    Register("Constraint", e.name, r.constraints_.back().get(),
             {{kConstraint, r.constraints_.back().get()}});
  });
  ConfigureClass(spec("SoftConstraint"), [&](Entry &e) {
    const SoftConstraint::Options options =
        e.metafile.empty() ? SoftConstraint::Options{}
                           : ReadOptionsFromMetafile<SoftConstraint::Options>(
                                 e.metafile, e.name);
    r.soft_constraints_.push_back(std::make_unique<SoftConstraint>(
        e.name, *e.refs.One<Link>("link1", kLink),
        *e.refs.One<Link>("link2", kLink), options));
    Register("SoftConstraint", e.name, r.soft_constraints_.back().get(),
             {{kSoftConstraint, r.soft_constraints_.back().get()}});
  });
  ConfigureClass(spec("Optimizer"), [&](Entry &e) {
    const Optimizer::Options options =
        e.metafile.empty()
            ? Optimizer::Options{}
            : ReadOptionsFromMetafile<Optimizer::Options>(e.metafile, e.name);
    r.optimizers_.push_back(std::make_unique<Optimizer>(
        e.name, *e.refs.One<Link>("root_link", kLink),
        e.refs.List<Constraint>("constraints", kConstraint),
        e.refs.List<SoftConstraint>("soft_constraints", kSoftConstraint),
        options));
    Register("Optimizer", e.name, r.optimizers_.back().get(),
             {{kOptimizer, r.optimizers_.back().get()}});
  });

  // Detectors, refiners, publishers, subscribers, viewers.
  ConfigureClass(spec("StaticDetector"), [&](Entry &e) {
    auto detector = StaticDetector::FromMetafile(
        e.name, e.metafile, *e.refs.One<Optimizer>("optimizer", kOptimizer));
    Detector *pointer = detector.get();
    r.detectors_.push_back(std::move(detector));
    Register("StaticDetector", e.name, pointer, {{kDetector, pointer}});
  });
  ConfigureClass(spec("MarkerDetector"), [&](Entry &e) {
    auto detector = MarkerDetector::FromMetafile(
        e.name, e.metafile, *e.refs.One<Optimizer>("optimizer", kOptimizer),
        *e.refs.One<ColorCamera>("color_camera", kColorCamera));
    Detector *pointer = detector.get();
    r.detectors_.push_back(std::move(detector));
    Register("MarkerDetector", e.name, pointer, {{kDetector, pointer}});
  });
  ConfigureClass(spec("DepthGlobalDetector"), [&](Entry &e) {
    auto detector = DepthGlobalDetector::FromMetafile(
        e.name, e.metafile, *e.refs.One<Optimizer>("optimizer", kOptimizer),
        *e.refs.One<DepthCamera>("depth_camera", kDepthCamera));
    Detector *pointer = detector.get();
    r.detectors_.push_back(std::move(detector));
    Register("DepthGlobalDetector", e.name, pointer, {{kDetector, pointer}});
  });
  ConfigureClass(spec("ManualDetector"), [&](Entry &e) {
    auto detector = ManualDetector::FromMetafile(
        e.name, e.metafile, *e.refs.One<Optimizer>("optimizer", kOptimizer),
        *e.refs.One<ColorCamera>("color_camera", kColorCamera));
    Detector *pointer = detector.get();
    r.detectors_.push_back(std::move(detector));
    Register("ManualDetector", e.name, pointer, {{kDetector, pointer}});
  });
  ConfigureClass(spec("Refiner"), [&](Entry &e) {
    const Refiner::Options options =
        e.metafile.empty()
            ? Refiner::Options{}
            : ReadOptionsFromMetafile<Refiner::Options>(e.metafile, e.name);
    r.refiners_.push_back(std::make_unique<Refiner>(
        e.name, e.refs.List<Optimizer>("optimizers", kOptimizer), options));
    Register("Refiner", e.name, r.refiners_.back().get(),
             {{kRefiner, r.refiners_.back().get()}});
  });
  auto viewer_options = [&](auto options) {
    if (headless) options.display_images = false;
    return options;
  };
  ConfigureClass(spec("ImageColorViewer"), [&](Entry &e) {
    auto options = viewer_options(
        e.metafile.empty() ? ImageColorViewer::Options{}
                           : ReadOptionsFromMetafile<ImageColorViewer::Options>(
                                 e.metafile, e.name));
    r.viewers_.push_back(std::make_unique<ImageColorViewer>(
        e.name, *e.refs.One<ColorCamera>("color_camera", kColorCamera),
        options));
    Register("ImageColorViewer", e.name, r.viewers_.back().get(),
             {{kViewer, r.viewers_.back().get()}});
  });
  ConfigureClass(spec("ImageDepthViewer"), [&](Entry &e) {
    auto options = viewer_options(
        e.metafile.empty() ? ImageDepthViewer::Options{}
                           : ReadOptionsFromMetafile<ImageDepthViewer::Options>(
                                 e.metafile, e.name));
    r.viewers_.push_back(std::make_unique<ImageDepthViewer>(
        e.name, *e.refs.One<DepthCamera>("depth_camera", kDepthCamera),
        options));
    Register("ImageDepthViewer", e.name, r.viewers_.back().get(),
             {{kViewer, r.viewers_.back().get()}});
  });
  ConfigureClass(spec("NormalColorViewer"), [&](Entry &e) {
    auto options = viewer_options(
        e.metafile.empty()
            ? NormalColorViewer::Options{}
            : ReadOptionsFromMetafile<NormalColorViewer::Options>(e.metafile,
                                                                  e.name));
    r.viewers_.push_back(std::make_unique<NormalColorViewer>(
        e.name, *e.refs.One<ColorCamera>("color_camera", kColorCamera),
        *e.refs.One<RendererGeometry>("renderer_geometry", kRendererGeometry),
        options));
    Register("NormalColorViewer", e.name, r.viewers_.back().get(),
             {{kViewer, r.viewers_.back().get()}});
  });
  ConfigureClass(spec("NormalDepthViewer"), [&](Entry &e) {
    auto options = viewer_options(
        e.metafile.empty()
            ? NormalDepthViewer::Options{}
            : ReadOptionsFromMetafile<NormalDepthViewer::Options>(e.metafile,
                                                                  e.name));
    r.viewers_.push_back(std::make_unique<NormalDepthViewer>(
        e.name, *e.refs.One<DepthCamera>("depth_camera", kDepthCamera),
        *e.refs.One<RendererGeometry>("renderer_geometry", kRendererGeometry),
        options));
    Register("NormalDepthViewer", e.name, r.viewers_.back().get(),
             {{kViewer, r.viewers_.back().get()}});
  });
  // "-" is standard output; other paths are relative to the config file.
  auto inline_path = [&](Entry &e) {
    std::string text;
    e.reader->Required("path", &text);
    return text == "-" ? fs::path("-")
                       : (reader_.directory() / text).lexically_normal();
  };
  ConfigureClass(spec("JsonPosePublisher"), [&](Entry &e) {
    const fs::path path = inline_path(e);
    r.publishers_.push_back(std::make_unique<JsonPosePublisher>(e.name, path));
    Register("JsonPosePublisher", e.name, r.publishers_.back().get(),
             {{kPublisher, r.publishers_.back().get()}});
  });
  ConfigureClass(spec("CommandSubscriber"), [&](Entry &e) {
    const fs::path path = inline_path(e);
    r.subscribers_.push_back(std::make_unique<CommandSubscriber>(e.name, path));
    Register("CommandSubscriber", e.name, r.subscribers_.back().get(),
             {{kSubscriber, r.subscribers_.back().get()}});
  });
  int n_trackers = 0;
  ConfigureClass(spec("Tracker"), [&](Entry &e) {
    if (++n_trackers > 1)
      Fail(e.label, "", "a configuration holds exactly one Tracker");
    const Tracker::Options options =
        e.metafile.empty()
            ? Tracker::Options{}
            : ReadOptionsFromMetafile<Tracker::Options>(e.metafile, e.name);
    TrackerComponents components;
    components.optimizers = e.refs.List<Optimizer>("optimizers", kOptimizer);
    components.detectors = e.refs.List<Detector>("detectors", kDetector);
    components.refiners = e.refs.List<Refiner>("refiners", kRefiner);
    components.publishers = e.refs.List<Publisher>("publishers", kPublisher);
    components.subscribers =
        e.refs.List<Subscriber>("subscribers", kSubscriber);
    components.viewers = e.refs.List<Viewer>("viewers", kViewer);
    r.tracker_ = std::make_unique<Tracker>(e.name, components, options);
  });
  if (!r.tracker_)
    throw Error("the configuration has no Tracker entry", reader_.path());
  return std::move(result_);
}

std::unique_ptr<ConfiguredTracker> GenerateConfiguredTracker(
    const fs::path &path, const GeneratorOptions &options) {
  return ConfigGenerator(path, options).Generate();
}

Body *ConfiguredTracker::body(const std::string &name) const {
  for (const auto &body : bodies_)
    if (body->name() == name) return body.get();
  return nullptr;
}

Optimizer *ConfiguredTracker::optimizer(const std::string &name) const {
  for (const auto &optimizer : optimizers_)
    if (optimizer->name() == name) return optimizer.get();
  return nullptr;
}

Camera *ConfiguredTracker::camera(const std::string &name) const {
  for (const auto &camera : cameras_)
    if (camera->name() == name) return camera.get();
  return nullptr;
}

Viewer *ConfiguredTracker::viewer(const std::string &name) const {
  for (const auto &viewer : viewers_)
    if (viewer->name() == name) return viewer.get();
  return nullptr;
}

Modality *ConfiguredTracker::modality(const std::string &name) const {
  for (const auto &modality : modalities_)
    if (modality->name() == name) return modality.get();
  return nullptr;
}

}  // namespace kinetrack
