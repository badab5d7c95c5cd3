// SPDX-License-Identifier: MIT
#include <kinetrack/render/color_shading.h>

#include <algorithm>
#include <cmath>

namespace kinetrack {
namespace {

// Bilinear, wrapping (OBJ texture coordinates repeat); v = 0 is the bottom.
Eigen::Vector3f SampleTexture(const cv::Mat &texture, float s, float t) {
  const int width = texture.cols, height = texture.rows;
  s -= std::floor(s);
  t -= std::floor(t);
  const float x = s * width - 0.5f;
  const float y = (1.0f - t) * height - 0.5f;
  const int x0 = static_cast<int>(std::floor(x)),
            y0 = static_cast<int>(std::floor(y));
  const float fx = x - x0, fy = y - y0;
  auto at = [&](int xi, int yi) -> Eigen::Vector3f {
    xi = ((xi % width) + width) % width;
    yi = ((yi % height) + height) % height;
    const cv::Vec3b &p = texture.at<cv::Vec3b>(yi, xi);
    return Eigen::Vector3f(p[0], p[1], p[2]) * (1.0f / 255.0f);  // BGR
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

}  // namespace

void ShadeColorImage(const Renderer &renderer, const ShadingOptions &options,
                     cv::Mat *color, cv::Mat *alpha) {
  const VisibilityBuffer &buffer = renderer.buffer();
  ShadeColorImage(renderer, options,
                  cv::Rect(0, 0, buffer.width, buffer.height), color, alpha);
}

cv::Rect DrawnRegion(const Renderer &renderer) {
  const VisibilityBuffer &buffer = renderer.buffer();
  const int u_min = std::max(buffer.dirty_u_min, 0),
            u_max = std::min(buffer.dirty_u_max, buffer.width - 1);
  const int v_min = std::max(buffer.dirty_v_min, 0),
            v_max = std::min(buffer.dirty_v_max, buffer.height - 1);
  if (u_max < u_min || v_max < v_min) return cv::Rect();
  return cv::Rect(u_min, v_min, u_max - u_min + 1, v_max - v_min + 1);
}

void ShadeColorImage(const Renderer &renderer, const ShadingOptions &options,
                     const cv::Rect &region_in, cv::Mat *color,
                     cv::Mat *alpha) {
  const VisibilityBuffer &buffer = renderer.buffer();
  const Intrinsics &k = renderer.view().intrinsics;
  const auto &bodies = renderer.renderer_geometry().bodies();
  const cv::Rect region =
      region_in & cv::Rect(0, 0, buffer.width, buffer.height);
  color->create(region.height, region.width, CV_32FC3);
  color->setTo(cv::Scalar::all(0));
  alpha->create(region.height, region.width, CV_32FC1);
  alpha->setTo(cv::Scalar::all(0));
  const Eigen::Vector3f light = options.light_direction.normalized();
  // Per slot: geometry -> camera.
  std::vector<Transform3fA> geometry2camera(bodies.size());
  for (size_t slot = 0; slot < bodies.size(); ++slot)
    geometry2camera[slot] =
        renderer.view().world2camera_pose * bodies[slot]->geometry2world_pose();

#pragma omp parallel for schedule(static)
  for (int v = region.y; v < region.y + region.height; ++v) {
    cv::Vec3f *color_row = color->ptr<cv::Vec3f>(v - region.y) - region.x;
    float *alpha_row = alpha->ptr<float>(v - region.y) - region.x;
    for (int u = region.x; u < region.x + region.width; ++u) {
      const uint32_t primitive = buffer.primitive[buffer.Index(u, v)];
      if (!primitive) continue;
      const int slot = VisibilityBuffer::Slot(primitive);
      const int index = VisibilityBuffer::Triangle(primitive);
      const Mesh &mesh = bodies[slot]->mesh();
      const auto &triangle = mesh.triangles[index];
      const Transform3fA &pose = geometry2camera[slot];
      const Eigen::Vector3f a = pose * mesh.vertices[triangle[0]];
      const Eigen::Vector3f b = pose * mesh.vertices[triangle[1]];
      const Eigen::Vector3f c = pose * mesh.vertices[triangle[2]];
      // Ray through the pixel centre meets the triangle's plane.
      const Eigen::Vector3f ray((u - k.pp_x) / k.f_u, (v - k.pp_y) / k.f_v,
                                1.0f);
      const Eigen::Vector3f edge1 = b - a, edge2 = c - a;
      const Eigen::Vector3f p = ray.cross(edge2);
      const float determinant = edge1.dot(p);
      if (std::abs(determinant) < 1e-20f) continue;
      const float inverse = 1.0f / determinant;
      const Eigen::Vector3f q = -a;  // ray origin (0) minus a
      float beta = q.dot(p) * inverse;
      float gamma = ray.dot(q.cross(edge1)) * inverse;
      beta = std::clamp(beta, 0.0f, 1.0f);
      gamma = std::clamp(gamma, 0.0f, 1.0f - beta);
      const float alpha_weight = 1.0f - beta - gamma;

      Eigen::Vector3f normal =
          pose.linear() * (alpha_weight * mesh.vertex_normals[triangle[0]] +
                           beta * mesh.vertex_normals[triangle[1]] +
                           gamma * mesh.vertex_normals[triangle[2]]);
      const Eigen::Vector3f face = edge1.cross(edge2);
      if (normal.squaredNorm() < 1e-12f) normal = face;
      normal.normalize();
      const Eigen::Vector3f view_direction = -ray.normalized();
      if (normal.dot(view_direction) < 0.0f)
        normal = -normal;  // seen from behind

      Eigen::Vector3f albedo(0.7f, 0.7f, 0.7f);
      bool textured = false;
      const int material_index =
          index < static_cast<int>(mesh.triangle_materials.size())
              ? mesh.triangle_materials[index]
              : -1;
      if (material_index >= 0) {
        const Material &material = mesh.materials[material_index];
        const Eigen::Vector3f kd = material.diffuse_color;
        albedo = Eigen::Vector3f(kd.z(), kd.y(), kd.x());  // RGB -> BGR
        if (!material.diffuse_texture.empty() &&
            !mesh.triangle_texcoords.empty()) {
          const auto &tc = mesh.triangle_texcoords[index];
          if (tc[0] >= 0 && tc[1] >= 0 && tc[2] >= 0) {
            const Eigen::Vector2f st = alpha_weight * mesh.texcoords[tc[0]] +
                                       beta * mesh.texcoords[tc[1]] +
                                       gamma * mesh.texcoords[tc[2]];
            albedo = SampleTexture(material.diffuse_texture, st.x(), st.y());
            textured = true;
          }
        }
      }
      if (!textured && mesh.vertex_colors.size() == mesh.vertices.size()) {
        const Eigen::Vector3f rgb =
            alpha_weight * mesh.vertex_colors[triangle[0]] +
            beta * mesh.vertex_colors[triangle[1]] +
            gamma * mesh.vertex_colors[triangle[2]];
        albedo = Eigen::Vector3f(rgb.z(), rgb.y(), rgb.x());  // RGB -> BGR
      }
      const float lambert = std::max(0.0f, normal.dot(light));
      const Eigen::Vector3f half = (light + view_direction).normalized();
      const float highlight =
          lambert > 0.0f
              ? std::pow(std::max(0.0f, normal.dot(half)), options.shininess)
              : 0.0f;
      const Eigen::Vector3f light_bgr(options.light_color.z(),
                                      options.light_color.y(),
                                      options.light_color.x());
      const Eigen::Vector3f shaded =
          (albedo * (options.ambient + options.diffuse * lambert) +
           Eigen::Vector3f::Constant(options.specular * highlight))
              .cwiseProduct(light_bgr);
      color_row[u] =
          cv::Vec3f(std::min(shaded.x(), 1.0f), std::min(shaded.y(), 1.0f),
                    std::min(shaded.z(), 1.0f));
      alpha_row[u] = 1.0f;
    }
  }
}

}  // namespace kinetrack
