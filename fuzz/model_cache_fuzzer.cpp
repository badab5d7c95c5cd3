// SPDX-License-Identifier: MIT
// libFuzzer target: any bytes as a model file, through the readers a model
// file meets when a tracker starts. The first byte picks the path:
//   0, 1: a kinetrack region / depth model cache (magic, version, key,
//         checksum, zstd payload) at a RegionModel's / DepthModel's
//         model_path;
//   2, 3: the bytes as the uncompressed payload of such a cache, written
//         with a valid header and checksum, so that mutations reach the
//         payload's own checks (a checksum is no defence against a file
//         made to pass it);
//   4, 5: an M3T region / depth model file (M3T's own caches, imported).
// Each must load (and then decode to finite points) or be refused with
// kinetrack::Error or a logged reason; a crash, abort, hang or sanitizer
// report is a bug. The body is a 4 cm box and the models small (12 views,
// 16 points) so that a refused cache, which the model regenerates, costs
// milliseconds.
//
// With KINETRACK_FUZZ_SEEDS=<folder> set, the target first writes one
// valid input of each kind there (scripts/fuzz uses them as the seed
// corpus).
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../src/model/m3t_model_file.h"
#include "../src/model/model_codec.h"
#include "../src/model/model_internal.h"
#include "../tests/support/m3t_model_writer.h"
#include "stable_temp_path.h"

namespace fs = std::filesystem;
using kinetrack::Body;
using kinetrack::DepthModel;
using kinetrack::ModelOptions;
using kinetrack::RegionModel;

namespace {

struct Fixture {
  fs::path folder;
  std::unique_ptr<Body> body;
  ModelOptions options;
  // Reference models (made once) for the depth-offset quantum and the seeds.
  std::unique_ptr<RegionModel> region;
  std::unique_ptr<DepthModel> depth;
  kinetrack::internal::ModelKey region_key, depth_key;
};

Fixture *fixture = nullptr;

bool Finite(const Eigen::Vector3f &v) { return v.allFinite(); }

// What the modalities rely on in a decoded view.
template <typename View>
void CheckView(const View &view, float measure, int n_offsets) {
  if (!Finite(view.orientation) || !std::isfinite(measure) || measure < 0.0f)
    __builtin_trap();
  if (view.depth_offsets.size() != view.data_points.size() * n_offsets)
    __builtin_trap();
  for (const auto &point : view.data_points)
    if (!Finite(point.center_f_body) || !Finite(point.normal_f_body))
      __builtin_trap();
}

// The model of `kind` at `path`, decoded whole; returns without building it
// when its cache would be refused (the model would then regenerate, which
// the fixture's reference models already exercise).
void LoadCache(bool region, const fs::path &path) {
  namespace in = kinetrack::internal;
  const in::ModelKey &key = region ? fixture->region_key : fixture->depth_key;
  const auto payload = in::ReadCache(path, key, "fuzz", false);
  if (!payload) return;
  const kinetrack::SparseViewModel &reference =
      region ? static_cast<const kinetrack::SparseViewModel &>(*fixture->region)
             : *fixture->depth;
  try {
    in::CompactViews(in::DecompressPayload(*payload, path), region ? 6 : 5,
                     reference.n_views(), fixture->options.n_points,
                     reference.n_depth_offsets(),
                     reference.depth_offset_quantum(), path);
  } catch (const kinetrack::Error &) {
    return;
  }
  ModelOptions options = fixture->options;
  options.model_path = path;
  if (region) {
    const RegionModel model("fuzz", *fixture->body, options);
    if (model.source() != kinetrack::ModelSource::kLoadedFromCache)
      __builtin_trap();
    for (const RegionModel::View &view : model.views())
      CheckView(view, view.contour_length, model.n_depth_offsets());
  } else {
    const DepthModel model("fuzz", *fixture->body, options);
    if (model.source() != kinetrack::ModelSource::kLoadedFromCache)
      __builtin_trap();
    for (const DepthModel::View &view : model.views())
      CheckView(view, view.surface_area, model.n_depth_offsets());
  }
}

void ImportM3T(bool region, const fs::path &path) {
  namespace in = kinetrack::internal;
  if (!in::LooksLikeM3TModel(path, region ? 'r' : 'd')) return;
  std::string reason;
  if (region) {
    std::vector<RegionModel::View> views;
    if (in::ImportM3TRegionModel(path, *fixture->body, {}, fixture->options,
                                 fixture->region->depth_offset_quantum(),
                                 &views, &reason))
      for (const auto &view : views)
        CheckView(view, view.contour_length,
                  fixture->region->n_depth_offsets());
  } else {
    std::vector<DepthModel::View> views;
    if (in::ImportM3TDepthModel(path, *fixture->body, {}, fixture->options,
                                fixture->depth->depth_offset_quantum(), &views,
                                &reason))
      for (const auto &view : views)
        CheckView(view, view.surface_area, fixture->depth->n_depth_offsets());
  }
}

void WriteSeed(const fs::path &folder, const std::string &name, char mode,
               const std::string &bytes) {
  kinetrack::WriteFileAtomically(folder / name, std::string(1, mode) + bytes);
}

void WriteSeeds(const fs::path &folder) {
  namespace in = kinetrack::internal;
  fs::create_directories(folder);
  const auto cache = [](const kinetrack::SparseViewModel &model) {
    return kinetrack::ReadFileToString(model.cache_file());
  };
  const auto raw = [](const kinetrack::SparseViewModel &model,
                      const in::ModelKey &key) {
    return in::DecompressPayload(
        *in::ReadCache(model.cache_file(), key, "seed", false),
        model.cache_file());
  };
  WriteSeed(folder, "region_cache", 0, cache(*fixture->region));
  WriteSeed(folder, "depth_cache", 1, cache(*fixture->depth));
  WriteSeed(folder, "region_payload", 2,
            raw(*fixture->region, fixture->region_key));
  WriteSeed(folder, "depth_payload", 3,
            raw(*fixture->depth, fixture->depth_key));
  const fs::path m3t = fixture->folder / "m3t.bin";
  kinetrack::testing::WriteM3TRegionModelFile(m3t, *fixture->region);
  WriteSeed(folder, "m3t_region", 4, kinetrack::ReadFileToString(m3t));
  kinetrack::testing::WriteM3TDepthModelFile(m3t, *fixture->depth);
  WriteSeed(folder, "m3t_depth", 5, kinetrack::ReadFileToString(m3t));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  kinetrack::SetLogLevel(kinetrack::LogLevel::kError);
  fixture = new Fixture;
  fixture->folder = kinetrack_fuzz::StableTempPath("kinetrack_model_fuzz");
  // What an earlier run left (its model files) would change what this run
  // explores.
  std::error_code ignored;
  fs::remove_all(fixture->folder, ignored);
  fs::create_directories(fixture->folder);
  const fs::path mesh = fixture->folder / "box.obj";
  kinetrack::WriteFileAtomically(
      mesh,
      "v -0.02 -0.02 -0.02\nv 0.02 -0.02 -0.02\nv 0.02 0.02 -0.02\n"
      "v -0.02 0.02 -0.02\nv -0.02 -0.02 0.02\nv 0.02 -0.02 0.02\n"
      "v 0.02 0.02 0.02\nv -0.02 0.02 0.02\nf 1 4 3 2\nf 5 6 7 8\n"
      "f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
  Body::Options body_options;
  body_options.geometry_path = mesh;
  fixture->body = std::make_unique<Body>("box", body_options);
  ModelOptions &options = fixture->options;
  options.n_divides = 0;
  options.n_points = 16;
  options.image_size = 200;
  options.sphere_radius = 0.4f;
  options.max_radius_depth_offset = 0.01f;
  ModelOptions region_options = options, depth_options = options;
  region_options.model_path = fixture->folder / "region.bin";
  depth_options.model_path = fixture->folder / "depth.bin";
  fixture->region =
      std::make_unique<RegionModel>("box", *fixture->body, region_options);
  fixture->depth =
      std::make_unique<DepthModel>("box", *fixture->body, depth_options);
  // As the models make their keys (region_model.cpp, depth_model.cpp).
  const auto hash = fixture->body->geometry_hash();
  fixture->region_key = {'R', options, {{'M', "box", hash}}};
  fixture->depth_key = {'D', options, {{'M', "box", hash}}};
  if (const char *seeds = std::getenv("KINETRACK_FUZZ_SEEDS"))
    WriteSeeds(seeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const int mode = data[0] % 6;
  const bool region = mode % 2 == 0;
  const std::string bytes(reinterpret_cast<const char *>(data + 1), size - 1);
  const fs::path path = fixture->folder / "input.bin";
  std::error_code error;
  fs::remove(path, error);
  try {
    if (mode < 2) {
      kinetrack::WriteFileAtomically(path, bytes);
      LoadCache(region, path);
    } else if (mode < 4) {
      kinetrack::internal::WriteCache(
          path, region ? fixture->region_key : fixture->depth_key,
          kinetrack::internal::CompressPayload(bytes), "fuzz");
      LoadCache(region, path);
    } else {
      kinetrack::WriteFileAtomically(path, bytes);
      ImportM3T(region, path);
    }
  } catch (const kinetrack::Error &) {
  }
  return 0;
}
