// SPDX-License-Identifier: MIT
// Many bodies at once: ms per tracking cycle for 1 to 10 bodies tracked
// region + depth in one 640x512 RGB-D image, on one thread and on
// Tracker::Options::n_threads threads (the poses of both are compared: they
// must be the same bit for bit), with the success of the tracked frames.
//
//   build/bench/multi_body_bench [objects_dir] [work_dir] [frames] [threads]
//
// Defaults: build/test_data/objects /tmp/kinetrack_multi_body 100 2. The
// ten bodies are five small objects (creamer, tv_remote, milk_carton,
// coffee_mug, penbox; scripts/extract_objects) twice, on a 5 x 2 grid
// 0.9 m away, each turning and moving on its own path over a real photo.
// The first run generates their models into work_dir (about 10 s each).
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/modality/depth_modality.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/render/synthetic_view.h>
#include <kinetrack/tracker/tracker.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "bench_common.h"

using namespace kinetrack;
using namespace kinetrack::bench;
namespace fs = std::filesystem;

namespace {
constexpr int kMaxBodies = 10;

Transform3fA TruthAt(int body, int frame) {
  const float t = 0.07f * frame + 0.9f * body;
  const int column = body % 5, row = body / 5;
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = ExpSO3(Eigen::Vector3f(0.4f * std::sin(t) + 0.3f * body,
                                         0.5f * std::sin(0.8f * t),
                                         0.3f * std::cos(0.6f * t)));
  pose.translation() << -0.32f + 0.16f * column + 0.01f * std::sin(t),
      -0.09f + 0.18f * row + 0.01f * std::cos(0.7f * t),
      0.9f + 0.02f * std::sin(0.5f * t);
  return pose;
}

struct Frame {
  cv::Mat color, depth_mm;
};

struct Run {
  double median_ms = 0.0;
  double success = 0.0;
  std::vector<Transform3fA> poses;
};

// Tracks the first n_bodies bodies over the frames from their truth at
// frame 0 (restarted at the truth after a frame off by 5 cm or 5 deg, as
// the RBOT protocol does).
Run Track(std::vector<std::unique_ptr<Body>> &bodies,
          const std::vector<std::unique_ptr<RegionModel>> &region_models,
          const std::vector<std::unique_ptr<DepthModel>> &depth_models,
          ExternalColorCamera &color_camera, ExternalDepthCamera &depth_camera,
          const std::vector<Frame> &frames, int n_bodies, int n_threads) {
  std::vector<std::unique_ptr<Modality>> modalities;
  std::vector<std::unique_ptr<Link>> links;
  std::vector<std::unique_ptr<Optimizer>> optimizers;
  TrackerComponents components;
  for (int i = 0; i < n_bodies; ++i) {
    Body &body = *bodies[i];
    modalities.push_back(std::make_unique<RegionModality>(
        body.name() + "_region", body, color_camera, *region_models[i]));
    modalities.push_back(std::make_unique<DepthModality>(
        body.name() + "_depth", body, depth_camera, *depth_models[i]));
    links.push_back(std::make_unique<Link>(
        body.name() + "_link", &body,
        std::vector<Modality *>{modalities[modalities.size() - 2].get(),
                                modalities.back().get()}));
    optimizers.push_back(
        std::make_unique<Optimizer>(body.name() + "_optimizer", *links.back()));
    components.optimizers.push_back(optimizers.back().get());
  }
  Tracker::Options options;
  options.n_corr_iterations = 7;
  options.n_update_iterations = 2;
  options.n_threads = n_threads;
  Tracker tracker("tracker", components, options);
  std::vector<double> ms;
  int n_good = 0, n_scored = 0;
  Run run;
  for (size_t f = 0; f < frames.size(); ++f) {
    color_camera.PushImage(frames[f].color);
    depth_camera.PushImage(frames[f].depth_mm);
    if (f == 0) {
      for (int i = 0; i < n_bodies; ++i)
        optimizers[i]->SetRootLinkPose(TruthAt(i, 0), true);
      tracker.StartTracking();
      tracker.RunCycle(0);  // starts the modalities
      continue;
    }
    Stopwatch watch;
    tracker.RunCycle(static_cast<int>(f));
    ms.push_back(watch.ms());
    for (int i = 0; i < n_bodies; ++i) {
      const Transform3fA truth = TruthAt(i, static_cast<int>(f));
      const bool good =
          TranslationDifference(truth, bodies[i]->body2world_pose()) < 0.05f &&
          RotationDifference(truth, bodies[i]->body2world_pose()) <
              5.0f * static_cast<float>(M_PI) / 180.0f;
      n_good += good;
      ++n_scored;
      run.poses.push_back(bodies[i]->body2world_pose());
      if (!good) optimizers[i]->SetRootLinkPose(truth, true);
    }
  }
  run.median_ms = Median(ms);
  run.success = n_scored ? 100.0 * n_good / n_scored : 0.0;
  return run;
}
}  // namespace

namespace {
// The table as a line plot (SVG): ms per cycle against the number of
// bodies, one thread and `n_threads`.
void WriteScalingPlot(const fs::path &file,
                      const std::vector<std::array<double, 3>> &rows,
                      int n_threads) {
  double max_ms = 1.0;
  for (const auto &row : rows) max_ms = std::max({max_ms, row[1], row[2]});
  max_ms = std::ceil(max_ms);
  const double left = 60, top = 30, width = 420, height = 260;
  auto x = [&](double bodies) { return left + width * bodies / 10.0; };
  auto y = [&](double ms) { return top + height * (1.0 - ms / max_ms); };
  std::string svg =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"540\" "
      "height=\"350\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"540\" height=\"350\" fill=\"white\"/>\n";
  char buffer[256];
  for (int b = 0; b <= 10; b += 2) {
    std::snprintf(buffer, sizeof(buffer),
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                  "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                  "text-anchor=\"middle\">%d</text>\n",
                  x(b), top, x(b), top + height, x(b), top + height + 16, b);
    svg += buffer;
  }
  for (int ms = 0; ms <= static_cast<int>(max_ms); ++ms) {
    std::snprintf(buffer, sizeof(buffer),
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                  "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                  "text-anchor=\"end\">%d</text>\n",
                  left, y(ms), left + width, y(ms), left - 6, y(ms) + 4, ms);
    svg += buffer;
  }
  const char *colours[2] = {"#1f77b4", "#d62728"};
  for (int series = 0; series < 2; ++series) {
    svg += std::string("<polyline fill=\"none\" stroke-width=\"2\" stroke=\"") +
           colours[series] + "\" points=\"";
    for (const auto &row : rows) {
      std::snprintf(buffer, sizeof(buffer), "%.1f,%.1f ", x(row[0]),
                    y(row[1 + series]));
      svg += buffer;
    }
    svg += "\"/>\n";
    std::snprintf(buffer, sizeof(buffer),
                  "<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\">%s</text>\n",
                  left + 10, top + 16 + 16 * series, colours[series],
                  series == 0
                      ? "1 thread"
                      : (std::to_string(n_threads) + " threads").c_str());
    svg += buffer;
  }
  std::snprintf(buffer, sizeof(buffer),
                "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">bodies "
                "tracked region + depth</text>\n<text x=\"16\" y=\"%.1f\" "
                "transform=\"rotate(-90 16 %.1f)\" text-anchor=\"middle\">"
                "median ms per cycle</text>\n</svg>\n",
                left + width / 2, top + height + 36, top + height / 2,
                top + height / 2);
  svg += buffer;
  WriteFileAtomically(file, svg);
}
}  // namespace

int main(int argc, char **argv) {
  const fs::path objects = argc > 1 ? argv[1] : "build/test_data/objects";
  const fs::path work = argc > 2 ? argv[2] : "/tmp/kinetrack_multi_body";
  const int n_frames = argc > 3 ? std::max(2, std::atoi(argv[3])) : 100;
  const int n_threads = argc > 4 ? std::atoi(argv[4]) : 2;
  SetLogLevel(LogLevel::kWarning);
  try {
    const char *names[5] = {"creamer", "tv_remote", "milk_carton",
                            "coffee_mug", "penbox"};
    RendererGeometry geometry("scene");
    std::vector<std::unique_ptr<Body>> bodies;
    std::vector<std::unique_ptr<RegionModel>> region_models;
    std::vector<std::unique_ptr<DepthModel>> depth_models;
    fs::create_directories(work);
    for (int i = 0; i < kMaxBodies; ++i) {
      const std::string object = names[i % 5];
      Body::Options body_options;
      body_options.geometry_path = objects / object / (object + ".obj");
      bodies.push_back(std::make_unique<Body>(object + "_" + std::to_string(i),
                                              body_options, true));
      geometry.AddBody(*bodies.back());
      ModelOptions model_options;
      model_options.model_path = work / (bodies.back()->name() + "_region.bin");
      region_models.push_back(std::make_unique<RegionModel>(
          bodies.back()->name() + "_region_model", *bodies.back(),
          model_options));
      model_options.model_path = work / (bodies.back()->name() + "_depth.bin");
      depth_models.push_back(std::make_unique<DepthModel>(
          bodies.back()->name() + "_depth_model", *bodies.back(),
          model_options));
    }
    const Intrinsics intrinsics = RbotIntrinsics();
    SyntheticViewRenderer renderer(geometry, intrinsics);
    const cv::Mat background = cv::imread(
        "/usr/share/doc/opencv-doc/examples/data/building.jpg", cv::IMREAD_COLOR);
    if (background.empty())
      throw Error("no background photo (install opencv-doc)");
    std::vector<Frame> frames(n_frames);
    for (int f = 0; f < n_frames; ++f) {
      for (int i = 0; i < kMaxBodies; ++i)
        bodies[i]->set_body2world_pose(TruthAt(i, f));
      cv::Mat depth;
      renderer.Render(Transform3fA::Identity(), background, &frames[f].color,
                      &depth);
      depth.convertTo(frames[f].depth_mm, CV_16UC1, 1000.0);
    }
    ExternalColorCamera color_camera("color_camera", intrinsics);
    ExternalDepthCamera depth_camera("depth_camera", intrinsics, 0.001f);
    std::printf(
        "multi_body_bench: region + depth, 640x512, 7 x 2 iterations, %d "
        "frames, median ms per cycle\n",
        n_frames);
    std::printf("%7s %12s %12s %9s %10s %10s\n", "bodies", "1 thread",
                "threads", "speed-up", "success", "same poses");
    std::vector<std::array<double, 3>> rows;  // bodies, serial, parallel
    for (int n : {1, 2, 4, 6, 8, 10}) {
      const Run serial = Track(bodies, region_models, depth_models,
                               color_camera, depth_camera, frames, n, 1);
      const Run parallel = Track(bodies, region_models, depth_models,
                                 color_camera, depth_camera, frames, n,
                                 n_threads);
      bool same = serial.poses.size() == parallel.poses.size();
      for (size_t k = 0; same && k < serial.poses.size(); ++k)
        same = std::memcmp(serial.poses[k].matrix().data(),
                           parallel.poses[k].matrix().data(),
                           sizeof(float) * 16) == 0;
      std::printf("%7d %9.3f ms %9.3f ms %8.2fx %9.1f%% %10s\n", n,
                  serial.median_ms, parallel.median_ms,
                  serial.median_ms / parallel.median_ms, serial.success,
                  same ? "yes" : "NO");
      std::fflush(stdout);
      rows.push_back(
          {static_cast<double>(n), serial.median_ms, parallel.median_ms});
    }
    const fs::path plot = work / "multi_body_scaling.svg";
    WriteScalingPlot(plot, rows, n_threads);
    std::printf("plot: %s\n", plot.c_str());
  } catch (const std::exception &e) {
    std::fprintf(stderr, "multi_body_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
