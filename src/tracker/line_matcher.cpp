// SPDX-License-Identifier: MIT
// LINE-2D matching with one quantisation per image and the templates split
// over threads; see line_matcher.h.
//
// The steps, per pyramid level (T: the spreading step, 4 at level 0 and 8 at
// level 1):
//  1. the modality quantises the gradient orientations (one bit of 8 per
//     pixel, OpenCV's ColorGradient);
//  2. each pixel's bits are spread over the T x T pixels above and left of
//     it (a feature at a pixel then finds an orientation anywhere in the
//     T x T block below and right of it);
//  3. for each of the 8 orientations, a response per pixel: 4 minus the
//     smallest circular distance, in bins of 22.5 deg, from that orientation
//     to a bit of the spread byte (4 for the same orientation, 0 at 90 deg;
//     0 without bits);
//  4. the responses are stored as linear memories, one row per lattice
//     offset, so that a feature's responses at every template position of
//     the T-lattice are consecutive bytes.
// The coarse level scores every template at every lattice position; each
// position above the threshold is refined at the fine level in a window of
// 16 x 16 lattice positions about it, and kept if it is still above.
#include "line_matcher.h"

#if KINETRACK_HAVE_RGBD
#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace kinetrack {
namespace internal {
namespace {

constexpr int kOrientations = 8;
constexpr int kWindow = 16;  // fine-level window, lattice positions per side

// The response of orientation `o` to spread byte `bits`.
struct ResponseTable {
  uint8_t value[kOrientations][256];
  ResponseTable() {
    for (int o = 0; o < kOrientations; ++o)
      for (int bits = 0; bits < 256; ++bits) {
        int best = 0;
        for (int b = 0; b < kOrientations; ++b) {
          if (!(bits & (1 << b))) continue;
          const int d = std::abs(o - b);
          best = std::max(best, 4 - std::min(d, kOrientations - d));
        }
        value[o][bits] = static_cast<uint8_t>(best);
      }
  }
};
const ResponseTable &Responses() {
  static const ResponseTable table;
  return table;
}

// dst[j] += src[j] for j < n (n rounded up to 16: both have room).
inline void AddBytes(const uint8_t *src, uint8_t *dst, int n) {
  int j = 0;
#if defined(__SSE2__)
  for (; j < n; j += 16) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i *>(src + j));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i *>(dst + j));
    _mm_storeu_si128(reinterpret_cast<__m128i *>(dst + j), _mm_add_epi8(a, b));
  }
#else
  for (; j < n; ++j) dst[j] = static_cast<uint8_t>(dst[j] + src[j]);
#endif
}

// The first index j < n, from `begin`, with values[j] > threshold; n if none.
inline int NextAbove(const uint8_t *values, int begin, int n, int threshold) {
  int j = begin;
#if defined(__SSE2__)
  // values > threshold  <=>  max(values, threshold + 1) == values
  const __m128i limit = _mm_set1_epi8(static_cast<char>(threshold + 1));
  while (j < n && (j & 15)) {
    if (values[j] > threshold) return j;
    ++j;
  }
  for (; j + 16 <= n; j += 16) {
    const __m128i v =
        _mm_loadu_si128(reinterpret_cast<const __m128i *>(values + j));
    const int mask =
        _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, limit), v));
    if (mask) return j + __builtin_ctz(static_cast<unsigned>(mask));
  }
#endif
  for (; j < n; ++j)
    if (values[j] > threshold) return j;
  return n;
}

}  // namespace

LineMatcher::LineMatcher(const cv::Ptr<cv::linemod::Detector> &detector,
                         const std::string &class_id)
    : modality_(detector->getModalities().at(0)) {
  CV_Assert(detector->getModalities().size() == 1 &&
            detector->pyramidLevels() == 2);
  T_fine_ = detector->getT(0);
  T_coarse_ = detector->getT(1);
  CV_Assert(T_fine_ >= 1 && T_fine_ <= 16 && T_coarse_ >= 1 && T_coarse_ <= 16);
  const int n = detector->numTemplates(class_id);
  templates_.resize(n);
  for (int id = 0; id < n; ++id) {
    const std::vector<cv::linemod::Template> &levels =
        detector->getTemplates(class_id, id);
    CV_Assert(levels.size() == 2);
    Level *targets[2] = {&templates_[id].fine, &templates_[id].coarse};
    for (int l = 0; l < 2; ++l) {
      targets[l]->width = levels[l].width;
      targets[l]->height = levels[l].height;
      const int T = l == 0 ? T_fine_ : T_coarse_;
      for (const cv::linemod::Feature &f : levels[l].features) {
        CV_Assert(f.x >= 0 && f.x < 32768 && f.y >= 0 && f.y < 32768 &&
                  f.label >= 0 && f.label < kOrientations);
        StoredFeature stored;
        stored.x = static_cast<int16_t>(f.x);
        stored.y = static_cast<int16_t>(f.y);
        stored.label = static_cast<uint8_t>(f.label);
        stored.lattice_offset = static_cast<uint8_t>((f.y % T) * T + f.x % T);
        stored.cell_x = static_cast<int16_t>(f.x / T);
        stored.cell_y = static_cast<int16_t>(f.y / T);
        targets[l]->features.push_back(stored);
      }
      Level &level = *targets[l];
      if (!level.features.empty()) {
        level.min_x = level.max_x = level.features[0].x;
        level.min_y = level.max_y = level.features[0].y;
      }
      for (const StoredFeature &f : level.features) {
        level.min_x = std::min<int>(level.min_x, f.x);
        level.max_x = std::max<int>(level.max_x, f.x);
        level.min_y = std::min<int>(level.min_y, f.y);
        level.max_y = std::max<int>(level.max_y, f.y);
      }
    }
  }
}

size_t LineMatcher::bytes() const {
  size_t n = templates_.size() * sizeof(Template);
  for (const Template &t : templates_)
    n += (t.fine.features.size() + t.coarse.features.size()) *
         sizeof(StoredFeature);
  return n;
}


void LineMatcher::ComputeMemories(const cv::Mat &quantized, int T,
                                  Memories *m) const {
  const int width = quantized.cols, height = quantized.rows;
  m->T = T;
  m->width = width;
  m->height = height;
  m->cells_per_row = width / T;
  m->cells = m->cells_per_row * (height / T);
  // Spread: OR over the T x T block below and right, in two passes.
  cv::Mat &rows = m->rows, &spread = m->spread;
  rows.create(height, width, CV_8U);
  spread.create(height, width, CV_8U);
  for (int v = 0; v < height; ++v) {
    const uint8_t *in = quantized.ptr<uint8_t>(v);
    uint8_t *out = rows.ptr<uint8_t>(v);
    for (int u = 0; u < width; ++u) {
      uint8_t bits = 0;
      for (int c = 0; c < T && u + c < width; ++c) bits |= in[u + c];
      out[u] = bits;
    }
  }
  for (int v = 0; v < height; ++v) {
    uint8_t *out = spread.ptr<uint8_t>(v);
    std::memcpy(out, rows.ptr<uint8_t>(v), width);
    for (int r = 1; r < T && v + r < height; ++r) {
      const uint8_t *in = rows.ptr<uint8_t>(v + r);
      for (int u = 0; u < width; ++u) out[u] |= in[u];
    }
  }
  // Responses into the linear memories. Padding after the last row: a
  // fine-level window reads up to 16 rows of cells past a feature's cell.
  const size_t size = static_cast<size_t>(T) * T * m->cells;
  const size_t padding = static_cast<size_t>(kWindow + 1) * m->cells_per_row +
                         2 * kWindow;
  const ResponseTable &table = Responses();
  for (int o = 0; o < kOrientations; ++o) {
    std::vector<uint8_t> &memory = m->data[o];
    memory.assign(size + padding, 0);
    const uint8_t *response = table.value[o];
    const int lattice_rows = height / T;
    for (int r = 0; r < T; ++r)
      for (int c = 0; c < T; ++c) {
        uint8_t *out = memory.data() + static_cast<size_t>(r * T + c) * m->cells;
        for (int k = 0; k < lattice_rows; ++k) {
          const uint8_t *in = spread.ptr<uint8_t>(k * T + r);
          for (int u = c, i = 0; i < m->cells_per_row; u += T, ++i)
            *out++ = response[in[u]];
        }
      }
  }
}

namespace {

// The sums over the features of `box_height` rows of `stride` (a multiple
// of 16) lattice cells from each feature's memory, into `box`.
inline void SumBox(const uint8_t *const *feature_memories, int n,
                   int cells_per_row, int stride, int box_height,
                   uint8_t *box) {
  for (int row = 0; row < box_height; ++row) {
    for (int column = 0; column < stride; column += 16) {
      const size_t offset =
          static_cast<size_t>(row) * cells_per_row + column;
      uint8_t *out = box + static_cast<size_t>(row) * stride + column;
#if defined(__SSE2__)
      __m128i a = _mm_setzero_si128(), b = _mm_setzero_si128();
      int i = 0;
      for (; i + 1 < n; i += 2) {
        a = _mm_add_epi8(a, _mm_loadu_si128(reinterpret_cast<const __m128i *>(
                                feature_memories[i] + offset)));
        b = _mm_add_epi8(b, _mm_loadu_si128(reinterpret_cast<const __m128i *>(
                                feature_memories[i + 1] + offset)));
      }
      if (i < n)
        a = _mm_add_epi8(a, _mm_loadu_si128(reinterpret_cast<const __m128i *>(
                                feature_memories[i] + offset)));
      _mm_storeu_si128(reinterpret_cast<__m128i *>(out), _mm_add_epi8(a, b));
#else
      for (int k = 0; k < 16; ++k) {
        uint8_t sum = 0;
        for (int i = 0; i < n; ++i)
          sum = static_cast<uint8_t>(sum + feature_memories[i][offset + k]);
        out[k] = sum;
      }
#endif
    }
  }
}

// The largest sum of a 16 x 16 block of sums (rows `stride` apart) and its
// first position in row-major order (-1 where every sum is 0).
inline void BestInBlock(const uint8_t *block, int stride, int *best,
                        int *best_index) {
  *best = 0;
  *best_index = -1;
#if defined(__SSE2__)
  __m128i largest = _mm_setzero_si128();
  for (int row = 0; row < kWindow; ++row)
    largest = _mm_max_epu8(
        largest, _mm_loadu_si128(reinterpret_cast<const __m128i *>(
                     block + static_cast<size_t>(row) * stride)));
  largest = _mm_max_epu8(largest, _mm_srli_si128(largest, 8));
  largest = _mm_max_epu8(largest, _mm_srli_si128(largest, 4));
  largest = _mm_max_epu8(largest, _mm_srli_si128(largest, 2));
  largest = _mm_max_epu8(largest, _mm_srli_si128(largest, 1));
  const int value = _mm_cvtsi128_si32(largest) & 0xff;
  if (value == 0) return;
  const __m128i target = _mm_set1_epi8(static_cast<char>(value));
  for (int row = 0; row < kWindow; ++row) {
    const int mask = _mm_movemask_epi8(
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i *>(
                           block + static_cast<size_t>(row) * stride)),
                       target));
    if (mask) {
      *best = value;
      *best_index =
          row * kWindow + __builtin_ctz(static_cast<unsigned>(mask));
      return;
    }
  }
#else
  for (int row = 0; row < kWindow; ++row)
    for (int col = 0; col < kWindow; ++col)
      if (block[row * stride + col] > *best) {
        *best = block[row * stride + col];
        *best_index = row * kWindow + col;
      }
#endif
}

}  // namespace

// Groups the coarse matches (lattice positions `candidates`, ascending) that
// touch (8-neighbours on a lattice `width` cells wide): scratch->order lists
// the matches group by group, scratch->group_of[k] the group of order[k].
void LineMatcher::GroupNeighbours(const std::vector<int> &candidates,
                                  int width, Scratch *scratch) {
  const size_t n = candidates.size();
  std::vector<int> &parent = scratch->parent;
  parent.resize(n);
  for (size_t m = 0; m < n; ++m) parent[m] = static_cast<int>(m);
  auto root = [&](int m) {
    while (parent[m] != m) m = parent[m] = parent[parent[m]];
    return m;
  };
  // Earlier neighbours of each match: left, and the three above; found by
  // a merge walk over the sorted positions.
  size_t above = 0;
  for (size_t m = 0; m < n; ++m) {
    const int j = candidates[m];
    const int column = j % width;
    if (m > 0 && candidates[m - 1] == j - 1 && column > 0)
      parent[root(static_cast<int>(m))] = root(static_cast<int>(m - 1));
    const int first = j - width - 1;
    while (above < m && candidates[above] < first) ++above;
    for (size_t k = above; k < m && candidates[k] <= j - width + 1; ++k) {
      const int dc = candidates[k] % width - column;
      if (dc >= -1 && dc <= 1)
        parent[root(static_cast<int>(m))] = root(static_cast<int>(k));
    }
  }
  std::vector<int> &order = scratch->order;
  std::vector<int> &group_of = scratch->group_of;
  order.resize(n);
  group_of.resize(n);
  for (size_t m = 0; m < n; ++m) order[m] = static_cast<int>(m);
  for (size_t m = 0; m < n; ++m) parent[m] = root(static_cast<int>(m));
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return parent[a] < parent[b]; });
  for (size_t k = 0; k < n; ++k) group_of[k] = parent[order[k]];
}

void LineMatcher::MatchRange(int begin, int end, float threshold,
                             const Gate *gate, Scratch *scratch,
                             std::vector<LineMatch> *out) const {
  const Memories &coarse = coarse_, &fine = fine_;
  const int W = coarse.cells_per_row, H = coarse.height / coarse.T;
  std::vector<uint8_t> &similarity = scratch->sums;
  similarity.resize(static_cast<size_t>(W) * H + 32);
  std::vector<uint16_t> &wide = scratch->wide_sums;
  std::vector<int> &candidates = scratch->candidates;
  scratch->counts = Counts{};
  std::vector<std::pair<int, int>> &corners = scratch->corners;
  std::vector<std::pair<int, int>> &results = scratch->results;
  const uint8_t *feature_memories[64];
  uint8_t window[kWindow * kWindow];
  uint16_t window_wide[kWindow * kWindow];
  const int border = 8 * fine.T;
  const int coarse_offset = coarse.T / 2 + (coarse.T % 2 - 1);
  const int fine_offset = fine.T / 2 + (fine.T % 2 - 1);
  const int W_fine = fine.cells_per_row;
  for (int id = begin; id < end; ++id) {
    const Template &t = templates_[id];
    // Coarse level: every lattice position (index j = row * W + column).
    // Positions past the last one whose template fits stay unscored, and
    // those whose template wraps past the right border are scored, as in
    // OpenCV.
    candidates.clear();
    const int n_features = static_cast<int>(t.coarse.features.size());
    // The template's size in lattice cells, rounded up.
    const int span_x = W - ((t.coarse.width - 1) / coarse.T + 1);
    const int span_y = H - ((t.coarse.height - 1) / coarse.T + 1);
    const int positions = span_y * W + span_x + 1;
    const int raw_threshold = static_cast<int>(
        2 * n_features + (threshold / 100.f) * (2 * n_features) + 0.5f);
    if (positions > 0 && n_features > 0) {
      auto inside = [&](const StoredFeature &f) {
        return f.x < coarse.width && f.y < coarse.height;
      };
      if (n_features < 64 && !wide_sums_) {
        std::fill_n(similarity.data(), positions + 16, uint8_t{0});
        for (const StoredFeature &f : t.coarse.features)
          if (inside(f)) AddBytes(coarse.At(f), similarity.data(), positions);
        for (int j = NextAbove(similarity.data(), 0, positions, raw_threshold);
             j < positions;
             j = NextAbove(similarity.data(), j + 1, positions, raw_threshold))
          candidates.push_back(j);
      } else {
        wide.assign(positions, 0);
        for (const StoredFeature &f : t.coarse.features) {
          if (!inside(f)) continue;
          const uint8_t *memory = coarse.At(f);
          for (int j = 0; j < positions; ++j) wide[j] += memory[j];
        }
        for (int j = 0; j < positions; ++j)
          if (wide[j] > raw_threshold) candidates.push_back(j);
      }
    }
    // The gate: coarse matches whose template centre falls on a cell that
    // its mask rules out.
    if (gate && gate->template_mask[id] >= 0 && !candidates.empty()) {
      const std::vector<uint8_t> &mask = gate->masks[gate->template_mask[id]];
      const auto [centre_x, centre_y] = gate->centres[id];
      const float cell = static_cast<float>(coarse_cell_pixels());
      size_t kept = 0;
      for (const int j : candidates) {
        // The corner's pixel as the fine level starts from it.
        const int corner_x = ((j % W) * coarse.T + coarse_offset) * 2 + 1;
        const int corner_y = ((j / W) * coarse.T + coarse_offset) * 2 + 1;
        const int column =
            static_cast<int>(std::floor((corner_x + centre_x) / cell));
        const int row =
            static_cast<int>(std::floor((corner_y + centre_y) / cell));
        if (column >= 0 && row >= 0 && column < W && row < H &&
            !mask[static_cast<size_t>(row) * W + column]) {
          ++scratch->counts.gated;
          continue;
        }
        candidates[kept++] = j;
      }
      candidates.resize(kept);
    }
    // Fine level: each coarse match in a window of 16 x 16 lattice cells
    // about its position.
    const int fine_features = static_cast<int>(t.fine.features.size());
    const int max_x = fine.width - t.fine.width - border;
    const int max_y = fine.height - t.fine.height - border;
    const size_t n_candidates = candidates.size();
    scratch->counts.coarse_matches += static_cast<long>(n_candidates);
    corners.resize(n_candidates);
    results.resize(n_candidates);
    bool all_inside = true;  // every feature inside the image for every window
    for (size_t m = 0; m < n_candidates; ++m) {
      const int j = candidates[m];
      const int coarse_x = (j % W) * coarse.T + coarse_offset;
      const int coarse_y = (j / W) * coarse.T + coarse_offset;
      const int x = std::min(std::max(coarse_x * 2 + 1, border), max_x);
      const int y = std::min(std::max(coarse_y * 2 + 1, border), max_y);
      // The window's corner in cells; in pixels a multiple of T.
      corners[m] = {x / fine.T - 8, y / fine.T - 8};
      const int offset_x = corners[m].first * fine.T,
                offset_y = corners[m].second * fine.T;
      all_inside &= offset_x + t.fine.min_x >= 0 &&
                    offset_x + t.fine.max_x < fine.width &&
                    offset_y + t.fine.min_y >= 0 &&
                    offset_y + t.fine.max_y < fine.height;
    }
    const bool narrow = fine_features < 64 && !wide_sums_;
    // One window summed alone: its largest sum and that sum's index.
    auto window_alone = [&](size_t m) {
      const int cell_x = corners[m].first, cell_y = corners[m].second;
      const int offset_x = cell_x * fine.T, offset_y = cell_y * fine.T;
      int n = 0;
      for (const StoredFeature &f : t.fine.features) {
        const int fx = f.x + offset_x, fy = f.y + offset_y;
        if (fx < 0 || fy < 0 || fx >= fine.width || fy >= fine.height) continue;
        feature_memories[n++] = fine.At(f, cell_x, cell_y);
      }
      std::pair<int, int> best = {0, -1};
      if (narrow) {
        SumBox(feature_memories, n, W_fine, kWindow, kWindow, window);
        BestInBlock(window, kWindow, &best.first, &best.second);
        return best;
      }
      std::fill_n(window_wide, kWindow * kWindow, uint16_t{0});
      for (int i = 0; i < n; ++i)
        for (int row = 0; row < kWindow; ++row)
          for (int col = 0; col < kWindow; ++col)
            window_wide[row * kWindow + col] +=
                feature_memories[i][row * W_fine + col];
      for (int i = 0; i < kWindow * kWindow; ++i)
        if (window_wide[i] > best.first) best = {window_wide[i], i};
      return best;
    };
    if (narrow && all_inside && n_candidates > 1) {
      // Neighbouring coarse matches have overlapping windows: each group of
      // touching ones (8-neighbours on the coarse lattice) sums its
      // windows' bounding box once where that is less work, and each window
      // is read out of it; the sums are the same numbers.
      GroupNeighbours(candidates, W, scratch);
      for (size_t begin = 0; begin < n_candidates;) {
        // Members of a group are consecutive in scratch->order.
        size_t end = begin + 1;
        while (end < n_candidates &&
               scratch->group_of[end] == scratch->group_of[begin])
          ++end;
        int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);
        for (size_t k = begin; k < end; ++k) {
          const auto &c = corners[scratch->order[k]];
          x0 = std::min(x0, c.first);
          y0 = std::min(y0, c.second);
          x1 = std::max(x1, c.first + kWindow);
          y1 = std::max(y1, c.second + kWindow);
        }
        // Rows rounded up to 16 sums.
        const int stride = (x1 - x0 + 15) / 16 * 16, box_height = y1 - y0;
        const long n_windows = static_cast<long>(end - begin);
        const bool shared = static_cast<long>(stride) * box_height <
                            n_windows * kWindow * kWindow;
        (shared ? scratch->counts.windows_shared
                : scratch->counts.windows_alone) += n_windows;
        if (shared) {
          std::vector<uint8_t> &box = scratch->box;
          box.resize(static_cast<size_t>(stride) * box_height);
          int n = 0;
          for (const StoredFeature &f : t.fine.features)
            feature_memories[n++] = fine.At(f, x0, y0);
          SumBox(feature_memories, n, W_fine, stride, box_height, box.data());
        }
        for (size_t k = begin; k < end; ++k) {
          const size_t m = scratch->order[k];
          const auto &c = corners[m];
          if (shared)
            BestInBlock(scratch->box.data() +
                            static_cast<size_t>(c.second - y0) * stride +
                            (c.first - x0),
                        stride, &results[m].first, &results[m].second);
          else
            results[m] = window_alone(m);
        }
        begin = end;
      }
    } else {
      scratch->counts.windows_alone += static_cast<long>(n_candidates);
      for (size_t m = 0; m < n_candidates; ++m) results[m] = window_alone(m);
    }
    for (size_t m = 0; m < n_candidates; ++m) {
      const int best = results[m].first, best_index = results[m].second;
      // best_index -1 (nothing scored) gives row and column -1, as in OpenCV.
      const int best_r = best_index < 0 ? -1 : best_index / kWindow;
      const int best_c = best_index < 0 ? -1 : best_index % kWindow;
      const float score = (best * 100.f) / (4 * fine_features);
      if (score < threshold) continue;
      out->push_back({(corners[m].first + best_c) * fine.T + fine_offset,
                      (corners[m].second + best_r) * fine.T + fine_offset,
                      score, id});
    }
  }
}

void LineMatcher::Match(const cv::Mat &image, float threshold, int n_threads,
                        std::vector<LineMatch> *matches, const Gate *gate) {
  matches->clear();
  const cv::Ptr<cv::linemod::QuantizedPyramid> pyramid =
      modality_->process(image, cv::Mat());
  cv::Mat quantized;
  pyramid->quantize(quantized);
  ComputeMemories(quantized, T_fine_, &fine_);
  pyramid->pyrDown();
  pyramid->quantize(quantized);
  ComputeMemories(quantized, T_coarse_, &coarse_);

  const int n = static_cast<int>(templates_.size());
  n_threads = std::max(1, std::min(n_threads, n));
  scratch_.resize(n_threads);
  parts_.resize(n_threads);
  auto range = [&](int part) {
    return std::make_pair(static_cast<int>(static_cast<long>(n) * part / n_threads),
                          static_cast<int>(static_cast<long>(n) * (part + 1) /
                                           n_threads));
  };
  std::vector<std::thread> threads;
  for (int part = 1; part < n_threads; ++part)
    threads.emplace_back([&, part] {
      parts_[part].clear();
      const auto [begin, end] = range(part);
      MatchRange(begin, end, threshold, gate, &scratch_[part], &parts_[part]);
    });
  {
    parts_[0].clear();
    const auto [begin, end] = range(0);
    MatchRange(begin, end, threshold, gate, &scratch_[0], &parts_[0]);
  }
  for (std::thread &thread : threads) thread.join();
  counts_ = Counts{};
  for (const Scratch &scratch : scratch_) counts_ += scratch.counts;
  for (const std::vector<LineMatch> &part : parts_)
    matches->insert(matches->end(), part.begin(), part.end());
  // As OpenCV: best first, then the duplicates that the refinement brought
  // to the same position and similarity (template ignored) pruned.
  std::sort(matches->begin(), matches->end());
  matches->erase(std::unique(matches->begin(), matches->end()),
                 matches->end());
}

}  // namespace internal
}  // namespace kinetrack
#endif
