// SPDX-License-Identifier: MIT
// Leveled logging. Library code logs through KINETRACK_LOG and never writes to
// std::cout or std::cerr itself; applications choose the level and the sink.
#ifndef KINETRACK_CORE_LOGGING_H_
#define KINETRACK_CORE_LOGGING_H_

#include <functional>
#include <sstream>
#include <string>

namespace kinetrack {

enum class LogLevel {
  kDebug = 0,
  kInfo = 1,
  kWarning = 2,
  kError = 3,
  kOff = 4
};

/// Messages below `level` are dropped. Default: kInfo, or the value of the
/// environment variable KINETRACK_LOG_LEVEL (debug, info, warning, error, off).
void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
bool IsLogEnabled(LogLevel level);

/// Receives every message that passes the level. The default sink writes
/// "[kinetrack W] message" lines to standard error. Thread-safe.
using LogSink = std::function<void(LogLevel level, const std::string &message)>;
void SetLogSink(LogSink sink);
void ResetLogSink();

void Log(LogLevel level, const std::string &message);

/// Parses "debug", "info", "warning", "error", "off" (case-insensitive).
bool ParseLogLevel(const std::string &text, LogLevel *level);

namespace internal {
class LogMessage {
 public:
  explicit LogMessage(LogLevel level) : level_(level) {}
  ~LogMessage() { Log(level_, stream_.str()); }
  std::ostringstream &stream() { return stream_; }

 private:
  LogLevel level_;
  std::ostringstream stream_;
};
}  // namespace internal

}  // namespace kinetrack

/// KINETRACK_LOG(kWarning) << "message";
/// Safe inside an unbraced if/else; the message is only built when enabled.
#define KINETRACK_LOG(level)                                        \
  for (bool kinetrack_log_once =                                    \
           ::kinetrack::IsLogEnabled(::kinetrack::LogLevel::level); \
       kinetrack_log_once; kinetrack_log_once = false)              \
  ::kinetrack::internal::LogMessage(::kinetrack::LogLevel::level).stream()

#endif  // KINETRACK_CORE_LOGGING_H_
