// SPDX-License-Identifier: MIT
// Soak: tracks a looped synthetic RGB-D sequence (played forwards, then
// backwards, so that the motion stays continuous) with region + depth +
// texture for many frames through the configuration users run (the
// evaluator's, with external cameras fed from memory), and reports, per
// window of frames: resident memory, median and 90th percentile time per
// frame, frames off the ground truth (5 cm / 5 deg; the tracker is then
// restarted at the truth, as RBOT's protocol does) and steps the optimizer
// did not accept. At the end: memory growth after the first window and the
// drift of the median time from the first to the last window.
//
// usage: soak_bench [objects_dir] [work_dir] [frames] [window] [object]
//   (defaults: data/objects build/bench_soak 100000 5000 milk_carton)
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/eval/evaluation_config.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/image_io.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bench_common.h"

using namespace kinetrack;
namespace fs = std::filesystem;

namespace {

// Resident set size of this process, MB (VmRSS of /proc/self/status).
double ResidentMegabytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0)
      return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0.0;
}

}  // namespace

int main(int argc, char **argv) {
  const fs::path objects_dir = argc > 1 ? argv[1] : "data/objects";
  const fs::path work_dir = argc > 2 ? argv[2] : "build/bench_soak";
  const int n_frames = argc > 3 ? std::stoi(argv[3]) : 100000;
  const int window = argc > 4 ? std::stoi(argv[4]) : 5000;
  const std::string object = argc > 5 ? argv[5] : "milk_carton";
  try {
    if (n_frames < 1 || window < 1)
      throw Error("frames and window must be >= 1");
    constexpr int kSequenceFrames = 300;
    constexpr int kListedFailures = 30;  // printed one by one
    SynthOptions synth;
    synth.objects_directory = objects_dir;
    synth.objects = {object};
    synth.variants = {"a_regular"};
    synth.n_frames = kSequenceFrames;
    synth.supersampling = 2;
    std::printf("rendering (once) %s, %d frames...\n", object.c_str(),
                kSequenceFrames);
    std::fflush(stdout);
    GenerateRbotStyleDataset(synth, work_dir / "sequences");
    const RbotDataset dataset(work_dir / "sequences");
    const std::string variant = "a_regular";

    EvaluationOptions options =
        EvaluationOptions::Tuned(EvaluatedModalities::kRegionDepthAndTexture);
    options.model_directory = work_dir / "models";
    const fs::path config_dir = work_dir / "config";
    GeneratorOptions generator;
    generator.headless = true;
    generator.unknown_keys = UnknownKeyPolicy::kStrict;
    std::unique_ptr<ConfiguredTracker> configured = GenerateConfiguredTracker(
        WriteEvaluationConfig(dataset, object, variant, options,
                              EvaluationCameras::kExternal, config_dir),
        generator);
    using Names = EvaluationConfigNames;
    auto *color = dynamic_cast<ExternalColorCamera *>(
        configured->camera(Names::kColorCamera));
    auto *depth = dynamic_cast<ExternalDepthCamera *>(
        configured->camera(Names::kDepthCamera));
    Body *body = configured->body(object);
    Optimizer *optimizer = configured->optimizer(Names::Optimizer(object));
    if (!color || !depth || !body || !optimizer)
      throw Error("internal: the soak configuration lacks an entry");
    Tracker &tracker = configured->tracker();

    // Every frame in memory, so that the loop reads no file.
    std::vector<cv::Mat> colors, depths;
    for (int i = 0; i < kSequenceFrames; ++i) {
      colors.push_back(ReadImage(dataset.FramePath(object, variant, i)));
      depths.push_back(ReadImage(dataset.DepthPath(object, variant, i)));
    }
    const std::vector<Transform3fA> truth = dataset.ReadFirstPoses(object);
    auto sequence_index = [&](long frame) {  // 0 1 ... 299 298 ... 1 0 1 ...
      const long period = 2L * (kSequenceFrames - 1);
      const long k = frame % period;
      return static_cast<int>(k < kSequenceFrames ? k : period - k);
    };
    auto restart = [&](int index, long frame) {
      optimizer->SetRootLinkPose(truth[index], true);
      tracker.StartTracking({optimizer->name()});
      tracker.ExecuteStartingStep(static_cast<int>(frame));
    };
    color->PushImage(colors[0]);
    depth->PushImage(depths[0]);
    restart(0, 0);

    std::printf("\n%9s %9s %9s %9s %9s %9s\n", "frames", "RSS MB", "median ms",
                "p90 ms", "off truth", "not taken");
    std::vector<double> window_ms;
    window_ms.reserve(window);
    int off_truth = 0, not_accepted = 0;
    double first_rss = 0.0, max_rss_after_first = 0.0;
    double first_median = 0.0, last_median = 0.0;
    int total_off = 0, total_not_accepted = 0;
    for (long frame = 1; frame <= n_frames; ++frame) {
      const int index = sequence_index(frame);
      color->PushImage(colors[index]);
      depth->PushImage(depths[index]);
      const bench::Stopwatch step;
      tracker.CalculateConsistentPoses();
      tracker.ExecuteTrackingStep(static_cast<int>(frame));
      window_ms.push_back(step.ms());
      const OptimizationSummary *summary = tracker.last_summary(*optimizer);
      if (summary && !summary->step_accepted) ++not_accepted;
      const PoseError error =
          ComputePoseError(body->body2world_pose(), truth[index]);
      if (!options.criterion(error)) {
        if (total_off + off_truth < kListedFailures)
          std::printf(
              "  off the truth at frame %ld (sequence frame %d): %.1f "
              "mm, %.2f deg\n",
              frame, index, 1000.0 * error.translation,
              error.rotation * 180.0 / kPi);
        ++off_truth;
        restart(index, frame);
      }
      if (frame % window == 0 || frame == n_frames) {
        const double rss = ResidentMegabytes();
        const double median = bench::Median(window_ms);
        std::printf("%9ld %9.1f %9.3f %9.3f %9d %9d\n", frame, rss, median,
                    bench::Percentile(window_ms, 0.9), off_truth, not_accepted);
        std::fflush(stdout);
        if (first_rss == 0.0) {
          first_rss = rss;
          first_median = median;
        } else {
          max_rss_after_first = std::max(max_rss_after_first, rss);
        }
        last_median = median;
        total_off += off_truth;
        total_not_accepted += not_accepted;
        window_ms.clear();
        off_truth = 0;
        not_accepted = 0;
      }
    }
    std::printf(
        "\nresident memory after the first window %.1f MB, highest later "
        "%.1f MB (growth %+.1f MB); median time per frame %.3f -> %.3f ms "
        "(%+.1f%%); %d frames off the truth, %d steps not taken, of %d\n",
        first_rss, std::max(max_rss_after_first, first_rss),
        std::max(max_rss_after_first, first_rss) - first_rss, first_median,
        last_median, 100.0 * (last_median / first_median - 1.0), total_off,
        total_not_accepted, n_frames);
  } catch (const std::exception &e) {
    std::fprintf(stderr, "soak_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
