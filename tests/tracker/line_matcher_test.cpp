// SPDX-License-Identifier: MIT
// The colour detector's template matcher against OpenCV's LINE-2D matcher,
// the reference: templates of a real object taken from renders over a real
// photo, matched in other renders, in the photo alone and in a smoothed
// image, give the same matches (position, similarity, template) in the same
// order, for one to three threads, with 8-bit and with 16-bit sums.
#if KINETRACK_HAVE_RGBD
#include "../../src/tracker/line_matcher.h"

#include <gtest/gtest.h>
#include <kinetrack/core/stopwatch.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "../support/synthetic_scene.h"
#include "../support/test_support.h"

namespace kinetrack {
namespace {
using testing::MakePose;

Transform3fA RandomPose(std::mt19937 *generator, float z) {
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  Eigen::Quaternionf q(normal(*generator), normal(*generator),
                       normal(*generator), normal(*generator));
  Transform3fA pose = Transform3fA::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() << 0.12f * z * uniform(*generator),
      0.1f * z * uniform(*generator), z;
  return pose;
}

template <typename AnyMatch>
std::string Describe(const AnyMatch &m) {
  return "(" + std::to_string(m.x) + ", " + std::to_string(m.y) + ") " +
         std::to_string(m.similarity) + "% template " +
         std::to_string(m.template_id);
}

// Templates from `n_templates` renders; then each image matched by both.
void CompareWithOpenCv(int n_features, int n_templates, float threshold,
                       bool wide_sums = false) {
  testing::SyntheticScene scene({"kitchen_scale"}, "building.jpg");
  std::vector<cv::Ptr<cv::linemod::Modality>> modalities = {
      cv::makePtr<cv::linemod::ColorGradient>(10.0f, n_features, 55.0f)};
  auto detector =
      cv::makePtr<cv::linemod::Detector>(modalities, std::vector<int>{4, 8});
  std::mt19937 generator(11);
  for (int i = 0; i < n_templates; ++i) {
    scene.Render({RandomPose(&generator, 0.6f + 0.1f * (i % 3))});
    const cv::Mat mask = scene.ids() != 0;
    detector->addTemplate({scene.color_camera().image().clone()}, "body", mask);
  }
  ASSERT_GE(detector->numTemplates("body"), n_templates / 2);
  internal::LineMatcher matcher(detector, "body");
  matcher.set_wide_sums(wide_sums);
  ASSERT_EQ(matcher.n_templates(), detector->numTemplates("body"));

  std::vector<cv::Mat> images;
  std::mt19937 scene_generator(11);  // the first poses again: true matches
  for (int i = 0; i < 3; ++i) {
    scene.Render({RandomPose(&scene_generator, 0.6f + 0.1f * (i % 3))});
    images.push_back(scene.color_camera().image().clone());
  }
  scene.Render({MakePose(0.3f, -0.2f, 0.1f, 0.05f, 0.0f, 0.7f)});
  images.push_back(scene.color_camera().image().clone());
  cv::Mat smoothed;
  cv::GaussianBlur(images.back(), smoothed, cv::Size(0, 0), 2.0);
  images.push_back(smoothed);
  images.push_back(testing::BackgroundPhoto("building.jpg").clone());
  cv::resize(images.back(), images.back(), images[0].size());

  double opencv_ms = 0.0, one_ms = 0.0, two_ms = 0.0;
  size_t n_total = 0;
  int n_found = 0;
  long windows_alone = 0, windows_shared = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    std::vector<cv::linemod::Match> expected;
    Stopwatch watch;
    detector->match({images[i]}, threshold, expected,
                    std::vector<cv::String>{"body"});
    opencv_ms += watch.ms();
    n_total += expected.size();
    // The first images are renders at the first templates' poses.
    if (i < 3)
      n_found += std::any_of(expected.begin(), expected.end(), [&](auto &m) {
        return m.template_id == static_cast<int>(i) && m.similarity > 95.0f;
      });
    for (int n_threads : {1, 2, 3}) {
      std::vector<internal::LineMatch> matches;
      watch.Restart();
      matcher.Match(images[i], threshold, n_threads, &matches);
      const double ms = watch.ms();
      windows_alone += matcher.last_counts().windows_alone;
      windows_shared += matcher.last_counts().windows_shared;
      if (n_threads == 1) one_ms += ms;
      if (n_threads == 2) two_ms += ms;
      ASSERT_EQ(matches.size(), expected.size())
          << "image " << i << ", " << n_threads << " threads";
      for (size_t m = 0; m < matches.size(); ++m) {
        const bool same = matches[m].x == expected[m].x &&
                          matches[m].y == expected[m].y &&
                          matches[m].similarity == expected[m].similarity &&
                          matches[m].template_id == expected[m].template_id;
        ASSERT_TRUE(same) << "image " << i << ", " << n_threads
                          << " threads, match " << m << ": "
                          << Describe(matches[m]) << " against "
                          << Describe(expected[m]);
      }
    }
  }
  testing::Figure(
      "%d features, %d templates, threshold %.0f: %zu matches in %zu images; "
      "%d of 3 renders found at their template; fine-level windows %ld alone, "
      "%ld shared; OpenCV %.1f ms, this matcher %.1f ms (1 thread), %.1f ms (2)\n",
      n_features, detector->numTemplates("body"), threshold, n_total,
      images.size(), n_found, windows_alone, windows_shared, opencv_ms, one_ms, two_ms);
  // The renders at template poses must give their templates' matches, or
  // nothing was tested; with many matches both ways of summing the windows
  // are compared.
  EXPECT_EQ(n_found, 3);
  if (threshold <= 60.0f && !wide_sums) {
    EXPECT_GT(windows_alone, 0);
    EXPECT_GT(windows_shared, 0);
  }
}

// A gate that allows every cell changes nothing, one that allows none
// leaves no match, and one that rules out the left half of the image leaves
// fewer, each as it was without the gate.
TEST(LineMatcher, TheGateDropsOnlyWhatItRulesOut) {
  testing::SyntheticScene scene({"kitchen_scale"}, "building.jpg");
  std::vector<cv::Ptr<cv::linemod::Modality>> modalities = {
      cv::makePtr<cv::linemod::ColorGradient>(10.0f, 63, 55.0f)};
  auto detector =
      cv::makePtr<cv::linemod::Detector>(modalities, std::vector<int>{4, 8});
  std::mt19937 generator(11);
  for (int i = 0; i < 20; ++i) {
    scene.Render({RandomPose(&generator, 0.6f + 0.1f * (i % 3))});
    detector->addTemplate({scene.color_camera().image().clone()}, "body",
                          scene.ids() != 0);
  }
  internal::LineMatcher matcher(detector, "body");
  const int n = matcher.n_templates();
  const cv::Mat image = scene.color_camera().image().clone();
  const int cell = matcher.coarse_cell_pixels();
  const int columns = image.cols / cell, rows = image.rows / cell;
  std::vector<internal::LineMatch> ungated, matches;
  matcher.Match(image, 60.0f, 2, &ungated);
  ASSERT_GT(ungated.size(), 20u);

  internal::LineMatcher::Gate gate;
  gate.template_mask.assign(n, 0);
  gate.centres.assign(n, {0.0f, 0.0f});
  gate.masks.assign(1, std::vector<uint8_t>(columns * rows, 1));
  matcher.Match(image, 60.0f, 2, &matches, &gate);
  ASSERT_EQ(matches.size(), ungated.size());
  for (size_t m = 0; m < matches.size(); ++m)
    EXPECT_TRUE(matches[m].x == ungated[m].x && matches[m].y == ungated[m].y &&
                matches[m].similarity == ungated[m].similarity &&
                matches[m].template_id == ungated[m].template_id);
  EXPECT_EQ(matcher.last_counts().gated, 0);

  std::fill(gate.masks[0].begin(), gate.masks[0].end(), 0);
  matcher.Match(image, 60.0f, 2, &matches, &gate);
  EXPECT_TRUE(matches.empty());
  EXPECT_GT(matcher.last_counts().gated, 0);

  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c)
      gate.masks[0][r * columns + c] = c >= columns / 2;
  matcher.Match(image, 60.0f, 2, &matches, &gate);
  EXPECT_GT(matches.size(), 0u);
  EXPECT_LT(matches.size(), ungated.size());
  // What is left is computed as without the gate: each match's position
  // and similarity is one of those.
  for (const internal::LineMatch &m : matches)
    EXPECT_TRUE(std::any_of(ungated.begin(), ungated.end(), [&](auto &u) {
      return u.x == m.x && u.y == m.y && u.similarity == m.similarity;
    })) << Describe(m);
}

TEST(LineMatcher, GivesOpenCvsMatchesInItsOrderForAnyNumberOfThreads) {
  CompareWithOpenCv(63, 40, 80.0f);
  CompareWithOpenCv(63, 40, 60.0f);  // many more matches and ties
}

// The 16-bit sums that templates of more than 63 features take (OpenCV's
// matcher refuses those) give the same matches as OpenCV's 8-bit ones.
TEST(LineMatcher, WideSumsGiveTheSameMatches) {
  CompareWithOpenCv(63, 12, 60.0f, /*wide_sums=*/true);
}

}  // namespace
}  // namespace kinetrack
#endif
