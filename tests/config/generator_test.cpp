// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/io/obj_mesh.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/texture_modality.h>

#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <sstream>

#include "../support/cao_mesh.h"
#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
namespace fs = std::filesystem;
using testing::MakePose;
using testing::PoseYaml;
using testing::ReadFileToStringForTest;
using testing::ThrowsErrorContaining;
using testing::WriteTextFile;

// A model metafile in M3T's layout (642 views, models next to it).
constexpr const char *kModelMetafile =
    "%YAML:1.2\nmodel_path: \"INFER_FROM_NAME\"\nsphere_radius: 0.8\n"
    "n_divides: 3\nn_points: 200\nmax_radius_depth_offset: 0.05\n"
    "stride_depth_offset: 0.002\nuse_random_seed: 0\nimage_size: 600\n";

GeneratorOptions HeadlessOptions() {
  GeneratorOptions options;
  options.headless = true;
  return options;
}

// An M3T metafile's intrinsics block.
std::string IntrinsicsYaml(const Intrinsics &k) {
  std::ostringstream out;
  out << "intrinsics:\n  f_u: " << k.f_u << "\n  f_v: " << k.f_v
      << "\n  pp_x: " << k.pp_x << "\n  pp_y: " << k.pp_y
      << "\n  width: " << k.width << "\n  height: " << k.height << "\n";
  return out.str();
}

Transform3fA TruthAt(int frame) {
  const float t = 0.07f * frame;
  return MakePose(0.3f + 0.5f * std::sin(t), -0.4f + 0.7f * std::sin(0.6f * t),
                  0.2f * std::cos(t), 0.04f * std::sin(0.8f * t),
                  0.03f * std::cos(0.5f * t), 0.55f + 0.04f * std::sin(t));
}

// A recorded RGB-D sequence and an M3T-style configuration for it.
class Configurations : public ::testing::Test {
 protected:
  static constexpr int kFrames = 20;
  static void SetUpTestSuite() {
    root_ = fs::current_path() / "test_tmp" / "config_sequence";
    if (fs::exists(root_ / "done")) return;
    testing::SyntheticScene scene({"kitchen_scale"}, "building.jpg");
    scene.set_depth_noise(DepthNoiseOptions{});
    for (int frame = 0; frame < kFrames; ++frame) {
      scene.Render({TruthAt(frame)});
      char name[64];
      std::snprintf(name, sizeof(name), "%04d.png", frame);
      WriteImage(root_ / "color" / name, scene.color_camera().image());
      WriteImage(root_ / "depth" / name, scene.depth_camera().image());
    }
    WriteTextFile(root_ / "done", "");
  }
  // Writes the main file and metafiles of a region + depth tracker in M3T's
  // exact layout into `dir`.
  static void WriteM3TConfig(const fs::path &dir,
                             const std::string &extra_main = "",
                             const std::string &modality_extra = "") {
    const fs::path object =
        testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
    const std::string intrinsics = IntrinsicsYaml(testing::RbotIntrinsics());
    WriteTextFile(dir / "color_camera.yaml",
                  "%YAML:1.2\nload_directory: \"" + (root_ / "color").string() +
                      "\"\n" + intrinsics + "camera2world_pose: " +
                      PoseYaml(Transform3fA::Identity()) +
                      "image_name_pre: \"\"\nload_index: 0\nn_leading_zeros: "
                      "4\nimage_name_post: \"\"\n"
                      "load_image_type: \"png\"\n");
    WriteTextFile(dir / "depth_camera.yaml",
                  "%YAML:1.2\nload_directory: \"" + (root_ / "depth").string() +
                      "\"\n" + intrinsics + "camera2world_pose: " +
                      PoseYaml(Transform3fA::Identity()) +
                      "depth_scale: 0.001\nimage_name_pre: \"\"\nload_index: "
                      "0\nn_leading_zeros: 4\n"
                      "image_name_post: \"\"\nload_image_type: \"png\"\n");
    WriteTextFile(
        dir / "body.yaml",
        "%YAML:1.2\ngeometry_path: \"" + object.string() +
            "\"\ngeometry_unit_in_meter: 1.0\ngeometry_counterclockwise: 1\n"
            "geometry_enable_culling: 1\ngeometry2body_pose: " +
            PoseYaml(Transform3fA::Identity()));
    const std::string model = kModelMetafile;
    WriteTextFile(dir / "region_model.yaml", model);
    WriteTextFile(dir / "depth_model.yaml", model);
    WriteTextFile(dir / "region_modality.yaml",
                  "%YAML:1.2\nn_lines_max: 200\nscales: [6, 4, 2, "
                  "1]\nstandard_deviations: [15.0, 5.0, 3.5, 1.5]\n" +
                      modality_extra);
    WriteTextFile(dir / "detector.yaml",
                  "%YAML:1.2\nlink2world_pose: " + PoseYaml(TruthAt(0)));
    WriteTextFile(dir / "tracker.yaml",
                  "%YAML:1.2\nn_corr_iterations: 5\nn_update_iterations: 2\n");
    WriteTextFile(dir / "config.yaml", R"(%YAML:1.2
LoaderColorCamera:
  - name: color_camera
    metafile_path: "color_camera.yaml"

LoaderDepthCamera:
  - name: depth_camera
    metafile_path: "depth_camera.yaml"

Body:
  - name: kitchen_scale
    metafile_path: "body.yaml"

RendererGeometry:
  - name: renderer_geometry
    bodies: [kitchen_scale]

FocusedBasicDepthRenderer:
  - name: depth_renderer
    renderer_geometry: renderer_geometry
    camera: color_camera
    referenced_bodies: [kitchen_scale]

RegionModel:
  - name: region_model
    metafile_path: "region_model.yaml"
    body: kitchen_scale

DepthModel:
  - name: depth_model
    metafile_path: "depth_model.yaml"
    body: kitchen_scale

RegionModality:
  - name: region_modality
    metafile_path: "region_modality.yaml"
    body: kitchen_scale
    color_camera: color_camera
    region_model: region_model
    measure_occlusions: {depth_camera: depth_camera}

DepthModality:
  - name: depth_modality
    body: kitchen_scale
    depth_camera: depth_camera
    depth_model: depth_model
    model_occlusions: {focused_depth_renderer: depth_renderer}

Link:
  - name: kitchen_scale_link
    body: kitchen_scale
    modalities: [region_modality, depth_modality]

Optimizer:
  - name: optimizer
    root_link: kitchen_scale_link

StaticDetector:
  - name: detector
    metafile_path: "detector.yaml"
    optimizer: optimizer

NormalColorViewer:
  - name: color_viewer
    color_camera: color_camera
    renderer_geometry: renderer_geometry

Tracker:
  - name: tracker
    metafile_path: "tracker.yaml"
    optimizers: [optimizer]
    detectors: [detector]
    viewers: [color_viewer]
)" + extra_main);
  }
  // Detects, tracks the kFrames frames of the sequence and returns the
  // worst rotation (rad) and translation (m) error of `body`.
  struct SequenceErrors {
    float worst_rotation = 0.0f, worst_translation = 0.0f;
    float mean_rotation = 0.0f, mean_translation = 0.0f;
  };
  static SequenceErrors TrackSequenceErrors(Tracker &tracker,
                                            const Body &body) {
    tracker.ExecuteDetectionAndStartTracking();
    SequenceErrors errors;
    for (int frame = 0; frame < kFrames; ++frame) {
      EXPECT_TRUE(tracker.RunCycle(frame).images_available) << frame;
      const float rotation =
          RotationDifference(TruthAt(frame), body.body2world_pose());
      const float translation =
          TranslationDifference(TruthAt(frame), body.body2world_pose());
      errors.worst_rotation = std::max(errors.worst_rotation, rotation);
      errors.worst_translation =
          std::max(errors.worst_translation, translation);
      errors.mean_rotation += rotation / kFrames;
      errors.mean_translation += translation / kFrames;
    }
    return errors;
  }
  static std::pair<float, float> TrackSequence(Tracker &tracker,
                                               const Body &body) {
    const SequenceErrors errors = TrackSequenceErrors(tracker, body);
    return {errors.worst_rotation, errors.worst_translation};
  }
  static inline fs::path root_;
};

TEST_F(Configurations, M3TLayoutLoadsUnchangedAndTracks) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  auto configured = GenerateConfiguredTracker(dir / "config.yaml",
                                              HeadlessOptions());
  Tracker &tracker = configured->tracker();
  EXPECT_EQ(tracker.components().optimizers.size(), 1u);
  EXPECT_TRUE(fs::exists(
      dir / "region_model.bin"));  // INFER_FROM_NAME next to the metafile
  Body &body = *configured->body("kitchen_scale");
  const auto [worst_rotation, worst_translation] = TrackSequence(tracker, body);
  EXPECT_FALSE(
      tracker.RunCycle(kFrames).images_available);  // end of the sequence
  testing::Figure("configured tracker: worst %.3f deg, %.2f mm\n",
                  worst_rotation * 180 / kPi, 1000 * worst_translation);
  EXPECT_LT(worst_rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.005f);
  EXPECT_FALSE(configured->viewer("color_viewer")->image().empty());
}

// A RegionModel and a DepthModel of one body are generated from one render
// per view (MakeRegionAndDepthModels), into the caches they load from
// afterwards; a bad key in the depth model's metafile still names that file.
TEST_F(Configurations, RegionAndDepthModelOfABodyShareTheirRenders) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  std::vector<std::string> messages;
  std::mutex mutex;
  const LogLevel level = GetLogLevel();
  SetLogLevel(LogLevel::kInfo);
  SetLogSink([&](LogLevel, const std::string &message) {
    std::lock_guard<std::mutex> lock(mutex);
    messages.push_back(message);
  });
  auto count = [&](const std::string &part) {
    return std::count_if(messages.begin(), messages.end(), [&](const auto &m) {
      return m.find(part) != std::string::npos;
    });
  };
  {
    auto configured =
        GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
  }
  EXPECT_EQ(count("region model 'region_model' and depth model "
                  "'depth_model': one render per view for both"),
            1);
  EXPECT_TRUE(fs::exists(dir / "region_model.bin"));
  EXPECT_TRUE(fs::exists(dir / "depth_model.bin"));
  messages.clear();
  {
    auto configured =
        GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
  }
  EXPECT_EQ(count("one render per view"), 0);
  EXPECT_EQ(count("generated"), 0);
  ResetLogSink();
  SetLogLevel(level);

  testing::ReplaceInFile(dir / "depth_model.yaml", "n_points: 200",
                         "n_points: 0");
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] {
        GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
      },
      {"depth_model.yaml", "n_points"}));
}

// The same object as BOP ships its models (binary PLY in millimetres) and as
// a binary STL triangle soup, read through Assimp: tracked as closely as the
// OBJ (same thresholds as M3TLayoutLoadsUnchangedAndTracks).
TEST_F(Configurations, PlyAndStlMeshesTrackLikeTheObj) {
  if (!HaveAssimp()) GTEST_SKIP() << "built without Assimp";
  const fs::path object =
      testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
  const Mesh mesh = ReadObjMesh(object);
  for (const char *format : {"ply", "stl"}) {
    const fs::path dir = testing::CreateTestDir() / format;
    fs::create_directories(dir);
    WriteM3TConfig(dir);
    const fs::path mesh_path = dir / (std::string("kitchen_scale.") + format);
    if (std::string(format) == "ply")
      WritePlyMesh(mesh, mesh_path, 1000.0f);
    else
      WriteStlMesh(mesh, mesh_path, 1000.0f);
    WriteTextFile(dir / "body.yaml",
                  "%YAML:1.2\ngeometry_path: \"" + mesh_path.string() +
                      "\"\ngeometry_unit_in_meter: 0.001\n"
                      "geometry_counterclockwise: 1\n"
                      "geometry_enable_culling: 1\ngeometry2body_pose: " +
                      PoseYaml(Transform3fA::Identity()));
    auto configured = GenerateConfiguredTracker(dir / "config.yaml",
                                                HeadlessOptions());
    Body &body = *configured->body("kitchen_scale");
    EXPECT_EQ(body.mesh().triangles.size(), mesh.triangles.size()) << format;
    EXPECT_NEAR(body.maximum_body_diameter(),
                Body("obj", [&] {
                  Body::Options options;
                  options.geometry_path = object;
                  return options;
                }()).maximum_body_diameter(),
                1e-5f)
        << format;
    const auto [worst_rotation, worst_translation] =
        TrackSequence(configured->tracker(), body);
    testing::Figure("%s mesh: worst %.3f deg, %.2f mm\n", format,
                    worst_rotation * 180 / kPi, 1000 * worst_translation);
    EXPECT_LT(worst_rotation, 2.0f * kPi / 180.0f) << format;
    EXPECT_LT(worst_translation, 0.005f) << format;
  }
}

// The recorded colour frames as a lossless video (FFV1), a lossy one (MJPG)
// and an image pattern, read by a VideoColorCamera in place of the loader:
// the same poses (lossless: identical; lossy: within 1 mm / 0.5 deg).
TEST_F(Configurations, VideoColorCameraTracksLikeTheLoader) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  const std::string config = ReadFileToStringForTest(dir / "config.yaml");
  std::vector<cv::Mat> frames;
  for (int frame = 0; frame < kFrames; ++frame) {
    char name[64];
    std::snprintf(name, sizeof(name), "%04d.png", frame);
    frames.push_back(ReadImage(root_ / "color" / name));
  }
  for (const char *fourcc : {"FFV1", "MJPG"}) {
    // MJPG by OpenCV's own encoder at quality 100 (webcams deliver 80-95).
    const bool mjpg = std::string(fourcc) == "MJPG";
    cv::VideoWriter writer(
        (dir / (std::string(fourcc) + ".avi")).string(),
        mjpg ? cv::CAP_OPENCV_MJPEG : cv::CAP_FFMPEG,
        cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]),
        30.0, frames[0].size(),
        mjpg ? std::vector<int>{cv::VIDEOWRITER_PROP_QUALITY, 100}
             : std::vector<int>{});
    ASSERT_TRUE(writer.isOpened()) << fourcc;
    for (const cv::Mat &frame : frames) writer.write(frame);
  }
  const std::string intrinsics = IntrinsicsYaml(testing::RbotIntrinsics());
  WriteTextFile(dir / "ffv1_camera.yaml",
                "%YAML:1.2\nvideo_path: FFV1.avi\n" + intrinsics);
  WriteTextFile(dir / "mjpg_camera.yaml",
                "%YAML:1.2\nvideo_path: MJPG.avi\n" + intrinsics);
  WriteTextFile(dir / "pattern_camera.yaml",
                "%YAML:1.2\nimage_pattern: \"" + (root_ / "color").string() +
                    "/%04d.png\"\n" + intrinsics);
  auto track = [&](const std::string &camera_block) {
    std::string text = config;
    const std::string loader =
        "LoaderColorCamera:\n  - name: color_camera\n    metafile_path: "
        "\"color_camera.yaml\"\n";
    const size_t at = text.find(loader);
    EXPECT_NE(at, std::string::npos);
    text.replace(at, loader.size(), camera_block);
    WriteTextFile(dir / "video_config.yaml", text);
    auto configured = GenerateConfiguredTracker(dir / "video_config.yaml",
                                                HeadlessOptions());
    Tracker &tracker = configured->tracker();
    const Body &body = *configured->body("kitchen_scale");
    tracker.ExecuteDetectionAndStartTracking();
    std::vector<Transform3fA> poses;
    for (int frame = 0; frame < kFrames; ++frame) {
      EXPECT_TRUE(tracker.RunCycle(frame).images_available) << frame;
      poses.push_back(body.body2world_pose());
    }
    EXPECT_FALSE(tracker.RunCycle(kFrames).images_available);
    return poses;
  };
  auto video_block = [](const std::string &metafile) {
    return "VideoColorCamera:\n  - name: color_camera\n    metafile_path: \"" +
           metafile + "\"\n";
  };
  const auto loader_poses =
      track("LoaderColorCamera:\n  - name: color_camera\n    metafile_path: "
            "\"color_camera.yaml\"\n");
  const auto ffv1_poses = track(video_block("ffv1_camera.yaml"));
  const auto pattern_poses = track(video_block("pattern_camera.yaml"));
  const auto mjpg_poses = track(video_block("mjpg_camera.yaml"));
  // Lossy frames move the estimate by about the tracker's own precision:
  // compare the mean difference, and the errors to the ground truth.
  float mean_rotation = 0.0f, mean_translation = 0.0f;
  float png_error = 0.0f, mjpg_error = 0.0f;
  for (int frame = 0; frame < kFrames; ++frame) {
    EXPECT_TRUE(ffv1_poses[frame].isApprox(loader_poses[frame], 0.0f)) << frame;
    EXPECT_TRUE(pattern_poses[frame].isApprox(loader_poses[frame], 0.0f))
        << frame;
    mean_rotation +=
        RotationDifference(mjpg_poses[frame], loader_poses[frame]) / kFrames;
    mean_translation +=
        TranslationDifference(mjpg_poses[frame], loader_poses[frame]) / kFrames;
    png_error = std::max(png_error, TranslationDifference(TruthAt(frame),
                                                          loader_poses[frame]));
    mjpg_error = std::max(
        mjpg_error, TranslationDifference(TruthAt(frame), mjpg_poses[frame]));
  }
  testing::Figure(
      "MJPG against the PNG loader: mean %.3f deg, %.3f mm; worst error to "
      "the truth %.2f mm (PNG %.2f mm)\n",
      mean_rotation * 180 / kPi, 1000 * mean_translation, 1000 * mjpg_error,
      1000 * png_error);
  EXPECT_LT(mean_rotation, 0.5f * kPi / 180.0f);
  EXPECT_LT(mean_translation, 0.001f);
  EXPECT_LT(mjpg_error, 0.005f);  // the bound the loader run is held to
}

// An object's own error names it once, after the entry's label (it used to
// read "Tracker 'tracker': tracker 'tracker': ...").
TEST_F(Configurations, ObjectErrorsNameTheEntryOnce) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  std::string text = ReadFileToStringForTest(dir / "config.yaml");
  text.replace(text.find("Optimizer:\n"), 11,
               "Optimizer:\n  - name: optimizer2\n    root_link: "
               "kitchen_scale_link\n");
  text.replace(text.find("    optimizers: [optimizer]\n"), 28,
               "    optimizers: [optimizer2]\n");
  WriteTextFile(dir / "config.yaml", text);
  try {
    GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
    FAIL() << "a detector of an optimizer the tracker does not run was accepted";
  } catch (const Error &error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("Tracker 'tracker': detector 'detector' sets "
                           "optimizer 'optimizer'"),
              std::string::npos)
        << message;
    EXPECT_EQ(message.find("tracker 'tracker': "), std::string::npos)
        << message;
  }
}

// Lens distortion: the recorded frames distorted with known coefficients
// (barrel, k1 -0.25), read by a loader camera that knows them: the camera
// undistorts, and tracking is as accurate as on the pinhole frames.
TEST_F(Configurations, DistortedFramesAreUndistortedAndTrackAsWell) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  const Intrinsics k = testing::RbotIntrinsics();
  const std::vector<double> coefficients = {-0.25, 0.08, 0.0008, -0.0005, 0.0};
  const testing::LensDistorter distorter(k, coefficients);
  for (int frame = 0; frame < kFrames; ++frame) {
    char name[64];
    std::snprintf(name, sizeof(name), "%04d.png", frame);
    WriteImage(dir / "distorted" / name,
               distorter.Apply(ReadImage(root_ / "color" / name)));
  }
  std::ostringstream distortion;
  distortion << "distortion_coefficients: [";
  for (size_t n = 0; n < coefficients.size(); ++n)
    distortion << (n ? ", " : "") << coefficients[n];
  distortion << "]\n";
  std::string camera = ReadFileToStringForTest(dir / "color_camera.yaml");
  camera.replace(camera.find((root_ / "color").string()),
                 (root_ / "color").string().size(),
                 (dir / "distorted").string());
  std::vector<SequenceErrors> all;
  auto track = [&](const std::string &camera_text) {
    WriteTextFile(dir / "color_camera.yaml", camera_text);
    auto configured = GenerateConfiguredTracker(dir / "config.yaml",
                                                HeadlessOptions());
    all.push_back(TrackSequenceErrors(configured->tracker(),
                                      *configured->body("kitchen_scale")));
    return std::pair<float, float>{all.back().worst_rotation,
                                   all.back().worst_translation};
  };
  const auto [pinhole_rotation, pinhole_translation] =
      track(ReadFileToStringForTest(dir / "color_camera.yaml"));
  const auto [raw_rotation, raw_translation] = track(camera);
  const auto [undistorted_rotation, undistorted_translation] =
      track(camera + distortion.str());
  testing::Figure(
      "worst error: pinhole frames %.2f deg %.2f mm; distorted frames read "
      "as pinhole %.2f deg %.2f mm; undistorted by the camera %.2f deg %.2f "
      "mm\n",
      pinhole_rotation * 180 / kPi, 1000 * pinhole_translation,
      raw_rotation * 180 / kPi, 1000 * raw_translation,
      undistorted_rotation * 180 / kPi, 1000 * undistorted_translation);
  testing::Figure(
      "mean error: pinhole %.3f deg %.3f mm; as pinhole %.3f deg %.3f mm; "
      "undistorted %.3f deg %.3f mm\n",
      all[0].mean_rotation * 180 / kPi, 1000 * all[0].mean_translation,
      all[1].mean_rotation * 180 / kPi, 1000 * all[1].mean_translation,
      all[2].mean_rotation * 180 / kPi, 1000 * all[2].mean_translation);
  // Means, and the worst rotation: the worst frame's translation moves by
  // 0.2 mm with any micrometre change of the model (2.30 against 1.52 mm
  // with 16-bit model codes, 2.50 against 1.46 with 12-bit; docs/eval.md).
  const SequenceErrors &pinhole = all[0], &raw = all[1], &undistorted = all[2];
  EXPECT_LT(undistorted_rotation, pinhole_rotation + 0.3f * kPi / 180.0f);
  EXPECT_LT(undistorted.mean_rotation,
            pinhole.mean_rotation + 0.1f * kPi / 180.0f);
  EXPECT_LT(undistorted.mean_translation, pinhole.mean_translation + 0.001f);
  EXPECT_GT(raw.mean_translation, 2.0f * undistorted.mean_translation);
  EXPECT_GT(raw_translation, undistorted_translation);
}

// kinetrack record: a configuration's cameras (here a VideoColorCamera over
// an image pattern and a depth loader) recorded, then replayed in place of
// them: bit-identical frames and identical poses.
TEST_F(Configurations, RecordThenReplayGivesIdenticalFramesAndPoses) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  std::string text = ReadFileToStringForTest(dir / "config.yaml");
  const std::string loader =
      "LoaderColorCamera:\n  - name: color_camera\n    metafile_path: "
      "\"color_camera.yaml\"\n";
  text.replace(text.find(loader), loader.size(),
               "VideoColorCamera:\n  - name: color_camera\n    "
               "metafile_path: \"pattern_camera.yaml\"\n");
  WriteTextFile(dir / "video_config.yaml", text);
  WriteTextFile(dir / "pattern_camera.yaml",
                "%YAML:1.2\nimage_pattern: \"" + (root_ / "color").string() +
                    "/%04d.png\"\n" +
                    IntrinsicsYaml(testing::RbotIntrinsics()));
  constexpr int kRecorded = 8;
  {
    GeneratorOptions options = HeadlessOptions();
    options.cameras_only = true;
    auto cameras = GenerateConfiguredTracker(dir / "video_config.yaml", options);
    std::vector<Camera *> list;
    for (const auto &camera : cameras->cameras()) list.push_back(camera.get());
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(RecordCameras(list, dir / "recording", kRecorded), kRecorded);
    // Never into a folder that holds files.
    EXPECT_TRUE(testing::ThrowsErrorContaining(
        [&] { RecordCameras(list, dir / "recording", 2); },
        {"recording", "not an empty directory"}));
  }
  for (int frame = 0; frame < kRecorded; ++frame) {
    char source[64], recorded[64];
    std::snprintf(source, sizeof(source), "%04d.png", frame);
    std::snprintf(recorded, sizeof(recorded), "_image_%d.png", frame);
    for (const char *camera : {"color_camera", "depth_camera"}) {
      const cv::Mat a = ReadImage(root_ /
                                  (std::string(camera) == "color_camera"
                                       ? "color"
                                       : "depth") /
                                  source);
      const cv::Mat b =
          ReadImage(dir / "recording" / (std::string(camera) + recorded));
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << camera << " " << frame;
    }
  }
  auto track = [&](const fs::path &replay) {
    GeneratorOptions options = HeadlessOptions();
    options.replay_directory = replay;
    auto configured = GenerateConfiguredTracker(dir / "video_config.yaml", options);
    Tracker &tracker = configured->tracker();
    tracker.ExecuteDetectionAndStartTracking();
    std::vector<Transform3fA> poses;
    for (int frame = 0; frame < kRecorded; ++frame) {
      EXPECT_TRUE(tracker.RunCycle(frame).images_available) << frame;
      poses.push_back(configured->body("kitchen_scale")->body2world_pose());
    }
    if (!replay.empty()) {
      EXPECT_FALSE(tracker.RunCycle(kRecorded).images_available);
    }
    return poses;
  };
  const auto live = track({});
  const auto replayed = track(dir / "recording");
  for (int frame = 0; frame < kRecorded; ++frame)
    EXPECT_TRUE(replayed[frame].isApprox(live[frame], 0.0f)) << frame;
  // A replay folder without the camera's metafile: an error before tracking.
  GeneratorOptions options = HeadlessOptions();
  options.replay_directory = dir / "missing";
  EXPECT_TRUE(testing::ThrowsErrorContaining(
      [&] { GenerateConfiguredTracker(dir / "video_config.yaml", options); },
      {"missing", "color_camera.yaml"}));
}

// Region + depth + texture on one body, the texture modality with a
// metafile, measured and modeled occlusions, as M3T writes it.
TEST_F(Configurations, TextureModalityFusesWithRegionAndDepth) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir, R"(
FocusedSilhouetteRenderer:
  - name: silhouette_renderer
    renderer_geometry: renderer_geometry
    camera: color_camera
    referenced_bodies: [kitchen_scale]

TextureModality:
  - name: texture_modality
    metafile_path: "texture_modality.yaml"
    body: kitchen_scale
    color_camera: color_camera
    focused_silhouette_renderer: silhouette_renderer
    measure_occlusions: {depth_camera: depth_camera}
    model_occlusions: {focused_depth_renderer: depth_renderer}
)");
  WriteTextFile(dir / "texture_modality.yaml",
                "%YAML:1.2\ndescriptor_type: 4\norb_n_features: 500\n"
                "n_keyframes: 2\nstandard_deviations: [15.0, 5.0]\n");
  std::string main = ReadFileToStringForTest(dir / "config.yaml");
  const std::string list = "modalities: [region_modality, depth_modality]";
  main.replace(
      main.find(list), list.size(),
      "modalities: [region_modality, depth_modality, texture_modality]");
  WriteTextFile(dir / "config.yaml", main);
  auto configured = GenerateConfiguredTracker(dir / "config.yaml",
                                              HeadlessOptions());
  auto *texture =
      dynamic_cast<TextureModality *>(configured->modality("texture_modality"));
  ASSERT_NE(texture, nullptr);
  EXPECT_EQ(texture->options().orb_n_features, 500);
  EXPECT_EQ(texture->options().n_keyframes, 2);
  Tracker &tracker = configured->tracker();
  Body &body = *configured->body("kitchen_scale");
  const auto [worst_rotation, worst_translation] = TrackSequence(tracker, body);
  testing::Figure(
      "region + depth + texture: worst %.3f deg, %.2f mm, %d texture "
      "keyframes\n",
      worst_rotation * 180 / kPi, 1000 * worst_translation,
      texture->n_keyframes_taken());
  EXPECT_GE(texture->n_keyframes_taken(), 1);
  EXPECT_LT(worst_rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.005f);
}

struct BadCase {
  std::string description;
  std::string extra_main;    // appended to config.yaml
  std::string replace_from;  // replaced in config.yaml
  std::string replace_to;
  std::vector<std::string> fragments;
};

TEST_F(Configurations, ErrorsNameTheFileEntryAndKey) {
  const std::vector<BadCase> cases = {
      {"unknown class",
       "Bdy:\n  - name: x\n",
       "",
       "",
       {"config.yaml", "unknown class 'Bdy'", "did you mean 'Body'"}},
      {"unknown key",
       "",
       "    region_model: region_model\n",
       "    region_model: region_model\n    region_modle: x\n",
       {"config.yaml", "RegionModality 'region_modality'", "'region_modle'",
        "did you mean 'region_model'"}},
      {"missing reference",
       "",
       "    body: kitchen_scale\n    color_camera",
       "    body: kitchen_scal\n    color_camera",
       {"RegionModality 'region_modality'", "key 'body'",
        "no Body named 'kitchen_scal'", "did you mean 'kitchen_scale'"}},
      {"wrong kind",
       "",
       "    depth_camera: depth_camera\n    depth_model",
       "    depth_camera: color_camera\n    depth_model",
       {"DepthModality 'depth_modality'", "key 'depth_camera'",
        "'color_camera' is a LoaderColorCamera, not a depth camera"}},
      {"duplicate name",
       "",
       "Optimizer:\n  - name: optimizer\n    root_link: kitchen_scale_link\n",
       "Optimizer:\n  - name: optimizer\n    root_link: kitchen_scale_link\n  "
       "- name: optimizer\n    root_link: kitchen_scale_link\n",
       {"Optimizer 'optimizer'", "another Optimizer has this name"}},
      {"missing metafile",
       "",
       "    metafile_path: \"region_model.yaml\"\n",
       "",
       {"RegionModel 'region_model'", "metafile_path", "required"}},
      {"bad nested reference",
       "",
       "measure_occlusions: {depth_camera: depth_camera}",
       "measure_occlusions: {camera: depth_camera}",
       {"RegionModality 'region_modality'", "depth_camera: <name>"}},
      {"no tracker",
       "",
       "Tracker:\n",
       "Trackers:\n",
       {"unknown class 'Trackers'", "did you mean 'Tracker'"}},
      {"not built",
       "RealSenseColorCamera:\n  - name: t\n",
       "",
       "",
       {"RealSenseColorCamera 't'", "not available"}},
      {"misspelt texture key",
       "FocusedSilhouetteRenderer:\n  - name: silhouette\n    "
       "renderer_geometry: "
       "renderer_geometry\n    camera: color_camera\n    referenced_bodies: "
       "[kitchen_scale]\nTextureModality:\n  - name: texture\n    "
       "metafile_path: \"texture.yaml\"\n    body: kitchen_scale\n    "
       "color_camera: color_camera\n    focused_silhouette_renderer: "
       "silhouette\n",
       "",
       "",
       {"texture.yaml", "'orb_n_feature'", "did you mean 'orb_n_features'"}},
      {"colour detector range",
       "ColorGlobalDetector:\n  - name: color_detector\n    metafile_path: "
       "\"color_detector.yaml\"\n    optimizer: optimizer\n    "
       "color_camera: color_camera\n",
       "",
       "",
       {"color_detector.yaml", "max_distance", "must be >= min_distance"}},
  };
  for (const BadCase &c : cases) {
    const fs::path dir = testing::CreateTestDir() / c.description;
    WriteM3TConfig(dir, c.extra_main);
    WriteTextFile(dir / "texture.yaml", "%YAML:1.2\norb_n_feature: 500\n");
    WriteTextFile(dir / "color_detector.yaml",
                  "%YAML:1.2\nmin_distance: 0.5\nmax_distance: 0.3\n");
    std::string main = ReadFileToStringForTest(dir / "config.yaml");
    if (!c.replace_from.empty()) {
      const size_t at = main.find(c.replace_from);
      ASSERT_NE(at, std::string::npos) << c.description;
      main.replace(at, c.replace_from.size(), c.replace_to);
      WriteTextFile(dir / "config.yaml", main);
    }
    EXPECT_TRUE(ThrowsErrorContaining(
        [&] {
          GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
        },
        std::initializer_list<std::string>{}))
        << c.description;
    try {
      GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
    } catch (const Error &error) {
      for (const std::string &fragment : c.fragments)
        EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
            << c.description << ": '" << error.what() << "' lacks '" << fragment
            << "'";
    }
  }
}

TEST_F(Configurations, CyclesAndIdClashesAreErrors) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  const fs::path object = testing::ObjectsDir() / "old_jar" / "old_jar.obj";
  WriteTextFile(dir / "jar.yaml",
                "geometry_path: " + object.string() + "\nbody_id: 7\n");
  WriteTextFile(dir / "jar2.yaml",
                "geometry_path: " + object.string() + "\nbody_id: 7\n");
  WriteTextFile(dir / "clash.yaml",
                "Body:\n  - name: a\n    metafile_path: jar.yaml\n  - name: "
                "b\n    metafile_path: jar2.yaml\n"
                "RendererGeometry:\n  - name: g\n    bodies: [a, "
                "b]\nTracker:\n  - name: t\n    optimizers: []\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { GenerateConfiguredTracker(dir / "clash.yaml"); },
      {"RendererGeometry 'g'", "same body_id 7"}));
  // Children are defined before their parents, so a cycle can only come
  // from a link listing itself; the optimizer catches deeper ones.
  WriteTextFile(dir / "cycle.yaml",
                "Link:\n  - name: a\n  - name: b\n    child_links: [a]\n  - "
                "name: c\n    child_links: [c]\n"
                "Tracker:\n  - name: t\n    optimizers: []\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { GenerateConfiguredTracker(dir / "cycle.yaml"); },
      {"Link 'c'", "no Link named 'c'"}));
}

TEST(ConfigSchema, EveryClassHasKeysAndTheDocumentListsThemAll) {
  const auto schema = ConfigSchema();
  std::set<std::string> names;
  for (const auto &c : schema) names.insert(c.name);
  for (const char *required : {"Body",
                               "RendererGeometry",
                               "ColorHistograms",
                               "LoaderColorCamera",
                               "LoaderDepthCamera",
                               "FocusedBasicDepthRenderer",
                               "FullBasicDepthRenderer",
                               "FocusedSilhouetteRenderer",
                               "FullSilhouetteRenderer",
                               "FocusedNormalRenderer",
                               "FullNormalRenderer",
                               "RegionModel",
                               "DepthModel",
                               "RegionModality",
                               "DepthModality",
                               "TextureModality",
                               "Link",
                               "Constraint",
                               "SoftConstraint",
                               "Optimizer",
                               "StaticDetector",
                               "ManualDetector",
                               "Refiner",
                               "ImageColorViewer",
                               "ImageDepthViewer",
                               "NormalColorViewer",
                               "NormalDepthViewer",
                               "Tracker"})
    EXPECT_TRUE(names.count(required)) << required;
  // docs/config.md documents every class and key: "## Class" headings and
  // "| `key` |" table rows, entry keys and metafile keys alike.
  const std::string doc = ReadFileToStringForTest(
      fs::path(KINETRACK_SOURCE_DIR) / "docs" / "config.md");
  std::map<std::string, std::set<std::string>> documented;
  std::string current;
  std::istringstream lines(doc);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("## ", 0) == 0) {
      current = line.substr(3);
      documented[current];
    } else if (!current.empty() && line.rfind("| `", 0) == 0) {
      const size_t end = line.find('`', 3);
      documented[current].insert(line.substr(3, end - 3));
    }
  }
  for (const auto &c : schema) {
    ASSERT_TRUE(documented.count(c.name))
        << "docs/config.md lacks a section for " << c.name;
    std::set<std::string> code(c.entry_keys.begin(), c.entry_keys.end());
    code.insert(c.metafile_keys.begin(), c.metafile_keys.end());
    EXPECT_EQ(documented[c.name], code)
        << "keys of " << c.name
        << " differ between docs/config.md and the code";
  }
  for (const auto &[name, keys] : documented) {
    if (name == "Conventions") continue;
    EXPECT_TRUE(names.count(name))
        << "docs/config.md documents unknown class " << name;
  }
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// The layout of M3T's own tracker test: the main file names itself as the
// metafile of some entries and carries their parameters at the top level
// (keys that are not classes), and metafiles hold keys that M3T ignores.
TEST_F(Configurations, M3TSelfReferencingConfigRunsUnchanged) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir,
                 "\nmeasure_occlusions: 1\ndisplay_images: 0\nn_points: 200\n"
                 "min_n_unoccluded_lines: 0\n",
                 "n_lines: 200\n");
  std::string main = ReadFileToStringForTest(dir / "config.yaml");
  auto insert_after = [&](const std::string &anchor, const std::string &text) {
    const size_t at = main.find(anchor);
    ASSERT_NE(at, std::string::npos) << anchor;
    main.insert(at + anchor.size(), text);
  };
  insert_after("  - name: depth_modality\n",
               "    metafile_path: \"config.yaml\"\n");
  insert_after("  - name: color_viewer\n", "    metafile_path: \"config.yaml\"\n");
  WriteTextFile(dir / "config.yaml", main);

  std::vector<std::string> logged;
  SetLogSink([&](LogLevel level, const std::string &message) {
    if (level == LogLevel::kWarning) logged.push_back(message);
  });
  auto configured = GenerateConfiguredTracker(dir / "config.yaml",
                                              HeadlessOptions());
  ResetLogSink();
  // The depth modality read its parameter from the main file.
  auto *depth =
      dynamic_cast<DepthModality *>(configured->modality("depth_modality"));
  ASSERT_NE(depth, nullptr);
  EXPECT_TRUE(depth->options().measure_occlusions);
  // Each key without effect is reported once, naming what replaced it.
  const auto &warnings = configured->warnings();
  for (const std::string &w : warnings)
    testing::Figure("warning: %s\n", w.c_str());
  auto count = [&](const std::string &fragment) {
    return std::count_if(warnings.begin(), warnings.end(), [&](auto &w) {
      return w.find(fragment) != std::string::npos;
    });
  };
  EXPECT_EQ(count("'n_points' has no effect"), 1);
  EXPECT_EQ(count("n_points_max"), 1);
  EXPECT_EQ(count("'n_lines' has no effect"), 1);
  EXPECT_EQ(count("'min_n_unoccluded_lines' has no effect"), 1);
  EXPECT_EQ(warnings.size(), 3u);  // nothing else: every other key is read
  EXPECT_EQ(logged.size(), warnings.size());
  const auto [worst_rotation, worst_translation] =
      TrackSequence(configured->tracker(), *configured->body("kitchen_scale"));
  EXPECT_LT(worst_rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(worst_translation, 0.005f);

  // --strict: each of them is an error, all listed at once.
  GeneratorOptions strict = HeadlessOptions();
  strict.unknown_keys = UnknownKeyPolicy::kStrict;
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { GenerateConfiguredTracker(dir / "config.yaml", strict); },
      {"3 problems", "'n_points'", "'n_lines'", "'min_n_unoccluded_lines'"}));
  // A likely misspelling of a parameter at the top level stays an error.
  WriteTextFile(dir / "config.yaml", main + "measure_ocllusions: 1\n");
  EXPECT_TRUE(ThrowsErrorContaining(
      [&] { GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions()); },
      {"config.yaml", "'measure_ocllusions'",
       "did you mean 'measure_occlusions'"}));
}

// Everything that can be checked without models is checked first, and all
// problems are reported together: no model is generated for a config that
// cannot run.
TEST_F(Configurations, WholeConfigurationIsCheckedBeforeAnyModel) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir, "", "function_amplitude: 0.7\n");
  std::string main = ReadFileToStringForTest(dir / "config.yaml");
  auto replace = [&](const std::string &from, const std::string &to) {
    const size_t at = main.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    main.replace(at, from.size(), to);
  };
  replace("    depth_model: depth_model\n", "    depth_model: depth_modle\n");
  replace("    root_link: kitchen_scale_link\n", "");
  replace("    referenced_bodies: [kitchen_scale]\n", "    referenced_bodies: []\n");
  WriteTextFile(dir / "config.yaml", main);
  try {
    GenerateConfiguredTracker(dir / "config.yaml", HeadlessOptions());
    ADD_FAILURE() << "accepted";
  } catch (const Error &error) {
    const std::string text = error.what();
    testing::Figure("%s\n", text.c_str());
    for (const char *fragment :
         {"4 problems", "region_modality.yaml", "'function_amplitude'",
          "no DepthModel named 'depth_modle'", "did you mean 'depth_model'",
          "Optimizer 'optimizer', key 'root_link'",
          "renderer 'depth_renderer' must reference body 'kitchen_scale'"})
      EXPECT_NE(text.find(fragment), std::string::npos)
          << "lacks '" << fragment << "'";
  }
  EXPECT_FALSE(fs::exists(dir / "region_model.bin"));
  EXPECT_FALSE(fs::exists(dir / "depth_model.bin"));
}

// Keeps the triangles of `mesh` whose centroid satisfies `keep`.
Mesh SubMesh(const Mesh &mesh,
             const std::function<bool(const Eigen::Vector3f &)> &keep) {
  Mesh part;
  std::map<int, int> index;
  for (const auto &triangle : mesh.triangles) {
    const Eigen::Vector3f centroid =
        (mesh.vertices[triangle[0]] + mesh.vertices[triangle[1]] +
         mesh.vertices[triangle[2]]) /
        3.0f;
    if (!keep(centroid)) continue;
    std::array<int, 3> kept;
    for (int i = 0; i < 3; ++i) {
      const auto [it, inserted] =
          index.emplace(triangle[i], static_cast<int>(part.vertices.size()));
      if (inserted) part.vertices.push_back(mesh.vertices[triangle[i]]);
      kept[i] = it->second;
    }
    part.triangles.push_back(kept);
  }
  part.ComputeNormals();
  return part;
}

// M3T's pen demo: the modalities of the tracked body use the region models
// of its sub-bodies (here the upper and lower half of the kitchen scale),
// each model knowing the other part as a fixed body; all three bodies share
// one metafile whose geometry is inferred from the body's name.
TEST_F(Configurations, PenDemoMultiRegionPatternTracks) {
  const fs::path dir = testing::CreateTestDir();
  WriteM3TConfig(dir);
  const fs::path object =
      testing::ObjectsDir() / "kitchen_scale" / "kitchen_scale.obj";
  const Mesh whole = ReadObjMesh(object);
  const float middle = whole.Bounds().center().y();
  WriteObjMesh(whole, dir / "scale.obj");
  WriteObjMesh(SubMesh(whole, [&](auto &c) { return c.y() > middle; }),
               dir / "scale_top.obj");
  WriteObjMesh(SubMesh(whole, [&](auto &c) { return c.y() <= middle; }),
               dir / "scale_base.obj");
  WriteTextFile(dir / "scale_body.yaml",
                "%YAML:1.2\ngeometry_path: INFER_FROM_NAME\n"
                "geometry_unit_in_meter: 1.0\ngeometry_counterclockwise: 1\n"
                "geometry_enable_culling: 1\n");
  WriteTextFile(dir / "detector.yaml",
                "%YAML:1.2\nlink2world_pose: " + PoseYaml(TruthAt(0)));
  WriteTextFile(dir / "pen.yaml", R"(%YAML:1.2
LoaderColorCamera:
  - name: color_camera
    metafile_path: color_camera.yaml

LoaderDepthCamera:
  - name: depth_camera
    metafile_path: depth_camera.yaml

RendererGeometry:
  - name: renderer_geometry
    bodies: [scale]

Body:
  - name: scale
    metafile_path: scale_body.yaml
  - name: scale_base
    metafile_path: scale_body.yaml
  - name: scale_top
    metafile_path: scale_body.yaml

RegionModel:
  - name: scale_top_region_model
    metafile_path: region_model.yaml
    body: scale_top
    fixed_bodies: [scale_base]
  - name: scale_base_region_model
    metafile_path: region_model.yaml
    body: scale_base
    fixed_bodies: [scale_top]

DepthModel:
  - name: scale_depth_model
    metafile_path: depth_model.yaml
    body: scale

RegionModality:
  - name: scale_top_region_modality
    metafile_path: region_modality.yaml
    body: scale
    color_camera: color_camera
    region_model: scale_top_region_model
    measure_occlusions: {depth_camera: depth_camera}
  - name: scale_base_region_modality
    metafile_path: region_modality.yaml
    body: scale
    color_camera: color_camera
    region_model: scale_base_region_model
    measure_occlusions: {depth_camera: depth_camera}

DepthModality:
  - name: scale_depth_modality
    metafile_path: pen.yaml
    body: scale
    depth_camera: depth_camera
    depth_model: scale_depth_model

Link:
  - name: scale_link
    body: scale
    modalities: [scale_top_region_modality, scale_base_region_modality, scale_depth_modality]    #optional

Optimizer:
  - name: scale_optimizer
    root_link: scale_link

StaticDetector:
  - name: scale_detector
    metafile_path: detector.yaml
    optimizer: scale_optimizer

Tracker:
  - name: tracker
    metafile_path: pen.yaml
    detectors: [scale_detector]
    optimizers: [scale_optimizer]

measure_occlusions: 1
measured_occlusion_threshold: 0.01
n_corr_iterations: 5
)");
  auto configured =
      GenerateConfiguredTracker(dir / "pen.yaml", HeadlessOptions());
  EXPECT_TRUE(configured->warnings().empty());
  // Each model holds only its part's contour: both together see the body.
  const Body &scale = *configured->body("scale");
  const SequenceErrors errors =
      TrackSequenceErrors(configured->tracker(), scale);
  int top_lines = 0, base_lines = 0;
  for (const auto &modality : configured->modalities()) {
    if (modality->name() == "scale_top_region_modality")
      top_lines = modality->n_correspondences();
    if (modality->name() == "scale_base_region_modality")
      base_lines = modality->n_correspondences();
  }
  testing::Figure(
      "pen-demo pattern: worst %.3f deg, %.2f mm, mean %.3f deg, %.2f mm; "
      "last frame %d top and %d base lines\n",
      errors.worst_rotation * 180 / kPi, 1000 * errors.worst_translation,
      errors.mean_rotation * 180 / kPi, 1000 * errors.mean_translation,
      top_lines, base_lines);
  EXPECT_GT(top_lines, 20);
  EXPECT_GT(base_lines, 20);
  // Frame 4 is the hard one here, and its error is chaotic: with the models
  // in full float precision 1.4 deg / 4.5 mm, with their contour normals
  // turned by random angles of at most 0.003 deg 0.9-1.4 deg / 2.3-4.6 mm,
  // quantised as stored (format 3) 2.4 deg / 7.1 mm; every other frame is
  // within 1 deg / 1.4 mm in all of them. So the worst frame has a wider
  // bound, and the mean (0.3 deg / 1.1 mm in all of them) a tight one.
  EXPECT_LT(errors.worst_rotation, 3.0f * kPi / 180.0f);
  EXPECT_LT(errors.worst_translation, 0.008f);
  EXPECT_LT(errors.mean_rotation, 0.6f * kPi / 180.0f);
  EXPECT_LT(errors.mean_translation, 0.002f);
}

}  // namespace
}  // namespace kinetrack

namespace kinetrack {
namespace {

// M3T's own test layout (data/_sequence with tracker_test/tracker_config.yaml)
// re-created from real RGB-D frames: the castel sequence of visp-images-data,
// colour and depth from separate cameras (depth camera2world_pose from
// depth_M_color), one frame repeated 60 times. Region + depth with the
// region modality measuring occlusions, as M3T's config does: the pose
// settles on the still frame and stays (a stick in front of the castle's
// left wall is a real occluder, so the pose moves once when occlusion
// handling starts at frame 10).
TEST(M3TSequenceLayout, RealRgbdStillFrameThroughAnM3TConfig) {
  const fs::path castel = testing::kCastel / "castel";
  if (!fs::exists(castel / "image_0000.pgm"))
    GTEST_SKIP() << castel << " is missing (install visp-images-data)";
  const fs::path dir = testing::CreateTestDir();
  const fs::path sequence = dir / "_sequence", body_dir = dir / "_body",
                 test_dir = dir / "tracker_test";
  fs::create_directories(test_dir);
  WriteObjMesh(testing::ReadCaoMesh(testing::kCastel / "chateau.cao"),
               body_dir / "castle.obj");
  const cv::Mat gray = cv::imread((castel / "image_0000.pgm").string(),
                                  cv::IMREAD_GRAYSCALE);
  cv::Mat color;
  cv::cvtColor(gray, color, cv::COLOR_GRAY2BGR);
  const cv::Mat depth = testing::ReadVispDepth(castel / "depth_image_0000.bin");
  constexpr int kFirst = 200, kFrames = 60;
  for (int i = kFirst; i < kFirst + kFrames; ++i) {
    WriteImage(sequence / ("color_camera_image_" + std::to_string(i) + ".png"),
               color);
    WriteImage(sequence / ("depth_camera_image_" + std::to_string(i) + ".png"),
               depth);
  }
  const std::string saving =
      "save_directory: \"./test/\"\nsave_index: 0\nsave_image_type: "
      "\"png\"\nsave_images: 0\n";
  const Transform3fA depth_M_color = PoseFromMatrix(
      testing::ReadMatrix(testing::kCastel / "depth_M_color.txt"));
  WriteTextFile(sequence / "color_camera.yaml",
                "%YAML:1.2\nload_directory: \"./\"\n" +
                    IntrinsicsYaml(testing::CastelColorIntrinsics()) +
                    "camera2world_pose: " + PoseYaml(Transform3fA::Identity()) +
                    saving +
                    "image_name_pre: \"color_camera_image_\"\nload_index: "
                    "200\nn_leading_zeros: 0\nimage_name_post: \"\"\n"
                    "load_image_type: \"png\"\n");
  std::ostringstream depth_scale;
  depth_scale << testing::kCastelDepthScale;
  WriteTextFile(sequence / "depth_camera.yaml",
                "%YAML:1.2\nload_directory: \"./\"\n" +
                    IntrinsicsYaml(testing::CastelDepthIntrinsics()) +
                    "camera2world_pose: " + PoseYaml(depth_M_color.inverse()) +
                    "depth_scale: " + depth_scale.str() + "\n" + saving +
                    "image_name_pre: \"depth_camera_image_\"\nload_index: "
                    "200\nn_leading_zeros: 0\nimage_name_post: \"\"\n"
                    "load_image_type: \"png\"\n");
  WriteTextFile(body_dir / "castle.yaml",
                "%YAML:1.2\ngeometry_path: \"INFER_FROM_NAME\"\n"
                "geometry_unit_in_meter: 1.0\ngeometry_counterclockwise: 1\n"
                "geometry_enable_culling: 0\ngeometry2body_pose: " +
                    PoseYaml(Transform3fA::Identity()));
  const std::string model = kModelMetafile;
  WriteTextFile(body_dir / "castle_region_model.yaml", model);
  WriteTextFile(body_dir / "castle_depth_model.yaml", model);
  WriteTextFile(body_dir / "castle_static_detector.yaml",
                "%YAML:1.2\nlink2world_pose: " +
                    PoseYaml(testing::CastelStartPose()));
  WriteTextFile(test_dir / "tracker.yaml",
                "%YAML:1.2\nn_corr_iterations: 5\nn_update_iterations: 2\n"
                "synchronize_cameras: 1\nvisualization_time: 1\n"
                "viewer_time: 1\n");
  WriteTextFile(test_dir / "tracker_config.yaml", R"(%YAML:1.2
LoaderColorCamera:
  - name: "color_camera"
    metafile_path: "../_sequence/color_camera.yaml"

LoaderDepthCamera:
  - name: "depth_camera"
    metafile_path: "../_sequence/depth_camera.yaml"

NormalColorViewer:
  - name: "normal_viewer"
    metafile_path: "tracker_config.yaml"
    color_camera: "color_camera"
    renderer_geometry: "renderer_geometry"

RendererGeometry:
  - name: "renderer_geometry"
    bodies: ["castle"]

Body:
  - name: "castle"
    metafile_path: "../_body/castle.yaml"

RegionModel:
  - name: "castle_region_model"
    metafile_path: "../_body/castle_region_model.yaml"
    body: "castle"

DepthModel:
  - name: "castle_depth_model"
    metafile_path: "../_body/castle_depth_model.yaml"
    body: "castle"

RegionModality:
  - name: "castle_region_modality"
    body: "castle"
    color_camera: "color_camera"
    region_model: "castle_region_model"
    measure_occlusions: {depth_camera: "depth_camera"}

DepthModality:
  - name: "castle_depth_modality"
    metafile_path: "tracker_config.yaml"
    body: "castle"
    depth_camera: "depth_camera"
    depth_model: "castle_depth_model"

Link:
  - name: "castle_link"
    body: "castle"
    modalities: ["castle_region_modality", "castle_depth_modality"]

Optimizer:
  - name: "castle_optimizer"
    root_link: "castle_link"

StaticDetector:
  - name: "castle_detector"
    metafile_path: "../_body/castle_static_detector.yaml"
    optimizer: "castle_optimizer"

Tracker:
  - name: "tracker"
    metafile_path: "tracker.yaml"
    viewers: ["normal_viewer"]
    detectors: ["castle_detector"]
    optimizers: ["castle_optimizer"]

measure_occlusions: 1
display_images: 0
)");
  auto configured = GenerateConfiguredTracker(test_dir / "tracker_config.yaml",
                                              HeadlessOptions());
  EXPECT_TRUE(configured->warnings().empty());
  Tracker &tracker = configured->tracker();
  const Body &castle = *configured->body("castle");
  tracker.ExecuteDetectionAndStartTracking();
  Transform3fA converged;
  float drift_rotation = 0.0f, drift_translation = 0.0f;
  for (int frame = 0; frame < kFrames; ++frame) {
    ASSERT_TRUE(tracker.RunCycle(frame).images_available) << frame;
    const Transform3fA pose = castle.body2world_pose();
    if (frame == 9) converged = pose;
    if (frame > 9) {
      drift_rotation =
          std::max(drift_rotation, RotationDifference(converged, pose));
      drift_translation =
          std::max(drift_translation, TranslationDifference(converged, pose));
    }
  }
  EXPECT_FALSE(tracker.RunCycle(kFrames).images_available);
  const float start_rotation =
      RotationDifference(testing::CastelStartPose(), converged);
  const float start_translation =
      TranslationDifference(testing::CastelStartPose(), converged);
  testing::Figure(
      "M3T layout on castel frame 0 x%d: converged %.2f deg / %.2f mm from "
      "the recorded start, then within %.3f deg / %.3f mm\n",
      kFrames, start_rotation * 180 / kPi, 1000 * start_translation,
      drift_rotation * 180 / kPi, 1000 * drift_translation);
  EXPECT_LT(start_rotation, 2.0f * kPi / 180.0f);
  EXPECT_LT(start_translation, 0.01f);
  EXPECT_LT(drift_rotation, 1.5f * kPi / 180.0f);
  EXPECT_LT(drift_translation, 0.003f);
}

}  // namespace
}  // namespace kinetrack
