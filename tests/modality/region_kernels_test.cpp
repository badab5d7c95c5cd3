// SPDX-License-Identifier: MIT
// The region modality's fast kernels against their plain forms on random
// inputs: line sampling and contour distributions give the same floats;
// the colour histograms, which update only the bins a frame touches, agree
// with the plain all-bins update over hundreds of frames.
#include "../../src/modality/region_kernels.h"

#include <gtest/gtest.h>
#include <kinetrack/modality/color_histograms.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

namespace kinetrack {
namespace {

// A recorded figure with its significant digits (to_string would print
// differences below 1e-6 as 0).
std::string Scientific(float value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

// M3T's smoothed step function at amplitude 0.36 and slope 0 (the shape
// does not matter to the comparison; values in (0, 1) do).
void StepFunction(int f_length, std::vector<float> *function_f,
                  std::vector<float> *function_b) {
  function_f->resize(f_length);
  function_b->resize(f_length);
  for (int m = 0; m < f_length; ++m) {
    const float x = (m - 0.5f * (f_length - 1)) / std::max(1, f_length - 1);
    (*function_f)[m] = 0.5f - 0.36f * std::tanh(4.0f * x);
    (*function_b)[m] = 1.0f - (*function_f)[m];
  }
}

TEST(RegionKernels, ContourDistributionEqualsThePlainProduct) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  int compared = 0;
  for (int f_length : {1, 2, 5, 8, 13, 32}) {
    for (int d_length : {1, 3, 12, 17, 64}) {
      std::vector<float> function_f, function_b;
      StepFunction(f_length, &function_f, &function_b);
      for (int trial = 0; trial < 20; ++trial) {
        std::vector<float> segments_f(f_length + d_length), segments_b;
        for (float &value : segments_f) value = unit(random);
        for (float value : segments_f) segments_b.push_back(1.0f - value);
        std::vector<float> fast(d_length), plain(d_length);
        internal::ContourDistribution(segments_f.data(), segments_b.data(),
                                      function_f.data(), function_b.data(),
                                      d_length, f_length, fast.data());
        internal::ContourDistributionPlain(segments_f.data(), segments_b.data(),
                                           function_f.data(), function_b.data(),
                                           d_length, f_length, plain.data());
        for (int j = 0; j < d_length; ++j) {
          // Equal floats, unless -march=native contracts multiply-adds
          // differently in the two loops.
          ASSERT_NEAR(fast[j], plain[j], 1e-6f * std::abs(plain[j]))
              << "f_length " << f_length << " d_length " << d_length;
          ++compared;
        }
      }
    }
  }
  EXPECT_GT(compared, 3000);
}

TEST(RegionKernels, DistributionMomentsAgreeWithThePlainPasses) {
  std::mt19937 random(13);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  float worst_mean = 0.0f, worst_variance = 0.0f;
  for (int trial = 0; trial < 20000; ++trial) {
    const int d_length = 1 + trial % 64;
    std::vector<float> fast(d_length), plain;
    // Peaked (a clear contour, tiny variance), flat, or with zeros, and
    // scaled as unnormalised products of posteriors are (down to 1e-30).
    const float peak = d_length * unit(random);
    const float width = trial % 3 == 0 ? 0.3f : 0.3f + 10.0f * unit(random);
    const float scale = std::pow(10.0f, -30.0f * unit(random));
    for (int j = 0; j < d_length; ++j)
      fast[j] = scale *
                std::exp(-0.5f * (j - peak) * (j - peak) / (width * width)) *
                (trial % 7 == 0 && j % 2 ? 0.0f : 1.0f);
    if (trial % 101 == 0) std::fill(fast.begin(), fast.end(), 0.0f);
    plain = fast;
    float fast_mean, fast_variance, plain_mean, plain_variance;
    internal::NormalizeDistribution(fast.data(), d_length, &fast_mean,
                                    &fast_variance);
    internal::NormalizeDistributionPlain(plain.data(), d_length, &plain_mean,
                                         &plain_variance);
    for (int j = 0; j < d_length; ++j)
      ASSERT_NEAR(fast[j], plain[j], 1e-6f) << "trial " << trial;
    // Positions and squared positions: 1e-5 of the line's extent.
    ASSERT_NEAR(fast_mean, plain_mean, 1e-5f * d_length) << "trial " << trial;
    ASSERT_NEAR(fast_variance, plain_variance, 1e-5f * d_length * d_length)
        << "trial " << trial;
    worst_mean = std::max(worst_mean, std::abs(fast_mean - plain_mean));
    worst_variance =
        std::max(worst_variance, std::abs(fast_variance - plain_variance));
  }
  RecordProperty("worst_mean_difference", Scientific(worst_mean));
  RecordProperty("worst_variance_difference", Scientific(worst_variance));
}

TEST(RegionKernels, LineSamplingEqualsThePlainWalkEverywhereInTheImage) {
  std::mt19937 random(11);
  cv::Mat image(120, 160, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  std::vector<float> posterior(32 * 32 * 32);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (float &value : posterior) value = unit(random);
  posterior[0] = 0.0f;  // products of 0: the normalisation's fallback
  const ColorHistograms::PosteriorTable table{posterior.data(), 3, 5};
  const internal::LineImage line_image{image.data, image.step[0], image.cols,
                                       image.rows};
  std::uniform_real_distribution<float> u(-20.0f, 180.0f), v(-20.0f, 140.0f);
  std::uniform_real_distribution<float> angle(0.0f, 6.2831853f);
  int sampled = 0, refused = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // Every eighth normal along an axis or a diagonal exactly.
    const float a =
        trial % 8 == 0 ? 0.7853982f * (trial / 8 % 8) : angle(random);
    internal::LineGeometry line{
        u(random),   v(random),     std::cos(a),
        std::sin(a), 1 + trial % 5, trial % 3 == 0 ? 19 : 1 + trial % 23};
    float fast_f[64 * 5], fast_b[64 * 5], plain_f[64 * 5], plain_b[64 * 5];
    float fast_ncs = -1, fast_delta = -1, plain_ncs = -1, plain_delta = -1;
    const bool fast = internal::SampleLineSegments(
        line_image, table, line, fast_f, fast_b, &fast_ncs, &fast_delta);
    const bool plain = internal::SampleLineSegmentsPlain(
        line_image, table, line, plain_f, plain_b, &plain_ncs, &plain_delta);
    ASSERT_EQ(fast, plain) << "trial " << trial;
    if (!plain) {
      ++refused;
      continue;
    }
    ++sampled;
    ASSERT_EQ(fast_ncs, plain_ncs);
    ASSERT_EQ(fast_delta, plain_delta);
    for (int s = 0; s < line.n_segments; ++s) {
      ASSERT_EQ(fast_f[s], plain_f[s]) << "trial " << trial << " segment " << s;
      ASSERT_EQ(fast_b[s], plain_b[s]) << "trial " << trial << " segment " << s;
    }
  }
  // Both cases well covered: lines inside the image and lines leaving it.
  EXPECT_GT(sampled, 5000);
  EXPECT_GT(refused, 2000);
}

// A plain model of ColorHistograms: every bin blended every frame.
struct PlainHistograms {
  explicit PlainHistograms(int n_bins)
      : bits(static_cast<int>(std::lround(std::log2(n_bins)))),
        n(n_bins * n_bins * n_bins),
        memory_f(n, 0.0f),
        memory_b(n, 0.0f),
        histogram_f(n, 1.0f / n),
        histogram_b(n, 1.0f / n),
        posterior_f(n, 0.5f) {}
  int Index(const cv::Vec3b &c) const {
    const int shift = 8 - bits;
    return ((c[0] >> shift) << (2 * bits)) | ((c[1] >> shift) << bits) |
           (c[2] >> shift);
  }
  void Update(float learning_rate_f, float learning_rate_b) {
    float sum_f = 0.0f, sum_b = 0.0f;
    for (size_t i = 0; i < n; ++i) {
      sum_f += memory_f[i];
      sum_b += memory_b[i];
    }
    internal::HistogramBlend blend{1.0f, 0.0f, 1.0f, 0.0f};
    if (sum_f > 0.0f)
      blend = {1.0f - learning_rate_f, learning_rate_f / sum_f, blend.keep_b,
               blend.add_b};
    if (sum_b > 0.0f)
      blend = {blend.keep_f, blend.add_f, 1.0f - learning_rate_b,
               learning_rate_b / sum_b};
    internal::BlendHistogramsPlain(blend, n, memory_f.data(), memory_b.data(),
                                   histogram_f.data(), histogram_b.data(),
                                   posterior_f.data());
  }
  int bits;
  size_t n;
  std::vector<float> memory_f, memory_b, histogram_f, histogram_b, posterior_f;
};

TEST(RegionKernels, TouchedBinHistogramsAgreeWithThePlainUpdateOverManyFrames) {
  for (const float learning_rate_b : {0.2f, 0.35f}) {
    ColorHistograms::Options options;
    options.n_bins = 16;
    options.learning_rate_f = 0.2f;
    options.learning_rate_b = learning_rate_b;
    ColorHistograms fast("h", options);
    PlainHistograms plain(16);
    std::mt19937 random(3);
    // Foreground colours from a reddish, background from a wide cluster,
    // which drift over the frames, so that bins fall out of use and decay.
    std::normal_distribution<float> noise(0.0f, 18.0f);
    auto color = [&](float r, float g, float b) {
      auto clamp = [](float x) {
        return static_cast<uchar>(std::clamp(x, 0.0f, 255.0f));
      };
      return cv::Vec3b(clamp(b + noise(random)), clamp(g + noise(random)),
                       clamp(r + noise(random)));
    };
    float worst = 0.0f;
    long compared = 0;
    for (int frame = 0; frame < 600; ++frame) {
      fast.ClearMemory();
      const float drift = 100.0f * std::sin(frame * 0.02f);
      const int n_f = frame % 50 == 7 ? 0 : 900;  // some frames see none
      for (int k = 0; k < n_f; ++k) {
        const cv::Vec3b c = color(200 + drift, 60, 40);
        fast.AddForegroundColor(c);
        plain.memory_f[plain.Index(c)] += 1.0f;
      }
      for (int k = 0; k < 1500; ++k) {
        const cv::Vec3b c = color(80 - drift, 120 + drift, 140);
        fast.AddBackgroundColor(c);
        plain.memory_b[plain.Index(c)] += 1.0f;
      }
      if (frame == 0) {
        fast.InitializeHistograms();
        plain.Update(1.0f, 1.0f);
      } else {
        fast.UpdateHistograms();
        plain.Update(options.learning_rate_f, options.learning_rate_b);
      }
      // Every bin: posteriors and the histograms' values.
      for (int b = 0; b < 256; b += 16)
        for (int g = 0; g < 256; g += 16)
          for (int r = 0; r < 256; r += 16) {
            const cv::Vec3b c(b, g, r);
            const int i = plain.Index(c);
            // Bins whose values have decayed below float's normal range
            // (no pixel in some 300 frames) hold no evidence in either
            // form: their posteriors are rounding noise in the plain one.
            if (!(plain.histogram_f[i] + plain.histogram_b[i] > 1e-30f))
              continue;
            ++compared;
            float pf, pb;
            fast.GetPosteriors(c, &pf, &pb);
            ASSERT_NEAR(pf, plain.posterior_f[i], 2e-5f)
                << "frame " << frame << " bin " << i;
            const float h = plain.histogram_f[i];
            ASSERT_NEAR(fast.ForegroundProbability(c), h, 1e-4f * h + 1e-30f)
                << "frame " << frame << " bin " << i;
            worst = std::max(worst, std::abs(pf - plain.posterior_f[i]));
          }
    }
    EXPECT_GT(compared, 100000);
    RecordProperty("worst_posterior_difference", Scientific(worst));
  }
}

}  // namespace
}  // namespace kinetrack
