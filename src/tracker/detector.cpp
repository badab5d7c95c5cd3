// SPDX-License-Identifier: MIT
#include <kinetrack/camera/calibrate.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/tracker/detector.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

namespace kinetrack {

void StaticDetectorOptions::Validate() const {
  if (!IsRigid(link2world_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "link2world_pose");
}

StaticDetector::StaticDetector(std::string name, Optimizer &optimizer,
                               const Options &options)
    : Detector(std::move(name), optimizer), options_(options) {
  options_.Validate();
}

std::unique_ptr<StaticDetector> StaticDetector::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    Optimizer &optimizer) {
  return std::make_unique<StaticDetector>(
      name, optimizer, ReadOptionsFromMetafile<Options>(path, name));
}

bool StaticDetector::DetectPoses() {
  optimizer().SetRootLinkPose(options_.link2world_pose,
                              options_.reset_joint_poses);
  return true;
}

void ManualDetectorOptions::Validate() const {
  if (reference_points.size() < 4)
    throw Error("needs at least four points, got " +
                    std::to_string(reference_points.size()),
                {}, "reference_points");
}

ManualDetector::ManualDetector(std::string name, Optimizer &optimizer,
                               const ColorCamera &camera,
                               const Options &options)
    : Detector(std::move(name), optimizer),
      camera_(&camera),
      options_(options) {
  options_.Validate();
  if (!optimizer.root_link().body())
    throw Error("manual detector '" + this->name() +
                "': the root link of optimizer '" + optimizer.name() +
                "' has no body to place");
}

std::unique_ptr<ManualDetector> ManualDetector::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    Optimizer &optimizer, const ColorCamera &camera) {
  return std::make_unique<ManualDetector>(
      name, optimizer, camera, ReadOptionsFromMetafile<Options>(path, name));
}

void ManualDetector::SetClicks(const std::vector<cv::Point2f> &clicks) {
  clicks_ = clicks;
}

bool ManualDetector::CollectClicksInteractively() {
  const char *display = std::getenv("DISPLAY");
  if (!display || !*display) {
    KINETRACK_LOG(kWarning)
        << "manual detector '" << name()
        << "': no display to click in and no clicks supplied";
    return false;
  }
  const std::string window =
      name() + ": click the reference points in order, any key to cancel";
  std::vector<cv::Point2f> clicks;
  cv::namedWindow(window);
  cv::setMouseCallback(
      window,
      [](int event, int x, int y, int, void *data) {
        if (event == cv::EVENT_LBUTTONDOWN)
          static_cast<std::vector<cv::Point2f> *>(data)->emplace_back(
              static_cast<float>(x), static_cast<float>(y));
      },
      &clicks);
  if (!options_.detector_image_path.empty() &&
      std::filesystem::exists(options_.detector_image_path))
    cv::imshow(name() + ": where the points are",
               ReadImage(options_.detector_image_path));
  while (clicks.size() < options_.reference_points.size()) {
    cv::Mat image = camera_->image().clone();
    for (const auto &c : clicks)
      cv::circle(image, c, 3, cv::Scalar(0, 0, 255), cv::FILLED);
    cv::imshow(window, image);
    if (cv::waitKey(20) >= 0) break;
  }
  cv::destroyWindow(window);
  if (clicks.size() < options_.reference_points.size()) return false;
  clicks_ = clicks;
  return true;
}

bool ManualDetector::DetectPoses() {
  if (clicks_.size() != options_.reference_points.size() &&
      !CollectClicksInteractively())
    return false;
  std::vector<cv::Point3f> object;
  for (const auto &p : options_.reference_points)
    object.emplace_back(p.x(), p.y(), p.z());
  const Intrinsics &k = camera_->intrinsics();
  const cv::Matx33d camera_matrix(k.f_u, 0, k.pp_x, 0, k.f_v, k.pp_y, 0, 0, 1);
  cv::Vec3d rvec, tvec;
  bool solved = false;
  try {
    solved = object.size() == 4
                 ? cv::solvePnP(object, clicks_, camera_matrix, cv::noArray(),
                                rvec, tvec, false, cv::SOLVEPNP_AP3P)
                 : cv::solvePnP(object, clicks_, camera_matrix, cv::noArray(),
                                rvec, tvec, false, cv::SOLVEPNP_EPNP);
    if (solved)  // refine on all points
      solved = cv::solvePnP(object, clicks_, camera_matrix, cv::noArray(), rvec,
                            tvec, true, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception &exception) {
    KINETRACK_LOG(kWarning)
        << "manual detector '" << name() << "': PnP failed: " << exception.err;
    solved = false;
  }
  clicks_.clear();
  if (!solved) return false;
  Transform3fA body2camera = Transform3fA::Identity();
  body2camera.linear() = ExpSO3(Eigen::Vector3f(rvec[0], rvec[1], rvec[2]));
  body2camera.translation() << tvec[0], tvec[1], tvec[2];
  if (!body2camera.matrix().allFinite() ||
      body2camera.translation().z() <= 0.0f)
    return false;
  optimizer().SetRootLinkPose(camera_->camera2world_pose() * body2camera,
                              options_.reset_joint_poses);
  return true;
}

void MarkerDetectorOptions::Validate() const {
  const std::vector<std::string> names = ArucoDictionaryNames();
  if (names.empty())
    throw Error(
        "needs OpenCV's aruco module (libopencv-contrib-dev), which this "
        "build lacks",
        {}, "dictionary");
  if (std::find(names.begin(), names.end(), dictionary) == names.end()) {
    std::string list;
    for (const std::string &name : names) list += (list.empty() ? "" : ", ") + name;
    throw Error("unknown dictionary '" + dictionary + "' (expected one of " +
                    list + ")",
                {}, "dictionary");
  }
  if (marker_id < 0)
    throw Error("must be >= 0, got " + std::to_string(marker_id), {},
                "marker_id");
  if (!(marker_size > 0.0f && std::isfinite(marker_size)))
    throw Error("must be > 0 metres", {}, "marker_size");
  if (!IsRigid(marker2body_pose.matrix()))
    throw Error("must be a rigid transformation", {}, "marker2body_pose");
  if (!(max_reprojection_error > 0.0f))
    throw Error("must be > 0 pixels", {}, "max_reprojection_error");
}

MarkerDetector::MarkerDetector(std::string name, Optimizer &optimizer,
                               const ColorCamera &camera,
                               const Options &options)
    : Detector(std::move(name), optimizer),
      camera_(&camera),
      options_((options.Validate(), options)) {}

std::unique_ptr<MarkerDetector> MarkerDetector::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    Optimizer &optimizer, const ColorCamera &camera) {
  return std::make_unique<MarkerDetector>(
      name, optimizer, camera, ReadOptionsFromMetafile<Options>(path, name));
}

bool MarkerDetector::DetectPoses() {
  const cv::Mat &image = camera_->image();
  if (image.empty()) return false;
  std::vector<cv::Point2f> corners;
  if (!DetectArucoMarker(image, options_.dictionary, options_.marker_id,
                         &corners))
    return false;
  const float h = 0.5f * options_.marker_size;
  const std::vector<cv::Point3f> object = {
      {-h, h, 0.0f}, {h, h, 0.0f}, {h, -h, 0.0f}, {-h, -h, 0.0f}};
  const Intrinsics &k = camera_->intrinsics();
  const cv::Matx33d camera_matrix(k.f_u, 0, k.pp_x, 0, k.f_v, k.pp_y, 0, 0, 1);
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(object, corners, camera_matrix, cv::noArray(), rvec, tvec,
                    false, cv::SOLVEPNP_IPPE_SQUARE))
    return false;
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, camera_matrix, cv::noArray(),
                    projected);
  for (size_t n = 0; n < 4; ++n)
    if (cv::norm(projected[n] - corners[n]) > options_.max_reprojection_error)
      return false;
  Transform3fA marker2camera = Transform3fA::Identity();
  marker2camera.linear() = ExpSO3(Eigen::Vector3f(rvec[0], rvec[1], rvec[2]));
  marker2camera.translation() << tvec[0], tvec[1], tvec[2];
  if (!marker2camera.matrix().allFinite() ||
      marker2camera.translation().z() <= 0.0f)
    return false;
  marker2camera_ = marker2camera;
  optimizer().SetRootLinkPose(camera_->camera2world_pose() * marker2camera *
                                  options_.marker2body_pose.inverse(),
                              options_.reset_joint_poses);
  return true;
}

}  // namespace kinetrack
