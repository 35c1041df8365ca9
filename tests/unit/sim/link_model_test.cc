#include "common/sim/link_model.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"

namespace alongside::sim {
namespace {

constexpr std::int64_t kMs = 1'000'000;  // ns per ms

control::PoseSample report_at(std::int64_t t_ns, double north_m = 0.0) {
  control::PoseSample r;
  r.source_time_ns = t_ns;
  r.eta_n = Eigen::Vector3d(north_m, 0, 0);
  return r;
}

// Share of `n` reports at period_s lost by `link`, and the mean length of a loss run in
// reports.
struct LossStats {
  double rate = 0.0;
  double mean_run = 0.0;
};
LossStats loss_stats(const LinkModel& link, double period_s, int n, std::uint64_t seed) {
  ReportChannel ch(link, period_s, seed);
  long runs = 0, lost_before = 0;
  bool in_run = false;
  for (int i = 0; i < n; ++i) {
    ch.send(report_at(static_cast<std::int64_t>(i) * 100 * kMs));
    const bool lost = ch.counts().lost > lost_before;
    lost_before = ch.counts().lost;
    if (lost && !in_run) ++runs;
    in_run = lost;
  }
  return {static_cast<double>(ch.counts().lost) / n,
          runs > 0 ? static_cast<double>(ch.counts().lost) / static_cast<double>(runs) : 0.0};
}

TEST(ReportChannelTest, BernoulliLossRate) {
  LinkModel link;
  link.loss_rate = 0.3;
  const LossStats s = loss_stats(link, 0.1, 100000, 42);
  EXPECT_NEAR(s.rate, 0.3, 0.01);
  EXPECT_NEAR(s.mean_run, 1.0 / 0.7, 0.05);  // geometric runs
}

TEST(ReportChannelTest, GilbertBurstsHaveTheirMeanLength) {
  LinkModel link;
  link.loss_rate = 0.3;
  link.mean_burst_s = 1.0;  // 10 reports at 10 Hz
  const LossStats s = loss_stats(link, 0.1, 200000, 42);
  EXPECT_NEAR(s.rate, 0.3, 0.02);
  EXPECT_NEAR(s.mean_run, 10.0, 0.5);
}

TEST(ReportChannelTest, NoLossAndAllLost) {
  LinkModel link;
  EXPECT_EQ(loss_stats(link, 0.1, 1000, 1).rate, 0.0);
  link.loss_rate = 1.0;
  EXPECT_EQ(loss_stats(link, 0.1, 1000, 1).rate, 1.0);
}

TEST(ReportChannelTest, DelayedReportsArriveAtSourcePlusDelay) {
  LinkModel link;
  link.delay_s = 0.25;
  ReportChannel ch(link, 0.1, 1);
  ch.send(report_at(0, 1.0));
  EXPECT_FALSE(ch.deliver(249 * kMs));
  EXPECT_FALSE(ch.newest());
  EXPECT_TRUE(ch.deliver(250 * kMs));
  ASSERT_TRUE(ch.newest());
  EXPECT_EQ(ch.newest()->source_time_ns, 0);
  EXPECT_FALSE(ch.deliver(260 * kMs));  // used once
}

TEST(ReportChannelTest, OutOfOrderArrivalsAreDropped) {
  // Jitter up to 1 s on 0.1 s reports: many overtake each other; the accepted ones are in
  // source-time order and every report is accounted for.
  LinkModel link;
  link.jitter_s = 1.0;
  ReportChannel ch(link, 0.1, 3);
  std::int64_t last = -1;
  for (int k = 0; k <= 2000; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * 10 * kMs;  // 100 Hz steps
    if (k % 10 == 0) ch.send(report_at(t));
    if (ch.deliver(t)) {
      EXPECT_GT(ch.newest()->source_time_ns, last);
      if (ch.previous()) {
        EXPECT_EQ(ch.previous()->source_time_ns, last);
      }
      last = ch.newest()->source_time_ns;
    }
  }
  ch.deliver(1'000'000 * kMs);
  const LinkCounts& c = ch.counts();
  EXPECT_GT(c.out_of_order, 20);
  EXPECT_EQ(c.accepted + c.out_of_order, c.sent);
}

TEST(ReportChannelTest, BlackoutsDropTheReportsTakenInside) {
  LinkModel link;
  link.blackouts = {{1.0, 0.5}};
  ReportChannel ch(link, 0.1, 1);
  for (int i = 0; i < 30; ++i) ch.send(report_at(static_cast<std::int64_t>(i) * 100 * kMs));
  EXPECT_EQ(ch.counts().blacked_out, 5);  // 1.0, 1.1, ..., 1.4 s
}

TEST(LeaderReportTest, QuantizesLikeAis) {
  LinkModel link;
  link.position_quantum_m = 0.185;
  link.heading_quantum_rad = 0.01745;
  link.speed_quantum_mps = 0.0514;
  const control::PoseSample r =
      leader_report(0, Eigen::Vector3d(1.0, -0.3, 0.3), Eigen::Vector2d(0.1, 0.02), 0.01, link);
  EXPECT_NEAR(r.eta_n.x(), 5 * 0.185, 1e-12);
  EXPECT_NEAR(r.eta_n.y(), -2 * 0.185, 1e-12);
  EXPECT_NEAR(r.eta_n.z(), 17 * 0.01745, 1e-12);
  ASSERT_TRUE(r.ground_velocity_n);
  EXPECT_NEAR(r.ground_velocity_n->norm(), 2 * 0.0514, 1e-12);
  EXPECT_EQ(*r.rate_of_turn_radps, 0.01);
  // A crawl rounds to SOG 0: still, not unknown.
  const control::PoseSample still =
      leader_report(0, Eigen::Vector3d::Zero(), Eigen::Vector2d(0.01, 0), 0.0, link);
  EXPECT_EQ(*still.ground_velocity_n, Eigen::Vector2d::Zero());
  // Exact: as it is; no course under 1e-4 m/s.
  const control::PoseSample exact =
      leader_report(0, Eigen::Vector3d(1, 2, 3), Eigen::Vector2d(1e-5, 0), 0.0, LinkModel{});
  EXPECT_EQ(exact.eta_n, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(exact.ground_velocity_n);
}

// A config error naming `field`.
void expect_rejected(const std::vector<std::string>& overrides, const std::string& field) {
  try {
    config::load_builtin_scenario("t5.1", overrides);
    ADD_FAILURE() << "accepted: " << overrides.front();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(LinkConfigTest, RejectsOutOfRangeAndUnknownFields) {
  expect_rejected({"link.loss.rate=1.5"}, "link.loss.rate");
  expect_rejected({"link.loss.rate=1.5"}, "[0, 1]");
  expect_rejected({"link.delay_s=-1"}, "link.delay_s");
  expect_rejected({"link.report_rate_hz=10"}, "report_rate_hz");
  expect_rejected({"link.between_samples=sometimes"}, "link.between_samples");
  expect_rejected({"link.report_period_s=0.015"}, "link.report_period_s");  // 1.5 control steps
  expect_rejected({"link.blackouts[0].duration_s=2"}, "link.blackouts[0].start_s");
  expect_rejected({"link.report_period_s=0.1", "link.loss.rate=0.3", "link.loss.mean_burst_s=0.05"},
                  "link.loss.mean_burst_s");
  expect_rejected({"link.report_period_s=1", "link.loss.rate=0.9", "link.loss.mean_burst_s=2"},
                  "link.loss.mean_burst_s");
}

TEST(LinkConfigTest, UnknownKeyInAFileNamesIt) {
  std::string text = config::builtin_scenario_text("t5.1");
  text += "\nlink { report_period_s: 0.1 loss { rate: 0.2 burst_s: 1 } }\n";
  const std::string path = ::testing::TempDir() + "/link_unknown_key.pbtxt";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
  try {
    config::load_scenario_file(path);
    ADD_FAILURE() << "accepted an unknown key";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("burst_s"), std::string::npos) << e.what();
  }
}

TEST(LinkConfigTest, MapsIntoTheSetup) {
  const SimulationSetup none = setup_from_config(config::load_builtin_scenario("t5.1"));
  EXPECT_FALSE(none.link);
  const SimulationSetup s = setup_from_config(config::load_builtin_scenario(
      "t5.1", {"link.report_period_s=2", "link.own_state_period_s=0.02", "link.loss.rate=0.2",
               "link.loss.mean_burst_s=4", "link.delay_s=0.3", "link.jitter_s=0.1",
               "link.quantization.position_m=0.185", "link.quantization.heading_rad=0.01745",
               "link.quantization.speed_mps=0.0514", "link.blackouts[0].start_s=100",
               "link.blackouts[0].duration_s=5", "link.between_samples=hold"}));
  ASSERT_TRUE(s.link);
  EXPECT_EQ(s.link->report_period_s, 2.0);
  EXPECT_EQ(s.link->own_state_period_s, 0.02);
  EXPECT_EQ(s.link->loss_rate, 0.2);
  EXPECT_EQ(s.link->mean_burst_s, 4.0);
  EXPECT_EQ(s.link->delay_s, 0.3);
  EXPECT_EQ(s.link->jitter_s, 0.1);
  EXPECT_EQ(s.link->position_quantum_m, 0.185);
  EXPECT_EQ(s.link->heading_quantum_rad, 0.01745);
  EXPECT_EQ(s.link->speed_quantum_mps, 0.0514);
  ASSERT_EQ(s.link->blackouts.size(), 1u);
  EXPECT_EQ(s.link->blackouts[0].start_s, 100.0);
  EXPECT_EQ(s.link->blackouts[0].duration_s, 5.0);
  EXPECT_EQ(s.link->between_samples, BetweenSamples::kHold);
  // Defaults of a present, empty link.
  const SimulationSetup d =
      setup_from_config(config::load_builtin_scenario("t5.1", {"link.delay_s=0"}));
  ASSERT_TRUE(d.link);
  EXPECT_EQ(d.link->report_period_s, 0.0);
  EXPECT_EQ(d.link->loss_rate, 0.0);
  EXPECT_EQ(d.link->between_samples, BetweenSamples::kExtrapolate);
}

}  // namespace
}  // namespace alongside::sim
