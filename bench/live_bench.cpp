// SPDX-License-Identifier: MIT
// Live tracking: a synthetic sequence written as a 30 fps video, played in
// real time by a VideoColorCamera (its own grabber thread), tracked through
// a generated configuration as `kinetrack track` runs it. Prints the latency
// from a frame's capture to its pose being published (median, p99), the
// sustained frame rate and dropped frames, for region and region + depth
// (depth from the sequence's loader, one frame per cycle), and the cost of
// undistorting a 640x512 frame. The video is MJPG (as webcams deliver it).
//
// usage: live_bench [objects_dir] [work_dir] [frames]
//   (defaults: data/objects build/bench_live 300)
#include <kinetrack/camera/calibration.h>
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/eval/synth.h>
#include <kinetrack/io/image_io.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

using namespace kinetrack;
namespace fs = std::filesystem;

namespace {

void WriteText(const fs::path &path, const std::string &text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Error("could not write", path);
}

std::string PoseYaml(const Transform3fA &pose) {
  std::ostringstream out;
  out << "!!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      out << (r || c ? ", " : "") << pose.matrix()(r, c);
  out << "]\n";
  return out.str();
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1,
                         static_cast<size_t>(p * (values.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char **argv) {
  const fs::path objects_dir = argc > 1 ? argv[1] : "data/objects";
  const fs::path work = fs::absolute(argc > 2 ? argv[2] : "build/bench_live");
  const int frames = argc > 3 ? std::stoi(argv[3]) : 300;
  try {
    SynthOptions synth;
    synth.objects_directory = objects_dir;
    synth.objects = {"kitchen_scale"};
    synth.variants = {"a_regular"};
    synth.n_frames = frames;
    synth.supersampling = 2;
    std::printf("rendering (once) kitchen_scale, %d frames...\n", frames);
    std::fflush(stdout);
    GenerateRbotStyleDataset(synth, work / "sequence");
    const RbotDataset dataset(work / "sequence");
    // MJPG at quality 95, what USB webcams deliver (FFV1 decodes at ~20 ms
    // per 640x512 frame here, MJPG at a few ms).
    const fs::path video = work / "kitchen_scale_30fps_mjpg.avi";
    if (!fs::exists(video)) {
      cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG,
                             cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                             cv::Size(dataset.info().intrinsics.width,
                                      dataset.info().intrinsics.height),
                             {cv::VIDEOWRITER_PROP_QUALITY, 95});
      if (!writer.isOpened()) throw Error("no MJPG encoder", video);
      for (int i = 0; i < frames; ++i)
        writer.write(ReadImage(dataset.FramePath("kitchen_scale", "a_regular", i)));
    }
    const Intrinsics &k = dataset.info().intrinsics;
    std::ostringstream intrinsics;
    intrinsics << "intrinsics: {f_u: " << k.f_u << ", f_v: " << k.f_v
               << ", pp_x: " << k.pp_x << ", pp_y: " << k.pp_y
               << ", width: " << k.width << ", height: " << k.height << "}\n";
    const fs::path config_dir = work / "config";
    fs::create_directories(config_dir);
    WriteText(config_dir / "color_camera.yaml",
              "%YAML:1.2\nvideo_path: \"" + video.string() +
                  "\"\nreal_time: 1\n" + intrinsics.str());
    WriteText(config_dir / "depth_camera.yaml",
              "%YAML:1.2\nload_directory: \"" +
                  dataset.DepthPath("kitchen_scale", "a_regular", 0)
                      .parent_path()
                      .string() +
                  "\"\nimage_name_pre: a_regular\nn_leading_zeros: 4\n"
                  "depth_scale: 0.001\n" +
                  intrinsics.str());
    WriteText(config_dir / "body.yaml",
              "%YAML:1.2\ngeometry_path: \"" +
                  dataset.MeshPath("kitchen_scale").string() +
                  "\"\ngeometry_unit_in_meter: 0.001\n");
    WriteText(config_dir / "model.yaml",
              "%YAML:1.2\nmodel_path: INFER_FROM_NAME\n");
    WriteText(config_dir / "detector.yaml",
              "%YAML:1.2\nlink2world_pose: " +
                  PoseYaml(dataset.ReadFirstPoses("kitchen_scale")[0]));
    for (const bool depth : {false, true}) {
      std::string config =
          "%YAML:1.2\nVideoColorCamera:\n  - name: color_camera\n    "
          "metafile_path: color_camera.yaml\n";
      if (depth)
        config +=
            "LoaderDepthCamera:\n  - name: depth_camera\n    metafile_path: "
            "depth_camera.yaml\n";
      config +=
          "Body:\n  - name: body\n    metafile_path: body.yaml\n"
          "RegionModel:\n  - name: region_model\n    metafile_path: "
          "model.yaml\n    body: body\n"
          "RegionModality:\n  - name: region\n    body: body\n    "
          "color_camera: color_camera\n    region_model: region_model\n";
      if (depth)
        config +=
            "DepthModel:\n  - name: depth_model\n    metafile_path: "
            "model.yaml\n    body: body\n"
            "DepthModality:\n  - name: depth\n    body: body\n    "
            "depth_camera: depth_camera\n    depth_model: depth_model\n";
      config += std::string("Link:\n  - name: link\n    body: body\n    "
                            "modalities: [region") +
                (depth ? ", depth" : "") +
                "]\nOptimizer:\n  - name: optimizer\n    root_link: link\n"
                "StaticDetector:\n  - name: detector\n    metafile_path: "
                "detector.yaml\n    optimizer: optimizer\n"
                "Tracker:\n  - name: tracker\n    optimizers: [optimizer]\n"
                "    detectors: [detector]\n";
      const fs::path config_path =
          config_dir / (depth ? "region_depth.yaml" : "region.yaml");
      WriteText(config_path, config);
      GeneratorOptions options;
      options.headless = true;
      auto configured = GenerateConfiguredTracker(config_path, options);
      Tracker &tracker = configured->tracker();
      auto *camera =
          dynamic_cast<VideoColorCamera *>(configured->camera("color_camera"));
      tracker.ExecuteDetectionAndStartTracking();
      std::vector<double> latencies_ms, cycle_ms;
      const auto start = std::chrono::steady_clock::now();
      int cycles = 0;
      for (;; ++cycles) {
        const CycleReport report = tracker.RunCycle(cycles);
        if (!report.images_available) break;
        // Published: the pose is final once the cycle returns.
        latencies_ms.push_back(1000.0 *
                               (SteadyClockSeconds() - camera->timestamp()));
        // The step itself, without the wait for the camera's next frame.
        cycle_ms.push_back(report.timings.total - report.timings.cameras);
      }
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
              .count();
      const FrameGrabberCounts counts = camera->counts();
      std::printf(
          "%-13s capture -> pose: median %.2f ms, p99 %.2f ms; tracking "
          "step median %.2f ms; %d frames in %.2f s = %.1f fps sustained "
          "(source 30 fps), %lld captured, %lld dropped\n",
          depth ? "region+depth" : "region", Percentile(latencies_ms, 0.5),
          Percentile(latencies_ms, 0.99), Percentile(cycle_ms, 0.5), cycles,
          seconds, cycles / seconds, static_cast<long long>(counts.captured),
          static_cast<long long>(counts.dropped));
      std::fflush(stdout);
    }

    // Undistortion of one 640x512 colour frame (precomputed maps, one remap).
    CameraCalibration calibration;
    calibration.intrinsics = k;
    calibration.distortion_coefficients = {-0.25, 0.08, 0.0008, -0.0005, 0.0};
    const Undistorter undistorter(calibration,
                                  Undistorter::Interpolation::kLinear);
    const cv::Mat frame = ReadImage(dataset.FramePath("kitchen_scale", "a_regular", 0));
    cv::Mat undistorted;
    std::vector<double> ms;
    for (int i = 0; i < 200; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      undistorter.Apply(frame, &undistorted);
      ms.push_back(std::chrono::duration<double, std::milli>(
                       std::chrono::steady_clock::now() - t0)
                       .count());
    }
    std::printf("undistortion of a %dx%d colour frame: median %.3f ms\n",
                k.width, k.height, Percentile(ms, 0.5));
  } catch (const Error &error) {
    std::fprintf(stderr, "live_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
