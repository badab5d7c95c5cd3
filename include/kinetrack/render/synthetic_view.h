// SPDX-License-Identifier: MIT
// Photo-realistic-enough synthetic camera images: textured, shaded bodies
// composited over a background photo with anti-aliased edges, plus exact
// metric depth. Used by tests and by `kinetrack synth`.
#ifndef KINETRACK_RENDER_SYNTHETIC_VIEW_H_
#define KINETRACK_RENDER_SYNTHETIC_VIEW_H_

#include <kinetrack/render/color_shading.h>
#include <kinetrack/render/renderer.h>

#include <memory>
#include <opencv2/core/mat.hpp>

namespace kinetrack {

struct SyntheticViewOptions {
  int supersampling = 3;   ///< samples per pixel and axis for anti-aliasing
  ShadingOptions shading;  ///< light and material
  void Validate() const;
};

class SyntheticViewRenderer {
 public:
  SyntheticViewRenderer(const RendererGeometry &geometry,
                        const Intrinsics &intrinsics,
                        const SyntheticViewOptions &options = {});

  /// Renders the geometry's bodies at their current poses seen from
  /// `camera2world_pose`. `background` (BGR, any size) is resized to fill the
  /// image. `color` receives BGR CV_8UC3; `depth` (optional) CV_32FC1 metres
  /// with 0 where no body is seen; `ids` (optional) the body id per pixel.
  void Render(const Transform3fA &camera2world_pose, const cv::Mat &background,
              cv::Mat *color, cv::Mat *depth = nullptr, cv::Mat *ids = nullptr);

  const Intrinsics &intrinsics() const { return intrinsics_; }
  void set_shading(const ShadingOptions &shading) {
    options_.shading = shading;
  }

 private:
  Intrinsics intrinsics_;
  SyntheticViewOptions options_;
  std::unique_ptr<FullBasicDepthRenderer> supersampled_;
  std::unique_ptr<FullSilhouetteRenderer> native_;
  cv::Mat shaded_, alpha_;
};

/// A structured-light / time-of-flight style depth sensor: axial noise that
/// grows quadratically with distance (Nguyen et al., 3DIMPVT 2012, for the
/// Kinect: sigma = 1.2 mm + 1.9 mm * (z - 0.4 m)^2 / m^2), lost pixels at
/// depth discontinuities and random dropouts, quantization to depth_scale.
struct DepthNoiseOptions {
  float sigma_base = 0.0012f;       ///< m
  float sigma_quadratic = 0.0019f;  ///< m per (m - 0.4 m)^2
  float edge_threshold =
      0.02f;  ///< m depth step between neighbours that counts as an edge
  float edge_dropout = 0.7f;     ///< probability of losing a pixel at an edge
  float random_dropout = 0.02f;  ///< probability of losing any pixel
  float depth_scale = 0.001f;    ///< m per unit of the output image
};

/// Noisy CV_16UC1 depth (0 = no measurement) from exact metric depth
/// (CV_32FC1, 0 = nothing seen), deterministic for a given seed.
cv::Mat SimulateDepthSensor(const cv::Mat &depth_metres,
                            const DepthNoiseOptions &options, uint32_t seed);

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_SYNTHETIC_VIEW_H_
