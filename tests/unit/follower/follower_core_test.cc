// follower_core: which samples reach the scheme and why not, the measurements of one step,
// the error in the leader's frame, and the command / status the follower publishes.
#include "services/follower/follower_core.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"

namespace alongside::follower {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr Identity kIds{257'000'001, 257'000'002};
const ais::LocalNedFrame& frame() {
  static const ais::LocalNedFrame f(ais::GeoPoint{63.45, 10.38});
  return f;
}

/// A valid report of `mmsi` at NED [n, e] with heading psi (frame angles).
ais::PositionReport report(std::uint32_t mmsi, std::uint64_t seq, double n, double e, double psi) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = 1'000'000'000 + static_cast<std::int64_t>(seq) * 100'000'000;
  fix.sog_mps = 0.0;
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(n, e));
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame().heading_at(p, psi));
  const auto r = ais::encode(fix);
  EXPECT_TRUE(r.ok());
  return r.value();
}

ais::OwnShipState own_state(std::uint64_t seq, double n, double e, double psi,
                            bool velocity = true) {
  ais::OwnShipState s;
  s.position = report(kIds.vessel_mmsi, seq, n, e, psi);
  s.linear_velocity_valid = velocity;
  s.yaw_rate_valid = velocity;
  s.surge_mps = 1.0;
  s.sway_mps = 0.0;
  s.yaw_rate_radps = 0.1;
  return s;
}

TEST(SampleGate, AcceptsTheLeaderInTheFrame) {
  SampleGate gate(frame(), kIds);
  const auto v = gate.accept(report(kIds.leader_mmsi, 0, 10.0, -5.0, kPi / 2));
  ASSERT_TRUE(v) << v.detail;
  EXPECT_NEAR(v.value->eta_n.x(), 10.0, 1e-6);
  EXPECT_NEAR(v.value->eta_n.y(), -5.0, 1e-6);
  EXPECT_NEAR(v.value->eta_n.z(), kPi / 2, 1e-9);
  EXPECT_EQ(gate.leader_counts().accepted, 1U);
}

struct Case {
  const char* name;
  ais::PositionReport r;
  Reject want;
};

TEST(SampleGate, RejectsEachReasonAndCountsIt) {
  SampleGate gate(frame(), kIds);
  ASSERT_TRUE(gate.accept(report(kIds.leader_mmsi, 5, 0, 0, 0)));
  auto lat95 = report(kIds.leader_mmsi, 6, 0, 0, 0);
  lat95.latitude_deg = 95.0;
  auto nan_sog = report(kIds.leader_mmsi, 6, 0, 0, 0);
  nan_sog.sog_kn = std::numeric_limits<double>::quiet_NaN();
  auto inf_lon = report(kIds.leader_mmsi, 6, 0, 0, 0);
  inf_lon.longitude_deg = std::numeric_limits<double>::infinity();
  auto no_pos = report(kIds.leader_mmsi, 6, 0, 0, 0);
  no_pos.latitude_deg = ais::kLatitudeNotAvailableDeg;
  auto no_heading = report(kIds.leader_mmsi, 6, 0, 0, 0);
  no_heading.true_heading_deg = ais::kHeadingNotAvailableDeg;
  auto older_time = report(kIds.leader_mmsi, 6, 0, 0, 0);
  older_time.source_time_ns = 1;
  const Case cases[] = {
      {"latitude 95", lat95, Reject::kInvalid},
      {"NaN SOG", nan_sog, Reject::kInvalid},
      {"inf longitude", inf_lon, Reject::kInvalid},
      {"n/a position", no_pos, Reject::kNoPosition},
      {"n/a heading", no_heading, Reject::kNoHeading},
      {"stranger", report(999'000'001, 6, 0, 0, 0), Reject::kUnexpectedMmsi},
      {"own vessel's AIS", report(kIds.vessel_mmsi, 6, 0, 0, 0), Reject::kOwnVessel},
      {"duplicate", report(kIds.leader_mmsi, 5, 0, 0, 0), Reject::kDuplicate},
      {"older sequence", report(kIds.leader_mmsi, 4, 0, 0, 0), Reject::kOutOfOrder},
      {"older source time", older_time, Reject::kOutOfOrder},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto v = gate.accept(c.r);
    EXPECT_FALSE(v);
    ASSERT_TRUE(v.reason.has_value());
    EXPECT_EQ(*v.reason, c.want) << reject_name(*v.reason);
  }
  const StreamCounts& n = gate.leader_counts();
  EXPECT_EQ(n.accepted, 1U);
  EXPECT_EQ(n.of(Reject::kInvalid), 3U);
  EXPECT_EQ(n.of(Reject::kNoPosition), 1U);
  EXPECT_EQ(n.of(Reject::kNoHeading), 1U);
  EXPECT_EQ(n.of(Reject::kUnexpectedMmsi), 1U);
  EXPECT_EQ(n.of(Reject::kOwnVessel), 1U);
  EXPECT_EQ(n.of(Reject::kDuplicate), 1U);
  EXPECT_EQ(n.of(Reject::kOutOfOrder), 2U);
  EXPECT_EQ(n.errors(), 9U);  // own-vessel reports are not errors
  // The invalid one names the field.
  EXPECT_NE(gate.accept(lat95).detail.find("latitude_deg"), std::string::npos);
  // Still accepting newer ones, with the gap counted as lost.
  ASSERT_TRUE(gate.accept(report(kIds.leader_mmsi, 8, 0, 0, 0)));
  EXPECT_EQ(gate.leader_counts().lost, 2U);
}

TEST(SampleGate, OneJumpIsAnOutlierAConsistentRunReanchorsAndTheFutureIsDropped) {
  SampleGate gate(frame(), kIds);  // default limits: 1 m/s^2, 0.5 m tolerance, 3 to re-anchor
  ASSERT_TRUE(gate.accept(report(kIds.leader_mmsi, 1, 0.0, 0.0, 0.1)));
  ASSERT_TRUE(gate.accept(report(kIds.leader_mmsi, 2, 0.01, 0.0, 0.1)));
  // A corrupted (or spoofed) report 5 m away 0.1 s later: no leader does that.
  const Verdict<LeaderFix> jump = gate.accept(report(kIds.leader_mmsi, 3, 5.0, 0.0, 0.1));
  ASSERT_FALSE(jump);
  EXPECT_EQ(*jump.reason, Reject::kOutlier);
  EXPECT_NE(jump.detail.find("m off the track"), std::string::npos) << jump.detail;
  // The track goes on where it was.
  ASSERT_TRUE(gate.accept(report(kIds.leader_mmsi, 4, 0.02, 0.0, 0.1)));
  // Three in a row that agree with each other: the leader really is over there.
  EXPECT_EQ(*gate.accept(report(kIds.leader_mmsi, 5, 20.0, 0.0, 0.1)).reason, Reject::kOutlier);
  EXPECT_EQ(*gate.accept(report(kIds.leader_mmsi, 6, 20.0, 0.0, 0.1)).reason, Reject::kOutlier);
  const Verdict<LeaderFix> anchored = gate.accept(report(kIds.leader_mmsi, 7, 20.0, 0.0, 0.1));
  ASSERT_TRUE(anchored) << anchored.detail;
  EXPECT_NEAR(anchored.value->eta_n.x(), 20.0, 1e-6);
  EXPECT_EQ(gate.leader_counts().of(Reject::kOutlier), 3U);

  // Stamped 2 s ahead of the receiver's now: dropped (tolerance 0.5 s); 0.2 s ahead: fine.
  const ais::PositionReport ahead = report(kIds.leader_mmsi, 8, 20.0, 0.0, 0.1);
  const Verdict<LeaderFix> future = gate.accept(ahead, ahead.source_time_ns - 2'000'000'000);
  ASSERT_FALSE(future);
  EXPECT_EQ(*future.reason, Reject::kFuture);
  EXPECT_TRUE(gate.accept(ahead, ahead.source_time_ns - 200'000'000));
  EXPECT_EQ(gate.leader_counts().errors(), 4U);
}

TEST(SampleGate, OwnStateRotatesBodyVelocityToNed) {
  SampleGate gate(frame(), kIds);
  const auto v = gate.accept(own_state(0, 1.0, 2.0, kPi / 2));  // heading east
  ASSERT_TRUE(v) << v.detail;
  ASSERT_TRUE(v.value->eta_dot_n.has_value());
  EXPECT_NEAR(v.value->eta_dot_n->x(), 0.0, 1e-9);  // surge 1 m/s heading east: E_dot = 1
  EXPECT_NEAR(v.value->eta_dot_n->y(), 1.0, 1e-9);
  EXPECT_NEAR(v.value->eta_dot_n->z(), 0.1, 1e-12);
  const auto no_vel = gate.accept(own_state(1, 1.0, 2.0, 0.0, false));
  ASSERT_TRUE(no_vel);
  EXPECT_FALSE(no_vel.value->eta_dot_n.has_value());
  auto stranger = own_state(2, 0, 0, 0);
  stranger.position.mmsi = kIds.leader_mmsi;
  EXPECT_EQ(gate.accept(stranger).reason, Reject::kUnexpectedMmsi);
  auto bad = own_state(2, 0, 0, 0);
  bad.surge_mps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(gate.accept(bad).reason, Reject::kInvalid);
  EXPECT_EQ(gate.accept(own_state(1, 0, 0, 0)).reason, Reject::kDuplicate);
}

TEST(SetpointGate, ChecksFieldsVesselLeaderAndOrder) {
  SetpointGate gate(kIds);
  ais::StationSetpoint s;
  s.vessel_mmsi = kIds.vessel_mmsi;
  s.leader_mmsi = kIds.leader_mmsi;
  s.sequence_number = 3;
  s.distance_m = 2.0;
  s.bearing_rad = -kPi / 2;
  const auto ok = gate.accept(s);
  ASSERT_TRUE(ok) << ok.detail;
  EXPECT_DOUBLE_EQ(ok.value->distance_m, 2.0);
  EXPECT_EQ(gate.accept(s).reason, Reject::kDuplicate);
  auto other = s;
  other.vessel_mmsi = 257'000'009;
  EXPECT_EQ(gate.accept(other).reason, Reject::kOtherVessel);
  auto leader = s;
  leader.sequence_number = 4;
  leader.leader_mmsi = 257'000'009;
  EXPECT_EQ(gate.accept(leader).reason, Reject::kUnexpectedMmsi);
  auto bad = s;
  bad.sequence_number = 4;
  bad.distance_m = -1.0;
  EXPECT_EQ(gate.accept(bad).reason, Reject::kInvalid);
  s.sequence_number = 2;
  EXPECT_EQ(gate.accept(s).reason, Reject::kOutOfOrder);
}

TEST(LeaderFrameError, FollowerToPortOfALeaderHeadingEast) {
  // Leader at the origin heading east; follower 1 m to port = 1 m north; reference on the leader.
  const LeaderFrameError e = leader_frame_error(Eigen::Vector3d(1.0, 0.0, 0.0), kPi / 2);
  EXPECT_NEAR(e.along_m, 0.0, 1e-12);
  EXPECT_NEAR(e.across_m, -1.0, 1e-12);
  // 1 m ahead of a leader heading east = 1 m east.
  const LeaderFrameError ahead = leader_frame_error(Eigen::Vector3d(0.0, 1.0, 0.0), kPi / 2);
  EXPECT_NEAR(ahead.along_m, 1.0, 1e-12);
  EXPECT_NEAR(ahead.across_m, 0.0, 1e-12);
  // Heading error wrapped.
  EXPECT_NEAR(leader_frame_error(Eigen::Vector3d(0, 0, 2 * kPi + 0.1), 0.0).heading_rad, 0.1,
              1e-12);
}

TEST(LeaderBodyVelocity, RemovesTheOffsetsRotation) {
  // Leader heading north at 1 m/s, turning at r = 0.1, reference 1 m to port (d_r = [0, -1]):
  // x_dot_r = x_dot_m + R S(r) d_r = [1, 0] + 0.1 * [1, 0] = [1.1, 0].
  const control::ReferenceOffset port{1.0, -kPi / 2, 0.0};
  const Eigen::Vector3d nu = leader_body_velocity(Eigen::Vector3d(1.1, 0.0, 0.1), 0.0, port);
  EXPECT_NEAR(nu.x(), 1.0, 1e-12);
  EXPECT_NEAR(nu.y(), 0.0, 1e-12);
  EXPECT_NEAR(nu.z(), 0.1, 1e-12);
}

TEST(Assemble, WaitsForBothThenStateFeedbackCarriesVelocity) {
  SampleGate gate(frame(), kIds);
  const auto leader = gate.accept(report(kIds.leader_mmsi, 0, 0, 0, 0)).value;
  const auto own = gate.accept(own_state(0, 0, -3, 0)).value;
  const auto own_no_vel = gate.accept(own_state(1, 0, -3, 0, false)).value;
  EXPECT_EQ(assemble(0, std::nullopt, false, own, sim::Feedback::kState).waiting, Waiting::kLeader);
  EXPECT_EQ(assemble(0, leader, true, std::nullopt, sim::Feedback::kState).waiting,
            Waiting::kOwnState);
  EXPECT_EQ(assemble(0, leader, true, own_no_vel, sim::Feedback::kState).waiting,
            Waiting::kVelocity);

  const Assembly s = assemble(1.5, leader, true, own, sim::Feedback::kState);
  ASSERT_TRUE(s.measurements);
  EXPECT_DOUBLE_EQ(s.measurements->t_s, 1.5);
  ASSERT_TRUE(s.measurements->leader_eta_n);
  EXPECT_NEAR(s.measurements->follower_eta_n.y(), -3.0, 1e-6);
  ASSERT_TRUE(s.measurements->follower_eta_dot_n);
  EXPECT_NEAR(s.measurements->follower_eta_dot_n->x(), 1.0, 1e-9);

  // No fresh report: the scheme predicts.
  const Assembly predict = assemble(1.6, std::nullopt, true, own, sim::Feedback::kState);
  ASSERT_TRUE(predict.measurements);
  EXPECT_FALSE(predict.measurements->leader_eta_n);

  // Output feedback: position only, velocity not needed and not passed.
  const Assembly out = assemble(1.5, leader, true, own_no_vel, sim::Feedback::kOutput);
  ASSERT_TRUE(out.measurements);
  EXPECT_FALSE(out.measurements->follower_eta_dot_n);
}

TEST(Assemble, DrivesTheSimulatorsSchemeTowardsTheReference) {
  // t5.1: reference 1 m to port. Leader at the origin heading north, follower 2 m further
  // west: the sway force (body y = east) must be positive.
  const sim::SimulationSetup setup = sim::setup_from_config(config::load_scenario("t5.1"));
  auto law = sim::make_coordination_law(setup);
  SampleGate gate(frame(), kIds);
  const auto leader = gate.accept(report(kIds.leader_mmsi, 0, 0, 0, 0)).value;
  ais::OwnShipState still = own_state(0, 0, -3, 0);
  still.surge_mps = 0.0;
  still.yaw_rate_radps = 0.0;
  const auto own = gate.accept(still).value;
  const Assembly a = assemble(0.0, leader, true, own, setup.feedback);
  ASSERT_TRUE(a.measurements);
  const control::CoordinationCommand c = law->step(*a.measurements, 0.01);
  EXPECT_GT(c.tau_b.y(), 0.0);
  const LeaderFrameError e = leader_frame_error(c.estimates.e_n, leader->eta_n.z());
  EXPECT_NEAR(e.across_m, -2.0, 1e-3);
  EXPECT_NEAR(e.along_m, 0.0, 1e-3);
}

TEST(Builders, CommandValidityIsAtLeastTheWallWindowOnAScaledClock) {
  // 100 Hz: 3 periods = 30 ms; 100 ms of wall time at time scale 10 = 1 s of scenario time.
  EXPECT_EQ(command_valid_for_ns(10'000'000, 0.1, 10.0), 1'000'000'000);
  EXPECT_EQ(command_valid_for_ns(10'000'000, 0.1, 1.0), 100'000'000);
  EXPECT_EQ(command_valid_for_ns(10'000'000, 0.001, 1.0), 30'000'000);
  EXPECT_EQ(command_valid_for_ns(10'000'000, 0.001, 0.5), 30'000'000);
}

TEST(LeaderPose, ExtrapolatesLinearlyFromTheTwoNewestFixesAcrossNorth) {
  LeaderFix prev{1, 1'000'000'000, Eigen::Vector3d(0.0, 0.0, 2.0 * std::numbers::pi - 0.1),
                 std::nullopt, std::nullopt};
  LeaderFix newest{2, 1'100'000'000, Eigen::Vector3d(0.02, 0.01, 0.1), std::nullopt,
                   std::nullopt};                                          // heading +0.2 rad
  const Eigen::Vector3d at = leader_pose_at(newest, prev, 1'150'000'000);  // half a span ahead
  EXPECT_NEAR(at.x(), 0.03, 1e-12);
  EXPECT_NEAR(at.y(), 0.015, 1e-12);
  EXPECT_NEAR(at.z(), 0.2, 1e-12);  // unwrapped across north, not -pi
  const Eigen::Vector3d between = leader_pose_at(newest, prev, 1'050'000'000);
  EXPECT_NEAR(between.x(), 0.01, 1e-12);
  EXPECT_NEAR(between.z(), 0.0, 1e-12);
  EXPECT_EQ(leader_pose_at(newest, std::nullopt, 2'000'000'000), newest.eta_n);
  EXPECT_EQ(leader_pose_at(newest, newest, 2'000'000'000), newest.eta_n);
}

TEST(BetweenSamples, ExtrapolateDeadReckonsBothFixesToTheStepTimeUpToTheHorizon) {
  const LeaderFix prev{1, 1'000'000'000, Eigen::Vector3d(0.0, 0.0, 0.5), std::nullopt,
                       std::nullopt};
  const LeaderFix newest{2, 1'100'000'000, Eigen::Vector3d(0.02, 0.0, 0.5), std::nullopt,
                         std::nullopt};  // 0.2 m/s north
  OwnFix own{7, 1'180'000'000, Eigen::Vector3d(1.0, 1.0, 0.5), Eigen::Vector3d(0.1, 0.0, 0.0)};
  const std::optional<OwnFix> no_previous_own;

  control::CoordinationMeasurements m;
  m.follower_eta_n = own.eta_n;
  between_samples(m, BetweenSamples::kExtrapolate, 1'200'000'000, newest, prev, own,
                  no_previous_own);
  ASSERT_TRUE(m.leader_eta_n.has_value());
  EXPECT_NEAR(m.leader_eta_n->x(), 0.04, 1e-12);    // one interval ahead
  EXPECT_NEAR(m.follower_eta_n.x(), 1.002, 1e-12);  // 20 ms at the measured 0.1 m/s

  // Through a gap up to the horizon (the staleness limit): 5 s later, 1 m further north.
  control::CoordinationMeasurements gap;
  between_samples(gap, BetweenSamples::kExtrapolate, 6'100'000'000, newest, prev, own,
                  no_previous_own, 10.0);
  ASSERT_TRUE(gap.leader_eta_n.has_value());
  EXPECT_NEAR(gap.leader_eta_n->x(), 1.02, 1e-9);
  // Past the horizon the scheme predicts on its own: no leader measurement.
  control::CoordinationMeasurements late;
  between_samples(late, BetweenSamples::kExtrapolate, 1'300'000'001, newest, prev, own,
                  no_previous_own, 0.1);
  EXPECT_FALSE(late.leader_eta_n.has_value());

  // Hold changes nothing.
  control::CoordinationMeasurements held;
  held.follower_eta_n = own.eta_n;
  between_samples(held, BetweenSamples::kHold, 1'200'000'000, newest, prev, own, no_previous_own);
  EXPECT_FALSE(held.leader_eta_n.has_value());
  EXPECT_EQ(held.follower_eta_n, own.eta_n);
  EXPECT_EQ(between_samples_name(BetweenSamples::kHold), "hold");
}

TEST(LeaderPose, DeadReckonsOnTheReportedSogCogAndRotFromTheFirstReport) {
  // 0.2 m/s due east, turning to starboard at 0.1 rad/s: 0.5 s later 0.1 m east, +0.05 rad.
  const LeaderFix only{1, 1'000'000'000, Eigen::Vector3d(1.0, 2.0, 0.3), Eigen::Vector2d(0.0, 0.2),
                       0.1};
  const Eigen::Vector3d at = leader_pose_at(only, std::nullopt, 1'500'000'000);
  EXPECT_NEAR(at.x(), 1.0, 1e-12);
  EXPECT_NEAR(at.y(), 2.1, 1e-12);
  EXPECT_NEAR(at.z(), 0.35, 1e-12);
  // between_samples uses it from the first report on, within the horizon.
  const OwnFix own{1, 1'500'000'000, Eigen::Vector3d::Zero(), std::nullopt};
  control::CoordinationMeasurements m;
  between_samples(m, BetweenSamples::kExtrapolate, 1'500'000'000, only, std::nullopt, own,
                  std::nullopt);
  ASSERT_TRUE(m.leader_eta_n.has_value());
  EXPECT_NEAR(m.leader_eta_n->y(), 2.1, 1e-12);
  control::CoordinationMeasurements late;
  between_samples(late, BetweenSamples::kExtrapolate, 2'000'000'001, only, std::nullopt, own,
                  std::nullopt, 1.0);
  EXPECT_FALSE(late.leader_eta_n.has_value());
}

TEST(SampleGate, KeepsTheReportsVelocityOverGroundAndRateOfTurn) {
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});
  SampleGate gate(frame, kIds);
  ais::PositionFix fix;
  fix.mmsi = kIds.leader_mmsi;
  fix.sequence_number = 1;
  fix.source_time_ns = 1'000;
  fix.position = frame.to_geodetic_2d(Eigen::Vector2d(10.0, 20.0));
  fix.heading_rad = 0.5;
  fix.sog_mps = 2.0;
  fix.cog_rad = std::numbers::pi / 2;  // east
  fix.rate_of_turn_radps = -0.01;
  const ais::Result<ais::PositionReport> report = ais::encode(fix);
  ASSERT_TRUE(report.ok());
  const Verdict<LeaderFix> v = gate.accept(report.value());
  ASSERT_TRUE(v);
  ASSERT_TRUE(v.value->ground_velocity_n.has_value());
  EXPECT_NEAR(v.value->ground_velocity_n->x(), 0.0, 1e-3);  // the frame's north is true north
  EXPECT_NEAR(v.value->ground_velocity_n->y(), 2.0, 1e-3);  // within a meridian convergence
  ASSERT_TRUE(v.value->rate_of_turn_radps.has_value());
  EXPECT_NEAR(*v.value->rate_of_turn_radps, -0.01, 1e-12);
}

TEST(BetweenSamples, OwnPoseWithoutVelocityUsesTheTwoNewestFixesAndNeverGoesBack) {
  const OwnFix prev{1, 1'000'000'000, Eigen::Vector3d(0.0, 0.0, 0.1), std::nullopt};
  const OwnFix newest{2, 1'020'000'000, Eigen::Vector3d(0.0, 0.004, 0.1), std::nullopt};
  EXPECT_NEAR(own_pose_at(newest, prev, 1'030'000'000).y(), 0.006, 1e-12);
  EXPECT_EQ(own_pose_at(newest, prev, 1'010'000'000), newest.eta_n);
  EXPECT_EQ(own_pose_at(newest, std::nullopt, 1'030'000'000), newest.eta_n);
}

TEST(ModeMachine, CoastsGoesSafeRejoinsAndSettlesOnTheConfiguredThresholds) {
  using M = ais::CoordinationMode;
  ModeConfig config;  // coast 1 s, safe 10 s, rejoin ramp 5 s, 0.1 m / 5 s
  config.safe_policy = SafePolicy::kSlowDown;  // over 5 s (the default policy is break_away)
  ModeMachine m(config);
  EXPECT_FALSE(m.step(0.0, false, std::nullopt, std::nullopt).has_value());
  EXPECT_EQ(m.mode(), M::kWaiting);
  EXPECT_FALSE(m.commanding(0.0));
  EXPECT_EQ(m.step(0.01, true, 0.01, 1.0)->to, M::kCoordinating);
  EXPECT_FALSE(m.step(5.0, true, 0.05, 0.01).has_value());
  const auto coast = m.step(6.0, true, 1.2, 0.01);
  ASSERT_TRUE(coast.has_value());
  EXPECT_EQ(coast->from, M::kCoordinating);
  EXPECT_EQ(coast->to, M::kPredicting);
  EXPECT_NE(coast->reason.find("report_age_s=1.2"), std::string::npos) << coast->reason;
  EXPECT_EQ(m.step(7.0, true, 0.1, 0.01)->to, M::kCoordinating);  // back before safe
  EXPECT_EQ(m.step(8.5, true, 1.5, 0.01)->to, M::kPredicting);
  EXPECT_EQ(m.step(17.5, true, 10.5, 0.3)->to, M::kSafe);
  // kSlowDown: the thrust scale ramps to zero over 5 s, then no more commands.
  EXPECT_DOUBLE_EQ(m.thrust_scale(17.5), 1.0);
  EXPECT_NEAR(m.thrust_scale(20.0), 0.5, 1e-12);
  EXPECT_TRUE(m.commanding(20.0));
  EXPECT_FALSE(m.commanding(22.6));
  // Reports back: REJOINING, the scheme's thrust weight ramps up over 5 s.
  EXPECT_EQ(m.step(30.0, true, 0.0, 0.5)->to, M::kReentering);
  EXPECT_DOUBLE_EQ(m.thrust_scale(30.0), 1.0);
  EXPECT_NEAR(m.rejoin_weight(31.0), 0.2, 1e-12);
  EXPECT_FALSE(m.step(31.0, true, 0.05, 0.05).has_value());  // under 0.1 m since 31 s
  EXPECT_FALSE(m.step(34.0, true, 0.05, 0.2).has_value());   // out again: the hold restarts
  EXPECT_FALSE(m.step(35.0, true, 0.05, 0.05).has_value());
  EXPECT_FALSE(m.step(39.9, true, 0.05, 0.05).has_value());
  EXPECT_EQ(m.step(40.0, true, 0.05, 0.05)->to, M::kCoordinating);
  EXPECT_DOUBLE_EQ(m.rejoin_weight(40.0), 1.0);
}

TEST(ModeMachine, AFollowerJoiningARunningFleetRejoinsWithItsThrustBlendedIn) {
  ModeMachine m(ModeConfig{});
  m.join_running_fleet();
  const auto change = m.step(120.0, true, 0.05, 2.0);
  ASSERT_TRUE(change.has_value());
  EXPECT_EQ(change->to, ais::CoordinationMode::kReentering);
  EXPECT_NE(change->reason.find("running fleet"), std::string::npos);
  EXPECT_DOUBLE_EQ(m.rejoin_weight(120.0), 0.0);
  EXPECT_NEAR(m.rejoin_weight(122.5), 0.5, 1e-12);
}

TEST(ModeMachine, ReportsLateAgainWhileRejoiningCoastAndABadConfigIsNamed) {
  using M = ais::CoordinationMode;
  ModeMachine m(ModeConfig{});
  m.step(0.0, true, 0.0, 0.0);
  m.step(20.0, true, 11.0, 0.0);
  ASSERT_EQ(m.mode(), M::kSafe);
  ASSERT_EQ(m.step(25.0, true, 0.0, 1.0)->to, M::kReentering);
  EXPECT_EQ(m.step(27.0, true, 1.5, 1.0)->to, M::kPredicting);
  ModeConfig bad;
  bad.safe_after_s = 0.5;  // not beyond coast_after_s
  try {
    ModeMachine rejected(bad);
    ADD_FAILURE() << "accepted safe_after_s below coast_after_s";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("safe_after_s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(safe_policy_name(SafePolicy::kBreakAway), "break_away");
}

TEST(ModeMachine, ADeadlineMissedCoastsAtOnceAndTheNextFreshReportCoordinates) {
  using M = ais::CoordinationMode;
  ModeMachine m(ModeConfig{});  // coast after 1 s
  ASSERT_EQ(m.step(0.0, true, 0.0, 0.0)->to, M::kCoordinating);
  LinkEvents missed;
  missed.deadline_missed = true;
  missed.report_interval_s = 0.1;
  // Not yet overdue in scenario time (a wall-time deadline at a time scale below 1): ignored.
  EXPECT_FALSE(m.step(1.0, true, 0.12, 0.0, missed).has_value());
  EXPECT_EQ(m.mode(), M::kCoordinating);
  // Overdue (0.2 s > 1.5 x 0.1 s) and far below coast_after_s: COASTING at once.
  const auto coast = m.step(1.1, true, 0.2, 0.0, missed);
  ASSERT_TRUE(coast.has_value());
  EXPECT_EQ(coast->from, M::kCoordinating);
  EXPECT_EQ(coast->to, M::kPredicting);
  EXPECT_EQ(coast->reason.rfind("deadline_missed", 0), 0U) << coast->reason;
  EXPECT_NE(coast->reason.find("report_age_s=0.2"), std::string::npos) << coast->reason;
  // While the event lasts a report age under coast_after_s does not bring it back.
  EXPECT_FALSE(m.step(1.2, true, 0.3, 0.0, missed).has_value());
  EXPECT_EQ(m.mode(), M::kPredicting);
  // The next fresh report (the shell clears the event with it): COORDINATING.
  const auto back = m.step(1.3, true, 0.01, 0.0, LinkEvents{});
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->to, M::kCoordinating);
  // Without a known report interval any deadline miss counts.
  LinkEvents unknown_rate;
  unknown_rate.deadline_missed = true;
  EXPECT_EQ(m.step(1.4, true, 0.05, 0.0, unknown_rate)->to, M::kPredicting);
  // Still safe after safe_after_s, whatever the events say.
  EXPECT_EQ(m.step(12.0, true, 10.5, 0.0, unknown_rate)->to, M::kSafe);
  // SAFE leaves only on a fresh report without an event.
  EXPECT_FALSE(m.step(12.1, true, 0.05, 0.0, unknown_rate).has_value());
  EXPECT_EQ(m.step(12.2, true, 0.05, 0.0)->to, M::kReentering);
}

TEST(ModeMachine, LivelinessLostCoastsFromCoordinatingAndRejoiningButNotBeforeTheFirstReport) {
  using M = ais::CoordinationMode;
  LinkEvents lost;
  lost.liveliness_lost = true;
  ModeMachine m(ModeConfig{});
  // Waiting: no report yet, no mode from the events.
  EXPECT_FALSE(m.step(0.0, false, std::nullopt, std::nullopt, lost).has_value());
  EXPECT_EQ(m.mode(), M::kWaiting);
  ASSERT_EQ(m.step(0.1, true, 0.0, 0.0)->to, M::kCoordinating);
  const auto coast = m.step(0.2, true, 0.05, 0.0, lost);
  ASSERT_TRUE(coast.has_value());
  EXPECT_EQ(coast->to, M::kPredicting);
  EXPECT_EQ(coast->reason.rfind("liveliness_lost", 0), 0U) << coast->reason;
  EXPECT_EQ(m.step(0.3, true, 0.0, 0.0)->to, M::kCoordinating);
  // REJOINING -> COASTING on the event too.
  ModeMachine r(ModeConfig{});
  r.join_running_fleet();
  ASSERT_EQ(r.step(50.0, true, 0.0, 1.0)->to, M::kReentering);
  const auto rejoin_coast = r.step(50.1, true, 0.05, 1.0, lost);
  ASSERT_TRUE(rejoin_coast.has_value());
  EXPECT_EQ(rejoin_coast->from, M::kReentering);
  EXPECT_EQ(rejoin_coast->to, M::kPredicting);
}

TEST(Builders, CommandAndStatusPassValidation) {
  const ais::ThrustCommand c =
      make_command(kIds, 7, 12, 5'000'000'000, command_valid_for_ns(10'000'000, 0.001, 1.0),
                   4'900'000'000, Eigen::Vector3d(1, -2, 0.5));
  EXPECT_TRUE(ais::validate(c).ok());
  EXPECT_EQ(c.vessel_mmsi, kIds.vessel_mmsi);
  EXPECT_EQ(c.valid_for_ns, 30'000'000);  // 3 periods beat 1 ms of wall time
  EXPECT_EQ(c.leader_report_time_ns, 4'900'000'000);
  EXPECT_DOUBLE_EQ(c.force_y_n, -2.0);

  StreamCounts counts;
  counts.accepted = 10;
  counts.lost = 1;
  counts.rejected[static_cast<std::size_t>(Reject::kInvalid)] = 2;
  counts.rejected[static_cast<std::size_t>(Reject::kOwnVessel)] = 5;
  StatusInput in;
  in.ids = kIds;
  in.follower_id = 7;
  in.source_time_ns = 2'000'000'000;
  in.mode = mode_for(true, 0.5);
  in.leader_counts = &counts;
  LeaderFix leader;
  leader.source_time_ns = 1'500'000'000;
  leader.eta_n = Eigen::Vector3d(0, 0, kPi / 2);
  in.newest_leader = leader;
  // Follower 1 m north of a leader heading east, station on the leader: 1 m to port.
  OwnFix own;
  own.eta_n = Eigen::Vector3d(1, 0, kPi / 2);
  in.own = own;
  control::CoordinationCommand cmd;
  in.command = cmd;
  in.saturated = {false, true, false};
  in.saturation_fraction = 0.25;
  const ais::CoordinationStatus s = make_status(in);
  EXPECT_TRUE(ais::validate(s).ok()) << ais::validate(s).error().message();
  EXPECT_EQ(s.mode, ais::CoordinationMode::kCoordinating);
  EXPECT_NEAR(s.across_error_m, -1.0, 1e-12);
  EXPECT_NEAR(s.report_age_s, 0.5, 1e-12);
  EXPECT_EQ(s.reports_received, 10U);
  EXPECT_EQ(s.reports_rejected, 2U);
  EXPECT_EQ(s.reports_lost, 1U);
  EXPECT_TRUE(s.saturated_y);
  EXPECT_EQ(mode_for(false, 0.0), ais::CoordinationMode::kWaiting);
  EXPECT_EQ(mode_for(true, 5.0), ais::CoordinationMode::kPredicting);
  EXPECT_EQ(mode_for(true, 50.0), ais::CoordinationMode::kSafe);
}

TEST(LinkTracker, RateAndSaturationFraction) {
  LinkTracker t;
  EXPECT_EQ(t.report_rate_hz(), 0.0);
  for (int i = 0; i < 11; ++i) t.on_report(i * 100'000'000LL);
  EXPECT_NEAR(t.report_rate_hz(), 10.0, 1e-9);
  for (int i = 0; i < 4; ++i) t.on_step(i == 0);
  EXPECT_NEAR(t.saturation_fraction(), 0.25, 1e-12);
  const auto sat = saturation(Eigen::Vector3d(3, 0, 0), model::ThrustLimits{});
  EXPECT_TRUE(sat[0]);
  EXPECT_FALSE(sat[1]);
  EXPECT_FALSE(saturation(Eigen::Vector3d(3, 0, 0), std::nullopt)[0]);
}

}  // namespace
}  // namespace alongside::follower
