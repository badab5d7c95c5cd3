// SPDX-License-Identifier: MIT
// Model generation benchmark: seconds to generate a RegionModel and a
// DepthModel at M3T's default parameters (2562 views at 2000x2000, 200
// points) for meshes of about 1k, 25k and over 100k triangles.
//
//   build/bench/model_bench [objects_dir] [n_divides] [image_size]
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>

#include <cstdio>

#include "bench_common.h"

#if defined(_OPENMP)
#include <omp.h>
#endif

using namespace kinetrack;
using namespace kinetrack::bench;
namespace fs = std::filesystem;

int main(int argc, char **argv) {
  const fs::path objects = argc > 1 ? argv[1] : "data/objects";
  ModelOptions options;
  if (argc > 2) options.n_divides = std::atoi(argv[2]);
  if (argc > 3) options.image_size = std::atoi(argv[3]);
  SetLogLevel(LogLevel::kWarning);
  int n_threads = 1;
#if defined(_OPENMP)
  n_threads = omp_get_max_threads();
#endif
  std::printf(
      "model_bench: n_divides %d, image_size %d, n_points %d, %d threads\n",
      options.n_divides, options.image_size, options.n_points, n_threads);
  try {
    const std::vector<std::pair<std::string, fs::path>> meshes = {
        {"old_jar", objects / "old_jar" / "old_jar.obj"},
        {"teddy_bear", objects / "teddy_bear" / "teddy_bear.obj"},
        {"toy_train x4",
         WriteSubdividedObj(objects / "toy_train" / "toy_train.obj", 1,
                            fs::temp_directory_path() / "kinetrack_bench")}};
    for (const auto &[name, path] : meshes) {
      Body::Options body_options;
      body_options.geometry_path = path;
      Body body(name, body_options);
      Stopwatch region_watch;
      RegionModel region("region", body, options);
      const double region_s = region_watch.ms() / 1000.0;
      Stopwatch depth_watch;
      DepthModel depth("depth", body, options);
      const double depth_s = depth_watch.ms() / 1000.0;
      std::printf(
          "%-14s %7zu triangles  region model %6.2f s  depth model %6.2f s  "
          "(%zu views)\n",
          name.c_str(), body.mesh().triangles.size(), region_s, depth_s,
          region.views().size());
    }
  } catch (const Error &error) {
    std::fprintf(stderr, "model_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
