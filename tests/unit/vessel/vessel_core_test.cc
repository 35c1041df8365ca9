// VesselTwin: which ThrustCommands it applies and which it drops, zero thrust when commands go
// stale, saturation by the scenario's limits, and the plant integrated exactly as sim::run
// integrates its follower (with current and force bias).
#include "services/vessel/vessel_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"

namespace alongside::vessel {
namespace {

constexpr std::uint32_t kMmsi = 257'000'002;
constexpr std::int64_t kEpochNs = 1'800'000'000'000'000'000;  // some instant in 2027
constexpr std::int64_t kTimeoutNs = 500'000'000;              // 0.5 s
constexpr std::int64_t kSecondNs = 1'000'000'000;

sim::SimulationSetup t51() { return sim::setup_from_config(config::load_scenario("t5.1")); }

ais::ThrustCommand command(std::uint64_t seq, std::int64_t t_ns, double x = 1.0,
                           std::int64_t valid_for_ns = kSecondNs) {
  ais::ThrustCommand c;
  c.vessel_mmsi = kMmsi;
  c.follower_id = 1;
  c.sequence_number = seq;
  c.source_time_ns = kEpochNs + t_ns;
  c.valid_for_ns = valid_for_ns;
  c.force_x_n = x;
  c.force_y_n = 0.5;
  c.moment_z_nm = -0.25;
  return c;
}

TEST(VesselTwin, CommandAcceptanceTable) {
  VesselTwin twin(t51(), kMmsi, kEpochNs, kTimeoutNs);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Row {
    const char* what;
    ais::ThrustCommand c;
    std::int64_t now_ns;
    CommandVerdict want;
  };
  ais::ThrustCommand other = command(1, 0);
  other.vessel_mmsi = 257'000'009;
  ais::ThrustCommand nan_x = command(1, 0, nan);
  ais::ThrustCommand inf_n = command(1, 0);
  inf_n.moment_z_nm = -inf;
  ais::ThrustCommand no_window = command(1, 0, 1.0, 0);
  const Row rows[] = {
      {"other MMSI", other, 0, CommandVerdict::kOtherMmsi},
      {"NaN surge force", nan_x, 0, CommandVerdict::kNonFinite},
      {"-inf yaw moment", inf_n, 0, CommandVerdict::kNonFinite},
      {"validity window 0", no_window, 0, CommandVerdict::kInvalid},
      {"validity over on arrival", command(1, 0), kSecondNs, CommandVerdict::kExpired},
      {"first good one", command(5, 100'000'000), 110'000'000, CommandVerdict::kAccepted},
      {"duplicate", command(5, 100'000'000), 120'000'000, CommandVerdict::kOld},
      {"older time", command(6, 90'000'000), 120'000'000, CommandVerdict::kOld},
      {"same time, lower sequence", command(4, 100'000'000), 120'000'000, CommandVerdict::kOld},
      {"newer", command(6, 120'000'000), 125'000'000, CommandVerdict::kAccepted},
      {"newer time, restarted sequence", command(0, 140'000'000), 145'000'000,
       CommandVerdict::kAccepted},
  };
  for (const Row& r : rows) {
    const CommandVerdict got = twin.offer(r.c, r.now_ns);
    EXPECT_EQ(got, r.want) << r.what << ": got " << verdict_name(got);
  }
  const CommandCounts& n = twin.counts();
  EXPECT_EQ(n.accepted, 3U);
  EXPECT_EQ(n.other_mmsi, 1U);
  EXPECT_EQ(n.non_finite, 2U);
  EXPECT_EQ(n.invalid, 1U);
  EXPECT_EQ(n.expired, 1U);
  EXPECT_EQ(n.old, 3U);
  EXPECT_EQ(n.dropped(), 8U);
  ASSERT_TRUE(twin.command().has_value());
  EXPECT_EQ(twin.command()->sequence_number, 0U);
  EXPECT_EQ(twin.command()->source_time_ns, kEpochNs + 140'000'000);
}

TEST(VesselTwin, DroppedCommandsDoNotChangeTheThrust) {
  VesselTwin twin(t51(), kMmsi, kEpochNs, kTimeoutNs);
  ASSERT_EQ(twin.offer(command(1, 0, 1.0), 0), CommandVerdict::kAccepted);
  ais::ThrustCommand other = command(2, 10'000'000, 9.0);
  other.vessel_mmsi = 257'000'001;
  EXPECT_EQ(twin.offer(other, 10'000'000), CommandVerdict::kOtherMmsi);
  EXPECT_EQ(twin.offer(command(3, 10'000'000, std::nan("")), 10'000'000),
            CommandVerdict::kNonFinite);
  const AppliedThrust a = twin.thrust_at(20'000'000);
  EXPECT_FALSE(a.stale);
  EXPECT_EQ(a.tau_b, Eigen::Vector3d(1.0, 0.5, -0.25));
}

TEST(VesselTwin, RefusesASecondFollowerWhileTheOneInCommandIsFreshThenHandsOver) {
  VesselTwin twin(t51(), kMmsi, kEpochNs, kTimeoutNs);
  ASSERT_EQ(twin.offer(command(1, 0, 1.0, 100'000'000), 0), CommandVerdict::kAccepted);
  ais::ThrustCommand intruder = command(2, 10'000'000, 9.0, 100'000'000);
  intruder.follower_id = 2;
  EXPECT_EQ(twin.offer(intruder, 10'000'000), CommandVerdict::kOtherFollower);
  EXPECT_EQ(twin.counts().other_follower, 1U);
  EXPECT_EQ(twin.counts().dropped(), 1U);
  EXPECT_DOUBLE_EQ(twin.thrust_at(20'000'000).tau_b.x(), 1.0);  // follower 1 still in command
  // Follower 1 goes quiet; once its command is stale, follower 2 may take over.
  ASSERT_FALSE(twin.fresh_at(100'000'000));
  intruder.sequence_number = 3;
  intruder.source_time_ns = kEpochNs + 150'000'000;
  EXPECT_EQ(twin.offer(intruder, 150'000'000), CommandVerdict::kAccepted);
  EXPECT_DOUBLE_EQ(twin.thrust_at(160'000'000).tau_b.x(), 9.0);
  // ... and then follower 1 is the second one.
  EXPECT_EQ(twin.offer(command(4, 170'000'000, 1.0, 100'000'000), 170'000'000),
            CommandVerdict::kOtherFollower);
  EXPECT_STREQ(verdict_name(CommandVerdict::kOtherFollower), "other_follower");
}

TEST(CommandOrigin, NamesThePreviousWriterWhenANewOneTakesCommand) {
  CommandOrigin o;
  EXPECT_EQ(o.current(), "");
  EXPECT_FALSE(o.on_applied("01.0f|0.0.1.3"));  // the first: no change
  EXPECT_FALSE(o.on_applied("01.0f|0.0.1.3"));  // the same writer
  EXPECT_EQ(o.changes(), 0U);
  const std::optional<std::string> previous = o.on_applied("02.aa|0.0.1.3");
  ASSERT_TRUE(previous);
  EXPECT_EQ(*previous, "01.0f|0.0.1.3");
  EXPECT_EQ(o.current(), "02.aa|0.0.1.3");
  EXPECT_FALSE(o.on_applied("02.aa|0.0.1.3"));
  EXPECT_EQ(o.on_applied("01.0f|0.0.1.3").value_or(""), "02.aa|0.0.1.3");  // and back
  EXPECT_EQ(o.changes(), 2U);
  // An unknown origin ("") is an origin like any other.
  EXPECT_EQ(o.on_applied("").value_or("none"), "01.0f|0.0.1.3");
}

TEST(VesselTwin, StaleBeforeTheFirstCommandAfterTheTimeoutAndAfterTheWindow) {
  VesselTwin twin(t51(), kMmsi, kEpochNs, kTimeoutNs);
  AppliedThrust a = twin.thrust_at(0);
  EXPECT_TRUE(a.stale);
  EXPECT_EQ(a.tau_b, Eigen::Vector3d::Zero());

  ASSERT_EQ(twin.offer(command(1, kSecondNs, 1.0, 10 * kSecondNs), kSecondNs),
            CommandVerdict::kAccepted);
  EXPECT_FALSE(twin.thrust_at(kSecondNs).stale);
  EXPECT_FALSE(twin.thrust_at(kSecondNs + kTimeoutNs).stale);
  a = twin.thrust_at(kSecondNs + kTimeoutNs + 1);  // timeout passed, window still open
  EXPECT_TRUE(a.stale);
  EXPECT_EQ(a.tau_b, Eigen::Vector3d::Zero());

  // A short validity window ends the command before the timeout does.
  ASSERT_EQ(twin.offer(command(2, 2 * kSecondNs, 1.0, 100'000'000), 2 * kSecondNs),
            CommandVerdict::kAccepted);
  EXPECT_FALSE(twin.thrust_at(2 * kSecondNs + 99'000'000).stale);
  EXPECT_TRUE(twin.thrust_at(2 * kSecondNs + 100'000'000).stale);
}

TEST(VesselTwin, StaleCommandsLeaveThePlantUnforced) {
  // From rest, no current, no bias: zero thrust keeps the vessel exactly where it is.
  sim::SimulationSetup setup = t51();
  setup.follower_initial.nu_b.setZero();
  VesselTwin twin(setup, kMmsi, kEpochNs, kTimeoutNs);
  ASSERT_EQ(twin.offer(command(1, 0, 2.0, 100 * kSecondNs), 0), CommandVerdict::kAccepted);
  twin.advance_to(0.5);
  const double u_pushed = twin.state().nu_b.x();
  EXPECT_GT(u_pushed, 0.0);
  twin.advance_to(3.0);  // stale from 0.5 s on: the vessel coasts down
  EXPECT_LT(twin.state().nu_b.x(), u_pushed);
  EXPECT_TRUE(twin.thrust_at(3 * kSecondNs).stale);
}

TEST(VesselTwin, SaturatesOnlyWhenTheScenarioEnablesLimits) {
  sim::SimulationSetup setup = t51();
  ASSERT_FALSE(setup.follower_thrust_limits.has_value());
  {
    VesselTwin twin(setup, kMmsi, kEpochNs, kTimeoutNs);
    ASSERT_EQ(twin.offer(command(1, 0, 50.0), 0), CommandVerdict::kAccepted);
    const AppliedThrust a = twin.thrust_at(0);
    EXPECT_FALSE(a.saturated);
    EXPECT_EQ(a.tau_b.x(), 50.0);
  }
  setup.follower_thrust_limits = model::ThrustLimits{2.0, 1.5, 1.5};
  VesselTwin twin(setup, kMmsi, kEpochNs, kTimeoutNs);
  ais::ThrustCommand c = command(1, 0, 50.0);
  c.force_y_n = -9.0;
  c.moment_z_nm = 0.5;
  ASSERT_EQ(twin.offer(c, 0), CommandVerdict::kAccepted);
  const AppliedThrust a = twin.thrust_at(0);
  EXPECT_TRUE(a.saturated);
  EXPECT_DOUBLE_EQ(a.tau_b.x(), 2.0);
  EXPECT_DOUBLE_EQ(a.tau_b.y(), -1.5);
  EXPECT_DOUBLE_EQ(a.tau_b.z(), 0.5);
}

/// t5.1 with a current, a noisy force bias and thrust limits, so every part of the follower's
/// plant path in sim::run is exercised.
sim::SimulationSetup disturbed() {
  sim::SimulationSetup s = t51();
  s.duration_s = 20.0;
  s.seed = 7;
  s.environment.current.signal_n.mean << 0.02, -0.01, 0.0;
  s.environment.current.signal_n.amplitude << 0.01, 0.01, 0.0;
  s.environment.current.signal_n.frequency_rad_s = 0.2;
  s.environment.bias_b.mean << 0.1, -0.05, 0.01;
  s.environment.bias_b.amplitude << 0.05, 0.05, 0.01;
  s.environment.bias_b.frequency_rad_s = 0.1;
  s.environment.bias_noise_sigma_b << 0.02, 0.02, 0.005;
  s.follower_thrust_limits = model::ThrustLimits{2.0, 1.5, 1.5};
  return s;
}

TEST(VesselTwin, IntegratesLikeTheSimulatorsFollower) {
  // Feed the twin each control step's applied thrust as a command and compare the states at
  // every control step: same plant, plant grid, current and bias stream.
  const sim::SimulationSetup setup = disturbed();
  VesselTwin twin(setup, kMmsi, kEpochNs, 10 * kSecondNs);
  double max_diff = 0.0;
  int samples = 0;
  std::uint64_t seq = 0;
  sim::RunOptions options;
  options.on_sample = [&](const sim::Sample& s) {
    const model::VesselState x = twin.state_at(s.t_s);
    max_diff = std::max(max_diff, (x.eta_n - s.follower.eta_n).norm());
    max_diff = std::max(max_diff, (x.nu_b - s.follower.nu_b).norm());
    const std::int64_t t_ns = std::llround(s.t_s * 1e9);
    ais::ThrustCommand c = command(seq++, t_ns, s.tau_b_applied.x(), kSecondNs);
    c.force_y_n = s.tau_b_applied.y();
    c.moment_z_nm = s.tau_b_applied.z();
    EXPECT_EQ(twin.offer(c, t_ns), CommandVerdict::kAccepted);
    ++samples;
  };
  (void)sim::run(setup, options);
  EXPECT_GT(samples, 1000);
  EXPECT_LT(max_diff, 1e-9);
}

TEST(VesselTwin, CommandsApplyFromTheirSourceTimeEvenWhenTheStateTicksAtHalfTheControlRate) {
  // The process integrates at its 50 Hz state ticks while 100 Hz commands arrive in between:
  // each command must still act from its own control step on, as in sim::run.
  const sim::SimulationSetup setup = disturbed();
  VesselTwin twin(setup, kMmsi, kEpochNs, 10 * kSecondNs);
  double max_diff = 0.0;
  int compared = 0;
  std::uint64_t seq = 0;
  sim::RunOptions options;
  options.on_sample = [&](const sim::Sample& s) {
    const std::int64_t t_ns = std::llround(s.t_s * 1e9);
    if (seq % 2 == 0) {  // a state tick: integrate up to here and compare
      const model::VesselState x = twin.state_at(s.t_s);
      max_diff = std::max(max_diff, (x.eta_n - s.follower.eta_n).norm());
      max_diff = std::max(max_diff, (x.nu_b - s.follower.nu_b).norm());
      ++compared;
    }
    ais::ThrustCommand c = command(seq++, t_ns, s.tau_b_applied.x(), kSecondNs);
    c.force_y_n = s.tau_b_applied.y();
    c.moment_z_nm = s.tau_b_applied.z();
    EXPECT_EQ(twin.offer(c, t_ns), CommandVerdict::kAccepted);
  };
  (void)sim::run(setup, options);
  EXPECT_GT(compared, 500);
  EXPECT_LT(max_diff, 1e-9);
}

TEST(VesselTwin, ACommandIsInForceFromItsSourceTimeNotBefore) {
  VesselTwin twin(t51(), kMmsi, kEpochNs, kTimeoutNs);
  ASSERT_EQ(twin.offer(command(1, 10'000'000, 1.0), 20'000'000), CommandVerdict::kAccepted);
  ASSERT_EQ(twin.offer(command(2, 20'000'000, 2.0), 20'000'000), CommandVerdict::kAccepted);
  EXPECT_TRUE(twin.thrust_at(5'000'000).stale);  // before the first command's time
  EXPECT_DOUBLE_EQ(twin.thrust_at(10'000'000).tau_b.x(), 1.0);
  EXPECT_DOUBLE_EQ(twin.thrust_at(15'000'000).tau_b.x(), 1.0);
  EXPECT_DOUBLE_EQ(twin.thrust_at(20'000'000).tau_b.x(), 2.0);
  twin.advance_to(0.1);  // the first can no longer be in force
  EXPECT_DOUBLE_EQ(twin.thrust_at(100'000'000).tau_b.x(), 2.0);
}

TEST(VesselTwin, StaleThrustRampsDownToZeroOverTheRampTime) {
  // Timeout 0.5 s, validity 10 s: stale from t = 0.5 s, zero from t = 1.5 s.
  VesselTwin twin(t51(), kMmsi, kEpochNs, 500'000'000, 1'000'000'000);
  ASSERT_EQ(twin.offer(command(1, 0, 4.0, 10 * kSecondNs), 0), CommandVerdict::kAccepted);
  EXPECT_FALSE(twin.thrust_at(400'000'000).stale);
  EXPECT_DOUBLE_EQ(twin.thrust_at(400'000'000).tau_b.x(), 4.0);
  const AppliedThrust quarter = twin.thrust_at(750'000'000);  // a quarter into the ramp
  EXPECT_TRUE(quarter.stale);
  EXPECT_TRUE(quarter.ramping);
  EXPECT_NEAR(quarter.tau_b.x(), 3.0, 1e-12);
  EXPECT_NEAR(quarter.tau_b.z(), -0.25 * 0.75, 1e-12);
  const AppliedThrust done = twin.thrust_at(1'600'000'000);
  EXPECT_TRUE(done.stale);
  EXPECT_FALSE(done.ramping);
  EXPECT_EQ(done.tau_b, Eigen::Vector3d::Zero());
  // Without a ramp time: zero at once.
  VesselTwin abrupt(t51(), kMmsi, kEpochNs, 500'000'000);
  ASSERT_EQ(abrupt.offer(command(1, 0, 4.0, 10 * kSecondNs), 0), CommandVerdict::kAccepted);
  EXPECT_EQ(abrupt.thrust_at(510'000'000).tau_b, Eigen::Vector3d::Zero());
}

TEST(VesselTwin, PredictedStateIsTheCommittedOneAndCommitsNothing) {
  const sim::SimulationSetup setup = disturbed();  // noisy bias: the stream must not move
  VesselTwin predicted(setup, kMmsi, kEpochNs, 100 * kSecondNs);
  VesselTwin committed(setup, kMmsi, kEpochNs, 100 * kSecondNs);
  for (VesselTwin* t : {&predicted, &committed}) {
    ASSERT_EQ(t->offer(command(1, 0, 1.0, 100 * kSecondNs), 0), CommandVerdict::kAccepted);
  }
  predicted.advance_to(0.95);
  const model::VesselState p = predicted.predict_state_at(1.0125);
  EXPECT_NEAR(predicted.time_s(), 0.95, 1e-12);  // nothing committed past 0.95 s
  const model::VesselState c = committed.state_at(1.0125);
  EXPECT_LT((p.eta_n - c.eta_n).norm() + (p.nu_b - c.nu_b).norm(), 1e-12);
  // And committing afterwards still gives the same trajectory (the bias stream did not move).
  EXPECT_LT((predicted.state_at(2.0).eta_n - committed.state_at(2.0).eta_n).norm(), 1e-12);
}

TEST(VesselTwin, ConstantThrustIntegratesLikeStepRk4) {
  const sim::SimulationSetup setup = disturbed();
  VesselTwin twin(setup, kMmsi, kEpochNs, 100 * kSecondNs);
  ASSERT_EQ(twin.offer(command(1, 0, 1.0, 100 * kSecondNs), 0), CommandVerdict::kAccepted);
  // The reference: sim::run's follower loop by hand, for tau = [1, 0.5, -0.25].
  const model::VesselModel m(setup.follower_params);
  std::uint64_t seed = setup.seed;
  std::uint64_t z = (seed += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  model::ForceBias bias(setup.environment.bias_b, setup.environment.bias_noise_sigma_b,
                        setup.environment.bias_clip_sigmas, z ^ (z >> 31));
  model::VesselState x = setup.follower_initial;
  const double dt = 1.0 / setup.plant_rate_hz;
  const Eigen::Vector3d tau(1.0, 0.5, -0.25);
  for (int j = 0; j < 2000; ++j) {  // 10 s
    const double tp = j * dt;
    x = model::step_rk4(m, x, tau, bias.sample(tp), setup.environment.current, tp, dt);
  }
  twin.advance_to(10.0);
  EXPECT_LT((twin.state().eta_n - x.eta_n).norm(), 1e-12);
  EXPECT_LT((twin.state().nu_b - x.nu_b).norm(), 1e-12);
}

TEST(OwnShipFix, EncodesValidWithTheStaleFlagAsNavigationStatus) {
  const ais::LocalNedFrame frame({63.45, 10.38});
  model::VesselState x;
  x.eta_n << 10.0, -5.0, 0.3;
  x.nu_b << 0.2, 0.01, 0.005;
  for (const bool stale : {false, true}) {
    const ais::Result<ais::OwnShipState> s =
        ais::encode(own_ship_fix(x, frame, kMmsi, 3, kEpochNs, stale));
    ASSERT_TRUE(s.ok());
    ASSERT_TRUE(ais::validate(s.value()).ok());
    EXPECT_EQ(s.value().position.navigation_status, stale ? 2 : 0);
    EXPECT_TRUE(s.value().linear_velocity_valid);
    EXPECT_TRUE(s.value().yaw_rate_valid);
    EXPECT_DOUBLE_EQ(s.value().surge_mps, 0.2);
    EXPECT_DOUBLE_EQ(s.value().sway_mps, 0.01);
    EXPECT_DOUBLE_EQ(s.value().yaw_rate_radps, 0.005);
    EXPECT_EQ(s.value().position.sequence_number, 3U);
    EXPECT_EQ(s.value().position.mmsi, kMmsi);
  }
}

TEST(StaticVoyageData, IsCybershipTwoAtFullScale) {
  const ais::StaticVoyageData d = static_voyage_data({kMmsi, "ALONGSIDE SUPPLY", "SUPPLY1"}, 0, 0);
  ASSERT_TRUE(ais::validate(d).ok());
  EXPECT_EQ(d.to_bow_m + d.to_stern_m, 88);  // 1.255 m * 70
  EXPECT_EQ(d.to_port_m + d.to_starboard_m, 20);
}

}  // namespace
}  // namespace alongside::vessel
