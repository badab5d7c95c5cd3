// SPDX-License-Identifier: MIT
// Viewers show or save what the tracker sees: camera images, alone or with
// the normal rendering of the current estimate overlaid. They never need a
// display unless asked to show windows.
#ifndef KINETRACK_TRACKER_VIEWER_H_
#define KINETRACK_TRACKER_VIEWER_H_

#include <kinetrack/camera/camera.h>
#include <kinetrack/render/renderer.h>

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>

namespace kinetrack {

/// Keys every viewer has (M3T's names).
struct ViewerOptions {
  bool display_images = true;  ///< show a window (only where a display exists)
  bool save_images =
      false;  ///< write `<save_directory>/<name>_image_<index>.<type>`
  /// Where saved images go, relative to the metafile.
  std::filesystem::path save_directory;
  /// File extension of saved images.
  std::string save_image_type = "png";

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("display_images", &display_images);
    v.Optional("save_images", &save_images);
    v.Optional("save_directory", &save_directory);
    v.Optional("save_image_type", &save_image_type);
  }
};

class Viewer {
 public:
  virtual ~Viewer() = default;
  /// Draws the current view and shows and/or saves it.
  void UpdateViewer(int save_index);
  /// The image of the last update.
  const cv::Mat &image() const { return image_; }
  const std::string &name() const { return name_; }
  /// True if this viewer opens a window (asked to and a display exists).
  bool shows_window() const;
  void StartSavingImages(const std::filesystem::path &directory,
                         const std::string &type = "png");

 protected:
  Viewer(std::string name, const ViewerOptions &options);
  virtual cv::Mat Draw() = 0;

 private:
  std::string name_;
  ViewerOptions options_;
  cv::Mat image_;
};

class ImageColorViewer : public Viewer {
 public:
  using Options = ViewerOptions;
  ImageColorViewer(std::string name, const ColorCamera &camera,
                   const Options &options = {});
  static std::unique_ptr<ImageColorViewer> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const ColorCamera &camera);

 protected:
  cv::Mat Draw() override;

 private:
  const ColorCamera *camera_;
};

struct DepthViewerOptions : ViewerOptions {
  float min_depth = 0.0f;  ///< Depth (m) shown white.
  float max_depth = 1.0f;  ///< Depth (m) shown black.
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    ViewerOptions::Visit(v);
    v.Optional("min_depth", &min_depth);
    v.Optional("max_depth", &max_depth);
  }
};

class ImageDepthViewer : public Viewer {
 public:
  using Options = DepthViewerOptions;
  ImageDepthViewer(std::string name, const DepthCamera &camera,
                   const Options &options = {});
  static std::unique_ptr<ImageDepthViewer> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const DepthCamera &camera);

 protected:
  cv::Mat Draw() override;

 private:
  const DepthCamera *camera_;
  Options depth_options_;
};

struct NormalViewerOptions : ViewerOptions {
  float opacity = 0.5f;  ///< Opacity of the rendered normals over the image.
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    ViewerOptions::Visit(v);
    v.Optional("opacity", &opacity);
  }
};

/// The color image with the normal rendering of the geometry's bodies at
/// their current poses overlaid.
class NormalColorViewer : public Viewer {
 public:
  using Options = NormalViewerOptions;
  NormalColorViewer(std::string name, const ColorCamera &camera,
                    const RendererGeometry &geometry,
                    const Options &options = {});
  static std::unique_ptr<NormalColorViewer> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const ColorCamera &camera, const RendererGeometry &geometry);

 protected:
  cv::Mat Draw() override;

 private:
  const ColorCamera *camera_;
  FullNormalRenderer renderer_;
  float opacity_;
};

struct NormalDepthViewerOptions : NormalViewerOptions {
  /// Depth (m) shown white.
  float min_depth = 0.0f;
  /// Depth (m) shown black.
  float max_depth = 1.0f;
  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    NormalViewerOptions::Visit(v);
    v.Optional("min_depth", &min_depth);
    v.Optional("max_depth", &max_depth);
  }
};

class NormalDepthViewer : public Viewer {
 public:
  using Options = NormalDepthViewerOptions;
  NormalDepthViewer(std::string name, const DepthCamera &camera,
                    const RendererGeometry &geometry,
                    const Options &options = {});
  static std::unique_ptr<NormalDepthViewer> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const DepthCamera &camera, const RendererGeometry &geometry);

 protected:
  cv::Mat Draw() override;

 private:
  const DepthCamera *camera_;
  FullNormalRenderer renderer_;
  Options depth_options_;
};

/// Blends `overlay` over `image` with `opacity` where `mask` is set.
void BlendOverlay(const cv::Mat &overlay, const cv::Mat &mask, float opacity,
                  cv::Mat *image);

}  // namespace kinetrack

#endif  // KINETRACK_TRACKER_VIEWER_H_
