// SPDX-License-Identifier: MIT
#include <kinetrack/camera/frame_grabber.h>
#include <kinetrack/core/error.h>

#include <algorithm>
#include <cmath>

namespace kinetrack {

double SteadyClockSeconds() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

FrameGrabber::FrameGrabber(std::string name, Source source, int history,
                           double min_frame_interval_s)
    : name_(std::move(name)),
      source_(std::move(source)),
      history_(history),
      min_frame_interval_s_(min_frame_interval_s),
      start_(std::chrono::steady_clock::now()) {
  KINETRACK_CHECK(history_ >= 1, "history must be >= 1");
  KINETRACK_CHECK(static_cast<bool>(source_), "source must be callable");
  thread_ = std::thread([this] { Run(); });
}

FrameGrabber::~FrameGrabber() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  frame_arrived_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void FrameGrabber::Run() {
  int64_t sequence_number = 0;
  // Paced sources read frame k at start + k x interval (a fixed schedule, so
  // that the time a read takes does not slow the rate); a read that ends
  // late starts the next one at once.
  auto due = std::chrono::steady_clock::now();
  const auto interval = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(min_frame_interval_s_));
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (stop_) return;
      if (min_frame_interval_s_ > 0.0) {
        // Wakes early only to stop.
        frame_arrived_.wait_until(lock, due, [this] { return stop_; });
        if (stop_) return;
        due = std::max(due + interval, std::chrono::steady_clock::now());
      }
    }
    GrabbedFrame frame;
    std::string failure;
    bool ok = false;
    try {
      ok = source_(&frame, &failure);
    } catch (const std::exception &exception) {
      failure = exception.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (!ok || frame.image.empty()) {
      if (ok) failure = "the source delivered an empty image";
      failure_ = failure;
      ended_ = true;
      frame_arrived_.notify_all();
      return;
    }
    last_capture_ = std::chrono::steady_clock::now();
    if (frame.timestamp == 0.0) frame.timestamp = SteadyClockSeconds();
    frame.sequence_number = sequence_number++;
    frames_.push_back(std::move(frame));
    while (static_cast<int>(frames_.size()) > history_) frames_.pop_front();
    ++counts_.captured;
    frame_arrived_.notify_all();
  }
}

// Called with mutex_ held.
void FrameGrabber::MarkDelivered(const GrabbedFrame &frame) {
  if (frame.sequence_number > last_delivered_) {
    ++counts_.delivered;
    last_delivered_ = frame.sequence_number;
  }
}

bool FrameGrabber::TakeNewest(bool wait, std::chrono::milliseconds timeout,
                              GrabbedFrame *frame) {
  std::unique_lock<std::mutex> lock(mutex_);
  timed_out_ = false;
  auto fresh = [this] {
    return !frames_.empty() && frames_.back().sequence_number > last_delivered_;
  };
  if (wait || last_delivered_ < 0) {
    if (!frame_arrived_.wait_for(lock, timeout,
                                 [&] { return fresh() || ended_ || stop_; })) {
      timed_out_ = true;
      return false;
    }
    if (!fresh()) return false;  // ended
  } else if (frames_.empty()) {
    return false;
  }
  // Shared, not copied: every capture reads into a new buffer and kept
  // frames are never written to.
  *frame = frames_.back();
  MarkDelivered(*frame);
  return true;
}

bool FrameGrabber::TakeNearest(double timestamp,
                               std::chrono::milliseconds timeout,
                               GrabbedFrame *frame) {
  std::unique_lock<std::mutex> lock(mutex_);
  timed_out_ = false;
  // A frame captured at or after `timestamp` bounds the search; without one
  // the nearest might still be on its way.
  if (!frame_arrived_.wait_for(lock, timeout, [&] {
        return (!frames_.empty() && frames_.back().timestamp >= timestamp) ||
               ended_ || stop_;
      }))
    timed_out_ = true;
  if (frames_.empty()) return false;
  const GrabbedFrame *best = &frames_.front();
  for (const GrabbedFrame &candidate : frames_)
    if (std::abs(candidate.timestamp - timestamp) <
        std::abs(best->timestamp - timestamp))
      best = &candidate;
  *frame = *best;
  MarkDelivered(*frame);
  return true;
}

FrameGrabberCounts FrameGrabber::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  FrameGrabberCounts counts = counts_;
  counts.dropped = (last_delivered_ + 1) - counts_.delivered;
  const double seconds = std::chrono::duration<double>(
                             (counts_.captured > 0 ? last_capture_
                                                   : std::chrono::steady_clock::now()) -
                             start_)
                             .count();
  counts.capture_rate = seconds > 0.0 ? counts_.captured / seconds : 0.0;
  return counts;
}

bool FrameGrabber::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ended_;
}

std::string FrameGrabber::failure() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failure_;
}

}  // namespace kinetrack
