// SPDX-License-Identifier: MIT
// Wall-clock milliseconds since construction or the last Restart().
#ifndef KINETRACK_CORE_STOPWATCH_H_
#define KINETRACK_CORE_STOPWATCH_H_

#include <chrono>

namespace kinetrack {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double ms() const {
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace kinetrack

#endif  // KINETRACK_CORE_STOPWATCH_H_
