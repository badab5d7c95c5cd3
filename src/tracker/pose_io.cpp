// SPDX-License-Identifier: MIT
#include <fcntl.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/tracker/pose_io.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

namespace kinetrack {

JsonPosePublisher::JsonPosePublisher(std::string name,
                                     const std::filesystem::path &path)
    : Publisher(std::move(name)), path_(path) {
  if (path == "-") {
    file_ = stdout;
    return;
  }
  std::error_code error;
  if (!path.parent_path().empty())
    std::filesystem::create_directories(path.parent_path(), error);
  file_ = std::fopen(path.c_str(), "w");
  if (!file_)
    throw Error(std::string("cannot open for writing: ") + std::strerror(errno),
                path);
  owns_file_ = true;
}

JsonPosePublisher::~JsonPosePublisher() {
  if (owns_file_ && file_) std::fclose(file_);
}

void JsonPosePublisher::Close() {
  if (!file_) return;
  const bool flushed = std::fflush(file_) == 0 && !std::ferror(file_);
  const int saved = errno;
  const bool closed = !owns_file_ || std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed)
    throw Error(std::string("could not write the poses: ") +
                    std::strerror(flushed ? errno : saved),
                path_ == "-" ? "standard output" : path_);
}

void JsonPosePublisher::UpdatePublisher(int iteration, const Tracker &tracker) {
  std::ostringstream out;
  out.precision(9);
  out << "{\"iteration\": " << iteration << ", \"optimizers\": [";
  bool first_optimizer = true;
  for (const Optimizer *optimizer : tracker.components().optimizers) {
    out << (first_optimizer ? "" : ", ") << "{\"name\": \"" << optimizer->name()
        << "\", \"state\": \"" << TrackingStateName(tracker.state(*optimizer))
        << "\", \"quality\": " << tracker.quality(*optimizer)
        << ", \"links\": [";
    first_optimizer = false;
    bool first_link = true;
    for (const Link *link : optimizer->links()) {
      out << (first_link ? "" : ", ") << "{\"name\": \"" << link->name()
          << "\", \"link2world_pose\": [";
      first_link = false;
      const Eigen::Matrix4f m = link->link2world_pose().matrix();
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out << (r || c ? ", " : "") << m(r, c);
      out << "]}";
    }
    out << "]}";
  }
  out << "]}\n";
  const std::string line = out.str();
  if (!file_) throw Error("the pose file is closed", path_);
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() ||
      std::fflush(file_) != 0)
    throw Error(std::string("could not write the poses: ") +
                    std::strerror(errno),
                path_ == "-" ? "standard output" : path_);
  ++n_records_;
}

CommandSubscriber::CommandSubscriber(std::string name,
                                     const std::filesystem::path &path)
    : Subscriber(std::move(name)), path_(path) {
  // O_NONBLOCK: opening a named pipe does not wait for a writer, and reads
  // return at once when nothing new arrived.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd_ < 0)
    throw Error(std::string("cannot open for reading: ") + std::strerror(errno),
                path);
}

CommandSubscriber::~CommandSubscriber() {
  if (fd_ >= 0) ::close(fd_);
}

void CommandSubscriber::UpdateSubscriber(int /*iteration*/, Tracker &tracker) {
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd_, buffer, sizeof(buffer));
    if (n <= 0) break;  // nothing new (EAGAIN), or the end of the file so far
    pending_.append(buffer, static_cast<size_t>(n));
  }
  size_t newline;
  while ((newline = pending_.find('\n')) != std::string::npos) {
    const std::string line = pending_.substr(0, newline);
    pending_.erase(0, newline + 1);
    Apply(line, tracker);
  }
}

void CommandSubscriber::Apply(const std::string &line, Tracker &tracker) {
  std::istringstream words(line);
  std::string command;
  if (!(words >> command) || command[0] == '#') return;
  std::vector<std::string> arguments;
  for (std::string word; words >> word;) arguments.push_back(word);
  try {
    if (command == "start") {
      tracker.StartTracking(arguments);
    } else if (command == "stop") {
      tracker.StopTracking(arguments);
    } else if (command == "detect") {
      tracker.ExecuteDetection(arguments);
    } else if (command == "detect_and_start") {
      tracker.ExecuteDetectionAndStartTracking(arguments);
    } else if (command == "quit") {
      tracker.QuitTrackerProcess();
    } else if (command == "set_pose") {
      if (arguments.size() != 17)
        throw Error("set_pose needs a link name and 16 numbers");
      Link *target = nullptr;
      Optimizer *owner = nullptr;
      for (Optimizer *optimizer : tracker.components().optimizers)
        for (Link *link : optimizer->links())
          if (link->name() == arguments[0]) {
            target = link;
            owner = optimizer;
          }
      if (!target) throw Error("no link named '" + arguments[0] + "'");
      Eigen::Matrix4f m;
      for (int i = 0; i < 16; ++i)
        m(i / 4, i % 4) = std::stof(arguments[1 + i]);
      if (!IsRigid(m)) throw Error("set_pose needs a rigid transformation");
      target->set_link2world_pose(PoseFromMatrix(m));
      owner->CalculateConsistentPoses();
    } else {
      throw Error("unknown command '" + command + "'");
    }
    ++n_commands_;
  } catch (const std::exception &error) {
    KINETRACK_LOG(kWarning)
        << "subscriber '" << name() << "' (" << path_.string() << "): skipped '"
        << line << "': " << error.what();
  }
}

}  // namespace kinetrack
