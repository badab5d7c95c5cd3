// SPDX-License-Identifier: MIT
// Render benchmark: ms per depth + silhouette render (one rasterization gives
// both) at focused 200x200, full 640x480 and full 1280x720, and of a model
// view that the body fills (1000x1000, the default, and 2000x2000, M3T's), for
// both backends, on real meshes of different sizes.
//
//   build/bench/render_bench [objects_dir] [n_frames]
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/render/renderer.h>

#include <cstdio>
#include <cstdlib>

#include "bench_common.h"

using namespace kinetrack;
using namespace kinetrack::bench;
namespace fs = std::filesystem;

namespace {

void Run(const Body &body, Body *moving, RenderBackendKind kind, int n_frames) {
  RendererGeometry geometry("geometry");
  geometry.AddBody(body);
  const Intrinsics vga{600.0f, 600.0f, 319.5f, 239.5f, 640, 480};
  const Intrinsics hd{1000.0f, 1000.0f, 639.5f, 359.5f, 1280, 720};
  FocusedSilhouetteRendererOptions focused_options;
  focused_options.render_backend = kind;
  focused_options.rerender_displacement = 0.0f;  // time every render
  SilhouetteRendererOptions full_options;
  full_options.render_backend = kind;
  full_options.rerender_displacement = 0.0f;
  FocusedSilhouetteRenderer focused("focused", geometry, vga,
                                    Transform3fA::Identity(), {&body},
                                    focused_options);
  FullSilhouetteRenderer full_vga("vga", geometry, vga,
                                  Transform3fA::Identity(), full_options);
  FullSilhouetteRenderer full_hd("hd", geometry, hd, Transform3fA::Identity(),
                                 full_options);
  // Model views: the body fills a 1000x1000 image, as the views a region or
  // depth model is generated from do at the defaults (2000x2000 at M3T's).
  const Intrinsics model{2500.0f, 2500.0f, 499.5f, 499.5f, 1000, 1000};
  FullSilhouetteRenderer full_model("model", geometry, model,
                                    Transform3fA::Identity(), full_options);
  const Intrinsics model_m3t{5000.0f, 5000.0f, 999.5f, 999.5f, 2000, 2000};
  FullSilhouetteRenderer full_model_m3t("model_m3t", geometry, model_m3t,
                                        Transform3fA::Identity(), full_options);
  if (focused.backend().kind() != kind) {
    std::printf("  %-8s unavailable\n", RenderBackendKindName(kind));
    return;
  }
  struct Case {
    const char *label;
    Renderer *renderer;
  } cases[] = {{"focused 200x200", &focused},
               {"full 640x480", &full_vga},
               {"full 1280x720", &full_hd},
               {"model 1000x1000", &full_model},
               {"model 2000x2000", &full_model_m3t}};
  for (const Case &c : cases) {
    std::vector<double> times;
    long pixels = 0;
    for (int frame = 0; frame < n_frames + 20; ++frame) {
      moving->set_body2world_pose(
          ViewPose(frame, 3.0f * body.maximum_body_diameter()));
      Stopwatch watch;
      c.renderer->StartRendering();
      const double ms = watch.ms();
      if (frame >= 20) times.push_back(ms);  // skip warm-up
      for (uint32_t id : c.renderer->buffer().primitive) pixels += id != 0;
    }
    std::printf(
        "  %-8s %-16s median %7.3f ms  p90 %7.3f ms  (%ld body pixels per "
        "frame)\n",
        RenderBackendKindName(kind), c.label, Median(times),
        Percentile(times, 0.9), pixels / (n_frames + 20));
  }
}

}  // namespace

int main(int argc, char **argv) {
  const fs::path objects = argc > 1 ? argv[1] : "data/objects";
  const int n_frames = argc > 2 ? std::atoi(argv[2]) : 500;
  SetLogLevel(LogLevel::kWarning);
  // KINETRACK_BENCH_CPU_ONLY=1 leaves OpenGL out: llvmpipe's worker
  // threads stay busy after its cases and slow the CPU backend's figures.
  std::string gl_reason = "skipped (KINETRACK_BENCH_CPU_ONLY)";
  const bool gl =
      !std::getenv("KINETRACK_BENCH_CPU_ONLY") && IsOpenGLAvailable(&gl_reason);
  std::printf("render_bench: %d frames per case; OpenGL %s\n", n_frames,
              gl ? "available" : ("unavailable: " + gl_reason).c_str());
  struct Mesh {
    std::string name;
    fs::path path;
  };
  std::vector<Mesh> meshes = {
      {"kitchen_scale", objects / "kitchen_scale" / "kitchen_scale.obj"},
      {"teddy_bear", objects / "teddy_bear" / "teddy_bear.obj"},
      {"toy_train", objects / "toy_train" / "toy_train.obj"}};
  try {
    meshes.push_back(
        {"toy_train x4 subdivided",
         WriteSubdividedObj(objects / "toy_train" / "toy_train.obj", 1,
                            fs::temp_directory_path() / "kinetrack_bench")});
    for (const Mesh &mesh : meshes) {
      Body::Options options;
      options.geometry_path = mesh.path;
      Body body(mesh.name, options);
      std::printf("%s: %zu triangles, diameter %.3f m\n", mesh.name.c_str(),
                  body.mesh().triangles.size(), body.maximum_body_diameter());
      Run(body, &body, RenderBackendKind::kCpu, n_frames);
      if (gl) Run(body, &body, RenderBackendKind::kOpenGL, n_frames);
    }
  } catch (const Error &error) {
    std::fprintf(stderr, "render_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
