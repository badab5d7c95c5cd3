// SPDX-License-Identifier: MIT
#ifndef KINETRACK_BENCH_BENCH_COMMON_H_
#define KINETRACK_BENCH_BENCH_COMMON_H_

#include <kinetrack/core/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::bench {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

double Median(std::vector<double> values);
double Percentile(std::vector<double> values, double fraction);

/// Writes a copy of an OBJ with every triangle split into four (loop-free
/// midpoint subdivision), `levels` times; returns its path.
std::filesystem::path WriteSubdividedObj(const std::filesystem::path &obj,
                                         int levels,
                                         const std::filesystem::path &out_dir);

/// A pose looking at the origin-centred body from `distance`, with a
/// pseudo-random orientation for frame `index`.
Transform3fA ViewPose(int index, float distance);

}  // namespace kinetrack::bench

#endif  // KINETRACK_BENCH_BENCH_COMMON_H_
