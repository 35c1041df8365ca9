#pragma once
// Nearest-rank percentiles of latency samples, for the latency benchmark's table
// (tests/bench/latency/latency_bench.cc).
//
// Nearest rank: the p-th percentile (0 < p <= 100) of n sorted samples x_1 <= ... <= x_n is
// x_r with r = ceil(p / 100 * n); the 0th is x_1. It is always one of the samples (no
// interpolation), so p100 is the maximum and p50 of an even count is the lower middle one.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace alongside::bench {

/// The nearest-rank p-th percentile of `sorted` (ascending, in any unit; the result has it).
/// @param p percent, in [0, 100].
/// @throws std::invalid_argument if `sorted` is empty or p is outside [0, 100] or not finite.
inline std::int64_t nearest_rank(std::span<const std::int64_t> sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("nearest_rank: no samples");
  if (!std::isfinite(p) || p < 0.0 || p > 100.0) {
    throw std::invalid_argument("nearest_rank: percentile must be in [0, 100], got " +
                                std::to_string(p));
  }
  const auto n = static_cast<double>(sorted.size());
  // The tiny slack keeps p * n / 100 that is an integer in exact arithmetic (99.9 % of 10,000)
  // from rounding up one rank through binary floating point.
  const double rank = std::ceil(p / 100.0 * n - 1e-9);
  const auto r = static_cast<std::size_t>(std::max(rank, 1.0));
  return sorted[std::min(r, sorted.size()) - 1];
}

/// The figures of one latency row of the table, in the samples' unit (ns in the benchmark).
struct Summary {
  std::size_t samples = 0;
  std::int64_t p50 = 0;
  std::int64_t p90 = 0;
  std::int64_t p99 = 0;
  std::int64_t p999 = 0;  ///< 99.9th percentile
  std::int64_t max = 0;
};

/// Sorts a copy of `samples` and takes its nearest-rank p50, p90, p99, p99.9 and maximum.
/// @throws std::invalid_argument if `samples` is empty.
inline Summary summarize(std::vector<std::int64_t> samples) {
  std::sort(samples.begin(), samples.end());
  const std::span<const std::int64_t> s(samples);
  return Summary{samples.size(),        nearest_rank(s, 50.0), nearest_rank(s, 90.0),
                 nearest_rank(s, 99.0), nearest_rank(s, 99.9), nearest_rank(s, 100.0)};
}

}  // namespace alongside::bench
