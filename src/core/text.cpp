// SPDX-License-Identifier: MIT
#include <kinetrack/core/text.h>

#include <algorithm>
#include <cctype>

namespace kinetrack {

int EditDistance(const std::string &a, const std::string &b) {
  std::vector<int> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int substitution = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      current[j] =
          std::min({previous[j] + 1, current[j - 1] + 1, substitution});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

std::string NearestWord(const std::string &word,
                        const std::vector<std::string> &candidates) {
  auto lower = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    return s;
  };
  const std::string word_lower = lower(word);
  std::string best;
  int best_distance = 1 << 30;
  for (const auto &candidate : candidates) {
    const int distance = EditDistance(word_lower, lower(candidate));
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  // Plausible misspelling: at most a third of the letters differ.
  const int limit = std::max<int>(2, static_cast<int>(word.size()) / 3);
  return best_distance <= limit ? best : std::string();
}

std::string DidYouMean(const std::string &word,
                       const std::vector<std::string> &candidates) {
  const std::string nearest = NearestWord(word, candidates);
  return nearest.empty() ? std::string() : " (did you mean '" + nearest + "'?)";
}

std::string Join(const std::vector<std::string> &words,
                 const std::string &separator) {
  std::string out;
  for (size_t i = 0; i < words.size(); ++i) {
    if (i) out += separator;
    out += words[i];
  }
  return out;
}

}  // namespace kinetrack
