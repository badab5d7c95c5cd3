// SPDX-License-Identifier: MIT
// Renderers draw a RendererGeometry from a camera's point of view: full
// renderers at the camera's resolution, focused renderers into a small
// square crop that the referenced bodies fill. Every renderer gives metric
// depth; silhouette renderers add body or region ids, normal renderers an
// encoded normal image (M3T's FullBasicDepthRenderer,
// FocusedSilhouetteRenderer,
// ... with the same metafile keys).
#ifndef KINETRACK_RENDER_RENDERER_H_
#define KINETRACK_RENDER_RENDERER_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/render/raster.h>
#include <kinetrack/render/renderer_geometry.h>

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace kinetrack {

/// Keys of every renderer metafile.
struct RendererOptions {
  float z_min = 0.02f;  ///< nearest rendered distance, metres
  float z_max = 10.0f;  ///< farthest rendered distance, metres
  /// kinetrack extension: cpu (default) or opengl (headless EGL; falls back
  /// to cpu with a warning where EGL is unavailable).
  RenderBackendKind render_backend = RenderBackendKind::kCpu;
  /// kinetrack extension: a render is skipped (the last one kept, with its
  /// crop) while no body's image moved by more than this many pixels of the
  /// rendered image since the last render; 0 renders every time. Between
  /// the last correspondence iterations poses move by far less than a pixel.
  float rerender_displacement = 0.5f;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("z_min", &z_min);
    v.Optional("z_max", &z_max);
    v.Optional("render_backend", &render_backend);
    v.Optional("rerender_displacement", &rerender_displacement);
  }
};

struct FocusedRendererOptions : RendererOptions {
  int image_size = 200;  ///< Side of the square focused image, pixels.
  /// kinetrack extension: while > 0, motion that carries the scene along
  /// with the first referenced body does not count towards
  /// rerender_displacement (modalities look renders up by body point at the
  /// poses of the last render, see Renderer::RenderedBody2CameraPose, which
  /// follows it exactly). What still counts: the other bodies' motion
  /// relative to it, their parallax, and the view onto it, which may turn by
  /// this many degrees (the direction to the camera, seen from the body)
  /// before a render is due. 0: every motion counts, as for full renderers.
  /// Not applied while the crop is cut by the image border.
  float rerender_view_angle = 5.0f;
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    RendererOptions::Visit(v);
    v.Optional("image_size", &image_size);
    v.Optional("rerender_view_angle", &rerender_view_angle);
  }
};

/// What a renderer derives from its visibility buffer after each render.
enum class RenderOutput { kDepth, kSilhouette, kNormal };

class Renderer {
 public:
  virtual ~Renderer();
  Renderer(const Renderer &) = delete;
  Renderer &operator=(const Renderer &) = delete;

  /// Renders every body of the geometry at its current pose (reading the
  /// camera's current pose if the renderer follows a camera), unless no
  /// body moved by more than rerender_displacement pixels since the last
  /// render (for focused renderers: relative to their focus, see
  /// FocusedRendererOptions::rerender_view_angle); `force` always renders.
  void StartRendering(bool force = false);

  /// The body's pose in the renderer's camera frame at the last render, or
  /// nullptr if the body was not part of it. Projecting a body point with
  /// this pose and camera_intrinsics() gives the camera pixel at which the
  /// last render drew it, whether or not later renders were skipped.
  const Transform3fA *RenderedBody2CameraPose(const Body &body) const;

  const std::string &name() const { return name_; }
  const RendererGeometry &renderer_geometry() const { return *geometry_; }
  /// The camera the renderer follows, or nullptr.
  const Camera *camera() const { return camera_; }
  /// Intrinsics of the camera image (not of a focused crop).
  const Intrinsics &camera_intrinsics() const { return camera_intrinsics_; }
  const Transform3fA &camera2world_pose() const { return camera2world_pose_; }
  const Transform3fA &world2camera_pose() const {
    return view_.world2camera_pose;
  }
  void set_camera2world_pose(const Transform3fA &camera2world_pose);
  float z_min() const { return view_.z_min; }
  float z_max() const { return view_.z_max; }
  RenderOutput output() const { return output_; }
  const RasterBackend &backend() const { return *backend_; }

  /// The rendered view: its intrinsics are the focused ones for focused
  /// renderers and equal camera_intrinsics() for full ones.
  const RasterView &view() const { return view_; }
  const VisibilityBuffer &buffer() const { return buffer_; }
  /// Renders done so far, and StartRendering() calls that kept the last one.
  int n_renders() const { return n_renders_; }
  int n_skipped_renders() const { return n_skipped_renders_; }

  /// Rendered-image pixel of a camera-image point and back (identity for
  /// full renderers).
  virtual Eigen::Vector2f CameraToRendered(
      const Eigen::Vector2f &camera_pixel) const = 0;
  virtual Eigen::Vector2f RenderedToCamera(
      const Eigen::Vector2f &rendered_pixel) const = 0;

  /// Metric depth seen at a camera-image point (nearest rendered pixel), 0
  /// where no body is seen or the point lies outside the rendered image.
  float Depth(const Eigen::Vector2f &camera_pixel) const;
  /// The camera-frame point seen at a camera-image point (zero vector where
  /// Depth() is 0).
  Eigen::Vector3f PointVector(const Eigen::Vector2f &camera_pixel) const;
  /// The body or region id seen at a camera-image point, 0 for background.
  uint8_t Id(const Eigen::Vector2f &camera_pixel, IDType id_type) const;
  /// The body seen at a camera-image point, or nullptr.
  const Body *BodyAt(const Eigen::Vector2f &camera_pixel) const;

  /// Depth of the rendered image, CV_32FC1 metres, 0 = background.
  cv::Mat DepthImage() const;
  /// Depth scaled to 8 bits, white at min_depth, black at max_depth and
  /// for background (M3T's NormalizedDepthImage).
  cv::Mat NormalizedDepthImage(float min_depth, float max_depth) const;
  /// Ids of the rendered image, CV_8UC1, 0 = background.
  cv::Mat IdImage(IDType id_type) const;
  /// Camera-frame surface normals encoded as BGR = 127.5 (1 - n), CV_8UC3.
  cv::Mat NormalImage() const;
  /// Gray Lambertian shading with a headlight (for overlays), CV_8UC3;
  /// `mask` (optional) receives CV_8UC1 255 where a body is seen.
  cv::Mat ShadedImage(cv::Mat *mask = nullptr) const;

 protected:
  Renderer(std::string name, const RendererGeometry &geometry,
           const Camera *camera, const Intrinsics &intrinsics,
           const Transform3fA &camera2world_pose,
           const RendererOptions &options, RenderOutput output);
  /// Sets view_.intrinsics for the next render; false skips rendering (the
  /// buffer is cleared, e.g. when no focused body is visible).
  virtual bool PrepareView() = 0;
  virtual void AfterRender() {}
  /// The body that skipped renders move along with (see
  /// FocusedRendererOptions::rerender_view_angle), decided after
  /// PrepareView(); nullptr: displacements count in the camera frame.
  virtual const Body *RerenderAnchor() const { return nullptr; }
  /// Radians the view onto the anchor may turn before a render is due.
  virtual float RerenderViewAngle() const { return 0.0f; }
  /// The next StartRendering() renders even if nothing moved (for changes
  /// the motion test cannot see, such as a focused renderer's bodies).
  void InvalidateLastRender() { last_render_invalid_ = true; }
  /// IdImage() into an existing image (no allocation once sized).
  void FillIdImage(IDType id_type, cv::Mat *image) const;
  /// Camera-frame face normal of a primitive id.
  Eigen::Vector3f FaceNormal(uint32_t primitive) const;

  RasterView view_;

 private:
  std::string name_;
  const RendererGeometry *geometry_;
  const Camera *camera_;
  Intrinsics camera_intrinsics_;
  Transform3fA camera2world_pose_;
  RenderOutput output_;
  std::unique_ptr<RasterBackend> backend_;
  VisibilityBuffer buffer_;
  int n_renders_ = 0;
  int n_skipped_renders_ = 0;
  // What the last render saw, to decide whether the next one is needed.
  bool MovedSinceLastRender() const;
  float rerender_displacement_ = 0.0f;
  bool last_render_invalid_ = false;
  std::vector<const Body *> rendered_bodies_;
  std::vector<Transform3fA> rendered_body2camera_poses_;
  int rendered_anchor_ = -1;  // index into rendered_bodies_, or -1
  Intrinsics rendered_intrinsics_;
};

/// Renders at the camera's full resolution.
class FullRenderer : public Renderer {
 public:
  /// Follows `camera` (its intrinsics and current pose).
  FullRenderer(std::string name, const RendererGeometry &geometry,
               const Camera &camera, const RendererOptions &options,
               RenderOutput output);
  /// A fixed view.
  FullRenderer(std::string name, const RendererGeometry &geometry,
               const Intrinsics &intrinsics,
               const Transform3fA &camera2world_pose,
               const RendererOptions &options, RenderOutput output);
  Eigen::Vector2f CameraToRendered(const Eigen::Vector2f &p) const override {
    return p;
  }
  Eigen::Vector2f RenderedToCamera(const Eigen::Vector2f &p) const override {
    return p;
  }

 protected:
  bool PrepareView() override;
};

/// Renders a square crop of size image_size that the referenced bodies fill:
/// focused pixel = (camera pixel - corner) * scale.
class FocusedRenderer : public Renderer {
 public:
  FocusedRenderer(std::string name, const RendererGeometry &geometry,
                  const Camera &camera,
                  const std::vector<const Body *> &referenced_bodies,
                  const FocusedRendererOptions &options, RenderOutput output);
  FocusedRenderer(std::string name, const RendererGeometry &geometry,
                  const Intrinsics &intrinsics,
                  const Transform3fA &camera2world_pose,
                  const std::vector<const Body *> &referenced_bodies,
                  const FocusedRendererOptions &options, RenderOutput output);

  /// Throws Error if the body is not part of the renderer geometry.
  void AddReferencedBody(const Body &body);
  /// false if the body was not referenced. Throws Error if a component
  /// required it (RequireReferencedBody): removing it would leave that
  /// component with renders that lack its body.
  bool RemoveReferencedBody(const std::string &body_name);
  /// For a component built on this renderer that needs it to draw `body` (a
  /// modality's occlusion or silhouette renderer): throws Error
  /// "<user>: its <role> '<renderer>' must reference body '<body>'" unless
  /// the body is referenced, and keeps the body from being removed later.
  void RequireReferencedBody(const Body &body, const std::string &user,
                             const std::string &role);
  const std::vector<const Body *> &referenced_bodies() const {
    return referenced_bodies_;
  }
  bool IsBodyReferenced(const std::string &body_name) const;
  /// Whether the body's bounding sphere was in view at the last render.
  bool IsBodyVisible(const std::string &body_name) const;

  int image_size() const { return image_size_; }
  float corner_u() const { return corner_u_; }
  float corner_v() const { return corner_v_; }
  float scale() const { return scale_; }
  Eigen::Vector2f CameraToRendered(const Eigen::Vector2f &p) const override {
    return {(p.x() - corner_u_) * scale_, (p.y() - corner_v_) * scale_};
  }
  Eigen::Vector2f RenderedToCamera(const Eigen::Vector2f &p) const override {
    return {p.x() / scale_ + corner_u_, p.y() / scale_ + corner_v_};
  }

 protected:
  bool PrepareView() override;
  const Body *RerenderAnchor() const override;
  float RerenderViewAngle() const override { return rerender_view_angle_; }

 private:
  static constexpr float kSafetyMargin = 1.05f;
  std::vector<const Body *> referenced_bodies_;
  /// (body name, user) pairs of RequireReferencedBody.
  std::vector<std::pair<std::string, std::string>> required_bodies_;
  std::vector<const Body *> visible_bodies_;
  int image_size_;
  float rerender_view_angle_;  // radians
  bool crop_clipped_ = false;  // the last crop was cut by the image border
  float corner_u_ = 0.0f, corner_v_ = 0.0f, scale_ = 1.0f;
};

// The M3T classes, by name. Depth renderers give depth; silhouette renderers
// also ids (id_type 0: body ids, 1: region ids); normal renderers also
// encoded normals.

struct SilhouetteRendererOptions : RendererOptions {
  /// Which ids the silhouette holds; metafiles: 0 (body) or 1 (region).
  IDType id_type = IDType::kBody;
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    RendererOptions::Visit(v);
    v.Optional("id_type", &id_type);
  }
};

struct FocusedSilhouetteRendererOptions : FocusedRendererOptions {
  /// Which ids the silhouette holds; metafiles: 0 (body) or 1 (region).
  IDType id_type = IDType::kBody;
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    FocusedRendererOptions::Visit(v);
    v.Optional("id_type", &id_type);
  }
};

class FullBasicDepthRenderer : public FullRenderer {
 public:
  using Options = RendererOptions;
  FullBasicDepthRenderer(std::string name, const RendererGeometry &geometry,
                         const Camera &camera, const Options &options = {})
      : FullRenderer(std::move(name), geometry, camera, options,
                     RenderOutput::kDepth) {}
  FullBasicDepthRenderer(std::string name, const RendererGeometry &geometry,
                         const Intrinsics &intrinsics,
                         const Transform3fA &camera2world_pose,
                         const Options &options = {})
      : FullRenderer(std::move(name), geometry, intrinsics, camera2world_pose,
                     options, RenderOutput::kDepth) {}
};

class FullSilhouetteRenderer : public FullRenderer {
 public:
  using Options = SilhouetteRendererOptions;
  FullSilhouetteRenderer(std::string name, const RendererGeometry &geometry,
                         const Camera &camera, const Options &options = {});
  FullSilhouetteRenderer(std::string name, const RendererGeometry &geometry,
                         const Intrinsics &intrinsics,
                         const Transform3fA &camera2world_pose,
                         const Options &options = {});
  IDType id_type() const { return id_type_; }
  /// Ids of the last render, CV_8UC1.
  const cv::Mat &silhouette_image() const { return silhouette_image_; }

 protected:
  void AfterRender() override;

 private:
  IDType id_type_;
  cv::Mat silhouette_image_;
};

class FullNormalRenderer : public FullRenderer {
 public:
  using Options = RendererOptions;
  FullNormalRenderer(std::string name, const RendererGeometry &geometry,
                     const Camera &camera, const Options &options = {})
      : FullRenderer(std::move(name), geometry, camera, options,
                     RenderOutput::kNormal) {}
  FullNormalRenderer(std::string name, const RendererGeometry &geometry,
                     const Intrinsics &intrinsics,
                     const Transform3fA &camera2world_pose,
                     const Options &options = {})
      : FullRenderer(std::move(name), geometry, intrinsics, camera2world_pose,
                     options, RenderOutput::kNormal) {}
  const cv::Mat &normal_image() const { return normal_image_; }

 protected:
  void AfterRender() override { normal_image_ = NormalImage(); }

 private:
  cv::Mat normal_image_;
};

class FocusedBasicDepthRenderer : public FocusedRenderer {
 public:
  using Options = FocusedRendererOptions;
  FocusedBasicDepthRenderer(std::string name, const RendererGeometry &geometry,
                            const Camera &camera,
                            const std::vector<const Body *> &referenced_bodies,
                            const Options &options = {})
      : FocusedRenderer(std::move(name), geometry, camera, referenced_bodies,
                        options, RenderOutput::kDepth) {}
  FocusedBasicDepthRenderer(std::string name, const RendererGeometry &geometry,
                            const Intrinsics &intrinsics,
                            const Transform3fA &camera2world_pose,
                            const std::vector<const Body *> &referenced_bodies,
                            const Options &options = {})
      : FocusedRenderer(std::move(name), geometry, intrinsics,
                        camera2world_pose, referenced_bodies, options,
                        RenderOutput::kDepth) {}
};

class FocusedSilhouetteRenderer : public FocusedRenderer {
 public:
  using Options = FocusedSilhouetteRendererOptions;
  FocusedSilhouetteRenderer(std::string name, const RendererGeometry &geometry,
                            const Camera &camera,
                            const std::vector<const Body *> &referenced_bodies,
                            const Options &options = {});
  FocusedSilhouetteRenderer(std::string name, const RendererGeometry &geometry,
                            const Intrinsics &intrinsics,
                            const Transform3fA &camera2world_pose,
                            const std::vector<const Body *> &referenced_bodies,
                            const Options &options = {});
  IDType id_type() const { return id_type_; }
  /// Ids of the last render (focused image), CV_8UC1.
  const cv::Mat &focused_silhouette_image() const { return silhouette_image_; }

 protected:
  void AfterRender() override;

 private:
  IDType id_type_;
  cv::Mat silhouette_image_;
};

class FocusedNormalRenderer : public FocusedRenderer {
 public:
  using Options = FocusedRendererOptions;
  FocusedNormalRenderer(std::string name, const RendererGeometry &geometry,
                        const Camera &camera,
                        const std::vector<const Body *> &referenced_bodies,
                        const Options &options = {})
      : FocusedRenderer(std::move(name), geometry, camera, referenced_bodies,
                        options, RenderOutput::kNormal) {}
  FocusedNormalRenderer(std::string name, const RendererGeometry &geometry,
                        const Intrinsics &intrinsics,
                        const Transform3fA &camera2world_pose,
                        const std::vector<const Body *> &referenced_bodies,
                        const Options &options = {})
      : FocusedRenderer(std::move(name), geometry, intrinsics,
                        camera2world_pose, referenced_bodies, options,
                        RenderOutput::kNormal) {}
  const cv::Mat &focused_normal_image() const { return normal_image_; }

 protected:
  void AfterRender() override { normal_image_ = NormalImage(); }

 private:
  cv::Mat normal_image_;
};

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_RENDERER_H_
