// SPDX-License-Identifier: MIT
// A region tracker wired in C++: the same components a configuration file
// describes, built from the metafiles of examples/configs/single_body_region.
//
// usage: track_region <folder with color_camera.yaml, kitchen_scale.yaml,
//                      region_model.yaml, detector.yaml> [frames]
#include <kinetrack/camera/loader_camera.h>
#include <kinetrack/core/error.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/model/region_model.h>
#include <kinetrack/optim/link.h>
#include <kinetrack/optim/optimizer.h>
#include <kinetrack/tracker/detector.h>
#include <kinetrack/tracker/tracker.h>

#include <cstdio>
#include <filesystem>
#include <string>

int main(int argc, char **argv) {
  using namespace kinetrack;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <config folder> [frames]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const int max_frames = argc > 2 ? std::stoi(argv[2]) : -1;
  try {
    auto camera = LoaderColorCamera::FromMetafile("color_camera",
                                                  dir / "color_camera.yaml");
    auto body = Body::FromMetafile("kitchen_scale", dir / "kitchen_scale.yaml");
    // Generated on first use (a few seconds), then loaded and validated.
    auto model = RegionModel::FromMetafile("region_model",
                                           dir / "region_model.yaml", *body);
    RegionModality region("region_modality", *body, *camera, *model);
    Link link("link", body.get(), {&region});
    Optimizer optimizer("optimizer", link);

    // The start pose (link2world_pose) from the detector's metafile.
    auto detector = StaticDetector::FromMetafile(
        "detector", dir / "detector.yaml", optimizer);

    TrackerComponents components;
    components.optimizers = {&optimizer};
    components.detectors = {detector.get()};
    Tracker tracker("tracker", components);
    tracker.ExecuteDetectionAndStartTracking();
    int frame = 0;
    for (; max_frames < 0 || frame < max_frames; ++frame) {
      if (!tracker.RunCycle(frame).images_available) break;
      const Eigen::Vector3f t = body->body2world_pose().translation();
      std::printf("frame %d: body2world translation %.4f %.4f %.4f m\n", frame,
                  t.x(), t.y(), t.z());
    }
    std::printf("tracked %d frames\n", frame);
  } catch (const kinetrack::Error &error) {
    std::fprintf(stderr, "%s\n", error.what());  // names file, key and reason
    return 1;
  }
  return 0;
}
