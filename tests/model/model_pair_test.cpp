// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/model/model_pair.h>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;

ModelOptions PairOptions(const fs::path &model_path) {
  ModelOptions options;
  options.model_path = model_path;
  options.n_divides = 2;  // 162 views
  options.image_size = 400;
  options.n_points = 100;
  options.sphere_radius = 0.6f;
  return options;
}

std::string Bytes(const fs::path &file) {
  return testing::ReadFileToStringForTest(file);
}

// One render per view for both models gives the caches that the models
// generated apart write, byte for byte (their points, normals, distances
// and depth offsets), also where the depth model takes other point counts
// and offsets than the region model; then both load from them.
TEST(ModelPair, SharedRendersGiveTheModelsMadeApartByteForByte) {
  for (const std::string name : {"teddy_bear", "tv_remote"}) {
    auto body = testing::ObjectBody(name);
    const fs::path apart = testing::CreateTestDir() / (name + "_apart");
    const fs::path together = testing::CreateTestDir() / (name + "_together");
    ModelOptions depth_options = PairOptions(apart / "depth.bin");
    depth_options.n_points = 140;
    depth_options.max_radius_depth_offset = 0.03f;
    const RegionModel region_apart("region", *body,
                                   PairOptions(apart / "region.bin"));
    const DepthModel depth_apart("depth", *body, depth_options);

    int region_calls = 0, depth_calls = 0, last_done = 0, total = 0;
    depth_options.model_path = together / "depth.bin";
    RegionAndDepthModels pair = MakeRegionAndDepthModels(
        *body,
        {"region",
         PairOptions(together / "region.bin"),
         {},
         [&](int done, int n) {
           ++region_calls;
           last_done = std::max(last_done, done);
           total = n;
         },
         {}},
        {"depth", depth_options, {}, [&](int, int) { ++depth_calls; }, {}});
    EXPECT_TRUE(pair.shared_renders) << name;
    EXPECT_EQ(pair.region->source(), ModelSource::kGenerated);
    EXPECT_EQ(pair.depth->source(), ModelSource::kGenerated);
    EXPECT_EQ(region_calls, 162);
    EXPECT_EQ(depth_calls, 162);
    EXPECT_EQ(last_done, 162);
    EXPECT_EQ(total, 162);
    const std::string region_bytes = Bytes(together / "region.bin");
    const std::string depth_bytes = Bytes(together / "depth.bin");
    EXPECT_GT(region_bytes.size(), 10000u);
    EXPECT_TRUE(region_bytes == Bytes(apart / "region.bin")) << name;
    EXPECT_TRUE(depth_bytes == Bytes(apart / "depth.bin")) << name;
    // The comparison sees the points: the two kinds differ.
    EXPECT_NE(pair.region->view(5).data_points[0].center_f_body,
              pair.depth->view(5).data_points[0].center_f_body);

    RegionAndDepthModels loaded = MakeRegionAndDepthModels(
        *body, {"region", PairOptions(together / "region.bin"), {}, {}, {}},
        {"depth", depth_options, {}, {}, {}});
    EXPECT_FALSE(loaded.shared_renders);
    EXPECT_EQ(loaded.region->source(), ModelSource::kLoadedFromCache);
    EXPECT_EQ(loaded.depth->source(), ModelSource::kLoadedFromCache);
  }
}

// Where one model is cached, or the two would be rendered differently, each
// is made as its constructor makes it: the cached one loaded, the other
// generated alone.
TEST(ModelPair, EachModelAloneWhereRendersCannotBeShared) {
  auto body = testing::ObjectBody("wood_toy");
  const fs::path dir = testing::CreateTestDir();
  const RegionModel cached("region", *body, PairOptions(dir / "region.bin"));
  RegionAndDepthModels one_cached = MakeRegionAndDepthModels(
      *body, {"region", PairOptions(dir / "region.bin"), {}, {}, {}},
      {"depth", PairOptions(dir / "depth.bin"), {}, {}, {}});
  EXPECT_FALSE(one_cached.shared_renders);
  EXPECT_EQ(one_cached.region->source(), ModelSource::kLoadedFromCache);
  EXPECT_EQ(one_cached.depth->source(), ModelSource::kGenerated);

  ModelOptions other_radius = PairOptions(dir / "depth_far.bin");
  other_radius.sphere_radius = 0.7f;
  RegionAndDepthModels different = MakeRegionAndDepthModels(
      *body, {"region", PairOptions(dir / "region_2.bin"), {}, {}, {}},
      {"depth", other_radius, {}, {}, {}});
  EXPECT_FALSE(different.shared_renders);
  EXPECT_EQ(different.region->source(), ModelSource::kGenerated);
  EXPECT_EQ(different.depth->source(), ModelSource::kGenerated);
  EXPECT_EQ(different.depth->options().sphere_radius, 0.7f);

  // Without caches at all the renders are shared and nothing is written.
  RegionAndDepthModels uncached =
      MakeRegionAndDepthModels(*body, {"region", PairOptions({}), {}, {}, {}},
                               {"depth", PairOptions({}), {}, {}, {}});
  EXPECT_TRUE(uncached.shared_renders);
  EXPECT_EQ(uncached.region->n_views(), 162);
}

// Bad options are the constructors' errors, named by the model's metafile
// where the inputs give one, and come before either model is generated.
TEST(ModelPair, BadOptionsFailBeforeAnyGenerationNamingTheirMetafile) {
  auto body = testing::ObjectBody("wood_toy");
  const fs::path dir = testing::CreateTestDir();
  ModelOptions bad = PairOptions(dir / "depth.bin");
  bad.n_points = 0;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        MakeRegionAndDepthModels(
            *body, {"region", PairOptions(dir / "region.bin"), {}, {}, {}},
            {"depth", bad, {}, {}, dir / "depth_model.yaml"});
      },
      {"depth_model.yaml", "n_points"}));
  EXPECT_FALSE(fs::exists(dir / "region.bin"));
  // A body too large for the sphere: the region model's own error.
  ModelOptions small_sphere = PairOptions(dir / "region.bin");
  small_sphere.sphere_radius = 0.05f;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        MakeRegionAndDepthModels(
            *body, {"region", small_sphere, {}, {}, dir / "region_model.yaml"},
            {"depth", PairOptions(dir / "depth.bin"), {}, {}, {}});
      },
      {"region_model.yaml", "sphere_radius"}));
}

}  // namespace
}  // namespace kinetrack
