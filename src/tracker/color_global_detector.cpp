// SPDX-License-Identifier: MIT
// ColorGlobalDetector: gradient-orientation templates (OpenCV's LINE-2D,
// rgbd module) rendered from the body's mesh, matched over the colour image;
// candidates refined and verified by the optimizer's own modalities.
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/model/model.h>
#include <kinetrack/render/color_shading.h>
#include <kinetrack/render/raster.h>
#include <kinetrack/render/renderer.h>
#include <kinetrack/tracker/detector.h>
#include <kinetrack/tracker/refiner.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <thread>

#include "line_matcher.h"
#include "surface_samples.h"

#if KINETRACK_HAVE_RGBD
#include <opencv2/rgbd/linemod.hpp>
#endif

namespace kinetrack {
namespace fs = std::filesystem;

bool ColorGlobalDetectorAvailable() { return KINETRACK_HAVE_RGBD; }

namespace {
// Surface points the depth image checks each template match with, and the
// fewest of them that must land on valid depth pixels for a decision.
constexpr int kDepthCheckPoints = 400;
constexpr size_t kMinDepthCheckPoints = 20;
}  // namespace

void ColorGlobalDetectorOptions::Validate() const {
  auto positive = [](float value, const char *key) {
    if (!(std::isfinite(value) && value > 0.0f))
      throw Error("must be a positive number, got " + std::to_string(value), {},
                  key);
  };
  positive(min_distance, "min_distance");
  positive(max_distance, "max_distance");
  if (max_distance < min_distance)
    throw Error("must be >= min_distance (" + std::to_string(min_distance) +
                    "), got " + std::to_string(max_distance),
                {}, "max_distance");
  if (!(distance_ratio >= 1.05f && distance_ratio <= 4.0f))
    throw Error("must be in [1.05, 4], got " + std::to_string(distance_ratio),
                {}, "distance_ratio");
  if (n_divides < 0 || n_divides > 4)
    throw Error("must be in 0..4, got " + std::to_string(n_divides), {},
                "n_divides");
  if (!(in_plane_step >= 1.0f && in_plane_step <= 360.0f))
    throw Error(
        "must be in [1, 360] degrees, got " + std::to_string(in_plane_step), {},
        "in_plane_step");
  if (n_refined_flips < 0 || n_refined_flips > 9)
    throw Error("must be in 0..9, got " + std::to_string(n_refined_flips), {},
                "n_refined_flips");
  if (n_appearance_searches < 0 || n_appearance_searches > 9)
    throw Error("must be in 0..9, got " + std::to_string(n_appearance_searches),
                {}, "n_appearance_searches");
  if (n_features < 8 || n_features > 8191)
    throw Error("must be in 8..8191, got " + std::to_string(n_features), {},
                "n_features");
  if (!(min_similarity > 0.0f && min_similarity <= 100.0f))
    throw Error(
        "must be in (0, 100] percent, got " + std::to_string(min_similarity),
        {}, "min_similarity");
  if (!(image_scale == 0.0f || (image_scale >= 0.1f && image_scale <= 1.0f)))
    throw Error("must be 0 (automatic) or in [0.1, 1], got " +
                    std::to_string(image_scale),
                {}, "image_scale");
  if (n_candidates < 1)
    throw Error("must be at least 1, got " + std::to_string(n_candidates), {},
                "n_candidates");
  if (n_matching_threads < 0 || n_matching_threads > 256)
    throw Error("must be in 0..256 (0: one per core), got " +
                    std::to_string(n_matching_threads),
                {}, "n_matching_threads");
  if (n_corr_iterations < 0 || n_corr_iterations > 100)
    throw Error("must be in 0..100, got " + std::to_string(n_corr_iterations),
                {}, "n_corr_iterations");
  if (n_update_iterations < 1 || n_update_iterations > 100)
    throw Error("must be in 1..100, got " + std::to_string(n_update_iterations),
                {}, "n_update_iterations");
  if (!(blur_sigma >= 0.0f && blur_sigma <= 10.0f))
    throw Error("must be in [0, 10] pixels (0: no smoothing), got " +
                    std::to_string(blur_sigma),
                {}, "blur_sigma");
  if (!(min_depth_agreement >= 0.0f && min_depth_agreement <= 1.0f))
    throw Error("must be in [0, 1], got " + std::to_string(min_depth_agreement),
                {}, "min_depth_agreement");
  positive(depth_inlier_distance, "depth_inlier_distance");
  if (!(min_quality >= 0.0f && min_quality <= 1.0f))
    throw Error("must be in [0, 1], got " + std::to_string(min_quality), {},
                "min_quality");
}

namespace {

// Suspends the modalities' occlusion handling for its lifetime.
class OcclusionHandlingSuspension {
 public:
  explicit OcclusionHandlingSuspension(std::vector<Modality *> modalities)
      : modalities_(std::move(modalities)) {
    for (Modality *m : modalities_) {
      was_suspended_.push_back(m->occlusion_handling_suspended());
      m->set_occlusion_handling_suspended(true);
    }
  }
  ~OcclusionHandlingSuspension() {
    for (size_t i = 0; i < modalities_.size(); ++i)
      modalities_[i]->set_occlusion_handling_suspended(was_suspended_[i]);
  }
  OcclusionHandlingSuspension(const OcclusionHandlingSuspension &) = delete;
  OcclusionHandlingSuspension &operator=(const OcclusionHandlingSuspension &) =
      delete;

 private:
  std::vector<Modality *> modalities_;
  std::vector<bool> was_suspended_;
};

}  // namespace

namespace internal {

// One template: the body's rotation in the camera frame, its distance, and
// where its centre lies relative to the template's feature bounding box.
struct TemplatePose {
  Eigen::Matrix3f body2camera_rotation;
  float distance = 0.0f;
  Eigen::Vector2f centre_from_corner = Eigen::Vector2f::Zero();
  float size = 0.0f;  // larger side of the feature bounding box, pixels
};

class TemplateSet {
 public:
  Intrinsics intrinsics;  // the camera's, at training
  Eigen::Vector3f body_centre = Eigen::Vector3f::Zero();  // body frame
  float image_scale = 1.0f;                     // of the matched image
  std::vector<Eigen::Vector3f> principal_axes;  // of the mesh, body frame
  std::vector<TemplatePose> poses;
  size_t bytes = 0;
#if KINETRACK_HAVE_RGBD
  // Holds the templates while they are rendered or read; then the matcher
  // takes them over and the detector is released.
  cv::Ptr<cv::linemod::Detector> detector;
  std::unique_ptr<LineMatcher> matcher;
  // The depth gate, rebuilt for each depth image (BuildDepthGate), and
  // its buffers.
  LineMatcher::Gate gate;
  std::vector<float> gate_distances;  // of the templates, one mask each
  cv::Mat gate_total, gate_valid;     // pixels, pixels with depth, per cell
  std::vector<cv::Mat> gate_hits;     // per distance: a pixel near it (then
                                      // in the neighbourhood: the mask)
#endif
};

// The body with its textures, rendered unlit at a candidate pose and
// correlated with the camera image over its silhouette.
class AppearanceCheck {
 public:
  AppearanceCheck(const Body &body, const ColorCamera &camera)
      : body_(body.name(), body.options(), /*load_textures=*/true),
        geometry_("color_global_detector_appearance") {
    geometry_.AddBody(body_);
    RendererOptions options;
    options.rerender_displacement = 0.0f;
    renderer_ = std::make_unique<FullBasicDepthRenderer>(
        "appearance", geometry_, camera.intrinsics(), Transform3fA::Identity(),
        options);
    shading_.ambient = 1.0f;
    shading_.diffuse = 0.0f;
    shading_.specular = 0.0f;
  }
  static bool Applies(const Body &body) {
    const Mesh &mesh = body.mesh();
    if (!mesh.vertex_colors.empty()) return true;
    for (const Material &m : mesh.materials)
      if (!m.diffuse_texture_path.empty()) return true;
    return false;
  }
  const Intrinsics &intrinsics() const { return renderer_->view().intrinsics; }

  // Normalised cross-correlation of grey values over the body's pixels at
  // body2camera; 0 where fewer than 50 pixels are seen or either is flat.
  float Correlate(const Transform3fA &body2camera, const cv::Mat &image) {
    body_.set_body2world_pose(body2camera);
    renderer_->StartRendering(/*force=*/true);
    // Only where the render drew: the pixels outside show no body.
    const cv::Rect region =
        DrawnRegion(*renderer_) & cv::Rect(0, 0, image.cols, image.rows);
    ShadeColorImage(*renderer_, shading_, region, &color_, &alpha_);
    double sum_a = 0, sum_b = 0, sum_aa = 0, sum_bb = 0, sum_ab = 0;
    int n = 0;
    for (int v = region.y; v < region.y + region.height; ++v) {
      const cv::Vec3b *observed = image.ptr<cv::Vec3b>(v);
      const cv::Vec3f *rendered =
          color_.ptr<cv::Vec3f>(v - region.y) - region.x;
      const float *alpha = alpha_.ptr<float>(v - region.y) - region.x;
      for (int u = region.x; u < region.x + region.width; ++u) {
        if (alpha[u] < 0.99f) continue;
        const double a = 0.114 * rendered[u][0] + 0.587 * rendered[u][1] +
                         0.299 * rendered[u][2];
        const double b = (0.114 * observed[u][0] + 0.587 * observed[u][1] +
                          0.299 * observed[u][2]) /
                         255.0;
        sum_a += a;
        sum_b += b;
        sum_aa += a * a;
        sum_bb += b * b;
        sum_ab += a * b;
        ++n;
      }
    }
    if (n < 50) return 0.0f;
    const double cov = sum_ab / n - (sum_a / n) * (sum_b / n);
    const double var_a = sum_aa / n - (sum_a / n) * (sum_a / n);
    const double var_b = sum_bb / n - (sum_b / n) * (sum_b / n);
    if (var_a < 1e-6 || var_b < 1e-6) return 0.0f;
    return static_cast<float>(cov / std::sqrt(var_a * var_b));
  }

 private:
  Body body_;
  RendererGeometry geometry_;
  std::unique_ptr<FullBasicDepthRenderer> renderer_;
  ShadingOptions shading_;
  cv::Mat color_, alpha_;
};

}  // namespace internal

namespace {

// LINE-2D's spreading steps at pyramid levels 0 and 1 need image heights
// that are multiples of 4 * 1 and 8 * 2 pixels; OpenCV 4.6's matcher also
// reads past the end of rows unless the width is a multiple of 32 (found
// here: every width of 16 * odd crashed it).
constexpr int kImageHeightMultiple = 16;
constexpr int kImageWidthMultiple = 32;
constexpr char kClassId[] = "body";

// The body's bounding-box centre (body frame) and the radius about it.
void BodySphere(const Body &body, Eigen::Vector3f *centre, float *radius) {
  const Mesh &mesh = body.mesh();
  const Transform3fA &geometry2body = body.options().geometry2body_pose;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const Eigen::Vector3f &v : mesh.vertices) {
    const Eigen::Vector3f p = geometry2body * v;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  *centre = 0.5f * (lo + hi);
  float r2 = 0.0f;
  for (const Eigen::Vector3f &v : mesh.vertices)
    r2 = std::max(r2, (geometry2body * v - *centre).squaredNorm());
  *radius = std::sqrt(r2);
}

// The rotation taking the camera's optical axis onto `ray` (shortest arc).
Eigen::Matrix3f AlignOpticalAxis(const Eigen::Vector3f &ray) {
  return Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(),
                                            ray.normalized())
      .toRotationMatrix();
}


}  // namespace

#if KINETRACK_HAVE_RGBD
namespace {

constexpr int kPyramidLevels = 2;

// Shifts the features of one template's pyramid levels so that the smallest
// level-0 coordinate is zero (even, as LINE-2D's matching expects) and sets
// their sizes; returns the features' bounding box in level-0 pixels.
cv::Rect CropFeatures(std::vector<cv::linemod::Template> *levels) {
  int min_x = std::numeric_limits<int>::max(), min_y = min_x;
  int max_x = std::numeric_limits<int>::min(), max_y = max_x;
  for (const cv::linemod::Template &level : *levels) {
    for (const cv::linemod::Feature &f : level.features) {
      min_x = std::min(min_x, f.x << level.pyramid_level);
      min_y = std::min(min_y, f.y << level.pyramid_level);
      max_x = std::max(max_x, f.x << level.pyramid_level);
      max_y = std::max(max_y, f.y << level.pyramid_level);
    }
  }
  min_x -= min_x & 1;
  min_y -= min_y & 1;
  for (cv::linemod::Template &level : *levels) {
    const int shift = level.pyramid_level;
    level.width = (max_x - min_x) >> shift;
    level.height = (max_y - min_y) >> shift;
    for (cv::linemod::Feature &f : level.features) {
      f.x -= min_x >> shift;
      f.y -= min_y >> shift;
    }
  }
  return {min_x, min_y, max_x - min_x, max_y - min_y};
}

// A template whose features nearly all share one orientation (a thin body
// seen edge-on: two parallel lines) matches every straight edge of a scene,
// and LINE-2D's cost grows with the matches; such views are left out.
bool IsLineLike(const cv::linemod::Template &level) {
  std::array<int, 8> histogram{};
  for (const cv::linemod::Feature &f : level.features)
    ++histogram[static_cast<size_t>(f.label) & 7];
  int best = 0;
  for (int i = 0; i < 8; ++i)
    best = std::max(best, histogram[i] + histogram[(i + 1) % 8]);
  return best > 0.92f * static_cast<float>(level.features.size());
}

struct RenderedTemplate {
  std::vector<cv::linemod::Template> levels;
  internal::TemplatePose pose;
};

// The templates of one viewpoint at one distance, for every in-plane
// rotation: the body rendered shaded as by a light at the camera (creases
// and the silhouette give gradients; background black), cropped to the
// circle that holds its silhouette, rotated, quantised.
class TemplateRenderer {
 public:
  TemplateRenderer(const Body &body, const Intrinsics &k,
                   const ColorGlobalDetectorOptions &options,
                   const Eigen::Vector3f &centre, float radius, float scale)
      : body_(&body),
        centre_(centre),
        radius_(radius),
        f_u_(k.f_u * scale),
        f_v_(k.f_v * scale),
        image_width_(static_cast<int>(std::lround(k.width * scale))),
        image_height_(static_cast<int>(std::lround(k.height * scale))),
        geometry_("color_global_detector"),
        backend_(CreateCpuRasterBackend()),
        gradient_(cv::makePtr<cv::linemod::ColorGradient>(
            10.0f, options.n_features, 55.0f)) {
    geometry_.AddBody(body);
  }

  void Render(float distance, const Transform3fA &camera2body, int n_rotations,
              std::vector<RenderedTemplate> *out) {
    const int half = static_cast<int>(
        std::ceil(std::max(f_u_, f_v_) * radius_ / (distance - radius_)) + 4);
    const int size = 2 * half;
    RasterView view;
    view.intrinsics = {
        f_u_, f_v_, static_cast<float>(half), static_cast<float>(half),
        size, size};
    view.z_min = std::max(0.01f, distance - 2.0f * radius_);
    view.z_max = distance + 2.0f * radius_;
    const std::vector<Transform3fA> identity = {Transform3fA::Identity()};
    view.body2world_poses = &identity;
    Transform3fA camera2body_centred = camera2body;
    camera2body_centred.translation() += centre_;
    const Transform3fA body2camera = camera2body_centred.inverse();
    view.world2camera_pose = body2camera;
    backend_->Render(geometry_, view, &buffer_);
    const Mesh &mesh = body_->mesh();
    const Eigen::Matrix3f geometry2camera =
        body2camera.linear() * body_->options().geometry2body_pose.linear();
    cv::Mat image(size, size, CV_8UC3, cv::Scalar::all(0));
    cv::Mat mask(size, size, CV_8UC1, cv::Scalar(0));
    float reach = 0.0f;
    for (int v = 0; v < size; ++v) {
      for (int u = 0; u < size; ++u) {
        const uint32_t primitive = buffer_.primitive[buffer_.Index(u, v)];
        if (!primitive) continue;
        const Eigen::Vector3f n =
            geometry2camera *
            mesh.face_normals[VisibilityBuffer::Triangle(primitive)];
        const Eigen::Vector3f ray((u - half) / f_u_, (v - half) / f_v_, 1.0f);
        const float shade = std::abs(n.dot(ray.normalized()));
        const uint8_t value =
            cv::saturate_cast<uint8_t>(60.0f + 190.0f * shade);
        image.at<cv::Vec3b>(v, u) = cv::Vec3b(value, value, value);
        mask.at<uint8_t>(v, u) = 255;
        reach = std::max(reach, std::hypot(static_cast<float>(u - half),
                                           static_cast<float>(v - half)));
      }
    }
    const int crop_half =
        std::min(half, static_cast<int>(std::ceil(reach)) + 6);
    const cv::Rect crop(half - crop_half, half - crop_half, 2 * crop_half,
                        2 * crop_half);
    image = image(crop).clone();
    mask = mask(crop).clone();
    const float cx = static_cast<float>(crop_half), cy = cx;
    for (int r = 0; r < n_rotations; ++r) {
      const float angle = 2.0f * kPi * r / n_rotations;
      const float c = std::cos(angle), s = std::sin(angle);
      // The body turned by `angle` about the optical axis turns the image
      // by `angle` about the principal point.
      const cv::Matx23f warp(c, -s, cx - c * cx + s * cy, s, c,
                             cy - s * cx - c * cy);
      cv::Mat rotated_image, rotated_mask;
      cv::warpAffine(image, rotated_image, warp, image.size(), cv::INTER_LINEAR,
                     cv::BORDER_CONSTANT);
      cv::warpAffine(mask, rotated_mask, warp, mask.size(), cv::INTER_NEAREST,
                     cv::BORDER_CONSTANT);
      RenderedTemplate t;
      t.levels.resize(kPyramidLevels);
      const cv::Ptr<cv::linemod::QuantizedPyramid> pyramid =
          gradient_->process(rotated_image, rotated_mask);
      bool complete = true;
      for (int level = 0; level < kPyramidLevels && complete; ++level) {
        if (level > 0) pyramid->pyrDown();
        complete = pyramid->extractTemplate(t.levels[level]);
      }
      if (!complete || IsLineLike(t.levels[0])) continue;
      const cv::Rect box = CropFeatures(&t.levels);
      // LINE-2D cannot slide a template larger than the image over it.
      if (box.width + 8 > image_width_ || box.height + 8 > image_height_)
        continue;
      Eigen::Matrix3f in_plane;
      in_plane << c, -s, 0, s, c, 0, 0, 0, 1;
      t.pose.body2camera_rotation = in_plane * body2camera.linear();
      t.pose.distance = distance;
      t.pose.centre_from_corner = {cx - box.x, cy - box.y};
      t.pose.size = static_cast<float>(std::max(box.width, box.height));
      out->push_back(std::move(t));
    }
  }

 private:
  const Body *body_;
  Eigen::Vector3f centre_;
  float radius_;
  float f_u_, f_v_;
  int image_width_, image_height_;  // of the matched image
  RendererGeometry geometry_;
  std::unique_ptr<RasterBackend> backend_;
  cv::Ptr<cv::linemod::ColorGradient> gradient_;
  VisibilityBuffer buffer_;
};

std::unique_ptr<internal::TemplateSet> NewTemplateSet(
    const Intrinsics &k, const ColorGlobalDetectorOptions &options) {
  auto set = std::make_unique<internal::TemplateSet>();
  set->intrinsics = k;
  std::vector<cv::Ptr<cv::linemod::Modality>> modalities = {
      cv::makePtr<cv::linemod::ColorGradient>(10.0f, options.n_features,
                                              55.0f)};
  set->detector =
      cv::makePtr<cv::linemod::Detector>(modalities, std::vector<int>{4, 8});
  return set;
}

// Renders every template of `body` for a camera with `k`'s focal lengths,
// the viewpoints spread over the cores; template ids follow the viewpoint
// order, so the set is the same for any number of threads.
std::unique_ptr<internal::TemplateSet> RenderTemplates(
    const Body &body, const Intrinsics &k,
    const ColorGlobalDetectorOptions &options, const std::string &who) {
  std::unique_ptr<internal::TemplateSet> set = NewTemplateSet(k, options);
  float radius = 0.0f;
  BodySphere(body, &set->body_centre, &radius);
  {
    Eigen::Matrix3f covariance = Eigen::Matrix3f::Zero();
    for (const Eigen::Vector3f &v : body.mesh().vertices) {
      const Eigen::Vector3f p =
          body.options().geometry2body_pose * v - set->body_centre;
      covariance += p * p.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> solver(covariance);
    for (int i = 0; i < 3; ++i)
      set->principal_axes.push_back(solver.eigenvectors().col(i).normalized());
  }
  if (options.min_distance < 1.5f * radius)
    throw Error("must be at least 1.5 times the body's radius (" +
                    std::to_string(1.5f * radius) + " m), got " +
                    std::to_string(options.min_distance),
                {}, "min_distance");
  // Automatic scale: the body about kAutomaticTemplateSize pixels wide at
  // the middle distance (LINE-2D's spreading tolerates a fixed number of
  // pixels, so large templates need finer viewpoint steps).
  constexpr float kAutomaticTemplateSize = 160.0f;
  const float middle = std::sqrt(options.min_distance * options.max_distance);
  const float diameter_px = std::max(k.f_u, k.f_v) * 2.0f * radius / middle;
  set->image_scale =
      options.image_scale > 0.0f
          ? options.image_scale
          : std::clamp(kAutomaticTemplateSize / diameter_px, 0.25f, 1.0f);
  std::vector<float> distances;
  for (float d = options.min_distance;
       d <= options.max_distance * 1.0001f || distances.empty();
       d *= options.distance_ratio)
    distances.push_back(d);
  const int n_rotations = std::max(
      1, static_cast<int>(std::lround(360.0f / options.in_plane_step)));
  std::vector<std::pair<float, Transform3fA>> jobs;
  for (const float distance : distances)
    for (const Transform3fA &camera2body :
         GeodesicCamera2BodyPoses(options.n_divides, distance))
      jobs.emplace_back(distance, camera2body);
  Stopwatch watch;
  std::vector<std::vector<RenderedTemplate>> rendered(jobs.size());
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    try {
      TemplateRenderer renderer(body, k, options, set->body_centre, radius,
                                set->image_scale);
      for (size_t i = next++; i < jobs.size(); i = next++)
        renderer.Render(jobs[i].first, jobs[i].second, n_rotations,
                        &rendered[i]);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = jobs.size();
    }
  };
  const int n_threads =
      std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> threads;
  for (int t = 1; t < n_threads; ++t) threads.emplace_back(work);
  work();
  for (std::thread &thread : threads) thread.join();
  if (failure) std::rethrow_exception(failure);
  for (std::vector<RenderedTemplate> &view : rendered) {
    for (RenderedTemplate &t : view) {
      const int id = set->detector->addSyntheticTemplate(t.levels, kClassId);
      if (id != static_cast<int>(set->poses.size()))
        throw Error(who + ": template ids out of order");
      for (const cv::linemod::Template &level : t.levels)
        set->bytes += sizeof(level) +
                      level.features.size() * sizeof(cv::linemod::Feature);
      set->poses.push_back(t.pose);
    }
  }
  const size_t n_possible = jobs.size() * n_rotations;
  if (set->poses.empty())
    throw Error(who +
                ": no template has enough gradient features (n_features " +
                std::to_string(options.n_features) +
                "); the body is too small in the image at these distances");
  set->bytes += set->poses.size() * sizeof(internal::TemplatePose);
  KINETRACK_LOG(kInfo) << who << ": " << set->poses.size() << " templates ("
                       << "image scale " << set->image_scale << ", "
                       << distances.size() << " distances, " << n_rotations
                       << " in-plane rotations, "
                       << n_possible - set->poses.size()
                       << " without enough features or line-like) in "
                       << static_cast<int>(watch.ms()) << " ms";
  return set;
}

// The template cache file (ColorGlobalDetectorOptions::template_path):
// magic, format version, the key of what the templates depend on, the set,
// and a checksum of everything before it.
constexpr std::array<char, 8> kTemplateMagic = {'K', 'T', 'T', 'E',
                                                'M', 'P', 'L', '\0'};
constexpr uint32_t kTemplateFormatVersion = 1;

uint64_t TemplateKey(const Body &body, const Intrinsics &k,
                     const ColorGlobalDetectorOptions &options) {
  Hasher hasher;
  hasher.Add(kTemplateFormatVersion);
  hasher.Add(std::string(CV_VERSION));  // LINE-2D's quantisation
  hasher.Add(body.geometry_hash());
  hasher.Add(k.f_u);
  hasher.Add(k.f_v);
  hasher.Add(k.width);
  hasher.Add(k.height);
  hasher.Add(options.min_distance);
  hasher.Add(options.max_distance);
  hasher.Add(options.distance_ratio);
  hasher.Add(options.n_divides);
  hasher.Add(options.in_plane_step);
  hasher.Add(options.n_features);
  hasher.Add(options.image_scale);
  return hasher.digest();
}

using PackedFeature = std::array<int16_t, 3>;  // x, y, label

std::string SerializeTemplates(const internal::TemplateSet &set, uint64_t key) {
  BinaryWriter writer;
  writer.Write(kTemplateMagic);
  writer.Write(kTemplateFormatVersion);
  writer.Write(key);
  writer.Write(set.image_scale);
  writer.Write(set.body_centre);
  writer.Write<uint32_t>(static_cast<uint32_t>(set.principal_axes.size()));
  for (const Eigen::Vector3f &axis : set.principal_axes) writer.Write(axis);
  writer.Write<uint64_t>(set.poses.size());
  std::vector<PackedFeature> features;
  for (size_t id = 0; id < set.poses.size(); ++id) {
    const internal::TemplatePose &pose = set.poses[id];
    writer.Write(pose.body2camera_rotation);
    writer.Write(pose.distance);
    writer.Write(pose.centre_from_corner);
    writer.Write(pose.size);
    const std::vector<cv::linemod::Template> &levels =
        set.detector->getTemplates(kClassId, static_cast<int>(id));
    writer.Write<uint8_t>(static_cast<uint8_t>(levels.size()));
    for (const cv::linemod::Template &level : levels) {
      writer.Write<int32_t>(level.width);
      writer.Write<int32_t>(level.height);
      writer.Write<int32_t>(level.pyramid_level);
      features.clear();
      for (const cv::linemod::Feature &f : level.features)
        features.push_back({static_cast<int16_t>(f.x),
                            static_cast<int16_t>(f.y),
                            static_cast<int16_t>(f.label)});
      writer.WriteVector(features);
    }
  }
  Hasher checksum;
  checksum.Add(writer.buffer().data(), writer.buffer().size());
  writer.Write(checksum.digest());
  return writer.buffer();
}

// The set in a cache file, or nullptr with `reason` saying why not (absent,
// stale, damaged). Throws Error for a file that is not a template cache.
std::unique_ptr<internal::TemplateSet> ReadTemplates(
    const fs::path &path, uint64_t key, const Intrinsics &k,
    const ColorGlobalDetectorOptions &options, std::string *reason) {
  std::error_code error;
  if (!fs::exists(path, error)) {
    *reason = "does not exist yet";
    return nullptr;
  }
  const std::string bytes = ReadFileToString(path);  // refuses FIFOs, dirs
  if (bytes.empty()) {
    *reason = "is empty";
    return nullptr;
  }
  if (bytes.size() < kTemplateMagic.size() ||
      std::memcmp(bytes.data(), kTemplateMagic.data(), kTemplateMagic.size()))
    throw Error(
        "is not a kinetrack template cache and is left as it is (expected a "
        "file this detector wrote, or a path where it may write one)",
        path, "template_path");
  try {
    BinaryReader reader(bytes, path);
    reader.Read<std::array<char, 8>>();
    const uint32_t version = reader.Read<uint32_t>();
    if (version != kTemplateFormatVersion) {
      *reason = "has format version " + std::to_string(version) +
                " (this build reads " + std::to_string(kTemplateFormatVersion) +
                ")";
      return nullptr;
    }
    if (reader.Read<uint64_t>() != key) {
      *reason = "was made for another mesh, camera, OpenCV or template options";
      return nullptr;
    }
    Hasher checksum;
    checksum.Add(bytes.data(), bytes.size() - 8);
    uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
    if (checksum.digest() != stored) {
      *reason = "is damaged (checksum)";
      return nullptr;
    }
    auto set = NewTemplateSet(k, options);
    auto finite_positive = [](float value) {
      return std::isfinite(value) && value > 0.0f;
    };
    set->image_scale = reader.Read<float>();
    set->body_centre = reader.Read<Eigen::Vector3f>();
    const uint32_t n_axes = reader.Read<uint32_t>();
    if (!finite_positive(set->image_scale) || set->image_scale > 1.0f ||
        !set->body_centre.allFinite() || n_axes != 3)
      throw Error("implausible header values", path);
    for (uint32_t i = 0; i < n_axes; ++i) {
      set->principal_axes.push_back(reader.Read<Eigen::Vector3f>());
      if (!(std::abs(set->principal_axes.back().norm() - 1.0f) < 1e-3f))
        throw Error("a principal axis is not a unit vector", path);
    }
    const uint64_t n_templates = reader.Read<uint64_t>();
    if (n_templates == 0 || n_templates > (1u << 24))
      throw Error("implausible template count", path);
    for (uint64_t id = 0; id < n_templates; ++id) {
      internal::TemplatePose pose;
      pose.body2camera_rotation = reader.Read<Eigen::Matrix3f>();
      pose.distance = reader.Read<float>();
      pose.centre_from_corner = reader.Read<Eigen::Vector2f>();
      pose.size = reader.Read<float>();
      const Eigen::Matrix3f &r = pose.body2camera_rotation;
      if (!r.allFinite() ||
          !(r * r.transpose()).isApprox(Eigen::Matrix3f::Identity(), 1e-3f) ||
          !(r.determinant() > 0.0f) || !finite_positive(pose.distance) ||
          !pose.centre_from_corner.allFinite() || !finite_positive(pose.size))
        throw Error("implausible template pose", path);
      const int n_levels = reader.Read<uint8_t>();
      if (n_levels != kPyramidLevels)
        throw Error("a template with " + std::to_string(n_levels) +
                        " pyramid levels (expected " +
                        std::to_string(kPyramidLevels) + ")",
                    path);
      std::vector<cv::linemod::Template> levels(n_levels);
      for (int l = 0; l < n_levels; ++l) {
        cv::linemod::Template &level = levels[l];
        level.width = reader.Read<int32_t>();
        level.height = reader.Read<int32_t>();
        level.pyramid_level = reader.Read<int32_t>();
        const std::vector<PackedFeature> features =
            reader.ReadVector<PackedFeature>(
                static_cast<uint64_t>(options.n_features));
        if (level.pyramid_level != l || level.width < 0 || level.height < 0 ||
            level.width > 32767 || level.height > 32767 || features.empty())
          throw Error("implausible template level", path);
        for (const PackedFeature &f : features) {
          if (f[0] < 0 || f[1] < 0 || f[0] > level.width ||
              f[1] > level.height || f[2] < 0 || f[2] > 7)
            throw Error("a feature outside its template", path);
          level.features.emplace_back(f[0], f[1], f[2]);
        }
      }
      const int added = set->detector->addSyntheticTemplate(levels, kClassId);
      if (added != static_cast<int>(id))
        throw Error("template ids out of order", path);
      for (const cv::linemod::Template &level : levels)
        set->bytes += sizeof(level) +
                      level.features.size() * sizeof(cv::linemod::Feature);
      set->poses.push_back(pose);
    }
    set->bytes += set->poses.size() * sizeof(internal::TemplatePose);
    if (bytes.size() - reader.offset() != 8)
      throw Error("unexpected bytes after the templates", path);
    return set;
  } catch (const Error &damage) {
    *reason = std::string("is damaged (") + damage.what() + ")";
    return nullptr;
  }
}

// The templates from options.template_path where it holds them for this
// body, camera and options; else rendered (and written there).
std::unique_ptr<internal::TemplateSet> LoadOrRenderTemplateSet(
    const Body &body, const Intrinsics &k,
    const ColorGlobalDetectorOptions &options, const std::string &who,
    bool *from_cache) {
  *from_cache = false;
  if (options.template_path.empty())
    return RenderTemplates(body, k, options, who);
  const fs::path &path = options.template_path;
  const uint64_t key = TemplateKey(body, k, options);
  Stopwatch watch;
  std::string reason;
  std::unique_ptr<internal::TemplateSet> set =
      ReadTemplates(path, key, k, options, &reason);
  if (set) {
    *from_cache = true;
    KINETRACK_LOG(kInfo) << who << ": " << set->poses.size()
                         << " templates read from " << path.string() << " in "
                         << static_cast<int>(watch.ms()) << " ms";
    return set;
  }
  KINETRACK_LOG(kInfo) << who << ": template cache " << path.string() << " "
                       << reason << "; rendering the templates";
  set = RenderTemplates(body, k, options, who);
  try {
    std::error_code error;
    if (path.has_parent_path())
      fs::create_directories(path.parent_path(), error);
    WriteFileAtomically(path, SerializeTemplates(*set, key));
  } catch (const Error &failure) {
    KINETRACK_LOG(kWarning)
        << who << ": could not write the template cache (" << failure.what()
        << "); the templates are rendered at every start";
  }
  return set;
}

// The matcher's gate from a depth image registered with the colour image
// (the same intrinsics and pose): a template at distance d may match where a
// depth pixel within kGateRadius coarse cells of its centre measures a
// distance within [d / ratio - r, d * ratio + r] (r: the body's radius), or
// where fewer than a quarter of the pixels there have depth (nothing to
// decide by). Templates of one distance share a mask (set->gate_distances,
// set->gate.template_mask: made with the set).
constexpr int kGateRadius = 2;
void BuildDepthGate(const cv::Mat &depth, float depth_scale, float scale,
                    int cell_pixels, int columns, int rows, float radius,
                    float distance_ratio, internal::TemplateSet *set) {
  const std::vector<float> &distances = set->gate_distances;
  // Per cell: its pixels, those with depth, and per distance whether one of
  // them measures near it.
  cv::Mat &total = set->gate_total, &valid = set->gate_valid;
  total.create(rows, columns, CV_32F);
  valid.create(rows, columns, CV_32F);
  total.setTo(0);
  valid.setTo(0);
  std::vector<cv::Mat> &hits = set->gate_hits;
  hits.resize(distances.size());
  for (cv::Mat &hit : hits) {
    hit.create(rows, columns, CV_8U);
    hit.setTo(0);
  }
  const float to_cell = scale / cell_pixels;
  for (int v = 0; v < depth.rows; ++v) {
    const uint16_t *row = depth.ptr<uint16_t>(v);
    const int cell_row = static_cast<int>((v + 0.5f) * to_cell);
    if (cell_row >= rows) break;
    for (int u = 0; u < depth.cols; ++u) {
      const int cell_column = static_cast<int>((u + 0.5f) * to_cell);
      if (cell_column >= columns) break;
      ++total.at<float>(cell_row, cell_column);
      if (!row[u]) continue;
      ++valid.at<float>(cell_row, cell_column);
      const float z = row[u] * depth_scale;
      for (size_t k = 0; k < distances.size(); ++k)
        hits[k].at<uint8_t>(cell_row, cell_column) |=
            z > distances[k] / distance_ratio - radius &&
            z < distances[k] * distance_ratio + radius;
    }
  }
  // Over each cell's neighbourhood (cells outside the image count nothing).
  const int side = 2 * kGateRadius + 1;
  const cv::Size window(side, side);
  cv::boxFilter(total, total, -1, window, cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);
  cv::boxFilter(valid, valid, -1, window, cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);
  const cv::Mat undecided = 4 * valid < total;  // 255 where too sparse
  const cv::Mat kernel = cv::Mat::ones(window, CV_8U);
  internal::LineMatcher::Gate &gate = set->gate;
  gate.masks.resize(distances.size());
  for (size_t k = 0; k < distances.size(); ++k) {
    cv::dilate(hits[k], hits[k], kernel, cv::Point(-1, -1), 1,
               cv::BORDER_CONSTANT, cv::Scalar(0));
    hits[k] |= undecided;
    gate.masks[k].assign(hits[k].datastart, hits[k].dataend);
  }
}

// The templates of LoadOrRenderTemplateSet, handed to the matcher (whose
// copies take half the bytes of OpenCV's).
std::unique_ptr<internal::TemplateSet> LoadOrRenderTemplates(
    const Body &body, const Intrinsics &k,
    const ColorGlobalDetectorOptions &options, const std::string &who,
    bool *from_cache) {
  std::unique_ptr<internal::TemplateSet> set =
      LoadOrRenderTemplateSet(body, k, options, who, from_cache);
  set->matcher =
      std::make_unique<internal::LineMatcher>(set->detector, kClassId);
  set->detector.reset();
  set->bytes = set->matcher->bytes();
  // The depth gate's mask of each template: one per template distance.
  for (const internal::TemplatePose &t : set->poses) {
    auto it = std::find(set->gate_distances.begin(), set->gate_distances.end(),
                        t.distance);
    if (it == set->gate_distances.end())
      it = set->gate_distances.insert(it, t.distance);
    set->gate.template_mask.push_back(
        static_cast<int>(it - set->gate_distances.begin()));
    set->gate.centres.emplace_back(t.centre_from_corner.x(),
                                   t.centre_from_corner.y());
  }
  return set;
}

}  // namespace
#endif

ColorGlobalDetector::ColorGlobalDetector(std::string name, Optimizer &optimizer,
                                         const ColorCamera &camera,
                                         const Options &options,
                                         const DepthCamera *depth_camera)
    : Detector(std::move(name), optimizer),
      camera_(&camera),
      depth_camera_(depth_camera),
      options_((options.Validate(), options)) {
  const Body *body = optimizer.root_link().body();
  if (!body)
    throw Error("detector '" + this->name() +
                "': the root link of optimizer '" + optimizer.name() +
                "' has no body to detect");
  if (depth_camera_)
    internal::SampleSurface(*body, kDepthCheckPoints, &depth_points_,
                            &depth_normals_);
#if KINETRACK_HAVE_RGBD
  if (camera.intrinsics().width > 0)
    templates_ = LoadOrRenderTemplates(*body, camera.intrinsics(), options_,
                                       "detector '" + this->name() + "'",
                                       &templates_from_cache_);
#else
  throw Error("detector '" + this->name() +
              "': ColorGlobalDetector needs OpenCV's rgbd module "
              "(Debian libopencv-contrib-dev), which this build lacks");
#endif
}

ColorGlobalDetector::~ColorGlobalDetector() = default;

std::unique_ptr<ColorGlobalDetector> ColorGlobalDetector::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    Optimizer &optimizer, const ColorCamera &camera,
    const DepthCamera *depth_camera) {
  return std::make_unique<ColorGlobalDetector>(
      name, optimizer, camera, ReadOptionsFromMetafile<Options>(path, name),
      depth_camera);
}

// The measured minus the expected depth (depth camera frame) of the body's
// camera-facing surface points at `body2camera` that project onto valid
// depth pixels, in residuals_; their number.
size_t ColorGlobalDetector::DepthResiduals(
    const Transform3fA &body2camera) const {
  const cv::Mat &depth = depth_camera_->image();
  const Intrinsics &k = depth_camera_->intrinsics();
  const float scale = depth_camera_->depth_scale();
  const Transform3fA body2depth = depth_camera_->world2camera_pose() *
                                  camera_->camera2world_pose() * body2camera;
  residuals_.clear();
  for (size_t i = 0; i < depth_points_.size(); ++i) {
    Eigen::Vector3f p, n;
    int u = 0, v = 0;
    if (!internal::FacingPixel(body2depth, depth_points_[i], depth_normals_[i],
                               k, depth.cols, depth.rows, &p, &n, &u, &v))
      continue;
    const uint16_t raw = depth.at<uint16_t>(v, u);
    if (raw == 0) continue;
    residuals_.push_back(raw * scale - p.z());
  }
  return residuals_.size();
}

// Of the residuals the depth image decides, the fraction it confirms (within
// depth_inlier_distance) rather than contradicts (measured farther: the body
// would hide what is seen); nearer is an occluder and decides nothing. -1
// where too few points land on valid depth.
float ColorGlobalDetector::DepthAgreement(
    const Transform3fA &body2camera) const {
  if (DepthResiduals(body2camera) < kMinDepthCheckPoints) return -1.0f;
  int confirmed = 0, contradicted = 0;
  for (const float r : residuals_) {
    if (std::abs(r) < options_.depth_inlier_distance)
      ++confirmed;
    else if (r > 0.0f)
      ++contradicted;
  }
  return confirmed + contradicted > 0
             ? static_cast<float>(confirmed) / (confirmed + contradicted)
             : 0.0f;
}

// Moves a template match (the body's centre on the colour camera's `ray`,
// a unit vector) to the distance where the depth image confirms most of
// the body's camera-facing surface points and contradicts fewest (an
// occluder in front decides nothing, so it cannot pull the body forward),
// twice (the facing points change with the distance a little); false if
// the depth image rejects it (docs of min_depth_agreement). A match over
// pixels without depth is kept as it is.
bool ColorGlobalDetector::FitToDepth(const Eigen::Vector3f &ray,
                                     float template_distance,
                                     Transform3fA *body2camera) const {
  const Transform3fA color2depth =
      depth_camera_->world2camera_pose() * camera_->camera2world_pose();
  // How far the depth camera's z moves per metre along the ray.
  const float ray_z = (color2depth.linear() * ray).z();
  if (!(ray_z > 0.1f)) return true;
  const float width = 2.0f * options_.depth_inlier_distance;
  float moved = 0.0f;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t n = DepthResiduals(*body2camera);
    if (n < kMinDepthCheckPoints) return true;
    // The first move goes to one of the residuals: if none is a distance
    // the test below keeps, the match is dropped whichever it is (the same
    // arithmetic as below, so the same decision), without the sort. Most
    // matches at a wrong scale end here.
    if (pass == 0 &&
        std::none_of(residuals_.begin(), residuals_.end(), [&](float r) {
          const float distance = template_distance + r / ray_z;
          return distance * options_.distance_ratio > template_distance &&
                 distance < template_distance * options_.distance_ratio;
        }))
      return false;
    std::sort(residuals_.begin(), residuals_.end());
    // Windows [r_i, r_i + width]: confirmed j - i, contradicted n - j.
    long best_score = std::numeric_limits<long>::min();
    size_t best_begin = 0, best_end = 0;
    for (size_t i = 0, j = 0; i < n; ++i) {
      j = std::max(j, i);
      while (j < n && residuals_[j] <= residuals_[i] + width) ++j;
      const long score = static_cast<long>(j - i) - static_cast<long>(n - j);
      if (score > best_score) {
        best_score = score;
        best_begin = i;
        best_end = j;
      }
    }
    const float step = residuals_[(best_begin + best_end) / 2] / ray_z;
    body2camera->translation() += step * ray;
    moved += step;
    const float distance = template_distance + moved;
    if (!(distance * options_.distance_ratio > template_distance &&
          distance < template_distance * options_.distance_ratio))
      return false;
  }
  const float agreement = DepthAgreement(*body2camera);
  return agreement < 0.0f || agreement >= options_.min_depth_agreement;
}

int ColorGlobalDetector::n_templates() const {
  return templates_ ? static_cast<int>(templates_->poses.size()) : 0;
}

size_t ColorGlobalDetector::memory_bytes() const {
  return templates_ ? templates_->bytes : 0;
}

bool ColorGlobalDetector::templates_from_cache() const {
  return templates_from_cache_;
}

bool ColorGlobalDetector::DetectPoses() {
  report_ = ColorDetectionReport{};
#if KINETRACK_HAVE_RGBD
  const cv::Mat &image = camera_->image();
  if (image.empty() || image.type() != CV_8UC3) return false;
  const Intrinsics &k = camera_->intrinsics();
  if (!templates_ || templates_->intrinsics.f_u != k.f_u ||
      templates_->intrinsics.f_v != k.f_v ||
      templates_->intrinsics.width != k.width ||
      templates_->intrinsics.height != k.height)
    templates_ = LoadOrRenderTemplates(*optimizer().root_link().body(), k,
                                       options_, "detector '" + name() + "'",
                                       &templates_from_cache_);
  Stopwatch watch;
  // LINE-2D needs sizes divisible by its spreading steps; replicated
  // borders add no gradients.
  cv::Mat padded;
  const float s = templates_->image_scale;
  if (s == 1.0f)
    padded = image;
  else
    cv::resize(
        image, padded,
        cv::Size(std::max(1, static_cast<int>(std::lround(image.cols * s))),
                 std::max(1, static_cast<int>(std::lround(image.rows * s)))),
        0.0, 0.0, cv::INTER_AREA);
  const cv::Mat scaled = padded;
  const int pad_u = (kImageWidthMultiple - scaled.cols % kImageWidthMultiple) %
                    kImageWidthMultiple;
  const int pad_v =
      (kImageHeightMultiple - scaled.rows % kImageHeightMultiple) %
      kImageHeightMultiple;
  if (pad_u || pad_v)
    cv::copyMakeBorder(scaled, padded, 0, pad_v, 0, pad_u,
                       cv::BORDER_REPLICATE);
  // (The constructor sampled depth_points_ for any depth camera.)
  const bool use_depth = depth_camera_ &&
                         depth_camera_->image().type() == CV_16UC1 &&
                         depth_camera_->intrinsics().width > 0;
  std::vector<internal::LineMatch> matches;
  // Smoothed at the templates' scale: sensor noise and background texture
  // otherwise give gradient features that the clean templates match.
  if (options_.blur_sigma > 0.0f) {
    cv::GaussianBlur(padded, blurred_, cv::Size(0, 0), options_.blur_sigma);
    padded = blurred_;
  }
  const int n_threads =
      options_.n_matching_threads > 0
          ? options_.n_matching_threads
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // With a depth image registered with the colour image, templates are
  // matched only where it measures something near their distance.
  const bool gated = use_depth && options_.depth_gate &&
                     depth_camera_->intrinsics() == camera_->intrinsics() &&
                     depth_camera_->camera2world_pose().isApprox(
                         camera_->camera2world_pose(), 1e-5f);
  if (gated) {
    const int cell = templates_->matcher->coarse_cell_pixels();
    BuildDepthGate(
        depth_camera_->image(), depth_camera_->depth_scale(), s, cell,
        padded.cols / cell, padded.rows / cell,
        0.5f * optimizer().root_link().body()->maximum_body_diameter(),
        options_.distance_ratio, templates_.get());
  }
  templates_->matcher->Match(padded, options_.min_similarity, n_threads,
                             &matches, gated ? &templates_->gate : nullptr);
  report_.matching_ms = watch.ms();
  report_.n_matches = static_cast<int>(matches.size());
  if (matches.empty()) return false;

  // The best distinct matches, as body2camera poses.
  struct Candidate {
    Transform3fA body2camera;
    Eigen::Vector2f centre;
    float similarity;
  };
  std::vector<Candidate> candidates;
  for (const internal::LineMatch &match : matches) {
    if (static_cast<int>(candidates.size()) >= options_.n_candidates) break;
    const internal::TemplatePose &t = templates_->poses[match.template_id];
    // Pixel centres at integer coordinates in both images.
    const Eigen::Vector2f centre =
        ((Eigen::Vector2f(match.x, match.y) + t.centre_from_corner).array() +
         0.5f) /
            s -
        0.5f;
    const Eigen::Vector3f ray((centre.x() - k.pp_x) / k.f_u,
                              (centre.y() - k.pp_y) / k.f_v, 1.0f);
    Transform3fA body2camera = Transform3fA::Identity();
    body2camera.linear() = AlignOpticalAxis(ray) * t.body2camera_rotation;
    const Eigen::Vector3f centre_in_camera = t.distance * ray.normalized();
    // The template's body centre sat on its optical axis at t.distance.
    body2camera.translation() =
        centre_in_camera - body2camera.linear() * templates_->body_centre;
    // Distinct from the candidates so far (their image centres and
    // rotations, which the depth fit leaves as they are), then fitted to the
    // depth image: the fit is the costly part, and the matches near a
    // candidate are most of them.
    bool distinct = true;
    for (const Candidate &c : candidates) {
      if ((c.centre - centre).norm() < 0.2f * t.size / s &&
          RotationDifference(c.body2camera, body2camera) <
              45.0f * kPi / 180.0f) {
        distinct = false;
        break;
      }
    }
    if (!distinct) continue;
    if (use_depth && !FitToDepth(ray.normalized(), t.distance, &body2camera)) {
      ++report_.n_depth_rejected;
      continue;
    }
    candidates.push_back({body2camera, centre, match.similarity});
  }
  report_.n_candidates = static_cast<int>(candidates.size());
  report_.selection_ms = watch.ms() - report_.matching_ms;

  // Refine each with the optimizer's modalities; keep the best verified.
  watch.Restart();
  Link &root = optimizer().root_link();
  const Transform3fA original = root.link2world_pose();
  const Transform3fA body2link =
      root.link2world_pose().inverse() * root.body()->body2world_pose();
  bool verifiable = false;
  if (options_.appearance_check && !appearance_ &&
      internal::AppearanceCheck::Applies(*root.body()))
    appearance_ =
        std::make_unique<internal::AppearanceCheck>(*root.body(), *camera_);
  if (appearance_ && (appearance_->intrinsics().f_u != k.f_u ||
                      appearance_->intrinsics().width != k.width))
    appearance_ =
        std::make_unique<internal::AppearanceCheck>(*root.body(), *camera_);
  struct Scored {
    float quality = -1.0f, appearance = 0.0f, score = -1.0f, similarity = 0.0f;
    Transform3fA link2world, body2camera;
  };
  // Renderers the verification needs, each drawn once per hypothesis
  // (modalities may share them). The results' renderers that the
  // correspondences drew are not drawn again: the poses do not change
  // between the two, so the render would be the same.
  std::vector<Renderer *> correspondence_renderers, results_renderers;
  for (Modality *m : optimizer().modalities())
    for (Renderer *r : m->correspondence_renderers())
      correspondence_renderers.push_back(r);
  for (Modality *m : optimizer().modalities())
    for (Renderer *r : m->results_renderers())
      if (std::find(correspondence_renderers.begin(),
                    correspondence_renderers.end(),
                    r) == correspondence_renderers.end())
        results_renderers.push_back(r);
  // Refines one hypothesis with the optimizer's modalities and scores it.
  auto evaluate = [&](const Transform3fA &body2camera, float similarity) {
    ++report_.n_refined;
    optimizer().SetRootLinkPose(
        camera_->camera2world_pose() * body2camera * body2link.inverse(),
        options_.reset_joint_poses);
    optimizer().CalculateConsistentPoses();
    QualityMean mean;
    if (options_.n_corr_iterations > 0) {
      // Refined without occlusion handling, as a tracker starting from a
      // rough pose does: measured occlusions would let a candidate behind
      // the body take the body for its occluder and stay there. Verified
      // with it, at the refined pose, so that a candidate whose lines the
      // depth image shows hidden is not accepted. Region only, dev_x
      // (creamer, milk_carton, tv_remote; a_regular, d_occlusion), 120
      // detections: correct 25.0% -> 37.5%, wrong 58.3% -> 47.5%
      // (docs/eval.md).
      {
        const OcclusionHandlingSuspension suspension(optimizer().modalities());
        RefineStructures({&optimizer()}, options_.n_corr_iterations,
                         options_.n_update_iterations);
      }
      optimizer().CalculateConsistentPoses();
      StartRenderers(correspondence_renderers, /*force=*/true);
      for (Modality *m : optimizer().modalities())
        m->CalculateCorrespondences(0, options_.n_corr_iterations - 1);
      StartRenderers(results_renderers, /*force=*/true);
      for (Modality *m : optimizer().modalities()) {
        m->CalculateResults(0);
        mean.Add(*m);
      }
    }
    Scored scored;
    scored.similarity = similarity;
    scored.quality = mean.value();
    verifiable |= scored.quality >= 0.0f;
    scored.link2world = root.link2world_pose();
    scored.body2camera =
        camera_->world2camera_pose() * root.body()->body2world_pose();
    // Every hypothesis is ranked with its appearance, also those below
    // min_quality: a flipped one may reach it (dev_x and dev_y, region:
    // gating the appearance and the flips by min_quality 0.45 lost 2-4
    // points of correct detections).
    if (appearance_)
      scored.appearance = appearance_->Correlate(scored.body2camera, image);
    scored.score =
        (scored.quality >= 0.0f ? scored.quality : similarity / 100.0f) *
        (appearance_ ? 0.5f * (1.0f + scored.appearance) : 1.0f);
    return scored;
  };
  std::vector<Scored> scored;
  for (const Candidate &candidate : candidates)
    scored.push_back(evaluate(candidate.body2camera, candidate.similarity));
  auto by_score = [](const Scored &a, const Scored &b) {
    return a.score > b.score;
  };
  std::sort(scored.begin(), scored.end(), by_score);
  // A pose turned by `angle` about an axis through the body's centre (body
  // frame), for the symmetry flips and the appearance search below.
  auto turned_about_centre = [&](const Transform3fA &body2camera,
                                 const Eigen::Vector3f &axis, float angle) {
    Transform3fA turn = Transform3fA::Identity();
    turn.linear() = Eigen::AngleAxisf(angle, axis).toRotationMatrix();
    turn.translation() =
        templates_->body_centre - turn.linear() * templates_->body_centre;
    return body2camera * turn;
  };
  // A silhouette is the same for the body turned by 180 deg about an axis
  // of its symmetry (a box, a can): the best hypotheses are tried so turned
  // about the body's principal axes, which appearance may tell apart.
  if (options_.symmetry_flips && appearance_) {
    const size_t n_flipped = std::min<size_t>(3, scored.size());
    struct Turned {
      Transform3fA body2camera;
      float appearance;
    };
    std::vector<Turned> turned;
    for (size_t i = 0; i < n_flipped; ++i) {
      turned.clear();
      for (const Eigen::Vector3f &axis : templates_->principal_axes) {
        for (const float angle : {0.5f * kPi, kPi, 1.5f * kPi}) {
          const Transform3fA pose =
              turned_about_centre(scored[i].body2camera, axis, angle);
          // Ranked by appearance only where not all are refined (one
          // render each, far cheaper than a refinement).
          turned.push_back({pose, options_.n_refined_flips < 9
                                      ? appearance_->Correlate(pose, image)
                                      : 0.0f});
        }
      }
      const size_t n_refined =
          std::min<size_t>(options_.n_refined_flips, turned.size());
      std::stable_sort(turned.begin(), turned.end(),
                       [](const Turned &a, const Turned &b) {
                         return a.appearance > b.appearance;
                       });
      for (size_t j = 0; j < n_refined; ++j)
        scored.push_back(evaluate(turned[j].body2camera, scored[i].similarity));
    }
    std::sort(scored.begin(), scored.end(), by_score);
  }
  // The best hypotheses turned by small angles about the principal axes:
  // the silhouette of a body about an axis of near symmetry hardly changes,
  // so the refinement leaves such a turn as it is; the appearance shows it
  // (dev_x: the creamer's wrong detections were turns of 10-50 deg about
  // its axis, with the appearance at the truth 0.50 against 0.12).
  if (appearance_ && options_.n_appearance_searches > 0) {
    constexpr float kMinAppearanceGain = 0.05f;
    const size_t n_searched =
        std::min<size_t>(options_.n_appearance_searches, scored.size());
    std::vector<Scored> found;
    for (size_t i = 0; i < n_searched; ++i) {
      float best_appearance = scored[i].appearance + kMinAppearanceGain;
      std::optional<Transform3fA> best_turned;
      for (const Eigen::Vector3f &axis : templates_->principal_axes) {
        for (int step = -8; step <= 8; ++step) {  // 4 deg apart, up to 32
          if (step == 0) continue;
          const Transform3fA pose = turned_about_centre(
              scored[i].body2camera, axis, step * 4.0f * kPi / 180.0f);
          const float appearance = appearance_->Correlate(pose, image);
          if (appearance > best_appearance) {
            best_appearance = appearance;
            best_turned = pose;
          }
        }
      }
      if (best_turned)
        found.push_back(evaluate(*best_turned, scored[i].similarity));
    }
    report_.n_appearance_turns = static_cast<int>(found.size());
    scored.insert(scored.end(), found.begin(), found.end());
    std::sort(scored.begin(), scored.end(), by_score);
  }
  const Scored best = scored.empty() ? Scored{} : scored.front();
  const float best_quality = best.quality;
  const float best_similarity = best.similarity;
  const float best_appearance = best.appearance;
  const Transform3fA best_link2world =
      scored.empty() ? original : best.link2world;
  const Transform3fA best_body2camera =
      scored.empty() ? Transform3fA::Identity() : best.body2camera;
  report_.refinement_ms = watch.ms();
  report_.best_quality = best_quality;
  report_.best_similarity = best_similarity;
  report_.best_body2camera_pose = best_body2camera;
  report_.best_appearance = best_appearance;
  KINETRACK_LOG(kDebug) << "detector '" << name() << "': " << matches.size()
                        << " matches, " << candidates.size()
                        << " candidates, matching " << report_.matching_ms
                        << " ms, selection " << report_.selection_ms
                        << " ms, refinement " << report_.refinement_ms
                        << " ms, best quality " << best_quality
                        << ", appearance " << best_appearance;
  if (verifiable && best_quality < options_.min_quality) {
    optimizer().SetRootLinkPose(original, false);
    return false;
  }
  body2camera_ = best_body2camera;
  optimizer().SetRootLinkPose(best_link2world, false);
  return true;
#else
  return false;
#endif
}

}  // namespace kinetrack
