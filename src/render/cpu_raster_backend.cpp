// SPDX-License-Identifier: MIT
// A z-buffer rasterizer that writes inverse depth and primitive ids.
//
// Pixel (i, j) is sampled at its centre, the continuous point (i, j) (OpenCV
// convention). Inverse depth is linear in screen space, so interpolating it
// with screen-space barycentrics gives the exact depth of a planar triangle.
// Coverage is inclusive (a pixel centre on an edge belongs to both triangles
// sharing it), so meshes render without cracks; the z-test resolves doubles.
#include <kinetrack/render/raster.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace kinetrack {
namespace {

struct ScreenVertex {
  float x, y, w;  // pixel coordinates and 1/z
};

// What the rows of a triangle need, for up to four triangles (lane l holds
// triangle l; SetUpTriangle fills one lane, SetUpFourTriangles all four).
struct TriangleSetups {
  alignas(16) int i_min[4], i_max[4], j_min[4], j_max[4];  // pixel box
  alignas(16) float s_x[3][4], s_y[3][4];                  // start of edge k
  alignas(16) float ax[3][4], ay[3][4];  // d e_k / dx, d e_k / dy
  alignas(16) float w_coeff[3][4];       // vertex k's 1/z over the area
  alignas(16) float w_dx[4];             // d (1/z) / dx
};

class CpuRasterBackend final : public RasterBackend {
 public:
  void Render(const RendererGeometry &geometry, const RasterView &view,
              VisibilityBuffer *buffer) override;
  RenderBackendKind kind() const override { return RenderBackendKind::kCpu; }
  std::string description() const override { return "cpu"; }

 private:
  void RenderBody(const Body &body, int slot, const RasterView &view,
                  VisibilityBuffer *buffer);
  void RasterTriangle(const ScreenVertex &a, const ScreenVertex &b,
                      const ScreenVertex &c, uint32_t id, float w_far,
                      VisibilityBuffer *buffer) const;
  void RasterSetUp(const TriangleSetups &setups, int lane, uint32_t id,
                   float w_far, VisibilityBuffer *buffer) const;
  void RasterClipped(const Eigen::Vector3f &a, const Eigen::Vector3f &b,
                     const Eigen::Vector3f &c, uint32_t id,
                     const RasterView &view, VisibilityBuffer *buffer) const;

  std::vector<Eigen::Vector3f> camera_vertices_;
  std::vector<ScreenVertex> screen_vertices_;
  std::vector<int> front_triangles_;
};

inline ScreenVertex Project(const Eigen::Vector3f &p,
                            const Intrinsics &intrinsics) {
  const float w = 1.0f / p.z();
  return {p.x() * w * intrinsics.f_u + intrinsics.pp_x,
          p.y() * w * intrinsics.f_v + intrinsics.pp_y, w};
}

void CpuRasterBackend::Render(const RendererGeometry &geometry,
                              const RasterView &view,
                              VisibilityBuffer *buffer) {
  buffer->Resize(view.intrinsics.width, view.intrinsics.height);
  buffer->Clear();
  const auto &bodies = geometry.bodies();
  for (size_t slot = 0; slot < bodies.size(); ++slot)
    RenderBody(*bodies[slot], static_cast<int>(slot), view, buffer);
}

// floor/ceil without libm calls (values are clamped to a safe range first).
inline int FastFloor(float x) {
  x = std::clamp(x, -1e8f, 1e8f);
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i));
}
inline int FastCeil(float x) {
  x = std::clamp(x, -1e8f, 1e8f);
  const int i = static_cast<int>(x);
  return i + (x > static_cast<float>(i));
}

// True if the body's bounding sphere may be seen by the view.
bool SphereMayBeVisible(const Eigen::Vector3f &center, float radius,
                        const RasterView &view) {
  if (center.z() + radius < view.z_min || center.z() - radius > view.z_max)
    return false;
  const float z = center.z() - radius;
  if (z <= view.z_min) return true;  // too close to bound tightly; draw it
  const Intrinsics &k = view.intrinsics;
  const float u = center.x() / center.z() * k.f_u + k.pp_x;
  const float v = center.y() / center.z() * k.f_v + k.pp_y;
  // A generous radius in pixels: the sphere's angular radius seen from its
  // nearest point, plus the shift of the centre's projection.
  const float extra = (std::abs(center.x()) + std::abs(center.y()) + radius) *
                      radius / (z * center.z());
  const float ru = k.f_u * (radius / z + extra),
              rv = k.f_v * (radius / z + extra);
  return u + ru >= -0.5f && u - ru <= k.width - 0.5f && v + rv >= -0.5f &&
         v - rv <= k.height - 0.5f;
}

#if defined(__SSE2__)
int SetUpFourTriangles(const ScreenVertex *const vertices[4][3], int width,
                       int height, TriangleSetups *setups);
#endif

void CpuRasterBackend::RenderBody(const Body &body, int slot,
                                  const RasterView &view,
                                  VisibilityBuffer *buffer) {
  const Mesh &mesh = body.mesh();
  const Transform3fA geometry2camera = view.world2camera_pose *
                                       view.Body2WorldPose(body, slot) *
                                       body.options().geometry2body_pose;
  const Transform3fA body2camera =
      view.world2camera_pose * view.Body2WorldPose(body, slot);
  if (!SphereMayBeVisible(body2camera.translation(),
                          0.5f * body.maximum_body_diameter() + 1e-6f, view))
    return;

  const Eigen::Matrix3f R = geometry2camera.linear();
  const Eigen::Vector3f t = geometry2camera.translation();
  const Intrinsics &k = view.intrinsics;
  const size_t n_vertices = mesh.vertices.size();
  camera_vertices_.resize(n_vertices);
  screen_vertices_.resize(n_vertices);
  float x_low = std::numeric_limits<float>::infinity(), x_high = -x_low;
  float y_low = x_low, y_high = -x_low;
  for (size_t i = 0; i < n_vertices; ++i) {
    const Eigen::Vector3f p = R * mesh.vertices[i] + t;
    camera_vertices_[i] = p;
    const float w = p.z() > 0.0f ? 1.0f / p.z() : 0.0f;
    const ScreenVertex v = {p.x() * w * k.f_u + k.pp_x,
                            p.y() * w * k.f_v + k.pp_y, w};
    screen_vertices_[i] = v;
    x_low = std::min(x_low, v.x);
    x_high = std::max(x_high, v.x);
    y_low = std::min(y_low, v.y);
    y_high = std::max(y_high, v.y);
  }

  // Back faces: the camera lies behind the face's plane (in geometry frame).
  const bool cull = body.options().geometry_enable_culling;
  const Eigen::Vector3f camera_in_geometry = -(R.transpose() * t);
  // If the bounding sphere lies inside [z_min, z_max], no triangle needs
  // depth-range checks or near-plane clipping.
  const float center_z = body2camera.translation().z();
  const float radius = 0.5f * body.maximum_body_diameter();
  const bool inside_range =
      center_z - radius >= view.z_min && center_z + radius <= view.z_max;
  // Everything drawn lies inside the vertices' bounding box unless a
  // triangle is clipped at the near plane (then the whole image may be).
  if (inside_range)
    buffer->MarkDirty(std::max(0, FastCeil(x_low)),
                      std::min(buffer->width - 1, FastFloor(x_high)),
                      std::max(0, FastCeil(y_low)),
                      std::min(buffer->height - 1, FastFloor(y_high)));
  else
    buffer->MarkAllDirty();
  const float z_min = view.z_min, z_max = view.z_max;
  const float w_far = 1.0f / z_max;
  const int n_triangles = static_cast<int>(mesh.triangles.size());
  const Eigen::Vector3f *face_normals = mesh.face_normals.data();
  const float *face_offsets = mesh.face_offsets.data();
  // Front faces first, compacted without branches: about half the faces
  // are culled in no predictable order, and mispredicted branches cost more
  // than the test.
  front_triangles_.resize(n_triangles);
  int n_front = 0;
  for (int index = 0; index < n_triangles; ++index) {
    front_triangles_[n_front] = index;
    n_front += !cull || face_normals[index].dot(camera_in_geometry) >
                            face_offsets[index];
  }
  int f = 0;
#if defined(__SSE2__)
  // Where no triangle is clipped, four are set up at once, then drawn in
  // their order (the z-test keeps the first of equal depths).
  if (inside_range) {
    TriangleSetups setups;
    const ScreenVertex *vertices[4][3];
    const int width = buffer->width, height = buffer->height;
    for (; f + 4 <= n_front; f += 4) {
      for (int lane = 0; lane < 4; ++lane) {
        const std::array<int, 3> &triangle =
            mesh.triangles[front_triangles_[f + lane]];
        for (int k = 0; k < 3; ++k)
          vertices[lane][k] = &screen_vertices_[triangle[k]];
      }
      for (int draws = SetUpFourTriangles(vertices, width, height, &setups);
           draws != 0; draws &= draws - 1) {
        const int lane = __builtin_ctz(static_cast<unsigned>(draws));
        RasterSetUp(setups, lane,
                    VisibilityBuffer::Encode(slot, front_triangles_[f + lane]),
                    w_far, buffer);
      }
    }
  }
#endif
  for (; f < n_front; ++f) {
    const int index = front_triangles_[f];
    const std::array<int, 3> &triangle = mesh.triangles[index];
    const uint32_t id = VisibilityBuffer::Encode(slot, index);
    if (!inside_range) {
      const Eigen::Vector3f &a = camera_vertices_[triangle[0]];
      const Eigen::Vector3f &b = camera_vertices_[triangle[1]];
      const Eigen::Vector3f &c = camera_vertices_[triangle[2]];
      const float z_low = std::min({a.z(), b.z(), c.z()});
      const float z_high = std::max({a.z(), b.z(), c.z()});
      if (z_high < z_min || z_low > z_max) continue;
      if (z_low < z_min) {
        RasterClipped(a, b, c, id, view, buffer);
        continue;
      }
    }
    RasterTriangle(screen_vertices_[triangle[0]], screen_vertices_[triangle[1]],
                   screen_vertices_[triangle[2]], id, w_far, buffer);
  }
}

void CpuRasterBackend::RasterClipped(const Eigen::Vector3f &a,
                                     const Eigen::Vector3f &b,
                                     const Eigen::Vector3f &c, uint32_t id,
                                     const RasterView &view,
                                     VisibilityBuffer *buffer) const {
  // Clip against the near plane z = z_min (Sutherland-Hodgman, one plane).
  const std::array<Eigen::Vector3f, 3> in = {a, b, c};
  std::array<Eigen::Vector3f, 4> out;
  int n_out = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3f &p = in[i], &q = in[(i + 1) % 3];
    const bool p_inside = p.z() >= view.z_min, q_inside = q.z() >= view.z_min;
    if (p_inside) out[n_out++] = p;
    if (p_inside != q_inside) {
      const float s = (view.z_min - p.z()) / (q.z() - p.z());
      Eigen::Vector3f crossing = p + s * (q - p);
      crossing.z() = view.z_min;
      out[n_out++] = crossing;
    }
  }
  if (n_out < 3) return;
  const float w_far = 1.0f / view.z_max;
  const ScreenVertex first = Project(out[0], view.intrinsics);
  for (int i = 1; i + 1 < n_out; ++i)
    RasterTriangle(first, Project(out[i], view.intrinsics),
                   Project(out[i + 1], view.intrinsics), id, w_far, buffer);
}

#if defined(__SSE2__)
// Four pixels from `depth` and `ids`: where the edge values e0, e1, e2 are
// all >= 0 and `in_span` is set, 1/z `w` is written with `id` if nearer
// than what is there and not beyond `w_far`. Masks instead of branches
// (the tests are unpredictable per pixel), and unconditional blended
// stores (whether a group writes anything is as unpredictable).
inline void WriteGroup(__m128 e0, __m128 e1, __m128 e2, __m128 in_span,
                       __m128 w, __m128 w_far, __m128i id, float *depth,
                       uint32_t *ids) {
  const __m128 zero = _mm_setzero_ps();
  const __m128 old_w = _mm_loadu_ps(depth);
  const __m128 inside =
      _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(e0, zero), _mm_cmpge_ps(e1, zero)),
                 _mm_and_ps(_mm_cmpge_ps(e2, zero), in_span));
  const __m128 write = _mm_and_ps(
      inside, _mm_and_ps(_mm_cmpgt_ps(w, old_w), _mm_cmpge_ps(w, w_far)));
  _mm_storeu_ps(depth,
                _mm_or_ps(_mm_and_ps(write, w), _mm_andnot_ps(write, old_w)));
  const __m128i write_i = _mm_castps_si128(write);
  const __m128i old_id =
      _mm_loadu_si128(reinterpret_cast<const __m128i *>(ids));
  _mm_storeu_si128(reinterpret_cast<__m128i *>(ids),
                   _mm_or_si128(_mm_and_si128(write_i, id),
                                _mm_andnot_si128(write_i, old_id)));
}
#endif

#if defined(__SSE2__)
// What the rows of a narrow triangle share (see RasterTriangle).
struct NarrowTriangle {
  __m128 ay, sy, x_term, w_coeff;  // lanes 0-2: edges 0-2
  __m128 e_lanes[3], w_lanes, e_step[3], w_step;
  __m128 x_start, x_end, w_far;
  __m128i id;
};

// Rows j_min..j_max of a triangle of kGroups groups of four pixels from
// i_min (depth and ids point at column i_min of row 0). Each row's edge
// functions start as the scalar rows of RasterTriangle compute them, lane
// by lane (the same operations in the same order, so the same values).
template <int kGroups>
void RasterNarrowRows(const NarrowTriangle &t, int j_min, int j_max, int width,
                      float *depth, uint32_t *ids) {
  for (int j = j_min; j <= j_max; ++j) {
    const __m128 e_start = _mm_add_ps(
        _mm_mul_ps(t.ay, _mm_sub_ps(_mm_set1_ps(static_cast<float>(j)), t.sy)),
        t.x_term);
    // w = (e0 c0 + e1 c1) + e2 c2, in lane 0.
    const __m128 products = _mm_mul_ps(e_start, t.w_coeff);
    const __m128 w_start = _mm_add_ps(
        _mm_add_ps(products, _mm_shuffle_ps(products, products, 0x55)),
        _mm_shuffle_ps(products, products, 0xaa));
    __m128 e0 =
        _mm_add_ps(_mm_shuffle_ps(e_start, e_start, 0x00), t.e_lanes[0]);
    __m128 e1 =
        _mm_add_ps(_mm_shuffle_ps(e_start, e_start, 0x55), t.e_lanes[1]);
    __m128 e2 =
        _mm_add_ps(_mm_shuffle_ps(e_start, e_start, 0xaa), t.e_lanes[2]);
    __m128 w = _mm_add_ps(_mm_shuffle_ps(w_start, w_start, 0x00), t.w_lanes);
    __m128 x = t.x_start;
    float *depth_row = depth + static_cast<size_t>(j) * width;
    uint32_t *id_row = ids + static_cast<size_t>(j) * width;
    for (int g = 0; g < kGroups; ++g) {  // unrolled: kGroups is a constant
      WriteGroup(e0, e1, e2, _mm_cmplt_ps(x, t.x_end), w, t.w_far, t.id,
                 depth_row + 4 * g, id_row + 4 * g);
      if (g + 1 < kGroups) {
        e0 = _mm_add_ps(e0, t.e_step[0]);
        e1 = _mm_add_ps(e1, t.e_step[1]);
        e2 = _mm_add_ps(e2, t.e_step[2]);
        w = _mm_add_ps(w, t.w_step);
        x = _mm_add_ps(x, _mm_set1_ps(4.0f));
      }
    }
  }
}
#endif

bool SetUpTriangle(const ScreenVertex &v0_in, const ScreenVertex &v1_in,
                   const ScreenVertex &v2_in, int width, int height,
                   TriangleSetups *setups, int lane) {
  const float x_low = std::min({v0_in.x, v1_in.x, v2_in.x});
  const float x_high = std::max({v0_in.x, v1_in.x, v2_in.x});
  const float y_low = std::min({v0_in.y, v1_in.y, v2_in.y});
  const float y_high = std::max({v0_in.y, v1_in.y, v2_in.y});
  const int i_min = std::max(0, FastCeil(x_low));
  const int i_max = std::min(width - 1, FastFloor(x_high));
  const int j_min = std::max(0, FastCeil(y_low));
  const int j_max = std::min(height - 1, FastFloor(y_high));
  if (i_min > i_max || j_min > j_max) return false;  // covers no pixel centre

  ScreenVertex v0 = v0_in, v1 = v1_in, v2 = v2_in;
  float area = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
  if (!(std::abs(area) > 0.0f)) return false;  // degenerate or NaN
  if (area < 0.0f) {
    std::swap(v1, v2);
    area = -area;
  }
  // Edge k runs from s_k to t_k opposite vertex k:
  //   e_k(x, y) = (t.x - s.x) (y - s.y) - (t.y - s.y) (x - s.x),
  // >= 0 inside; e_k / area is the barycentric weight of vertex k.
  const ScreenVertex *s[3] = {&v1, &v2, &v0};
  const ScreenVertex *t[3] = {&v2, &v0, &v1};
  const float inv_area = 1.0f / area;
  const float w[3] = {v0.w, v1.w, v2.w};
  for (int k = 0; k < 3; ++k) {
    setups->s_x[k][lane] = s[k]->x;
    setups->s_y[k][lane] = s[k]->y;
    setups->ax[k][lane] = s[k]->y - t[k]->y;
    setups->ay[k][lane] = t[k]->x - s[k]->x;
    setups->w_coeff[k][lane] = w[k] * inv_area;
  }
  // 1/z is affine in screen space: w(i, j) = w_origin + i * w_dx + j * w_dy.
  setups->w_dx[lane] = setups->ax[0][lane] * setups->w_coeff[0][lane] +
                       setups->ax[1][lane] * setups->w_coeff[1][lane] +
                       setups->ax[2][lane] * setups->w_coeff[2][lane];
  setups->i_min[lane] = i_min;
  setups->i_max[lane] = i_max;
  setups->j_min[lane] = j_min;
  setups->j_max[lane] = j_max;
  return true;
}

#if defined(__SSE2__)
// Ceil and floor of values in [-1e8, 1e8], as FastCeil and FastFloor.
inline __m128i CeilOf(__m128 x) {
  const __m128i truncated = _mm_cvttps_epi32(x);
  // A true comparison is -1 (all bits set).
  return _mm_sub_epi32(
      truncated, _mm_castps_si128(_mm_cmpgt_ps(x, _mm_cvtepi32_ps(truncated))));
}
inline __m128i FloorOf(__m128 x) {
  const __m128i truncated = _mm_cvttps_epi32(x);
  return _mm_add_epi32(
      truncated, _mm_castps_si128(_mm_cmplt_ps(x, _mm_cvtepi32_ps(truncated))));
}
inline __m128 Select(__m128 mask, __m128 if_true, __m128 if_false) {
  return _mm_or_ps(_mm_and_ps(mask, if_true), _mm_andnot_ps(mask, if_false));
}

// SetUpTriangle for four triangles at once (lane l: the triangle of
// vertices[l]), with the same operations in the same order lane by lane, so
// the same values. Returns the lanes that draw as bits.
int SetUpFourTriangles(const ScreenVertex *const vertices[4][3], int width,
                       int height, TriangleSetups *setups) {
  __m128 x[3], y[3], w[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = _mm_setr_ps(vertices[0][k]->x, vertices[1][k]->x, vertices[2][k]->x,
                       vertices[3][k]->x);
    y[k] = _mm_setr_ps(vertices[0][k]->y, vertices[1][k]->y, vertices[2][k]->y,
                       vertices[3][k]->y);
    w[k] = _mm_setr_ps(vertices[0][k]->w, vertices[1][k]->w, vertices[2][k]->w,
                       vertices[3][k]->w);
  }
  // max(0, ceil(x)) is ceil(max(x, 0)) and min(width - 1, floor(x)) is
  // floor(min(x, width - 1)), with FastCeil's and FastFloor's clamp to 1e8.
  const __m128 zero = _mm_setzero_ps();
  const __m128 big = _mm_set1_ps(1e8f);
  const __m128 low_limit = _mm_set1_ps(-1e8f);
  const __m128i i_min = CeilOf(_mm_min_ps(
      _mm_max_ps(_mm_min_ps(_mm_min_ps(x[0], x[1]), x[2]), zero), big));
  const __m128i j_min = CeilOf(_mm_min_ps(
      _mm_max_ps(_mm_min_ps(_mm_min_ps(y[0], y[1]), y[2]), zero), big));
  const __m128i i_max =
      FloorOf(_mm_max_ps(_mm_min_ps(_mm_max_ps(_mm_max_ps(x[0], x[1]), x[2]),
                                    _mm_set1_ps(static_cast<float>(width - 1))),
                         low_limit));
  const __m128i j_max = FloorOf(
      _mm_max_ps(_mm_min_ps(_mm_max_ps(_mm_max_ps(y[0], y[1]), y[2]),
                            _mm_set1_ps(static_cast<float>(height - 1))),
                 low_limit));
  const __m128 empty = _mm_castsi128_ps(_mm_or_si128(
      _mm_cmpgt_epi32(i_min, i_max), _mm_cmpgt_epi32(j_min, j_max)));

  __m128 area =
      _mm_sub_ps(_mm_mul_ps(_mm_sub_ps(x[1], x[0]), _mm_sub_ps(y[2], y[0])),
                 _mm_mul_ps(_mm_sub_ps(y[1], y[0]), _mm_sub_ps(x[2], x[0])));
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 absolute = _mm_andnot_ps(sign, area);
  const __m128 draws = _mm_andnot_ps(empty, _mm_cmpgt_ps(absolute, zero));
  const int mask = _mm_movemask_ps(draws);
  if (mask == 0) return 0;
  const __m128 flip = _mm_cmplt_ps(area, zero);  // swap vertices 1 and 2
  const __m128 x1 = Select(flip, x[2], x[1]), x2 = Select(flip, x[1], x[2]);
  const __m128 y1 = Select(flip, y[2], y[1]), y2 = Select(flip, y[1], y[2]);
  const __m128 w1 = Select(flip, w[2], w[1]), w2 = Select(flip, w[1], w[2]);
  area = absolute;
  // s = (v1, v2, v0), t = (v2, v0, v1).
  const __m128 s_x[3] = {x1, x2, x[0]}, s_y[3] = {y1, y2, y[0]};
  const __m128 t_x[3] = {x2, x[0], x1}, t_y[3] = {y2, y[0], y1};
  const __m128 inv_area = _mm_div_ps(_mm_set1_ps(1.0f), area);
  const __m128 vertex_w[3] = {w[0], w1, w2};
  __m128 ax[3], w_coeff[3];
  for (int k = 0; k < 3; ++k) {
    _mm_store_ps(setups->s_x[k], s_x[k]);
    _mm_store_ps(setups->s_y[k], s_y[k]);
    ax[k] = _mm_sub_ps(s_y[k], t_y[k]);
    _mm_store_ps(setups->ax[k], ax[k]);
    _mm_store_ps(setups->ay[k], _mm_sub_ps(t_x[k], s_x[k]));
    w_coeff[k] = _mm_mul_ps(vertex_w[k], inv_area);
    _mm_store_ps(setups->w_coeff[k], w_coeff[k]);
  }
  _mm_store_ps(setups->w_dx,
               _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax[0], w_coeff[0]),
                                     _mm_mul_ps(ax[1], w_coeff[1])),
                          _mm_mul_ps(ax[2], w_coeff[2])));
  _mm_store_si128(reinterpret_cast<__m128i *>(setups->i_min), i_min);
  _mm_store_si128(reinterpret_cast<__m128i *>(setups->i_max), i_max);
  _mm_store_si128(reinterpret_cast<__m128i *>(setups->j_min), j_min);
  _mm_store_si128(reinterpret_cast<__m128i *>(setups->j_max), j_max);
  return mask;
}
#endif

void CpuRasterBackend::RasterTriangle(const ScreenVertex &v0,
                                      const ScreenVertex &v1,
                                      const ScreenVertex &v2, uint32_t id,
                                      float w_far,
                                      VisibilityBuffer *buffer) const {
  TriangleSetups setups;
  if (SetUpTriangle(v0, v1, v2, buffer->width, buffer->height, &setups, 0))
    RasterSetUp(setups, 0, id, w_far, buffer);
}

void CpuRasterBackend::RasterSetUp(const TriangleSetups &setups, int lane,
                                   uint32_t id, float w_far,
                                   VisibilityBuffer *buffer) const {
  const int width = buffer->width;
  const int i_min = setups.i_min[lane], i_max = setups.i_max[lane];
  const int j_min = setups.j_min[lane], j_max = setups.j_max[lane];
  float ax[3], ay[3], w_coeff[3], s_x[3], s_y[3];
  for (int k = 0; k < 3; ++k) {
    ax[k] = setups.ax[k][lane];
    ay[k] = setups.ay[k][lane];
    w_coeff[k] = setups.w_coeff[k][lane];
    s_x[k] = setups.s_x[k][lane];
    s_y[k] = setups.s_y[k][lane];
  }
  const float w_dx = setups.w_dx[lane];
  float *inverse_depth = buffer->inverse_depth.data();
  uint32_t *primitive = buffer->primitive.data();
  // Rows are clipped to the span inside the edges only from 16 pixels wide:
  // for narrower triangles the clipping's divisions and branches cost more
  // than the groups of four it skips (model views of the 159k-triangle
  // toy_train x4: 1.18 s -> 1.02 s for 162 views with the bound at 4).
  const bool small = (i_max - i_min) < 16;
  float inv_ax[3] = {0.0f, 0.0f, 0.0f};  // only wide triangles clip spans
  if (!small)
    for (int k = 0; k < 3; ++k) inv_ax[k] = ax[k] != 0.0f ? 1.0f / ax[k] : 0.0f;

#if defined(__SSE2__)
  // What every row's groups of four share (hoisted out of the row loop).
  const __m128 step = _mm_setr_ps(0.0f, 1.0f, 2.0f, 3.0f);
  const __m128 e0_lanes = _mm_mul_ps(step, _mm_set1_ps(ax[0]));
  const __m128 e1_lanes = _mm_mul_ps(step, _mm_set1_ps(ax[1]));
  const __m128 e2_lanes = _mm_mul_ps(step, _mm_set1_ps(ax[2]));
  const __m128 w_lanes = _mm_mul_ps(step, _mm_set1_ps(w_dx));
  const __m128 e0_step = _mm_set1_ps(4.0f * ax[0]),
               e1_step = _mm_set1_ps(4.0f * ax[1]);
  const __m128 e2_step = _mm_set1_ps(4.0f * ax[2]),
               w_step = _mm_set1_ps(4.0f * w_dx);
  const __m128 far = _mm_set1_ps(w_far);
  const __m128i id_vector = _mm_set1_epi32(static_cast<int>(id));
  // Narrow triangles whose groups all lie inside the row: straight-line
  // code per number of groups (RasterNarrowRows), since a loop over one to
  // four groups mispredicts its exit on most rows.
  const int n_groups = (i_max - i_min) / 4 + 1;
  if (small && i_min + 4 * n_groups - 1 < width) {
    NarrowTriangle narrow;
    narrow.ay = _mm_setr_ps(ay[0], ay[1], ay[2], 0.0f);
    narrow.sy = _mm_setr_ps(s_y[0], s_y[1], s_y[2], 0.0f);
    narrow.x_term =
        _mm_mul_ps(_mm_setr_ps(ax[0], ax[1], ax[2], 0.0f),
                   _mm_sub_ps(_mm_set1_ps(static_cast<float>(i_min)),
                              _mm_setr_ps(s_x[0], s_x[1], s_x[2], 0.0f)));
    narrow.w_coeff = _mm_setr_ps(w_coeff[0], w_coeff[1], w_coeff[2], 0.0f);
    narrow.e_lanes[0] = e0_lanes;
    narrow.e_lanes[1] = e1_lanes;
    narrow.e_lanes[2] = e2_lanes;
    narrow.w_lanes = w_lanes;
    narrow.e_step[0] = e0_step;
    narrow.e_step[1] = e1_step;
    narrow.e_step[2] = e2_step;
    narrow.w_step = w_step;
    narrow.x_start = _mm_add_ps(_mm_set1_ps(static_cast<float>(i_min)), step);
    narrow.x_end = _mm_set1_ps(static_cast<float>(i_max + 1));
    narrow.w_far = far;
    narrow.id = id_vector;
    float *depth = inverse_depth + i_min;
    uint32_t *ids = primitive + i_min;
    switch (n_groups) {
      case 1:
        RasterNarrowRows<1>(narrow, j_min, j_max, width, depth, ids);
        break;
      case 2:
        RasterNarrowRows<2>(narrow, j_min, j_max, width, depth, ids);
        break;
      case 3:
        RasterNarrowRows<3>(narrow, j_min, j_max, width, depth, ids);
        break;
      default:
        RasterNarrowRows<4>(narrow, j_min, j_max, width, depth, ids);
        break;
    }
    return;
  }
#endif
  for (int j = j_min; j <= j_max; ++j) {
    float e[3];  // e_k at (i_min, j), evaluated directly (no drift)
    for (int k = 0; k < 3; ++k)
      e[k] = ay[k] * (static_cast<float>(j) - s_y[k]) +
             ax[k] * (static_cast<float>(i_min) - s_x[k]);
    int lo = i_min, hi = i_max;
    if (!small) {
      // Conservative span where all three edge functions may be >= 0; the
      // exact test below decides each pixel.
      for (int k = 0; k < 3; ++k) {
        if (ax[k] > 0.0f) {
          if (e[k] < 0.0f)
            lo = std::max(lo, i_min + FastCeil(-e[k] * inv_ax[k]) - 1);
        } else if (ax[k] < 0.0f) {
          hi = std::min(hi, i_min + FastFloor(-e[k] * inv_ax[k]) + 1);
        } else if (e[k] < 0.0f) {
          hi = lo - 1;
        }
      }
      if (lo > hi) continue;
      const float offset = static_cast<float>(lo - i_min);
      for (int k = 0; k < 3; ++k) e[k] += offset * ax[k];
    }
    float w = e[0] * w_coeff[0] + e[1] * w_coeff[1] + e[2] * w_coeff[2];
    const int row = j * width;
    float *depth_row = inverse_depth + row;
    uint32_t *primitive_row = primitive + row;
    int i = lo;
#if defined(__SSE2__)
    // Four pixels at a time, the last group masked to the span; coverage
    // and depth test as masks (the tests are unpredictable per pixel, so
    // branches would cost more than the work). Groups stay inside the row;
    // the scalar loop below finishes one that would cross its end.
    if (i + 3 < width) {
      __m128 e0 = _mm_add_ps(_mm_set1_ps(e[0]), e0_lanes);
      __m128 e1 = _mm_add_ps(_mm_set1_ps(e[1]), e1_lanes);
      __m128 e2 = _mm_add_ps(_mm_set1_ps(e[2]), e2_lanes);
      __m128 wv = _mm_add_ps(_mm_set1_ps(w), w_lanes);
      for (; i <= hi && i + 3 < width; i += 4) {
        const __m128 in_span =
            _mm_cmplt_ps(step, _mm_set1_ps(static_cast<float>(hi - i + 1)));
        WriteGroup(e0, e1, e2, in_span, wv, far, id_vector, depth_row + i,
                   primitive_row + i);
        e0 = _mm_add_ps(e0, e0_step);
        e1 = _mm_add_ps(e1, e1_step);
        e2 = _mm_add_ps(e2, e2_step);
        wv = _mm_add_ps(wv, w_step);
      }
      const float offset = static_cast<float>(i - lo);
      for (int k = 0; k < 3; ++k) e[k] += offset * ax[k];
      w += offset * w_dx;
    }
#endif
    for (; i <= hi; ++i) {
      const float old_w = depth_row[i];
      const uint32_t old_id = primitive_row[i];
      const bool write = (e[0] >= 0.0f) & (e[1] >= 0.0f) & (e[2] >= 0.0f) &
                         (w > old_w) & (w >= w_far);
      depth_row[i] = write ? w : old_w;
      primitive_row[i] = write ? id : old_id;
      e[0] += ax[0];
      e[1] += ax[1];
      e[2] += ax[2];
      w += w_dx;
    }
  }
}

}  // namespace

std::unique_ptr<RasterBackend> CreateCpuRasterBackend() {
  return std::make_unique<CpuRasterBackend>();
}

void VisibilityBuffer::Resize(int new_width, int new_height) {
  if (new_width == width && new_height == height &&
      inverse_depth.size() == static_cast<size_t>(width) * height)
    return;
  width = new_width;
  height = new_height;
  const size_t n = static_cast<size_t>(new_width) * new_height;
  inverse_depth.resize(n);
  primitive.resize(n);
  MarkAllDirty();  // unknown contents
}

void VisibilityBuffer::Clear() {
  if (dirty_u_max >= dirty_u_min && dirty_v_max >= dirty_v_min) {
    const int u_min = std::max(dirty_u_min, 0),
              u_max = std::min(dirty_u_max, width - 1);
    const int v_min = std::max(dirty_v_min, 0),
              v_max = std::min(dirty_v_max, height - 1);
    const size_t n = static_cast<size_t>(std::max(0, u_max - u_min + 1));
    for (int v = v_min; v <= v_max && n > 0; ++v) {
      std::fill_n(inverse_depth.data() + static_cast<size_t>(v) * width + u_min,
                  n, 0.0f);
      std::fill_n(primitive.data() + static_cast<size_t>(v) * width + u_min, n,
                  0u);
    }
  }
  dirty_u_min = width;
  dirty_u_max = -1;
  dirty_v_min = height;
  dirty_v_max = -1;
}

bool ParseRenderBackendKind(const std::string &text, RenderBackendKind *kind) {
  for (const auto &v : MetafileEnum<RenderBackendKind>::values())
    if (text == v.name) {
      *kind = v.value;
      return true;
    }
  return false;
}

const char *RenderBackendKindName(RenderBackendKind kind) {
  for (const auto &v : MetafileEnum<RenderBackendKind>::values())
    if (v.value == kind) return v.name;
  return "?";
}

}  // namespace kinetrack
