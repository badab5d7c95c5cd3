// SPDX-License-Identifier: MIT
// M3T's model files are imported after validation against the body and the
// parameters, and track exactly as the models they hold.
#include <gtest/gtest.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>

#include <cstdio>
#include <cstring>
#include <limits>

#include "../support/m3t_model_writer.h"
#include "../support/synthetic_scene.h"
#include "../support/test_support.h"
#include "../support/tracking_loop.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;
using testing::SyntheticScene;

ModelOptions OptionsAt(const fs::path &model_path) {
  ModelOptions options;
  options.model_path = model_path;
  options.n_divides = 2;
  options.image_size = 400;
  return options;
}

// Tracks 12 frames of a turning body with region + depth; the poses.
std::vector<Transform3fA> Track(SyntheticScene &scene,
                                const RegionModel &region_model,
                                const DepthModel &depth_model) {
  RegionModality region("region", scene.body(), scene.color_camera(),
                        region_model);
  DepthModality depth("depth", scene.body(), scene.depth_camera(),
                      depth_model);
  auto truth = [](int frame) {
    return MakePose(0.3f + 0.05f * frame, -0.4f + 0.03f * frame, 0.1f,
                    0.01f * std::sin(0.3f * frame), -0.01f, 0.6f);
  };
  scene.Render({truth(0)});
  testing::StartModalities({&region, &depth}, 0);
  std::vector<Transform3fA> poses;
  for (int frame = 1; frame <= 12; ++frame) {
    const Transform3fA estimate = scene.body().body2world_pose();
    scene.Render({truth(frame)});
    scene.body().set_body2world_pose(estimate);
    testing::TrackingStep(&scene.body(), {&region, &depth}, frame);
    poses.push_back(scene.body().body2world_pose());
  }
  return poses;
}

TEST(M3TModelFiles, AreImportedAfterValidationAndTrackAsTheGeneratedModels) {
  const fs::path dir = testing::CreateTestDir();
  SyntheticScene scene({"milk_carton"});
  const RegionModel generated_region("region", scene.body(),
                                     OptionsAt(dir / "ours_region.bin"));
  const DepthModel generated_depth("depth", scene.body(),
                                   OptionsAt(dir / "ours_depth.bin"));
  testing::WriteM3TRegionModelFile(dir / "m3t_region.bin", generated_region);
  testing::WriteM3TDepthModelFile(dir / "m3t_depth.bin", generated_depth);
  const std::string m3t_bytes = ReadFileToString(dir / "m3t_region.bin");

  const RegionModel region("region", scene.body(),
                           OptionsAt(dir / "m3t_region.bin"));
  const DepthModel depth("depth", scene.body(),
                         OptionsAt(dir / "m3t_depth.bin"));
  EXPECT_EQ(region.source(), ModelSource::kImportedFromM3T);
  EXPECT_EQ(depth.source(), ModelSource::kImportedFromM3T);
  // The same views, in kinetrack's order, with the same data.
  ASSERT_EQ(region.views().size(), generated_region.views().size());
  for (size_t i = 0; i < region.views().size(); ++i) {
    const auto a = region.view(static_cast<int>(i)),
               b = generated_region.view(static_cast<int>(i));
    ASSERT_TRUE(a.orientation.isApprox(b.orientation, 1e-6f)) << i;
    ASSERT_EQ(a.data_points.size(), b.data_points.size());
    EXPECT_EQ(a.depth_offsets, b.depth_offsets);
    EXPECT_EQ(a.contour_length, b.contour_length);
    for (size_t p = 0; p < a.data_points.size(); ++p)
      EXPECT_EQ(a.data_points[p].center_f_body, b.data_points[p].center_f_body);
  }
  ASSERT_EQ(depth.views().size(), generated_depth.views().size());
  for (size_t i = 0; i < depth.views().size(); ++i) {
    EXPECT_EQ(depth.views()[i].depth_offsets,
              generated_depth.views()[i].depth_offsets);
    EXPECT_EQ(depth.views()[i].surface_area,
              generated_depth.views()[i].surface_area);
  }
  // Tracking with the imported models equals tracking with the generated.
  const Transform3fA start = scene.body().body2world_pose();
  const auto with_generated = Track(scene, generated_region, generated_depth);
  scene.body().set_body2world_pose(start);
  const auto with_imported = Track(scene, region, depth);
  ASSERT_EQ(with_generated.size(), with_imported.size());
  for (size_t i = 0; i < with_generated.size(); ++i)
    EXPECT_TRUE(with_generated[i].isApprox(with_imported[i], 1e-6f)) << i;
  testing::Figure("imported M3T models: %zu frames tracked identically\n",
                  with_imported.size());

  // The M3T file is kept as it was; the import is cached beside it.
  EXPECT_EQ(ReadFileToString(dir / "m3t_region.bin"), m3t_bytes);
  const RegionModel again("region", scene.body(),
                          OptionsAt(dir / "m3t_region.bin"));
  EXPECT_EQ(again.source(), ModelSource::kLoadedFromCache);
}

TEST(M3TModelFiles, AMismatchingOrDamagedFileIsNotTrusted) {
  const fs::path dir = testing::CreateTestDir();
  SyntheticScene scene({"milk_carton"});
  const RegionModel generated("region", scene.body(),
                              OptionsAt(dir / "ours.bin"));
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, const std::string &message) {
    if (level == LogLevel::kWarning) warnings.push_back(message);
  });
  // Other parameters than the configuration's.
  testing::WriteM3TRegionModelFile(dir / "other_sphere.bin", generated);
  ModelOptions other = OptionsAt(dir / "other_sphere.bin");
  other.sphere_radius = 0.9f;
  const RegionModel mismatched("region", scene.body(), other);
  // image_size only says how finely M3T drew the views: with none given (0)
  // any size is imported, a given one must match.
  testing::WriteM3TRegionModelFile(dir / "any_size.bin", generated);
  ModelOptions any_size = OptionsAt(dir / "any_size.bin");
  any_size.image_size = 0;
  const RegionModel any_size_model("region", scene.body(), any_size);
  testing::WriteM3TRegionModelFile(dir / "other_size.bin", generated);
  ModelOptions other_size = OptionsAt(dir / "other_size.bin");
  other_size.image_size = 600;
  const RegionModel other_size_model("region", scene.body(), other_size);
  // Cut short.
  testing::WriteM3TRegionModelFile(dir / "cut.bin", generated);
  std::string bytes = ReadFileToString(dir / "cut.bin");
  WriteFileAtomically(dir / "cut.bin", bytes.substr(0, bytes.size() / 2));
  const RegionModel cut("region", scene.body(), OptionsAt(dir / "cut.bin"));
  // Made from another mesh (its diameter differs).
  SyntheticScene other_scene({"wood_toy"});
  testing::WriteM3TRegionModelFile(dir / "wood.bin", generated);
  const RegionModel other_mesh("region", other_scene.body(),
                               OptionsAt(dir / "wood.bin"));
  // Found by the model cache fuzzer. M3T's header is 30 bytes (type,
  // version, sphere_radius, n_divides, n_points, two offsets' floats,
  // use_random_seed at byte 25, image_size), then the mesh path as a 64-bit
  // length and its characters. A use_random_seed byte of 35 (copying it
  // into a bool was undefined behaviour):
  testing::WriteM3TRegionModelFile(dir / "bool.bin", generated);
  std::string damaged = ReadFileToString(dir / "bool.bin");
  damaged[25] = '\x23';
  WriteFileAtomically(dir / "bool.bin", damaged);
  const RegionModel bad_bool("region", scene.body(),
                             OptionsAt(dir / "bool.bin"));
  // An empty mesh path (std::filesystem::absolute threw out of the importer
  // as a filesystem_error, not our Error):
  testing::WriteM3TRegionModelFile(dir / "empty_path.bin", generated);
  damaged = ReadFileToString(dir / "empty_path.bin");
  uint64_t path_length = 0;
  std::memcpy(&path_length, damaged.data() + 30, sizeof(path_length));
  damaged.erase(38, path_length);
  std::memset(damaged.data() + 30, 0, sizeof(path_length));
  WriteFileAtomically(dir / "empty_path.bin", damaged);
  const RegionModel empty_path("region", scene.body(),
                               OptionsAt(dir / "empty_path.bin"));
  // The last view's contour length, the file's last 4 bytes, NaN or
  // negative (found by the model cache fuzzer: taken into the model):
  auto with_last_float = [&](const std::string &name, float value) {
    testing::WriteM3TRegionModelFile(dir / name, generated);
    std::string file = ReadFileToString(dir / name);
    std::memcpy(file.data() + file.size() - sizeof(float), &value,
                sizeof(float));
    WriteFileAtomically(dir / name, file);
    return RegionModel("region", scene.body(), OptionsAt(dir / name));
  };
  const RegionModel nan_length = with_last_float(
      "nan_length.bin", std::numeric_limits<float>::quiet_NaN());
  const RegionModel negative_length =
      with_last_float("negative_length.bin", -2.0f);
  ResetLogSink();
  EXPECT_EQ(nan_length.source(), ModelSource::kGenerated);
  EXPECT_EQ(negative_length.source(), ModelSource::kGenerated);
  EXPECT_EQ(bad_bool.source(), ModelSource::kGenerated);
  EXPECT_EQ(empty_path.source(), ModelSource::kGenerated);
  EXPECT_EQ(mismatched.source(), ModelSource::kGenerated);
  EXPECT_EQ(any_size_model.source(), ModelSource::kImportedFromM3T);
  EXPECT_EQ(any_size_model.n_views(), generated.n_views());
  EXPECT_EQ(other_size_model.source(), ModelSource::kGenerated);
  EXPECT_EQ(cut.source(), ModelSource::kGenerated);
  EXPECT_EQ(other_mesh.source(), ModelSource::kGenerated);
  auto warned = [&](const std::string &fragment) {
    for (const auto &w : warnings)
      if (w.find(fragment) != std::string::npos) return true;
    return false;
  };
  for (const auto &w : warnings) testing::Figure("%s\n", w.c_str());
  EXPECT_TRUE(warned("sphere_radius is 0.8 in the file, 0.9 here"));
  EXPECT_TRUE(warned("image_size is 400 in the file, 600 here"));
  EXPECT_TRUE(warned("truncated"));
  EXPECT_TRUE(warned("the file was made from"));
  EXPECT_TRUE(warned("a boolean stored as 35 at byte 25"));
  EXPECT_TRUE(warned("the file was made from '', not"));
  EXPECT_TRUE(warned("has a non-finite contour length or surface area"));
  EXPECT_TRUE(warned("has a negative contour length or surface area"));
  // A rejected M3T file is never overwritten.
  EXPECT_EQ(ReadFileToString(dir / "cut.bin"), bytes.substr(0, bytes.size() / 2));
}

}  // namespace
}  // namespace kinetrack
