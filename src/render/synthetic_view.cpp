// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/types.h>
#include <kinetrack/render/synthetic_view.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace kinetrack {

void SyntheticViewOptions::Validate() const {
  if (supersampling < 1 || supersampling > 8)
    throw Error("supersampling must be in 1..8, got " +
                std::to_string(supersampling));
}

SyntheticViewRenderer::SyntheticViewRenderer(
    const RendererGeometry &geometry, const Intrinsics &intrinsics,
    const SyntheticViewOptions &options)
    : intrinsics_(intrinsics), options_(options) {
  options_.Validate();
  intrinsics_.Validate();
  const float s = static_cast<float>(options_.supersampling);
  // Pixel centres: camera pixel u covers supersampled pixels
  // s*u .. s*u + s - 1, whose mean is s*u + (s - 1)/2.
  const Intrinsics supersampled{intrinsics.f_u * s,
                                intrinsics.f_v * s,
                                intrinsics.pp_x * s + 0.5f * (s - 1.0f),
                                intrinsics.pp_y * s + 0.5f * (s - 1.0f),
                                intrinsics.width * options_.supersampling,
                                intrinsics.height * options_.supersampling};
  supersampled_ = std::make_unique<FullBasicDepthRenderer>(
      "synthetic_color", geometry, supersampled, Transform3fA::Identity());
  native_ = std::make_unique<FullSilhouetteRenderer>(
      "synthetic_depth", geometry, intrinsics, Transform3fA::Identity());
}

void SyntheticViewRenderer::Render(const Transform3fA &camera2world_pose,
                                   const cv::Mat &background, cv::Mat *color,
                                   cv::Mat *depth, cv::Mat *ids) {
  if (background.empty() || background.type() != CV_8UC3)
    throw Error("synthetic view: the background must be a non-empty BGR image");
  supersampled_->set_camera2world_pose(camera2world_pose);
  supersampled_->StartRendering();
  ShadeColorImage(*supersampled_, options_.shading, &shaded_, &alpha_);
  const cv::Size size(supersampled_->view().intrinsics.width,
                      supersampled_->view().intrinsics.height);
  cv::Mat background_large;
  cv::resize(background, background_large, size, 0, 0, cv::INTER_LINEAR);
  cv::Mat composed(size, CV_32FC3);
  for (int v = 0; v < size.height; ++v) {
    const cv::Vec3b *b = background_large.ptr<cv::Vec3b>(v);
    const cv::Vec3f *c = shaded_.ptr<cv::Vec3f>(v);
    const float *a = alpha_.ptr<float>(v);
    cv::Vec3f *out = composed.ptr<cv::Vec3f>(v);
    for (int u = 0; u < size.width; ++u) {
      const float w = a[u];
      for (int k = 0; k < 3; ++k)
        out[u][k] = w * c[u][k] * 255.0f + (1.0f - w) * b[u][k];
    }
  }
  cv::Mat downsampled;
  cv::resize(composed, downsampled,
             cv::Size(intrinsics_.width, intrinsics_.height), 0, 0,
             cv::INTER_AREA);
  downsampled.convertTo(*color, CV_8UC3);
  if (depth || ids) {
    native_->set_camera2world_pose(camera2world_pose);
    native_->StartRendering();
    if (depth) *depth = native_->DepthImage();
    if (ids) *ids = native_->silhouette_image().clone();
  }
}

cv::Mat SimulateDepthSensor(const cv::Mat &depth_metres,
                            const DepthNoiseOptions &options, uint32_t seed) {
  if (depth_metres.type() != CV_32FC1)
    throw Error("SimulateDepthSensor expects CV_32FC1 metric depth");
  std::mt19937 generator(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  cv::Mat out(depth_metres.size(), CV_16UC1, cv::Scalar(0));
  const int rows = depth_metres.rows, cols = depth_metres.cols;
  for (int v = 0; v < rows; ++v) {
    const float *row = depth_metres.ptr<float>(v);
    uint16_t *out_row = out.ptr<uint16_t>(v);
    for (int u = 0; u < cols; ++u) {
      const float z = row[u];
      // Draw every random number for every pixel, so that the noise of a
      // pixel does not depend on its neighbours' content.
      const float noise = normal(generator);
      const float edge_draw = uniform(generator),
                  random_draw = uniform(generator);
      if (z <= 0.0f) continue;
      bool edge = false;
      for (const auto &[du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int x = u + du, y = v + dv;
        if (x < 0 || y < 0 || x >= cols || y >= rows) continue;
        const float neighbour = depth_metres.at<float>(y, x);
        edge |= neighbour <= 0.0f ||
                std::abs(neighbour - z) > options.edge_threshold;
      }
      if (edge && edge_draw < options.edge_dropout) continue;
      if (random_draw < options.random_dropout) continue;
      const float sigma =
          options.sigma_base + options.sigma_quadratic * Square(z - 0.4f);
      const float measured = z + sigma * noise;
      const float value = std::round(measured / options.depth_scale);
      if (value >= 1.0f && value < 65535.0f)
        out_row[u] = static_cast<uint16_t>(value);
    }
  }
  return out;
}

}  // namespace kinetrack
