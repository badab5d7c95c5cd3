// SPDX-License-Identifier: MIT
// Time per tracking step (region; depth; region + depth; with modelled
// occlusions; texture, alone and fused, with detection and matching apart)
// on synthetic RBOT-style sequences of real meshes, single thread, with the
// per-phase breakdown. Sequences and models are cached in the output folder.
//
// usage: tracking_bench [objects_dir] [work_dir] [frames] [setup]
//   (defaults: data/objects build/bench_tracking 200, every setup; `setup`
//   runs only the setups whose label starts with it, e.g. "region,")
#include <kinetrack/eval/rbot_evaluator.h>
#include <kinetrack/eval/synth.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

using namespace kinetrack;
namespace fs = std::filesystem;

int main(int argc, char **argv) {
  const fs::path objects_dir = argc > 1 ? argv[1] : "data/objects";
  const fs::path work_dir = argc > 2 ? argv[2] : "build/bench_tracking";
  const int frames = argc > 3 ? std::stoi(argv[3]) : 200;
  const std::string only = argc > 4 ? argv[4] : "";
  try {
    // kitchen_scale: 2k triangles; teddy_bear: 27.5k; toy_train: 40k.
    const std::vector<std::string> objects = {"kitchen_scale", "teddy_bear",
                                              "toy_train"};
    SynthOptions synth;
    synth.objects_directory = objects_dir;
    synth.objects = objects;
    synth.variants = {"b_dynamiclight", "d_occlusion"};
    synth.n_frames = frames;
    synth.supersampling = 2;
    std::printf("rendering (once) %zu objects x 2 variants x %d frames...\n",
                objects.size(), frames);
    std::fflush(stdout);
    GenerateRbotStyleDataset(synth, work_dir / "sequences");
    const RbotDataset dataset(work_dir / "sequences");

    struct Setup {
      const char *label;
      EvaluatedModalities modalities;
      std::string variant;
      bool model_occlusions;
      bool region_checking;      // region lines against a region silhouette
      bool silhouette_checking;  // depth points against a body silhouette
      int tracker_threads = 1;   // Tracker::Options::n_threads
    };
    using M = EvaluatedModalities;
    const std::vector<Setup> setups = {
        {"region, no checking", M::kRegion, "b_dynamiclight", false, false,
         false},
        {"region (region checking)", M::kRegion, "b_dynamiclight", false, true,
         false},
        {"depth", M::kDepth, "b_dynamiclight", false, false, false},
        {"region+depth (region checking)", M::kRegionAndDepth, "b_dynamiclight",
         false, true, false},
        {"region+depth, + silhouette checking", M::kRegionAndDepth,
         "b_dynamiclight", false, true, true},
        {"region+depth, occluder modelled", M::kRegionAndDepth, "d_occlusion",
         true, true, false},
        {"texture (ORB)", M::kTexture, "b_dynamiclight", false, false, false},
        {"region+texture (ORB)", M::kRegionAndTexture, "b_dynamiclight", false,
         true, false},
        {"region+depth+texture (ORB)", M::kRegionDepthAndTexture,
         "b_dynamiclight", false, true, false},
        {"region+depth (region checking), 2 threads", M::kRegionAndDepth,
         "b_dynamiclight", false, true, false, 2},
        {"region+depth, + silhouette checking, 2 thr", M::kRegionAndDepth,
         "b_dynamiclight", false, true, true, 2},
        {"region+depth+texture (ORB), 2 threads", M::kRegionDepthAndTexture,
         "b_dynamiclight", false, true, false, 2},
    };
    std::printf("\n%-14s %-44s %8s %8s %8s | %8s %8s %8s %8s | %8s %8s\n",
                "object", "setup", "median", "p90", "success", "render",
                "corresp", "optim", "results", "tx-detect", "tx-match");
    for (const std::string &object : objects) {
      for (const Setup &setup : setups) {
        if (std::string(setup.label).rfind(only, 0) != 0) continue;
        EvaluationOptions options = EvaluationOptions::Tuned(setup.modalities);
        options.model_occlusions = setup.model_occlusions;
        options.region_checking = setup.region_checking;
        options.silhouette_checking = setup.silhouette_checking;
        options.tracker.n_threads = setup.tracker_threads;
        options.model_directory = work_dir / "models";
        options.n_threads = 1;
        const EvaluationResult result =
            EvaluateRbot(dataset, {object}, {setup.variant}, options);
        const SequenceResult &s = result.sequences.front();
        std::vector<double> ms;
        for (const FrameResult &f : s.frames) ms.push_back(f.milliseconds);
        std::sort(ms.begin(), ms.end());
        const double n = std::max<size_t>(1, s.frames.size());
        std::printf(
            "%-14s %-44s %6.3f ms %6.3f ms %7.1f%% | %8.3f %8.3f %8.3f %8.3f "
            "| %8.3f %8.3f\n",
            object.c_str(), setup.label, s.median_milliseconds(),
            ms[static_cast<size_t>(0.9 * (ms.size() - 1))],
            100.0 * s.success_rate(), s.timings.rendering / n,
            s.timings.correspondences / n, s.timings.optimization / n,
            s.timings.results / n, s.texture_detection / n,
            s.texture_matching / n);
        std::fflush(stdout);
      }
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "tracking_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
