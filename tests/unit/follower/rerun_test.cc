// follower::Coordinator (the follower's control step without DDS) and follower::rerun (issue 8,
// alongside-follower --rerun): a "live" follower driven by a closed loop (the scenario's
// Cybership II plant under its own commands, the t5.x leader's sine track reported at 10 Hz),
// every sample delivered with a random latency and captured as a record::Voyage in arrival
// order, re-run offline and compared.
#include "services/follower/rerun.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/config/scenario_loader.h"
#include "common/model/plant.h"
#include "common/record/voyage.h"
#include "common/sim/scenario_setup.h"
#include "services/follower/coordinator.h"
#include "tests/unit/follower/live_follower.h"

namespace alongside::follower {
namespace {

using namespace live;  // NOLINT(google-build-using-namespace): the tests' own harness

void expect_identical(const RerunResult& r, const LiveRun& live) {
  EXPECT_EQ(r.compared, live.commands);
  EXPECT_EQ(r.missing_in_rerun, 0U);
  EXPECT_EQ(r.extra_in_rerun, 0U);
  EXPECT_EQ(r.max_abs_diff_x_n, 0.0);
  EXPECT_EQ(r.max_abs_diff_y_n, 0.0);
  EXPECT_EQ(r.max_abs_diff_z_nm, 0.0);
  EXPECT_EQ(r.rms_diff_x_n, 0.0);
  EXPECT_FALSE(r.first_divergence_sequence);
  EXPECT_EQ(r.mode_mismatches, 0U);
  EXPECT_EQ(r.statuses_compared, live.voyage.coordination_statuses.size());
  EXPECT_TRUE(r.within_tolerance()) << rerun_table(r);
  EXPECT_TRUE(r.notes.empty()) << rerun_table(r);
}

TEST(Rerun, TheSameBuildReproducesEveryCommandExactly) {
  const FollowerConfig config = base_config();
  const LiveRun live = run_live(config, {});
  ASSERT_GT(live.commands, 5000U);
  // The latencies put some reports past their step: the bounds, not arrival at t_k, decide.
  EXPECT_GT(live.late_reports, 50U);
  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
  EXPECT_EQ(r.runs, 1U);
  // Status 0 is step 0: the re-run starts there, as the live loop did.
  EXPECT_EQ(r.steps, live.voyage.thrust_commands.back().sample.sequence_number + 1);
  const nlohmann::json j = nlohmann::json::parse(rerun_json(r));
  EXPECT_TRUE(j.at("within_tolerance").get<bool>());
  EXPECT_EQ(j.at("compared").get<std::size_t>(), live.commands);
  EXPECT_TRUE(j.at("first_divergence_sequence").is_null());
  EXPECT_NE(rerun_table(r).find("result: within tolerance"), std::string::npos);
}

TEST(Rerun, OneChangedGainIsFoundAsADivergence) {
  const FollowerConfig config = base_config();
  const LiveRun live = run_live(config, lasting(20.0));
  FollowerConfig changed = config;
  changed.setup.gains.kp(0, 0) *= 1.05;
  const RerunResult r = rerun(live.voyage, changed, 1e-6);
  EXPECT_FALSE(r.within_tolerance());
  EXPECT_GT(r.diverged, 0U);
  ASSERT_TRUE(r.first_divergence_sequence);
  EXPECT_GE(*r.first_divergence_sequence,
            live.voyage.thrust_commands.front().sample.sequence_number);
  EXPECT_GT(r.max_abs_diff_x_n, 1e-6);
  ASSERT_FALSE(r.divergences.empty());
  EXPECT_EQ(r.divergences.front().sequence_number, *r.first_divergence_sequence);
  const nlohmann::json j = nlohmann::json::parse(rerun_json(r));
  EXPECT_FALSE(j.at("within_tolerance").get<bool>());
  EXPECT_EQ(j.at("first_divergence_sequence").get<std::uint64_t>(), *r.first_divergence_sequence);
  // A loose enough tolerance accepts it (relative above 1 N).
  EXPECT_TRUE(rerun(live.voyage, changed, 10.0).within_tolerance());
}

TEST(Rerun, ASetpointMidRunIsReproducedAndWithoutItTheRunDiverges) {
  const FollowerConfig config = base_config();
  ais::StationSetpoint other;  // another vessel's: taken (counted) and ignored
  other.vessel_mmsi = kOtherVesselMmsi;
  other.leader_mmsi = kIds.leader_mmsi;
  other.sequence_number = 1;
  other.action = ais::StationAction::kSetStation;
  other.distance_m = 3.0;
  ais::StationSetpoint ours = other;
  ours.vessel_mmsi = kIds.vessel_mmsi;
  ours.sequence_number = 7;
  ours.distance_m = config.setup.reference.distance_m * 1.5;
  ours.bearing_rad = config.setup.reference.bearing_rad;
  ours.heading_offset_rad = config.setup.reference.heading_offset_rad;
  LiveOptions opt;
  opt.duration_s = 40.0;
  opt.setpoints = {{12.0, other}, {20.0051, ours}};
  const LiveRun live = run_live(config, opt);
  ASSERT_EQ(live.setpoints_applied, 1U);
  ASSERT_EQ(live.voyage.station_setpoints.size(), 2U);
  EXPECT_EQ(live.voyage.thrust_commands.back().sample.setpoints_taken, 2U);

  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
  EXPECT_EQ(r.setpoints_applied, 1U);

  record::Voyage without = live.voyage;
  without.station_setpoints.pop_back();
  const RerunResult w = rerun(without, config, 0.0);
  EXPECT_FALSE(w.within_tolerance());
  ASSERT_TRUE(w.first_divergence_sequence);
  // Identical up to the step after it arrived (20.0051 s: step 2001 at 100 Hz), where the glide
  // begins (smoothly: the first steps differ by little).
  EXPECT_GE(*w.first_divergence_sequence, 2001U);
  EXPECT_LE(*w.first_divergence_sequence, 2005U);
  EXPECT_GT(w.max_abs_diff_x_n + w.max_abs_diff_y_n, 1e-3);
  EXPECT_EQ(w.setpoints_applied, 0U);
  EXPECT_FALSE(w.notes.empty());  // the missing setpoint is named
}

TEST(Rerun, AReplayedOldSetpointIsDroppedLiveAndInTheRerunAlike) {
  const FollowerConfig config = base_config();
  ais::StationSetpoint replayed;
  replayed.vessel_mmsi = kIds.vessel_mmsi;
  replayed.leader_mmsi = kIds.leader_mmsi;
  replayed.sequence_number = 3;
  replayed.action = ais::StationAction::kSetStation;
  replayed.distance_m = config.setup.reference.distance_m * 1.5;
  replayed.bearing_rad = config.setup.reference.bearing_rad;
  replayed.heading_offset_rad = config.setup.reference.heading_offset_rad;
  LiveOptions opt;
  opt.duration_s = 30.0;
  // Recorded 2 minutes ago and sent again at 20 s: the follower must not take it.
  opt.setpoints = {{20.0051, replayed, 120.0}};
  const LiveRun live = run_live(config, opt);
  EXPECT_EQ(live.setpoints_applied, 0U);
  EXPECT_EQ(live.voyage.thrust_commands.back().sample.setpoints_taken, 1U);
  // The re-run feeds the log time as now: the same verdict, the same thrust.
  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
  EXPECT_EQ(r.setpoints_applied, 0U);

  // Stamped within max_age_s of its arrival: applied, live and in the re-run.
  opt.setpoints = {{20.0051, replayed, config.limits.max_age_s - 0.5}};
  const LiveRun fresh = run_live(config, opt);
  EXPECT_EQ(fresh.setpoints_applied, 1U);
  const RerunResult rf = rerun(fresh.voyage, config, 0.0);
  expect_identical(rf, fresh);
  EXPECT_EQ(rf.setpoints_applied, 1U);
}

TEST(Coordinator, CarriesASetpointsOriginToItsOutcomeAndDropsOldSamples) {
  const FollowerConfig config = base_config();
  const ais::LocalNedFrame frame(config.origin);
  Coordinator coord(config, frame);
  const std::int64_t now = kEpochNs + 10'000'000'000;
  ais::StationSetpoint s;
  s.vessel_mmsi = kIds.vessel_mmsi;
  s.leader_mmsi = kIds.leader_mmsi;
  s.sequence_number = 1;
  s.action = ais::StationAction::kSetStation;
  s.distance_m = config.setup.reference.distance_m;
  s.bearing_rad = config.setup.reference.bearing_rad;
  s.source_time_ns = now - 60'000'000'000;  // a minute old
  const auto old = coord.on_setpoint(s, now, "writer-a");
  ASSERT_FALSE(old);
  EXPECT_EQ(*old.reason, Reject::kTooOld);
  EXPECT_EQ(coord.setpoints_taken(), 1U);
  s.sequence_number = 2;
  s.source_time_ns = now - 10'000'000;
  ASSERT_TRUE(coord.on_setpoint(s, now, "writer-b"));
  const StepOutput out = coord.step(1000, now);
  ASSERT_EQ(out.setpoints.size(), 1U);
  EXPECT_EQ(out.setpoints[0].origin, "writer-b");
  EXPECT_EQ(out.setpoints[0].setpoint.sequence_number, 2U);

  // A leader report recorded minutes ago, as the first report there is: too old.
  const SineTrack track;
  ais::PositionReport rep = leader_report(frame, track, 0, 0);
  const auto stale = coord.on_report(rep, kEpochNs + 300'000'000'000);
  ASSERT_FALSE(stale);
  EXPECT_EQ(*stale.reason, Reject::kTooOld);
  EXPECT_FALSE(coord.newest_leader());
  EXPECT_TRUE(coord.on_report(rep, kEpochNs + 20'000'000));
}

TEST(Rerun, ADroppedReportStretchCoastsGoesSafeAndRejoinsTheSameWay) {
  const FollowerConfig config = base_config();
  LiveOptions opt;
  opt.duration_s = 70.0;
  opt.drop_reports = std::pair{30.0, 42.0};
  const LiveRun live = run_live(config, opt);
  const auto entered = [&](ais::CoordinationMode m) {
    return std::count(live.modes_entered.begin(), live.modes_entered.end(), m);
  };
  ASSERT_GE(entered(ais::CoordinationMode::kPredicting), 1);
  ASSERT_GE(entered(ais::CoordinationMode::kSafe), 1);
  ASSERT_GE(entered(ais::CoordinationMode::kReentering), 1);
  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
}

TEST(Rerun, SlowDownStepsWithoutCommandsAreSteppedToo) {
  FollowerConfig config = base_config();
  config.modes.safe_policy = SafePolicy::kSlowDown;
  config.modes.slow_down_s = 2.0;
  LiveOptions opt;
  opt.duration_s = 60.0;
  opt.drop_reports = std::pair{20.0, 36.0};
  const LiveRun live = run_live(config, opt);
  // A gap in the commands: SAFE ramped the thrust to zero and stopped commanding.
  const std::uint64_t first = *live.commanded.begin(), last = *live.commanded.rbegin();
  ASSERT_LT(live.commanded.size(), last - first + 1 - 100);
  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
  EXPECT_EQ(r.steps, last + 1);
}

// The recorder logged the first report and own states at their arrival; the follower's readers
// handed them over only 35 ms later (matched after their writers). The live follower stepped
// without commanding until then; the re-run must not command (and start its estimator) at a
// step where the live one could not have, or every later command differs.
TEST(Rerun, SamplesTheFollowerGotLateAtItsStartAreNotFedEarly) {
  const FollowerConfig config = base_config();
  LiveOptions opt = lasting(20.0);
  opt.first_samples_late_s = 0.035;
  const LiveRun live = run_live(config, opt);
  ASSERT_FALSE(live.commanded.empty());
  // The live follower's first command came after its first steps (status 0 is step 0).
  ASSERT_GE(*live.commanded.begin(), 3U);
  const RerunResult r = rerun(live.voyage, config, 0.0);
  EXPECT_EQ(r.extra_in_rerun, 0U) << rerun_table(r);
  EXPECT_EQ(r.missing_in_rerun, 0U) << rerun_table(r);
  EXPECT_EQ(r.compared, live.commands);
  EXPECT_EQ(r.max_abs_diff_x_n, 0.0) << rerun_table(r);
  EXPECT_EQ(r.max_abs_diff_y_n, 0.0) << rerun_table(r);
  EXPECT_EQ(r.max_abs_diff_z_nm, 0.0) << rerun_table(r);
  EXPECT_TRUE(r.within_tolerance()) << rerun_table(r);
}

TEST(Rerun, ALateJoinAndARestartAreTwoRunsEachReproduced) {
  const FollowerConfig config = base_config();
  LiveOptions opt;
  opt.duration_s = 45.0;
  // The recording starts with the fleet; the follower joins 3 s late, is killed at 20 s and
  // a new instance joins at 21.5 s.
  opt.instances = {{3.0, 20.0}, {21.5, 45.0}};
  const LiveRun live = run_live(config, opt);
  ASSERT_GE(std::count(live.modes_entered.begin(), live.modes_entered.end(),
                       ais::CoordinationMode::kReentering),
            2);  // both joined a running fleet: rejoining from the measured state
  ASSERT_EQ(live.voyage.coordination_statuses.front().sample.sequence_number, 0U);
  const RerunResult r = rerun(live.voyage, config, 0.0);
  expect_identical(r, live);
  EXPECT_EQ(r.runs, 2U);

  // Fed from the log's start instead (the samples before it started, which it never heard),
  // the first run's start is not reproduced: the window matters.
  record::Voyage no_status0 = live.voyage;
  std::erase_if(no_status0.coordination_statuses, [](const auto& s) {
    return s.sample.sequence_number == 0 && s.sample.follower_id == 4242;
  });
  const RerunResult w = rerun(no_status0, config, 0.0);
  EXPECT_FALSE(w.within_tolerance());
  ASSERT_FALSE(w.notes.empty());
  EXPECT_NE(w.notes.front().find("sequence_number 0) is not in the log"), std::string::npos)
      << w.notes.front();
}

TEST(Rerun, WrongRateNoCommandsAndAnotherRunAreNamed) {
  const FollowerConfig config = base_config();
  const LiveRun live = run_live(config, lasting(5.0));

  FollowerConfig other_vessel = config;
  other_vessel.ids.vessel_mmsi = kOtherVesselMmsi;
  const RerunResult none = rerun(live.voyage, other_vessel, 0.0);
  EXPECT_EQ(none.compared, 0U);
  EXPECT_FALSE(none.within_tolerance());
  ASSERT_EQ(none.notes.size(), 1U);
  EXPECT_NE(none.notes[0].find("no ThrustCommand of vessel_mmsi=257000009"), std::string::npos);

  FollowerConfig slow = config;
  slow.period_ns *= 2;
  const RerunResult rate = rerun(live.voyage, slow, 0.0);
  EXPECT_EQ(rate.compared, 0U);
  EXPECT_FALSE(rate.within_tolerance());
  ASSERT_FALSE(rate.notes.empty());
  EXPECT_NE(rate.notes[0].find("control rate differs"), std::string::npos) << rate.notes[0];

  // A second follower instance's commands in the same log: a run of its own, also reproduced.
  record::Voyage two = live.voyage;
  for (auto c : live.voyage.thrust_commands) {
    c.sample.follower_id = 777;
    two.thrust_commands.push_back(c);
  }
  for (auto s : live.voyage.coordination_statuses) {
    s.sample.follower_id = 777;
    two.coordination_statuses.push_back(s);
  }
  const RerunResult both = rerun(two, config, 0.0);
  EXPECT_EQ(both.runs, 2U);
  EXPECT_EQ(both.compared, 2 * live.commands);
  EXPECT_TRUE(both.within_tolerance()) << rerun_table(both);
}

TEST(Rerun, ToleranceIsAbsoluteBelowOneAndRelativeAbove) {
  EXPECT_TRUE(within_tolerance(0.75, 0.5, 0.25));
  EXPECT_FALSE(within_tolerance(0.7501, 0.5, 0.25));
  EXPECT_TRUE(within_tolerance(-0.25, 0.0, 0.25));
  EXPECT_TRUE(within_tolerance(100.0 + 0.099, 100.0, 1e-3));
  EXPECT_FALSE(within_tolerance(100.0 + 0.11, 100.0, 1e-3));
  EXPECT_TRUE(within_tolerance(-3.0, -3.0, 0.0));
  EXPECT_FALSE(within_tolerance(std::nan(""), 1.0, 1.0));
}

}  // namespace
}  // namespace alongside::follower
