// SPDX-License-Identifier: MIT
// MarkerDetector: an ArUco marker on a body, rendered over a real photo at
// known poses (an exact plane homography, supersampled), gives the body's
// pose; without the marker, or with half of it hidden, nothing wrong.
#include <gtest/gtest.h>
#include <kinetrack/camera/calibrate.h>
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/tracker/detector.h>

#include <opencv2/imgproc.hpp>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

constexpr int kMarkerPixels = 240, kMargin = 30;

// The marker image (white margin) drawn into `photo` as seen at
// `marker2camera` by a camera with `k`.
cv::Mat RenderMarker(const cv::Mat &marker, const cv::Mat &photo,
                     const Intrinsics &k, const Transform3fA &marker2camera,
                     float marker_size) {
  const double s = marker_size / kMarkerPixels;
  const double c = kMargin + 0.5 * kMarkerPixels;
  // Marker image pixel -> marker frame (x right, y up), metres.
  const cv::Matx33d plane(s, 0, (0.5 - c) * s, 0, -s, -(0.5 - c) * s, 0, 0, 1);
  const Eigen::Matrix3f r = marker2camera.linear();
  const Eigen::Vector3f t = marker2camera.translation();
  const cv::Matx33d pose(r(0, 0), r(0, 1), t.x(), r(1, 0), r(1, 1), t.y(),
                         r(2, 0), r(2, 1), t.z());
  const cv::Matx33d high(2.0 * k.f_u, 0, 2.0 * k.pp_x + 0.5, 0, 2.0 * k.f_v,
                         2.0 * k.pp_y + 0.5, 0, 0, 1);
  const cv::Size size_high(2 * k.width, 2 * k.height);
  cv::Mat marker_bgr, warped, mask;
  cv::cvtColor(marker, marker_bgr, cv::COLOR_GRAY2BGR);
  cv::warpPerspective(marker_bgr, warped, high * pose * plane, size_high,
                      cv::INTER_LINEAR);
  cv::warpPerspective(cv::Mat(marker.size(), CV_8UC1, cv::Scalar(255)), mask,
                      high * pose * plane, size_high, cv::INTER_LINEAR);
  cv::Mat background;
  cv::resize(photo, background, size_high);
  warped.copyTo(background, mask > 128);
  cv::Mat image;
  cv::resize(background, image, cv::Size(k.width, k.height), 0, 0,
             cv::INTER_AREA);
  return image;
}

struct MarkerRig {
  MarkerRig()
      : camera("camera", testing::RbotIntrinsics()),
        body("kitchen_scale",
             [] {
               Body::Options o;
               o.geometry_path = testing::ObjectsDir() / "kitchen_scale" /
                                 "kitchen_scale.obj";
               return o;
             }()),
        link("link", &body, {}),
        optimizer("optimizer", link) {}
  ExternalColorCamera camera;
  Body body;
  Link link;
  Optimizer optimizer;
};

TEST(MarkerDetector, FindsTheBodyPoseFromARenderedMarker) {
  if (!CharucoAvailable()) GTEST_SKIP() << "no OpenCV aruco module";
  MarkerRig rig;
  MarkerDetector::Options options;
  options.dictionary = "DICT_4X4_50";
  options.marker_id = 7;
  options.marker_size = 0.08f;
  // The marker on the body's top, turned.
  options.marker2body_pose = MakePose(0.0f, 0.0f, 0.4f, 0.01f, -0.02f, 0.05f);
  MarkerDetector detector("marker", rig.optimizer, rig.camera, options);
  const cv::Mat marker =
      DrawArucoMarker(options.dictionary, options.marker_id, kMarkerPixels,
                      kMargin);
  const cv::Mat photo = testing::BackgroundPhoto();
  ASSERT_FALSE(photo.empty());
  float worst_rotation = 0.0f, worst_translation = 0.0f;
  for (int n = 0; n < 8; ++n) {
    const float distance = 0.3f + 0.035f * n;
    // Facing the camera (marker z towards it), spun in its plane, tilted by
    // up to 35 degrees about an axis in the image plane.
    const float tilt = (0.15f + 0.45f * (n % 4) / 3.0f);
    const Eigen::Vector3f axis(std::cos(1.1f * n), std::sin(1.1f * n), 0.0f);
    Transform3fA marker2camera = Transform3fA::Identity();
    marker2camera.linear() =
        (Eigen::AngleAxisf(tilt, axis) *
         Eigen::AngleAxisf(0.8f * n, Eigen::Vector3f::UnitZ()) *
         Eigen::AngleAxisf(kPi, Eigen::Vector3f::UnitX()))
            .toRotationMatrix();
    marker2camera.translation() << 0.05f * std::sin(2.1f * n),
        0.04f * std::cos(1.7f * n), distance;
    rig.camera.PushImage(RenderMarker(marker, photo, rig.camera.intrinsics(),
                                      marker2camera, options.marker_size));
    if (!detector.DetectPoses()) {
      WriteImage("marker_view_failed.png", rig.camera.image());
      FAIL() << "view " << n << " (written to marker_view_failed.png)";
    }
    const Transform3fA truth =
        marker2camera * options.marker2body_pose.inverse();
    const PoseError error = ComputePoseError(rig.body.body2world_pose(), truth);
    worst_rotation = std::max(worst_rotation, error.rotation);
    worst_translation = std::max(worst_translation, error.translation);
  }
  // A single marker's tilt is poorly observed once it is small in the
  // image: a 6 cm marker at 0.7 m (55 px) was off by 7 deg in one view of
  // eight (the planar pose ambiguity), so the views stay within 0.55 m.
  testing::Figure(
      "marker 8 cm at 0.30-0.55 m, tilted 9 to 34 deg: worst %.3f "
      "deg, %.2f mm\n",
      worst_rotation * 180.0f / kPi, 1000.0f * worst_translation);
  EXPECT_LT(worst_rotation, 0.5f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.002f);

  // No marker: nothing detected, the pose left as it was.
  const Transform3fA before = rig.body.body2world_pose();
  rig.camera.PushImage(photo.size() == cv::Size(640, 512)
                           ? photo
                           : [&] {
                               cv::Mat resized;
                               cv::resize(photo, resized, cv::Size(640, 512));
                               return resized;
                             }());
  EXPECT_FALSE(detector.DetectPoses());
  EXPECT_TRUE(rig.body.body2world_pose().isApprox(before));
  // Another marker id: not this detector's.
  const cv::Mat other = DrawArucoMarker(options.dictionary, 3, kMarkerPixels,
                                        kMargin);
  rig.camera.PushImage(RenderMarker(other, photo, rig.camera.intrinsics(),
                                    MakePose(kPi, 0.2f, 0.3f, 0, 0, 0.5f),
                                    options.marker_size));
  EXPECT_FALSE(detector.DetectPoses());
  // Half of the marker hidden by a hand (grey): not seen, never a wrong
  // pose.
  cv::Mat hidden = RenderMarker(marker, photo, rig.camera.intrinsics(),
                                MakePose(kPi, 0.2f, 0.3f, 0, 0, 0.5f),
                                options.marker_size);
  hidden(cv::Rect(320, 0, 320, 512)).setTo(cv::Scalar(90, 110, 130));
  rig.camera.PushImage(hidden);
  if (detector.DetectPoses()) {
    const PoseError error = ComputePoseError(
        rig.body.body2world_pose(),
        MakePose(kPi, 0.2f, 0.3f, 0, 0, 0.5f) *
            options.marker2body_pose.inverse());
    EXPECT_LT(error.rotation, 2.0f * kPi / 180.0f);
  }
}

TEST(MarkerDetector, BadOptionsNameTheKey) {
  if (!CharucoAvailable()) GTEST_SKIP() << "no OpenCV aruco module";
  MarkerRig rig;
  MarkerDetector::Options options;
  options.dictionary = "DICT_3X3_9";
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MarkerDetector("m", rig.optimizer, rig.camera, options); },
      {"dictionary", "DICT_3X3_9", "DICT_4X4_50"}));
  options.dictionary = "DICT_4X4_50";
  options.marker_size = 0.0f;
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { MarkerDetector("m", rig.optimizer, rig.camera, options); },
      {"marker_size", "> 0"}));
}

}  // namespace
}  // namespace kinetrack
