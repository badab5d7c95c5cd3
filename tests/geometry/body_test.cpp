// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/io/metafile.h>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::PoseYaml;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

std::string BodyYaml(const std::string &extra = "") {
  return "%YAML:1.2\n"
         "geometry_path: \"INFER_FROM_NAME\"\n"
         "geometry_unit_in_meter: 0.001\n"
         "geometry_counterclockwise: 1\n"
         "geometry_enable_culling: 1\n"
         "geometry2body_pose: !!opencv-matrix\n"
         "  rows: 4\n  cols: 4\n  dt: d\n"
         "  data: [ 1., 0, 0, 0.01, 0, 1., 0, 0, 0, 0, 1., 0, 0, 0, 0, 1. ]\n" +
         extra;
}

TEST(Body, LoadsM3TMetafileWithUnitsAndGeometryPose) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 100.0f, 60.0f, 20.0f);  // millimetres
  WriteTextFile(dir / "box.yaml", BodyYaml("region_id: 7\n"));
  const auto body = Body::FromMetafile("box", dir / "box.yaml");
  EXPECT_EQ(body->name(), "box");
  EXPECT_EQ(body->options().geometry_path, dir / "box.obj");
  EXPECT_NEAR(body->mesh().Bounds().sizes().x(), 0.1f, 1e-6f);
  EXPECT_EQ(body->region_id(), 7);
  EXPECT_GE(body->body_id(), 1);
  // Farthest vertex from the body origin: corner (0.05+0.01, 0.03, 0.01).
  const float expected_radius = Eigen::Vector3f(0.06f, 0.03f, 0.01f).norm();
  EXPECT_NEAR(body->maximum_body_diameter(), 2.0f * expected_radius, 1e-6f);
}

TEST(Body, AutomaticIdsAreDistinctAndRegionDefaultsToBody) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  Body a("a", options), b("b", options);
  EXPECT_NE(a.body_id(), b.body_id());
  EXPECT_EQ(a.region_id(), a.body_id());
  options.body_id = 42;
  Body c("c", options);
  EXPECT_EQ(c.body_id(), 42);
  EXPECT_EQ(c.id(IDType::kRegion), 42);
}

TEST(Body, PosesStayConsistent) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  options.geometry2body_pose.translation() << 0.0f, 0.0f, 0.02f;
  Body body("b", options);
  Transform3fA pose = Transform3fA::Identity();
  pose.rotate(Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitX()));
  pose.translation() << 0.1f, 0.2f, 0.5f;
  body.set_body2world_pose(pose);
  EXPECT_TRUE((body.world2body_pose() * body.body2world_pose())
                  .isApprox(Transform3fA::Identity()));
  EXPECT_TRUE(
      body.geometry2world_pose().isApprox(pose * options.geometry2body_pose));
  body.set_world2body_pose(pose);
  EXPECT_TRUE(body.body2world_pose().isApprox(pose.inverse()));
}

TEST(Body, ClockwiseMeshIsFlippedToCounterclockwise) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  options.geometry_counterclockwise = false;
  Body body("b", options);
  // The box file is counterclockwise; declared clockwise it is flipped, so
  // its face normals now point inwards.
  const auto &t = body.mesh().triangles[0];
  const auto &v = body.mesh().vertices;
  EXPECT_LT((v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).dot(v[t[0]]), 0.0f);
}

TEST(Body, GeometryHashChangesWithMeshScaleAndPose) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  testing::WriteBoxObj(dir / "box2.obj", 0.1f, 0.1f, 0.11f);
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  const uint64_t reference = Body("a", options).geometry_hash();
  EXPECT_EQ(Body("b", options).geometry_hash(), reference);
  Body::Options scaled = options;
  scaled.geometry_unit_in_meter = 0.5f;
  EXPECT_NE(Body("c", scaled).geometry_hash(), reference);
  Body::Options moved = options;
  moved.geometry2body_pose.translation().x() = 0.001f;
  EXPECT_NE(Body("d", moved).geometry_hash(), reference);
  Body::Options other = options;
  other.geometry_path = dir / "box2.obj";
  EXPECT_NE(Body("e", other).geometry_hash(), reference);
}

TEST(Body, WarnsWhenUnitsLookWrong) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 150.0f, 80.0f,
                       40.0f);  // mm, declared metres
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, const std::string &message) {
    if (level == LogLevel::kWarning) warnings.push_back(message);
  });
  Body::Options options;
  options.geometry_path = dir / "box.obj";
  Body body("big", options);
  options.geometry_unit_in_meter = 0.001f;
  Body right("right", options);
  ResetLogSink();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("geometry_unit_in_meter: 0.001"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("big"), std::string::npos);
}

TEST(Body, BadInputGivesOneClearError) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 100.0f, 60.0f, 20.0f);
  WriteTextFile(dir / "range.yaml", BodyYaml("region_id: 300\n"));
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "range.yaml"); },
      {"range.yaml", "'region_id'", "1..255", "300"}));
  WriteTextFile(dir / "typo.yaml", BodyYaml("regoin_id: 3\n"));
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "typo.yaml"); },
      {"typo.yaml", "'regoin_id'", "did you mean 'region_id'"}));
  WriteTextFile(dir / "missing.yaml", BodyYaml());
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("nothere", dir / "missing.yaml"); },
      {"nothere.obj", "does not exist"}));
  WriteTextFile(dir / "unit.yaml",
                "geometry_path: box.obj\ngeometry_unit_in_meter: -1\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "unit.yaml"); },
      {"unit.yaml", "'geometry_unit_in_meter'", "positive"}));
  WriteTextFile(dir / "nopath.yaml", "geometry_unit_in_meter: 1\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "nopath.yaml"); },
      {"nopath.yaml", "'geometry_path'", "required key is missing"}));
  WriteTextFile(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteTextFile(dir / "nan.yaml", "geometry_path: nan.obj\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "nan.yaml"); },
      {"nan.obj", "non-finite"}));
  WriteTextFile(
      dir / "shear.yaml",
      "geometry_path: box.obj\ngeometry2body_pose: " +
          PoseYaml(Transform3fA(Eigen::Matrix4f(Eigen::Matrix4f::Identity()))) +
          "body_id: x\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { Body::FromMetafile("box", dir / "shear.yaml"); },
      {"shear.yaml", "'body_id'", "expected an integer"}));
}

TEST(Body, MetafileRoundTrip) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 100.0f, 60.0f, 20.0f);
  WriteTextFile(dir / "box.yaml", BodyYaml("region_id: 9\nbody_id: 4\n"));
  const auto body = Body::FromMetafile("box", dir / "box.yaml");
  WriteOptionsToMetafile(body->options(), dir / "copy" / "box.yaml");
  const auto copy = Body::FromMetafile("box", dir / "copy" / "box.yaml");
  EXPECT_EQ(copy->options().geometry_path, body->options().geometry_path);
  EXPECT_EQ(copy->region_id(), 9);
  EXPECT_EQ(copy->body_id(), 4);
  EXPECT_EQ(copy->geometry_hash(), body->geometry_hash());
}

TEST(Body, LoadsRealFurnitureMesh) {
  const fs::path obj =
      testing::ObjectsDir() / "coffee_brewer" / "coffee_brewer.obj";
  ASSERT_TRUE(fs::exists(obj))
      << obj << " missing: run scripts/extract_objects";
  Body::Options options;
  options.geometry_path = obj;
  // scripts/extract_objects rescales the meshes to metres.
  Body body("coffee_brewer", options, /*load_textures=*/true);
  EXPECT_GT(body.mesh().triangles.size(), 1000u);
  EXPECT_GT(body.maximum_body_diameter(), 0.1f);
  EXPECT_LT(body.maximum_body_diameter(), 1.0f);
}

}  // namespace
}  // namespace kinetrack
