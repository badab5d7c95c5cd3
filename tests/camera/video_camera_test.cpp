// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/frame_grabber.h>
#include <kinetrack/camera/openni2_camera.h>
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/io/image_io.h>

#include <atomic>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

constexpr int kWidth = 160, kHeight = 120;

Intrinsics TestIntrinsics() {
  Intrinsics k;
  k.f_u = 150.0f;
  k.f_v = 151.0f;
  k.pp_x = 79.5f;
  k.pp_y = 60.25f;
  k.width = kWidth;
  k.height = kHeight;
  return k;
}

// Frame i: a smooth pattern that moves with i, with i written into pixel
// (0, 0) so that frames can be told apart after any lossless codec.
cv::Mat Frame(int i) {
  cv::Mat image(kHeight, kWidth, CV_8UC3);
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u)
      image.at<cv::Vec3b>(v, u) = cv::Vec3b(
          static_cast<uint8_t>(128 + 100 * std::sin(0.1 * (u + 3 * i))),
          static_cast<uint8_t>(128 + 100 * std::cos(0.13 * (v - 2 * i))),
          static_cast<uint8_t>((u + v + i) % 256));
  image.at<cv::Vec3b>(0, 0) = cv::Vec3b(i, i, i);
  return image;
}

void WriteVideo(const fs::path &path, const char *fourcc, int n) {
  cv::VideoWriter writer(path.string(), cv::CAP_FFMPEG,
                         cv::VideoWriter::fourcc(fourcc[0], fourcc[1],
                                                 fourcc[2], fourcc[3]),
                         30.0, cv::Size(kWidth, kHeight));
  ASSERT_TRUE(writer.isOpened()) << fourcc;
  for (int i = 0; i < n; ++i) writer.write(Frame(i));
}

void WritePattern(const fs::path &dir, int n) {
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%04d.png", i);
    WriteImage(dir / name, Frame(i));
  }
}

// A camera over `video` with the test intrinsics.
VideoColorCamera::Options VideoOptions(const fs::path &video) {
  VideoColorCamera::Options options;
  options.video_path = video;
  options.calibration.intrinsics = TestIntrinsics();
  return options;
}

double MaxDifference(const cv::Mat &a, const cv::Mat &b) {
  double max = 0.0;
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::minMaxLoc(diff.reshape(1), nullptr, &max);
  return max;
}

TEST(VideoColorCamera, LosslessVideoAndImagePatternDeliverTheFramesExactly) {
  const fs::path dir = testing::CreateTestDir();
  WriteVideo(dir / "frames.avi", "FFV1", 5);
  WritePattern(dir / "pattern", 5);
  for (const bool pattern : {false, true}) {
    VideoColorCamera::Options options;
    if (pattern)
      options.image_pattern = dir / "pattern" / "%04d.png";
    else
      options.video_path = dir / "frames.avi";
    options.calibration.intrinsics = TestIntrinsics();
    VideoColorCamera camera("color_camera", options);
    EXPECT_EQ(camera.intrinsics(), TestIntrinsics());
    for (int i = 0; i < 5; ++i) {
      if (i > 0) {
        ASSERT_TRUE(camera.UpdateImage(true)) << i;
      }
      EXPECT_EQ(MaxDifference(camera.image(), Frame(i)), 0.0)
          << (pattern ? "pattern" : "video") << " frame " << i;
    }
    EXPECT_FALSE(camera.UpdateImage(true));  // end of the file
    EXPECT_EQ(camera.counts().delivered, 5);
  }
}

TEST(VideoColorCamera, LossyVideoStaysCloseAndLoopStartsOver) {
  const fs::path dir = testing::CreateTestDir();
  WriteVideo(dir / "frames.avi", "MJPG", 3);
  VideoColorCamera::Options options = VideoOptions(dir / "frames.avi");
  options.loop = true;
  VideoColorCamera camera("color_camera", options);
  for (int i = 1; i < 7; ++i) ASSERT_TRUE(camera.UpdateImage(true)) << i;
  // Frame 6 is frame 0 again; MJPG changes pixels by a few grey levels.
  cv::Mat mean_difference;
  cv::absdiff(camera.image(), Frame(0), mean_difference);
  EXPECT_LT(cv::mean(mean_difference)[0], 6.0);
  EXPECT_EQ(camera.n_images(), 7);
}

TEST(VideoColorCamera, MetafileErrorsNameTheKey) {
  const fs::path dir = testing::CreateTestDir();
  const std::string intrinsics =
      "intrinsics: {f_u: 150, f_v: 150, pp_x: 80, pp_y: 60, width: 160, "
      "height: 120}\n";
  auto expect_error = [&](const std::string &text, const std::string &key,
                          const std::string &reason) {
    WriteTextFile(dir / "camera.yaml", "%YAML:1.2\n" + text);
    EXPECT_TRUE(ThrowsErrorContaining(
        [&] { VideoColorCamera::FromMetafile("cam", dir / "camera.yaml"); },
        {(dir / "camera.yaml").string(), key, reason}))
        << text;
  };
  expect_error(intrinsics, "device", "no source given");
  expect_error(intrinsics + "device: 0\nvideo_path: a.avi\n", "video_path",
               "several sources");
  expect_error(intrinsics + "video_path: missing.avi\n", "video_path",
               "video file not found");
  expect_error(intrinsics + "image_pattern: frames.png\n", "image_pattern",
               "printf-style");
  expect_error("image_pattern: \"%04d.png\"\n", "intrinsics",
               "calibration_path");
  expect_error(intrinsics + "image_pattern: \"%04d.png\"\napi: directshow\n",
               "api", "expected any, ffmpeg");
  expect_error(intrinsics + "device: 0\nloop: 1\n", "loop",
               "video_path and image_pattern only");
  expect_error(intrinsics + "image_pattern: \"%04d.png\"\n"
                            "distortion_coefficients: [0.1, 0.2, 0.3]\n",
               "distortion_coefficients", "4, 5, 8, 12 or 14");
  // Frames of another size than the intrinsics: an error at start.
  WritePattern(dir, 2);
  expect_error(
      "intrinsics: {f_u: 150, f_v: 150, pp_x: 80, pp_y: 60, width: 320, "
      "height: 240}\nimage_pattern: \"%04d.png\"\n",
      "intrinsics", "delivers 160x120 frames, but its intrinsics are for 320x240");
  // A device that is not there: one clear error, never a hang.
  expect_error(intrinsics + "device_path: /dev/video_kinetrack_none\n",
               "device_path", "no such device");
  expect_error(intrinsics + "device: 63\n", "device", "could not open");
}

TEST(VideoColorCamera, RealTimePlaybackDropsTheFramesASlowConsumerMisses) {
  const fs::path dir = testing::CreateTestDir();
  WriteVideo(dir / "frames.avi", "FFV1", 30);
  VideoColorCamera::Options options = VideoOptions(dir / "frames.avi");
  options.real_time = true;
  options.fps = 100.0f;  // one frame per 10 ms
  VideoColorCamera camera("color_camera", options);
  std::vector<int> seen = {camera.image().at<cv::Vec3b>(0, 0)[0]};
  // A consumer three times slower than the source.
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    if (!camera.UpdateImage(true)) break;
    seen.push_back(camera.image().at<cv::Vec3b>(0, 0)[0]);
  }
  const FrameGrabberCounts counts = camera.counts();
  EXPECT_EQ(counts.captured, 30);
  EXPECT_EQ(counts.delivered, static_cast<int64_t>(seen.size()));
  EXPECT_GT(counts.dropped, 5);  // about two of every three frames
  EXPECT_EQ(counts.delivered + counts.dropped, seen.back() + 1);
  for (size_t n = 1; n < seen.size(); ++n) EXPECT_GT(seen[n], seen[n - 1]);
  // Paced at 100 fps (a loaded machine may fall behind, never ahead).
  EXPECT_GT(counts.capture_rate, 40.0);
  EXPECT_LT(counts.capture_rate, 115.0);
  testing::Figure(
      "real time at 100 fps, consumer at 33 fps: %lld delivered, "
      "%lld dropped, %.0f fps captured\n",
      static_cast<long long>(counts.delivered),
      static_cast<long long>(counts.dropped), counts.capture_rate);
}

// Two live cameras (real-time playback at 100 and 40 fps) updated as the
// tracker updates them: the second one's frame is the one captured nearest
// to the first one's.
TEST(VideoColorCamera, LiveCamerasArePairedByCaptureTime) {
  const fs::path dir = testing::CreateTestDir();
  WriteVideo(dir / "frames.avi", "FFV1", 120);
  auto make = [&](float fps) {
    VideoColorCamera::Options options = VideoOptions(dir / "frames.avi");
    options.real_time = true;
    options.fps = fps;
    return std::make_unique<VideoColorCamera>("camera", options);
  };
  auto fast = make(100.0f);
  auto slow = make(40.0f);
  std::vector<Camera *> cameras = {fast.get(), slow.get()};
  double worst = 0.0;
  for (int cycle = 0; cycle < 12; ++cycle) {
    std::this_thread::sleep_for(std::chrono::milliseconds(13));
    ASSERT_TRUE(UpdateCameraImages(cameras, true));
    ASSERT_TRUE(fast->live() && slow->live());
    worst = std::max(worst, std::abs(fast->timestamp() - slow->timestamp()));
  }
  testing::Figure(
      "paired capture times differ by at most %.1f ms (40 fps: "
      "frames 25 ms apart)\n",
      1000.0 * worst);
  // Nearest pairing keeps it near half the slow interval (12.5 ms); the bound
  // leaves room for scheduling delays on a loaded machine.
  EXPECT_LE(worst, 0.025);
}

TEST(FrameGrabber, SlowConsumerGetsTheNewestFrameAndDropsAreCounted) {
  std::atomic<int> produced{0};
  FrameGrabber grabber(
      "test",
      [&](GrabbedFrame *frame, std::string *failure) {
        if (produced >= 50) {
          *failure = "device unplugged";
          return false;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        frame->image = cv::Mat(1, 1, CV_32SC1, cv::Scalar(produced.load()));
        ++produced;
        return true;
      },
      2);
  GrabbedFrame frame;
  std::vector<int> seen;
  while (grabber.TakeNewest(true, std::chrono::milliseconds(1000), &frame)) {
    seen.push_back(frame.image.at<int>(0, 0));
    EXPECT_EQ(frame.sequence_number, seen.back());
    std::this_thread::sleep_for(std::chrono::milliseconds(9));
  }
  EXPECT_FALSE(grabber.timed_out());
  EXPECT_EQ(grabber.failure(), "device unplugged");
  ASSERT_GE(seen.size(), 3u);
  EXPECT_LT(seen.size(), 30u);
  // Every frame taken is newer than the last; the last one is the newest.
  for (size_t n = 1; n < seen.size(); ++n) EXPECT_GT(seen[n], seen[n - 1]);
  EXPECT_GE(seen.back(), 48);
  const FrameGrabberCounts counts = grabber.counts();
  EXPECT_EQ(counts.captured, 50);
  EXPECT_EQ(counts.delivered, static_cast<int64_t>(seen.size()));
  EXPECT_EQ(counts.dropped, seen.back() + 1 - counts.delivered);
}

TEST(FrameGrabber, ASilentSourceTimesOutInsteadOfHanging) {
  std::atomic<bool> release{false};
  FrameGrabber grabber("silent", [&](GrabbedFrame *, std::string *) {
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return false;
  });
  GrabbedFrame frame;
  EXPECT_FALSE(grabber.TakeNewest(true, std::chrono::milliseconds(50), &frame));
  EXPECT_TRUE(grabber.timed_out());
  release = true;
}

TEST(FrameGrabber, PairsASecondCameraByNearestTimestamp) {
  // Camera B delivers at 100 Hz with +-2 ms jitter, timestamps chosen by the
  // source; camera A's frames fall between them.
  std::atomic<int> n{0};
  const double start = SteadyClockSeconds();
  FrameGrabber b(
      "b",
      [&](GrabbedFrame *frame, std::string *) {
        const int i = n++;
        const double jitter = ((i * 7919) % 5 - 2) * 0.001;
        const double due = start + 0.010 * i + jitter;
        while (SteadyClockSeconds() < due)
          std::this_thread::sleep_for(std::chrono::microseconds(200));
        frame->image = cv::Mat(1, 1, CV_32SC1, cv::Scalar(i));
        frame->timestamp = due;
        return i < 200;
      },
      8);
  for (int k = 1; k <= 5; ++k) {
    const int expected = 10 * k + 3;  // the B frame A was captured closest to
    const double jitter = ((expected * 7919) % 5 - 2) * 0.001;
    const double a_time = start + 0.010 * expected + jitter + 0.0004;
    while (SteadyClockSeconds() < a_time)
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    GrabbedFrame frame;
    ASSERT_TRUE(b.TakeNearest(a_time, std::chrono::milliseconds(500), &frame));
    EXPECT_EQ(frame.image.at<int>(0, 0), expected) << k;
  }
}

// An ideal pinhole image distorted with known coefficients, then undistorted
// by the camera's Undistorter: the ideal image comes back.
TEST(Undistorter, RecoversThePinholeImageFromADistortedOne) {
  CameraCalibration calibration;
  calibration.intrinsics = TestIntrinsics();
  calibration.intrinsics.width = 320;
  calibration.intrinsics.height = 240;
  calibration.intrinsics.pp_x = 161.0f;
  calibration.intrinsics.pp_y = 118.5f;
  calibration.intrinsics.f_u = calibration.intrinsics.f_v = 260.0f;
  calibration.distortion_coefficients = {-0.28, 0.09, 0.001, -0.0005, 0.0};
  const Intrinsics &k = calibration.intrinsics;
  cv::Mat ideal(k.height, k.width, CV_8UC3);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      ideal.at<cv::Vec3b>(v, u) = cv::Vec3b(
          static_cast<uint8_t>(128 + 100 * std::sin(0.05 * u)),
          static_cast<uint8_t>(128 + 100 * std::cos(0.07 * v)),
          static_cast<uint8_t>(128 + 100 * std::sin(0.03 * (u + v))));
  const cv::Mat distorted =
      testing::LensDistorter(k, calibration.distortion_coefficients).Apply(ideal);
  const Undistorter undistorter(calibration, Undistorter::Interpolation::kLinear);
  EXPECT_EQ(undistorter.output_intrinsics(), calibration.intrinsics);
  cv::Mat undistorted;
  undistorter.Apply(distorted, &undistorted);
  // Compare inside the central region that the distorted image covers.
  const cv::Rect centre(40, 30, k.width - 80, k.height - 60);
  cv::Mat before, after;
  cv::absdiff(distorted(centre), ideal(centre), before);
  cv::absdiff(undistorted(centre), ideal(centre), after);
  const double before_error = cv::mean(before.reshape(1))[0];
  const double after_error = cv::mean(after.reshape(1))[0];
  testing::Figure("mean grey-level error: distorted %.2f, undistorted %.2f\n",
                  before_error, after_error);
  EXPECT_GT(before_error, 5.0);
  EXPECT_LT(after_error, 1.5);
}

TEST(CameraCalibration, OpenCVAndRosFilesReadIntoTheSameCalibration) {
  const fs::path dir = testing::CreateTestDir();
  WriteTextFile(dir / "opencv.yml", R"(%YAML:1.0
---
calibration_time: "Tue 15 Dec 2026"
nframes: 12
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 0.025
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 612.5, 0., 318.25, 0., 611.75, 241.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.12, 0.034, 0.0011, -0.0007, 0.002 ]
avg_reprojection_error: 0.31
)");
  WriteTextFile(dir / "ros.yaml", R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [612.5, 0, 318.25, 0, 611.75, 241.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.12, 0.034, 0.0011, -0.0007, 0.002]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [612.5, 0, 318.25, 0, 0, 611.75, 241.5, 0, 0, 0, 1, 0]
)");
  const CameraCalibration a = ReadCameraCalibration(dir / "opencv.yml");
  const CameraCalibration b = ReadCameraCalibration(dir / "ros.yaml");
  for (const CameraCalibration *c : {&a, &b}) {
    EXPECT_FLOAT_EQ(c->intrinsics.f_u, 612.5f);
    EXPECT_FLOAT_EQ(c->intrinsics.f_v, 611.75f);
    EXPECT_FLOAT_EQ(c->intrinsics.pp_x, 318.25f);
    EXPECT_FLOAT_EQ(c->intrinsics.pp_y, 241.5f);
    EXPECT_EQ(c->intrinsics.width, 640);
    EXPECT_EQ(c->intrinsics.height, 480);
    ASSERT_EQ(c->distortion_coefficients.size(), 5u);
    EXPECT_NEAR(c->distortion_coefficients[0], -0.12, 1e-6);
    EXPECT_NEAR(c->distortion_coefficients[4], 0.002, 1e-6);
    EXPECT_EQ(c->distortion_model, DistortionModel::kRadialTangential);
  }
  EXPECT_NEAR(a.rms_reprojection_error, 0.31, 1e-9);
  // Written and read back: the same values.
  WriteCameraCalibration(a, dir / "written.yaml");
  const CameraCalibration c = ReadCameraCalibration(dir / "written.yaml");
  EXPECT_EQ(c.intrinsics, a.intrinsics);
  EXPECT_EQ(c.distortion_coefficients.size(), 5u);
  EXPECT_NEAR(c.distortion_coefficients[2], 0.0011, 1e-6);
  // ROS's fisheye model.
  WriteTextFile(dir / "fisheye.yaml",
                "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: "
                "3\n  cols: 3\n  data: [300, 0, 320, 0, 300, 240, 0, 0, 1]\n"
                "distortion_model: equidistant\ndistortion_coefficients:\n  "
                "rows: 1\n  cols: 4\n  data: [0.1, -0.02, 0.003, -0.001]\n");
  EXPECT_EQ(ReadCameraCalibration(dir / "fisheye.yaml").distortion_model,
            DistortionModel::kFisheye);
}

TEST(CameraCalibration, BadFilesNameTheFileAndKey) {
  const fs::path dir = testing::CreateTestDir();
  const std::string size = "image_width: 640\nimage_height: 480\n";
  const std::string k =
      "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320, 0, 600, "
      "240, 0, 0, 1]\n";
  auto expect_error = [&](const std::string &text, const std::string &key,
                          const std::string &reason) {
    WriteTextFile(dir / "calibration.yaml", text);
    EXPECT_TRUE(ThrowsErrorContaining(
        [&] { ReadCameraCalibration(dir / "calibration.yaml"); },
        {(dir / "calibration.yaml").string(), key, reason}))
        << text;
  };
  expect_error(size, "camera_matrix", "missing");
  expect_error(k, "image_width", "missing");
  expect_error(size +
                   "camera_matrix:\n  rows: 2\n  cols: 3\n  data: [1, 0, 0, 0, "
                   "1, 0]\n",
               "camera_matrix", "3x3");
  expect_error(size +
                   "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, "
                   "320, 0, 600, 240]\n",
               "camera_matrix", "data holds 6 values");
  expect_error(size +
                   "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, "
                   "3200, 0, 600, 240, 0, 0, 1]\n",
               "camera_matrix", "outside the 640x480 image");
  expect_error(size + k +
                   "distortion_coefficients:\n  rows: 1\n  cols: 3\n  data: "
                   "[0.1, 0.2, 0.3]\n",
               "distortion_coefficients", "4, 5, 8, 12 or 14");
  expect_error(size + k + "distortion_model: kannala\n", "distortion_model",
               "expected plumb_bob");
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// No RGB-D device is attached to test machines: each OpenNI2 camera is one
// clear error naming its class and name, at once (never a hang).
TEST(OpenNI2Camera, WithoutADeviceIsOneClearErrorNamingTheCamera) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [] { OpenNI2ColorCamera("color", OpenNI2ColorCamera::Options{}); },
      {"OpenNI2ColorCamera 'color'",
       OpenNI2Available() ? "no OpenNI2 device found" : "no OpenNI2 support"}));
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [] { OpenNI2DepthCamera("depth", OpenNI2DepthCamera::Options{}); },
      {"OpenNI2DepthCamera 'depth'"}));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  const fs::path dir = testing::CreateTestDir();
  testing::WriteTextFile(dir / "camera.yaml",
                         "%YAML:1.2\noni_path: missing.oni\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { OpenNI2DepthCamera::FromMetafile("depth", dir / "camera.yaml"); },
      {(dir / "camera.yaml").string(), "oni_path", "recording not found"}));
  testing::WriteTextFile(dir / "camera.yaml",
                         "%YAML:1.2\nwidth: 640\nheight: 0\n");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { OpenNI2ColorCamera::FromMetafile("color", dir / "camera.yaml"); },
      {"width", "must be > 0"}));
}

}  // namespace
}  // namespace kinetrack
