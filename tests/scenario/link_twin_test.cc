// The offline twin's link model (common/sim/link_model.h, SimulationSetup::link) against the
// one-process fleet twin (tests/scenario/fleet_twin_test.cc: the leader, vessel and follower
// cores on AIS messages at 10 Hz / 50 Hz): with the same sampling and the same dead reckoning
// (common/control/dead_reckoning.h) sim::run must see what the fleet's follower sees. Then what
// losses, bursts and blackouts cost, with the bounds measured here (issue 5).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/config/scenario_loader.h"
#include "common/control/dead_reckoning.h"
#include "common/control/reference_vehicle.h"
#include "common/model/angles.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "services/follower/follower_core.h"
#include "services/leader/leader_core.h"
#include "services/vessel/vessel_core.h"
#include "tests/scenario/fleet_twin.h"

namespace alongside {
namespace {

constexpr double kSteadyFromS = 150.0;

// The 10 Hz AIS / 50 Hz own-state link of the fleet twin and of the default deployment.
const std::vector<std::string> kFleetLink = {"link.report_period_s=0.1",
                                             "link.own_state_period_s=0.02"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

sim::Summary run(const std::string& id, const std::vector<std::string>& overrides) {
  sim::RunOptions options;
  options.steady_from_s = kSteadyFromS;
  return sim::run(sim::setup_from_config(config::load_builtin_scenario(id, overrides)), options);
}

// The fleet twin of tests/scenario/fleet_twin_test.cc: steady RMS and max from kSteadyFromS.
testing::TwinResult run_fleet_twin(const sim::SimulationSetup& setup,
                                   follower::BetweenSamples between) {
  return testing::run_fleet_twin(setup, kSteadyFromS, between);
}

TEST(LinkTwin, NoLinkIsTheSimulatorAsBefore) {
  // The summary of t5.1 as the simulator had it before the link model existed
  // (docs/results/robustness, "ideal": 0.009445 m max, 0.00564 m RMS, settled at 13.65 s).
  const sim::Summary none = run("t5.1", {});
  EXPECT_FALSE(none.link);
  EXPECT_DOUBLE_EQ(none.max_position_error_m, 0.009445372729754618);
  EXPECT_DOUBLE_EQ(none.rms_position_error_m, 0.005640314892190932);
  EXPECT_DOUBLE_EQ(none.max_heading_error_rad, 0.0013421470221199883);
  ASSERT_TRUE(none.settling_time_s);
  EXPECT_NEAR(*none.settling_time_s, 13.65, 1e-9);
  // An exact link at every step is the same run, bit for bit (its draws are its own).
  const sim::Summary exact = run("t5.1", {"link.report_period_s=0"});
  ASSERT_TRUE(exact.link);
  EXPECT_EQ(exact.link->accepted, 30001);
  EXPECT_EQ(exact.max_position_error_m, none.max_position_error_m);
  EXPECT_EQ(exact.rms_position_error_m, none.rms_position_error_m);
  EXPECT_EQ(exact.thrust_energy_j, none.thrust_energy_j);
  // And with noise on (the measurement streams are drawn in the same order).
  const std::vector<std::string> noise = {"environment.measurement.noise_sigma_n.x=0.02",
                                          "environment.measurement.noise_sigma_n.y=0.02"};
  EXPECT_EQ(run("t5.1", with(noise, {"link.loss.rate=0"})).rms_position_error_m,
            run("t5.1", noise).rms_position_error_m);
}

class LinkTwinVsFleet : public ::testing::TestWithParam<std::string> {};

TEST_P(LinkTwinVsFleet, TenHertzExtrapolatedMatchesTheFleetTwin) {
  const sim::SimulationSetup setup =
      sim::setup_from_config(config::load_builtin_scenario(GetParam()));
  const testing::TwinResult fleet = run_fleet_twin(setup, follower::BetweenSamples::kExtrapolate);
  const sim::Summary twin = run(GetParam(), kFleetLink);
  const sim::Summary exact = run(GetParam(), {});
  std::cout << "[ " << GetParam() << " ] link twin rms " << twin.rms_position_error_m * 1e3
            << " mm max " << twin.max_position_error_m * 1e3 << " mm; fleet twin rms "
            << fleet.rms_position_error_m * 1e3 << " mm max " << fleet.max_position_error_m * 1e3
            << " mm; no link rms " << exact.rms_position_error_m * 1e3 << " mm\n";
  EXPECT_NEAR(twin.rms_position_error_m, fleet.rms_position_error_m,
              0.03 * fleet.rms_position_error_m);
  EXPECT_NEAR(twin.max_position_error_m, fleet.max_position_error_m,
              0.05 * fleet.max_position_error_m);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, LinkTwinVsFleet, ::testing::Values("t3.3", "t5.1"));

TEST(LinkTwin, HoldingTenHertzReportsLosesTheOutputFeedbackFormation) {
  // As the fleet twin shows (fleet_twin_test.cc): zero innovation at 9 steps of 10.
  const sim::Summary held = run("t3.3", with(kFleetLink, {"link.between_samples=hold"}));
  std::cout << "[ t3.3 ] HOLD at 10 Hz: rms " << held.rms_position_error_m << " m\n";
  EXPECT_GT(held.rms_position_error_m, 0.1);
}

TEST(LinkTwin, ThirtyPercentBernoulliLossAtTenHertz) {
  for (const char* id : {"t3.3", "t5.1", "t5.2"}) {
    const sim::Summary base = run(id, kFleetLink);
    const sim::Summary lossy = run(id, with(kFleetLink, {"link.loss.rate=0.3"}));
    const double growth = lossy.rms_position_error_m / base.rms_position_error_m - 1.0;
    std::cout << "[ " << id << " ] 30 % Bernoulli loss: rms " << base.rms_position_error_m * 1e3
              << " -> " << lossy.rms_position_error_m * 1e3 << " mm (" << growth * 100
              << " %), max " << base.max_position_error_m * 1e3 << " -> "
              << lossy.max_position_error_m * 1e3 << " mm; lost " << lossy.link->lost << " of "
              << lossy.link->sent << "\n";
    EXPECT_NEAR(static_cast<double>(lossy.link->lost) / static_cast<double>(lossy.link->sent), 0.3,
                0.03);
    // Measured: +0.9 % (t3.3), +0.8 % (t5.1), +0.01 % (t5.2); the target for the
    // distributed system is < 25 %.
    EXPECT_LT(growth, 0.05) << id;
  }
}

TEST(LinkTwin, TwoSecondBlackout) {
  // Reports stop for 2 s at t = 200 s, in the steady window. Excursion = steady max error.
  for (const char* id : {"t3.3", "t5.1", "t5.2"}) {
    const sim::Summary base = run(id, kFleetLink);
    const sim::Summary out = run(
        id, with(kFleetLink, {"link.blackouts[0].start_s=200", "link.blackouts[0].duration_s=2"}));
    std::cout << "[ " << id << " ] 2 s blackout: max " << base.max_position_error_m * 1e3 << " -> "
              << out.max_position_error_m * 1e3 << " mm, rms " << out.rms_position_error_m * 1e3
              << " mm\n";
    EXPECT_EQ(out.link->blacked_out, 20);
    // Measured: 92 mm (t3.3), 23 mm (t5.1), 52 mm (t5.2, unchanged); the target 0.2 m.
    EXPECT_LT(out.max_position_error_m, 0.12) << id;
  }
}

TEST(LinkTwin, DeadReckoningIsTheFollowersOwn) {
  // control::leader_pose_at / own_pose_at / extrapolated_leader_pose on PoseSample against the
  // follower's functions on LeaderFix / OwnFix (the mapping the follower's switch will use).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::bernoulli_distribution coin(0.5);
  for (int i = 0; i < 2000; ++i) {
    follower::LeaderFix a, b;
    a.source_time_ns = 1'000'000'000 + static_cast<std::int64_t>(u(rng) * 1e8);
    b.source_time_ns = a.source_time_ns + (coin(rng) ? 100'000'000 : 0);
    a.eta_n = {u(rng), u(rng), u(rng) + 3};
    b.eta_n = {u(rng), u(rng), u(rng) + 3};
    if (coin(rng)) b.ground_velocity_n = Eigen::Vector2d(u(rng), u(rng));
    if (coin(rng)) b.rate_of_turn_radps = u(rng) * 0.1;
    const auto sample = [](const follower::LeaderFix& f) {
      return control::PoseSample{f.source_time_ns, f.eta_n, f.ground_velocity_n,
                                 f.rate_of_turn_radps, std::nullopt};
    };
    const std::optional<follower::LeaderFix> prev =
        coin(rng) ? std::optional<follower::LeaderFix>(a) : std::nullopt;
    const std::optional<control::PoseSample> prev_s =
        prev ? std::optional<control::PoseSample>(sample(*prev)) : std::nullopt;
    const std::int64_t now = b.source_time_ns + static_cast<std::int64_t>(u(rng) * 2e8);
    EXPECT_EQ(control::leader_pose_at(sample(b), prev_s, now),
              follower::leader_pose_at(b, prev, now));

    follower::OwnFix oa, ob;
    oa.source_time_ns = a.source_time_ns;
    ob.source_time_ns = b.source_time_ns;
    oa.eta_n = a.eta_n;
    ob.eta_n = b.eta_n;
    if (coin(rng)) ob.eta_dot_n = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const auto own_sample = [](const follower::OwnFix& f) {
      return control::PoseSample{f.source_time_ns, f.eta_n, std::nullopt, std::nullopt,
                                 f.eta_dot_n};
    };
    const std::optional<follower::OwnFix> oprev =
        coin(rng) ? std::optional<follower::OwnFix>(oa) : std::nullopt;
    const std::optional<control::PoseSample> oprev_s =
        oprev ? std::optional<control::PoseSample>(own_sample(*oprev)) : std::nullopt;
    EXPECT_EQ(control::own_pose_at(own_sample(ob), oprev_s, now),
              follower::own_pose_at(ob, oprev, now));

    // between_samples (kExtrapolate) on the leader is extrapolated_leader_pose or unchanged.
    control::CoordinationMeasurements m;
    m.leader_eta_n = Eigen::Vector3d(9, 9, 9);
    follower::between_samples(m, follower::BetweenSamples::kExtrapolate, now, b, prev, ob, oprev);
    const auto p = control::extrapolated_leader_pose(sample(b), prev_s, now);
    EXPECT_EQ(*m.leader_eta_n, p.value_or(Eigen::Vector3d(9, 9, 9)));
    EXPECT_EQ(m.follower_eta_n, control::own_pose_at(own_sample(ob), oprev_s, now));
  }
}

}  // namespace
}  // namespace alongside
