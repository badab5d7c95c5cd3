// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/render/renderer.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace kinetrack {

namespace {
// Exact image-coordinate bounds of a sphere (centre a along the image axis,
// depth z, radius r) under perspective: the extreme values come from the
// planes through the camera's other axis that touch the sphere.
void SphereBounds(float a, float z, float r, float f, float pp, float *low,
                  float *high) {
  const float distance = std::sqrt(a * a + z * z);
  const float infinity = std::numeric_limits<float>::infinity();
  if (distance <= r) {
    *low = -infinity;
    *high = infinity;
    return;
  }
  const float center = std::atan2(a, z);
  const float half = std::asin(r / distance);
  const float lo = center - half, hi = center + half;
  *low = lo <= -kPi / 2 ? -infinity : f * std::tan(lo) + pp;
  *high = hi >= kPi / 2 ? infinity : f * std::tan(hi) + pp;
}
}  // namespace

void RendererOptions::Validate() const {
  if (!(std::isfinite(z_min) && z_min > 0.0f))
    throw Error(
        "must be a positive distance in metres, got " + std::to_string(z_min),
        {}, "z_min");
  if (!(std::isfinite(z_max) && z_max > z_min))
    throw Error("must be larger than z_min (" + std::to_string(z_min) +
                    "), got " + std::to_string(z_max),
                {}, "z_max");
  if (!(std::isfinite(rerender_displacement) && rerender_displacement >= 0.0f))
    throw Error(
        "must be >= 0 pixels, got " + std::to_string(rerender_displacement), {},
        "rerender_displacement");
}

void FocusedRendererOptions::Validate() const {
  RendererOptions::Validate();
  if (image_size < 8 || image_size > 8192)
    throw Error("must be in 8..8192 pixels, got " + std::to_string(image_size),
                {}, "image_size");
  if (!(std::isfinite(rerender_view_angle) && rerender_view_angle >= 0.0f &&
        rerender_view_angle <= 90.0f))
    throw Error(
        "must be in 0..90 degrees, got " + std::to_string(rerender_view_angle),
        {}, "rerender_view_angle");
}

// id_type is an IDType: every value is valid (a metafile's other numbers are
// rejected as it is read, MetafileEnum<IDType>).
void SilhouetteRendererOptions::Validate() const {
  RendererOptions::Validate();
}

void FocusedSilhouetteRendererOptions::Validate() const {
  FocusedRendererOptions::Validate();
}

// ---------------------------------------------------------------------------

Renderer::Renderer(std::string name, const RendererGeometry &geometry,
                   const Camera *camera, const Intrinsics &intrinsics,
                   const Transform3fA &camera2world_pose,
                   const RendererOptions &options, RenderOutput output)
    : name_(std::move(name)),
      geometry_(&geometry),
      camera_(camera),
      camera_intrinsics_(intrinsics),
      output_(output) {
  options.Validate();
  try {
    intrinsics.Validate();
  } catch (const Error &error) {
    throw error.WithContext("renderer '" + name_ + "'");
  }
  view_.z_min = options.z_min;
  view_.z_max = options.z_max;
  rerender_displacement_ = options.rerender_displacement;
  view_.intrinsics = intrinsics;
  set_camera2world_pose(camera2world_pose);
  backend_ = CreateRasterBackend(options.render_backend);
}

Renderer::~Renderer() = default;

void Renderer::set_camera2world_pose(const Transform3fA &camera2world_pose) {
  camera2world_pose_ = camera2world_pose;
  view_.world2camera_pose = camera2world_pose.inverse();
}

void Renderer::StartRendering(bool force) {
  if (camera_) set_camera2world_pose(camera_->camera2world_pose());
  if (!force && rerender_displacement_ > 0.0f && n_renders_ > 0 &&
      !MovedSinceLastRender()) {
    ++n_skipped_renders_;
    return;
  }
  if (PrepareView()) {
    backend_->Render(*geometry_, view_, &buffer_);
  } else {
    buffer_.Resize(view_.intrinsics.width, view_.intrinsics.height);
    buffer_.Clear();
  }
  AfterRender();
  ++n_renders_;
  last_render_invalid_ = false;
  rendered_bodies_ = geometry_->bodies();
  rendered_body2camera_poses_.resize(rendered_bodies_.size());
  rendered_anchor_ = -1;
  const Body *anchor = RerenderAnchor();
  for (size_t i = 0; i < rendered_bodies_.size(); ++i) {
    rendered_body2camera_poses_[i] =
        view_.world2camera_pose * rendered_bodies_[i]->body2world_pose();
    if (rendered_bodies_[i] == anchor) rendered_anchor_ = static_cast<int>(i);
  }
  rendered_intrinsics_ = view_.intrinsics;
}

const Transform3fA *Renderer::RenderedBody2CameraPose(const Body &body) const {
  for (size_t i = 0; i < rendered_bodies_.size(); ++i)
    if (rendered_bodies_[i] == &body) return &rendered_body2camera_poses_[i];
  return nullptr;
}

// A bound on how far (in rendered pixels) any point of any body's bounding
// sphere moved in the image since the last render. With an anchor, poses are
// compared after carrying the scene back along with the anchor's motion
// (what lookups by body point follow); what remains is the motion of the
// other bodies relative to it, their parallax and the change of the view:
// seen from the anchor, the camera centre moved by `camera_shift`, which
// turns the view onto it and shifts a body at distance d from the anchor's
// centre by at most about camera_shift d / z.
bool Renderer::MovedSinceLastRender() const {
  if (last_render_invalid_ || geometry_->bodies() != rendered_bodies_)
    return true;
  const Intrinsics &k = rendered_intrinsics_;
  const float f = std::max(k.f_u, k.f_v);
  Transform3fA follow = Transform3fA::Identity();  // current -> rendered frame
  Eigen::Vector3f anchor_center = Eigen::Vector3f::Zero();
  float camera_shift = 0.0f;
  if (rendered_anchor_ >= 0) {
    const Transform3fA &old_anchor =
        rendered_body2camera_poses_[rendered_anchor_];
    follow =
        old_anchor * (view_.world2camera_pose *
                      rendered_bodies_[rendered_anchor_]->body2world_pose())
                         .inverse();
    anchor_center = old_anchor.translation();
    camera_shift = follow.translation().norm();
    // The turn of the direction from the anchor to the camera, plus the
    // change of perspective (relative shape change radius / distance times
    // the relative change of distance) as an equivalent angle.
    const Eigen::Vector3f to_old_camera = -anchor_center;
    const Eigen::Vector3f to_camera = follow.translation() - anchor_center;
    const float distance = to_old_camera.norm();
    const float new_distance = to_camera.norm();
    if (!(distance > 0.0f && new_distance > 0.0f)) return true;
    const float turn = std::atan2(to_old_camera.cross(to_camera).norm(),
                                  to_old_camera.dot(to_camera));
    const float radius =
        0.5f * rendered_bodies_[rendered_anchor_]->maximum_body_diameter();
    const float perspective =
        radius / distance * std::abs(new_distance - distance) / distance;
    if (turn + perspective > RerenderViewAngle()) return true;
  }
  // Whether a sphere can reach into the rendered image.
  auto may_be_seen = [&](const Eigen::Vector3f &center, float radius) {
    if (center.z() - radius <= view_.z_min) return true;
    float low_u, high_u, low_v, high_v;
    SphereBounds(center.x(), center.z(), radius, k.f_u, k.pp_x, &low_u,
                 &high_u);
    SphereBounds(center.y(), center.z(), radius, k.f_v, k.pp_y, &low_v,
                 &high_v);
    return high_u >= -0.5f && low_u <= k.width - 0.5f && high_v >= -0.5f &&
           low_v <= k.height - 0.5f;
  };
  for (size_t i = 0; i < rendered_bodies_.size(); ++i) {
    const Body &body = *rendered_bodies_[i];
    const Transform3fA &old_pose = rendered_body2camera_poses_[i];
    const Transform3fA current_pose =
        view_.world2camera_pose * body.body2world_pose();
    const Transform3fA new_pose = follow * current_pose;
    const Eigen::Vector3f center = old_pose.translation();
    const float radius = 0.5f * body.maximum_body_diameter();
    auto in_depth_range = [&](float z) {
      return z + radius >= view_.z_min && z - radius <= view_.z_max;
    };
    const float new_z = new_pose.translation().z();
    const bool was_in = in_depth_range(center.z());
    if (was_in != in_depth_range(current_pose.translation().z()) ||
        was_in != in_depth_range(new_z))
      return true;
    if (!was_in) continue;  // not drawn before or now
    if (!may_be_seen(center, radius) &&
        !may_be_seen(new_pose.translation(), radius))
      continue;  // outside the rendered image before and after
    const float z_near = std::min(center.z(), new_z) - radius;
    if (z_near < view_.z_min) return true;  // clipped by the near plane
    // Camera-frame motion D = new * old^-1.
    const Eigen::Matrix3f rotation =
        new_pose.linear() * old_pose.linear().transpose();
    // x = center + y, |y| <= radius: D x - x = (new centre - centre) +
    // (R - I) y, and |(R - I) y| <= angle |y|.
    const float angle = RotationAngle(rotation);
    const float motion =
        (new_pose.translation() - center).norm() + angle * radius;
    // Projection u = f x / z moves by at most f / z (|dx| + |x / z| |dz|).
    const float lateral = (center.head<2>().norm() + radius) / z_near;
    const float parallax =
        camera_shift * (center - anchor_center).norm() / z_near;
    if (f * (motion * (1.0f + lateral) + parallax) / z_near >
        rerender_displacement_)
      return true;
  }
  return false;
}

namespace {
bool NearestPixel(const VisibilityBuffer &buffer, const Eigen::Vector2f &p,
                  int *index) {
  if (!(std::isfinite(p.x()) && std::isfinite(p.y()))) return false;
  const int u = static_cast<int>(std::lround(p.x()));
  const int v = static_cast<int>(std::lround(p.y()));
  if (!buffer.Contains(u, v)) return false;
  *index = buffer.Index(u, v);
  return true;
}
}  // namespace

float Renderer::Depth(const Eigen::Vector2f &camera_pixel) const {
  int index;
  if (!NearestPixel(buffer_, CameraToRendered(camera_pixel), &index))
    return 0.0f;
  const float w = buffer_.inverse_depth[index];
  return w > 0.0f ? 1.0f / w : 0.0f;
}

Eigen::Vector3f Renderer::PointVector(
    const Eigen::Vector2f &camera_pixel) const {
  const float depth = Depth(camera_pixel);
  if (depth == 0.0f) return Eigen::Vector3f::Zero();
  return camera_intrinsics_.Unproject(camera_pixel.x(), camera_pixel.y(),
                                      depth);
}

const Body *Renderer::BodyAt(const Eigen::Vector2f &camera_pixel) const {
  int index;
  if (!NearestPixel(buffer_, CameraToRendered(camera_pixel), &index))
    return nullptr;
  const uint32_t primitive = buffer_.primitive[index];
  if (primitive == 0) return nullptr;
  return geometry_->bodies()[VisibilityBuffer::Slot(primitive)];
}

uint8_t Renderer::Id(const Eigen::Vector2f &camera_pixel,
                     IDType id_type) const {
  const Body *body = BodyAt(camera_pixel);
  return body ? body->id(id_type) : 0;
}

cv::Mat Renderer::DepthImage() const {
  cv::Mat image(buffer_.height, buffer_.width, CV_32FC1);
  for (int v = 0; v < buffer_.height; ++v) {
    float *row = image.ptr<float>(v);
    for (int u = 0; u < buffer_.width; ++u) row[u] = buffer_.Depth(u, v);
  }
  return image;
}

cv::Mat Renderer::NormalizedDepthImage(float min_depth, float max_depth) const {
  cv::Mat image(buffer_.height, buffer_.width, CV_8UC1);
  const float range = std::max(max_depth - min_depth, 1e-6f);
  for (int v = 0; v < buffer_.height; ++v) {
    uint8_t *row = image.ptr<uint8_t>(v);
    for (int u = 0; u < buffer_.width; ++u) {
      const float depth = buffer_.Depth(u, v);
      const float t = depth > 0.0f ? 1.0f - (depth - min_depth) / range : 0.0f;
      row[u] = static_cast<uint8_t>(std::clamp(t, 0.0f, 1.0f) * 255.0f + 0.5f);
    }
  }
  return image;
}

cv::Mat Renderer::IdImage(IDType id_type) const {
  cv::Mat image;
  FillIdImage(id_type, &image);
  return image;
}

void Renderer::FillIdImage(IDType id_type, cv::Mat *image_out) const {
  // Ids per slot, looked up once per render.
  uint8_t ids[256] = {0};
  const auto &bodies = geometry_->bodies();
  for (size_t slot = 0; slot < bodies.size(); ++slot)
    ids[slot + 1] = bodies[slot]->id(id_type);
  image_out->create(buffer_.height, buffer_.width,
                    CV_8UC1);  // reuses its memory
  cv::Mat &image = *image_out;
  // Outside the buffer's dirty rectangle every pixel is background.
  const int u_min = std::max(buffer_.dirty_u_min, 0);
  const int u_max = std::min(buffer_.dirty_u_max, buffer_.width - 1);
  const int v_min = std::max(buffer_.dirty_v_min, 0);
  const int v_max = std::min(buffer_.dirty_v_max, buffer_.height - 1);
  const uint32_t *primitive = buffer_.primitive.data();
  for (int v = 0; v < buffer_.height; ++v) {
    uint8_t *row = image.ptr<uint8_t>(v);
    if (v < v_min || v > v_max || u_min > u_max) {
      std::fill_n(row, buffer_.width, uint8_t{0});
      continue;
    }
    std::fill_n(row, u_min, uint8_t{0});
    const uint32_t *in = primitive + v * buffer_.width;
    for (int u = u_min; u <= u_max; ++u) row[u] = ids[in[u] >> 24];
    std::fill_n(row + u_max + 1, buffer_.width - 1 - u_max, uint8_t{0});
  }
}

Eigen::Vector3f Renderer::FaceNormal(uint32_t primitive) const {
  const Body &body = *geometry_->bodies()[VisibilityBuffer::Slot(primitive)];
  const Mesh &mesh = body.mesh();
  const auto &triangle = mesh.triangles[VisibilityBuffer::Triangle(primitive)];
  const Eigen::Vector3f a = mesh.vertices[triangle[0]],
                        b = mesh.vertices[triangle[1]],
                        c = mesh.vertices[triangle[2]];
  const Eigen::Matrix3f rotation =
      view_.world2camera_pose.linear() * body.geometry2world_pose().linear();
  return (rotation * (b - a).cross(c - a)).normalized();
}

cv::Mat Renderer::NormalImage() const {
  cv::Mat image(buffer_.height, buffer_.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < buffer_.height; ++v) {
    cv::Vec3b *row = image.ptr<cv::Vec3b>(v);
    for (int u = 0; u < buffer_.width; ++u) {
      const uint32_t primitive = buffer_.primitive[buffer_.Index(u, v)];
      if (!primitive) continue;
      const Eigen::Vector3f n = FaceNormal(primitive);
      for (int k = 0; k < 3; ++k)
        row[u][k] = static_cast<uint8_t>(
            std::clamp(127.5f * (1.0f - n(k)), 0.0f, 255.0f));
    }
  }
  return image;
}

cv::Mat Renderer::ShadedImage(cv::Mat *mask) const {
  cv::Mat image(buffer_.height, buffer_.width, CV_8UC3, cv::Scalar(0, 0, 0));
  if (mask)
    *mask = cv::Mat(buffer_.height, buffer_.width, CV_8UC1, cv::Scalar(0));
  const Intrinsics &k = view_.intrinsics;
  for (int v = 0; v < buffer_.height; ++v) {
    cv::Vec3b *row = image.ptr<cv::Vec3b>(v);
    for (int u = 0; u < buffer_.width; ++u) {
      const uint32_t primitive = buffer_.primitive[buffer_.Index(u, v)];
      if (!primitive) continue;
      const Eigen::Vector3f ray =
          Eigen::Vector3f((u - k.pp_x) / k.f_u, (v - k.pp_y) / k.f_v, 1.0f)
              .normalized();
      const float shade = std::abs(FaceNormal(primitive).dot(ray));
      const uint8_t value = static_cast<uint8_t>(40.0f + 215.0f * shade);
      row[u] = cv::Vec3b(value, value, value);
      if (mask) mask->at<uint8_t>(v, u) = 255;
    }
  }
  return image;
}

// ---------------------------------------------------------------------------

FullRenderer::FullRenderer(std::string name, const RendererGeometry &geometry,
                           const Camera &camera, const RendererOptions &options,
                           RenderOutput output)
    : Renderer(std::move(name), geometry, &camera, camera.intrinsics(),
               camera.camera2world_pose(), options, output) {}

FullRenderer::FullRenderer(std::string name, const RendererGeometry &geometry,
                           const Intrinsics &intrinsics,
                           const Transform3fA &camera2world_pose,
                           const RendererOptions &options, RenderOutput output)
    : Renderer(std::move(name), geometry, nullptr, intrinsics,
               camera2world_pose, options, output) {}

bool FullRenderer::PrepareView() {
  view_.intrinsics = camera_intrinsics();
  return true;
}

// ---------------------------------------------------------------------------

FocusedRenderer::FocusedRenderer(
    std::string name, const RendererGeometry &geometry, const Camera &camera,
    const std::vector<const Body *> &referenced_bodies,
    const FocusedRendererOptions &options, RenderOutput output)
    : Renderer(std::move(name), geometry, &camera, camera.intrinsics(),
               camera.camera2world_pose(), (options.Validate(), options),
               output),
      image_size_(options.image_size),
      rerender_view_angle_(options.rerender_view_angle * kPi / 180.0f) {
  for (const Body *body : referenced_bodies) AddReferencedBody(*body);
  view_.intrinsics = {1.0f, 1.0f, 0.0f, 0.0f, image_size_, image_size_};
}

FocusedRenderer::FocusedRenderer(
    std::string name, const RendererGeometry &geometry,
    const Intrinsics &intrinsics, const Transform3fA &camera2world_pose,
    const std::vector<const Body *> &referenced_bodies,
    const FocusedRendererOptions &options, RenderOutput output)
    : Renderer(std::move(name), geometry, nullptr, intrinsics,
               camera2world_pose, (options.Validate(), options), output),
      image_size_(options.image_size),
      rerender_view_angle_(options.rerender_view_angle * kPi / 180.0f) {
  for (const Body *body : referenced_bodies) AddReferencedBody(*body);
  view_.intrinsics = {1.0f, 1.0f, 0.0f, 0.0f, image_size_, image_size_};
}

void FocusedRenderer::AddReferencedBody(const Body &body) {
  if (!renderer_geometry().HasBody(body))
    throw Error("focused renderer '" + name() + "' references body '" +
                body.name() +
                "', which is not part of its renderer geometry '" +
                renderer_geometry().name() + "'");
  if (IsBodyReferenced(body.name())) return;
  referenced_bodies_.push_back(&body);
  InvalidateLastRender();  // the crop changes
}

void FocusedRenderer::RequireReferencedBody(const Body &body,
                                            const std::string &user,
                                            const std::string &role) {
  if (!IsBodyReferenced(body.name()))
    throw Error(user + ": its " + role + " '" + name() +
                "' must reference body '" + body.name() + "'");
  required_bodies_.emplace_back(body.name(), user);
}

bool FocusedRenderer::RemoveReferencedBody(const std::string &body_name) {
  for (const auto &[required, user] : required_bodies_)
    if (required == body_name)
      throw Error("renderer '" + name() + "': body '" + body_name +
                  "' cannot be removed, " + user +
                  " needs it (it was built on this renderer)");
  const auto it =
      std::find_if(referenced_bodies_.begin(), referenced_bodies_.end(),
                   [&](const Body *b) { return b->name() == body_name; });
  if (it == referenced_bodies_.end()) return false;
  referenced_bodies_.erase(it);
  InvalidateLastRender();  // the crop changes
  return true;
}

bool FocusedRenderer::IsBodyReferenced(const std::string &body_name) const {
  return std::any_of(referenced_bodies_.begin(), referenced_bodies_.end(),
                     [&](const Body *b) { return b->name() == body_name; });
}

bool FocusedRenderer::IsBodyVisible(const std::string &body_name) const {
  return std::any_of(visible_bodies_.begin(), visible_bodies_.end(),
                     [&](const Body *b) { return b->name() == body_name; });
}

bool FocusedRenderer::PrepareView() {
  const Intrinsics &k = camera_intrinsics();
  const float image_low_u = -0.5f, image_high_u = k.width - 0.5f;
  const float image_low_v = -0.5f, image_high_v = k.height - 0.5f;
  float low_u = std::numeric_limits<float>::infinity(), high_u = -low_u;
  float low_v = low_u, high_v = -low_u;
  visible_bodies_.clear();
  for (const Body *body : referenced_bodies_) {
    const Eigen::Vector3f center =
        world2camera_pose() * body->body2world_pose().translation();
    const float radius = 0.5f * body->maximum_body_diameter();
    if (center.z() + radius < z_min() || center.z() - radius > z_max())
      continue;
    float body_low_u, body_high_u, body_low_v, body_high_v;
    SphereBounds(center.x(), center.z(), radius, k.f_u, k.pp_x, &body_low_u,
                 &body_high_u);
    SphereBounds(center.y(), center.z(), radius, k.f_v, k.pp_y, &body_low_v,
                 &body_high_v);
    if (center.z() <= 0.0f && std::isfinite(body_low_u) &&
        std::isfinite(body_low_v))
      continue;
    if (body_high_u < image_low_u || body_low_u > image_high_u ||
        body_high_v < image_low_v || body_low_v > image_high_v)
      continue;
    visible_bodies_.push_back(body);
    low_u = std::min(low_u, body_low_u);
    high_u = std::max(high_u, body_high_u);
    low_v = std::min(low_v, body_low_v);
    high_v = std::max(high_v, body_high_v);
  }
  if (visible_bodies_.empty()) return false;
  crop_clipped_ = low_u < image_low_u || high_u > image_high_u ||
                  low_v < image_low_v || high_v > image_high_v;
  // Only the part inside the camera image is useful.
  low_u = std::max(low_u, image_low_u);
  high_u = std::min(high_u, image_high_u);
  low_v = std::max(low_v, image_low_v);
  high_v = std::min(high_v, image_high_v);
  const float size =
      std::max({high_u - low_u, high_v - low_v, 1.0f}) * kSafetyMargin;
  scale_ = static_cast<float>(image_size_) / size;
  corner_u_ = 0.5f * (low_u + high_u) - 0.5f * size;
  corner_v_ = 0.5f * (low_v + high_v) - 0.5f * size;
  view_.intrinsics = {k.f_u * scale_,
                      k.f_v * scale_,
                      (k.pp_x - corner_u_) * scale_,
                      (k.pp_y - corner_v_) * scale_,
                      image_size_,
                      image_size_};
  return true;
}

const Body *FocusedRenderer::RerenderAnchor() const {
  if (!(rerender_view_angle_ > 0.0f) || crop_clipped_ ||
      visible_bodies_.empty())
    return nullptr;
  return visible_bodies_.front();
}

// ---------------------------------------------------------------------------

FullSilhouetteRenderer::FullSilhouetteRenderer(std::string name,
                                               const RendererGeometry &geometry,
                                               const Camera &camera,
                                               const Options &options)
    : FullRenderer(std::move(name), geometry, camera,
                   (options.Validate(), options), RenderOutput::kSilhouette),
      id_type_(options.id_type) {}

FullSilhouetteRenderer::FullSilhouetteRenderer(
    std::string name, const RendererGeometry &geometry,
    const Intrinsics &intrinsics, const Transform3fA &camera2world_pose,
    const Options &options)
    : FullRenderer(std::move(name), geometry, intrinsics, camera2world_pose,
                   (options.Validate(), options), RenderOutput::kSilhouette),
      id_type_(options.id_type) {}

void FullSilhouetteRenderer::AfterRender() {
  FillIdImage(id_type_, &silhouette_image_);
}

FocusedSilhouetteRenderer::FocusedSilhouetteRenderer(
    std::string name, const RendererGeometry &geometry, const Camera &camera,
    const std::vector<const Body *> &referenced_bodies, const Options &options)
    : FocusedRenderer(std::move(name), geometry, camera, referenced_bodies,
                      (options.Validate(), options), RenderOutput::kSilhouette),
      id_type_(options.id_type) {}

FocusedSilhouetteRenderer::FocusedSilhouetteRenderer(
    std::string name, const RendererGeometry &geometry,
    const Intrinsics &intrinsics, const Transform3fA &camera2world_pose,
    const std::vector<const Body *> &referenced_bodies, const Options &options)
    : FocusedRenderer(std::move(name), geometry, intrinsics, camera2world_pose,
                      referenced_bodies, (options.Validate(), options),
                      RenderOutput::kSilhouette),
      id_type_(options.id_type) {}

void FocusedSilhouetteRenderer::AfterRender() {
  FillIdImage(id_type_, &silhouette_image_);
}

}  // namespace kinetrack
