#include "common/sim/link_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/units.h"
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

// ---------------------------------------------------------------------------------------------
// AIS class A reporting (issue 7, item 3).

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTurning = 0.25 * kDeg;  // rad/s, over the 5 deg / 30 s threshold
constexpr double kThreshold = 5.0 * kDeg / 30.0;

TEST(ClassAIntervalTest, FollowsTheItuTable) {
  using ais::knots_to_mps;
  EXPECT_EQ(class_a_report_interval_s(0.0, 0.0, kThreshold), 10.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(12), 0.0, kThreshold), 10.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(12), kTurning, kThreshold), 10.0 / 3.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(12), -kTurning, kThreshold), 10.0 / 3.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(14), 0.0, kThreshold), 10.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(14.1), 0.0, kThreshold), 6.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(16), kTurning, kThreshold), 2.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(23), 0.0, kThreshold), 6.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(23.5), 0.0, kThreshold), 2.0);
  // At the threshold is not "changing course"; just above it is.
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(12), kThreshold, kThreshold), 10.0);
  EXPECT_EQ(class_a_report_interval_s(knots_to_mps(12), 1.01 * kThreshold, kThreshold), 10.0 / 3.0);
}

TEST(AisLeaderReportTest, RoundsToAisResolutionAndComesBack) {
  const ais::LocalNedFrame frame({60.0, 5.0});
  const Eigen::Vector3d eta(1234.5678, -987.6543, 0.5 + 2 * std::numbers::pi);  // unwrapped
  const Eigen::Vector2d v = ais::course_velocity_n(ais::knots_to_mps(12.03), 0.4567);
  const double rot = 0.25 * kDeg;
  const control::PoseSample exact = ais_leader_report(7'000'000'000, eta, v, rot, frame, false);
  EXPECT_EQ(exact.source_time_ns, 7'000'000'000);
  EXPECT_LT((exact.eta_n - eta).norm(), 1e-6);
  ASSERT_TRUE(exact.ground_velocity_n && exact.rate_of_turn_radps);
  EXPECT_LT((*exact.ground_velocity_n - v).norm(), 1e-9);
  EXPECT_NEAR(*exact.rate_of_turn_radps, rot, 1e-12);

  const control::PoseSample q = ais_leader_report(7'000'000'000, eta, v, rot, frame, true);
  // Latitude in 1/10000 min is 0.185 m; longitude at 60 N 0.093 m: half of each at most.
  EXPECT_LE(std::abs(q.eta_n.x() - eta.x()), 0.5 * 1852.0 / 10000.0 + 1e-3);
  EXPECT_LE(std::abs(q.eta_n.y() - eta.y()), 0.5 * 1852.0 / 10000.0 * 0.5 + 2e-3);
  EXPECT_GT((q.eta_n.head<2>() - eta.head<2>()).norm(), 1e-3);  // it did round
  // Heading to 1 deg (plus the meridian convergence at 1.2 km, 0.02 deg), next to eta's.
  EXPECT_LE(std::abs(q.eta_n.z() - eta.z()), 0.52 * kDeg);
  EXPECT_GT(std::abs(q.eta_n.z() - eta.z()), 0.01 * kDeg);
  ASSERT_TRUE(q.ground_velocity_n && q.rate_of_turn_radps);
  EXPECT_NEAR(q.ground_velocity_n->norm(), ais::knots_to_mps(12.0), 1e-3);  // 0.1 kn
  const double cog = std::atan2(q.ground_velocity_n->y(), q.ground_velocity_n->x());
  EXPECT_LE(std::abs(cog - 0.4567), 0.07 * kDeg);
  // ROT 15 deg/min: ROT_AIS = 4.733 sqrt(15) = 18.3 -> 18 -> (18 / 4.733)^2 = 14.46 deg/min.
  EXPECT_NEAR(*q.rate_of_turn_radps, ais::deg_per_min_to_radps(std::pow(18.0 / 4.733, 2)), 1e-6);
}

TEST(AisLeaderReportTest, StillShipHasNoCourse) {
  const ais::LocalNedFrame frame({60.0, 5.0});
  const control::PoseSample r =
      ais_leader_report(0, Eigen::Vector3d(10, 20, 1), Eigen::Vector2d::Zero(), 0.0, frame, true);
  ASSERT_TRUE(r.ground_velocity_n);
  EXPECT_EQ(*r.ground_velocity_n, Eigen::Vector2d::Zero());
}

// The report times LeaderReporter takes on a 20 Hz grid for a leader at `sog` turning at `rot`
// from t = t0 to t1 (s).
std::vector<double> report_times(LinkModel& link, double sog_kn, double rot_radps, double t1_s) {
  const double dt = 0.05;
  LeaderReporter reporter(link, dt);
  std::vector<double> times;
  for (long k = 0; static_cast<double>(k) * dt <= t1_s + 1e-9; ++k) {
    const Eigen::Vector2d v(ais::knots_to_mps(sog_kn), 0.0);
    if (reporter.at_step(k, k * 50 * kMs,
                         Eigen::Vector3d(static_cast<double>(k) * dt * v.x(), 0, 0), v,
                         rot_radps)) {
      times.push_back(static_cast<double>(k) * dt);
    }
  }
  return times;
}

TEST(LeaderReporterTest, ClassAIntervalsOnTheControlGrid) {
  LinkModel link;
  link.ais = AisReportingModel{};
  const std::vector<double> straight = report_times(link, 12, 0.0, 100.0);
  ASSERT_EQ(straight.size(), 11u);  // 0, 10, ..., 100
  for (size_t i = 1; i < straight.size(); ++i) EXPECT_NEAR(straight[i] - straight[i - 1], 10, 1e-9);
  // Turning: 3 1/3 s on average, each interval the grid step nearest (3.35 or 3.30).
  const std::vector<double> turning = report_times(link, 12, kTurning, 100.0);
  ASSERT_EQ(turning.size(), 31u);  // 0, 3.35, 6.65, 10, ..., 100
  for (size_t i = 1; i < turning.size(); ++i) {
    const double d = turning[i] - turning[i - 1];
    EXPECT_TRUE(std::abs(d - 3.35) < 1e-9 || std::abs(d - 3.30) < 1e-9) << d;
  }
  EXPECT_NEAR(turning.back(), 100.0, 1e-9);
  EXPECT_EQ(report_times(link, 16, 0.0, 60.0).size(), 11u);       // every 6 s
  EXPECT_EQ(report_times(link, 16, kTurning, 60.0).size(), 31u);  // every 2 s
  EXPECT_EQ(report_times(link, 25, 0.0, 60.0).size(), 31u);       // every 2 s
  // A fixed period instead of the table.
  link.ais->class_a_intervals = false;
  link.ais->report_period_s = 0.5;
  EXPECT_EQ(report_times(link, 12, 0.0, 10.0).size(), 21u);
}

TEST(LeaderReporterTest, ShrinkingIntervalReportsAtOnce) {
  // 12 kn straight, then a turn starts 5 s after a report: the 3 1/3 s interval has passed,
  // so the next report is taken at the turn's first step, then every 3 1/3 s.
  LinkModel link;
  link.ais = AisReportingModel{};
  LeaderReporter reporter(link, 0.05);
  std::vector<double> times;
  const Eigen::Vector2d v(ais::knots_to_mps(12), 0.0);
  for (long k = 0; k <= 400; ++k) {
    const double t = static_cast<double>(k) * 0.05;
    const double rot = t >= 15.0 - 1e-9 ? kTurning : 0.0;
    if (reporter.at_step(k, k * 50 * kMs, Eigen::Vector3d::Zero(), v, rot)) times.push_back(t);
  }
  ASSERT_GE(times.size(), 4u);
  EXPECT_NEAR(times[1], 10.0, 1e-9);
  EXPECT_NEAR(times[2], 15.0, 1e-9);
  EXPECT_NEAR(times[3], 18.35, 1e-9);
}

TEST(ReportChannelTest, AisTimeStamps) {
  // A report whose values are of the fix at 61 s (UTC second 1), transmitted at 61.7 s,
  // arriving 0.4 s later at 62.1 s: stamped 62.1 s (ARRIVAL), 61 s (UTC_SECOND: the latest
  // whole second <= 62.1 s with second 1) or its source time (SOURCE_TIME).
  LinkModel link;
  link.delay_s = 0.4;
  link.ais = AisReportingModel{};
  const LeaderTransmission sent{report_at(61000 * kMs, 5.0), 61700 * kMs, std::uint8_t{1}};
  const auto stamp = [&](AisReportingModel::TimeStamp ts, const LeaderTransmission& x) {
    link.ais->time_stamp = ts;
    ReportChannel ch(link, 10.0, 1);
    ch.send(x);
    EXPECT_FALSE(ch.deliver(62099 * kMs));
    EXPECT_TRUE(ch.deliver(62100 * kMs));
    EXPECT_EQ(ch.counts().sent_times_s, std::vector<double>{61.7});  // the transmission
    return ch.newest() ? ch.newest()->source_time_ns : -1;
  };
  using TS = AisReportingModel::TimeStamp;
  EXPECT_EQ(stamp(TS::kArrival, sent), 62100 * kMs);
  EXPECT_EQ(stamp(TS::kUtcSecond, sent), 61000 * kMs);
  EXPECT_EQ(stamp(TS::kSource, sent), 61000 * kMs);
  // UTC second 60 (not available): the arrival.
  LeaderTransmission na = sent;
  na.utc_second = ais::kUtcSecondNotAvailable;
  EXPECT_EQ(stamp(TS::kUtcSecond, na), 62100 * kMs);
  // A wrong second (the clock says 2, the arrival is in second 2 of the minute): not the
  // source time, the arrival's own second.
  LeaderTransmission wrong = sent;
  wrong.utc_second = 2;
  EXPECT_EQ(stamp(TS::kUtcSecond, wrong), 62000 * kMs);
}

TEST(LeaderReporterTest, ReportsCarryTheFixBeforeTheTransmission) {
  // 1 Hz fixes on the whole seconds of a 20 Hz grid: the report sent at 10 s carries the fix
  // of 9 s (this second's is not out yet), the one at 13.35 s (turning) the fix of 13 s; the
  // very first (0 s) the fix of 0 s. Its source time is the fix time, its UTC second the
  // fix's, and it goes out at the step it is due.
  LinkModel link;
  link.ais = AisReportingModel{};
  link.ais->quantize = false;
  LeaderReporter reporter(link, 0.05);
  const double sog = ais::knots_to_mps(12);
  std::vector<LeaderTransmission> sent;
  for (long k = 0; k <= 400; ++k) {
    const double t = static_cast<double>(k) * 0.05;
    const double rot = t >= 10.0 - 1e-9 ? kTurning : 0.0;
    if (auto r = reporter.at_step(k, k * 50 * kMs, Eigen::Vector3d(t * sog, 0, 0),
                                  Eigen::Vector2d(sog, 0), rot)) {
      sent.push_back(*r);
    }
  }
  ASSERT_GE(sent.size(), 4u);
  const std::int64_t want_transmit[] = {0, 10000 * kMs, 13350 * kMs, 16650 * kMs};
  const std::int64_t want_fix[] = {0, 9000 * kMs, 13000 * kMs, 16000 * kMs};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(sent[i].transmit_ns, want_transmit[i]) << i;
    EXPECT_EQ(sent[i].sample.source_time_ns, want_fix[i]) << i;
    ASSERT_TRUE(sent[i].utc_second);
    EXPECT_EQ(*sent[i].utc_second, ais::utc_second_of(want_fix[i])) << i;
    // The position is the fix's: x = t_fix x SOG.
    EXPECT_NEAR(sent[i].sample.eta_n.x(), static_cast<double>(want_fix[i]) * 1e-9 * sog, 1e-6) << i;
  }
  // Without 1 Hz fixes: the state at the transmission.
  link.ais->fix_on_utc_second = false;
  LeaderReporter at_once(link, 0.05);
  for (long k = 0; k <= 200; ++k) {
    const double t = static_cast<double>(k) * 0.05;
    if (auto r = at_once.at_step(k, k * 50 * kMs, Eigen::Vector3d(t * sog, 0, 0),
                                 Eigen::Vector2d(sog, 0), 0.0);
        r && k > 0) {
      EXPECT_EQ(r->sample.source_time_ns, r->transmit_ns);
      EXPECT_NEAR(r->sample.eta_n.x(), t * sog, 1e-6);
    }
  }
}

TEST(LinkConfigTest, MapsTheAisBlockIntoTheSetup) {
  const SimulationSetup s = setup_from_config(config::load_builtin_scenario(
      "ais.oc", {"link.ais.origin_latitude_deg=-33.9", "link.ais.time_stamp=arrival",
                 "link.ais.fix_on_utc_second=false"}));
  ASSERT_TRUE(s.link && s.link->ais);
  EXPECT_TRUE(s.link->ais->class_a_intervals);
  EXPECT_TRUE(s.link->ais->quantize);
  EXPECT_EQ(s.link->ais->time_stamp, AisReportingModel::TimeStamp::kArrival);
  EXPECT_FALSE(s.link->ais->fix_on_utc_second);
  const SimulationSetup d = setup_from_config(config::load_builtin_scenario("ais.oc"));
  EXPECT_EQ(d.link->ais->time_stamp, AisReportingModel::TimeStamp::kUtcSecond);
  EXPECT_TRUE(d.link->ais->fix_on_utc_second);
  EXPECT_EQ(s.link->ais->origin.latitude_deg, -33.9);
  EXPECT_DOUBLE_EQ(s.link->ais->changing_course_rate_radps, kThreshold);
  EXPECT_EQ(s.link->jitter_s, 1.0);
  EXPECT_FALSE(setup_from_config(config::load_builtin_scenario("ais.oc.10hz")).link->ais);
}

TEST(LinkConfigTest, AisPeriodNeedsFixedIntervalsAndTheControlGrid) {
  try {
    setup_from_config(config::load_builtin_scenario("ais.oc", {"link.ais.report_period_s=2"}));
    ADD_FAILURE() << "accepted a report period with class A intervals";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.field_path(), "link.ais.report_period_s") << e.what();
  }
  try {
    setup_from_config(config::load_builtin_scenario(
        "ais.oc", {"link.ais.class_a_intervals=false", "link.ais.report_period_s=0.07"}));
    ADD_FAILURE() << "accepted a period off the 20 Hz grid";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.field_path(), "link.ais.report_period_s") << e.what();
    EXPECT_NE(std::string(e.what()).find("control period"), std::string::npos);
  }
}

}  // namespace
}  // namespace alongside::sim
