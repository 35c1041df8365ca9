// ScaledClock: scaling, validation, sleeps that end no earlier than their target and within a
// generous bound, and stop() interrupting a long sleep promptly.
#include "common/dds/scaled_clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <future>
#include <limits>
#include <stdexcept>
#include <string>

namespace alongside::dds {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;
using std::chrono::system_clock;

constexpr std::int64_t kMs = 1'000'000;  // ns

TEST(ScaledClock, RejectsBadTimeScales) {
  const auto epoch = system_clock::now();
  for (double bad : {0.0, -1.0, 1000.5, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()}) {
    try {
      ScaledClock clock(bad, epoch);
      ADD_FAILURE() << "accepted time scale " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("time scale"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(ScaledClock(1000.0, epoch));
  EXPECT_NO_THROW(ScaledClock(0.01, epoch));
}

TEST(ScaledClock, ScenarioTimeIsWallTimeTimesScale) {
  const auto epoch = system_clock::now() - std::chrono::seconds(2);
  ScaledClock clock(10.0, epoch);
  const auto before = system_clock::now();
  const std::int64_t t = clock.now_ns();
  const auto after = system_clock::now();
  const auto lo = std::chrono::duration_cast<std::chrono::nanoseconds>(before - epoch).count();
  const auto hi = std::chrono::duration_cast<std::chrono::nanoseconds>(after - epoch).count();
  EXPECT_GE(t, 10 * lo - 10);
  EXPECT_LE(t, 10 * hi + 10);
  EXPECT_NEAR(static_cast<double>(t), 20e9, 1e9);  // ~2 wall s -> ~20 scenario s
  const auto epoch_unix =
      std::chrono::duration_cast<std::chrono::nanoseconds>(epoch.time_since_epoch()).count();
  EXPECT_GE(clock.now_unix_ns(), epoch_unix + t);
  EXPECT_EQ(clock.time_scale(), 10.0);
  EXPECT_EQ(clock.epoch(), epoch);
}

TEST(ScaledClock, ScaleOneOnTheUnixEpochIsTheWallClock) {
  ScaledClock clock(1.0, system_clock::time_point{});
  const auto before =
      std::chrono::duration_cast<std::chrono::nanoseconds>(system_clock::now().time_since_epoch())
          .count();
  const std::int64_t t = clock.now_ns();
  EXPECT_GE(t, before);
  EXPECT_LT(t - before, 1000 * kMs);
}

TEST(ScaledClock, SleepEndsNoEarlierThanTargetAndWithinBound) {
  ScaledClock clock(10.0, system_clock::now());
  for (int i = 1; i <= 5; ++i) {
    const std::int64_t target = clock.now_ns() + 500 * kMs;  // 50 ms of wall time
    const auto start = steady_clock::now();
    ASSERT_TRUE(clock.sleep_until_scenario(target));
    const auto waited = steady_clock::now() - start;
    EXPECT_GE(clock.now_ns(), target);
    EXPECT_GE(waited, milliseconds(49));  // 50 ms minus system/steady clock granularity
    EXPECT_LT(waited, milliseconds(2000)) << "generous bound for a loaded 2-core machine";
  }
}

TEST(ScaledClock, SleepInThePastReturnsAtOnce) {
  ScaledClock clock(2.0, system_clock::now());
  const auto start = steady_clock::now();
  EXPECT_TRUE(clock.sleep_until_scenario(clock.now_ns() - 1000 * kMs));
  EXPECT_LT(steady_clock::now() - start, milliseconds(500));
}

TEST(ScaledClock, StopInterruptsALongSleepPromptly) {
  ScaledClock clock(1.0, system_clock::now());
  std::promise<void> started;
  auto sleeper = std::async(std::launch::async, [&] {
    started.set_value();
    return clock.sleep_until_scenario(clock.now_ns() + 3600'000 * kMs);  // an hour
  });
  started.get_future().wait();
  // The sleeper may or may not be waiting yet: stop() must end the sleep either way.
  const auto stop_at = steady_clock::now();
  clock.stop();
  ASSERT_EQ(sleeper.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_FALSE(sleeper.get());
  EXPECT_LT(steady_clock::now() - stop_at, milliseconds(1000));
  EXPECT_TRUE(clock.stopped());
  // After stop() sleeps return false at once.
  EXPECT_FALSE(clock.sleep_until_scenario(clock.now_ns() + 3600'000 * kMs));
}

}  // namespace
}  // namespace alongside::dds
