// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>

#include <cstdlib>
#include <sstream>

namespace kinetrack {

Error::Error(std::string reason, std::filesystem::path file, std::string key)
    : std::runtime_error(Format(reason, file, key)),
      reason_(std::move(reason)),
      file_(std::move(file)),
      key_(std::move(key)) {}

Error Error::WithFile(const std::filesystem::path &file) const {
  if (!file_.empty()) return *this;
  return Error(reason_, file, key_);
}

Error Error::WithContext(const std::string &context) const {
  return Error(context + ": " + reason_, file_, key_);
}

std::string Error::Format(const std::string &reason,
                          const std::filesystem::path &file,
                          const std::string &key) {
  std::ostringstream out;
  if (!file.empty()) out << file.string() << ": ";
  if (!key.empty()) out << "key '" << key << "': ";
  out << reason;
  return out.str();
}

namespace internal {
void CheckFailed(const char *condition, const char *file, int line,
                 const std::string &message) {
  std::ostringstream out;
  out << "internal check failed at " << file << ":" << line << ": " << condition
      << ": " << message;
  Log(LogLevel::kError, out.str());
  std::abort();
}
}  // namespace internal

}  // namespace kinetrack
