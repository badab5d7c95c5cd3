// SPDX-License-Identifier: MIT
// Foreground and background color histograms of the region modality
// (pixel-wise posteriors). They can be shared by several modalities, e.g.
// the same object seen by two cameras.
#ifndef KINETRACK_MODALITY_COLOR_HISTOGRAMS_H_
#define KINETRACK_MODALITY_COLOR_HISTOGRAMS_H_

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <opencv2/core/matx.hpp>
#include <string>
#include <vector>

namespace kinetrack {

class ColorHistograms {
 public:
  /// M3T's ColorHistograms keys.
  struct Options {
    int n_bins =
        16;  ///< Histogram bins per RGB channel: 2, 4, 8, 16, 32 or 64.
    float learning_rate_f =
        0.2f;  ///< weight of a new frame in the foreground histogram
    float learning_rate_b =
        0.2f;  ///< weight of a new frame in the background histogram
    void Validate() const;
    template <typename Visitor>
    void Visit(Visitor &v) {
      v.Optional("n_bins", &n_bins);
      v.Optional("learning_rate_f", &learning_rate_f);
      v.Optional("learning_rate_b", &learning_rate_b);
    }
  };

  ColorHistograms(std::string name, const Options &options);
  static std::unique_ptr<ColorHistograms> FromMetafile(
      const std::string &name, const std::filesystem::path &path);

  /// Starts collecting the pixels of a new frame.
  void ClearMemory();
  void AddForegroundColor(const cv::Vec3b &color) {
    uint32_t *memory = &memory_[2 * Index(color)];
    if (IsClear(memory)) Touch(memory);
    ++memory[0];
    ++n_memory_f_;
  }
  void AddBackgroundColor(const cv::Vec3b &color) {
    uint32_t *memory = &memory_[2 * Index(color)];
    if (IsClear(memory)) Touch(memory);
    ++memory[1];
    ++n_memory_b_;
  }
  /// Replaces the histograms by the collected pixels (start of tracking).
  void InitializeHistograms();
  /// Blends the collected pixels in with the learning rates (after a frame).
  void UpdateHistograms();

  /// Normalized posteriors P(foreground | color), P(background | color);
  /// 0.5 each for a color seen in neither.
  void GetPosteriors(const cv::Vec3b &color, float *posterior_f,
                     float *posterior_b) const {
    const int index = Index(color);
    *posterior_f = posterior_f_[index];
    *posterior_b = 1.0f - posterior_f_[index];
  }
  /// The posterior table P(foreground | bin) and how a BGR colour maps to
  /// its bin: ((b >> shift) << 2 bits) | ((g >> shift) << bits) |
  /// (r >> shift), for loops that look up many pixels.
  struct PosteriorTable {
    const float *posterior_f;
    int shift, bits;
  };
  PosteriorTable posterior_table() const {
    return {posterior_f_.data(), shift_, bits_};
  }
  /// The histogram values (probability of the bin under each model).
  float ForegroundProbability(const cv::Vec3b &color) const {
    return scale_f_ * histogram_f_[Index(color)];
  }
  float BackgroundProbability(const cv::Vec3b &color) const {
    return scale_b_ * histogram_b_[Index(color)];
  }

  const std::string &name() const { return name_; }
  const Options &options() const { return options_; }
  /// False until InitializeHistograms() ran once.
  bool initialized() const { return initialized_; }

 private:
  int Index(const cv::Vec3b &color) const {
    return ((color[0] >> shift_) << (2 * bits_)) |
           ((color[1] >> shift_) << bits_) | (color[2] >> shift_);
  }
  /// Whether a bin's pair of counts is still 0 this frame (one load).
  static bool IsClear(const uint32_t *memory) {
    uint64_t pair;
    std::memcpy(&pair, memory, sizeof(pair));
    return pair == 0;
  }
  /// Remembers a bin a frame touches for the first time.
  void Touch(const uint32_t *memory) {
    touched_.push_back(static_cast<int>((memory - memory_.data()) / 2));
  }
  /// Blends the memories in at these rates, updates the posteriors and
  /// clears the memories.
  void Blend(float learning_rate_f, float learning_rate_b);

  std::string name_;
  Options options_;
  int bits_ = 4, shift_ = 4, n_bins_cubed_ = 4096;
  /// This frame's pixel counts, foreground and background of each bin side
  /// by side (one load for both), and the posterior table.
  std::vector<uint32_t> memory_;
  std::vector<float> posterior_f_;
  /// The histograms up to a factor: a bin's probability is scale_f_ *
  /// histogram_f_[bin] (and _b). Decaying every bin by (1 - learning rate)
  /// is a change of the factor, so that a frame updates only the bins its
  /// pixels touched (touched_), not all n_bins^3; where the two factors
  /// keep their ratio, so do the posteriors of the bins not touched.
  std::vector<float> histogram_f_, histogram_b_;
  float scale_f_ = 1.0f, scale_b_ = 1.0f;
  std::vector<int> touched_;  ///< bins with memory, each once
  /// Pixels in each memory (the sum of its bins); 0: the memory is clear.
  size_t n_memory_f_ = 0, n_memory_b_ = 0;
  bool initialized_ = false;
};

}  // namespace kinetrack

#endif  // KINETRACK_MODALITY_COLOR_HISTOGRAMS_H_
