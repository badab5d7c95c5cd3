// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>
#include <kinetrack/render/renderer.h>
#include <sys/stat.h>

#include <fstream>
#include <random>
#include <thread>

#include "../../src/model/model_internal.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;

// Small models keep the tests fast: 42 views at 400x400.
ModelOptions SmallOptions(const fs::path &model_path = {}) {
  ModelOptions options;
  options.model_path = model_path;
  options.n_divides = 1;
  options.image_size = 400;
  options.n_points = 100;
  options.sphere_radius = 0.6f;
  return options;
}

// The interleaved scan against the plain one: the first view of the
// largest dot product, also where views repeat (ties) and for view counts
// that are not multiples of four.
TEST(ClosestView, FindsTheFirstBestViewAsAPlainScanDoes) {
  std::mt19937 random(17);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  auto unit = [&] {
    return Eigen::Vector3f(normal(random), normal(random), normal(random))
        .normalized();
  };
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<Eigen::Vector3f> directions(1 + trial % 37);
    for (auto &d : directions) d = unit();
    // Repeats: the same best view at several indices.
    if (trial % 3 == 0)
      for (size_t i = 1; i < directions.size(); i += 2)
        directions[i] = directions[(i * 7) % i];
    const Eigen::Vector3f query =
        trial % 5 == 0 ? directions[trial % directions.size()] : unit();
    int plain = 0;
    float plain_dot = -2.0f;
    for (size_t i = 0; i < directions.size(); ++i) {
      const float dot = directions[i].x() * query.x() +
                        directions[i].y() * query.y() +
                        directions[i].z() * query.z();
      if (dot > plain_dot) {
        plain_dot = dot;
        plain = static_cast<int>(i);
      }
    }
    ASSERT_EQ(ClosestView(directions, query), plain) << "trial " << trial;
  }
}

// The binned lookup the models use gives the plain scan's view: at random
// directions, at the views themselves and a hair beside them (where two
// views are nearly as close), on the cube's cell borders, for every sphere
// a model can have and for directions that are not unit vectors; with
// hysteresis as well.
TEST(ViewDirectionIndex, FindsTheViewAPlainScanFinds) {
  std::mt19937 random(29);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  for (int n_divides = 0; n_divides <= 4; ++n_divides) {
    const std::vector<Eigen::Vector3f> directions = GeodesicPoints(n_divides);
    const ViewDirectionIndex index(directions);
    std::vector<Eigen::Vector3f> queries;
    for (int i = 0; i < 20000; ++i)
      queries.emplace_back(normal(random), normal(random), normal(random));
    for (const Eigen::Vector3f &view : directions) {
      queries.push_back(view);
      queries.push_back(3.0f * view);
      for (int k = 0; k < 4; ++k)
        queries.push_back(view + 1e-3f * Eigen::Vector3f(normal(random),
                                                         normal(random),
                                                         normal(random)));
    }
    // Midpoints between neighbouring views: ties up to rounding.
    for (size_t i = 0; i + 1 < directions.size(); i += 3)
      queries.push_back(directions[i] + directions[i + 1]);
    // Cell borders and cube edges and corners.
    const int n = ViewDirectionIndex::kCellsPerSide;
    for (int i = 0; i <= n; ++i) {
      const float border = -1.0f + 2.0f * i / n;
      queries.emplace_back(1.0f, border, uniform(random));
      queries.emplace_back(uniform(random), -1.0f, border);
      queries.emplace_back(border, border, 1.0f);
      queries.emplace_back(-1.0f, border, -1.0f);
    }
    int n_hysteresis_kept = 0;
    for (const Eigen::Vector3f &query : queries) {
      const int plain = ClosestView(directions, query);
      ASSERT_EQ(index.Closest(query), plain)
          << "n_divides " << n_divides << " query " << query.transpose();
      const int previous = static_cast<int>(random() % directions.size());
      const float margin = ViewHysteresisMargin(directions.size());
      const int kept = ClosestView(directions, query, previous, margin);
      ASSERT_EQ(index.Closest(query, previous, margin), kept);
      n_hysteresis_kept += kept == previous && previous != plain;
    }
    if (n_divides == 4) EXPECT_GT(n_hysteresis_kept, 0);
  }
  // Without a usable direction, the plain answer too.
  const ViewDirectionIndex index(GeodesicPoints(2));
  EXPECT_EQ(index.Closest(Eigen::Vector3f::Zero()),
            ClosestView(GeodesicPoints(2), Eigen::Vector3f::Zero()));
}

TEST(Geodesic, PointCountsAndLookup) {
  EXPECT_EQ(GeodesicPoints(0).size(), 12u);
  EXPECT_EQ(GeodesicPoints(1).size(), 42u);
  EXPECT_EQ(GeodesicPoints(4).size(), 2562u);
  for (const auto &p : GeodesicPoints(2)) EXPECT_NEAR(p.norm(), 1.0f, 1e-5f);
  const auto poses = GeodesicCamera2BodyPoses(2, 0.8f);
  std::vector<Eigen::Vector3f> directions;
  for (const auto &pose : poses)
    directions.push_back(pose.translation().normalized());
  std::mt19937 generator(3);
  std::uniform_real_distribution<float> angle(-kPi, kPi);
  for (size_t i = 0; i < poses.size(); ++i) {
    // The camera looks at the body origin.
    EXPECT_LT((poses[i].linear().col(2) + directions[i]).norm(), 1e-5f);
    EXPECT_TRUE(IsRigid(poses[i].matrix()));
    // Any rotation about the viewing axis and distance finds the same view.
    Transform3fA camera2body = poses[i];
    camera2body.rotate(
        Eigen::AngleAxisf(angle(generator), Eigen::Vector3f::UnitZ()));
    camera2body.translation() *= 1.7f;
    EXPECT_EQ(ClosestView(directions, ViewDirection(camera2body.inverse())),
              static_cast<int>(i));
  }
}

// The view lookup with hysteresis keeps the previous view while it is
// within the margin of the closest, and switches beyond it.
TEST(ViewLookup, HysteresisKeepsThePreviousViewNearABorder) {
  const std::vector<Eigen::Vector3f> directions = GeodesicPoints(3);
  const float margin = ViewHysteresisMargin(directions.size());
  // Mean neighbour angle of 642 views: sqrt(4 pi / 642) = 8.0 deg.
  EXPECT_NEAR(margin * 180.0f / kPi, 0.3f * 8.02f, 0.05f);
  // Walk from view a towards its nearest neighbour b along the great circle.
  const int a = 0;
  int b = -1;
  float best = -2.0f;
  for (size_t i = 1; i < directions.size(); ++i)
    if (directions[i].dot(directions[a]) > best) {
      best = directions[i].dot(directions[a]);
      b = static_cast<int>(i);
    }
  const float spacing = std::acos(best);
  const Eigen::Vector3f axis =
      directions[a].cross(directions[b]).normalized();
  auto at = [&](float angle) {
    return (Eigen::AngleAxisf(angle, axis) * directions[a]).eval();
  };
  // Just past the midpoint, b is closest; a is kept while within the margin.
  const Eigen::Vector3f past_middle = at(0.5f * spacing + 0.2f * margin);
  EXPECT_EQ(ClosestView(directions, past_middle), b);
  EXPECT_EQ(ClosestView(directions, past_middle, a, margin), a);
  EXPECT_EQ(ClosestView(directions, past_middle, -1, margin), b);
  // Beyond half the margin past the midpoint (a is then `margin` farther
  // than b along this circle), b is taken.
  const Eigen::Vector3f beyond = at(0.5f * spacing + 0.6f * margin);
  EXPECT_EQ(ClosestView(directions, beyond, a, margin), b);
  // Once switched, b is kept on the way back to the midpoint.
  EXPECT_EQ(ClosestView(directions, at(0.5f * spacing - 0.2f * margin), b,
                        margin),
            b);
}

// Offset i holds the nearest surface within (i + 1) strides of a point; a
// radius picks the nearest i, as M3T rounds (0.01 / 0.002 is 4.9999995 in
// float: truncation read the 8 mm offset for a 10 mm radius).
TEST(RegionModel, DepthOffsetRadiusIsRoundedToTheNearestStride) {
  auto body = testing::ObjectBody("milk_carton");
  ModelOptions options = SmallOptions();
  options.max_radius_depth_offset = 0.05f;
  options.stride_depth_offset = 0.002f;
  RegionModel model("region", *body, options);
  const int n = model.n_depth_offsets();
  ASSERT_EQ(n, 26);
  int n_checked = 0;
  for (const RegionModel::View &view : model.views()) {
    auto stored = [&](int point, int i) {
      return model.depth_offset_quantum() *
             view.depth_offsets[static_cast<size_t>(point) * n + i];
    };
    for (int point = 0; point < static_cast<int>(view.data_points.size());
         ++point) {
      // The nearest surface within a larger disc can only be nearer.
      for (int i = 1; i < n; ++i)
        ASSERT_GE(stored(point, i), stored(point, i - 1));
      EXPECT_EQ(model.DepthOffset(view, point, 1.0f), stored(point, n - 1));
      // Points where the offsets of 8, 10 and 12 mm differ tell rounding
      // from truncation.
      if (stored(point, 4) == stored(point, 5) ||
          stored(point, 5) == stored(point, 6))
        continue;
      ++n_checked;
      EXPECT_EQ(model.DepthOffset(view, point, 0.01f), stored(point, 5));
      EXPECT_EQ(model.DepthOffset(view, point, 0.0109f), stored(point, 5));
      EXPECT_EQ(model.DepthOffset(view, point, 0.0111f), stored(point, 6));
    }
  }
  EXPECT_GT(n_checked, 10);
}

TEST(ModelRounding, RoundHalfAwayFromZeroIsStdLround) {
  std::mt19937 generator(3);
  std::uniform_real_distribution<float> value(-3000.0f, 3000.0f);
  std::vector<float> values = {0.0f,
                               -0.0f,
                               0.5f,
                               -0.5f,
                               1.5f,
                               -1.5f,
                               0.49999997f,
                               -0.49999997f,
                               2047.5f,
                               -2047.5f,
                               std::nextafter(0.5f, 1.0f),
                               std::nextafter(-0.5f, -1.0f)};
  for (int i = 0; i < 100000; ++i) values.push_back(value(generator));
  for (int i = -4000; i <= 4000; ++i) values.push_back(0.5f * i);
  for (const float x : values)
    ASSERT_EQ(internal::RoundHalfAwayFromZero(x), std::lround(x)) << x;
}

// The walk over only the samples that can count (inside the drawn
// rectangle and the disc) gives the offsets of every sample of the square
// grid, exactly: at random surface pixels of a non-convex and a thin body,
// and at pixels whose grid reaches past the image.
TEST(DepthOffsets, TheClippedWalkGivesThePlainGridsOffsets) {
  for (const std::string name : {"teddy_bear", "tv_remote"}) {
    auto body = testing::ObjectBody(name);
    ModelOptions options = SmallOptions();
    options.image_size = 600;
    options.max_radius_depth_offset = 0.05f;
    options.stride_depth_offset = 0.002f;
    const internal::ModelCamera camera =
        internal::ComputeModelCamera(options, *body, {});
    internal::ViewRenderer renderer({{body.get(), internal::kLabelMain}},
                                    camera);
    std::mt19937 generator(5);
    int n_compared = 0, n_nonzero = 0;
    for (const Transform3fA &pose :
         GeodesicCamera2BodyPoses(1, options.sphere_radius)) {
      renderer.Render(pose);
      std::vector<std::pair<int, int>> surface;
      for (int v = 0; v < renderer.size(); ++v)
        for (int u = 0; u < renderer.size(); ++u)
          if (renderer.Depth(u, v) > 0.0f) surface.emplace_back(u, v);
      ASSERT_FALSE(surface.empty());
      std::uniform_int_distribution<size_t> pick(0, surface.size() - 1);
      for (int i = 0; i < 20; ++i) {
        const auto [u, v] = surface[pick(generator)];
        // Odd strides in pixels too, not only the view's own.
        const float pixel_to_meter =
            renderer.Depth(u, v) / camera.intrinsics.f_u * (1.0f + 0.37f * i);
        float fast[64], plain[64];
        internal::ComputeDepthOffsets(renderer, u, v, pixel_to_meter, options,
                                      fast);
        internal::ComputeDepthOffsetsPlain(renderer, u, v, pixel_to_meter,
                                           options, plain);
        for (int k = 0; k < options.n_depth_offsets(); ++k) {
          ASSERT_EQ(fast[k], plain[k]) << name << " pixel " << u << ", " << v;
          n_nonzero += plain[k] > 0.0f;
        }
        ++n_compared;
      }
    }
    EXPECT_EQ(n_compared, 42 * 20);
    // The comparison means something: many offsets see nearer surface.
    EXPECT_GT(n_nonzero, 1000) << name;
  }
}

TEST(RegionModel, ContourPointsLieOnSilhouetteBoundaryWithOutwardNormals) {
  auto body = testing::ObjectBody("milk_carton");
  RegionModel model("region", *body, SmallOptions());
  EXPECT_EQ(model.source(), ModelSource::kGenerated);
  ASSERT_EQ(model.views().size(), 42u);
  RendererGeometry geometry("g");
  geometry.AddBody(*body);
  body->set_body2world_pose(Transform3fA::Identity());
  const Intrinsics &k = model.view_intrinsics();
  FullSilhouetteRenderer renderer("check", geometry, k,
                                  Transform3fA::Identity());
  const auto poses = GeodesicCamera2BodyPoses(1, 0.6f);
  int n_points = 0, n_on_boundary = 0, n_outward = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const RegionModel::View view = model.view(static_cast<int>(i));
    EXPECT_GT(view.contour_length, 0.1f);
    EXPECT_EQ(view.data_points.size(), 100u);
    EXPECT_EQ(model.ClosestViewIndex(poses[i].inverse()), static_cast<int>(i));
    renderer.set_camera2world_pose(poses[i]);
    renderer.StartRendering();
    const cv::Mat &silhouette = renderer.silhouette_image();
    auto inside = [&](const Eigen::Vector2f &p) {
      const int u = static_cast<int>(std::lround(p.x())),
                v = static_cast<int>(std::lround(p.y()));
      return u >= 0 && v >= 0 && u < k.width && v < k.height &&
             silhouette.at<uint8_t>(v, u) != 0;
    };
    const Transform3fA body2camera = poses[i].inverse();
    for (const auto &point : view.data_points) {
      ++n_points;
      const Eigen::Vector3f center = body2camera * point.center_f_body;
      const Eigen::Vector2f pixel = k.Project(center);
      // On the boundary: both body and background lie within one pixel.
      bool background_near = false, body_near = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const bool in = inside(pixel + Eigen::Vector2f(du, dv));
          background_near |= !in;
          body_near |= in;
        }
      n_on_boundary += body_near && background_near;
      // The normal is perpendicular to the view and points outwards.
      const Eigen::Vector3f normal = body2camera.linear() * point.normal_f_body;
      EXPECT_NEAR(normal.norm(), 1.0f, 1e-4f);
      EXPECT_NEAR(normal.z(), 0.0f, 1e-4f);
      const Eigen::Vector2f n2(normal.x(), normal.y());
      n_outward += !inside(pixel + 3.0f * n2.normalized()) &&
                   inside(pixel - 3.0f * n2.normalized());
      EXPECT_GT(point.foreground_distance, 0.0f);
      EXPECT_GT(point.background_distance, 0.0f);
    }
  }
  EXPECT_GE(n_on_boundary, 0.99 * n_points)
      << n_on_boundary << " of " << n_points;
  EXPECT_GE(n_outward, 0.97 * n_points) << n_outward << " of " << n_points;
}

// A UV sphere of `radius` (counterclockwise faces seen from outside).
void WriteSphereObj(const fs::path &path, float radius, int n_segments,
                    int n_rings) {
  std::string text;
  for (int r = 1; r < n_rings; ++r) {
    const double theta = M_PI * r / n_rings;
    for (int s = 0; s < n_segments; ++s) {
      const double phi = 2.0 * M_PI * s / n_segments;
      text += "v " + std::to_string(radius * std::sin(theta) * std::cos(phi)) +
              " " + std::to_string(radius * std::sin(theta) * std::sin(phi)) +
              " " + std::to_string(radius * std::cos(theta)) + "\n";
    }
  }
  const int top = (n_rings - 1) * n_segments + 1, bottom = top + 1;
  text += "v 0 0 " + std::to_string(radius) + "\nv 0 0 " +
          std::to_string(-radius) + "\n";
  auto vertex = [&](int ring, int segment) {  // ring 1 .. n_rings - 1
    return (ring - 1) * n_segments + (segment % n_segments) + 1;
  };
  auto face = [&](int a, int b, int c) {
    text += "f " + std::to_string(a) + " " + std::to_string(b) + " " +
            std::to_string(c) + "\n";
  };
  for (int s = 0; s < n_segments; ++s) {
    face(top, vertex(1, s), vertex(1, s + 1));
    face(bottom, vertex(n_rings - 1, s + 1), vertex(n_rings - 1, s));
    for (int r = 1; r + 1 < n_rings; ++r) {
      face(vertex(r, s), vertex(r + 1, s), vertex(r + 1, s + 1));
      face(vertex(r, s), vertex(r + 1, s + 1), vertex(r, s + 1));
    }
  }
  testing::WriteTextFile(path, text);
}

// A sphere's silhouette is a circle about its centre's image, so every
// contour point's true normal is known. kinetrack's normal chord (6 contour
// pixels on each side) at its 1000-pixel views gives better normals than
// M3T's 3, there and at M3T's 2000 pixels (figures in docs/eval.md).
TEST(RegionModel, ContourNormalsOfASphereMatchTheCircle) {
  const fs::path dir = testing::CreateTestDir();
  WriteSphereObj(dir / "sphere.obj", 0.05f, 256, 128);
  Body::Options body_options;
  body_options.geometry_path = dir / "sphere.obj";
  Body body("sphere", body_options);
  // M3T's 3 at 1000 pixels, kinetrack's 6 there, and M3T's 3 at its 2000.
  double mean_error_deg[3] = {0.0, 0.0, 0.0};
  const int radii[3] = {3, 6, 3};
  const int sizes[3] = {0, 0, 2000};
  for (int r = 0; r < 3; ++r) {
    ModelOptions options = SmallOptions();
    options.image_size = sizes[r];  // 0: kinetrack's 1000
    options.contour_normal_radius = radii[r];
    RegionModel model("region", body, options);
    ASSERT_EQ(model.view_intrinsics().width, sizes[r] == 0 ? 1000 : sizes[r]);
    const auto poses = GeodesicCamera2BodyPoses(1, options.sphere_radius);
    double sum = 0.0, largest = 0.0;
    int n = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      const Transform3fA body2camera = poses[i].inverse();
      const Eigen::Vector2f center =
          model.view_intrinsics().Project(body2camera.translation());
      for (const auto &point : model.view(static_cast<int>(i)).data_points) {
        const Eigen::Vector2f pixel =
            model.view_intrinsics().Project(body2camera * point.center_f_body);
        const Eigen::Vector3f normal =
            body2camera.linear() * point.normal_f_body;
        const Eigen::Vector2f truth = (pixel - center).normalized();
        const double error =
            std::acos(std::clamp(
                static_cast<double>(truth.dot(
                    Eigen::Vector2f(normal.x(), normal.y()).normalized())),
                -1.0, 1.0)) *
            180.0 / M_PI;
        sum += error;
        largest = std::max(largest, error);
        ++n;
      }
    }
    ASSERT_GT(n, 1000);
    mean_error_deg[r] = sum / n;
    testing::Figure(
        "contour_normal_radius %d at %d px: mean normal error %.2f deg, "
        "largest %.2f deg (%d points)",
        radii[r], model.view_intrinsics().width, mean_error_deg[r], largest, n);
  }
  // The chord's direction is quantised to about atan(1 / (2 r)) on a pixel
  // grid, so doubling r should about halve the error (ratio 0.5); 0.75
  // leaves room for the facets and the contour's own steps. With r = 6
  // that step is 4.8 deg, whose mean error (a quarter step) is 1.2 deg, plus
  // the 256-segment sphere's facets (at most 0.7 deg): below 2 deg.
  EXPECT_LT(mean_error_deg[1], 0.75 * mean_error_deg[0]);
  EXPECT_LT(mean_error_deg[1], 0.75 * mean_error_deg[2]);
  EXPECT_LT(mean_error_deg[1], 2.0);
}

TEST(RegionModel, LineDistancesMatchBoxGeometry) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.2f, 0.1f, 0.1f);
  Body::Options body_options;
  body_options.geometry_path = dir / "box.obj";
  Body box("box", body_options);
  RegionModel model("region", box, SmallOptions());
  // The view looking along -z (camera on +z): the box shows its 0.2 x 0.1
  // face; a contour point on a long edge sees 0.1 m of box inwards
  // (scaled by the perspective of that edge's depth) and nothing outwards.
  const auto poses = GeodesicCamera2BodyPoses(1, 0.6f);
  int checked = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (poses[i].translation().normalized().z() < 0.999f) continue;
    for (const auto &point : model.view(static_cast<int>(i)).data_points) {
      if (std::abs(point.normal_f_body.y()) < 0.99f)
        continue;  // long edges only
      EXPECT_NEAR(point.foreground_distance, 0.1f, 0.01f);
      EXPECT_EQ(point.background_distance, std::numeric_limits<float>::max());
      ++checked;
    }
  }
  EXPECT_GT(checked, 10);
}

double PointTriangleDistance(const Eigen::Vector3f &p, const Eigen::Vector3f &a,
                             const Eigen::Vector3f &b,
                             const Eigen::Vector3f &c) {
  // Distance to the plane if the projection is inside, else to the edges.
  const Eigen::Vector3d P = p.cast<double>(), A = a.cast<double>(),
                        B = b.cast<double>(), C = c.cast<double>();
  const Eigen::Vector3d n = (B - A).cross(C - A);
  if (n.norm() < 1e-15) return 1e9;
  const Eigen::Vector3d nn = n.normalized();
  const Eigen::Vector3d q = P - nn.dot(P - A) * nn;
  const bool inside = (B - A).cross(q - A).dot(n) >= 0 &&
                      (C - B).cross(q - B).dot(n) >= 0 &&
                      (A - C).cross(q - C).dot(n) >= 0;
  if (inside) return std::abs(nn.dot(P - A));
  auto segment = [&](const Eigen::Vector3d &x, const Eigen::Vector3d &y) {
    const double t =
        std::clamp((P - x).dot(y - x) / (y - x).squaredNorm(), 0.0, 1.0);
    return (P - (x + t * (y - x))).norm();
  };
  return std::min({segment(A, B), segment(B, C), segment(C, A)});
}

TEST(DepthModel, SurfacePointsLieOnMeshWithMatchingNormals) {
  auto body = testing::ObjectBody("old_jar");
  DepthModel model("depth", *body, SmallOptions());
  const Mesh &mesh = body->mesh();
  int n_points = 0, n_close = 0, n_normal_ok = 0;
  for (size_t v = 0; v < model.views().size(); v += 3) {
    const auto view = model.view(static_cast<int>(v));
    EXPECT_GT(view.surface_area, 0.01f);
    for (size_t p = 0; p < view.data_points.size(); p += 4) {
      const auto &point = view.data_points[p];
      double best = 1e9;
      int best_triangle = -1;
      for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto &tri = mesh.triangles[t];
        const double d =
            PointTriangleDistance(point.center_f_body, mesh.vertices[tri[0]],
                                  mesh.vertices[tri[1]], mesh.vertices[tri[2]]);
        if (d < best) {
          best = d;
          best_triangle = static_cast<int>(t);
        }
      }
      ++n_points;
      n_close += best < 0.0005;
      n_normal_ok +=
          std::abs(point.normal_f_body.dot(mesh.face_normals[best_triangle])) >
          0.99f;
      // The normal faces the camera of its view.
      EXPECT_GT(point.normal_f_body.dot(view.orientation * 0.6f -
                                        point.center_f_body),
                0.0f);
    }
  }
  EXPECT_GT(n_points, 300);
  EXPECT_GE(n_close, 0.99 * n_points);
  EXPECT_GE(n_normal_ok, 0.95 * n_points);
}

template <typename Model>
void ExpectSameViews(const Model &a, const Model &b) {
  ASSERT_EQ(a.views().size(), b.views().size());
  for (size_t i = 0; i < a.views().size(); ++i) {
    const auto x = a.view(static_cast<int>(i));
    const auto y = b.view(static_cast<int>(i));
    ASSERT_EQ(x.data_points.size(), y.data_points.size());
    EXPECT_EQ(x.orientation, y.orientation);
    EXPECT_EQ(x.depth_offsets, y.depth_offsets);
    for (size_t j = 0; j < x.data_points.size(); ++j) {
      EXPECT_EQ(x.data_points[j].center_f_body, y.data_points[j].center_f_body);
      EXPECT_EQ(x.data_points[j].normal_f_body, y.data_points[j].normal_f_body);
    }
  }
}

TEST(ModelCache, RoundTripIsBitIdenticalAndDeterministic) {
  const fs::path dir = testing::CreateTestDir();
  auto body = testing::ObjectBody("wood_toy");
  RegionModel generated("region", *body, SmallOptions(dir / "region.bin"));
  ASSERT_TRUE(fs::exists(dir / "region.bin"));
  const std::string bytes = ReadFileToString(dir / "region.bin");
  RegionModel loaded("region", *body, SmallOptions(dir / "region.bin"));
  EXPECT_EQ(generated.source(), ModelSource::kGenerated);
  EXPECT_EQ(loaded.source(), ModelSource::kLoadedFromCache);
  ExpectSameViews(generated, loaded);
  EXPECT_EQ(ReadFileToString(dir / "region.bin"),
            bytes);  // loading never rewrites
  // A second generation (fixed seed, any thread schedule) is identical.
  RegionModel again("region", *body, SmallOptions());
  ExpectSameViews(generated, again);
  for (size_t v = 0; v < generated.views().size(); ++v)
    for (size_t j = 0; j < generated.views()[v].data_points.size(); ++j)
      EXPECT_EQ(generated.views()[v].data_points[j].foreground_distance,
                again.views()[v].data_points[j].foreground_distance);

  DepthModel depth("depth", *body, SmallOptions(dir / "depth.bin"));
  DepthModel depth_loaded("depth", *body, SmallOptions(dir / "depth.bin"));
  EXPECT_EQ(depth_loaded.source(), ModelSource::kLoadedFromCache);
  ExpectSameViews(depth, depth_loaded);
}

// Two trackers (threads here; Dask worker processes in practice) that need
// the same missing cache: one generates it, the other waits and loads it.
TEST(ModelCache, ConcurrentUsersGenerateOneCacheOnce) {
  const fs::path dir = testing::CreateTestDir();
  auto body = testing::ObjectBody("wood_toy");
  std::unique_ptr<RegionModel> models[2];
  std::thread threads[2];
  for (int i = 0; i < 2; ++i)
    threads[i] = std::thread([&, i] {
      models[i] = std::make_unique<RegionModel>("region", *body,
                                                SmallOptions(dir / "region.bin"));
    });
  for (std::thread &thread : threads) thread.join();
  const int n_generated = (models[0]->source() == ModelSource::kGenerated) +
                          (models[1]->source() == ModelSource::kGenerated);
  EXPECT_EQ(n_generated, 1);
  EXPECT_TRUE(models[0]->source() == ModelSource::kLoadedFromCache ||
              models[1]->source() == ModelSource::kLoadedFromCache);
  ExpectSameViews(*models[0], *models[1]);
}

// A model_path that names a FIFO (or a device) is an error, not a cache to
// read (it would block) or to replace by a regenerated one.
// Without a model_path nothing is written, not even a lock file in the
// working directory (".lock" appeared there before).
TEST(ModelCache, NoModelPathWritesNoFile) {
  const fs::path dir = testing::CreateTestDir();
  auto body = testing::ObjectBody("milk_carton");
  const fs::path before = fs::current_path();
  fs::current_path(dir);
  {
    const RegionModel model("region", *body, SmallOptions());
    EXPECT_EQ(model.source(), ModelSource::kGenerated);
  }
  fs::current_path(before);
  EXPECT_TRUE(fs::is_empty(dir)) << fs::directory_iterator(dir)->path();
}

TEST(ModelCache, AModelPathThatIsNotAFileIsAnError) {
  const fs::path dir = testing::CreateTestDir();
  auto body = testing::ObjectBody("wood_toy");
  ASSERT_EQ(::mkfifo((dir / "region.bin").c_str(), 0600), 0);
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { RegionModel model("region", *body, SmallOptions(dir / "region.bin")); },
      {"region.bin", "FIFO (named pipe)", "model_path"}));
  EXPECT_EQ(fs::status(dir / "region.bin").type(), fs::file_type::fifo);
}

TEST(ModelCache, RebuildsOnChangedMeshScaleOrParameter) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.08f, 0.06f);
  Body::Options body_options;
  body_options.geometry_path = dir / "box.obj";
  auto body = std::make_unique<Body>("box", body_options);
  const fs::path cache = dir / "box.bin";
  EXPECT_EQ(DepthModel("d", *body, SmallOptions(cache)).source(),
            ModelSource::kGenerated);
  EXPECT_EQ(DepthModel("d", *body, SmallOptions(cache)).source(),
            ModelSource::kLoadedFromCache);
  // Another parameter.
  ModelOptions more_points = SmallOptions(cache);
  more_points.n_points = 120;
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kGenerated);
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kLoadedFromCache);
  // Another scale.
  body_options.geometry_unit_in_meter = 1.2f;
  body = std::make_unique<Body>("box", body_options);
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kGenerated);
  // Another mesh in the same file.
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.08f, 0.07f);
  body = std::make_unique<Body>("box", body_options);
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kGenerated);
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kLoadedFromCache);
  // Another geometry2body_pose.
  body_options.geometry2body_pose.translation().x() = 0.01f;
  body = std::make_unique<Body>("box", body_options);
  EXPECT_EQ(DepthModel("d", *body, more_points).source(),
            ModelSource::kGenerated);
}

TEST(ModelCache, CorruptTruncatedAndForeignFilesAreHandled) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.08f, 0.06f);
  Body::Options body_options;
  body_options.geometry_path = dir / "box.obj";
  Body body("box", body_options);
  const fs::path cache = dir / "box.bin";
  RegionModel("r", body, SmallOptions(cache));
  const std::string good = ReadFileToString(cache);
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, const std::string &m) {
    if (level >= LogLevel::kWarning) warnings.push_back(m);
  });
  // Truncated.
  WriteFileAtomically(cache, good.substr(0, good.size() / 2));
  EXPECT_EQ(RegionModel("r", body, SmallOptions(cache)).source(),
            ModelSource::kGenerated);
  EXPECT_EQ(ReadFileToString(cache), good);  // rewritten whole
  // A flipped byte in the payload.
  std::string corrupt = good;
  corrupt[corrupt.size() - 10] ^= 0x5a;
  WriteFileAtomically(cache, corrupt);
  EXPECT_EQ(RegionModel("r", body, SmallOptions(cache)).source(),
            ModelSource::kGenerated);
  ResetLogSink();
  ASSERT_GE(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("truncated"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("corrupt"), std::string::npos) << warnings[1];
  // A file that is not ours (an M3T cache, a mesh...) is never overwritten.
  const std::string foreign = "r\x01\x00\x00\x00 M3T model data";
  WriteFileAtomically(dir / "m3t.bin", foreign);
  RegionModel model("r", body, SmallOptions(dir / "m3t.bin"));
  EXPECT_EQ(ReadFileToString(dir / "m3t.bin"), foreign);
  EXPECT_EQ(model.cache_file(), dir / "m3t.kinetrack.bin");
  EXPECT_TRUE(fs::exists(dir / "m3t.kinetrack.bin"));
  EXPECT_EQ(RegionModel("r", body, SmallOptions(dir / "m3t.bin")).source(),
            ModelSource::kLoadedFromCache);
  // Only the cache files exist besides the mesh: no temporaries left behind.
  for (const auto &entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
        << entry.path();
}

TEST(RegionModel, FixedBodiesHideContourWhereTheyAreInFront) {
  const fs::path dir = testing::CreateTestDir();
  // A long body with a larger cap in front of its +x end (same frame).
  testing::WriteBoxObj(dir / "shaft.obj", 0.16f, 0.03f, 0.03f);
  testing::WriteTextFile(dir / "cap.obj", [] {
    std::string text;
    const float x0 = 0.05f, x1 = 0.09f, h = 0.03f;
    const float corners[8][3] = {{x0, -h, -h}, {x1, -h, -h}, {x1, h, -h},
                                 {x0, h, -h},  {x0, -h, h},  {x1, -h, h},
                                 {x1, h, h},   {x0, h, h}};
    for (const auto &c : corners)
      text += "v " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " +
              std::to_string(c[2]) + "\n";
    return text +
           "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  }());
  Body::Options options;
  options.geometry_path = dir / "shaft.obj";
  Body shaft("shaft", options);
  options.geometry_path = dir / "cap.obj";
  Body cap("cap", options);
  RegionModel::RelatedBodies related;
  related.fixed_bodies = {&cap};
  RegionModel model("region", shaft, SmallOptions(), related);
  RegionModel alone("alone", shaft, SmallOptions());
  // Inside the cap, no contour point survives (the cap hides it); without
  // the cap, the shaft's end has contour points there.
  auto in_cap = [](const Eigen::Vector3f &p) {
    return p.x() > 0.052f && std::abs(p.y()) < 0.029f &&
           std::abs(p.z()) < 0.029f;
  };
  int with_cap = 0, without_cap = 0;
  for (const auto &view : model.views())
    for (const auto &p : view.data_points) with_cap += in_cap(p.center_f_body);
  for (const auto &view : alone.views())
    for (const auto &p : view.data_points)
      without_cap += in_cap(p.center_f_body);
  EXPECT_EQ(with_cap, 0);
  EXPECT_GT(without_cap, 50);
}

TEST(ModelOptions, BadParametersAreClearErrors) {
  const fs::path dir = testing::CreateTestDir();
  testing::WriteBoxObj(dir / "box.obj", 0.1f, 0.1f, 0.1f);
  Body::Options body_options;
  body_options.geometry_path = dir / "box.obj";
  Body body("box", body_options);
  ModelOptions options = SmallOptions();
  options.sphere_radius = 0.05f;
  EXPECT_TRUE(ThrowsErrorContaining([&] { RegionModel("r", body, options); },
                                    {"sphere_radius", "too small"}));
  options = SmallOptions();
  options.n_divides = 9;
  EXPECT_TRUE(ThrowsErrorContaining([&] { DepthModel("d", body, options); },
                                    {"n_divides", "0..6"}));
  options = SmallOptions();
  options.stride_depth_offset = 0.0001f;
  EXPECT_TRUE(ThrowsErrorContaining([&] { DepthModel("d", body, options); },
                                    {"max_radius_depth_offset"}));
  testing::WriteTextFile(dir / "model.yaml", "n_divide: 2\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { RegionModel::FromMetafile("m", dir / "model.yaml", body); },
      {"model.yaml", "did you mean 'n_divides'"}));
  testing::WriteTextFile(dir / "infer.yaml",
                         "model_path: INFER_FROM_NAME\nn_divides: "
                         "0\nimage_size: 200\nn_points: 20\n");
  auto model =
      DepthModel::FromMetafile("infer_model", dir / "infer.yaml", body);
  EXPECT_EQ(model->cache_file(), dir / "infer_model.bin");
  EXPECT_TRUE(fs::exists(dir / "infer_model.bin"));
  std::vector<std::pair<int, int>> progress;
  options = SmallOptions();
  DepthModel with_progress("p", body, options, {}, [&](int done, int total) {
    progress.emplace_back(done, total);
  });
  ASSERT_EQ(progress.size(), 42u);
  EXPECT_EQ(progress.back(), std::make_pair(42, 42));
}

}  // namespace
}  // namespace kinetrack
