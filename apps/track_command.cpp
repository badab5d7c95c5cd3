// SPDX-License-Identifier: MIT
// kinetrack track CONFIG.yaml: runs a generated tracker.
#include <kinetrack/config/generator.h>
#include <kinetrack/core/error.h>
#include <kinetrack/tracker/pose_io.h>

#include <cstdio>
#include <map>

#include "cli_common.h"
#include "commands.h"

namespace kinetrack::cli {

int RunTrack(const TrackArguments &arguments) {
  InstallInterruptHandler();
  std::map<std::string, ProgressBar> bars;
  GeneratorOptions options;
  options.headless = arguments.headless;
  options.model_progress = [&](const std::string &model, int done, int total) {
    bars.try_emplace(model, "model " + model).first->second.Update(done, total);
  };
  auto configured = GenerateConfiguredTracker(arguments.config, options);
  // Extra publishers and viewers asked for on the command line.
  TrackerComponents components = configured->tracker().components();
  std::unique_ptr<JsonPosePublisher> publisher;
  if (!arguments.poses.empty()) {
    publisher = std::make_unique<JsonPosePublisher>("poses", arguments.poses);
    components.publishers.push_back(publisher.get());
  }
  std::vector<std::unique_ptr<Viewer>> overlays;
  if (!arguments.save_overlays.empty()) {
    for (const auto &geometry : configured->renderer_geometries()) {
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
      break;  // the first geometry holds the tracked bodies in M3T-style
              // configs
    }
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
  for (int iteration = 0; arguments.frames < 0 || iteration < arguments.frames;
       ++iteration) {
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
  }
  if (live) std::fprintf(stderr, "\n");
  std::printf("tracked %d frames, %.2f ms per cycle on average%s\n", n_cycles,
              n_cycles ? total_ms / n_cycles : 0.0,
              InterruptRequested() ? " (interrupted)" : "");
  if (!arguments.poses.empty())
    std::printf("poses: %s\n", arguments.poses.string().c_str());
  if (!arguments.save_overlays.empty())
    std::printf("overlays: %s\n", arguments.save_overlays.string().c_str());
  return 0;
}

}  // namespace kinetrack::cli
