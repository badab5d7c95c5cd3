// SPDX-License-Identifier: MIT
// The depth modality's fast correspondence search against its plain form:
// on random depth images with holes, plateaus of equal depth (ties) and
// windows cut by the image border, both find the same point, bit for bit.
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
  int n_found = 0, n_searches = 0, n_ties = 0;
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
      }
      const Eigen::Vector3f center((u - k.pp_x) * z / k.f_u,
                                   (v - k.pp_y) * z / k.f_v, z);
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
      // rule decided).
      const float best = (plain - center).squaredNorm();
      int n_equal = 0;
      for (int y = w.v_min; y <= w.v_max; y += w.stride)
        for (int x = w.u_min; x <= w.u_max; x += w.stride) {
          const float value = image.at<uint16_t>(y, x);
          const float zz = value * depth_scale;
          const Eigen::Vector3f p((x - k.pp_x) * zz / k.f_u,
                                  (y - k.pp_y) * zz / k.f_v, zz);
          n_equal += value > 0 && (p - center).squaredNorm() == best;
        }
      n_ties += n_equal > 1;
    }
  }
  std::printf("%d of %d searches found a point, %d of them by a tie\n", n_found,
              n_searches, n_ties);
  EXPECT_GT(n_found, n_searches / 2);
  EXPECT_GT(n_ties, 0);
}

}  // namespace
}  // namespace kinetrack
