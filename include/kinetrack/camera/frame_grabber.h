// SPDX-License-Identifier: MIT
// Live capture without stale frames: a thread reads a frame source as fast
// as it delivers and keeps only the newest frames, so that a slow tracking
// step never works through a backlog.
#ifndef KINETRACK_CAMERA_FRAME_GRABBER_H_
#define KINETRACK_CAMERA_FRAME_GRABBER_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <string>
#include <thread>

namespace kinetrack {

struct GrabbedFrame {
  cv::Mat image;
  /// Capture time in seconds on the steady clock (the source's own time
  /// where it reports one).
  double timestamp = 0.0;
  int64_t sequence_number = -1;  ///< 0 for the first captured frame
};

struct FrameGrabberCounts {
  int64_t captured = 0;   ///< frames the source delivered
  int64_t delivered = 0;  ///< frames handed to the consumer
  int64_t dropped = 0;    ///< captured frames never handed out (overtaken)
  double capture_rate = 0.0;  ///< frames per second over the whole run
};

class FrameGrabber {
 public:
  /// Reads the next frame into `frame` (a new image buffer each call: taken
  /// frames share it with the consumer instead of being copied); returns
  /// false when the source has ended (end of a file) or failed (`*failure`
  /// then says why). Runs on the grabber's thread only.
  using Source =
      std::function<bool(GrabbedFrame *frame, std::string *failure)>;

  /// Starts the thread. `history` frames are kept for pairing cameras by
  /// timestamp (>= 1). `min_frame_interval_s` > 0 paces the source (a video
  /// file played in real time).
  FrameGrabber(std::string name, Source source, int history = 4,
               double min_frame_interval_s = 0.0);
  ~FrameGrabber();  ///< stops and joins the thread
  FrameGrabber(const FrameGrabber &) = delete;
  FrameGrabber &operator=(const FrameGrabber &) = delete;

  /// The newest frame not handed out before. With `wait`, blocks until one
  /// arrives (up to `timeout`); without, returns the newest frame even if it
  /// was handed out. Returns false when no new frame will come (the source
  /// ended or failed: see failure()) or the wait timed out (timed_out()).
  bool TakeNewest(bool wait, std::chrono::milliseconds timeout,
                  GrabbedFrame *frame);
  /// The kept frame whose timestamp is nearest to `timestamp` (for pairing a
  /// second camera with the first one's frame); waits up to `timeout` for a
  /// frame at or after `timestamp` to arrive. False when none is kept.
  bool TakeNearest(double timestamp, std::chrono::milliseconds timeout,
                   GrabbedFrame *frame);

  FrameGrabberCounts counts() const;
  bool ended() const;
  bool timed_out() const { return timed_out_; }
  /// Why the source stopped delivering (empty at the end of a file).
  std::string failure() const;
  const std::string &name() const { return name_; }

 private:
  void Run();
  void MarkDelivered(const GrabbedFrame &frame);

  std::string name_;
  Source source_;
  int history_;
  double min_frame_interval_s_;

  mutable std::mutex mutex_;
  std::condition_variable frame_arrived_;
  std::deque<GrabbedFrame> frames_;  // newest last
  int64_t last_delivered_ = -1;
  FrameGrabberCounts counts_;
  bool ended_ = false;
  bool stop_ = false;
  bool timed_out_ = false;
  std::string failure_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_capture_;
  std::thread thread_;
};

/// Seconds on the steady clock, the grabbers' time base.
double SteadyClockSeconds();

}  // namespace kinetrack

#endif  // KINETRACK_CAMERA_FRAME_GRABBER_H_
