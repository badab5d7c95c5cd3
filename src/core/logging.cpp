// SPDX-License-Identifier: MIT
#include <kinetrack/core/logging.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace kinetrack {
namespace {

LogLevel InitialLevel() {
  LogLevel level = LogLevel::kInfo;
  if (const char *env = std::getenv("KINETRACK_LOG_LEVEL")) {
    ParseLogLevel(env, &level);
  }
  return level;
}

std::atomic<int> &LevelStorage() {
  static std::atomic<int> level{static_cast<int>(InitialLevel())};
  return level;
}

struct SinkState {
  std::mutex mutex;
  LogSink sink;
};

SinkState &Sink() {
  static SinkState state;
  return state;
}

void DefaultSink(LogLevel level, const std::string &message) {
  static const char kLetters[] = {'D', 'I', 'W', 'E'};
  std::fprintf(stderr, "[kinetrack %c] %s\n",
               kLetters[std::min(static_cast<int>(level), 3)], message.c_str());
}

}  // namespace

void SetLogLevel(LogLevel level) {
  LevelStorage().store(static_cast<int>(level));
}

LogLevel GetLogLevel() { return static_cast<LogLevel>(LevelStorage().load()); }

bool IsLogEnabled(LogLevel level) {
  return level != LogLevel::kOff &&
         static_cast<int>(level) >= LevelStorage().load();
}

void SetLogSink(LogSink sink) {
  std::lock_guard<std::mutex> lock(Sink().mutex);
  Sink().sink = std::move(sink);
}

void ResetLogSink() { SetLogSink(nullptr); }

void Log(LogLevel level, const std::string &message) {
  if (!IsLogEnabled(level)) return;
  std::lock_guard<std::mutex> lock(Sink().mutex);
  if (Sink().sink)
    Sink().sink(level, message);
  else
    DefaultSink(level, message);
}

bool ParseLogLevel(const std::string &text, LogLevel *level) {
  std::string lower(text);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (lower == "debug")
    *level = LogLevel::kDebug;
  else if (lower == "info")
    *level = LogLevel::kInfo;
  else if (lower == "warning" || lower == "warn")
    *level = LogLevel::kWarning;
  else if (lower == "error")
    *level = LogLevel::kError;
  else if (lower == "off" || lower == "quiet")
    *level = LogLevel::kOff;
  else
    return false;
  return true;
}

}  // namespace kinetrack
