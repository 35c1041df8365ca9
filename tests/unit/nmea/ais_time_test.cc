// nmea::ais_fix_time_ns (common/nmea/ais_time.h): the fix time of an AIS report from its
// arrival and UTC second: same second, seconds back, the minute wrap, negative times, the
// n/a seconds 60-63, the age limit, and agreement with ais::utc_second_of over a sweep.

#include "common/nmea/ais_time.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "common/ais/position_fix.h"

namespace alongside::nmea {
namespace {

constexpr std::int64_t kS = 1'000'000'000;
// 2026-12-17 12:00:00 UTC (a whole minute: second of the minute 0).
constexpr std::int64_t kMinute = 1'797'508'800LL * kS;

TEST(AisFixTime, SameSecondIsTheWholeSecondBeforeArrival) {
  ASSERT_EQ(ais::utc_second_of(kMinute), 0);
  EXPECT_EQ(ais_fix_time_ns(kMinute + 17 * kS + 420'000'000, 17), kMinute + 17 * kS);
  // Arrival exactly on the second: that second.
  EXPECT_EQ(ais_fix_time_ns(kMinute + 17 * kS, 17), kMinute + 17 * kS);
}

TEST(AisFixTime, EarlierSecondsOfTheSameMinute) {
  EXPECT_EQ(ais_fix_time_ns(kMinute + 17 * kS + 1, 16), kMinute + 16 * kS);
  EXPECT_EQ(ais_fix_time_ns(kMinute + 17 * kS + 999'999'999, 7), kMinute + 7 * kS);
}

TEST(AisFixTime, MinuteWrap) {
  // Arrived at hh:mm:00.3, fixed at second 59: the previous minute's last second.
  EXPECT_EQ(ais_fix_time_ns(kMinute + 300'000'000, 59), kMinute - kS);
  EXPECT_EQ(ais_fix_time_ns(kMinute + 2 * kS, 58), kMinute - 2 * kS);
  // A second after the arrival's is from the previous minute: 59 s old, never in the future.
  EXPECT_EQ(ais_fix_time_ns(kMinute + 17 * kS + 5, 18), kMinute + 18 * kS - 60 * kS);
}

TEST(AisFixTime, TimesBeforeTheEpoch) {
  // -0.5 s is 23:59:59.5 on 1969-12-31: second 59.
  EXPECT_EQ(ais_fix_time_ns(-kS / 2, 59), -kS);
  EXPECT_EQ(ais_fix_time_ns(-kS / 2, 58), -2 * kS);
  EXPECT_EQ(ais_fix_time_ns(-kS / 2, 0), -60 * kS);
  EXPECT_EQ(ais_fix_time_ns(0, 0), 0);
}

TEST(AisFixTime, NotAvailableSecondsGiveNothing) {
  for (const int s : {60, 61, 62, 63, 64, 255}) {
    EXPECT_FALSE(ais_fix_time_ns(kMinute + 5 * kS, static_cast<std::uint8_t>(s))) << s;
  }
}

TEST(AisFixTime, AgeLimit) {
  const std::int64_t t_a = kMinute + 17 * kS + 400'000'000;
  EXPECT_EQ(ais_fix_time_ns(t_a, 7, 10), kMinute + 7 * kS);  // 10 s old: accepted
  EXPECT_FALSE(ais_fix_time_ns(t_a, 6, 10));                 // 11 s old: refused
  EXPECT_EQ(ais_fix_time_ns(t_a, 17, 0), kMinute + 17 * kS);
  EXPECT_FALSE(ais_fix_time_ns(t_a, 16, 0));
  EXPECT_FALSE(ais_fix_time_ns(t_a, 17, -1));
  EXPECT_FALSE(ais_fix_time_ns(t_a, 17, 60));
}

TEST(AisFixTime, ExtremesDoNotOverflow) {
  constexpr std::int64_t lo = std::numeric_limits<std::int64_t>::min();
  constexpr std::int64_t hi = std::numeric_limits<std::int64_t>::max();
  EXPECT_FALSE(ais_fix_time_ns(lo, 0));
  EXPECT_FALSE(ais_fix_time_ns(lo + 60 * kS, 0));
  const auto top = ais_fix_time_ns(hi, ais::utc_second_of(hi));
  ASSERT_TRUE(top);
  EXPECT_LE(*top, hi);
  EXPECT_GT(*top, hi - kS);
}

TEST(AisFixTime, RecoversEveryFixWithinAMinuteOfLatency) {
  // Fixes on whole seconds across a minute boundary, latencies 0-59.9 s: the fix time comes
  // back exactly, and its second of the minute is the report's.
  for (std::int64_t fix = kMinute - 70 * kS; fix <= kMinute + 70 * kS; fix += kS) {
    const std::uint8_t second = ais::utc_second_of(fix);
    for (const std::int64_t latency :
         {std::int64_t{0}, std::int64_t{1}, std::int64_t{999'999'999}, std::int64_t{1'500'000'000},
          30 * kS, 59 * kS + 999'999'999}) {
      const auto t = ais_fix_time_ns(fix + latency, second);
      ASSERT_TRUE(t);
      EXPECT_EQ(*t, fix) << "fix " << fix << " latency " << latency;
    }
    // 60 s late: taken for the same second a minute later (the documented ambiguity).
    EXPECT_EQ(ais_fix_time_ns(fix + 60 * kS, second), fix + 60 * kS);
  }
}

}  // namespace
}  // namespace alongside::nmea
