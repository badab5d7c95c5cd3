// SPDX-License-Identifier: MIT
// A publisher that streams poses as JSON lines, and a subscriber that reads
// commands and pose corrections from a file or pipe between cycles.
#ifndef KINETRACK_TRACKER_POSE_IO_H_
#define KINETRACK_TRACKER_POSE_IO_H_

#include <kinetrack/tracker/tracker.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace kinetrack {

/// One JSON object per cycle and line:
/// {"iteration": 3, "optimizers": [{"name": "o", "state": "tracking",
///   "links": [{"name": "l", "link2world_pose": [16 numbers, row-major]}]}]}
/// Written to `path`, or standard output for "-"; flushed every line.
class JsonPosePublisher : public Publisher {
 public:
  JsonPosePublisher(std::string name, const std::filesystem::path &path);
  ~JsonPosePublisher() override;
  /// Throws Error when a line cannot be written (a full disk, a closed
  /// pipe): poses are never lost silently.
  void UpdatePublisher(int iteration, const Tracker &tracker) override;
  int n_records() const { return n_records_; }
  /// Flushes and closes the file; throws Error if that fails.
  void Close();

 private:
  std::filesystem::path path_;
  std::FILE *file_ = nullptr;
  bool owns_file_ = false;
  int n_records_ = 0;
};

/// Reads lines appended to a file (or written into a named pipe) since the
/// last cycle, without blocking, and applies them before the cycle's
/// detection and tracking:
///
///     start [optimizer ...]    stop [optimizer ...]    detect [optimizer ...]
///     detect_and_start [optimizer ...]    quit
///     set_pose <link> <16 numbers, row-major link2world_pose>
///
/// Unknown commands are logged as warnings and skipped.
class CommandSubscriber : public Subscriber {
 public:
  CommandSubscriber(std::string name, const std::filesystem::path &path);
  ~CommandSubscriber() override;
  void UpdateSubscriber(int iteration, Tracker &tracker) override;
  int n_commands() const { return n_commands_; }

 private:
  void Apply(const std::string &line, Tracker &tracker);
  std::filesystem::path path_;
  int fd_ = -1;
  std::string pending_;
  int n_commands_ = 0;
};

}  // namespace kinetrack

#endif  // KINETRACK_TRACKER_POSE_IO_H_
