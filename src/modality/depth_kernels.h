// SPDX-License-Identifier: MIT
// The depth modality's correspondence search, in a fast form (what the
// modality runs) and a plain form (the computation written the obvious
// way), which tests/modality/depth_kernels_test.cpp compares on random
// depth images. Internal: not installed.
#ifndef KINETRACK_SRC_MODALITY_DEPTH_KERNELS_H_
#define KINETRACK_SRC_MODALITY_DEPTH_KERNELS_H_

#include <kinetrack/core/intrinsics.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <opencv2/core.hpp>

#include "modality_internal.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace kinetrack::internal {

/// The measured point nearest to `center` (camera frame, m) among the
/// window's samples of a uint16 depth image (value * depth_scale = depth in
/// m, 0 = no measurement), counting only those within `considered` metres
/// of it in depth and nearer than `considered` in space. The first nearest
/// in row-major order wins a tie. False if none is.
inline bool NearestMeasuredPointPlain(const cv::Mat &image, const Intrinsics &k,
                                      float depth_scale, const PixelWindow &w,
                                      const Eigen::Vector3f &center,
                                      float considered,
                                      Eigen::Vector3f *nearest) {
  const float depth = center.z();
  const float min_value = std::max(0.0f, (depth - considered) / depth_scale);
  const float max_value = (depth + considered) / depth_scale;
  float best = considered * considered;
  bool found = false;
  for (int y = w.v_min; y <= w.v_max; y += w.stride) {
    const uint16_t *row = image.ptr<uint16_t>(y);
    for (int x = w.u_min; x <= w.u_max; x += w.stride) {
      const float value = row[x];
      if (!(value > min_value && value < max_value))
        continue;  // 0 = no measurement
      const Eigen::Vector3f point = k.Unproject(x, y, value * depth_scale);
      const float distance = (point - center).squaredNorm();
      if (distance < best) {
        best = distance;
        *nearest = point;
        found = true;
      }
    }
  }
  return found;
}

/// The same search, four samples of a row at a time: Intrinsics::Unproject's
/// operations in its order per sample (so the same floats; the division
/// stays a division), each lane keeping its own nearest, the lanes' nearest
/// then compared with the row-major tie rule.
inline bool NearestMeasuredPoint(const cv::Mat &image, const Intrinsics &k,
                                 float depth_scale, const PixelWindow &w,
                                 const Eigen::Vector3f &center,
                                 float considered, Eigen::Vector3f *nearest) {
#if defined(__SSE2__)
  const float depth = center.z();
  const float min_value = std::max(0.0f, (depth - considered) / depth_scale);
  const float max_value = (depth + considered) / depth_scale;
  const __m128 min_vector = _mm_set1_ps(min_value);
  const __m128 max_vector = _mm_set1_ps(max_value);
  const __m128 scale = _mm_set1_ps(depth_scale);
  const __m128 pp_x = _mm_set1_ps(k.pp_x), pp_y = _mm_set1_ps(k.pp_y);
  const __m128 f_u = _mm_set1_ps(k.f_u), f_v = _mm_set1_ps(k.f_v);
  const __m128 c_x = _mm_set1_ps(center.x()), c_y = _mm_set1_ps(center.y());
  const __m128 c_z = _mm_set1_ps(center.z());
  const int stride = w.stride;
  const __m128i lane_offsets =
      _mm_setr_epi32(0, stride, 2 * stride, 3 * stride);
  __m128 best = _mm_set1_ps(considered * considered);
  __m128i best_x = _mm_set1_epi32(-1), best_y = _mm_set1_epi32(-1);
  for (int y = w.v_min; y <= w.v_max; y += stride) {
    const uint16_t *row = image.ptr<uint16_t>(y);
    const __m128 y_term = _mm_sub_ps(_mm_set1_ps(static_cast<float>(y)), pp_y);
    const __m128i y_vector = _mm_set1_epi32(y);
    for (int x = w.u_min; x <= w.u_max; x += 4 * stride) {
      // Samples past the window's end read as "no measurement".
      const int x1 = x + stride, x2 = x + 2 * stride, x3 = x + 3 * stride;
      const __m128 value =
          _mm_setr_ps(static_cast<float>(row[x]),
                      x1 <= w.u_max ? static_cast<float>(row[x1]) : 0.0f,
                      x2 <= w.u_max ? static_cast<float>(row[x2]) : 0.0f,
                      x3 <= w.u_max ? static_cast<float>(row[x3]) : 0.0f);
      const __m128 valid = _mm_and_ps(_mm_cmpgt_ps(value, min_vector),
                                      _mm_cmplt_ps(value, max_vector));
      const __m128i x_vector = _mm_add_epi32(_mm_set1_epi32(x), lane_offsets);
      const __m128 z = _mm_mul_ps(value, scale);
      const __m128 p_x = _mm_div_ps(
          _mm_mul_ps(_mm_sub_ps(_mm_cvtepi32_ps(x_vector), pp_x), z), f_u);
      const __m128 p_y = _mm_div_ps(_mm_mul_ps(y_term, z), f_v);
      const __m128 d_x = _mm_sub_ps(p_x, c_x), d_y = _mm_sub_ps(p_y, c_y);
      const __m128 d_z = _mm_sub_ps(z, c_z);
      // Summed as Eigen's squaredNorm sums three terms: x^2 + (y^2 + z^2).
      const __m128 distance =
          _mm_add_ps(_mm_mul_ps(d_x, d_x),
                     _mm_add_ps(_mm_mul_ps(d_y, d_y), _mm_mul_ps(d_z, d_z)));
      const __m128 better = _mm_and_ps(valid, _mm_cmplt_ps(distance, best));
      const __m128i better_i = _mm_castps_si128(better);
      best =
          _mm_or_ps(_mm_and_ps(better, distance), _mm_andnot_ps(better, best));
      best_x = _mm_or_si128(_mm_and_si128(better_i, x_vector),
                            _mm_andnot_si128(better_i, best_x));
      best_y = _mm_or_si128(_mm_and_si128(better_i, y_vector),
                            _mm_andnot_si128(better_i, best_y));
    }
  }
  alignas(16) float lane_best[4];
  alignas(16) int32_t lane_x[4], lane_y[4];
  _mm_store_ps(lane_best, best);
  _mm_store_si128(reinterpret_cast<__m128i *>(lane_x), best_x);
  _mm_store_si128(reinterpret_cast<__m128i *>(lane_y), best_y);
  int chosen = -1;
  for (int lane = 0; lane < 4; ++lane) {
    if (lane_x[lane] < 0) continue;
    if (chosen < 0 || lane_best[lane] < lane_best[chosen] ||
        (lane_best[lane] == lane_best[chosen] &&
         (lane_y[lane] < lane_y[chosen] ||
          (lane_y[lane] == lane_y[chosen] && lane_x[lane] < lane_x[chosen]))))
      chosen = lane;
  }
  if (chosen < 0) return false;
  // The chosen sample's point, computed as the plain form computes it.
  const int x = lane_x[chosen], y = lane_y[chosen];
  *nearest = k.Unproject(
      x, y, static_cast<float>(image.ptr<uint16_t>(y)[x]) * depth_scale);
  return true;
#else
  return NearestMeasuredPointPlain(image, k, depth_scale, w, center, considered,
                                   nearest);
#endif
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODALITY_DEPTH_KERNELS_H_
