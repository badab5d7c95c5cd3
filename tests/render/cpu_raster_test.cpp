// SPDX-License-Identifier: MIT
// The CPU rasterizer against a plain one: every pixel centre of the image
// tested against every front-facing triangle in double precision.
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/render/raster.h>
#include <kinetrack/render/renderer_geometry.h>

#include <cmath>
#include <random>
#include <vector>

#include "../support/test_support.h"

namespace kinetrack {
namespace {

struct PlainBuffer {
  std::vector<double> inverse_depth;
  std::vector<uint32_t> primitive;
};

// Pixel (i, j) is sampled at the point (i, j); a centre on an edge is
// inside (as the rasterizer's coverage); the nearest surface wins and, of
// equal ones, the first triangle. Bodies must lie beyond the near plane.
PlainBuffer PlainRender(const Body &body, const RasterView &view) {
  const Intrinsics &k = view.intrinsics;
  PlainBuffer out;
  out.inverse_depth.assign(static_cast<size_t>(k.width) * k.height, 0.0);
  out.primitive.assign(out.inverse_depth.size(), 0u);
  const Eigen::Transform<double, 3, Eigen::Affine> geometry2camera =
      (view.world2camera_pose * body.body2world_pose() *
       body.options().geometry2body_pose)
          .cast<double>();
  const Mesh &mesh = body.mesh();
  std::vector<Eigen::Vector3d> screen;  // x, y, 1/z
  for (const Eigen::Vector3f &v : mesh.vertices) {
    const Eigen::Vector3d p = geometry2camera * v.cast<double>();
    EXPECT_GT(p.z(), view.z_min);
    screen.emplace_back(p.x() / p.z() * k.f_u + k.pp_x,
                        p.y() / p.z() * k.f_v + k.pp_y, 1.0 / p.z());
  }
  const Eigen::Vector3d camera_in_geometry =
      geometry2camera.inverse().translation();
  for (size_t index = 0; index < mesh.triangles.size(); ++index) {
    if (body.options().geometry_enable_culling &&
        !(mesh.face_normals[index].cast<double>().dot(camera_in_geometry) >
          mesh.face_offsets[index]))
      continue;
    const auto &triangle = mesh.triangles[index];
    const Eigen::Vector3d &a = screen[triangle[0]];
    const Eigen::Vector3d &b = screen[triangle[1]];
    const Eigen::Vector3d &c = screen[triangle[2]];
    const double area =
        (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0.0) continue;
    const int i_min = std::max(
        0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int i_max =
        std::min(k.width - 1,
                 static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int j_min = std::max(
        0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int j_max =
        std::min(k.height - 1,
                 static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int j = j_min; j <= j_max; ++j) {
      for (int i = i_min; i <= i_max; ++i) {
        // Barycentric weights of a, b, c (positive inside for either
        // winding once divided by the signed area).
        const double wa =
            ((b.x() - i) * (c.y() - j) - (b.y() - j) * (c.x() - i)) / area;
        const double wb =
            ((c.x() - i) * (a.y() - j) - (c.y() - j) * (a.x() - i)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
        const double w = wa * a.z() + wb * b.z() + wc * c.z();
        const size_t pixel = static_cast<size_t>(j) * k.width + i;
        if (w > out.inverse_depth[pixel] && w >= 1.0 / view.z_max) {
          out.inverse_depth[pixel] = w;
          out.primitive[pixel] =
              VisibilityBuffer::Encode(0, static_cast<int>(index));
        }
      }
    }
  }
  return out;
}

struct Agreement {
  int covered = 0;  // pixels the plain render covers
  int coverage_differs = 0;
  int depth_differs = 0;     // both cover, 1/z apart by more than 1e-4 of it
  int triangle_differs = 0;  // both cover at the same depth, other ids
};

Agreement Compare(const VisibilityBuffer &fast, const PlainBuffer &plain) {
  Agreement agreement;
  for (size_t p = 0; p < plain.primitive.size(); ++p) {
    const bool plain_covers = plain.primitive[p] != 0;
    const bool fast_covers = fast.primitive[p] != 0;
    agreement.covered += plain_covers;
    if (plain_covers != fast_covers) {
      ++agreement.coverage_differs;
      continue;
    }
    if (!plain_covers) continue;
    if (std::abs(fast.inverse_depth[p] - plain.inverse_depth[p]) >
        1e-4 * plain.inverse_depth[p])
      ++agreement.depth_differs;
    else if (fast.primitive[p] != plain.primitive[p])
      ++agreement.triangle_differs;
  }
  return agreement;
}

// Meshes of small triangles (the narrow rows, four set up at once), large
// ones (clipped spans) and a square larger than the image, at random poses
// that put part of the body outside the image, at a tracking camera's and a
// model view's size.
TEST(CpuRasterizer, AgreesWithAPlainDoublePrecisionRasterizer) {
  const auto backend = CreateCpuRasterBackend();
  std::mt19937 generator(5);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  const Intrinsics camera{600.0f, 610.0f, 319.5f, 239.5f, 640, 480};
  const Intrinsics model_view{1400.0f, 1400.0f, 499.5f, 499.5f, 1000, 1000};
  const auto square_path = testing::CreateTestDir() / "square.obj";
  testing::WriteTextFile(square_path,
                         "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                         "f 1 3 4\nf 1 2 3\n");
  Body::Options square_options;
  square_options.geometry_path = square_path;
  square_options.geometry_enable_culling = false;
  std::vector<std::unique_ptr<Body>> bodies;
  for (const char *name : {"toy_train", "kitchen_scale", "teddy_bear"})
    bodies.push_back(testing::ObjectBody(name));
  bodies.push_back(std::make_unique<Body>("square", square_options));
  Agreement total;
  for (const auto &body : bodies) {
    RendererGeometry geometry("geometry");
    geometry.AddBody(*body);
    for (const Intrinsics &intrinsics : {camera, model_view}) {
      for (int pose = 0; pose < 4; ++pose) {
        const float distance = body->name() == "square"
                                   ? 1.2f
                                   : 1.3f * body->maximum_body_diameter() *
                                         intrinsics.f_u / intrinsics.width;
        Transform3fA body2world = Transform3fA::Identity();
        const Eigen::Vector3f rotation =
            Eigen::Vector3f(uniform(generator), uniform(generator),
                            uniform(generator)) *
            (body->name() == "square" ? 0.6f : 3.0f);
        body2world.linear() = ExpSO3(rotation);
        body2world.translation() =
            Eigen::Vector3f(0.3f * uniform(generator),
                            0.3f * uniform(generator), 1.0f) *
            distance;
        body->set_body2world_pose(body2world);
        RasterView view;
        view.intrinsics = intrinsics;
        VisibilityBuffer buffer;
        backend->Render(geometry, view, &buffer);
        const Agreement agreement = Compare(buffer, PlainRender(*body, view));
        testing::Figure(
            "%-13s %4dx%-4d pose %d: %7d pixels, coverage %d, "
            "depth %d, triangle %d differ\n",
            body->name().c_str(), intrinsics.width, intrinsics.height, pose,
            agreement.covered, agreement.coverage_differs,
            agreement.depth_differs, agreement.triangle_differs);
        EXPECT_GT(agreement.covered, 2000) << body->name() << " pose " << pose;
        // Only pixel centres within rounding of an edge may differ (a bound
        // set before measuring: 1 in 5000, plus two; measured: none).
        EXPECT_LE(agreement.coverage_differs, 2 + agreement.covered / 5000)
            << body->name() << " pose " << pose;
        EXPECT_EQ(agreement.depth_differs, 0)
            << body->name() << " pose " << pose;
        total.covered += agreement.covered;
        total.coverage_differs += agreement.coverage_differs;
        total.triangle_differs += agreement.triangle_differs;
      }
    }
  }
  // Other triangles at the same depth: pixel centres on a shared edge (a
  // bound set before measuring: 1 in 1000; measured: 10 of 7.8 million).
  EXPECT_LE(total.triangle_differs, total.covered / 1000);
}

}  // namespace
}  // namespace kinetrack
