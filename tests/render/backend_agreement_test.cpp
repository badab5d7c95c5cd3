// SPDX-License-Identifier: MIT
// The OpenGL backend (headless EGL; Mesa llvmpipe on CI) and the CPU backend
// must produce the same images.
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/render/renderer.h>

#include <algorithm>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;

const Intrinsics kIntrinsics{650.048f, 647.183f, 324.328f, 257.323f, 640, 512};

Transform3fA Pose(float rx, float ry, float rz, float tx, float ty, float tz) {
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(Eigen::Vector3f(rx, ry, rz));
  pose.translation() << tx, ty, tz;
  return pose;
}

struct Comparison {
  double iou = 0.0;
  double median_depth_difference = 0.0;
  int n_pixels = 0;
};

Comparison Compare(const Renderer &a, const Renderer &b) {
  const VisibilityBuffer &x = a.buffer(), &y = b.buffer();
  EXPECT_EQ(x.width, y.width);
  EXPECT_EQ(x.height, y.height);
  int intersection = 0, union_count = 0;
  std::vector<double> differences;
  for (size_t i = 0; i < x.primitive.size(); ++i) {
    const bool in_x = x.primitive[i] != 0, in_y = y.primitive[i] != 0;
    intersection += in_x && in_y;
    union_count += in_x || in_y;
    if (in_x && in_y)
      differences.push_back(
          std::abs(1.0 / x.inverse_depth[i] - 1.0 / y.inverse_depth[i]));
  }
  Comparison result;
  result.n_pixels = intersection;
  result.iou =
      union_count ? static_cast<double>(intersection) / union_count : 1.0;
  if (!differences.empty()) {
    std::nth_element(differences.begin(),
                     differences.begin() + differences.size() / 2,
                     differences.end());
    result.median_depth_difference = differences[differences.size() / 2];
  }
  return result;
}

class BackendAgreement : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string reason;
    if (!IsOpenGLAvailable(&reason))
      GTEST_SKIP() << "OpenGL (EGL) unavailable: " << reason;
  }
};

TEST_F(BackendAgreement, RealMeshSilhouetteAndDepthAgree) {
  const fs::path obj = testing::ObjectsDir() / "teddy_bear" / "teddy_bear.obj";
  ASSERT_TRUE(fs::exists(obj)) << obj;
  Body::Options body_options;
  body_options.geometry_path = obj;
  Body body("teddy_bear", body_options);
  RendererGeometry geometry("g");
  geometry.AddBody(body);
  SilhouetteRendererOptions cpu_options, gl_options;
  gl_options.render_backend = RenderBackendKind::kOpenGL;
  FullSilhouetteRenderer cpu("cpu", geometry, kIntrinsics,
                             Transform3fA::Identity(), cpu_options);
  FullSilhouetteRenderer gl("gl", geometry, kIntrinsics,
                            Transform3fA::Identity(), gl_options);
  ASSERT_EQ(gl.backend().kind(), RenderBackendKind::kOpenGL);
  testing::Figure("OpenGL backend: %s\n", gl.backend().description().c_str());
  for (const Transform3fA &pose :
       {Pose(0.2f, 0.5f, 0.1f, 0.0f, 0.0f, 0.8f),
        Pose(-1.2f, 2.0f, 0.3f, 0.05f, -0.03f, 0.6f),
        Pose(2.5f, -0.4f, 1.0f, -0.1f, 0.05f, 1.1f)}) {
    body.set_body2world_pose(pose);
    cpu.StartRendering();
    gl.StartRendering();
    const Comparison c = Compare(cpu, gl);
    EXPECT_GT(c.n_pixels, 5000);
    EXPECT_GE(c.iou, 0.995);
    EXPECT_LE(c.median_depth_difference, 0.0005);
    // Ids agree wherever both see the body.
    int id_mismatch = 0;
    for (int v = 0; v < kIntrinsics.height; ++v)
      for (int u = 0; u < kIntrinsics.width; ++u)
        id_mismatch += (cpu.silhouette_image().at<uint8_t>(v, u) != 0) &&
                       (gl.silhouette_image().at<uint8_t>(v, u) != 0) &&
                       cpu.silhouette_image().at<uint8_t>(v, u) !=
                           gl.silhouette_image().at<uint8_t>(v, u);
    EXPECT_EQ(id_mismatch, 0);
  }
}

TEST_F(BackendAgreement, FocusedRendersAgreeAndPlaneDepthIsExact) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteTextFile(
      dir / "plane.obj",
      "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 4 3\nf 1 3 2\n");
  const fs::path obj =
      testing::ObjectsDir() / "coffee_brewer" / "coffee_brewer.obj";
  Body::Options body_options;
  body_options.geometry_path = obj;
  Body brewer("coffee_brewer", body_options);
  body_options.geometry_path = dir / "plane.obj";
  Body plane("plane", body_options);
  brewer.set_body2world_pose(Pose(0.3f, 0.8f, -0.2f, 0.05f, 0.02f, 0.9f));
  plane.set_body2world_pose(Pose(0.2f, -0.3f, 0.0f, 0.0f, 0.0f, 1.4f));
  RendererGeometry geometry("g");
  geometry.AddBody(brewer);
  geometry.AddBody(plane);
  FocusedRendererOptions cpu_options, gl_options;
  gl_options.render_backend = RenderBackendKind::kOpenGL;
  FocusedBasicDepthRenderer cpu("cpu", geometry, kIntrinsics,
                                Transform3fA::Identity(), {&brewer},
                                cpu_options);
  FocusedBasicDepthRenderer gl("gl", geometry, kIntrinsics,
                               Transform3fA::Identity(), {&brewer}, gl_options);
  cpu.StartRendering();
  gl.StartRendering();
  const Comparison c = Compare(cpu, gl);
  EXPECT_GE(c.iou, 0.995);
  EXPECT_LE(c.median_depth_difference, 0.0005);
  // The plane's depth from OpenGL equals the ray-plane intersection.
  const Eigen::Vector3f point = plane.body2world_pose().translation();
  const Eigen::Vector3f normal = plane.body2world_pose().linear().col(2);
  int n_plane = 0;
  for (int j = 0; j < 200; j += 5)
    for (int i = 0; i < 200; i += 5) {
      const uint32_t primitive = gl.buffer().primitive[gl.buffer().Index(i, j)];
      if (!primitive || VisibilityBuffer::Slot(primitive) != 1) continue;
      const Eigen::Vector2f p = gl.RenderedToCamera(Eigen::Vector2f(i, j));
      const Eigen::Vector3f ray((p.x() - kIntrinsics.pp_x) / kIntrinsics.f_u,
                                (p.y() - kIntrinsics.pp_y) / kIntrinsics.f_v,
                                1.0f);
      EXPECT_NEAR(gl.buffer().Depth(i, j), normal.dot(point) / normal.dot(ray),
                  1e-4f);
      ++n_plane;
    }
  EXPECT_GT(n_plane, 100);
}

TEST(RenderBackend, ParsesNamesAndFallsBackToCpu) {
  RenderBackendKind kind;
  EXPECT_TRUE(ParseRenderBackendKind("cpu", &kind));
  EXPECT_EQ(kind, RenderBackendKind::kCpu);
  EXPECT_TRUE(ParseRenderBackendKind("opengl", &kind));
  EXPECT_EQ(kind, RenderBackendKind::kOpenGL);
  EXPECT_FALSE(ParseRenderBackendKind("vulkan", &kind));
  auto backend = CreateRasterBackend(RenderBackendKind::kOpenGL);
  ASSERT_NE(backend, nullptr);  // an OpenGL one, or the CPU fallback
  EXPECT_EQ(backend->kind() == RenderBackendKind::kOpenGL, IsOpenGLAvailable());
}

// render_backend is an enum in the metafile: its names and their aliases
// are read, the name is written back, anything else is one error listing the
// two valid values (not the aliases).
TEST(RenderBackend, IsReadAndWrittenAsAnEnumInMetafiles) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "gl.yaml",
                         "%YAML:1.2\nrender_backend: OpenGL\n");
  EXPECT_EQ(
      ReadOptionsFromMetafile<RendererOptions>(dir / "gl.yaml").render_backend,
      RenderBackendKind::kOpenGL);
  testing::WriteTextFile(dir / "cpu.yaml", "%YAML:1.2\nrender_backend: cpu\n");
  EXPECT_EQ(
      ReadOptionsFromMetafile<RendererOptions>(dir / "cpu.yaml").render_backend,
      RenderBackendKind::kCpu);
  testing::WriteTextFile(dir / "bad.yaml",
                         "%YAML:1.2\nrender_backend: vulkan\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { ReadOptionsFromMetafile<RendererOptions>(dir / "bad.yaml"); },
      {"bad.yaml", "render_backend",
       "expected one of cpu, opengl, got 'vulkan'"}));
  RendererOptions options;
  options.render_backend = RenderBackendKind::kOpenGL;
  WriteOptionsToMetafile(options, dir / "written.yaml");
  EXPECT_NE(testing::ReadFileToStringForTest(dir / "written.yaml")
                .find("render_backend: opengl"),
            std::string::npos);
  EXPECT_EQ(ReadOptionsFromMetafile<RendererOptions>(dir / "written.yaml")
                .render_backend,
            RenderBackendKind::kOpenGL);
}

}  // namespace
}  // namespace kinetrack
