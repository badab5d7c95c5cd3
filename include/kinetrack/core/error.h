// SPDX-License-Identifier: MIT
// The one exception type for bad user input (configs, files, images).
//
// Error tiers (see docs/conventions.md):
//  1. Programming bugs: KINETRACK_CHECK aborts with a message.
//  2. Bad configuration, files or input: throw kinetrack::Error, which names
//     the file, the key (or line) and what was expected.
//  3. Numerical failure in a tracking step: reported in a per-step summary.
#ifndef KINETRACK_CORE_ERROR_H_
#define KINETRACK_CORE_ERROR_H_

#include <filesystem>
#include <stdexcept>
#include <string>

namespace kinetrack {

class Error : public std::runtime_error {
 public:
  /// `reason` says what is wrong and, where it helps, what was expected.
  explicit Error(std::string reason, std::filesystem::path file = {},
                 std::string key = {});

  const std::string &reason() const { return reason_; }
  const std::filesystem::path &file() const { return file_; }
  const std::string &key() const { return key_; }

  /// The same error, with the file set if it had none (used when a validation
  /// error thrown by an Options struct passes through a metafile reader).
  Error WithFile(const std::filesystem::path &file) const;
  /// The same error, with `context` prepended to the reason.
  Error WithContext(const std::string &context) const;

 private:
  static std::string Format(const std::string &reason,
                            const std::filesystem::path &file,
                            const std::string &key);
  std::string reason_;
  std::filesystem::path file_;
  std::string key_;
};

namespace internal {
[[noreturn]] void CheckFailed(const char *condition, const char *file, int line,
                              const std::string &message);
}  // namespace internal

}  // namespace kinetrack

/// Aborts on a violated internal invariant (a bug in kinetrack or in the
/// calling code), never used for bad user input.
#define KINETRACK_CHECK(condition, message)                              \
  do {                                                                   \
    if (!(condition))                                                    \
      ::kinetrack::internal::CheckFailed(#condition, __FILE__, __LINE__, \
                                         (message));                     \
  } while (false)

#endif  // KINETRACK_CORE_ERROR_H_
