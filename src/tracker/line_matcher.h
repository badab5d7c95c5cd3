// SPDX-License-Identifier: MIT
// LINE-2D template matching (Hinterstoisser et al. 2012) of the templates of
// one class of a cv::linemod::Detector, with the image quantised once and the
// templates matched on several threads.
#pragma once

#if KINETRACK_HAVE_RGBD
#include <opencv2/core.hpp>
#include <opencv2/rgbd/linemod.hpp>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace kinetrack {
namespace internal {

/// One match: the template's corner at pixel (x, y) of the matched image.
struct LineMatch {
  int x = 0, y = 0;
  float similarity = 0.0f;  ///< percent
  int template_id = 0;
  /// OpenCV's order: best first, then by template.
  bool operator<(const LineMatch &other) const {
    return similarity != other.similarity ? similarity > other.similarity
                                          : template_id < other.template_id;
  }
  /// OpenCV's duplicates: the same position and similarity, any template.
  bool operator==(const LineMatch &other) const {
    return x == other.x && y == other.y && similarity == other.similarity;
  }
};

/// Matches the templates of `class_id` in a detector with two pyramid levels
/// and one modality (ColorGradient), as `cv::linemod::Detector::match` does
/// and with the same result: the same matches (position, similarity,
/// template) in the same order, for any number of threads (tested against
/// OpenCV's matcher, which stays the reference).
///
/// Why not OpenCV's own: its matcher quantises the image in every call and
/// matches one template after the other on one thread, with a few small
/// matrices allocated per template and per match refined. Here the response
/// maps are computed once per image, each thread matches a contiguous range
/// of the templates into its own scratch buffers, and the ranges' matches
/// are joined in template order, so that the sort and the pruning of
/// duplicates afterwards see what they see in OpenCV.
class LineMatcher {
 public:
  /// Copies the templates' features; the detector is needed again only for
  /// its modality, which quantises the image.
  LineMatcher(const cv::Ptr<cv::linemod::Detector> &detector,
              const std::string &class_id);

  /// Where templates may match, as a depth image tells: `masks` hold a byte
  /// per coarse lattice cell (coarse_cell_pixels() square, row-major over
  /// the matched image; 0: no match whose template centre lies there).
  /// Template t reads mask `template_mask[t]` (-1: none) at the cell of its
  /// centre, `centres[t]` pixels right of and below its corner.
  struct Gate {
    std::vector<std::vector<uint8_t>> masks;
    std::vector<int> template_mask;
    std::vector<std::pair<float, float>> centres;
  };

  /// The matches of at least `threshold` percent similarity in `image`
  /// (sizes as OpenCV's matcher needs them), best first, duplicates pruned.
  /// `n_threads` >= 1. With a gate, coarse matches it rules out are not
  /// refined (the rest are the same).
  void Match(const cv::Mat &image, float threshold, int n_threads,
             std::vector<LineMatch> *matches, const Gate *gate = nullptr);

  /// Pixels of the matched image per coarse lattice cell (per side).
  int coarse_cell_pixels() const { return 2 * T_coarse_; }

  int n_templates() const { return static_cast<int>(templates_.size()); }

  /// What the last Match did: positions above the threshold at the coarse
  /// level, and of their fine-level windows those summed alone and those
  /// read out of a group's shared sums.
  struct Counts {
    long coarse_matches = 0, windows_alone = 0, windows_shared = 0;
    long gated = 0;  ///< coarse matches a gate ruled out
    Counts &operator+=(const Counts &other) {
      coarse_matches += other.coarse_matches;
      windows_alone += other.windows_alone;
      windows_shared += other.windows_shared;
      gated += other.gated;
      return *this;
    }
  };
  const Counts &last_counts() const { return counts_; }
  /// Bytes of the templates' copies (the per-image buffers not counted).
  size_t bytes() const;

  /// Sums in 16 bits also for templates of at most 63 features (those of
  /// more always are; OpenCV's matcher rejects them), so that a test can
  /// compare that path with OpenCV's.
  void set_wide_sums(bool wide) { wide_sums_ = wide; }

 private:
  // A feature at pixel (x, y) of its level, with orientation `label`: its
  // lattice offset (row-major in the T x T block) and lattice cell.
  struct StoredFeature {
    int16_t x, y;
    uint8_t label, lattice_offset;
    int16_t cell_x, cell_y;
  };
  struct Level {
    int width = 0, height = 0;
    int min_x = 0, max_x = 0, min_y = 0, max_y = 0;  // of the features
    std::vector<StoredFeature> features;
  };
  struct Template {
    Level fine, coarse;  // pyramid levels 0 and 1
  };
  // The response of each of the 8 orientations at every pixel of one pyramid
  // level, laid out as OpenCV's linear memories: for orientation o, the T*T
  // rows of the lattice offsets (row-major), each of (W/T) * (H/T) cells.
  struct Memories {
    int T = 1, width = 0, height = 0;  // level size in pixels
    int cells_per_row = 0, cells = 0;  // W/T, (W/T) * (H/T)
    std::vector<uint8_t> data[8];      // T*T*cells each, zero padded after
    cv::Mat rows, spread;              // the spreading's buffers
    // The responses to `f` with the template's corner at lattice cell
    // (dx, dy), then at the cells that follow.
    const uint8_t *At(const StoredFeature &f, int dx = 0, int dy = 0) const {
      return data[f.label].data() +
             static_cast<size_t>(f.lattice_offset) * cells +
             (f.cell_y + dy) * cells_per_row + f.cell_x + dx;
    }
  };
  struct Scratch {
    // Coarse-level sums of one template at every lattice position, in 8
    // bits (at most 63 features) or 16.
    std::vector<uint8_t> sums;
    std::vector<uint16_t> wide_sums;
    std::vector<int> candidates;  // coarse lattice positions
    std::vector<std::pair<int, int>> corners;  // their windows, fine cells
    std::vector<std::pair<int, int>> results;  // best sum, its index
    std::vector<int> parent, order, group_of;  // GroupNeighbours
    std::vector<uint8_t> box;                  // a group's sums
    Counts counts;
  };
  static void GroupNeighbours(const std::vector<int> &candidates, int width,
                              Scratch *scratch);

  void ComputeMemories(const cv::Mat &quantized, int T, Memories *m) const;
  void MatchRange(int begin, int end, float threshold, const Gate *gate,
                  Scratch *scratch, std::vector<LineMatch> *out) const;

  cv::Ptr<cv::linemod::Modality> modality_;
  int T_fine_ = 4, T_coarse_ = 8;
  bool wide_sums_ = false;
  std::vector<Template> templates_;
  Memories fine_, coarse_;
  std::vector<Scratch> scratch_;
  std::vector<std::vector<LineMatch>> parts_;
  Counts counts_;
};

}  // namespace internal
}  // namespace kinetrack
#endif
