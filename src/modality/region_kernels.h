// SPDX-License-Identifier: MIT
// The region modality's per-frame arithmetic, each kernel in a fast form
// (what the modality runs) and a plain form (the computation written the
// obvious way), which tests/modality/region_kernels_test.cpp compares on
// random inputs. Internal: not installed.
#ifndef KINETRACK_SRC_MODALITY_REGION_KERNELS_H_
#define KINETRACK_SRC_MODALITY_REGION_KERNELS_H_

#include <kinetrack/modality/color_histograms.h>

#include <cmath>
#include <cstddef>

#include "modality_internal.h"

namespace kinetrack::internal {

/// The unnormalised distribution over a line's contour positions:
/// distribution[j] = prod over m < f_length of (segments_f[j + m] *
/// function_f[m] + segments_b[j + m] * function_b[m]), j < d_length.
/// The fast form runs the product position-parallel (the j loop innermost,
/// so the compiler vectorises it), in the plain form's order of operations:
/// both give the same floats unless the compiler contracts the multiply-add
/// differently (-march=native).
inline void ContourDistributionPlain(const float *segments_f,
                                     const float *segments_b,
                                     const float *function_f,
                                     const float *function_b, int d_length,
                                     int f_length, float *distribution) {
  for (int j = 0; j < d_length; ++j) {
    float p = 1.0f;
    for (int m = 0; m < f_length; ++m)
      p *=
          segments_f[j + m] * function_f[m] + segments_b[j + m] * function_b[m];
    distribution[j] = p;
  }
}

inline void ContourDistribution(const float *__restrict segments_f,
                                const float *__restrict segments_b,
                                const float *__restrict function_f,
                                const float *__restrict function_b,
                                int d_length, int f_length,
                                float *__restrict distribution) {
  for (int j = 0; j < d_length; ++j) distribution[j] = 1.0f;
  for (int m = 0; m < f_length; ++m) {
    const float f = function_f[m], b = function_b[m];
    const float *sf = segments_f + m, *sb = segments_b + m;
    for (int j = 0; j < d_length; ++j) distribution[j] *= sf[j] * f + sb[j] * b;
  }
}

/// Normalises a line's distribution to sum 1 (uniform where its sum is 0
/// or not finite) and gives its mean, in positions from the centre, and
/// its variance. The plain form runs a pass per sum on the normalised
/// values; the fast one gathers the three sums about the centre in one
/// pass over the unnormalised values (independent additions, where the
/// plain passes wait on one another), then divides: over 20,000 random
/// distributions of up to 64 positions the means agree to 2e-5 positions
/// and the variances to 5e-4 squared positions (about 1e-6 relative).
inline void NormalizeDistributionPlain(float *distribution, int d_length,
                                       float *mean, float *variance) {
  float sum = 0.0f;
  for (int j = 0; j < d_length; ++j) sum += distribution[j];
  if (!(sum > 0.0f) || !std::isfinite(sum)) {
    for (int j = 0; j < d_length; ++j) distribution[j] = 1.0f / d_length;
  } else {
    const float inverse = 1.0f / sum;
    for (int j = 0; j < d_length; ++j) distribution[j] *= inverse;
  }
  float first = 0.0f;
  for (int j = 0; j < d_length; ++j) first += j * distribution[j];
  float second = 0.0f;
  for (int j = 0; j < d_length; ++j)
    second += (j - first) * (j - first) * distribution[j];
  *mean = first - 0.5f * static_cast<float>(d_length - 1);
  *variance = second;
}

inline void NormalizeDistribution(float *__restrict distribution, int d_length,
                                  float *mean, float *variance) {
  const float centre = 0.5f * static_cast<float>(d_length - 1);
  float sum = 0.0f, first = 0.0f, second = 0.0f;
  for (int j = 0; j < d_length; ++j) {
    const float p = distribution[j], k = static_cast<float>(j) - centre;
    sum += p;
    first += k * p;
    second += k * k * p;
  }
  if (!(sum > 0.0f) || !std::isfinite(sum)) {
    for (int j = 0; j < d_length; ++j) distribution[j] = 1.0f / d_length;
    *mean = 0.0f;
    *variance = (static_cast<float>(d_length) * d_length - 1.0f) / 12.0f;
    return;
  }
  const float inverse = 1.0f / sum;
  for (int j = 0; j < d_length; ++j) distribution[j] *= inverse;
  const float m = first * inverse;
  *mean = m;
  *variance = std::max(second * inverse - m * m, 0.0f);
}

/// One frame's update of a pair of colour histograms and their posterior
/// table, written the obvious way: histogram = keep * histogram + add *
/// memory on each side, then posterior_f = histogram_f / (histogram_f +
/// histogram_b) (0.5 where both are 0), and the memories cleared.
/// ColorHistograms does the same on the bins a frame touched only (see its
/// scale factors); the test compares the two over many frames.
struct HistogramBlend {
  float keep_f, add_f, keep_b, add_b;
};

inline void BlendHistogramsPlain(const HistogramBlend &blend, size_t n_bins,
                                 float *memory_f, float *memory_b,
                                 float *histogram_f, float *histogram_b,
                                 float *posterior_f) {
  for (size_t i = 0; i < n_bins; ++i)
    histogram_f[i] = blend.keep_f * histogram_f[i] + blend.add_f * memory_f[i];
  for (size_t i = 0; i < n_bins; ++i)
    histogram_b[i] = blend.keep_b * histogram_b[i] + blend.add_b * memory_b[i];
  for (size_t i = 0; i < n_bins; ++i) {
    const float sum = histogram_f[i] + histogram_b[i];
    posterior_f[i] = sum > 0.0f ? histogram_f[i] / sum : 0.5f;
  }
  for (size_t i = 0; i < n_bins; ++i) memory_f[i] = memory_b[i] = 0.0f;
}

/// An 8-bit BGR image as the line sampling reads it.
struct LineImage {
  const unsigned char *data;
  size_t row_step;  ///< bytes per row
  int width, height;
};

/// Where a line lies and how it is cut into segments.
struct LineGeometry {
  float center_u, center_v;  ///< the contour point, pixels
  float normal_u, normal_v;  ///< unit normal, pointing to the background
  int scale;                 ///< pixels per segment
  int n_segments;
};

/// Where a line's pixels lie: n_segments * scale of them along the major
/// axis of the normal from `start`, the minor coordinate of step i being
/// minor_start + slope * i, walked from `first` by `step` (outwards).
struct LineWalk {
  bool u_major;
  float major, slope, minor_start, half, center_major;
  int start, length, first, step;
};

/// Plans the walk; false where the line leaves the image.
inline bool PlanLineWalk(const LineImage &image, const LineGeometry &line,
                         LineWalk *walk) {
  LineWalk &w = *walk;
  w.length = line.n_segments * line.scale;
  w.half = 0.5f * static_cast<float>(w.length - 1);
  w.u_major = std::abs(line.normal_u) >= std::abs(line.normal_v);
  w.major = w.u_major ? line.normal_u : line.normal_v;
  const float minor = w.u_major ? line.normal_v : line.normal_u;
  w.center_major = w.u_major ? line.center_u : line.center_v;
  const float center_minor = w.u_major ? line.center_v : line.center_u;
  w.start = RoundToInt(w.center_major - w.half);
  const int end = w.start + w.length - 1;
  w.slope = minor / w.major;
  w.minor_start = center_minor + w.slope * (w.start - w.center_major);
  const float minor_end = w.minor_start + w.slope * (w.length - 1);
  const int major_limit = w.u_major ? image.width : image.height,
            minor_limit = w.u_major ? image.height : image.width;
  if (w.start < 0 || end >= major_limit) return false;
  const int minor_low = RoundToInt(std::min(w.minor_start, minor_end));
  const int minor_high = RoundToInt(std::max(w.minor_start, minor_end));
  if (minor_low < 0 || minor_high >= minor_limit) return false;
  const bool forward = w.major > 0.0f;
  w.first = forward ? 0 : w.length - 1;
  w.step = forward ? 1 : -1;
  return true;
}

/// Normalises segment products to sum 1 (0.5 each where both are 0) where a
/// segment has several pixels, and gives the line's projection factor and
/// the offset of its sampled centre from the contour point (M3T's
/// normal_component_to_scale and delta_r).
inline void FinishLineSegments(const LineWalk &walk, const LineGeometry &line,
                               float *segments_f, float *segments_b,
                               float *normal_component_to_scale,
                               float *delta_r) {
  if (line.scale > 1) {
    for (int s = 0; s < line.n_segments; ++s) {
      const float sum = segments_f[s] + segments_b[s];
      if (sum > 0.0f) {
        segments_f[s] /= sum;
        segments_b[s] /= sum;
      } else {
        segments_f[s] = segments_b[s] = 0.5f;
      }
    }
  }
  *normal_component_to_scale =
      std::abs(walk.major) / static_cast<float>(line.scale);
  *delta_r = (static_cast<float>(walk.start) + walk.half - walk.center_major) /
             walk.major;
}

/// Samples a line of n_segments * scale pixels centred on the contour
/// point, walking one pixel along the normal's major axis per step, from
/// the foreground side outwards: segments_f[s] and segments_b[s] are the
/// products of the foreground and background posteriors of segment s's
/// pixels, normalised to sum 1 where scale > 1. Returns false, and writes
/// nothing, where the line leaves the image.
inline bool SampleLineSegmentsPlain(
    const LineImage &image, const ColorHistograms::PosteriorTable &table,
    const LineGeometry &line, float *segments_f, float *segments_b,
    float *normal_component_to_scale, float *delta_r) {
  LineWalk walk;
  if (!PlanLineWalk(image, line, &walk)) return false;
  for (int s = 0, i = walk.first; s < line.n_segments; ++s) {
    float product_f = 1.0f, product_b = 1.0f;
    for (int j = 0; j < line.scale; ++j, i += walk.step) {
      const int a = walk.start + i;
      const int b = RoundToInt(walk.minor_start + walk.slope * i);
      const unsigned char *pixel =
          walk.u_major ? image.data + b * image.row_step + 3 * a
                       : image.data + a * image.row_step + 3 * b;
      const int index = ((pixel[0] >> table.shift) << (2 * table.bits)) |
                        ((pixel[1] >> table.shift) << table.bits) |
                        (pixel[2] >> table.shift);
      const float posterior_f = table.posterior_f[index];
      product_f *= posterior_f;
      product_b *= 1.0f - posterior_f;
    }
    segments_f[s] = product_f;
    segments_b[s] = product_b;
  }
  FinishLineSegments(walk, line, segments_f, segments_b,
                     normal_component_to_scale, delta_r);
  return true;
}

/// The same, faster: the table's shifts in registers, one pointer walk for
/// either major axis, the walk's float position counted instead of
/// converted, each product started at its first pixel, and rounding by
/// truncation, which is exact here because the
/// bounds check has made every minor coordinate at least -0.5. Gives the
/// same floats as the plain form.
inline bool SampleLineSegments(const LineImage &image,
                               const ColorHistograms::PosteriorTable &table,
                               const LineGeometry &line, float *segments_f,
                               float *segments_b,
                               float *normal_component_to_scale,
                               float *delta_r) {
  LineWalk walk;
  if (!PlanLineWalk(image, line, &walk)) return false;
  const float *const posterior = table.posterior_f;
  const int shift = table.shift, bits = table.bits, bits2 = 2 * table.bits;
  const int n_segments = line.n_segments, scale = line.scale;
  const float minor_start = walk.minor_start, slope = walk.slope;
  // Byte offsets of one step along the major and the minor axis.
  const ptrdiff_t row_step = static_cast<ptrdiff_t>(image.row_step);
  const ptrdiff_t major_stride = walk.u_major ? 3 : row_step;
  const ptrdiff_t minor_stride = walk.u_major ? row_step : 3;
  const unsigned char *major_pixel =
      image.data + (walk.start + walk.first) * major_stride;
  const ptrdiff_t major_step = walk.step * major_stride;
  float position = static_cast<float>(walk.first);
  const float position_step = static_cast<float>(walk.step);
  auto next_posterior = [&]() {
    const int b = static_cast<int>(minor_start + slope * position + 0.5f);
    const unsigned char *pixel = major_pixel + b * minor_stride;
    major_pixel += major_step;
    position += position_step;
    return posterior[((pixel[0] >> shift) << bits2) |
                     ((pixel[1] >> shift) << bits) | (pixel[2] >> shift)];
  };
  for (int s = 0; s < n_segments; ++s) {
    // The products start at the first pixel's posterior: 1 times it is it,
    // exactly, and at scale 1 (most iterations) no multiplication is left.
    const float first = next_posterior();
    float product_f = first, product_b = 1.0f - first;
    for (int j = 1; j < scale; ++j) {
      const float posterior_f = next_posterior();
      product_f *= posterior_f;
      product_b *= 1.0f - posterior_f;
    }
    segments_f[s] = product_f;
    segments_b[s] = product_b;
  }
  FinishLineSegments(walk, line, segments_f, segments_b,
                     normal_component_to_scale, delta_r);
  return true;
}

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODALITY_REGION_KERNELS_H_
