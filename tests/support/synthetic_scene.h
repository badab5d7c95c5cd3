// SPDX-License-Identifier: MIT
// A real textured object (sweethome3d-furniture) rendered over a real photo
// (opencv-doc samples) into external cameras, for modality and tracker tests.
#ifndef KINETRACK_TESTS_SUPPORT_SYNTHETIC_SCENE_H_
#define KINETRACK_TESTS_SUPPORT_SYNTHETIC_SCENE_H_

#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/model/model.h>
#include <kinetrack/render/synthetic_view.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace kinetrack::testing {

using ::kinetrack::RbotIntrinsics;

/// Model options at M3T's defaults with fewer views (n_divides 3) and a
/// smaller image (600), cached across tests and runs in the build tree as
/// test_models/<name>_<kind>.bin (kind: "region" or "depth").
ModelOptions CachedModelOptions(const std::string &name,
                                const std::string &kind);

/// A real photo from the Debian package opencv-doc (empty if missing).
cv::Mat BackgroundPhoto(const std::string &file = "building.jpg");

Transform3fA MakePose(float rx, float ry, float rz, float tx, float ty,
                      float tz);

/// A pose perturbed by exactly `angle` radians about a random axis and
/// `distance` metres in a random direction.
Transform3fA Perturb(const Transform3fA &pose, float angle, float distance,
                     uint32_t seed);

class SyntheticScene {
 public:
  /// Bodies by object name from ObjectsDir(); the first is the main one.
  explicit SyntheticScene(const std::vector<std::string> &objects,
                          const std::string &background = "building.jpg",
                          int supersampling = 2);
  RendererGeometry &geometry() { return *geometry_; }
  /// Body ids seen in the last render (CV_8UC1).
  const cv::Mat &ids() const { return ids_; }
  Body &body(int i = 0) { return *bodies_[i]; }
  ExternalColorCamera &color_camera() { return *color_camera_; }
  ExternalDepthCamera &depth_camera() { return *depth_camera_; }
  /// Renders the bodies at `true_poses` (body2world; camera at the world
  /// origin) into the cameras; afterwards the bodies keep those poses.
  void Render(const std::vector<Transform3fA> &true_poses);
  const cv::Mat &depth_metres() const { return depth_; }
  /// Depth images get sensor noise (seeded by the render count) when set.
  void set_depth_noise(const DepthNoiseOptions &noise) { noise_ = noise; }

 private:
  std::vector<std::unique_ptr<Body>> bodies_;
  std::unique_ptr<RendererGeometry> geometry_;
  std::unique_ptr<SyntheticViewRenderer> renderer_;
  std::unique_ptr<ExternalColorCamera> color_camera_;
  std::unique_ptr<ExternalDepthCamera> depth_camera_;
  cv::Mat background_, depth_, ids_;
  std::optional<DepthNoiseOptions> noise_;
  uint32_t n_renders_ = 0;
};

}  // namespace kinetrack::testing

#endif  // KINETRACK_TESTS_SUPPORT_SYNTHETIC_SCENE_H_
