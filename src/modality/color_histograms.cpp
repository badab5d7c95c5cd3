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
  memory_f_.assign(n_bins_cubed_, 0.0f);
  memory_b_.assign(n_bins_cubed_, 0.0f);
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
  std::fill(memory_f_.begin(), memory_f_.end(), 0.0f);
  std::fill(memory_b_.begin(), memory_b_.end(), 0.0f);
}

void ColorHistograms::Blend(float learning_rate,
                            const std::vector<float> &memory,
                            std::vector<float> *histogram) {
  float sum = 0.0f;
  for (float value : memory) sum += value;
  if (sum == 0.0f) {
    if (learning_rate == 1.0f)
      std::fill(histogram->begin(), histogram->end(), 1.0f / n_bins_cubed_);
    return;  // nothing seen: keep the old histogram
  }
  const float keep = 1.0f - learning_rate, add = learning_rate / sum;
  for (int i = 0; i < n_bins_cubed_; ++i)
    (*histogram)[i] = keep * (*histogram)[i] + add * memory[i];
}

void ColorHistograms::UpdatePosteriors() {
  for (int i = 0; i < n_bins_cubed_; ++i) {
    const float sum = histogram_f_[i] + histogram_b_[i];
    posterior_f_[i] = sum > 0.0f ? histogram_f_[i] / sum : 0.5f;
  }
}

void ColorHistograms::InitializeHistograms() {
  Blend(1.0f, memory_f_, &histogram_f_);
  Blend(1.0f, memory_b_, &histogram_b_);
  UpdatePosteriors();
  ClearMemory();
  initialized_ = true;
}

void ColorHistograms::UpdateHistograms() {
  Blend(options_.learning_rate_f, memory_f_, &histogram_f_);
  Blend(options_.learning_rate_b, memory_b_, &histogram_b_);
  UpdatePosteriors();
  ClearMemory();
}

}  // namespace kinetrack
