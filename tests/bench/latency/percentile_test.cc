// Nearest-rank percentiles (tests/bench/latency/percentile.h): table-driven cases.

#include "tests/bench/latency/percentile.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace alongside::bench {
namespace {

struct Case {
  double p;
  std::int64_t want;
};

// The textbook example: 15, 20, 35, 40, 50.
TEST(NearestRank, FiveSamples) {
  const std::vector<std::int64_t> x{15, 20, 35, 40, 50};
  for (const Case& c : {Case{0, 15}, Case{5, 15}, Case{20, 15}, Case{30, 20}, Case{40, 20},
                        Case{50, 35}, Case{80, 40}, Case{90, 50}, Case{100, 50}}) {
    EXPECT_EQ(nearest_rank(x, c.p), c.want) << "p=" << c.p;
  }
}

// 1..10,000: the p-th percentile is exactly p * 100, including 99.9 (rank 9990, not 9991).
TEST(NearestRank, TenThousandSamples) {
  std::vector<std::int64_t> x(10'000);
  std::iota(x.begin(), x.end(), 1);
  for (const Case& c : {Case{50, 5'000}, Case{90, 9'000}, Case{99, 9'900}, Case{99.9, 9'990},
                        Case{99.99, 9'999}, Case{100, 10'000}, Case{0.01, 1}}) {
    EXPECT_EQ(nearest_rank(x, c.p), c.want) << "p=" << c.p;
  }
}

TEST(NearestRank, OneSampleIsEveryPercentile) {
  const std::vector<std::int64_t> x{42};
  for (double p : {0.0, 1.0, 50.0, 99.9, 100.0}) EXPECT_EQ(nearest_rank(x, p), 42) << p;
}

TEST(NearestRank, EvenCountTakesTheLowerMiddle) {
  const std::vector<std::int64_t> x{1, 2, 3, 4};
  EXPECT_EQ(nearest_rank(x, 50.0), 2);
  EXPECT_EQ(nearest_rank(x, 50.1), 3);
}

TEST(NearestRank, RejectsNoSamplesAndBadPercentiles) {
  const std::vector<std::int64_t> none;
  EXPECT_THROW(nearest_rank(none, 50.0), std::invalid_argument);
  const std::vector<std::int64_t> x{1, 2};
  EXPECT_THROW(nearest_rank(x, -0.1), std::invalid_argument);
  EXPECT_THROW(nearest_rank(x, 100.1), std::invalid_argument);
  EXPECT_THROW(nearest_rank(x, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(Summarize, SortsFirst) {
  std::vector<std::int64_t> x(1'000);
  std::iota(x.rbegin(), x.rend(), 1);  // 1000, 999, ..., 1
  const Summary s = summarize(x);
  EXPECT_EQ(s.samples, 1'000U);
  EXPECT_EQ(s.p50, 500);
  EXPECT_EQ(s.p90, 900);
  EXPECT_EQ(s.p99, 990);
  EXPECT_EQ(s.p999, 999);
  EXPECT_EQ(s.max, 1'000);
}

TEST(Summarize, RejectsNoSamples) { EXPECT_THROW(summarize({}), std::invalid_argument); }

}  // namespace
}  // namespace alongside::bench
