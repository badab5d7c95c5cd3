// SPDX-License-Identifier: MIT
#include "synthetic_scene.h"

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "test_support.h"

namespace kinetrack::testing {

ModelOptions CachedModelOptions(const std::string &name,
                                const std::string &kind) {
  ModelOptions options;
  options.model_path = std::filesystem::current_path() / "test_models" /
                       (name + "_" + kind + ".bin");
  options.n_divides = 3;
  options.image_size = 600;
  return options;
}

cv::Mat BackgroundPhoto(const std::string &file) {
  return cv::imread("/usr/share/doc/opencv-doc/examples/data/" + file,
                    cv::IMREAD_COLOR);
}

Transform3fA MakePose(float rx, float ry, float rz, float tx, float ty,
                      float tz) {
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(Eigen::Vector3f(rx, ry, rz));
  pose.translation() << tx, ty, tz;
  return pose;
}

Transform3fA Perturb(const Transform3fA &pose, float angle, float distance,
                     uint32_t seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<float> normal;
  const Eigen::Vector3f axis =
      Eigen::Vector3f(normal(generator), normal(generator), normal(generator))
          .normalized();
  const Eigen::Vector3f direction =
      Eigen::Vector3f(normal(generator), normal(generator), normal(generator))
          .normalized();
  Transform3fA perturbed = pose;
  perturbed.linear() = ExpSO3(Eigen::Vector3f(axis * angle)) * pose.linear();
  perturbed.translation() += direction * distance;
  return perturbed;
}

SyntheticScene::SyntheticScene(const std::vector<std::string> &objects,
                               const std::string &background,
                               int supersampling) {
  geometry_ = std::make_unique<RendererGeometry>("scene");
  for (const std::string &name : objects) {
    Body::Options options;
    options.geometry_path = ObjectMesh(name);
    const std::string body_name =
        geometry_->HasBody(name) ? name + "_" + std::to_string(bodies_.size())
                                 : name;
    bodies_.push_back(
        std::make_unique<Body>(body_name, options, /*load_textures=*/true));
    geometry_->AddBody(*bodies_.back());
  }
  background_ = BackgroundPhoto(background);
  const Intrinsics intrinsics = RbotIntrinsics();
  SyntheticViewOptions view_options;
  view_options.supersampling = supersampling;
  renderer_ = std::make_unique<SyntheticViewRenderer>(*geometry_, intrinsics,
                                                      view_options);
  color_camera_ =
      std::make_unique<ExternalColorCamera>("color_camera", intrinsics);
  depth_camera_ =
      std::make_unique<ExternalDepthCamera>("depth_camera", intrinsics, 0.001f);
}

void SyntheticScene::Render(const std::vector<Transform3fA> &true_poses) {
  for (size_t i = 0; i < bodies_.size(); ++i)
    bodies_[i]->set_body2world_pose(true_poses[i]);
  cv::Mat color;
  renderer_->Render(Transform3fA::Identity(), background_, &color, &depth_,
                    &ids_);
  color_camera_->PushImage(color);
  cv::Mat depth_mm;
  if (noise_)
    depth_mm = SimulateDepthSensor(depth_, *noise_, 1000u + n_renders_);
  else
    depth_.convertTo(depth_mm, CV_16UC1, 1000.0);
  ++n_renders_;
  depth_camera_->PushImage(depth_mm);
}

}  // namespace kinetrack::testing
