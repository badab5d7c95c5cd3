// SPDX-License-Identifier: MIT
#ifndef KINETRACK_BENCH_BENCH_COMMON_H_
#define KINETRACK_BENCH_BENCH_COMMON_H_

#include <kinetrack/core/stopwatch.h>
#include <kinetrack/core/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::bench {

using ::kinetrack::Stopwatch;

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
