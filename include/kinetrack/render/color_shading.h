// SPDX-License-Identifier: MIT
// Textured color images from a renderer's visibility buffer (used to render
// synthetic sequences): per pixel, the exact ray-triangle intersection gives
// perspective-correct texture coordinates and smooth normals.
#ifndef KINETRACK_RENDER_COLOR_SHADING_H_
#define KINETRACK_RENDER_COLOR_SHADING_H_

#include <kinetrack/render/renderer.h>

#include <opencv2/core/mat.hpp>

namespace kinetrack {

struct ShadingOptions {
  /// Direction towards the light, camera frame (normalized internally).
  Eigen::Vector3f light_direction{0.3f, -0.5f, -1.0f};
  Eigen::Vector3f light_color{1.0f, 1.0f, 1.0f};  ///< RGB multiplier
  float ambient = 0.4f;     ///< weight of the unlit texture colour
  float diffuse = 0.6f;     ///< weight of Lambert's term
  float specular = 0.15f;   ///< weight of the Blinn-Phong highlight
  float shininess = 24.0f;  ///< exponent of the highlight
};

/// Shades the last render of `renderer`: `color` receives CV_32FC3 BGR in
/// [0, 1] (black background), `alpha` CV_32FC1 (1 where a body is seen).
/// Bodies must have been loaded with textures to show them; otherwise their
/// materials' diffuse colors are used.
void ShadeColorImage(const Renderer &renderer, const ShadingOptions &options,
                     cv::Mat *color, cv::Mat *alpha);

/// The same for the pixels of `region` only (clipped to the image; an empty
/// region gives empty images): `color` and `alpha` are the region's size,
/// their pixel (0, 0) the region's corner. The region that holds everything
/// the last render drew is DrawnRegion(renderer).
void ShadeColorImage(const Renderer &renderer, const ShadingOptions &options,
                     const cv::Rect &region, cv::Mat *color, cv::Mat *alpha);

/// A rectangle that holds every pixel of the last render of `renderer` that
/// shows a body (the whole image where a body came too near to bound it).
cv::Rect DrawnRegion(const Renderer &renderer);

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_COLOR_SHADING_H_
