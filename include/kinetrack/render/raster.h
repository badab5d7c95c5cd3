// SPDX-License-Identifier: MIT
// The rasterization core shared by all renderers: a backend draws the bodies
// of a RendererGeometry into a visibility buffer (inverse depth and primitive
// id per pixel); depth, silhouette, normal and color images are derived from
// that buffer by backend-independent code, so every backend yields the same
// images.
#ifndef KINETRACK_RENDER_RASTER_H_
#define KINETRACK_RENDER_RASTER_H_

#include <kinetrack/core/intrinsics.h>
#include <kinetrack/core/types.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/render/renderer_geometry.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace kinetrack {

/// What a backend renders: a pinhole view and the depth range.
struct RasterView {
  Intrinsics intrinsics;  ///< of the rendered image (focused or full)
  Transform3fA world2camera_pose = Transform3fA::Identity();
  float z_min = 0.02f;  ///< near plane, metres
  float z_max = 10.0f;  ///< far plane, metres
  /// Optional poses to draw the bodies at instead of their current ones, one
  /// per RendererGeometry slot (used to render model views of bodies that
  /// are being tracked without touching their poses).
  const std::vector<Transform3fA> *body2world_poses = nullptr;

  Transform3fA Body2WorldPose(const Body &body, int slot) const {
    return body2world_poses ? (*body2world_poses)[slot]
                            : body.body2world_pose();
  }
};

/// Per pixel: 1/z of the nearest surface (0 = background) and the id of the
/// primitive seen there (0 = background, else ((slot + 1) << 24) | triangle,
/// with slot the body's position in the RendererGeometry).
struct VisibilityBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> inverse_depth;
  std::vector<uint32_t> primitive;
  /// Pixels outside this rectangle (inclusive bounds) are background; empty
  /// when u_max < u_min. Backends grow it as they draw, so clearing and
  /// scanning can skip the rest of the image.
  int dirty_u_min = 0, dirty_u_max = -1, dirty_v_min = 0, dirty_v_max = -1;

  /// Resizes; the contents are background afterwards only after Clear().
  void Resize(int new_width, int new_height);
  /// Sets every pixel to background (touching only the dirty rectangle).
  void Clear();
  void MarkDirty(int u_min, int u_max, int v_min, int v_max) {
    dirty_u_min = std::min(dirty_u_min, u_min);
    dirty_u_max = std::max(dirty_u_max, u_max);
    dirty_v_min = std::min(dirty_v_min, v_min);
    dirty_v_max = std::max(dirty_v_max, v_max);
  }
  void MarkAllDirty() {
    dirty_u_min = 0;
    dirty_u_max = width - 1;
    dirty_v_min = 0;
    dirty_v_max = height - 1;
  }
  bool Empty() const { return width == 0 || height == 0; }
  int Index(int u, int v) const { return v * width + u; }
  bool Contains(int u, int v) const {
    return u >= 0 && v >= 0 && u < width && v < height;
  }
  /// Metric depth at pixel (u, v), 0 where no surface is seen.
  float Depth(int u, int v) const {
    const float w = inverse_depth[Index(u, v)];
    return w > 0.0f ? 1.0f / w : 0.0f;
  }
  static int Slot(uint32_t primitive_id) {
    return static_cast<int>(primitive_id >> 24) - 1;
  }
  static int Triangle(uint32_t primitive_id) {
    return static_cast<int>(primitive_id & 0xFFFFFFu);
  }
  static uint32_t Encode(int slot, int triangle) {
    return (static_cast<uint32_t>(slot + 1) << 24) |
           static_cast<uint32_t>(triangle);
  }
};

/// How renders are drawn: the CPU rasterizer, or headless OpenGL (EGL; the
/// CPU one with a warning where EGL is unavailable).
enum class RenderBackendKind { kCpu, kOpenGL };

/// Metafile key `render_backend`: "cpu" or "opengl" (also read: "CPU",
/// "OpenGL", "gl", "egl").
template <>
struct MetafileEnum<RenderBackendKind> {
  static const std::vector<MetafileEnumValue<RenderBackendKind>> &values() {
    static const std::vector<MetafileEnumValue<RenderBackendKind>> kValues = {
        {RenderBackendKind::kCpu, -1, "cpu"},
        {RenderBackendKind::kOpenGL, -1, "opengl"},
        {RenderBackendKind::kCpu, -1, "CPU", true},
        {RenderBackendKind::kOpenGL, -1, "OpenGL", true},
        {RenderBackendKind::kOpenGL, -1, "gl", true},
        {RenderBackendKind::kOpenGL, -1, "egl", true}};
    return kValues;
  }
};

/// A name of MetafileEnum<RenderBackendKind>; false for any other text.
bool ParseRenderBackendKind(const std::string &text, RenderBackendKind *kind);
/// "cpu" or "opengl".
const char *RenderBackendKindName(RenderBackendKind kind);

class RasterBackend {
 public:
  virtual ~RasterBackend() = default;
  /// Draws every body of `geometry` at its current pose into `buffer`, which
  /// is resized to the view's intrinsics.
  virtual void Render(const RendererGeometry &geometry, const RasterView &view,
                      VisibilityBuffer *buffer) = 0;
  virtual RenderBackendKind kind() const = 0;
  /// "cpu" or the OpenGL renderer string.
  virtual std::string description() const = 0;
};

/// The deterministic, thread-compatible CPU rasterizer.
std::unique_ptr<RasterBackend> CreateCpuRasterBackend();

/// The requested backend. OpenGL falls back to the CPU backend, with one
/// warning per process, if this build has no OpenGL or EGL cannot start.
std::unique_ptr<RasterBackend> CreateRasterBackend(RenderBackendKind kind);

/// True if an OpenGL backend can be created here (EGL initializes); `reason`
/// receives why not.
bool IsOpenGLAvailable(std::string *reason = nullptr);

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_RASTER_H_
