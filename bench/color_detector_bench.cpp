// SPDX-License-Identifier: MIT
// Cold start from colour alone: ColorGlobalDetector, refined and verified by
// a region modality, on frames of an RBOT-layout dataset (`kinetrack synth`)
// against the ground truth.
//
//   build/bench/color_detector_bench DATASET [frames_per_sequence]
//   [detector.yaml|-] [depth]
//
// With `depth` the dataset's depth images are given to the detector as its
// depth camera (each match fitted to them, the depth gate; the refinement
// stays colour only). `-` for the detector file keeps the defaults.
// Without a detector file the templates cover the distances of each
// object's ground truth (10% margin), as a user sets them for the working
// range of a camera. Region models are cached in DATASET/detector_models.
// Per object: training time and template memory, then over the sampled
// frames of its sequences (frames spread evenly) the share detected within
// 5 cm / 5 deg (correct), detected within ADD-S < 10% of the diameter
// (correct up to the shape's symmetry: a box turned by 180 deg), detected
// elsewhere (wrong) and not detected, with the median times of matching,
// selecting the candidates and refinement.
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/region_modality.h>
#include <kinetrack/tracker/detector.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace kinetrack;

namespace {
double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2,
                   values.end());
  return values[values.size() / 2];
}
}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: color_detector_bench DATASET [frames_per_sequence] "
                 "[detector.yaml|-] [depth]\n");
    return 2;
  }
  if (!ColorGlobalDetectorAvailable()) {
    std::fprintf(stderr, "this build has no rgbd module\n");
    return 1;
  }
  try {
    const RbotDataset dataset(argv[1]);
    const int per_sequence = argc > 2 ? std::max(1, std::atoi(argv[2])) : 10;
    const bool detector_file = argc > 3 && std::string(argv[3]) != "-";
    const bool with_depth = argc > 4 && std::string(argv[4]) == "depth";
    const RbotDatasetInfo &info = dataset.info();
    const SuccessCriterion criterion;
    std::printf("%-14s %7s %6s %7s %8s %9s %8s %8s %11s %12s %13s\n", "object",
                "train s", "MB", "frames", "correct", "symmetric", "wrong",
                "missed", "matching ms", "selection ms", "refinement ms");
    int all_frames = 0, all_correct = 0, all_symmetric = 0, all_wrong = 0;
    std::vector<double> all_ms;
    for (const std::string &object : info.objects) {
      Body::Options body_options;
      body_options.geometry_path = dataset.MeshPath(object);
      body_options.geometry_unit_in_meter = info.geometry_unit_in_meter;
      Body body(object, body_options);
      ModelOptions model_options;
      model_options.model_path = std::filesystem::path(argv[1]) /
                                 "detector_models" / (object + "_region.bin");
      std::filesystem::create_directories(
          model_options.model_path.parent_path());
      RegionModel model(object + "_region_model", body, model_options);
      ExternalColorCamera camera("color", info.intrinsics);
      ExternalDepthCamera depth_camera("depth", info.intrinsics,
                                       info.depth_scale);
      RegionModality region("region", body, camera, model);
      Link link("link", &body, {&region});
      Optimizer optimizer("optimizer", link);
      const std::vector<Transform3fA> truths = dataset.ReadFirstPoses(object);
      ColorGlobalDetector::Options options;
      if (detector_file) {
        options =
            ReadOptionsFromMetafile<ColorGlobalDetector::Options>(argv[3]);
      } else {
        float near = 1e9f, far = 0.0f;
        for (const Transform3fA &truth : truths) {
          near = std::min(near, truth.translation().norm());
          far = std::max(far, truth.translation().norm());
        }
        options.min_distance = 0.9f * near;
        options.max_distance = 1.1f * far;
      }
      Stopwatch training;
      ColorGlobalDetector detector("detector", optimizer, camera, options,
                                   with_depth ? &depth_camera : nullptr);
      const double train_s = training.ms() / 1000.0;
      std::vector<Eigen::Vector3f> points;
      for (const Eigen::Vector3f &v :
           SubsamplePoints(body.mesh().vertices, 1000))
        points.push_back(body.options().geometry2body_pose * v);
      int n = 0, correct = 0, symmetric = 0, wrong = 0;
      std::vector<double> matching_ms, selection_ms, refinement_ms;
      for (const std::string &variant : kRbotVariants) {
        if (!dataset.HasSequence(object, variant)) continue;
        const int n_frames = dataset.CountFrames(object, variant);
        for (int k = 0; k < per_sequence; ++k) {
          const int frame = k * n_frames / per_sequence;
          camera.PushImage(
              ReadImage(dataset.FramePath(object, variant, frame)));
          if (with_depth)
            depth_camera.PushImage(
                ReadImage(dataset.DepthPath(object, variant, frame)));
          optimizer.SetRootLinkPose(Transform3fA::Identity(), true);
          Stopwatch watch;
          const bool found = detector.DetectPoses();
          all_ms.push_back(watch.ms());
          matching_ms.push_back(detector.last_report().matching_ms);
          selection_ms.push_back(detector.last_report().selection_ms);
          refinement_ms.push_back(detector.last_report().refinement_ms);
          ++n;
          if (!found) continue;
          const PoseError error =
              ComputePoseError(body.body2world_pose(), truths[frame]);
          if (criterion(error)) {
            ++correct;
          } else if (AverageDistanceSymmetric(points, body.body2world_pose(),
                                              truths[frame]) <
                     0.1f * body.maximum_body_diameter()) {
            ++symmetric;
          } else {
            ++wrong;
            if (std::getenv("KINETRACK_BENCH_VERBOSE"))
              std::printf(
                  "  %s/%s frame %d: wrong by %.1f mm, %.1f deg "
                  "(quality %.2f, appearance %.2f)\n",
                  object.c_str(), variant.c_str(), frame,
                  1000.0f * error.translation, error.rotation * 57.2958f,
                  detector.last_report().best_quality,
                  detector.last_report().best_appearance);
          }
        }
      }
      if (n == 0) continue;
      std::printf(
          "%-14s %7.1f %6.1f %7d %7.1f%% %8.1f%% %7.1f%% %7.1f%% %11.0f "
          "%12.0f %13.0f\n",
          object.c_str(), train_s, detector.memory_bytes() / 1e6, n,
          100.0 * correct / n, 100.0 * symmetric / n, 100.0 * wrong / n,
          100.0 * (n - correct - symmetric - wrong) / n, Median(matching_ms),
          Median(selection_ms), Median(refinement_ms));
      all_frames += n;
      all_correct += correct;
      all_symmetric += symmetric;
      all_wrong += wrong;
    }
    if (all_frames)
      std::printf(
          "%-14s %7s %6s %7d %7.1f%% %8.1f%% %7.1f%% %7.1f%%  median %.0f ms "
          "per detection\n",
          "all", "", "", all_frames, 100.0 * all_correct / all_frames,
          100.0 * all_symmetric / all_frames, 100.0 * all_wrong / all_frames,
          100.0 * (all_frames - all_correct - all_symmetric - all_wrong) /
              all_frames,
          Median(all_ms));
    return 0;
  } catch (const std::exception &error) {
    std::fprintf(stderr, "color_detector_bench: %s\n", error.what());
    return 1;
  }
}
