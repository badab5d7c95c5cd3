// SPDX-License-Identifier: MIT
// Model benchmark: seconds to generate a RegionModel and a DepthModel at
// the defaults (2562 views at 1000x1000, 200 points) for meshes
// of about 1k, 25k and over 100k triangles; the size of their cache files,
// the time to load them (median of repeated loads) and the memory their
// views hold; then both generated together from one render per view
// (MakeRegionAndDepthModels).
//
//   build/bench/model_bench [objects_dir] [n_divides] [image_size] [names]
//
// `names`: comma-separated subset of old_jar,teddy_bear,toy_train_x4.
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/model_pair.h>
#include <kinetrack/model/region_model.h>

#include <cstdio>
#include <cstdlib>

#include "bench_common.h"

#if defined(_OPENMP)
#include <omp.h>
#endif

using namespace kinetrack;
using namespace kinetrack::bench;
namespace fs = std::filesystem;

namespace {
template <typename Model>
void Report(const char *kind, const Body &body, const ModelOptions &options) {
  Stopwatch generate_watch;
  const Model generated(kind, body, options);
  const double generate_s = generate_watch.ms() / 1000.0;
  std::vector<double> load_ms;
  for (int i = 0; i < 7; ++i) {
    Stopwatch load_watch;
    const Model loaded(kind, body, options);
    load_ms.push_back(load_watch.ms());
    if (std::getenv("KINETRACK_BENCH_VERBOSE"))
      std::printf("    load %d: %.1f ms\n", i, load_ms.back());
    if (loaded.source() != ModelSource::kLoadedFromCache)
      throw Error(std::string(kind) + " model was not loaded from its cache");
  }
  std::printf(
      "  %-6s generate %6.2f s   file %6.2f MB   load %6.1f ms   views in "
      "memory %6.1f MB\n",
      kind, generate_s, fs::file_size(generated.cache_file()) / 1e6,
      Median(load_ms), generated.memory_bytes() / 1e6);
}
}  // namespace

int main(int argc, char **argv) {
  const fs::path objects = argc > 1 ? argv[1] : "data/objects";
  ModelOptions options;
  if (argc > 2) options.n_divides = std::atoi(argv[2]);
  if (argc > 3) options.image_size = std::atoi(argv[3]);
  const std::string names =
      argc > 4 ? argv[4] : "old_jar,teddy_bear,toy_train_x4";
  SetLogLevel(LogLevel::kWarning);
  int n_threads = 1;
#if defined(_OPENMP)
  n_threads = omp_get_max_threads();
#endif
  std::printf(
      "model_bench: n_divides %d, image_size %d, n_points %d, %d threads\n",
      options.n_divides, options.image_size, options.n_points, n_threads);
  const fs::path dir = fs::temp_directory_path() / "kinetrack_model_bench";
  try {
    std::vector<std::pair<std::string, fs::path>> meshes;
    if (names.find("old_jar") != std::string::npos)
      meshes.emplace_back("old_jar", objects / "old_jar" / "old_jar.obj");
    if (names.find("teddy_bear") != std::string::npos)
      meshes.emplace_back("teddy_bear",
                          objects / "teddy_bear" / "teddy_bear.obj");
    if (names.find("toy_train_x4") != std::string::npos)
      meshes.emplace_back(
          "toy_train_x4",
          WriteSubdividedObj(objects / "toy_train" / "toy_train.obj", 1,
                             fs::temp_directory_path() / "kinetrack_bench"));
    for (const auto &[name, path] : meshes) {
      Body::Options body_options;
      body_options.geometry_path = path;
      Body body(name, body_options);
      std::printf("%-14s %7zu triangles\n", name.c_str(),
                  body.mesh().triangles.size());
      fs::remove_all(dir);
      fs::create_directories(dir);
      ModelOptions region_options = options;
      region_options.model_path = dir / (name + "_region.bin");
      Report<RegionModel>("region", body, region_options);
      ModelOptions depth_options = options;
      depth_options.model_path = dir / (name + "_depth.bin");
      Report<DepthModel>("depth", body, depth_options);
      // Both from one render per view (what a configuration with a region
      // and a depth model of the body gets), into fresh caches.
      fs::remove_all(dir);
      fs::create_directories(dir);
      Stopwatch pair_watch;
      const RegionAndDepthModels pair =
          MakeRegionAndDepthModels(body, {"region", region_options, {}, {}, {}},
                                   {"depth", depth_options, {}, {}, {}});
      std::printf("  region + depth, one render per view: %6.2f s%s\n",
                  pair_watch.ms() / 1000.0,
                  pair.shared_renders ? "" : " (not shared)");
    }
  } catch (const Error &error) {
    std::fprintf(stderr, "model_bench: %s\n", error.what());
    return 1;
  }
  fs::remove_all(dir);
  return 0;
}
