// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/color_histograms.h>

#include <algorithm>
#include <cmath>

namespace kinetrack {

void ColorHistograms::Options::Validate() const {
  if (n_bins != 2 && n_bins != 4 && n_bins != 8 && n_bins != 16 &&
      n_bins != 32 && n_bins != 64)
    throw Error("must be 2, 4, 8, 16, 32 or 64, got " + std::to_string(n_bins),
                {}, "n_bins");
  if (!(learning_rate_f >= 0.0f && learning_rate_f <= 1.0f))
    throw Error("must be in [0, 1], got " + std::to_string(learning_rate_f), {},
                "learning_rate_f");
  if (!(learning_rate_b >= 0.0f && learning_rate_b <= 1.0f))
    throw Error("must be in [0, 1], got " + std::to_string(learning_rate_b), {},
                "learning_rate_b");
}

ColorHistograms::ColorHistograms(std::string name, const Options &options)
    : name_(std::move(name)), options_(options) {
  options_.Validate();
  bits_ = static_cast<int>(std::lround(std::log2(options_.n_bins)));
  shift_ = 8 - bits_;
  n_bins_cubed_ = options_.n_bins * options_.n_bins * options_.n_bins;
  memory_.assign(2 * static_cast<size_t>(n_bins_cubed_), 0);
  touched_.reserve(n_bins_cubed_);  // never grows while tracking
  histogram_f_.assign(n_bins_cubed_, 1.0f / n_bins_cubed_);
  histogram_b_.assign(n_bins_cubed_, 1.0f / n_bins_cubed_);
  posterior_f_.assign(n_bins_cubed_, 0.5f);
}

std::unique_ptr<ColorHistograms> ColorHistograms::FromMetafile(
    const std::string &name, const std::filesystem::path &path) {
  return std::make_unique<ColorHistograms>(
      name, ReadOptionsFromMetafile<Options>(path, name));
}

void ColorHistograms::ClearMemory() {
  for (int index : touched_) memory_[2 * index] = memory_[2 * index + 1] = 0;
  touched_.clear();
  n_memory_f_ = n_memory_b_ = 0;
}

namespace {
// Below this a factor is folded into its histogram (about every 200
// frames at a learning rate of 0.2), far from float's smallest normal.
constexpr float kSmallestScale = 1e-20f;
}  // namespace

void ColorHistograms::Blend(float learning_rate_f, float learning_rate_b) {
  const size_t n = static_cast<size_t>(n_bins_cubed_);
  bool full_posteriors = false;
  // One side: a memory that saw nothing keeps its histogram or, at a
  // learning rate of 1, makes it uniform; a learning rate of 1 replaces the
  // histogram by the memory; otherwise the factor decays and the touched
  // bins gain the memory's share. The pixel count is the memory's sum.
  auto side = [&](float learning_rate, size_t n_pixels, int offset,
                  std::vector<float> *histogram, float *scale) {
    const uint32_t *memory = memory_.data() + offset;  // stride 2
    if (n_pixels == 0) {
      if (learning_rate == 1.0f) {
        std::fill(histogram->begin(), histogram->end(), 1.0f / n_bins_cubed_);
        *scale = 1.0f;
        full_posteriors = true;
      }
      return;
    }
    const float add = learning_rate / static_cast<float>(n_pixels);
    if (learning_rate == 1.0f) {
      for (size_t i = 0; i < n; ++i)
        (*histogram)[i] = add * static_cast<float>(memory[2 * i]);
      *scale = 1.0f;
      full_posteriors = true;
      return;
    }
    *scale *= 1.0f - learning_rate;
    const float gain = add / *scale;
    for (int index : touched_)
      (*histogram)[index] += gain * static_cast<float>(memory[2 * index]);
  };
  const float ratio = scale_f_ / scale_b_;
  side(learning_rate_f, n_memory_f_, 0, &histogram_f_, &scale_f_);
  side(learning_rate_b, n_memory_b_, 1, &histogram_b_, &scale_b_);
  if (scale_f_ < kSmallestScale || scale_b_ < kSmallestScale) {
    for (size_t i = 0; i < n; ++i) {
      histogram_f_[i] *= scale_f_;
      histogram_b_[i] *= scale_b_;
    }
    scale_f_ = scale_b_ = 1.0f;
    full_posteriors = true;
  }
  const float scale_f = scale_f_, scale_b = scale_b_;
  auto posterior = [&](size_t i) {
    const float f = scale_f * histogram_f_[i];
    const float sum = f + scale_b * histogram_b_[i];
    posterior_f_[i] = sum > 0.0f ? f / sum : 0.5f;
  };
  if (full_posteriors || scale_f_ / scale_b_ != ratio) {
    for (size_t i = 0; i < n; ++i) posterior(i);
  } else {
    for (int index : touched_) posterior(static_cast<size_t>(index));
  }
  ClearMemory();
}

void ColorHistograms::InitializeHistograms() {
  Blend(1.0f, 1.0f);
  initialized_ = true;
}

void ColorHistograms::UpdateHistograms() {
  Blend(options_.learning_rate_f, options_.learning_rate_b);
}

}  // namespace kinetrack
