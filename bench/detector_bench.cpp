// SPDX-License-Identifier: MIT
// Cold start without a pose: DepthGlobalDetector on frames of an RBOT-layout
// dataset with depth (`kinetrack synth`), against the ground truth.
//
//   build/bench/detector_bench DATASET [frames_per_sequence] [detector.yaml]
//
// Per object: the training time, and over the sampled frames of its
// sequences the share detected within 5 cm / 5 deg (correct), detected
// within ADD-S < 10% of the diameter (correct up to the shape's symmetry:
// depth cannot tell a box from itself turned by 180 deg), detected
// elsewhere (wrong) and not detected, with the median detection time.
#include <kinetrack/camera/external_camera.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/eval/metrics.h>
#include <kinetrack/eval/rbot_dataset.h>
#include <kinetrack/io/image_io.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/tracker/detector.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <vector>

using namespace kinetrack;

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: detector_bench DATASET [frames_per_sequence] "
                 "[detector.yaml]\n");
    return 2;
  }
  if (!DepthGlobalDetectorAvailable()) {
    std::fprintf(stderr, "this build has no surface_matching module\n");
    return 1;
  }
  try {
    const RbotDataset dataset(argv[1]);
    const int per_sequence = argc > 2 ? std::max(1, std::atoi(argv[2])) : 10;
    const DepthGlobalDetector::Options detector_options =
        argc > 3 ? ReadOptionsFromMetafile<DepthGlobalDetector::Options>(argv[3])
                 : DepthGlobalDetector::Options{};
    const RbotDatasetInfo &info = dataset.info();
    SuccessCriterion criterion;
    std::printf("%-14s %8s %8s %8s %9s %8s %8s %10s\n", "object", "train s",
                "frames", "correct", "symmetric", "wrong", "missed",
                "median ms");
    int all_frames = 0, all_correct = 0, all_symmetric = 0, all_wrong = 0;
    for (const std::string &object : info.objects) {
      Body::Options body_options;
      body_options.geometry_path = dataset.MeshPath(object);
      body_options.geometry_unit_in_meter = info.geometry_unit_in_meter;
      Body body(object, body_options);
      Link link("link", &body, {});
      Optimizer optimizer("optimizer", link);
      ExternalDepthCamera camera("depth", info.intrinsics, info.depth_scale);
      Stopwatch training;
      DepthGlobalDetector detector("detector", optimizer, camera,
                                   detector_options);
      const double train_s = training.ms() / 1000.0;
      const std::vector<Transform3fA> truths = dataset.ReadFirstPoses(object);
      // ADD-S: mean distance of the estimate's points to the nearest point
      // of the truth's, over a subsample of the mesh's vertices.
      std::vector<Eigen::Vector3f> points;
      const Mesh &mesh = body.mesh();
      const size_t step = std::max<size_t>(1, mesh.vertices.size() / 400);
      for (size_t i = 0; i < mesh.vertices.size(); i += step)
        points.push_back(body.options().geometry2body_pose * mesh.vertices[i]);
      auto add_s = [&](const Transform3fA &estimate, const Transform3fA &truth) {
        double sum = 0.0;
        for (const Eigen::Vector3f &p : points) {
          const Eigen::Vector3f e = estimate * p;
          float nearest = 1e9f;
          for (const Eigen::Vector3f &q : points)
            nearest = std::min(nearest, (e - truth * q).squaredNorm());
          sum += std::sqrt(nearest);
        }
        return sum / points.size();
      };
      int n = 0, correct = 0, symmetric = 0, wrong = 0;
      std::vector<double> ms;
      for (const std::string &variant : kRbotVariants) {
        if (!dataset.HasDepth(object, variant)) continue;
        const int n_frames = dataset.CountFrames(object, variant);
        for (int k = 0; k < per_sequence; ++k) {
          const int frame = k * n_frames / per_sequence;
          camera.PushImage(ReadImage(dataset.DepthPath(object, variant, frame)));
          optimizer.SetRootLinkPose(Transform3fA::Identity(), true);
          Stopwatch watch;
          const bool found = detector.DetectPoses();
          ms.push_back(watch.ms());
          ++n;
          if (!found) continue;
          const PoseError error =
              ComputePoseError(body.body2world_pose(), truths[frame]);
          if (criterion(error)) {
            ++correct;
          } else if (add_s(body.body2world_pose(), truths[frame]) <
                     0.1 * body.maximum_body_diameter()) {
            ++symmetric;
          } else {
            ++wrong;
            if (std::getenv("KINETRACK_BENCH_VERBOSE"))
              std::printf("  %s/%s frame %d: wrong by %.1f mm, %.1f deg "
                          "(inlier fraction %.2f)\n",
                          object.c_str(), variant.c_str(), frame,
                          1000.0f * error.translation,
                          error.rotation * 57.2958f,
                          detector.last_inlier_fraction());
          }
        }
      }
      if (n == 0) continue;
      std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
      const int missed = n - correct - symmetric - wrong;
      std::printf("%-14s %8.1f %8d %7.1f%% %8.1f%% %7.1f%% %7.1f%% %10.0f\n",
                  object.c_str(), train_s, n, 100.0 * correct / n,
                  100.0 * symmetric / n, 100.0 * wrong / n,
                  100.0 * missed / n, ms[ms.size() / 2]);
      all_frames += n;
      all_correct += correct;
      all_symmetric += symmetric;
      all_wrong += wrong;
    }
    if (all_frames)
      std::printf("%-14s %8s %8d %7.1f%% %8.1f%% %7.1f%% %7.1f%%\n", "all", "",
                  all_frames, 100.0 * all_correct / all_frames,
                  100.0 * all_symmetric / all_frames,
                  100.0 * all_wrong / all_frames,
                  100.0 * (all_frames - all_correct - all_symmetric - all_wrong) /
                      all_frames);
    return 0;
  } catch (const std::exception &error) {
    std::fprintf(stderr, "detector_bench: %s\n", error.what());
    return 1;
  }
}
