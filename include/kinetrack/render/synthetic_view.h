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
  int supersampling = 3;  ///< samples per pixel and axis for anti-aliasing
  ShadingOptions shading;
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

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_SYNTHETIC_VIEW_H_
