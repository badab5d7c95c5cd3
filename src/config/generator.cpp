// SPDX-License-Identifier: MIT
// The generator is data driven: every class has one row in Classes() below,
// with its entry keys and references, its metafile keys and check, what it
// can be referenced as and its builder; the same table checks configuration
// files, resolves references, builds the objects in order and documents the
// format (ConfigSchema).
#include <cxxabi.h>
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
#include <kinetrack/model/model_pair.h>
#include <kinetrack/tracker/pose_io.h>

#include <functional>
#include <optional>
#include <set>
#include <typeinfo>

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

// ---------------------------------------------------------------------------
// Entries and what they are built into

// A built entry: the object, as the pointer of each category it can be
// referenced as.
struct ConfigObject {
  std::string class_name;
  uint32_t categories = 0;
  std::map<uint32_t, void *> pointers;  // per category, converted
};
using Built = std::vector<std::pair<Category, void *>>;

// Resolved references of one entry.
struct ConfigRefs {
  std::map<std::string, std::vector<const ConfigObject *>> values;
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
    for (const ConfigObject *object : it->second)
      list.push_back(static_cast<T *>(object->pointers.at(category)));
    return list;
  }
};

struct ConfigEntry {
  std::string label;  // "RegionModality 'region'"
  std::string name;
  fs::path metafile;
  // Reference key -> names, as written.
  std::map<std::string, std::vector<std::string>> ref_names;
  ConfigRefs refs;
  MetafileReader *reader = nullptr;
};

namespace internal {
// What a class's builder adds to and reads besides its entry.
struct ConfigBuildContext {
  ConfiguredTracker &result;
  const GeneratorOptions &options;
  fs::path config_directory;

  // Moves a built object into the ConfiguredTracker that owns it.
  template <typename T>
  T *Own(std::unique_ptr<T> object) {
    T *pointer = object.get();
    if constexpr (std::is_base_of_v<Body, T>)
      result.bodies_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<ColorHistograms, T>)
      result.color_histograms_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<RendererGeometry, T>)
      result.renderer_geometries_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Camera, T>)
      result.cameras_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Renderer, T>)
      result.renderers_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<RegionModel, T>)
      result.region_models_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<DepthModel, T>)
      result.depth_models_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Modality, T>)
      result.modalities_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Link, T>)
      result.links_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Constraint, T>)
      result.constraints_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<SoftConstraint, T>)
      result.soft_constraints_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Optimizer, T>)
      result.optimizers_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Detector, T>)
      result.detectors_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Refiner, T>)
      result.refiners_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Publisher, T>)
      result.publishers_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Subscriber, T>)
      result.subscribers_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Viewer, T>)
      result.viewers_.push_back(std::move(object));
    else if constexpr (std::is_base_of_v<Tracker, T>)
      result.tracker_ = std::move(object);
    else
      static_assert(sizeof(T) == 0, "no owner for this type");
    return pointer;
  }
  ModelProgress Progress(const std::string &model) const {
    if (!options.model_progress) return {};
    auto callback = options.model_progress;
    return [callback, model](int done, int total) {
      callback(model, done, total);
    };
  }
};
}  // namespace internal
using BuildContext = internal::ConfigBuildContext;

namespace {

// The object as each category's type it is.
template <typename T>
Built Pointers(T *object) {
  Built built;
  auto add = [&](Category category, auto *base) {
    built.emplace_back(category, static_cast<void *>(base));
  };
  if constexpr (std::is_base_of_v<Body, T>)
    add(kBody, static_cast<Body *>(object));
  if constexpr (std::is_base_of_v<RendererGeometry, T>)
    add(kRendererGeometry, static_cast<RendererGeometry *>(object));
  if constexpr (std::is_base_of_v<ColorHistograms, T>)
    add(kColorHistograms, static_cast<ColorHistograms *>(object));
  if constexpr (std::is_base_of_v<ColorCamera, T>)
    add(kColorCamera, static_cast<ColorCamera *>(object));
  if constexpr (std::is_base_of_v<DepthCamera, T>)
    add(kDepthCamera, static_cast<DepthCamera *>(object));
  if constexpr (std::is_base_of_v<Camera, T>)
    add(kCamera, static_cast<Camera *>(object));
  if constexpr (std::is_base_of_v<Renderer, T>)
    add(kRenderer, static_cast<Renderer *>(object));
  if constexpr (std::is_base_of_v<FocusedRenderer, T>)
    add(kFocusedRenderer, static_cast<FocusedRenderer *>(object));
  if constexpr (std::is_base_of_v<FocusedSilhouetteRenderer, T>)
    add(kFocusedSilhouetteRenderer,
        static_cast<FocusedSilhouetteRenderer *>(object));
  if constexpr (std::is_base_of_v<RegionModel, T>)
    add(kRegionModel, static_cast<RegionModel *>(object));
  if constexpr (std::is_base_of_v<DepthModel, T>)
    add(kDepthModel, static_cast<DepthModel *>(object));
  if constexpr (std::is_base_of_v<Modality, T>)
    add(kModality, static_cast<Modality *>(object));
  if constexpr (std::is_base_of_v<Link, T>)
    add(kLink, static_cast<Link *>(object));
  if constexpr (std::is_base_of_v<Constraint, T>)
    add(kConstraint, static_cast<Constraint *>(object));
  if constexpr (std::is_base_of_v<SoftConstraint, T>)
    add(kSoftConstraint, static_cast<SoftConstraint *>(object));
  if constexpr (std::is_base_of_v<Optimizer, T>)
    add(kOptimizer, static_cast<Optimizer *>(object));
  if constexpr (std::is_base_of_v<Detector, T>)
    add(kDetector, static_cast<Detector *>(object));
  if constexpr (std::is_base_of_v<Refiner, T>)
    add(kRefiner, static_cast<Refiner *>(object));
  if constexpr (std::is_base_of_v<Publisher, T>)
    add(kPublisher, static_cast<Publisher *>(object));
  if constexpr (std::is_base_of_v<Subscriber, T>)
    add(kSubscriber, static_cast<Subscriber *>(object));
  if constexpr (std::is_base_of_v<Viewer, T>)
    add(kViewer, static_cast<Viewer *>(object));
  return built;
}

template <typename T>
Built Keep(BuildContext &c, std::unique_ptr<T> object) {
  return Pointers(c.Own(std::move(object)));
}

// An entry's options: its metafile's, or the class's defaults without one.
template <typename Options>
Options OptionsOf(const ConfigEntry &e) {
  return e.metafile.empty()
             ? Options{}
             : ReadOptionsFromMetafile<Options>(e.metafile, e.name);
}

std::vector<const Body *> Constant(const std::vector<Body *> &bodies) {
  return {bodies.begin(), bodies.end()};
}

// The builders, one per class (the table below names each once).

Built BuildBody(BuildContext &c, ConfigEntry &e) {
  return Keep(c, Body::FromMetafile(e.name, e.metafile));
}

Built BuildColorHistograms(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<ColorHistograms>(
                     e.name, OptionsOf<ColorHistograms::Options>(e)));
}

Built BuildRendererGeometry(BuildContext &c, ConfigEntry &e) {
  RendererGeometry *geometry =
      c.Own(std::make_unique<RendererGeometry>(e.name));
  std::map<int, std::string> ids;
  for (Body *body : e.refs.List<Body>("bodies", kBody)) {
    geometry->AddBody(*body);
    const auto [it, inserted] = ids.emplace(body->body_id(), body->name());
    if (!inserted)
      throw Error("bodies '" + it->second + "' and '" + body->name() +
                      "' have the same body_id " +
                      std::to_string(body->body_id()) +
                      "; silhouettes could not tell them apart (set body_id)",
                  {}, "bodies");
  }
  return Pointers(geometry);
}

// Cameras, or the recordings that replace them (GeneratorOptions::
// replay_directory).
template <typename CameraT>
Built BuildCamera(BuildContext &c, ConfigEntry &e) {
  constexpr bool kColor = std::is_base_of_v<ColorCamera, CameraT>;
  std::unique_ptr<Camera> camera;
  if (!c.options.replay_directory.empty()) {
    const fs::path replay = c.options.replay_directory / (e.name + ".yaml");
    if constexpr (kColor)
      camera = LoaderColorCamera::FromMetafile(e.name, replay);
    else
      camera = LoaderDepthCamera::FromMetafile(e.name, replay);
  } else if (e.metafile.empty()) {
    camera = std::make_unique<CameraT>(e.name, typename CameraT::Options{});
  } else {
    camera = CameraT::FromMetafile(e.name, e.metafile);
  }
  Camera *pointer = c.Own(std::move(camera));
  if constexpr (kColor)
    return Pointers(static_cast<ColorCamera *>(pointer));
  else
    return Pointers(static_cast<DepthCamera *>(pointer));
}

template <typename RendererT>
Built BuildFullRenderer(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<RendererT>(
                     e.name,
                     *e.refs.One<RendererGeometry>("renderer_geometry",
                                                   kRendererGeometry),
                     *e.refs.One<Camera>("camera", kCamera),
                     OptionsOf<typename RendererT::Options>(e)));
}

template <typename RendererT>
Built BuildFocusedRenderer(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<RendererT>(
                     e.name,
                     *e.refs.One<RendererGeometry>("renderer_geometry",
                                                   kRendererGeometry),
                     *e.refs.One<Camera>("camera", kCamera),
                     Constant(e.refs.List<Body>("referenced_bodies", kBody)),
                     OptionsOf<typename RendererT::Options>(e)));
}

// A RegionModel entry's related bodies.
RegionModel::RelatedBodies RelatedBodiesOf(const ConfigEntry &e) {
  RegionModel::RelatedBodies related;
  related.fixed_bodies = Constant(e.refs.List<Body>("fixed_bodies", kBody));
  related.movable_bodies = Constant(e.refs.List<Body>("movable_bodies", kBody));
  related.fixed_same_region_bodies =
      Constant(e.refs.List<Body>("fixed_same_region_bodies", kBody));
  related.movable_same_region_bodies =
      Constant(e.refs.List<Body>("movable_same_region_bodies", kBody));
  return related;
}

Built BuildRegionModel(BuildContext &c, ConfigEntry &e) {
  return Keep(c, RegionModel::FromMetafile(
                     e.name, e.metafile, *e.refs.One<Body>("body", kBody),
                     RelatedBodiesOf(e), c.Progress(e.name)));
}

Built BuildDepthModel(BuildContext &c, ConfigEntry &e) {
  return Keep(c, DepthModel::FromMetafile(
                     e.name, e.metafile, *e.refs.One<Body>("body", kBody),
                     Constant(e.refs.List<Body>("occlusion_bodies", kBody)),
                     c.Progress(e.name)));
}

// A RegionModel and a DepthModel entry of the same body: one render per
// view for both where both are generated (MakeRegionAndDepthModels). Errors
// name the metafile of the model they concern, as FromMetafile's do.
RegionAndDepthModels BuildRegionAndDepthModels(BuildContext &c,
                                               ConfigEntry &region_entry,
                                               ConfigEntry &depth_entry) {
  auto options_of = [](const ConfigEntry &e) {
    return ReadOptionsFromMetafile<ModelOptions>(e.metafile, e.name);
  };
  const RegionModelInputs region{region_entry.name, options_of(region_entry),
                                 RelatedBodiesOf(region_entry),
                                 c.Progress(region_entry.name),
                                 region_entry.metafile};
  const DepthModelInputs depth{
      depth_entry.name, options_of(depth_entry),
      Constant(depth_entry.refs.List<Body>("occlusion_bodies", kBody)),
      c.Progress(depth_entry.name), depth_entry.metafile};
  return MakeRegionAndDepthModels(*region_entry.refs.One<Body>("body", kBody),
                                  region, depth);
}

// A modality's options, with windows off when headless.
template <typename ModalityT>
typename ModalityT::Options ModalityOptions(const BuildContext &c,
                                            const ConfigEntry &e) {
  auto options = OptionsOf<typename ModalityT::Options>(e);
  if (c.options.headless) options.visualization.display_visualization = false;
  return options;
}

Built BuildRegionModality(BuildContext &c, ConfigEntry &e) {
  RegionModality::Extras extras;
  extras.measure_occlusions =
      e.refs.One<DepthCamera>("measure_occlusions", kDepthCamera);
  extras.model_occlusions =
      e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
  extras.region_checking = e.refs.One<FocusedSilhouetteRenderer>(
      "use_region_checking", kFocusedSilhouetteRenderer);
  extras.shared_color_histograms = e.refs.One<ColorHistograms>(
      "use_shared_color_histograms", kColorHistograms);
  return Keep(c, std::make_unique<RegionModality>(
                     e.name, *e.refs.One<Body>("body", kBody),
                     *e.refs.One<ColorCamera>("color_camera", kColorCamera),
                     *e.refs.One<RegionModel>("region_model", kRegionModel),
                     ModalityOptions<RegionModality>(c, e), extras));
}

Built BuildDepthModality(BuildContext &c, ConfigEntry &e) {
  DepthModality::Extras extras;
  extras.model_occlusions =
      e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
  extras.silhouette_checking = e.refs.One<FocusedSilhouetteRenderer>(
      "use_silhouette_checking", kFocusedSilhouetteRenderer);
  return Keep(c, std::make_unique<DepthModality>(
                     e.name, *e.refs.One<Body>("body", kBody),
                     *e.refs.One<DepthCamera>("depth_camera", kDepthCamera),
                     *e.refs.One<DepthModel>("depth_model", kDepthModel),
                     ModalityOptions<DepthModality>(c, e), extras));
}

Built BuildTextureModality(BuildContext &c, ConfigEntry &e) {
  TextureModality::Extras extras;
  extras.measure_occlusions =
      e.refs.One<DepthCamera>("measure_occlusions", kDepthCamera);
  extras.model_occlusions =
      e.refs.One<FocusedRenderer>("model_occlusions", kFocusedRenderer);
  return Keep(
      c, std::make_unique<TextureModality>(
             e.name, *e.refs.One<Body>("body", kBody),
             *e.refs.One<ColorCamera>("color_camera", kColorCamera),
             *e.refs.One<FocusedSilhouetteRenderer>(
                 "focused_silhouette_renderer", kFocusedSilhouetteRenderer),
             ModalityOptions<TextureModality>(c, e), extras));
}

// Children must be defined before the link naming them.
Built BuildLink(BuildContext &c, ConfigEntry &e) {
  auto link =
      std::make_unique<Link>(e.name, e.refs.One<Body>("body", kBody),
                             e.refs.List<Modality>("modalities", kModality),
                             OptionsOf<Link::Options>(e));
  for (Link *child : e.refs.List<Link>("child_links", kLink))
    link->AddChildLink(*child);
  return Keep(c, std::move(link));
}

template <typename ConstraintT>
Built BuildConstraint(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<ConstraintT>(
                     e.name, *e.refs.One<Link>("link1", kLink),
                     *e.refs.One<Link>("link2", kLink),
                     OptionsOf<typename ConstraintT::Options>(e)));
}

Built BuildOptimizer(BuildContext &c, ConfigEntry &e) {
  return Keep(
      c, std::make_unique<Optimizer>(
             e.name, *e.refs.One<Link>("root_link", kLink),
             e.refs.List<Constraint>("constraints", kConstraint),
             e.refs.List<SoftConstraint>("soft_constraints", kSoftConstraint),
             OptionsOf<Optimizer::Options>(e)));
}

Optimizer &OptimizerOf(const ConfigEntry &e) {
  return *e.refs.One<Optimizer>("optimizer", kOptimizer);
}
ColorCamera &ColorCameraOf(const ConfigEntry &e) {
  return *e.refs.One<ColorCamera>("color_camera", kColorCamera);
}
DepthCamera &DepthCameraOf(const ConfigEntry &e) {
  return *e.refs.One<DepthCamera>("depth_camera", kDepthCamera);
}
RendererGeometry &GeometryOf(const ConfigEntry &e) {
  return *e.refs.One<RendererGeometry>("renderer_geometry", kRendererGeometry);
}

Built BuildStaticDetector(BuildContext &c, ConfigEntry &e) {
  return Keep(c,
              StaticDetector::FromMetafile(e.name, e.metafile, OptimizerOf(e)));
}
Built BuildMarkerDetector(BuildContext &c, ConfigEntry &e) {
  return Keep(c, MarkerDetector::FromMetafile(
                     e.name, e.metafile, OptimizerOf(e), ColorCameraOf(e)));
}
Built BuildDepthGlobalDetector(BuildContext &c, ConfigEntry &e) {
  return Keep(c, DepthGlobalDetector::FromMetafile(
                     e.name, e.metafile, OptimizerOf(e), DepthCameraOf(e)));
}
Built BuildColorGlobalDetector(BuildContext &c, ConfigEntry &e) {
  return Keep(c, ColorGlobalDetector::FromMetafile(
                     e.name, e.metafile, OptimizerOf(e), ColorCameraOf(e),
                     e.refs.One<DepthCamera>("depth_camera", kDepthCamera)));
}
Built BuildManualDetector(BuildContext &c, ConfigEntry &e) {
  return Keep(c, ManualDetector::FromMetafile(
                     e.name, e.metafile, OptimizerOf(e), ColorCameraOf(e)));
}

Built BuildRefiner(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<Refiner>(
                     e.name, e.refs.List<Optimizer>("optimizers", kOptimizer),
                     OptionsOf<Refiner::Options>(e)));
}

// A viewer's options, with windows off when headless.
template <typename ViewerT>
typename ViewerT::Options ViewerOptions(const BuildContext &c,
                                        const ConfigEntry &e) {
  auto options = OptionsOf<typename ViewerT::Options>(e);
  if (c.options.headless) options.display_images = false;
  return options;
}
Built BuildImageColorViewer(BuildContext &c, ConfigEntry &e) {
  return Keep(
      c, std::make_unique<ImageColorViewer>(
             e.name, ColorCameraOf(e), ViewerOptions<ImageColorViewer>(c, e)));
}
Built BuildImageDepthViewer(BuildContext &c, ConfigEntry &e) {
  return Keep(
      c, std::make_unique<ImageDepthViewer>(
             e.name, DepthCameraOf(e), ViewerOptions<ImageDepthViewer>(c, e)));
}
Built BuildNormalColorViewer(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<NormalColorViewer>(
                     e.name, ColorCameraOf(e), GeometryOf(e),
                     ViewerOptions<NormalColorViewer>(c, e)));
}
Built BuildNormalDepthViewer(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<NormalDepthViewer>(
                     e.name, DepthCameraOf(e), GeometryOf(e),
                     ViewerOptions<NormalDepthViewer>(c, e)));
}

// The extension classes' inline "path": "-" is standard output; other paths
// are relative to the configuration file.
fs::path InlinePath(const BuildContext &c, ConfigEntry &e) {
  std::string text;
  e.reader->Required("path", &text);
  return text == "-" ? fs::path("-")
                     : (c.config_directory / text).lexically_normal();
}
Built BuildJsonPosePublisher(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<JsonPosePublisher>(e.name, InlinePath(c, e)));
}
Built BuildCommandSubscriber(BuildContext &c, ConfigEntry &e) {
  return Keep(c, std::make_unique<CommandSubscriber>(e.name, InlinePath(c, e)));
}

Built BuildTracker(BuildContext &c, ConfigEntry &e) {
  TrackerComponents components;
  components.optimizers = e.refs.List<Optimizer>("optimizers", kOptimizer);
  components.detectors = e.refs.List<Detector>("detectors", kDetector);
  components.refiners = e.refs.List<Refiner>("refiners", kRefiner);
  components.publishers = e.refs.List<Publisher>("publishers", kPublisher);
  components.subscribers = e.refs.List<Subscriber>("subscribers", kSubscriber);
  components.viewers = e.refs.List<Viewer>("viewers", kViewer);
  c.Own(std::make_unique<Tracker>(e.name, components,
                                  OptionsOf<Tracker::Options>(e)));
  return {};  // nothing references the tracker
}

// A class's metafile keys: the keys and the options struct they belong to.
struct MetafileKeys {
  std::vector<KeyLister::Key> (*list)();
  std::string (*options_type)();
};
template <typename Options>
std::string OptionsTypeName() {
  int status = 0;
  std::unique_ptr<char, void (*)(void *)> name(
      abi::__cxa_demangle(typeid(Options).name(), nullptr, nullptr, &status),
      std::free);
  return status == 0 && name ? std::string(name.get())
                             : std::string(typeid(Options).name());
}
std::vector<KeyLister::Key> ListNoKeys() { return {}; }
std::string NoOptionsType() { return {}; }
template <typename Options>
constexpr MetafileKeys KeysOf = {&OptionKeys<Options>,
                                 &OptionsTypeName<Options>};
constexpr MetafileKeys NoKeys = {&ListNoKeys, &NoOptionsType};

// How a class's metafile is checked without building anything (read and
// validate its Options).
template <typename Options>
void CheckMetafile(const fs::path &path, const std::string &name) {
  ReadOptionsFromMetafile<Options>(path, name);
}
void CheckBodyMetafile(const fs::path &path, const std::string &name) {
  const auto options = ReadOptionsFromMetafile<Body::Options>(path, name);
  std::error_code error;
  if (!fs::is_regular_file(options.geometry_path, error))
    throw Error(
        "geometry file '" + options.geometry_path.string() + "' does not exist",
        path, "geometry_path");
}

}  // namespace

// One row per class: its entry keys and references, its metafile's keys and
// check, what it can be referenced as, and its builder. Classes are built in
// the table's order (references point to earlier classes).
struct ClassSpec {
  const char *name;
  Metafile metafile;
  std::vector<RefSpec> refs;
  MetafileKeys metafile_keys;
  uint32_t categories;
  void (*check_metafile)(const fs::path &path, const std::string &name);
  Built (*build)(BuildContext &context, ConfigEntry &entry);
  bool built = true;  // false: known, not part of this build
};

const uint32_t kColorCameraKinds = kColorCamera | kCamera;
const uint32_t kDepthCameraKinds = kDepthCamera | kCamera;
const uint32_t kFocusedKinds = kRenderer | kFocusedRenderer;

const std::vector<ClassSpec> &Classes() {
  static const std::vector<RefSpec> kRendererRefs = {
      {"renderer_geometry", Shape::kOne, kRendererGeometry, true},
      {"camera", Shape::kOne, kCamera, true}};
  static const std::vector<RefSpec> kFocusedRendererRefs = {
      {"renderer_geometry", Shape::kOne, kRendererGeometry, true},
      {"camera", Shape::kOne, kCamera, true},
      {"referenced_bodies", Shape::kList, kBody, false}};
  static const std::vector<RefSpec> kLinkPairRefs = {
      {"link1", Shape::kOne, kLink, true}, {"link2", Shape::kOne, kLink, true}};
  static const std::vector<ClassSpec> classes = {
      {"Body",
       Metafile::kRequired,
       {},
       KeysOf<Body::Options>,
       kBody,
       CheckBodyMetafile,
       BuildBody},
      {"ColorHistograms",
       Metafile::kOptional,
       {},
       KeysOf<ColorHistograms::Options>,
       kColorHistograms,
       CheckMetafile<ColorHistograms::Options>,
       BuildColorHistograms},
      {"RendererGeometry",
       Metafile::kNone,
       {{"bodies", Shape::kList, kBody, false}},
       NoKeys,
       kRendererGeometry,
       nullptr,
       BuildRendererGeometry},
      {"LoaderColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<LoaderColorCamera::Options>,
       kColorCameraKinds,
       CheckMetafile<LoaderColorCamera::Options>,
       BuildCamera<LoaderColorCamera>},
      {"LoaderDepthCamera",
       Metafile::kRequired,
       {},
       KeysOf<LoaderDepthCamera::Options>,
       kDepthCameraKinds,
       CheckMetafile<LoaderDepthCamera::Options>,
       BuildCamera<LoaderDepthCamera>},
      {"VideoColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<VideoColorCamera::Options>,
       kColorCameraKinds,
       CheckMetafile<VideoColorCamera::Options>,
       BuildCamera<VideoColorCamera>},
      {"ExternalColorCamera",
       Metafile::kRequired,
       {},
       KeysOf<ExternalColorCamera::Options>,
       kColorCameraKinds,
       CheckMetafile<ExternalColorCamera::Options>,
       BuildCamera<ExternalColorCamera>},
      {"ExternalDepthCamera",
       Metafile::kRequired,
       {},
       KeysOf<ExternalDepthCamera::Options>,
       kDepthCameraKinds,
       CheckMetafile<ExternalDepthCamera::Options>,
       BuildCamera<ExternalDepthCamera>},
      {"OpenNI2ColorCamera",
       Metafile::kOptional,
       {},
       KeysOf<OpenNI2ColorCamera::Options>,
       kColorCameraKinds,
       CheckMetafile<OpenNI2ColorCamera::Options>,
       BuildCamera<OpenNI2ColorCamera>},
      {"OpenNI2DepthCamera",
       Metafile::kOptional,
       {},
       KeysOf<OpenNI2DepthCamera::Options>,
       kDepthCameraKinds,
       CheckMetafile<OpenNI2DepthCamera::Options>,
       BuildCamera<OpenNI2DepthCamera>},
      {"RealSenseColorCamera",
       Metafile::kOptional,
       {},
       NoKeys,
       kColorCameraKinds,
       nullptr,
       nullptr,
       false},
      {"RealSenseDepthCamera",
       Metafile::kOptional,
       {},
       NoKeys,
       kDepthCameraKinds,
       nullptr,
       nullptr,
       false},
      {"AzureKinectColorCamera",
       Metafile::kOptional,
       {},
       NoKeys,
       kColorCameraKinds,
       nullptr,
       nullptr,
       false},
      {"AzureKinectDepthCamera",
       Metafile::kOptional,
       {},
       NoKeys,
       kDepthCameraKinds,
       nullptr,
       nullptr,
       false},
      // Renderers follow the cameras (GeneratorOptions::cameras_only stops
      // at the first).
      {"FocusedBasicDepthRenderer", Metafile::kOptional, kFocusedRendererRefs,
       KeysOf<FocusedBasicDepthRenderer::Options>, kFocusedKinds,
       CheckMetafile<FocusedBasicDepthRenderer::Options>,
       BuildFocusedRenderer<FocusedBasicDepthRenderer>},
      {"FullBasicDepthRenderer", Metafile::kOptional, kRendererRefs,
       KeysOf<FullBasicDepthRenderer::Options>, kRenderer,
       CheckMetafile<FullBasicDepthRenderer::Options>,
       BuildFullRenderer<FullBasicDepthRenderer>},
      {"FocusedSilhouetteRenderer", Metafile::kOptional, kFocusedRendererRefs,
       KeysOf<FocusedSilhouetteRenderer::Options>,
       kFocusedKinds | kFocusedSilhouetteRenderer,
       CheckMetafile<FocusedSilhouetteRenderer::Options>,
       BuildFocusedRenderer<FocusedSilhouetteRenderer>},
      {"FullSilhouetteRenderer", Metafile::kOptional, kRendererRefs,
       KeysOf<FullSilhouetteRenderer::Options>, kRenderer,
       CheckMetafile<FullSilhouetteRenderer::Options>,
       BuildFullRenderer<FullSilhouetteRenderer>},
      {"FocusedNormalRenderer", Metafile::kOptional, kFocusedRendererRefs,
       KeysOf<FocusedNormalRenderer::Options>, kFocusedKinds,
       CheckMetafile<FocusedNormalRenderer::Options>,
       BuildFocusedRenderer<FocusedNormalRenderer>},
      {"FullNormalRenderer", Metafile::kOptional, kRendererRefs,
       KeysOf<FullNormalRenderer::Options>, kRenderer,
       CheckMetafile<FullNormalRenderer::Options>,
       BuildFullRenderer<FullNormalRenderer>},
      {"RegionModel",
       Metafile::kRequired,
       {{"body", Shape::kOne, kBody, true},
        {"fixed_bodies", Shape::kList, kBody, false},
        {"movable_bodies", Shape::kList, kBody, false},
        {"fixed_same_region_bodies", Shape::kList, kBody, false},
        {"movable_same_region_bodies", Shape::kList, kBody, false}},
       KeysOf<RegionModel::Options>,
       kRegionModel,
       CheckMetafile<RegionModel::Options>,
       BuildRegionModel},
      {"DepthModel",
       Metafile::kRequired,
       {{"body", Shape::kOne, kBody, true},
        {"occlusion_bodies", Shape::kList, kBody, false}},
       KeysOf<DepthModel::Options>,
       kDepthModel,
       CheckMetafile<DepthModel::Options>,
       BuildDepthModel},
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
       KeysOf<RegionModality::Options>,
       kModality,
       CheckMetafile<RegionModality::Options>,
       BuildRegionModality},
      {"DepthModality",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, true},
        {"depth_camera", Shape::kOne, kDepthCamera, true},
        {"depth_model", Shape::kOne, kDepthModel, true},
        {"model_occlusions", Shape::kNested, kFocusedRenderer, false,
         "focused_depth_renderer"},
        {"use_silhouette_checking", Shape::kNested, kFocusedSilhouetteRenderer,
         false, "focused_silhouette_renderer"}},
       KeysOf<DepthModality::Options>,
       kModality,
       CheckMetafile<DepthModality::Options>,
       BuildDepthModality},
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
       KeysOf<TextureModality::Options>,
       kModality,
       CheckMetafile<TextureModality::Options>,
       BuildTextureModality},
      {"Link",
       Metafile::kOptional,
       {{"body", Shape::kOne, kBody, false},
        {"modalities", Shape::kList, kModality, false},
        {"child_links", Shape::kList, kLink, false}},
       KeysOf<Link::Options>,
       kLink,
       CheckMetafile<Link::Options>,
       BuildLink},
      {"Constraint", Metafile::kOptional, kLinkPairRefs,
       KeysOf<Constraint::Options>, kConstraint,
       CheckMetafile<Constraint::Options>, BuildConstraint<Constraint>},
      {"SoftConstraint", Metafile::kOptional, kLinkPairRefs,
       KeysOf<SoftConstraint::Options>, kSoftConstraint,
       CheckMetafile<SoftConstraint::Options>, BuildConstraint<SoftConstraint>},
      {"Optimizer",
       Metafile::kOptional,
       {{"root_link", Shape::kOne, kLink, true},
        {"constraints", Shape::kList, kConstraint, false},
        {"soft_constraints", Shape::kList, kSoftConstraint, false}},
       KeysOf<Optimizer::Options>,
       kOptimizer,
       CheckMetafile<Optimizer::Options>,
       BuildOptimizer},
      {"StaticDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true}},
       KeysOf<StaticDetector::Options>,
       kDetector,
       CheckMetafile<StaticDetector::Options>,
       BuildStaticDetector},
      {"MarkerDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<MarkerDetector::Options>,
       kDetector,
       CheckMetafile<MarkerDetector::Options>,
       BuildMarkerDetector},
      {"DepthGlobalDetector",
       Metafile::kOptional,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"depth_camera", Shape::kOne, kDepthCamera, true}},
       KeysOf<DepthGlobalDetector::Options>,
       kDetector,
       CheckMetafile<DepthGlobalDetector::Options>,
       BuildDepthGlobalDetector},
      {"ColorGlobalDetector",
       Metafile::kOptional,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"color_camera", Shape::kOne, kColorCamera, true},
        {"depth_camera", Shape::kOne, kDepthCamera, false}},
       KeysOf<ColorGlobalDetector::Options>,
       kDetector,
       CheckMetafile<ColorGlobalDetector::Options>,
       BuildColorGlobalDetector},
      {"ManualDetector",
       Metafile::kRequired,
       {{"optimizer", Shape::kOne, kOptimizer, true},
        {"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<ManualDetector::Options>,
       kDetector,
       CheckMetafile<ManualDetector::Options>,
       BuildManualDetector},
      {"Refiner",
       Metafile::kOptional,
       {{"optimizers", Shape::kList, kOptimizer, true}},
       KeysOf<Refiner::Options>,
       kRefiner,
       CheckMetafile<Refiner::Options>,
       BuildRefiner},
      {"ImageColorViewer",
       Metafile::kOptional,
       {{"color_camera", Shape::kOne, kColorCamera, true}},
       KeysOf<ImageColorViewer::Options>,
       kViewer,
       CheckMetafile<ImageColorViewer::Options>,
       BuildImageColorViewer},
      {"ImageDepthViewer",
       Metafile::kOptional,
       {{"depth_camera", Shape::kOne, kDepthCamera, true}},
       KeysOf<ImageDepthViewer::Options>,
       kViewer,
       CheckMetafile<ImageDepthViewer::Options>,
       BuildImageDepthViewer},
      {"NormalColorViewer",
       Metafile::kOptional,
       {{"color_camera", Shape::kOne, kColorCamera, true},
        {"renderer_geometry", Shape::kOne, kRendererGeometry, true}},
       KeysOf<NormalColorViewer::Options>,
       kViewer,
       CheckMetafile<NormalColorViewer::Options>,
       BuildNormalColorViewer},
      {"NormalDepthViewer",
       Metafile::kOptional,
       {{"depth_camera", Shape::kOne, kDepthCamera, true},
        {"renderer_geometry", Shape::kOne, kRendererGeometry, true}},
       KeysOf<NormalDepthViewer::Options>,
       kViewer,
       CheckMetafile<NormalDepthViewer::Options>,
       BuildNormalDepthViewer},
      // kinetrack extensions: a JSON-lines pose publisher and a command
      // subscriber, with their file given inline ("path", relative to the
      // configuration file; "-" is standard output).
      {"JsonPosePublisher",
       Metafile::kNone,
       {},
       NoKeys,
       kPublisher,
       nullptr,
       BuildJsonPosePublisher},
      {"CommandSubscriber",
       Metafile::kNone,
       {},
       NoKeys,
       kSubscriber,
       nullptr,
       BuildCommandSubscriber},
      {"Tracker",
       Metafile::kOptional,
       {{"optimizers", Shape::kList, kOptimizer, true},
        {"detectors", Shape::kList, kDetector, false},
        {"publishers", Shape::kList, kPublisher, false},
        {"subscribers", Shape::kList, kSubscriber, false},
        {"refiners", Shape::kList, kRefiner, false},
        {"viewers", Shape::kList, kViewer, false}},
       KeysOf<Tracker::Options>,
       0,
       CheckMetafile<Tracker::Options>,
       BuildTracker},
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

const ClassSpec &SpecOf(const std::string &class_name) {
  for (const ClassSpec &spec : Classes())
    if (class_name == spec.name) return spec;
  throw Error("internal: no class " + class_name);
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
    entry.metafile_key_details = spec.metafile_keys.list();
    entry.options_type = spec.metafile_keys.options_type();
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
  using Object = ConfigObject;
  using Entry = ConfigEntry;
  // What the check pass knows of an entry (nothing is built then).
  struct Declared {
    std::string class_name;
    uint32_t categories = 0;
    std::map<std::string, std::vector<std::string>> ref_names;
    // Focused silhouette renderers: the ids they draw.
    std::optional<IDType> id_type;
  };

  // Adds a built entry to the name table later entries resolve against.
  void Register(const ClassSpec &spec, const std::string &name,
                const Built &built) {
    Object entry;
    entry.class_name = spec.name;
    for (const auto &[category, pointer] : built) {
      entry.categories |= category;
      entry.pointers[category] = pointer;
    }
    if (entry.categories != spec.categories)
      throw Error(std::string("internal: ") + spec.name +
                  " was built as other categories than its table row says");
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
  // Parses every entry of the class in turn, resolves its references and
  // passes it to `use`.
  void ForEachEntry(const ClassSpec &spec,
                    const std::function<void(Entry &)> &use);
  // Builds one entry with `build` and registers it; errors name the entry.
  void BuildEntry(const ClassSpec &spec, Entry &entry,
                  const std::function<Built()> &build);
  // Builds every entry of the class (its table row's builder).
  void ConfigureClass(const ClassSpec &spec, BuildContext &context);
  // The RegionModel and DepthModel entries: each region model with the
  // first depth model of the same body as a pair (one render per view for
  // both, BuildRegionAndDepthModels), the others alone.
  void ConfigureModels(const ClassSpec &region_spec,
                       const ClassSpec &depth_spec, BuildContext &context);
  // The check pass: every entry, reference, key and metafile of the whole
  // configuration, before anything is built; throws one Error listing all.
  void CheckConfiguration();
  void CheckEntry(const ClassSpec &spec, const Entry &entry);
  void ReportUnknownKeys();
  void CheckRelations(
      const std::string &class_name, const Entry &e,
      std::map<std::string, const Declared *> &one,
      const std::function<void(const std::function<void()> &)> &attempt);
  void Declare(const ClassSpec &spec, const Entry &entry, Declared declared);
  void Warn(const std::string &message);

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
  if (std::find(warnings_.begin(), warnings_.end(), message) != warnings_.end())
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

void ConfigGenerator::ParseEntry(const ClassSpec &spec, MetafileReader &item,
                                 std::set<std::string> *names,
                                 Entry *entry) const {
  entry->reader = &item;
  std::string name;
  try {
    item.Required("name", &name);
  } catch (const Error &) {
    Fail(std::string(spec.name) + " entry", "name", "every entry needs a name");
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
             (realsense ? "KINETRACK_WITH_REALSENSE"
                        : "KINETRACK_WITH_AZURE_KINECT") +
             "=ON, or use " +
             (depth ? "OpenNI2DepthCamera for OpenNI2 RGB-D devices"
                    : "VideoColorCamera for its colour stream (a UVC/V4L2 "
                      "device) or OpenNI2ColorCamera") +
             ", or push images from ROS or Python into an External" +
             (depth ? "Depth" : "Color") + "Camera)";
    Fail(entry->label, "",
         "class " + class_name +
             " is not available in this build of kinetrack" + hint);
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

void ConfigGenerator::ForEachEntry(const ClassSpec &spec,
                                   const std::function<void(Entry &)> &use) {
  std::set<std::string> names;
  for (MetafileReader &item : reader_.Items(spec.name)) {
    Entry entry;
    ParseEntry(spec, item, &names, &entry);
    for (const RefSpec &ref : spec.refs)
      for (const std::string &target : entry.ref_names[ref.key])
        entry.refs.values[ref.key].push_back(
            Resolve(target, ref.target, entry.label, ref.key));
    use(entry);
  }
}

void ConfigGenerator::BuildEntry(const ClassSpec &spec, Entry &entry,
                                 const std::function<Built()> &build) {
  try {
    Register(spec, entry.name, build());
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

void ConfigGenerator::ConfigureClass(const ClassSpec &spec,
                                     BuildContext &context) {
  // Each entry is built before the next is resolved: a Link's child_links
  // name Links above it.
  ForEachEntry(spec, [&](Entry &entry) {
    BuildEntry(spec, entry, [&] { return spec.build(context, entry); });
  });
}

void ConfigGenerator::ConfigureModels(const ClassSpec &region_spec,
                                      const ClassSpec &depth_spec,
                                      BuildContext &context) {
  // Models refer to bodies only, so both classes can be resolved first.
  std::vector<Entry> regions, depths;
  ForEachEntry(region_spec,
               [&](Entry &entry) { regions.push_back(std::move(entry)); });
  ForEachEntry(depth_spec,
               [&](Entry &entry) { depths.push_back(std::move(entry)); });
  std::vector<int> depth_of_region(regions.size(), -1);
  std::vector<bool> depth_paired(depths.size(), false);
  for (size_t i = 0; i < regions.size(); ++i) {
    const Body *body = regions[i].refs.One<Body>("body", kBody);
    for (size_t j = 0; j < depths.size(); ++j)
      if (!depth_paired[j] && depths[j].refs.One<Body>("body", kBody) == body) {
        depth_of_region[i] = static_cast<int>(j);
        depth_paired[j] = true;
        break;
      }
  }
  std::vector<std::unique_ptr<DepthModel>> made(depths.size());
  for (size_t i = 0; i < regions.size(); ++i) {
    Entry &region = regions[i];
    const int j = depth_of_region[i];
    BuildEntry(region_spec, region, [&]() -> Built {
      if (j < 0) return region_spec.build(context, region);
      RegionAndDepthModels pair =
          BuildRegionAndDepthModels(context, region, depths[j]);
      made[j] = std::move(pair.depth);
      return Keep(context, std::move(pair.region));
    });
  }
  for (size_t j = 0; j < depths.size(); ++j) {
    Entry &depth = depths[j];
    BuildEntry(depth_spec, depth, [&]() -> Built {
      if (made[j]) return Keep(context, std::move(made[j]));
      return depth_spec.build(context, depth);
    });
  }
}

// ---------------------------------------------------------------------------
// The check pass

void ConfigGenerator::CheckEntry(const ClassSpec &spec, const Entry &e) {
  const std::string class_name = spec.name;
  Declared declared;
  declared.class_name = class_name;
  declared.categories = spec.categories;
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
      attempt(
          [&] { one[ref.key] = Find(target, ref.target, e.label, ref.key); });
  }
  // The metafile's keys and values (a focused silhouette renderer's id type
  // is kept: region checking wants region ids).
  if (class_name == "FocusedSilhouetteRenderer")
    declared.id_type = IDType::kBody;
  const bool replayed_camera =
      !options_.replay_directory.empty() && (spec.categories & kCamera);
  if (replayed_camera)
    attempt([&] {
      const fs::path replay = options_.replay_directory / (e.name + ".yaml");
      if (spec.categories & kDepthCamera)
        ReadOptionsFromMetafile<LoaderDepthCamera::Options>(replay, e.name);
      else
        ReadOptionsFromMetafile<LoaderColorCamera::Options>(replay, e.name);
    });
  else if (spec.check_metafile && !e.metafile.empty())
    attempt([&] {
      try {
        if (class_name == "FocusedSilhouetteRenderer")
          declared.id_type =
              ReadOptionsFromMetafile<FocusedSilhouetteRenderer::Options>(
                  e.metafile, e.name)
                  .id_type;
        else
          spec.check_metafile(e.metafile, e.name);
      } catch (const Error &error) {
        throw error.file().empty() ? error.WithFile(e.metafile) : error;
      }
    });
  CheckRelations(class_name, e, one, attempt);
  Declare(spec, e, std::move(declared));
}

// Relations the constructors check, checked here by name so that they are
// reported before any model is loaded or generated. `one` holds the
// declarations of the entry's references.
void ConfigGenerator::CheckRelations(
    const std::string &class_name, const Entry &e,
    std::map<std::string, const Declared *> &one,
    const std::function<void(const std::function<void()> &)> &attempt) {
  auto name_of = [&](const char *key) -> std::string {
    const auto it = e.ref_names.find(key);
    return it == e.ref_names.end() || it->second.empty() ? ""
                                                         : it->second.front();
  };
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
    for (const char *key :
         {"model_occlusions", "use_region_checking", "use_silhouette_checking",
          "focused_silhouette_renderer"})
      attempt([&] { references_body(key); });
  if (class_name == "RegionModality" && one.count("use_region_checking") &&
      one["use_region_checking"]->id_type == IDType::kBody)
    Warn(reader_.path().string() + ": " + e.label +
         ", key 'use_region_checking': renderer '" +
         name_of("use_region_checking") +
         "' renders body ids (id_type: 0), not region ids; region checking "
         "compares body ids (M3T warns the same way; set id_type: 1)");
  if (class_name == "Link")
    attempt([&] {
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
}

void ConfigGenerator::Declare(const ClassSpec &spec, const Entry &entry,
                              Declared declared) {
  const auto range = declared_.equal_range(entry.name);
  for (auto it = range.first; it != range.second; ++it)
    if (it->second.class_name == spec.name) return;
  declared.class_name = spec.name;
  declared.categories = spec.categories;
  declared.ref_names = entry.ref_names;
  declared_.emplace(entry.name, std::move(declared));
}

// Keys that nothing read, each once: errors or warnings by the policy,
// worded for where they are (a class, a top-level key, an entry's key).
void ConfigGenerator::ReportUnknownKeys() {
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
        entry_labels_[std::string(spec.name) + "[" + std::to_string(i) + "]."] =
            entry.label;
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
  ReportUnknownKeys();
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
  result_->config_path_ = reader_.path();
  result_->warnings_ = warnings_;
  BuildContext context{*result_, options_, reader_.directory()};
  const ClassSpec *region_model_spec = nullptr;
  for (const ClassSpec &spec : Classes()) {
    if (options_.cameras_only && (spec.categories & kRenderer)) break;
    if (!spec.build) continue;
    if (spec.categories == kRegionModel) {
      region_model_spec = &spec;  // built with the DepthModel entries
    } else if (spec.categories == kDepthModel && region_model_spec) {
      ConfigureModels(*region_model_spec, spec, context);
    } else {
      ConfigureClass(spec, context);
    }
  }
  if (!options_.cameras_only && !result_->tracker_)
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
