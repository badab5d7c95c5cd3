// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/tracker/viewer.h>

#include <cstdlib>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

namespace kinetrack {
namespace {
bool DisplayAvailable() {
  const char *x11 = std::getenv("DISPLAY");
  const char *wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 && *x11) || (wayland && *wayland);
}
void ValidateDepthRange(float min_depth, float max_depth) {
  if (!(max_depth > min_depth))
    throw Error("must be larger than min_depth", {}, "max_depth");
}
}  // namespace

void ViewerOptions::Validate() const {
  if (save_images && save_directory.empty())
    throw Error("save_images is set but save_directory is empty", {},
                "save_directory");
  if (save_image_type.empty() || save_image_type.find('.') != std::string::npos)
    throw Error("must be a file extension such as png (no dot)", {},
                "save_image_type");
}

void DepthViewerOptions::Validate() const {
  ViewerOptions::Validate();
  ValidateDepthRange(min_depth, max_depth);
}

void NormalViewerOptions::Validate() const {
  ViewerOptions::Validate();
  if (!(opacity >= 0.0f && opacity <= 1.0f))
    throw Error("must be in [0, 1]", {}, "opacity");
}

void NormalDepthViewerOptions::Validate() const {
  NormalViewerOptions::Validate();
  ValidateDepthRange(min_depth, max_depth);
}

Viewer::Viewer(std::string name, const ViewerOptions &options)
    : name_(std::move(name)), options_(options) {
  options_.Validate();
}

bool Viewer::shows_window() const {
  return options_.display_images && DisplayAvailable();
}

void Viewer::StartSavingImages(const std::filesystem::path &directory,
                               const std::string &type) {
  options_.save_images = true;
  options_.save_directory = directory;
  options_.save_image_type = type;
  options_.Validate();
}

void Viewer::UpdateViewer(int save_index) {
  image_ = Draw();
  if (shows_window()) cv::imshow(name_, image_);
  if (options_.save_images)
    WriteImage(options_.save_directory /
                   (name_ + "_image_" + std::to_string(save_index) + "." +
                    options_.save_image_type),
               image_);
}

void BlendOverlay(const cv::Mat &overlay, const cv::Mat &mask, float opacity,
                  cv::Mat *image) {
  for (int v = 0; v < image->rows; ++v) {
    cv::Vec3b *out = image->ptr<cv::Vec3b>(v);
    const cv::Vec3b *in = overlay.ptr<cv::Vec3b>(v);
    const uint8_t *m = mask.ptr<uint8_t>(v);
    for (int u = 0; u < image->cols; ++u) {
      if (!m[u]) continue;
      for (int k = 0; k < 3; ++k)
        out[u][k] = static_cast<uint8_t>((1.0f - opacity) * out[u][k] +
                                         opacity * in[u][k] + 0.5f);
    }
  }
}

ImageColorViewer::ImageColorViewer(std::string name, const ColorCamera &camera,
                                   const Options &options)
    : Viewer(std::move(name), options), camera_(&camera) {}

std::unique_ptr<ImageColorViewer> ImageColorViewer::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const ColorCamera &camera) {
  return std::make_unique<ImageColorViewer>(
      name, camera, ReadOptionsFromMetafile<Options>(path, name));
}

cv::Mat ImageColorViewer::Draw() { return camera_->image().clone(); }

ImageDepthViewer::ImageDepthViewer(std::string name, const DepthCamera &camera,
                                   const Options &options)
    : Viewer(std::move(name), (options.Validate(), options)),
      camera_(&camera),
      depth_options_(options) {}

std::unique_ptr<ImageDepthViewer> ImageDepthViewer::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const DepthCamera &camera) {
  return std::make_unique<ImageDepthViewer>(
      name, camera, ReadOptionsFromMetafile<Options>(path, name));
}

cv::Mat ImageDepthViewer::Draw() {
  cv::Mat image;
  cv::cvtColor(camera_->NormalizedDepthImage(depth_options_.min_depth,
                                             depth_options_.max_depth),
               image, cv::COLOR_GRAY2BGR);
  return image;
}

NormalColorViewer::NormalColorViewer(std::string name,
                                     const ColorCamera &camera,
                                     const RendererGeometry &geometry,
                                     const Options &options)
    : Viewer(std::move(name), (options.Validate(), options)),
      camera_(&camera),
      renderer_(this->name() + "_renderer", geometry, camera),
      opacity_(options.opacity) {}

std::unique_ptr<NormalColorViewer> NormalColorViewer::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const ColorCamera &camera, const RendererGeometry &geometry) {
  return std::make_unique<NormalColorViewer>(
      name, camera, geometry, ReadOptionsFromMetafile<Options>(path, name));
}

cv::Mat NormalColorViewer::Draw() {
  renderer_.StartRendering();
  cv::Mat image = camera_->image().clone();
  cv::Mat mask;
  renderer_.ShadedImage(&mask);
  BlendOverlay(renderer_.normal_image(), mask, opacity_, &image);
  return image;
}

NormalDepthViewer::NormalDepthViewer(std::string name,
                                     const DepthCamera &camera,
                                     const RendererGeometry &geometry,
                                     const Options &options)
    : Viewer(std::move(name), (options.Validate(), options)),
      camera_(&camera),
      renderer_(this->name() + "_renderer", geometry, camera),
      depth_options_(options) {}

std::unique_ptr<NormalDepthViewer> NormalDepthViewer::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const DepthCamera &camera, const RendererGeometry &geometry) {
  return std::make_unique<NormalDepthViewer>(
      name, camera, geometry, ReadOptionsFromMetafile<Options>(path, name));
}

cv::Mat NormalDepthViewer::Draw() {
  renderer_.StartRendering();
  cv::Mat image;
  cv::cvtColor(camera_->NormalizedDepthImage(depth_options_.min_depth,
                                             depth_options_.max_depth),
               image, cv::COLOR_GRAY2BGR);
  cv::Mat mask;
  renderer_.ShadedImage(&mask);
  BlendOverlay(renderer_.normal_image(), mask, depth_options_.opacity, &image);
  return image;
}

}  // namespace kinetrack
