// SPDX-License-Identifier: MIT
// The depth modality's fast correspondence search against its plain form:
// on random depth images with holes, plateaus of equal depth (ties, and
// near ties that only the rounding of the squared distance's sum decides)
// and windows cut by the image border, both find the same point, bit for
// bit.
#include "../../src/modality/depth_kernels.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace kinetrack {
namespace {

bool SameBits(const Eigen::Vector3f &a, const Eigen::Vector3f &b) {
  return std::memcmp(a.data(), b.data(), sizeof(float) * 3) == 0;
}

TEST(DepthKernels, TheFastSearchFindsThePlainSearchsPointBitForBit) {
  // Odd trials: a principal point on a pixel and centres on pixels, so
  // samples mirrored about the centre on a plateau lie exactly as near.
  const Intrinsics k_general{600.0f, 610.0f, 319.3f, 255.8f, 640, 512};
  const Intrinsics k_centred{600.0f, 600.0f, 320.0f, 256.0f, 640, 512};
  const float depth_scale = 0.001f;  // values in mm
  std::mt19937 random(7);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  cv::Mat image(k_general.height, k_general.width, CV_16UC1);
  int n_found = 0, n_searches = 0, n_ties = 0, n_near_ties = 0;
  for (int trial = 0; trial < 40; ++trial) {
    // A slanted surface with noise, holes and, every other image, values
    // quantised to 5 mm plateaus where samples tie in distance.
    const bool plateaus = trial % 2 == 1;
    const Intrinsics &k = plateaus ? k_centred : k_general;
    const float base = 400.0f + 800.0f * uniform(random);
    const float slope_x = plateaus ? 0.0f : 0.2f * (uniform(random) - 0.5f);
    for (int y = 0; y < k.height; ++y)
      for (int x = 0; x < k.width; ++x) {
        float value = base + slope_x * (x - 320) + 20.0f * uniform(random);
        if (plateaus) value = 50.0f * std::round(value / 50.0f);
        image.at<uint16_t>(y, x) =
            uniform(random) < 0.15f ? 0 : static_cast<uint16_t>(value);
      }
    for (int search = 0; search < 200; ++search) {
      // Centres across the image and beyond its border, near the surface.
      float u = -40.0f + 720.0f * uniform(random);
      float v = -40.0f + 592.0f * uniform(random);
      float z = 0.001f * (base + 40.0f * (uniform(random) - 0.5f));
      if (plateaus) {
        u = std::round(u);
        v = std::round(v);
        z = 0.001f * 50.0f * std::round(base / 50.0f);
        // Every other centre off the plateau: samples at the same pixel
        // distance, (3, 4) and (5, 0) strides say, then lie equally near in
        // exact arithmetic, and the order of the sum's rounding picks one.
        if (search % 2 == 1) z += 0.005f * uniform(random);
      }
      const Eigen::Vector3f center = k.Unproject(u, v, z);
      const float considered = 0.005f + 0.06f * uniform(random);
      const int max_strides = 1 + search % 12;
      const internal::PixelWindow w = internal::MakeWindow(
          u, v, 2.0f * considered * k.f_u / z, max_strides, k.width, k.height);
      Eigen::Vector3f plain(-1.0f, -1.0f, -1.0f), fast(-2.0f, -2.0f, -2.0f);
      const bool plain_found = internal::NearestMeasuredPointPlain(
          image, k, depth_scale, w, center, considered, &plain);
      const bool fast_found = internal::NearestMeasuredPoint(
          image, k, depth_scale, w, center, considered, &fast);
      ++n_searches;
      ASSERT_EQ(plain_found, fast_found)
          << "trial " << trial << " search " << search;
      if (!plain_found) continue;
      ++n_found;
      ASSERT_TRUE(SameBits(plain, fast))
          << "trial " << trial << " search " << search << ": plain "
          << plain.transpose() << ", fast " << fast.transpose();
      // Count searches where another sample lies exactly as near (the tie
      // rule decided) or within a millionth (the rounding did).
      const float best = (plain - center).squaredNorm();
      int n_equal = 0, n_near = 0;
      for (int y = w.v_min; y <= w.v_max; y += w.stride)
        for (int x = w.u_min; x <= w.u_max; x += w.stride) {
          const float value = image.at<uint16_t>(y, x);
          const Eigen::Vector3f p = k.Unproject(x, y, value * depth_scale);
          const float distance = (p - center).squaredNorm();
          n_equal += value > 0 && distance == best;
          n_near += value > 0 && distance != best &&
                    std::abs(distance - best) <= 1e-6f * best;
        }
      n_ties += n_equal > 1;
      n_near_ties += n_near > 0;
    }
  }
  std::printf(
      "%d of %d searches found a point, %d of them by a tie, %d with a near "
      "tie\n",
      n_found, n_searches, n_ties, n_near_ties);
  EXPECT_GT(n_found, n_searches / 2);
  EXPECT_GT(n_ties, 0);
  EXPECT_GT(n_near_ties, 0);
}

// Twelve measured points at the same depth and, in pixels, the same
// distance from the centre's pixel (5 strides: (5, 0), (3, 4), (4, 3), ...,
// every other sample a hole), the centre a little off their depth: in exact
// arithmetic they lie about equally near, and the rounding of the squared
// distance's sum (Eigen adds dx^2 + (dy^2 + dz^2)) picks the nearest. The
// fast form must round as the plain one does.
TEST(DepthKernels, NearTiesAreDecidedAsThePlainSearchRoundsThem) {
  // The centre's pixel on the principal point, so that only the pixel
  // offsets (and not the centre's own offset from the axis) differ.
  const Intrinsics k{600.0f, 600.0f, 320.0f, 256.0f, 640, 512};
  const float depth_scale = 0.001f;
  const int ring[12][2] = {{5, 0}, {-5, 0}, {0, 5},  {0, -5},
                           {3, 4}, {-3, 4}, {3, -4}, {-3, -4},
                           {4, 3}, {-4, 3}, {4, -3}, {-4, -3}};
  std::mt19937 random(11);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  cv::Mat image(k.height, k.width, CV_16UC1);
  int n_searches = 0, n_order_decides = 0;
  for (int search = 0; search < 3000; ++search) {
    const int plateau = 500 + static_cast<int>(700.0f * uniform(random));
    const float z = 0.001f * plateau + 0.004f * (uniform(random) - 0.5f);
    const float considered = 0.3f;  // the ring lies within it
    const int x0 = 320, y0 = 256, stride = 3 + search % 10;
    const internal::PixelWindow w{x0 - 6 * stride, x0 + 6 * stride,
                                  y0 - 6 * stride, y0 + 6 * stride, stride};
    const Eigen::Vector3f center = k.Unproject(x0, y0, z);
    image.setTo(0);
    float left_best = 1e9f, right_best = 1e9f;
    int left_choice = -1, right_choice = -1;
    for (int r = 0; r < 12; ++r) {
      const int x = x0 + ring[r][0] * w.stride, y = y0 + ring[r][1] * w.stride;
      image.at<uint16_t>(y, x) = static_cast<uint16_t>(plateau);
      const Eigen::Vector3f d =
          k.Unproject(x, y, plateau * depth_scale) - center;
      const float left = (d.x() * d.x() + d.y() * d.y()) + d.z() * d.z();
      const float right = d.x() * d.x() + (d.y() * d.y() + d.z() * d.z());
      if (left < left_best) left_best = left, left_choice = r;
      if (right < right_best) right_best = right, right_choice = r;
    }
    Eigen::Vector3f plain, fast;
    const bool plain_found = internal::NearestMeasuredPointPlain(
        image, k, depth_scale, w, center, considered, &plain);
    const bool fast_found = internal::NearestMeasuredPoint(
        image, k, depth_scale, w, center, considered, &fast);
    ++n_searches;
    ASSERT_TRUE(plain_found && fast_found);
    ASSERT_TRUE(SameBits(plain, fast))
        << "search " << search << ": plain " << plain.transpose() << ", fast "
        << fast.transpose();
    // (Scanned in row-major order; the ring's order differs, so this counts
    // only where the two sums' nearest differ, as a floor.)
    n_order_decides += left_choice != right_choice;
  }
  std::printf("%d searches; in %d the order of the sum picks the point\n",
              n_searches, n_order_decides);
  EXPECT_GT(n_order_decides, 0);
}

}  // namespace
}  // namespace kinetrack
