// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/render/color_shading.h>
#include <kinetrack/render/renderer.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;

const Intrinsics kIntrinsics{600.0f, 610.0f, 319.5f, 239.5f, 640, 480};

Transform3fA Pose(float rx, float ry, float rz, float tx, float ty, float tz) {
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(Eigen::Vector3f(rx, ry, rz));
  pose.translation() << tx, ty, tz;
  return pose;
}

std::unique_ptr<Body> MakeBody(const fs::path &obj, const std::string &name,
                               bool culling = true, int body_id = 0,
                               int region_id = 0) {
  Body::Options options;
  options.geometry_path = obj;
  options.geometry_enable_culling = culling;
  options.body_id = body_id;
  options.region_id = region_id;
  return std::make_unique<Body>(name, options);
}

// A square of side `size` in the body's z = 0 plane, front face towards -z.
void WritePlaneObj(const fs::path &path, float size) {
  const float h = size / 2;
  testing::WriteTextFile(
      path, "v " + std::to_string(-h) + " " + std::to_string(-h) + " 0\n" +
                "v " + std::to_string(h) + " " + std::to_string(-h) + " 0\n" +
                "v " + std::to_string(h) + " " + std::to_string(h) + " 0\n" +
                "v " + std::to_string(-h) + " " + std::to_string(h) + " 0\n" +
                "f 1 4 3\nf 1 3 2\n");
}

// Depth along the ray through camera pixel (u, v) to the plane through
// `point` with `normal` (camera frame).
float RayPlaneDepth(const Intrinsics &k, float u, float v,
                    const Eigen::Vector3f &point,
                    const Eigen::Vector3f &normal) {
  const Eigen::Vector3f ray((u - k.pp_x) / k.f_u, (v - k.pp_y) / k.f_v, 1.0f);
  return normal.dot(point) /
         normal.dot(ray);  // z of the intersection (ray has z = 1)
}

int CountNonZero(const cv::Mat &image) { return cv::countNonZero(image); }

TEST(CpuRenderer, PlaneDepthEqualsRayPlaneIntersection) {
  const fs::path dir = testing::CreateTestDir();
  WritePlaneObj(dir / "plane.obj", 2.0f);
  auto plane = MakeBody(dir / "plane.obj", "plane");
  plane->set_body2world_pose(Pose(0.3f, -0.4f, 0.2f, 0.02f, -0.01f, 0.8f));
  RendererGeometry geometry("geometry");
  geometry.AddBody(*plane);
  FullBasicDepthRenderer renderer("depth", geometry, kIntrinsics,
                                  Transform3fA::Identity());
  renderer.StartRendering();
  const Eigen::Vector3f point = plane->body2world_pose().translation();
  const Eigen::Vector3f normal = plane->body2world_pose().linear().col(2);
  std::mt19937 generator(1);
  int n_checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int u =
        std::uniform_int_distribution<>(0, kIntrinsics.width - 1)(generator);
    const int v =
        std::uniform_int_distribution<>(0, kIntrinsics.height - 1)(generator);
    const float depth = renderer.Depth(Eigen::Vector2f(u, v));
    ASSERT_GT(depth, 0.0f) << u << "," << v;  // the plane fills the view
    EXPECT_NEAR(depth, RayPlaneDepth(kIntrinsics, u, v, point, normal), 1e-4f);
    ++n_checked;
  }
  EXPECT_EQ(n_checked, 2000);
  // PointVector lies on the plane.
  const Eigen::Vector3f p = renderer.PointVector(Eigen::Vector2f(100, 50));
  EXPECT_NEAR(normal.dot(p - point), 0.0f, 1e-4f);
}

// kinetrack's pixel (u, v) is centred at integer (u, v), as OpenCV's: a
// square facing the camera has its silhouette's centroid where its centre
// projects, and a principal point half a pixel off moves it by half a pixel.
// (RBOT's OpenGL renderer had pixel corners at integers, hence
// kRbotPixelCornerOffset.)
TEST(CpuRenderer, PixelCentresAreAtIntegerCoordinates) {
  const fs::path dir = testing::CreateTestDir();
  WritePlaneObj(dir / "plane.obj", 0.05f);
  auto plane = MakeBody(dir / "plane.obj", "plane", false);
  plane->set_body2world_pose(Pose(0, 0, 0, 0.0123f, -0.0071f, 0.5f));
  RendererGeometry geometry("geometry");
  geometry.AddBody(*plane);
  for (const float shift : {0.0f, 0.5f}) {
    Intrinsics k = kIntrinsics;
    k.pp_x += shift;
    k.pp_y += shift;
    FullSilhouetteRenderer renderer("silhouette", geometry, k,
                                    Transform3fA::Identity());
    renderer.StartRendering();
    // The square projects to the rectangle [a, b] x [c, d]; the pixels
    // whose centres (integers) lie inside it are covered, exactly.
    const Eigen::Vector2f low = k.Project(
        plane->body2world_pose() * Eigen::Vector3f(-0.025f, -0.025f, 0.0f));
    const Eigen::Vector2f high = k.Project(
        plane->body2world_pose() * Eigen::Vector3f(0.025f, 0.025f, 0.0f));
    const double u0 = std::ceil(low.x()), u1 = std::floor(high.x());
    const double v0 = std::ceil(low.y()), v1 = std::floor(high.y());
    const cv::Moments m = cv::moments(renderer.silhouette_image(), true);
    EXPECT_EQ(m.m00, (u1 - u0 + 1) * (v1 - v0 + 1)) << "shift " << shift;
    EXPECT_NEAR(m.m10 / m.m00, 0.5 * (u0 + u1), 1e-9) << "shift " << shift;
    EXPECT_NEAR(m.m01 / m.m00, 0.5 * (v0 + v1), 1e-9) << "shift " << shift;
  }
}

TEST(CpuRenderer, BoxAndTriangleSilhouetteAreasMatchProjection) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.08f, 0.06f);
  auto box = MakeBody(dir / "box.obj", "box");
  const float z = 0.6f;
  box->set_body2world_pose(Pose(0, 0, 0, 0, 0, z + 0.03f));  // front face at z
  RendererGeometry geometry("geometry");
  geometry.AddBody(*box);
  FullSilhouetteRenderer renderer("silhouette", geometry, kIntrinsics,
                                  Transform3fA::Identity());
  renderer.StartRendering();
  const double expected =
      (kIntrinsics.f_u * 0.1 / z) * (kIntrinsics.f_v * 0.08 / z);
  const int area = CountNonZero(renderer.silhouette_image());
  EXPECT_NEAR(area, expected, 0.01 * expected);
  // Without culling the closed box has the same silhouette.
  auto unculled = MakeBody(dir / "box.obj", "unculled", false);
  unculled->set_body2world_pose(box->body2world_pose());
  RendererGeometry geometry2("geometry2");
  geometry2.AddBody(*unculled);
  FullSilhouetteRenderer renderer2("silhouette2", geometry2, kIntrinsics,
                                   Transform3fA::Identity());
  renderer2.StartRendering();
  EXPECT_EQ(CountNonZero(renderer2.silhouette_image()), area);

  // A tilted triangle: pixel count equals its projected area.
  testing::WriteTextFile(
      dir / "tri.obj",
      "v -0.05 -0.04 0\nv 0.06 -0.02 0.01\nv 0.0 0.05 -0.02\nf 1 3 2\n");
  auto triangle = MakeBody(dir / "tri.obj", "triangle", false);
  triangle->set_body2world_pose(Pose(0.2f, 0.3f, 0.1f, 0.01f, 0.02f, 0.5f));
  RendererGeometry geometry3("geometry3");
  geometry3.AddBody(*triangle);
  FullSilhouetteRenderer renderer3("silhouette3", geometry3, kIntrinsics,
                                   Transform3fA::Identity());
  renderer3.StartRendering();
  Eigen::Vector2f projected[3];
  for (int i = 0; i < 3; ++i)
    projected[i] = kIntrinsics.Project(triangle->body2world_pose() *
                                       triangle->mesh().vertices[i]);
  const Eigen::Vector2f e1 = projected[1] - projected[0],
                        e2 = projected[2] - projected[0];
  const double triangle_area =
      0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
  EXPECT_NEAR(CountNonZero(renderer3.silhouette_image()), triangle_area,
              0.01 * triangle_area);
}

TEST(CpuRenderer, CullingHidesBackFacesOnlyWhenEnabled) {
  const fs::path dir = testing::CreateTestDir();
  WritePlaneObj(dir / "plane.obj", 0.1f);
  auto culled = MakeBody(dir / "plane.obj", "culled", true);
  auto unculled = MakeBody(dir / "plane.obj", "unculled", false);
  const Transform3fA away =
      Pose(kPi, 0, 0, 0, 0, 0.5f);  // back face towards the camera
  for (auto *body : {culled.get(), unculled.get()}) {
    body->set_body2world_pose(away);
    RendererGeometry geometry("g");
    geometry.AddBody(*body);
    FullSilhouetteRenderer renderer("s", geometry, kIntrinsics,
                                    Transform3fA::Identity());
    renderer.StartRendering();
    if (body == culled.get())
      EXPECT_EQ(CountNonZero(renderer.silhouette_image()), 0);
    else
      EXPECT_GT(CountNonZero(renderer.silhouette_image()), 1000);
  }
}

TEST(CpuRenderer, IdsOcclusionAndNormals) {
  const fs::path dir = testing::CreateTestDir();
  WritePlaneObj(dir / "plane.obj", 0.2f);
  auto near_body = MakeBody(dir / "plane.obj", "near", true, 11, 3);
  auto far_body = MakeBody(dir / "plane.obj", "far", true, 12, 4);
  near_body->set_body2world_pose(Pose(0, 0, 0, -0.05f, 0, 0.5f));
  far_body->set_body2world_pose(Pose(0, 0, 0, 0.05f, 0, 0.6f));
  RendererGeometry geometry("g");
  geometry.AddBody(*near_body);
  geometry.AddBody(*far_body);
  FullSilhouetteRenderer bodies("b", geometry, kIntrinsics,
                                Transform3fA::Identity());
  SilhouetteRendererOptions region_options;
  region_options.id_type = IDType::kRegion;
  FullSilhouetteRenderer regions("r", geometry, kIntrinsics,
                                 Transform3fA::Identity(), region_options);
  FullNormalRenderer normals("n", geometry, kIntrinsics,
                             Transform3fA::Identity());
  bodies.StartRendering();
  regions.StartRendering();
  normals.StartRendering();
  const Eigen::Vector2f overlap(kIntrinsics.pp_x,
                                kIntrinsics.pp_y);   // both planes cover it
  EXPECT_EQ(bodies.Id(overlap, IDType::kBody), 11);  // nearer one wins
  EXPECT_EQ(regions.silhouette_image().at<uint8_t>(239, 319), 3);
  EXPECT_NEAR(bodies.Depth(overlap), 0.5f, 1e-5f);
  const Eigen::Vector2f far_only =
      kIntrinsics.Project(Eigen::Vector3f(0.14f, 0.0f, 0.6f));
  EXPECT_EQ(bodies.Id(far_only, IDType::kBody), 12);
  EXPECT_EQ(bodies.BodyAt(far_only), far_body.get());
  EXPECT_EQ(bodies.Id(Eigen::Vector2f(5, 5), IDType::kBody), 0);
  // The planes face the camera: normal (0, 0, -1) encodes as (127, 127, 255).
  const cv::Vec3b encoded = normals.normal_image().at<cv::Vec3b>(239, 319);
  EXPECT_NEAR(encoded[0], 127, 1);
  EXPECT_NEAR(encoded[1], 127, 1);
  EXPECT_EQ(encoded[2], 255);
  cv::Mat mask;
  const cv::Mat shaded = normals.ShadedImage(&mask);
  EXPECT_EQ(CountNonZero(mask), CountNonZero(bodies.silhouette_image()));
  EXPECT_GT(shaded.at<cv::Vec3b>(239, 319)[0], 200);
}

TEST(CpuRenderer, FocusedCropContainsBodyAndMapsBackExactly) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.08f, 0.05f, 0.04f);
  WritePlaneObj(dir / "plane.obj", 3.0f);
  auto box = MakeBody(dir / "box.obj", "box");
  auto wall = MakeBody(dir / "plane.obj", "wall");
  box->set_body2world_pose(Pose(0.4f, 0.7f, -0.2f, 0.1f, -0.05f, 0.7f));
  wall->set_body2world_pose(Pose(0.1f, 0, 0, 0, 0, 1.2f));
  RendererGeometry geometry("g");
  geometry.AddBody(*box);
  geometry.AddBody(*wall);
  FocusedSilhouetteRendererOptions options;
  options.image_size = 200;
  FocusedSilhouetteRenderer focused("focused", geometry, kIntrinsics,
                                    Transform3fA::Identity(), {box.get()},
                                    options);
  focused.StartRendering();
  EXPECT_TRUE(focused.IsBodyVisible("box"));
  EXPECT_EQ(focused.view().intrinsics.width, 200);
  // Every vertex of the box projects inside the focused image.
  for (const auto &vertex : box->mesh().vertices) {
    const Eigen::Vector2f camera_pixel =
        kIntrinsics.Project(box->body2world_pose() * vertex);
    const Eigen::Vector2f focused_pixel =
        focused.CameraToRendered(camera_pixel);
    EXPECT_GE(focused_pixel.x(), 0.0f);
    EXPECT_LT(focused_pixel.x(), 199.5f);
    EXPECT_GE(focused_pixel.y(), 0.0f);
    EXPECT_LT(focused_pixel.y(), 199.5f);
    EXPECT_LT((focused.RenderedToCamera(focused_pixel) - camera_pixel).norm(),
              1e-3f);
  }
  // Focused pixel (i, j) samples camera coordinate RenderedToCamera(i, j):
  // the wall's depth there is the exact ray-plane depth.
  const Eigen::Vector3f point = wall->body2world_pose().translation();
  const Eigen::Vector3f normal = wall->body2world_pose().linear().col(2);
  int n_wall = 0;
  for (int j = 0; j < 200; j += 7) {
    for (int i = 0; i < 200; i += 7) {
      const uint32_t primitive =
          focused.buffer().primitive[focused.buffer().Index(i, j)];
      if (!primitive || VisibilityBuffer::Slot(primitive) != 1) continue;
      const Eigen::Vector2f c = focused.RenderedToCamera(Eigen::Vector2f(i, j));
      EXPECT_NEAR(focused.buffer().Depth(i, j),
                  RayPlaneDepth(kIntrinsics, c.x(), c.y(), point, normal),
                  1e-4f);
      ++n_wall;
    }
  }
  EXPECT_GT(n_wall, 50);  // the wall is seen around the box
  // Focused and full silhouettes of the box agree where sampled.
  FullSilhouetteRenderer full("full", geometry, kIntrinsics,
                              Transform3fA::Identity());
  full.StartRendering();
  int agree = 0, total = 0;
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2f c = focused.RenderedToCamera(Eigen::Vector2f(i, j));
      const bool in_focused = focused.focused_silhouette_image().at<uint8_t>(
                                  j, i) == box->body_id();
      const bool in_full = full.Id(c, IDType::kBody) == box->body_id();
      agree += in_focused == in_full;
      ++total;
    }
  EXPECT_GT(static_cast<double>(agree) / total, 0.98);
}

TEST(CpuRenderer, BadInputIsHandled) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  auto box = MakeBody(dir / "box.obj", "box");
  RendererGeometry empty("empty");
  FullBasicDepthRenderer empty_renderer("e", empty, kIntrinsics,
                                        Transform3fA::Identity());
  empty_renderer.StartRendering();
  EXPECT_EQ(empty_renderer.Depth(Eigen::Vector2f(320, 240)), 0.0f);
  EXPECT_EQ(empty_renderer.buffer().width, 640);

  RendererGeometry geometry("g");
  geometry.AddBody(*box);
  EXPECT_TRUE(ThrowsErrorContaining([&] { geometry.AddBody(*box); },
                                    {"already holds", "box"}));
  FullSilhouetteRenderer full("full", geometry, kIntrinsics,
                              Transform3fA::Identity());
  FocusedSilhouetteRenderer focused("focused", geometry, kIntrinsics,
                                    Transform3fA::Identity(), {box.get()});
  // Behind the camera: nothing is drawn, nothing is visible.
  box->set_body2world_pose(Pose(0, 0, 0, 0, 0, -0.5f));
  full.StartRendering();
  focused.StartRendering();
  EXPECT_EQ(CountNonZero(full.silhouette_image()), 0);
  EXPECT_FALSE(focused.IsBodyVisible("box"));
  EXPECT_EQ(CountNonZero(focused.focused_silhouette_image()), 0);
  // Fully outside the image.
  box->set_body2world_pose(Pose(0, 0, 0, 2.0f, 0, 0.5f));
  full.StartRendering();
  focused.StartRendering();
  EXPECT_EQ(CountNonZero(full.silhouette_image()), 0);
  EXPECT_FALSE(focused.IsBodyVisible("box"));
  // Partly outside: drawn up to the image border, focused still sees it.
  box->set_body2world_pose(Pose(0, 0, 0, 0.28f, 0, 0.5f));
  full.StartRendering();
  focused.StartRendering();
  EXPECT_GT(CountNonZero(full.silhouette_image()), 100);
  EXPECT_TRUE(focused.IsBodyVisible("box"));
  EXPECT_GT(CountNonZero(focused.focused_silhouette_image()), 100);
  // A steep wall crossing the near plane inside the view: clipped, depths
  // never below z_min, and the rest drawn.
  WritePlaneObj(dir / "wall.obj", 2.0f);
  auto wall = MakeBody(dir / "wall.obj", "wall");
  wall->set_body2world_pose(Pose(0, 1.4f, 0, 0, 0, 0.03f));
  RendererGeometry wall_geometry("wall_geometry");
  wall_geometry.AddBody(*wall);
  FullBasicDepthRenderer wall_renderer("w", wall_geometry, kIntrinsics,
                                       Transform3fA::Identity());
  wall_renderer.StartRendering();
  const cv::Mat depth = wall_renderer.DepthImage();
  EXPECT_GT(cv::countNonZero(depth > 0), 50000);
  double min_depth, max_depth;
  cv::minMaxLoc(depth, &min_depth, &max_depth, nullptr, nullptr, depth > 0);
  EXPECT_GE(min_depth, wall_renderer.z_min() - 1e-5);
  EXPECT_LE(max_depth, wall_renderer.z_max() + 1e-3);
  box->set_body2world_pose(Pose(0.1f, 0.1f, 0, 0, 0, 0.06f));
  // Camera inside the body's bounding sphere: the focus covers the image.
  focused.StartRendering();
  EXPECT_TRUE(focused.IsBodyVisible("box"));

  Intrinsics degenerate = kIntrinsics;
  degenerate.f_u = 0.0f;
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] {
        FullBasicDepthRenderer r("d", geometry, degenerate,
                                 Transform3fA::Identity());
      },
      {"renderer 'd'", "f_u"}));
  FocusedRendererOptions zero_size;
  zero_size.image_size = 0;
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] {
        FocusedBasicDepthRenderer r("z", geometry, kIntrinsics,
                                    Transform3fA::Identity(), {box.get()},
                                    zero_size);
      },
      {"image_size", "8..8192"}));
  RendererOptions bad_range;
  bad_range.z_max = 0.01f;
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] {
        FullBasicDepthRenderer r("r", geometry, kIntrinsics,
                                 Transform3fA::Identity(), bad_range);
      },
      {"z_max", "larger than z_min"}));
  auto stranger = MakeBody(dir / "box.obj", "stranger");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] {
        FocusedBasicDepthRenderer r("f", geometry, kIntrinsics,
                                    Transform3fA::Identity(), {stranger.get()});
      },
      {"stranger", "not part of its renderer geometry"}));
}

// A render is kept while nothing moved by more than rerender_displacement
// pixels; larger motions, camera motion, geometry changes and `force`
// render again.
TEST(CpuRenderer, SkipsRendersWhileNothingMovedMoreThanTheThreshold) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  auto box = MakeBody(dir / "box.obj", "box");
  const Transform3fA pose = Pose(0.3f, 0.2f, 0, 0.02f, 0, 0.5f);
  box->set_body2world_pose(pose);
  RendererGeometry geometry("g");
  geometry.AddBody(*box);
  FocusedSilhouetteRendererOptions options;
  options.rerender_displacement = 0.5f;
  options.rerender_view_angle = 0.0f;  // every motion counts
  FocusedSilhouetteRenderer renderer("s", geometry, kIntrinsics,
                                     Transform3fA::Identity(), {box.get()},
                                     options);
  renderer.StartRendering();
  ASSERT_EQ(renderer.n_renders(), 1);
  const cv::Mat first = renderer.focused_silhouette_image().clone();
  const float first_corner = renderer.corner_u();
  // 0.05 mm and 0.02 degrees: well below half a rendered pixel.
  Transform3fA nudged = pose;
  nudged.translation().x() += 0.00005f;
  nudged.linear() =
      nudged.linear() * ExpSO3(Eigen::Vector3f(0.0f, 0.0003f, 0.0f));
  box->set_body2world_pose(nudged);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 1);
  EXPECT_EQ(renderer.n_skipped_renders(), 1);
  EXPECT_EQ(renderer.corner_u(), first_corner);  // crop and image kept
  EXPECT_EQ(cv::norm(renderer.focused_silhouette_image(), first, cv::NORM_L1),
            0.0);
  renderer.StartRendering(/*force=*/true);
  EXPECT_EQ(renderer.n_renders(), 2);
  // 3 mm sideways: about 3.6 camera pixels.
  Transform3fA moved = nudged;
  moved.translation().x() += 0.003f;
  box->set_body2world_pose(moved);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 3);
  // A small turn of a large lever: 0.5 degrees of a 17 cm box.
  moved.linear() =
      moved.linear() * ExpSO3(Eigen::Vector3f(0.0f, 0.0f, 0.0087f));
  box->set_body2world_pose(moved);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 4);
  // Camera motion, a change of the focused bodies and geometry changes.
  renderer.set_camera2world_pose(Pose(0, 0, 0, 0.01f, 0, 0));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 5);
  EXPECT_TRUE(renderer.RemoveReferencedBody("box"));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 6);
  EXPECT_EQ(CountNonZero(renderer.focused_silhouette_image()), 0);
  renderer.AddReferencedBody(*box);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 7);
  EXPECT_GT(CountNonZero(renderer.focused_silhouette_image()), 1000);
  EXPECT_TRUE(geometry.RemoveBody("box"));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 8);
  EXPECT_EQ(CountNonZero(renderer.focused_silhouette_image()), 0);
  // 0 renders every time.
  options.rerender_displacement = 0.0f;
  geometry.AddBody(*box);
  FocusedSilhouetteRenderer always("a", geometry, kIntrinsics,
                                   Transform3fA::Identity(), {box.get()},
                                   options);
  for (int i = 0; i < 3; ++i) always.StartRendering();
  EXPECT_EQ(always.n_renders(), 3);
  options.rerender_displacement = -1.0f;
  EXPECT_THROW(options.Validate(), Error);
}

// How many of the body pixels of a fresh render at the body's current pose
// the last render of `stale` drew with the same id, looked up by body point
// at the poses of that render (as the modalities do).
double FractionSeenAlikeByBodyPoint(const FocusedSilhouetteRenderer &stale,
                                    const Body &body,
                                    const RendererGeometry &geometry) {
  FullSilhouetteRenderer fresh("fresh", geometry, stale.camera_intrinsics(),
                               stale.camera2world_pose(),
                               SilhouetteRendererOptions{});
  fresh.StartRendering();
  const Transform3fA body2camera =
      stale.world2camera_pose() * body.body2world_pose();
  const Transform3fA *rendered = stale.RenderedBody2CameraPose(body);
  if (!rendered) return 0.0;
  const Intrinsics &k = stale.camera_intrinsics();
  int n = 0, alike = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2f pixel(u, v);
      if (fresh.Id(pixel, IDType::kBody) != body.body_id()) continue;
      const Eigen::Vector3f point_f_body =
          body2camera.inverse() * fresh.PointVector(pixel);
      const Eigen::Vector3f p = *rendered * point_f_body;
      ++n;
      alike += stale.Id(k.Project(p), IDType::kBody) == body.body_id();
    }
  return n > 0 ? static_cast<double>(alike) / n : 0.0;
}

TEST(CpuRenderer, FocusedRenderersFollowTheirBodyUntilTheViewTurns) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.06f, 0.08f);
  auto box = MakeBody(dir / "box.obj", "box");
  auto other = MakeBody(dir / "box.obj", "other");
  const Transform3fA pose = Pose(0.3f, 0.5f, 0.1f, 0.02f, 0.01f, 0.5f);
  box->set_body2world_pose(pose);
  other->set_body2world_pose(Pose(0, 0, 0, 2.0f, 0, 0.5f));  // out of view
  RendererGeometry geometry("g");
  geometry.AddBody(*box);
  geometry.AddBody(*other);
  FocusedSilhouetteRendererOptions options;  // rerender_view_angle 5 deg
  FocusedSilhouetteRenderer renderer("s", geometry, kIntrinsics,
                                     Transform3fA::Identity(), {box.get()},
                                     options);
  renderer.StartRendering();
  ASSERT_EQ(renderer.n_renders(), 1);

  // 3 cm across the image and 5 cm nearer (about 36 pixels and 10% larger)
  // plus 2 degrees: the view onto the box turned by about 4 degrees, so the
  // render is kept, and body points still find the box where it was drawn.
  Transform3fA moved = pose;
  moved.translation() += Eigen::Vector3f(0.03f, 0.0f, -0.05f);
  moved.linear() = ExpSO3(Eigen::Vector3f(0.0f, 0.0f, 0.035f)) * moved.linear();
  box->set_body2world_pose(moved);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 1);
  ASSERT_NE(renderer.RenderedBody2CameraPose(*box), nullptr);
  EXPECT_TRUE(renderer.RenderedBody2CameraPose(*box)->isApprox(pose));
  const double followed =
      FractionSeenAlikeByBodyPoint(renderer, *box, geometry);
  // Turning the body 6 degrees out of the image plane turns the view.
  moved.linear() = ExpSO3(Eigen::Vector3f(0.105f, 0.0f, 0.0f)) * moved.linear();
  box->set_body2world_pose(moved);
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 2);
  // A fresh render differs from the full-resolution one only by resampling
  // at the contour; the followed one by at most half a percent more.
  const double fresh = FractionSeenAlikeByBodyPoint(renderer, *box, geometry);
  testing::Figure(
      "body pixels seen alike: kept render after about 4 degrees of view "
      "change %.4f, fresh render %.4f\n",
      followed, fresh);
  EXPECT_GT(fresh, 0.99);
  EXPECT_GT(followed, fresh - 0.005);

  // A body far outside the crop may move; one moving into it may not.
  other->set_body2world_pose(Pose(0, 0, 0, 2.5f, 0, 0.5f));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 2);
  other->set_body2world_pose(
      Transform3fA(moved * Pose(0, 0, 0, 0.0f, 0.0f, -0.15f)));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 3);
  // Turning with the box about the camera centre (about 12 pixels across
  // the image, no parallax), it keeps its place in the render; 3 mm apart,
  // not.
  const Transform3fA step = Pose(0, 0.02f, 0, 0, 0, 0);
  box->set_body2world_pose(step * box->body2world_pose());
  other->set_body2world_pose(step * other->body2world_pose());
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 3);
  other->set_body2world_pose(Pose(0, 0, 0, 0.003f, 0, 0) *
                             other->body2world_pose());
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 4);

  // A crop cut by the image border does not follow the body.
  geometry.RemoveBody("other");
  box->set_body2world_pose(Pose(0.3f, 0.5f, 0.1f, 0.26f, 0.0f, 0.5f));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 5);
  box->set_body2world_pose(Pose(0.3f, 0.5f, 0.1f, 0.255f, 0.0f, 0.5f));
  renderer.StartRendering();
  EXPECT_EQ(renderer.n_renders(), 6);

  options.rerender_view_angle = 91.0f;
  EXPECT_TRUE(ThrowsErrorContaining([&] { options.Validate(); },
                                    {"rerender_view_angle", "0..90"}));
}

TEST(CpuRenderer, FollowsCameraPoseAndGeometryChanges) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  auto box = MakeBody(dir / "box.obj", "box");
  box->set_body2world_pose(Pose(0, 0, 0, 1.0f, 0, 0.5f));
  RendererGeometry geometry("g");
  geometry.AddBody(*box);
  FullSilhouetteRenderer renderer("s", geometry, kIntrinsics,
                                  Transform3fA::Identity());
  renderer.StartRendering();
  EXPECT_EQ(CountNonZero(renderer.silhouette_image()), 0);
  renderer.set_camera2world_pose(
      Pose(0, 0, 0, 1.0f, 0, 0));  // move the camera to the box
  renderer.StartRendering();
  EXPECT_GT(CountNonZero(renderer.silhouette_image()), 1000);
  EXPECT_TRUE(geometry.RemoveBody("box"));
  renderer.StartRendering();
  EXPECT_EQ(CountNonZero(renderer.silhouette_image()), 0);
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// The albedo seen by a camera at the origin: `body` rendered and shaded
// with ambient light only. Returns the number of covered pixels.
int ShadeAlbedo(const Body &body, cv::Mat *color) {
  RendererGeometry geometry("g");
  geometry.AddBody(body);
  FullBasicDepthRenderer renderer("r", geometry, kIntrinsics,
                                  Transform3fA::Identity());
  renderer.StartRendering();
  ShadingOptions shading;
  shading.ambient = 1.0f;
  shading.diffuse = 0.0f;
  shading.specular = 0.0f;
  cv::Mat alpha;
  ShadeColorImage(renderer, shading, color, &alpha);
  EXPECT_EQ(cv::countNonZero(alpha), cv::countNonZero(renderer.DepthImage()));
  return cv::countNonZero(alpha);
}

TEST(ColorShading, SamplesTextureWithPerspectiveCorrectCoordinates) {
  const fs::path dir = testing::CreateTestDir();
  // A 2x2 checker texture: left half blue, right half red (BGR).
  cv::Mat texture(2, 2, CV_8UC3);
  texture.at<cv::Vec3b>(0, 0) = texture.at<cv::Vec3b>(1, 0) =
      cv::Vec3b(255, 0, 0);
  texture.at<cv::Vec3b>(0, 1) = texture.at<cv::Vec3b>(1, 1) =
      cv::Vec3b(0, 0, 255);
  cv::resize(texture, texture, cv::Size(64, 64), 0, 0, cv::INTER_NEAREST);
  cv::imwrite((dir / "tex.png").string(), texture);
  testing::WriteTextFile(dir / "m.mtl", "newmtl t\nKd 1 1 1\nmap_Kd tex.png\n");
  testing::WriteTextFile(
      dir / "quad.obj",
      "mtllib m.mtl\nv -0.1 -0.1 0\nv 0.1 -0.1 0\nv 0.1 0.1 0\nv -0.1 0.1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\nf 1/1 4/4 3/3\nf 1/1 3/3 "
      "2/2\n");
  Body::Options options;
  options.geometry_path = dir / "quad.obj";
  Body quad("quad", options, /*load_textures=*/true);
  // Strongly tilted about y: the texture's halves meet at the quad's centre
  // line, which projects off the image centre unless interpolation is
  // perspective-correct.
  quad.set_body2world_pose(Pose(0, 0.9f, 0, 0, 0, 0.5f));
  cv::Mat color;
  EXPECT_GT(ShadeAlbedo(quad, &color), 0);
  // The quad's centre line x = 0 projects to the principal point column.
  const Eigen::Vector2f centre =
      kIntrinsics.Project(quad.body2world_pose() * Eigen::Vector3f(0, 0, 0));
  const int row = static_cast<int>(centre.y());
  const cv::Vec3f left =
      color.at<cv::Vec3f>(row, static_cast<int>(centre.x()) - 3);
  const cv::Vec3f right =
      color.at<cv::Vec3f>(row, static_cast<int>(centre.x()) + 3);
  EXPECT_GT(left[0], 0.9f);  // blue
  EXPECT_LT(left[2], 0.1f);
  EXPECT_GT(right[2], 0.9f);  // red
  EXPECT_LT(right[0], 0.1f);
}

// Vertex colours (PLY, OFF, glTF; OBJ's "v x y z r g b") shade an untextured
// surface: a quad red on the left edge, green on the right is red near its
// left edge, green near its right and an even mix in the middle.
TEST(ColorShading, InterpolatesVertexColoursWhereThereIsNoTexture) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteTextFile(
      dir / "quad.obj",
      "v -0.1 -0.1 0 1 0 0\nv 0.1 -0.1 0 0 1 0\nv 0.1 0.1 0 0 1 0\n"
      "v -0.1 0.1 0 1 0 0\nf 1 4 3\nf 1 3 2\n");
  Body::Options options;
  options.geometry_path = dir / "quad.obj";
  Body quad("quad", options);
  quad.set_body2world_pose(Pose(0, 0, 0, 0, 0, 0.5f));
  cv::Mat color;
  EXPECT_GT(ShadeAlbedo(quad, &color), 0);
  auto at = [&](float x) {
    const Eigen::Vector2f p =
        kIntrinsics.Project(quad.body2world_pose() * Eigen::Vector3f(x, 0, 0));
    return color.at<cv::Vec3f>(static_cast<int>(p.y()),
                               static_cast<int>(p.x()));  // BGR
  };
  const cv::Vec3f left = at(-0.09f), middle = at(0.0f), right = at(0.09f);
  EXPECT_GT(left[2], 0.9f);
  EXPECT_LT(left[1], 0.1f);
  EXPECT_GT(right[1], 0.9f);
  EXPECT_LT(right[2], 0.1f);
  EXPECT_NEAR(middle[1], 0.5f, 0.05f);
  EXPECT_NEAR(middle[2], 0.5f, 0.05f);
  EXPECT_LT(middle[0], 0.01f);
}

// Shading only the region a render drew (the colour detector's appearance
// check) gives the full image's pixels there, bit for bit, and the full
// image shows no body outside it; a render that draws nothing has an empty
// region.
TEST(ColorShading, TheDrawnRegionHoldsTheWholeBodyAndShadesAsTheFullImage) {
  std::unique_ptr<Body> body = testing::ObjectBody("kitchen_scale");
  RendererGeometry geometry("g");
  geometry.AddBody(*body);
  FullBasicDepthRenderer renderer("r", geometry, kIntrinsics,
                                  Transform3fA::Identity());
  const ShadingOptions shading;
  for (const Transform3fA &pose :
       {Pose(0.4f, -0.3f, 0.2f, 0.05f, -0.02f, 0.7f),
        Pose(1.2f, 0.5f, -0.4f, -0.12f, 0.08f, 0.9f)}) {
    body->set_body2world_pose(pose);
    renderer.StartRendering(/*force=*/true);
    cv::Mat color, alpha, region_color, region_alpha;
    ShadeColorImage(renderer, shading, &color, &alpha);
    const cv::Rect region = DrawnRegion(renderer);
    ASSERT_GT(region.area(), 1000);
    EXPECT_LT(region.area(), color.rows * color.cols / 2);
    ShadeColorImage(renderer, shading, region, &region_color, &region_alpha);
    ASSERT_EQ(region_color.size(), region.size());
    EXPECT_EQ(cv::countNonZero(alpha), cv::countNonZero(region_alpha));
    EXPECT_EQ(cv::norm(color(region), region_color, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(alpha(region), region_alpha, cv::NORM_INF), 0.0);
  }
  body->set_body2world_pose(Pose(0, 0, 0, 0, 0, -2.0f));  // behind the camera
  renderer.StartRendering(/*force=*/true);
  EXPECT_TRUE(DrawnRegion(renderer).empty());
  cv::Mat color, alpha;
  ShadeColorImage(renderer, shading, DrawnRegion(renderer), &color, &alpha);
  EXPECT_TRUE(color.empty() && alpha.empty());
}

}  // namespace
}  // namespace kinetrack
