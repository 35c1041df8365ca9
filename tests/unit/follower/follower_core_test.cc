// follower_core: which samples reach the scheme and why not, the measurements of one step,
// the error in the leader's frame, and the command / status the follower publishes.
#include "services/follower/follower_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/control/measurement_front_end.h"
#include "common/model/angles.h"
#include "common/model/plant.h"
#include "common/model/rotation.h"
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
  auto traffic_lat95 = report(999'000'002, 6, 0, 0, 0);
  traffic_lat95.latitude_deg = 95.0;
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
      {"stranger (AIS traffic)", report(999'000'001, 6, 0, 0, 0), Reject::kTraffic},
      {"traffic with a bad field", traffic_lat95, Reject::kTraffic},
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
  EXPECT_EQ(n.of(Reject::kTraffic), 2U);
  EXPECT_EQ(n.of(Reject::kUnexpectedMmsi), 0U);
  EXPECT_EQ(n.of(Reject::kOwnVessel), 1U);
  EXPECT_EQ(n.of(Reject::kDuplicate), 1U);
  EXPECT_EQ(n.of(Reject::kOutOfOrder), 2U);
  EXPECT_EQ(n.errors(), 8U);  // own-vessel reports and traffic are not errors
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

TEST(SampleGate, TooOldFiresOnAStaleFirstSampleNotOnAFreshOneAndAtTheBoundary) {
  SampleGate gate(frame(), kIds);  // default max_age_s 5
  ASSERT_DOUBLE_EQ(gate.limits().max_age_s, 5.0);
  constexpr std::int64_t kS = 1'000'000'000;
  // A replay of a report recorded two minutes ago, the first report there is: nothing newer to
  // judge its order by, still dropped.
  const ais::PositionReport first = report(kIds.leader_mmsi, 0, 0.0, 0.0, 0.1);
  const Verdict<LeaderFix> replayed = gate.accept(first, first.source_time_ns + 120 * kS);
  ASSERT_FALSE(replayed);
  EXPECT_EQ(*replayed.reason, Reject::kTooOld);
  EXPECT_EQ(reject_name(*replayed.reason), "too_old");
  EXPECT_NE(replayed.detail.find("s old"), std::string::npos) << replayed.detail;
  EXPECT_EQ(gate.leader_counts().accepted, 0U);
  EXPECT_EQ(gate.leader_counts().of(Reject::kTooOld), 1U);
  EXPECT_EQ(gate.leader_counts().errors(), 1U);
  // Exactly max_age_s old: still accepted (the bound is "older than").
  ASSERT_TRUE(gate.accept(first, first.source_time_ns + 5 * kS));
  // 1 ns past the bound: too old, even with a newer sequence number and source time.
  const ais::PositionReport second = report(kIds.leader_mmsi, 1, 0.0, 0.0, 0.1);
  EXPECT_EQ(gate.accept(second, second.source_time_ns + 5 * kS + 1).reason, Reject::kTooOld);
  // Fresh: accepted; without now: not checked.
  ASSERT_TRUE(gate.accept(second, second.source_time_ns + 20'000'000));
  const ais::PositionReport third = report(kIds.leader_mmsi, 2, 0.0, 0.0, 0.1);
  ASSERT_TRUE(gate.accept(third));
  // A replay of an accepted report minutes later: too old (before duplicate / out of order).
  EXPECT_EQ(gate.accept(first, first.source_time_ns + 300 * kS).reason, Reject::kTooOld);
  EXPECT_EQ(gate.leader_counts().of(Reject::kTooOld), 3U);
  EXPECT_EQ(gate.leader_counts().accepted, 3U);

  // Own states the same way, with the limit given.
  GateLimits tight;
  tight.max_age_s = 1.0;
  SampleGate own_gate(frame(), kIds, tight);
  const ais::OwnShipState s0 = own_state(0, 0.0, 0.0, 0.0);
  EXPECT_EQ(own_gate.accept(s0, s0.position.source_time_ns + 2 * kS).reason, Reject::kTooOld);
  EXPECT_TRUE(own_gate.accept(s0, s0.position.source_time_ns + kS / 2));
  EXPECT_EQ(own_gate.own_counts().of(Reject::kTooOld), 1U);
}

TEST(SampleGate, BoundToTheLeadersPartitionAnyOtherMmsiIsUnexpected) {
  GateLimits bound;
  bound.leader_partition_bound = true;
  SampleGate gate(frame(), kIds, bound);
  const Verdict<LeaderFix> own = gate.accept(report(kIds.vessel_mmsi, 0, 0, 0, 0));
  ASSERT_FALSE(own);
  EXPECT_EQ(*own.reason, Reject::kUnexpectedMmsi);
  EXPECT_NE(own.detail.find(std::to_string(kIds.vessel_mmsi)), std::string::npos) << own.detail;
  EXPECT_EQ(gate.accept(report(999'000'001, 0, 0, 0, 0)).reason, Reject::kUnexpectedMmsi);
  EXPECT_TRUE(gate.accept(report(kIds.leader_mmsi, 0, 0, 0, 0)));
  EXPECT_EQ(gate.leader_counts().errors(), 2U);
  // Unbound (insecure: every ship on one partition) the same reports are not errors.
  SampleGate open(frame(), kIds);
  EXPECT_EQ(open.accept(report(kIds.vessel_mmsi, 0, 0, 0, 0)).reason, Reject::kOwnVessel);
  EXPECT_EQ(open.accept(report(999'000'001, 0, 0, 0, 0)).reason, Reject::kTraffic);
  EXPECT_EQ(open.leader_counts().errors(), 0U);
}

TEST(SampleGate, EveryReasonHasItsOwnName) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < kRejectCount; ++i) {
    const std::string name(reject_name(static_cast<Reject>(i)));
    EXPECT_NE(name, "unknown") << i;
    EXPECT_EQ(std::count(names.begin(), names.end(), name), 0) << name;
    names.push_back(name);
  }
  EXPECT_EQ(reject_name(static_cast<Reject>(kRejectCount)), "unknown");
  EXPECT_EQ(reject_name(Reject::kTooOld), "too_old");
}

TEST(SetpointGate, DropsASetpointOlderThanMaxAge) {
  SetpointGate gate(kIds);  // default max_age_s 5
  ais::StationSetpoint s;
  s.vessel_mmsi = kIds.vessel_mmsi;
  s.leader_mmsi = kIds.leader_mmsi;
  s.sequence_number = 3;
  s.distance_m = 2.0;
  s.source_time_ns = 1'000'000'000'000;
  const auto replayed = gate.accept(s, s.source_time_ns + 60'000'000'000);
  ASSERT_FALSE(replayed);
  EXPECT_EQ(*replayed.reason, Reject::kTooOld);
  EXPECT_EQ(gate.counts().of(Reject::kTooOld), 1U);
  // The replay did not take the sequence number: the fresh one is accepted.
  EXPECT_TRUE(gate.accept(s, s.source_time_ns + 5'000'000'000));
  s.sequence_number = 4;
  EXPECT_TRUE(gate.accept(s));  // no now: not checked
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
  ModeConfig config;                           // coast 1 s, safe 10 s, rejoin ramp 5 s, 0.1 m / 5 s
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

// ---- operator commands (StationControl) and the leader estimate -------------------------------

sim::SimulationSetup scenario(const char* id) {
  return sim::setup_from_config(config::load_scenario(id));
}

ais::StationSetpoint command(ais::StationAction action, double d = 0.0, double gamma = 0.0) {
  ais::StationSetpoint sp;
  sp.vessel_mmsi = kIds.vessel_mmsi;
  sp.leader_mmsi = kIds.leader_mmsi;
  sp.action = action;
  sp.distance_m = d;
  sp.bearing_rad = gamma;
  return sp;
}

/// The t5.x leader's track, exactly: N = U t, E = A sin(w t), heading along the tangent.
struct SineTrack {
  double u = 0.1, a = 1.0, w = 0.1;
  Eigen::Vector3d pose(double t) const {
    return {u * t, a * std::sin(w * t), std::atan2(a * w * std::cos(w * t), u)};
  }
  Eigen::Vector3d rate(double t) const {
    const double de = a * w * std::cos(w * t), dde = -a * w * w * std::sin(w * t);
    return {u, de, u * dde / (u * u + de * de)};
  }
};

/// One control step's record of the closed loop.
struct Record {
  double t_s = 0.0;
  Eigen::Vector3d tau_b;
  double error_m = 0.0;           ///< |x - x_r| against the station in force (true leader)
  double shaped_error_m = 0.0;    ///< |e| the scheme saw: x - x_r' (the gliding reference)
  double estimate_error_m = 0.0;  ///< |x_hat_m - x_m| horizontal
  double distance_m = 0.0;        ///< follower - leader
};

/// The follower's plant (the scenario's Cybership II, RK4 at the plant rate) under a
/// StationControl at the control rate, every measurement exact at every step (sim::run's
/// no-link case), the leader on SineTrack (the scenario's leader, t5.x), the follower from the
/// scenario's initial state.
class Loop {
 public:
  Loop(const sim::SimulationSetup& setup, StationControl& control)
      : setup_(setup),
        plant_(setup.follower_params),
        control_(control),
        x_(setup.follower_initial) {}
  /// Runs to t_end_s; `before(t)` runs before each control step (the operator's moment).
  void run_to(double t_end_s, const std::function<void(double)>& before = {}) {
    const double dt = 1.0 / setup_.control_rate_hz;
    const int sub = static_cast<int>(std::lround(setup_.plant_rate_hz / setup_.control_rate_hz));
    while (t_ < t_end_s - 1e-9) {
      if (before) before(t_);
      control::CoordinationMeasurements m;
      m.t_s = t_;
      const Eigen::Vector3d x_m = track_.pose(t_);
      m.leader_eta_n = x_m;
      m.reported.leader_eta_dot_n = track_.rate(t_);
      m.follower_eta_n = x_.eta_n;
      m.follower_eta_dot_n = x_.eta_dot_n();
      m.reported.follower_eta_dot_n = x_.eta_dot_n();
      const control::CoordinationCommand c = control_.step(m, dt);
      Record r;
      r.t_s = t_;
      r.tau_b = c.tau_b;
      const Eigen::Vector3d x_r = control::reference_pose(x_m, control_.station());
      r.error_m = (x_.eta_n - x_r).head<2>().norm();
      r.shaped_error_m = c.estimates.e_n.head<2>().norm();
      r.estimate_error_m = (control_.leader_estimate_n()->head<2>() - x_m.head<2>()).norm();
      r.distance_m = (x_.eta_n - x_m).head<2>().norm();
      records.push_back(r);
      for (int i = 0; i < sub; ++i) {
        x_ = model::step_rk4(plant_, x_, c.tau_b, Eigen::Vector3d::Zero(), model::OceanCurrent{},
                             t_ + i * dt / sub, dt / sub);
      }
      t_ += dt;
    }
  }
  std::vector<Record> records;

 private:
  sim::SimulationSetup setup_;
  model::VesselModel plant_;
  StationControl& control_;
  SineTrack track_;
  model::VesselState x_;
  double t_ = 0.0;
};

/// Whether step time t (a sum of control periods, off by rounding) is in [from, to).
bool in_window(double t, double from, double to) { return t >= from - 1e-6 && t < to - 1e-6; }
/// Whether step time t is the instant at_s.
bool at(double t, double at_s) { return std::abs(t - at_s) < 1e-6; }

/// Largest |tau_k - tau_(k-1)| (any axis) over records with t in [from, to).
double max_thrust_step(const std::vector<Record>& r, double from, double to) {
  double m = 0.0;
  for (std::size_t k = 1; k < r.size(); ++k) {
    if (in_window(r[k].t_s, from, to)) {
      m = std::max(m, (r[k].tau_b - r[k - 1].tau_b).cwiseAbs().maxCoeff());
    }
  }
  return m;
}
/// Largest per-axis range (max - min) of the thrust over [from, to): the steady command spread.
double thrust_spread(const std::vector<Record>& r, double from, double to) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Record& x : r) {
    if (in_window(x.t_s, from, to)) {
      lo = lo.cwiseMin(x.tau_b);
      hi = hi.cwiseMax(x.tau_b);
    }
  }
  return (hi - lo).maxCoeff();
}
double max_of(const std::vector<Record>& r, double from, double to, double Record::*field) {
  double m = 0.0;
  for (const Record& x : r) {
    if (in_window(x.t_s, from, to)) m = std::max(m, x.*field);
  }
  return m;
}

// The station change's glide (MeasurementFrontEnd::glide_to, what StationControl uses): the
// shaped reference x_r' goes on from where it was, not from the follower (1 cm off it here: the
// tracking error an observer's L2 would turn into a thrust step), waits for a leader report
// (a step between reports neither applies nor ends it), and glides to the new station.
TEST(FrontEndGlide, KeepsTheShapedReferenceContinuousAndEndsOnTheNewStation) {
  control::MeasurementFrontEnd fe(control::ReferenceOffset{1.0, -kPi / 2, 0.0});
  control::CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n = Eigen::Vector3d(0.0, -1.01, 0.0);
  ASSERT_NEAR(fe.process(m, 0.01, false).x_r_n->y(), -1.0, 1e-12);
  fe.glide_to(control::ReferenceOffset{2.0, -kPi / 2, 0.0}, control::DynamicSyncParams{});
  EXPECT_EQ(fe.reference().distance_m, 2.0);
  control::CoordinationMeasurements between = m;
  between.leader_eta_n.reset();
  fe.process(between, 0.01, false);
  EXPECT_TRUE(fe.dynamic_sync_enabled()) << "a step without a report ended the glide";
  const control::MeasurementFrontEnd::Processed first = fe.process(m, 0.01, false);
  ASSERT_TRUE(first.x_r_n);
  EXPECT_NEAR(first.x_r_n->y(), -1.0, 1e-12) << "not continuous";
  EXPECT_NEAR(fe.last_sync_offset_n().y(), 1.0, 1e-12);
  double lowest = 0.0;
  int k = 0;
  for (; k < 100000 && fe.dynamic_sync_enabled(); ++k) {
    const control::MeasurementFrontEnd::Processed p = fe.process(m, 0.01, false);
    lowest = std::min(lowest, p.x_r_n->y());
  }
  EXPECT_FALSE(fe.dynamic_sync_enabled()) << "still gliding after " << 0.01 * k << " s";
  EXPECT_NEAR(fe.process(m, 0.01, false).x_r_n->y(), -2.0, 1e-4);
  EXPECT_GT(lowest, -2.1) << "overshot the new station by more than (4.80)'s few per cent";
  EXPECT_THROW(fe.glide_to(control::ReferenceOffset{std::nan(""), 0.0, 0.0}, {}),
               std::invalid_argument);
  EXPECT_EQ(fe.reference().distance_m, 2.0);

  // Before any report there is no reference to go on from: the glide starts at the follower.
  control::MeasurementFrontEnd cold(control::ReferenceOffset{1.0, -kPi / 2, 0.0});
  cold.glide_to(control::ReferenceOffset{3.0, -kPi / 2, 0.0}, control::DynamicSyncParams{});
  EXPECT_NEAR(cold.process(m, 0.01, false).x_r_n->y(), -1.01, 1e-12);
}

TEST(LeaderPoseEstimate, InvertsTheStationAndTakesTheShapingOff) {
  // Leader at [10, 5] heading east (pi/2), station 2 m to starboard (gamma = pi/2: south),
  // heading offset 0.1: x_r = [8, 5, pi/2 + 0.1]; a glide shaping of [0.3, -0.2, 0.05].
  const control::ReferenceOffset offset{2.0, kPi / 2, 0.1};
  const Eigen::Vector3d x_m(10.0, 5.0, kPi / 2);
  const Eigen::Vector3d x_r = control::reference_pose(x_m, offset);
  ASSERT_NEAR(x_r.x(), 8.0, 1e-12);
  const Eigen::Vector3d eps(0.3, -0.2, 0.05);
  control::CoordinationEstimates oc;  // x = x_r' + e, e_hat = e - [0.01, 0, 0]
  oc.e_n = Eigen::Vector3d(0.5, 0.5, 0.0);
  oc.x_r_n = x_r + eps + Eigen::Vector3d(0.01, 0.0, 0.0);  // measured x_r' off the estimate
  oc.e_hat_n = oc.e_n + Eigen::Vector3d(0.01, 0.0, 0.0);
  const Eigen::Vector3d got_oc =
      leader_pose_estimate(sim::Scheme::kObserverController, oc, eps, offset);
  EXPECT_LT((got_oc - x_m).norm(), 1e-12) << got_oc.transpose();
  control::CoordinationEstimates vv;
  vv.x_v_n = x_r + eps;
  vv.x_r_n = Eigen::Vector3d(99, 99, 0);  // not used: the virtual vehicle is the estimate
  const Eigen::Vector3d got_vv =
      leader_pose_estimate(sim::Scheme::kVirtualVehicle, vv, eps, offset);
  EXPECT_LT((got_vv - x_m).norm(), 1e-12) << got_vv.transpose();
}

TEST(Builders, StatusCarriesTheLeaderEstimateInWgs84AndBrokenAway) {
  StatusInput in;
  in.ids = kIds;
  in.source_time_ns = 2'000'000'000;
  ais::CoordinationStatus none = make_status(in);
  EXPECT_FALSE(none.leader_estimate_valid);
  EXPECT_EQ(none.leader_estimate_latitude_deg, 91.0);
  EXPECT_EQ(none.leader_estimate_longitude_deg, 181.0);
  EXPECT_FALSE(none.broken_away);
  EXPECT_TRUE(ais::validate(none).ok());

  in.frame = &frame();
  in.leader_estimate_n = Eigen::Vector3d(120.0, -40.0, -0.1);  // a continuous heading < 0
  in.broken_away = true;
  const ais::CoordinationStatus s = make_status(in);
  ASSERT_TRUE(s.leader_estimate_valid);
  EXPECT_TRUE(ais::validate(s).ok()) << ais::validate(s).error().message();
  const ais::GeoPoint p{s.leader_estimate_latitude_deg, s.leader_estimate_longitude_deg};
  const Eigen::Vector2d back = frame().to_ned_2d(p);
  EXPECT_NEAR(back.x(), 120.0, 1e-6);
  EXPECT_NEAR(back.y(), -40.0, 1e-6);
  EXPECT_GE(s.leader_estimate_heading_rad, 0.0);
  EXPECT_LT(s.leader_estimate_heading_rad, 2 * kPi);
  EXPECT_NEAR(model::wrap_to_pi(frame().heading_in_frame(p, s.leader_estimate_heading_rad) + 0.1),
              0.0, 1e-9);
  EXPECT_TRUE(s.broken_away);
}

// A station change glides (dynamic synchronization from the actual offset) for either scheme:
// the reference the scheme tracks moves smoothly (its error stays at centimetres), the thrust
// has no step, and the follower arrives at the new station. The same change by a bare
// set_reference (the reference stepping by 1 m) is the contrast.
struct SchemeCase {
  const char* scenario;
  double steady_error_m;  ///< the scheme's steady error on the track (coordination.md 8b)
};
class BothSchemes : public ::testing::TestWithParam<SchemeCase> {};

TEST_P(BothSchemes, SetStationGlidesFromTheActualOffsetWithoutAThrustStep) {
  const sim::SimulationSetup setup = scenario(GetParam().scenario);
  const double steady_m = GetParam().steady_error_m;
  const auto change_at = [](double t) { return at(t, 60.0); };
  StationControl glide(setup, ModeConfig{});
  Loop loop(setup, glide);
  CommandOutcome outcome;
  loop.run_to(140.0, [&](double t) {
    if (change_at(t)) {
      outcome = glide.apply(command(ais::StationAction::kSetStation, 2.0, -kPi / 2),
                            ais::CoordinationMode::kCoordinating);
    }
  });
  ASSERT_TRUE(outcome.applied) << outcome.detail;
  EXPECT_EQ(glide.station().distance_m, 2.0);
  // The contrast: the reference stepped by 1 m (what a bare set_reference did before).
  StationControl bare(setup, ModeConfig{});
  Loop stepped(setup, bare);
  stepped.run_to(61.0, [&](double t) {
    if (change_at(t)) bare.law().set_reference(control::ReferenceOffset{2.0, -kPi / 2, 0.0});
  });

  const auto& r = loop.records;
  const double spread = thrust_spread(r, 30.0, 60.0);
  const double steady_step = max_thrust_step(r, 30.0, 60.0);
  const double glide_step = max_thrust_step(r, 60.0, 140.0);
  const double bare_step = max_thrust_step(stepped.records, 60.0, 61.0);
  const double shaped = max_of(r, 60.0, 140.0, &Record::shaped_error_m);
  const double estimate = max_of(r, 30.0, 140.0, &Record::estimate_error_m);
  std::cout << "[ station  ] " << GetParam().scenario << " 1 -> 2 m: max thrust step " << glide_step
            << " N (steady " << steady_step << " N, steady spread " << spread
            << " N; bare set_reference " << bare_step << " N), max |e| against the gliding "
            << "reference " << shaped << " m, error at 140 s " << r.back().error_m
            << " m, leader estimate off by <= " << estimate << " m\n";
  // The largest step of the glide is its end (MeasurementFrontEnd switches the shaping off
  // under 0.1 mm), a few per cent of the steady spread; the observer-controller's bare step is
  // K_p (and M* L2) times 1 m, the virtual vehicle filters it through x_v.
  EXPECT_LT(glide_step, 0.1 * spread) << "a thrust step at the station change";
  EXPECT_LT(glide_step, 0.05 * bare_step);
  EXPECT_LT(shaped, 2.0 * steady_m + 0.02) << "the reference the scheme tracks jumped";
  EXPECT_LT(r.back().error_m, 2.0 * steady_m) << "not at the new station after 80 s";
  EXPECT_NEAR(r.back().distance_m, 2.0, 2.0 * steady_m);
  // The estimate of the leader ignores the glide's shaping.
  EXPECT_LT(estimate, 2.0 * steady_m + 0.02);
}

// The scheme switch is bumpless: the incoming scheme (restarted from the measurements) takes over
// at the next step, the thrust cross-fading from the outgoing one; the thrust has no step and
// the follower stays at its station. Both ways, on t5.2's gains (good for both schemes; t5.1's
// observer-controller gains leave the virtual vehicle 1 m behind, see the next test).
TEST(StationControl, SwitchSchemeBothWaysIsBumplessAndStaysOnStation) {
  const sim::SimulationSetup setup = scenario("t5.2");  // virtual vehicle, state feedback
  for (const double ramp_s : {5.0, 0.0}) {
    StationOptions options;
    options.switch_ramp_s = ramp_s;
    StationControl control(setup, ModeConfig{}, options);
    Loop loop(setup, control);
    std::vector<CommandOutcome> outcomes;
    loop.run_to(180.0, [&](double t) {
      if (at(t, 60.0)) {
        outcomes.push_back(control.apply(command(ais::StationAction::kSwitchScheme),
                                         ais::CoordinationMode::kCoordinating));
      }
      if (at(t, 120.0)) {
        ais::StationSetpoint sp = command(ais::StationAction::kSwitchScheme);
        sp.scheme = ais::Scheme::kVirtualVehicle;
        outcomes.push_back(control.apply(sp, ais::CoordinationMode::kCoordinating));
      }
    });
    // command() leaves scheme unspecified: validate() refuses that with kSwitchScheme (the gate
    // drops it); StationControl reads it as the observer-controller.
    ASSERT_EQ(outcomes.size(), 2U);
    EXPECT_TRUE(outcomes[0].applied) << outcomes[0].detail;
    EXPECT_TRUE(outcomes[1].applied) << outcomes[1].detail;
    EXPECT_EQ(control.scheme(), sim::Scheme::kVirtualVehicle);
    EXPECT_FALSE(control.cross_fading());
    const auto& r = loop.records;
    const double spread = thrust_spread(r, 30.0, 60.0);
    const double steady_step = max_thrust_step(r, 30.0, 60.0);
    const double to_oc = max_thrust_step(r, 60.0, 70.0);
    const double to_vv = max_thrust_step(r, 120.0, 130.0);
    const double err_oc = max_of(r, 60.0, 120.0, &Record::error_m);
    const double err_vv = max_of(r, 120.0, 180.0, &Record::error_m);
    const double steady_err = max_of(r, 30.0, 60.0, &Record::error_m);
    const double estimate = max_of(r, 30.0, 180.0, &Record::estimate_error_m);
    std::cout << "[ switch   ] t5.2 ramp " << ramp_s << " s: max thrust step vv->oc " << to_oc
              << " N, oc->vv " << to_vv << " N (steady step " << steady_step << " N, steady spread "
              << spread << " N); max |e| steady " << steady_err << " m, under oc " << err_oc
              << " m, back under vv " << err_vv << " m; leader estimate off by <= " << estimate
              << " m\n";
    if (ramp_s > 0.0) {
      EXPECT_LT(to_oc, 0.1 * spread);
      EXPECT_LT(to_vv, 0.1 * spread);
    } else {
      // At once: the restarted scheme's first command against the outgoing one's. The
      // observer-controller starts on the measured state and the reported velocity, but with
      // no estimate of the reference's acceleration yet (x_ddot_r_hat = 0 at e_tilde = 0):
      // about M* |x_ddot_r| (0.26 N on the sine); the virtual vehicle restarts on the follower (x_v
      // = x) moving at the reported velocity, but its thesis-form feedforward x_ddot_v' = -L1
      // x_dot_r on the reference (coordination.md 8b) drops the K_p e that balanced it: about M* L1
      // |x_dot_r| (3.6 N surge here). With z at rest instead (a fresh virtual vehicle) it was 16.6
      // N.
      EXPECT_LT(to_oc, 0.5 * spread);
      EXPECT_LT(to_vv, 6.0 * spread);
    }
    EXPECT_LT(err_oc, steady_err + 0.02);
    EXPECT_LT(err_vv, steady_err + 0.02);
    EXPECT_LT(estimate, 0.1);
  }
}

// "Same gains" is the default; the thesis tunes each scheme apart. t5.1's observer-controller
// gains in the virtual vehicle lag by K_p^-1 M* L1 x_dot_r (coordination.md 8b): with
// --switch-config t5.2 the switch uses t5.2's gains and stays on station.
TEST(StationControl, SwitchConfigGivesTheIncomingSchemeItsOwnGains) {
  const sim::SimulationSetup setup = scenario("t5.1");
  double err[2] = {0.0, 0.0};
  for (int with_alt = 0; with_alt < 2; ++with_alt) {
    StationOptions options;
    if (with_alt) options.switch_setup = scenario("t5.2");
    StationControl control(setup, ModeConfig{}, options);
    Loop loop(setup, control);
    ais::StationSetpoint sp = command(ais::StationAction::kSwitchScheme);
    sp.scheme = ais::Scheme::kVirtualVehicle;
    loop.run_to(150.0, [&](double t) {
      if (at(t, 60.0)) {
        EXPECT_TRUE(control.apply(sp, ais::CoordinationMode::kCoordinating).applied);
      }
    });
    EXPECT_EQ(control.scheme(), sim::Scheme::kVirtualVehicle);
    err[with_alt] = max_of(loop.records, 100.0, 150.0, &Record::error_m);
  }
  std::cout << "[ switch   ] t5.1 oc -> vv: max |e| 100-150 s with t5.1's gains " << err[0]
            << " m, with --switch-config t5.2 " << err[1] << " m\n";
  EXPECT_GT(err[0], 0.3);
  EXPECT_LT(err[1], 0.1);
  // A switch config must name the other scheme with the same feedback.
  StationOptions same;
  same.switch_setup = scenario("t5.1");
  EXPECT_THROW(StationControl(setup, ModeConfig{}, same), std::invalid_argument);
  StationOptions other_feedback;
  other_feedback.switch_setup = scenario("t4.2");  // virtual vehicle, output feedback
  EXPECT_THROW(StationControl(setup, ModeConfig{}, other_feedback), std::invalid_argument);
}

TEST_P(BothSchemes, BreakAwayGlidesOutKeepingTheStationAndApproachGlidesBack) {
  const sim::SimulationSetup setup = scenario(GetParam().scenario);
  const double steady_m = GetParam().steady_error_m;
  StationControl control(setup, ModeConfig{});  // break-away distance 0: 3 d
  Loop loop(setup, control);
  std::vector<CommandOutcome> out;
  std::vector<BreakAway> broken;
  loop.run_to(60.0);
  out.push_back(
      control.apply(command(ais::StationAction::kBreakAway), ais::CoordinationMode::kCoordinating));
  broken.push_back(control.broken_away());
  EXPECT_EQ(control.station().distance_m, 3.0);
  ASSERT_TRUE(control.kept_station());
  EXPECT_EQ(control.kept_station()->distance_m, 1.0);
  EXPECT_NEAR(control.station().bearing_rad, -kPi / 2, 1e-12);
  // Again: a no-op, counted applied.
  out.push_back(
      control.apply(command(ais::StationAction::kBreakAway), ais::CoordinationMode::kCoordinating));
  EXPECT_EQ(control.station().distance_m, 3.0);
  loop.run_to(140.0);
  const double away_distance = loop.records.back().distance_m;
  out.push_back(
      control.apply(command(ais::StationAction::kApproach), ais::CoordinationMode::kCoordinating));
  broken.push_back(control.broken_away());
  loop.run_to(220.0);
  for (const CommandOutcome& o : out) EXPECT_TRUE(o.applied) << o.detail;
  EXPECT_EQ(broken[0], BreakAway::kOperator);
  EXPECT_EQ(broken[1], BreakAway::kNone);
  EXPECT_EQ(control.station().distance_m, 1.0);
  EXPECT_FALSE(control.kept_station());
  const auto& r = loop.records;
  const double spread = thrust_spread(r, 30.0, 60.0);
  const double step = max_thrust_step(r, 60.0, 220.0);
  std::cout << "[ break    ] " << GetParam().scenario << ": distance out " << away_distance
            << " m, back " << r.back().distance_m << " m; max thrust step " << step
            << " N (steady spread " << spread << " N)\n";
  EXPECT_NEAR(away_distance, 3.0, 2.0 * steady_m + 0.02);
  EXPECT_NEAR(r.back().distance_m, 1.0, 2.0 * steady_m);
  EXPECT_LT(step, 0.2 * spread);
}

INSTANTIATE_TEST_SUITE_P(Schemes, BothSchemes,
                         ::testing::Values(SchemeCase{"t5.1", 0.01}, SchemeCase{"t5.2", 0.055}),
                         [](const ::testing::TestParamInfo<SchemeCase>& p) {
                           return std::string(p.param.scenario[3] == '1' ? "ObserverController"
                                                                         : "VirtualVehicle");
                         });

TEST(StationControl, RefusesWhatItMustAndSaysWhy) {
  sim::SimulationSetup setup = scenario("t5.1");
  setup.min_separation_m = 0.5;
  StationControl c(setup, ModeConfig{});
  const auto M = ais::CoordinationMode::kCoordinating;
  // Another feedback, for any action.
  ais::StationSetpoint fb = command(ais::StationAction::kSetStation, 2.0);
  fb.feedback = ais::Feedback::kOutput;
  CommandOutcome o = c.apply(fb, M);
  EXPECT_FALSE(o.applied);
  EXPECT_NE(o.detail.find("feedback"), std::string::npos) << o.detail;
  ais::StationSetpoint sw_fb = command(ais::StationAction::kSwitchScheme);
  sw_fb.scheme = ais::Scheme::kVirtualVehicle;
  sw_fb.feedback = ais::Feedback::kOutput;
  EXPECT_FALSE(c.apply(sw_fb, M).applied);
  // A set_station naming the other scheme (the switch is its own action); the running one is
  // fine.
  ais::StationSetpoint other = command(ais::StationAction::kSetStation, 2.0);
  other.scheme = ais::Scheme::kVirtualVehicle;
  o = c.apply(other, M);
  EXPECT_FALSE(o.applied);
  EXPECT_NE(o.detail.find("switch_scheme"), std::string::npos) << o.detail;
  other.scheme = ais::Scheme::kObserverController;
  other.feedback = ais::Feedback::kState;
  EXPECT_TRUE(c.apply(other, M).applied);
  EXPECT_EQ(c.station().distance_m, 2.0);
  // Under the minimum separation, directly and for the kept station.
  o = c.apply(command(ais::StationAction::kSetStation, 0.3), M);
  EXPECT_FALSE(o.applied);
  EXPECT_NE(o.detail.find("minimum separation"), std::string::npos) << o.detail;
  EXPECT_EQ(c.station().distance_m, 2.0);
  // Approach with nothing kept and no station given.
  o = c.apply(command(ais::StationAction::kApproach), M);
  EXPECT_FALSE(o.applied);
  EXPECT_NE(o.detail.find("no station"), std::string::npos) << o.detail;
  // ... with a station given: to it.
  EXPECT_TRUE(c.apply(command(ais::StationAction::kApproach, 1.5, kPi / 2), M).applied);
  EXPECT_EQ(c.station().distance_m, 1.5);
  EXPECT_EQ(c.station().bearing_rad, kPi / 2);
  // Switching to the running scheme: a no-op, applied; to the other: pending until a step with
  // a leader pose; switching back before it: cancelled.
  ais::StationSetpoint sw = command(ais::StationAction::kSwitchScheme);
  sw.scheme = ais::Scheme::kObserverController;
  o = c.apply(sw, M);
  EXPECT_TRUE(o.applied);
  EXPECT_NE(o.detail.find("no-op"), std::string::npos) << o.detail;
  sw.scheme = ais::Scheme::kVirtualVehicle;
  EXPECT_TRUE(c.apply(sw, M).applied);
  EXPECT_EQ(c.pending_scheme(), sim::Scheme::kVirtualVehicle);
  EXPECT_EQ(c.scheme(), sim::Scheme::kObserverController);
  // Pending: a set_station naming the incoming scheme is fine.
  other.scheme = ais::Scheme::kVirtualVehicle;
  EXPECT_TRUE(c.apply(other, M).applied);
  sw.scheme = ais::Scheme::kObserverController;
  o = c.apply(sw, M);
  EXPECT_TRUE(o.applied);
  EXPECT_NE(o.detail.find("cancelled"), std::string::npos) << o.detail;
  EXPECT_FALSE(c.pending_scheme());
  // A break-away not beyond the station: refused.
  ModeConfig close;
  close.break_away_distance_m = 1.0;
  StationControl near(setup, close);
  o = near.apply(command(ais::StationAction::kBreakAway), M);
  EXPECT_FALSE(o.applied);
  EXPECT_NE(o.detail.find("not beyond"), std::string::npos) << o.detail;
  EXPECT_EQ(near.broken_away(), BreakAway::kNone);
}

TEST(StationControl, SwitchWaitsForAStepWithTheLeadersPose) {
  const sim::SimulationSetup setup = scenario("t5.1");
  StationControl c(setup, ModeConfig{});
  control::CoordinationMeasurements m;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  m.follower_eta_n = Eigen::Vector3d(0.0, -1.0, 0.0);
  m.follower_eta_dot_n = Eigen::Vector3d::Zero();
  EXPECT_FALSE(c.leader_estimate_n()) << "no estimate before the first step";
  c.step(m, 0.01);
  ASSERT_TRUE(c.leader_estimate_n());
  EXPECT_TRUE(c.leader_estimate_n()->allFinite());
  ais::StationSetpoint sw = command(ais::StationAction::kSwitchScheme);
  sw.scheme = ais::Scheme::kVirtualVehicle;
  ASSERT_TRUE(c.apply(sw, ais::CoordinationMode::kCoordinating).applied);
  m.t_s = 0.01;
  m.leader_eta_n.reset();  // a step between reports (BetweenSamples::kHold)
  c.step(m, 0.01);
  EXPECT_EQ(c.scheme(), sim::Scheme::kObserverController);
  EXPECT_TRUE(c.take_notes().empty());
  m.t_s = 0.02;
  m.leader_eta_n = Eigen::Vector3d::Zero();
  c.step(m, 0.01);
  EXPECT_EQ(c.scheme(), sim::Scheme::kVirtualVehicle);
  EXPECT_TRUE(c.cross_fading());
  const std::vector<std::string> notes = c.take_notes();
  ASSERT_EQ(notes.size(), 1U);
  EXPECT_NE(notes[0].find("scheme switched from=observer_controller to=virtual_vehicle"),
            std::string::npos)
      << notes[0];
}

TEST(StationControl, WhoBrokeAwayDecidesTheRejoinAndApproachIsRefusedInSafe) {
  const sim::SimulationSetup setup = scenario("t5.1");
  ModeConfig modes;
  modes.break_away_distance_m = 4.0;
  const auto C = ais::CoordinationMode::kCoordinating, S = ais::CoordinationMode::kSafe;
  {
    // The SAFE policy: the rejoin restores the station, and one changed meanwhile.
    StationControl c(setup, modes);
    ASSERT_TRUE(c.break_away_for_safe());
    EXPECT_EQ(c.broken_away(), BreakAway::kSafePolicy);
    EXPECT_EQ(c.station().distance_m, 4.0);
    EXPECT_FALSE(c.break_away_for_safe()) << "already broken away";
    const CommandOutcome kept = c.apply(command(ais::StationAction::kSetStation, 2.0), S);
    EXPECT_TRUE(kept.applied);
    EXPECT_NE(kept.detail.find("kept"), std::string::npos) << kept.detail;
    EXPECT_EQ(c.station().distance_m, 4.0);
    const CommandOutcome approach = c.apply(command(ais::StationAction::kApproach), S);
    EXPECT_FALSE(approach.applied);
    EXPECT_NE(approach.detail.find("SAFE"), std::string::npos) << approach.detail;
    EXPECT_TRUE(c.rejoin().applied);
    EXPECT_EQ(c.broken_away(), BreakAway::kNone);
    EXPECT_EQ(c.station().distance_m, 2.0);
  }
  {
    // The operator's: held through SAFE and the rejoin, until an approach.
    StationControl c(setup, modes);
    ASSERT_TRUE(c.apply(command(ais::StationAction::kBreakAway), C).applied);
    EXPECT_FALSE(c.break_away_for_safe());
    EXPECT_TRUE(c.rejoin().applied);
    EXPECT_EQ(c.broken_away(), BreakAway::kOperator);
    EXPECT_EQ(c.station().distance_m, 4.0);
    ASSERT_TRUE(c.apply(command(ais::StationAction::kApproach), ais::CoordinationMode::kReentering)
                    .applied);
    EXPECT_EQ(c.station().distance_m, 1.0);
  }
  {
    // An operator's break-away while the SAFE policy's is in force makes it the operator's.
    StationControl c(setup, modes);
    ASSERT_TRUE(c.break_away_for_safe());
    EXPECT_TRUE(c.apply(command(ais::StationAction::kBreakAway), S).applied);
    EXPECT_EQ(c.broken_away(), BreakAway::kOperator);
    c.rejoin();
    EXPECT_EQ(c.station().distance_m, 4.0);
  }
  {
    // --start-standby: broken away from the start, the scenario's station kept.
    StationOptions standby;
    standby.start_standby = true;
    StationControl c(setup, modes, standby);
    EXPECT_EQ(c.broken_away(), BreakAway::kStandby);
    EXPECT_EQ(c.station().distance_m, 4.0);
    ASSERT_TRUE(c.kept_station());
    EXPECT_EQ(c.kept_station()->distance_m, 1.0);
    c.rejoin();
    EXPECT_EQ(c.broken_away(), BreakAway::kStandby);
    ASSERT_TRUE(c.apply(command(ais::StationAction::kApproach), C).applied);
    EXPECT_EQ(c.broken_away(), BreakAway::kNone);
    EXPECT_EQ(c.station().distance_m, 1.0);
    // Standby needs a break-away beyond the station: t3.1's station is the leader itself (d 0,
    // 3 d = 0).
    EXPECT_THROW(StationControl(scenario("t3.1"), ModeConfig{}, standby), std::invalid_argument);
  }
}

// --start-standby in the loop: the follower starts on its station, glides out to the standby
// station and waits there; the approach brings it in.
TEST(StationControl, StandbyWaitsAtTheBreakAwayStationUntilTheApproach) {
  const sim::SimulationSetup setup = scenario("t5.1");
  StationOptions standby;
  standby.start_standby = true;
  StationControl c(setup, ModeConfig{}, standby);
  Loop loop(setup, c);
  loop.run_to(100.0);
  const double waiting = max_of(loop.records, 70.0, 100.0, &Record::error_m);
  const double distance = loop.records.back().distance_m;
  ASSERT_TRUE(c.apply(command(ais::StationAction::kApproach), ais::CoordinationMode::kCoordinating)
                  .applied);
  loop.run_to(180.0);
  std::cout << "[ standby  ] t5.1: waits at " << distance << " m (|e| <= " << waiting
            << " m), after the approach " << loop.records.back().distance_m << " m; max thrust "
            << "step after the start " << max_thrust_step(loop.records, 1.0, 180.0) << " N\n";
  EXPECT_NEAR(distance, 3.0, 0.02);
  EXPECT_LT(waiting, 0.05);
  EXPECT_NEAR(loop.records.back().distance_m, 1.0, 0.02);
}

}  // namespace
}  // namespace alongside::follower
