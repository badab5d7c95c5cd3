// SPDX-License-Identifier: MIT
// DepthGlobalDetector: point-pair features (OpenCV surface_matching) on the
// depth image, ICP, and a check of each candidate against the depth image.
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/tracker/detector.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "surface_samples.h"

#if KINETRACK_HAVE_SURFACE_MATCHING
#include <opencv2/surface_matching.hpp>
#include <opencv2/surface_matching/ppf_helpers.hpp>
#endif

namespace kinetrack {

bool DepthGlobalDetectorAvailable() { return KINETRACK_HAVE_SURFACE_MATCHING; }

void DepthGlobalDetectorOptions::Validate() const {
  auto positive = [](float value, const char *key) {
    if (!(std::isfinite(value) && value > 0.0f))
      throw Error("must be a positive number, got " + std::to_string(value),
                  {}, key);
  };
  if (n_model_points < 100)
    throw Error("must be at least 100", {}, "n_model_points");
  positive(sampling_step, "sampling_step");
  positive(distance_step, "distance_step");
  if (sampling_step > 0.5f) throw Error("must be <= 0.5", {}, "sampling_step");
  if (n_angles < 4) throw Error("must be at least 4", {}, "n_angles");
  if (scene_stride < 1) throw Error("must be at least 1", {}, "scene_stride");
  if (!(scene_reference_fraction > 0.0f && scene_reference_fraction <= 1.0f))
    throw Error("must be in (0, 1]", {}, "scene_reference_fraction");
  positive(max_depth, "max_depth");
  if (icp_iterations < 0) throw Error("must be >= 0", {}, "icp_iterations");
  if (n_candidates < 1) throw Error("must be at least 1", {}, "n_candidates");
  positive(inlier_distance, "inlier_distance");
  if (!(min_inlier_fraction > 0.0f && min_inlier_fraction <= 1.0f))
    throw Error("must be in (0, 1]", {}, "min_inlier_fraction");
}

namespace internal {

// The body's surface as oriented points (body frame, metres) and, where the
// module exists, the trained point-pair model.
class PointPairModel {
 public:
  std::vector<Eigen::Vector3f> points, normals;
#if KINETRACK_HAVE_SURFACE_MATCHING
  cv::Mat cloud;  // N x 6, CV_32F
  std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector;
#endif
};

}  // namespace internal

// Drops the scene's dominant plane (a table, a wall) when it holds at least
// 30% of the points: its point pairs would otherwise outvote the body's, and
// a box's face fits it anywhere. RANSAC over 200 seeded triples, 1 cm.
void DepthGlobalDetector::RemoveDominantPlane(
    std::vector<cv::Vec3f> *scene) const {
  if (scene->size() < 100) return;
  std::mt19937 random(7);
  std::uniform_int_distribution<size_t> pick(0, scene->size() - 1);
  const float threshold = options_.inlier_distance;
  Eigen::Vector4f best_plane = Eigen::Vector4f::Zero();
  size_t best_count = 0;
  const size_t stride = std::max<size_t>(1, scene->size() / 2000);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const cv::Vec3f a = (*scene)[pick(random)], b = (*scene)[pick(random)],
                    c = (*scene)[pick(random)];
    const Eigen::Vector3f pa(a[0], a[1], a[2]), pb(b[0], b[1], b[2]),
        pc(c[0], c[1], c[2]);
    Eigen::Vector3f normal = (pb - pa).cross(pc - pa);
    if (normal.norm() < 1e-9f) continue;
    normal.normalize();
    const float offset = -normal.dot(pa);
    size_t count = 0;
    for (size_t i = 0; i < scene->size(); i += stride) {
      const cv::Vec3f &q = (*scene)[i];
      if (std::abs(normal.x() * q[0] + normal.y() * q[1] + normal.z() * q[2] +
                   offset) < threshold)
        ++count;
    }
    if (count > best_count) {
      best_count = count;
      best_plane << normal, offset;
    }
  }
  const size_t sampled = (scene->size() + stride - 1) / stride;
  if (best_count < 0.3 * sampled) return;
  scene->erase(std::remove_if(scene->begin(), scene->end(),
                              [&](const cv::Vec3f &q) {
                                return std::abs(best_plane.x() * q[0] +
                                                best_plane.y() * q[1] +
                                                best_plane.z() * q[2] +
                                                best_plane.w()) < threshold;
                              }),
               scene->end());
}

// Point-to-plane ICP of the model's camera-facing points against the depth
// image, associating each point with the pixel it projects to (as the depth
// modality does), with a rejection distance that shrinks from 3 cm to
// inlier_distance. Returns the refined body2camera.
Transform3fA DepthGlobalDetector::RefineAgainstDepth(
    Transform3fA body2camera, const cv::Mat &depth, const Intrinsics &k,
    float scale) const {
  const int n_iterations = options_.icp_iterations;
  for (int iteration = 0; iteration < n_iterations; ++iteration) {
    const float t = n_iterations > 1
                        ? static_cast<float>(iteration) / (n_iterations - 1)
                        : 1.0f;
    const float threshold = 0.03f + t * (options_.inlier_distance - 0.03f);
    Eigen::Matrix<float, 6, 6> hessian = Eigen::Matrix<float, 6, 6>::Zero();
    Eigen::Matrix<float, 6, 1> gradient = Eigen::Matrix<float, 6, 1>::Zero();
    int n_used = 0;
    for (size_t i = 0; i < model_->points.size(); ++i) {
      Eigen::Vector3f p, n;
      int u = 0, v = 0;
      if (!internal::FacingPixel(body2camera, model_->points[i],
                                 model_->normals[i], k, depth.cols, depth.rows,
                                 &p, &n, &u, &v))
        continue;
      const uint16_t raw = depth.at<uint16_t>(v, u);
      if (raw == 0) continue;
      const float z = raw * scale;
      const Eigen::Vector3f measured((u - k.pp_x) * z / k.f_u,
                                     (v - k.pp_y) * z / k.f_v, z);
      const float residual = n.dot(p - measured);
      if (std::abs(residual) > threshold) continue;
      Eigen::Matrix<float, 6, 1> jacobian;
      jacobian << p.cross(n), n;
      hessian.noalias() += jacobian * jacobian.transpose();
      gradient.noalias() += jacobian * residual;
      ++n_used;
    }
    if (n_used < 12) break;
    hessian.diagonal().array() += 1e-6f * n_used;
    const Eigen::Matrix<float, 6, 1> step = hessian.ldlt().solve(-gradient);
    if (!step.allFinite()) break;
    Transform3fA delta = Transform3fA::Identity();
    const float angle = step.head<3>().norm();
    if (angle > 1e-9f)
      delta.linear() =
          Eigen::AngleAxisf(angle, step.head<3>() / angle).toRotationMatrix();
    delta.translation() = step.tail<3>();
    body2camera = delta * body2camera;
    if (angle < 1e-5f && step.tail<3>().norm() < 1e-6f && t >= 1.0f) break;
  }
  return body2camera;
}

DepthGlobalDetector::DepthGlobalDetector(std::string name,
                                         Optimizer &optimizer,
                                         const DepthCamera &camera,
                                         const Options &options)
    : Detector(std::move(name), optimizer),
      camera_(&camera),
      options_((options.Validate(), options)),
      model_(std::make_unique<internal::PointPairModel>()) {
  const Body *body = optimizer.root_link().body();
  if (!body)
    throw Error("detector '" + this->name() + "': the root link of optimizer '" +
                optimizer.name() + "' has no body to detect");
#if KINETRACK_HAVE_SURFACE_MATCHING
  internal::SampleSurface(*body, options_.n_model_points, &model_->points,
                          &model_->normals);
  model_->cloud.create(static_cast<int>(model_->points.size()), 6, CV_32F);
  for (int i = 0; i < model_->cloud.rows; ++i) {
    float *row = model_->cloud.ptr<float>(i);
    for (int k = 0; k < 3; ++k) {
      row[k] = model_->points[i][k];
      row[3 + k] = model_->normals[i][k];
    }
  }
  model_->detector = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(
      options_.sampling_step, options_.distance_step, options_.n_angles);
  model_->detector->trainModel(model_->cloud);
#else
  throw Error("detector '" + this->name() +
              "': DepthGlobalDetector needs OpenCV's surface_matching module "
              "(Debian libopencv-contrib-dev), which this build lacks");
#endif
}

DepthGlobalDetector::~DepthGlobalDetector() = default;

std::unique_ptr<DepthGlobalDetector> DepthGlobalDetector::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    Optimizer &optimizer, const DepthCamera &camera) {
  const Options options =
      path.empty() ? Options{} : ReadOptionsFromMetafile<Options>(path, name);
  return std::make_unique<DepthGlobalDetector>(name, optimizer, camera, options);
}

bool DepthGlobalDetector::DetectPoses() {
  last_inlier_fraction_ = 0.0f;
#if KINETRACK_HAVE_SURFACE_MATCHING
  const cv::Mat &depth = camera_->image();
  if (depth.empty()) return false;
  const Intrinsics &k = camera_->intrinsics();
  const float scale = camera_->depth_scale();
  // Scene points (camera frame).
  std::vector<cv::Vec3f> scene;
  for (int v = 0; v < depth.rows; v += options_.scene_stride) {
    const uint16_t *row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; u += options_.scene_stride) {
      const float z = row[u] * scale;
      if (row[u] == 0 || z > options_.max_depth) continue;
      scene.emplace_back((u - k.pp_x) * z / k.f_u, (v - k.pp_y) * z / k.f_v, z);
    }
  }
  if (options_.remove_dominant_plane) RemoveDominantPlane(&scene);
  if (scene.size() < 50) return false;
  const cv::Mat scene_points(static_cast<int>(scene.size()), 3, CV_32F,
                             scene.data());
  Stopwatch watch;
  cv::Mat scene_cloud;
  cv::ppf_match_3d::computeNormalsPC3d(scene_points, scene_cloud, 8, true,
                                       cv::Vec3f(0, 0, 0));
  const double normals_ms = watch.ms();
  watch.Restart();
  std::vector<cv::ppf_match_3d::Pose3DPtr> candidates;
  model_->detector->match(scene_cloud, candidates,
                          options_.scene_reference_fraction,
                          options_.distance_step);
  if (candidates.empty()) return false;
  if (static_cast<int>(candidates.size()) > options_.n_candidates)
    candidates.resize(options_.n_candidates);
  const double match_ms = watch.ms();
  KINETRACK_LOG(kDebug) << "detector '" << name() << "': " << scene.size()
                        << " scene points, normals " << normals_ms
                        << " ms, point-pair matching " << match_ms << " ms, "
                        << candidates.size() << " candidates";
  // Verification against the depth image: of the model points that face
  // the camera and project into it, those the measured depth confirms
  // (inliers) against those it contradicts by showing something farther
  // away (the body would hide it); points measured in front are occluded
  // and give no evidence either way.
  float best = 0.0f;
  Transform3fA best_pose = Transform3fA::Identity();
  for (const auto &candidate : candidates) {
    Transform3fA body2camera = Transform3fA::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        body2camera.linear()(r, c) = static_cast<float>(candidate->pose(r, c));
      body2camera.translation()(r) = static_cast<float>(candidate->pose(r, 3));
    }
    if (!body2camera.matrix().allFinite()) continue;
    const Eigen::Quaternionf q(body2camera.linear());
    body2camera.linear() = q.normalized().toRotationMatrix();
    body2camera = RefineAgainstDepth(body2camera, depth, k, scale);
    int facing = 0, inliers = 0, violations = 0;
    for (size_t i = 0; i < model_->points.size(); ++i) {
      Eigen::Vector3f p, n;
      int u = 0, v = 0;
      if (!internal::FacingPixel(body2camera, model_->points[i],
                                 model_->normals[i], k, depth.cols, depth.rows,
                                 &p, &n, &u, &v))
        continue;
      ++facing;
      const uint16_t raw = depth.at<uint16_t>(v, u);
      if (raw == 0) continue;
      const float measured = raw * scale;
      if (std::abs(measured - p.z()) < options_.inlier_distance)
        ++inliers;
      else if (measured > p.z())
        ++violations;
    }
    if (facing == 0 || inliers < 0.3f * facing) continue;
    // Where the silhouette ends, the scene must end too: just outside the
    // body's outline (1.5 cm out along silhouette points' normals) the
    // measured depth lies farther away, or is missing. A surface that goes
    // on at the body's depth (a wall, a table top a box face was fitted
    // into) contradicts the candidate.
    int free = 0, continued = 0;
    for (size_t i = 0; i < model_->points.size(); ++i) {
      const Eigen::Vector3f p = body2camera * model_->points[i];
      const Eigen::Vector3f n = body2camera.linear() * model_->normals[i];
      if (p.z() <= 0.0f) continue;
      const float cosine = -n.dot(p.normalized());
      if (cosine < 0.0f || cosine > 0.35f) continue;  // silhouette points
      const Eigen::Vector3f outside = p + 0.015f * n;
      const int u = static_cast<int>(
          std::lround(outside.x() * k.f_u / outside.z() + k.pp_x));
      const int v = static_cast<int>(
          std::lround(outside.y() * k.f_v / outside.z() + k.pp_y));
      if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) continue;
      const uint16_t raw = depth.at<uint16_t>(v, u);
      const float measured = raw * scale;
      if (raw == 0 || measured > p.z() + 2.0f * options_.inlier_distance)
        ++free;
      else if (measured > p.z() - options_.inlier_distance)
        ++continued;
    }
    const float outline = free + continued > 0
                              ? static_cast<float>(free) / (free + continued)
                              : 0.0f;
    const float fraction = outline * static_cast<float>(inliers) /
                           static_cast<float>(inliers + violations);
    if (fraction > best) {
      best = fraction;
      best_pose = body2camera;
    }
  }
  last_inlier_fraction_ = best;
  if (best < options_.min_inlier_fraction) return false;
  body2camera_ = best_pose;
  optimizer().SetRootLinkPose(camera_->camera2world_pose() * best_pose,
                              options_.reset_joint_poses);
  return true;
#else
  return false;
#endif
}

}  // namespace kinetrack
