// SPDX-License-Identifier: MIT
// Small string helpers used for error messages.
#ifndef KINETRACK_CORE_TEXT_H_
#define KINETRACK_CORE_TEXT_H_

#include <string>
#include <vector>

namespace kinetrack {

/// Levenshtein distance between a and b.
int EditDistance(const std::string &a, const std::string &b);

/// The candidate closest to `word` if it is close enough to be a plausible
/// misspelling, otherwise an empty string.
std::string NearestWord(const std::string &word,
                        const std::vector<std::string> &candidates);

/// " (did you mean 'x'?)" or "" when nothing is close.
std::string DidYouMean(const std::string &word,
                       const std::vector<std::string> &candidates);

/// "a, b, c"
std::string Join(const std::vector<std::string> &words,
                 const std::string &separator = ", ");

}  // namespace kinetrack

#endif  // KINETRACK_CORE_TEXT_H_
