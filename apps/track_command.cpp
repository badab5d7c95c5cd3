// SPDX-License-Identifier: MIT
// kinetrack track CONFIG.yaml: runs a generated tracker.
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/error.h>
#include <kinetrack/io/mesh.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/tracker/pose_io.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include "cli_common.h"
#include "commands.h"

namespace kinetrack::cli {
namespace fs = std::filesystem;

namespace {
// --poses must not replace an input: the configuration itself or a file of
// the kinds configurations read (metafiles, models, meshes, images).
void CheckPosesPath(const TrackArguments &arguments) {
  const fs::path &poses = arguments.poses;
  if (poses.empty() || poses == "-") return;
  std::error_code error;
  if (fs::exists(poses, error) && fs::equivalent(poses, arguments.config, error))
    throw Error("--poses names the configuration file; it would be overwritten",
                poses);
  if (fs::is_directory(poses, error))
    throw Error("--poses names a directory; give a file such as poses.jsonl",
                poses);
  std::string extension = poses.extension().string();
  for (char &c : extension) c = static_cast<char>(std::tolower(c));
  std::vector<std::string> inputs = ReadableMeshExtensions();
  for (const char *input : {".yaml", ".yml", ".bin", ".mtl", ".png", ".jpg",
                            ".jpeg", ".ply"})
    inputs.push_back(input);
  for (const std::string &input : inputs)
    if (extension == input && fs::exists(poses, error))
      throw Error("--poses would overwrite an existing " + input +
                      " file, the kind a configuration reads; poses are JSON "
                      "lines (e.g. poses.jsonl)",
                  poses);
}
}  // namespace

int RunTrack(const TrackArguments &arguments) {
  CheckPosesPath(arguments);
  // External cameras get their images from code, and nothing here would
  // push any: said before models are generated, not after.
  if (arguments.replay.empty()) {
    const MetafileReader config(arguments.config);
    for (const char *external : {"ExternalColorCamera", "ExternalDepthCamera"})
      if (config.Has(external))
        throw Error(std::string("the configuration has an ") + external +
                        ", whose images are pushed from code (Python's "
                        "Tracker.push_color / push_depth, C++'s PushImage); "
                        "`kinetrack track` has none to give it. Use a loader, "
                        "video or OpenNI2 camera, or --replay a recording",
                    arguments.config, external);
  }
  // With the poses on standard output, status lines go to standard error.
  std::FILE *status = arguments.poses == "-" ? stderr : stdout;
  std::map<std::string, ProgressBar> bars;
  GeneratorOptions options;
  options.headless = arguments.headless;
  if (arguments.strict) options.unknown_keys = UnknownKeyPolicy::kStrict;
  options.replay_directory = arguments.replay;
  options.model_progress = [&](const std::string &model, int done, int total) {
    bars.try_emplace(model, "model " + model).first->second.Update(done, total);
  };
  auto configured = GenerateConfiguredTracker(arguments.config, options);
  // Ctrl-C (SIGINT, SIGTERM) ends the tracking loop gracefully, with the
  // poses written. During the configuration check and model generation it
  // ends the process at once: caches are written atomically, so nothing is
  // left half-written, and a blocked read cannot keep it alive.
  InstallInterruptHandler();
  // Extra publishers and viewers asked for on the command line.
  TrackerComponents components = configured->tracker().components();
  std::unique_ptr<JsonPosePublisher> publisher;
  if (!arguments.poses.empty()) {
    publisher = std::make_unique<JsonPosePublisher>("poses", arguments.poses);
    components.publishers.push_back(publisher.get());
  }
  std::vector<std::unique_ptr<Viewer>> overlays;
  std::unique_ptr<RendererGeometry> overlay_geometry;
  if (!arguments.save_overlays.empty()) {
    // The first geometry holds the tracked bodies in M3T-style configs;
    // without one, the overlay draws the bodies of the tracker's links.
    const RendererGeometry *geometry =
        configured->renderer_geometries().empty()
            ? nullptr
            : configured->renderer_geometries().front().get();
    if (!geometry) {
      overlay_geometry = std::make_unique<RendererGeometry>("overlay_geometry");
      for (const Optimizer *optimizer : components.optimizers)
        for (const Link *link : optimizer->links())
          if (link->body() && !overlay_geometry->HasBody(link->body()->name()))
            overlay_geometry->AddBody(*link->body());
      geometry = overlay_geometry.get();
    }
    for (const auto &camera : configured->cameras()) {
      if (camera->kind() != Camera::Kind::kColor) continue;
      NormalColorViewer::Options viewer_options;
      viewer_options.display_images = false;
      viewer_options.save_images = true;
      viewer_options.save_directory = arguments.save_overlays;
      overlays.push_back(std::make_unique<NormalColorViewer>(
          camera->name() + "_overlay",
          static_cast<const ColorCamera &>(*camera), *geometry,
          viewer_options));
      components.viewers.push_back(overlays.back().get());
    }
    if (overlays.empty())
      throw Error(
          "--save-overlays draws on color images, and the configuration has "
          "no color camera",
          arguments.config);
  }
  Tracker tracker(configured->tracker().name(), components,
                  configured->tracker().options());
  if (components.detectors.empty())
    tracker.StartTracking();
  else
    tracker.ExecuteDetectionAndStartTracking();
  const bool live = IsTerminal(stderr);
  double total_ms = 0.0;
  int n_cycles = 0;
  // The tracker's pacing, as M3T's tracker process: cameras that are not
  // synchronized are read once every cycle_duration ms (live cameras, or a
  // recording replayed in real time).
  const Tracker::Options &tracker_options = configured->tracker().options();
  const bool paced =
      !tracker_options.synchronize_cameras && !arguments.no_pacing;
  for (int iteration = 0; arguments.frames < 0 || iteration < arguments.frames;
       ++iteration) {
    const auto cycle_start = std::chrono::steady_clock::now();
    const CycleReport report = tracker.RunCycle(iteration);
    if (!report.images_available) break;
    ++n_cycles;
    total_ms += report.timings.total;
    const Optimizer *first =
        components.optimizers.empty() ? nullptr : components.optimizers.front();
    const char *state = first ? TrackingStateName(tracker.state(*first)) : "-";
    if (live)
      std::fprintf(stderr,
                   "\rframe %5d  %-9s  %7.2f ms/cycle  (rendering %.2f, "
                   "correspondences %.2f, "
                   "optimization %.2f)   ",
                   iteration, state, report.timings.total,
                   report.timings.rendering, report.timings.correspondences,
                   report.timings.optimization);
    if (tracker.quit_requested() || InterruptRequested()) break;
    if (paced)
      std::this_thread::sleep_until(
          cycle_start +
          std::chrono::milliseconds(tracker_options.cycle_duration));
  }
  if (live) std::fprintf(stderr, "\n");
  if (publisher) publisher->Close();
  std::fprintf(status, "tracked %d frames, %.2f ms per cycle on average%s\n", n_cycles,
              n_cycles ? total_ms / n_cycles : 0.0,
              InterruptRequested() ? " (interrupted)" : "");
  for (const auto &camera : configured->cameras())
    if (const auto *video = dynamic_cast<const VideoColorCamera *>(camera.get());
        video && video->options().live()) {
      const FrameGrabberCounts counts = video->counts();
      std::fprintf(status, "camera %s: %lld frames captured at %.1f fps, %lld tracked, "
                  "%lld dropped (the tracker was busy)\n",
                  camera->name().c_str(),
                  static_cast<long long>(counts.captured), counts.capture_rate,
                  static_cast<long long>(counts.delivered),
                  static_cast<long long>(counts.dropped));
    }
  if (!arguments.poses.empty())
    std::fprintf(status, "poses: %s\n", arguments.poses.string().c_str());
  if (!arguments.save_overlays.empty())
    std::fprintf(status, "overlays: %s (%d images)\n",
                arguments.save_overlays.string().c_str(),
                n_cycles * static_cast<int>(overlays.size()));
  return 0;
}

}  // namespace kinetrack::cli
