// monitor_core: the leader pose at a state's time, the formation error and its statistics,
// per-topic counts, lost samples and bursts, unexpected MMSIs, the second-follower window, the
// alarms, and the JSON line of a known state.
#include "services/monitor/monitor_core.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "tests/unit/monitor/samples.h"

namespace alongside::monitor {
namespace {

using namespace samples;  // NOLINT(build/namespaces): the test samples

// ---- leader_pose_at ----------------------------------------------------------------------

std::deque<LeaderSample> history(std::initializer_list<std::pair<double, Eigen::Vector3d>> xs) {
  std::deque<LeaderSample> h;
  for (const auto& [t_s, eta] : xs) h.push_back({at(t_s), eta});
  return h;
}

TEST(LeaderPoseAt, InterpolatesBetweenTheBracketingReports) {
  const auto h = history({{0.0, {0, 0, 0.1}}, {1.0, {10, 0, 0.1}}, {2.0, {20, 4, 0.3}}});
  const auto mid = leader_pose_at(h, at(1.5));
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->x(), 15.0, 1e-9);
  EXPECT_NEAR(mid->y(), 2.0, 1e-9);
  EXPECT_NEAR(mid->z(), 0.2, 1e-9);
  const auto exact = leader_pose_at(h, at(1.0));
  ASSERT_TRUE(exact);
  EXPECT_NEAR(exact->x(), 10.0, 1e-12);
}

TEST(LeaderPoseAt, UnwrapsTheHeadingAcrossNorth) {
  // 359 deg -> 1 deg: halfway is north (0 or 2 pi), not south.
  const double a = ais::deg_to_rad(359.0), b = ais::deg_to_rad(1.0);
  const auto h = history({{0.0, {0, 0, a}}, {1.0, {0, 0, b}}});
  const auto mid = leader_pose_at(h, at(0.5));
  ASSERT_TRUE(mid);
  EXPECT_NEAR(std::remainder(mid->z(), 2 * kPi), 0.0, 1e-9);
  const auto quarter = leader_pose_at(h, at(0.25));
  ASSERT_TRUE(quarter);
  EXPECT_NEAR(std::remainder(quarter->z() - ais::deg_to_rad(359.5), 2 * kPi), 0.0, 1e-9);
}

TEST(LeaderPoseAt, ExtrapolatesAtMostOneReportPeriod) {
  const auto h = history({{0.0, {0, 0, 0}}, {0.1, {1, 0, 0.01}}});
  const auto ahead = leader_pose_at(h, at(0.2));  // exactly one period ahead
  ASSERT_TRUE(ahead);
  EXPECT_NEAR(ahead->x(), 2.0, 1e-9);
  EXPECT_NEAR(ahead->z(), 0.02, 1e-9);
  EXPECT_FALSE(leader_pose_at(h, at(0.2) + 1));                         // one ns more
  EXPECT_FALSE(leader_pose_at(h, at(-0.1)));                            // older than the history
  EXPECT_FALSE(leader_pose_at(history({{0.0, {0, 0, 0}}}), at(0.05)));  // one report
  EXPECT_FALSE(leader_pose_at({}, at(0.0)));
}

// ---- formation_error ---------------------------------------------------------------------

TEST(FormationError, IsInTheLeaderFrameWithItsSigns) {
  // Leader at the origin heading east (psi = pi/2); station 1 m to port = 1 m north.
  const Eigen::Vector3d leader(0, 0, kPi / 2);
  const control::ReferenceOffset port{1.0, -kPi / 2, 0.0};
  const FormationError on = formation_error({1.0, 0.0, kPi / 2}, leader, port);
  EXPECT_NEAR(on.position_error_m, 0.0, 1e-12);
  // 0.1 m further east = ahead of the leader: along +0.1.
  const FormationError ahead = formation_error({1.0, 0.1, kPi / 2}, leader, port);
  EXPECT_NEAR(ahead.along_m, 0.1, 1e-12);
  EXPECT_NEAR(ahead.across_m, 0.0, 1e-12);
  // 0.2 m further north = further to port: across -0.2 (starboard +).
  const FormationError out = formation_error({1.2, 0.0, kPi / 2 + 0.05}, leader, port);
  EXPECT_NEAR(out.along_m, 0.0, 1e-12);
  EXPECT_NEAR(out.across_m, -0.2, 1e-12);
  EXPECT_NEAR(out.heading_rad, 0.05, 1e-12);
  EXPECT_NEAR(out.position_error_m, 0.2, 1e-12);
  // Heading error wrapped: 2 pi - 0.01 off is -0.01.
  const FormationError wrapped =
      formation_error({1.0, 0.0, kPi / 2 + 2 * kPi - 0.01}, leader, port);
  EXPECT_NEAR(wrapped.heading_rad, -0.01, 1e-9);
}

// ---- MonitorCore ---------------------------------------------------------------------------

TEST(MonitorCore, RejectsABadConfigNamingTheField) {
  MonitorConfig c = config();
  c.stale_after_s = 0.0;
  try {
    MonitorCore core(c);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stale_after_s"), std::string::npos) << e.what();
  }
  c = config();
  c.vessel_mmsi = kLeader;
  EXPECT_THROW(MonitorCore{c}, std::invalid_argument);
  c = config();
  c.reference.distance_m = -1.0;
  EXPECT_THROW(MonitorCore{c}, std::invalid_argument);
}

TEST(MonitorCore, MeasuresTheFormationAgainstTheInterpolatedLeader) {
  MonitorCore core(config());
  // Leader heading north at 1 m/s: N = t. Station 1 m to port: [t, -1].
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0, 1.0), at(0.0));
  core.on_sample(report(kLeader, 1, 1.0, 1.0, 0.0, 0.0, 1.0), at(1.0));
  // A state at t = 0.5, 0.1 m ahead of its station, heading north.
  core.on_sample(own(0, 0.5, 0.6, -1.0, 0.0), at(1.0));
  Snapshot s = core.snapshot(at(1.0));
  ASSERT_TRUE(s.formation);
  EXPECT_NEAR(s.formation->error.along_m, 0.1, 1e-6);
  EXPECT_NEAR(s.formation->error.across_m, 0.0, 1e-6);
  EXPECT_NEAR(s.formation->error.heading_rad, 0.0, 1e-9);
  EXPECT_NEAR(s.formation->at_t_s, 0.5, 1e-12);
  // Extrapolated: t = 1.8, exactly on station.
  core.on_sample(own(1, 1.8, 1.8, -1.0, 0.0), at(1.8));
  s = core.snapshot(at(1.8));
  EXPECT_NEAR(s.formation->error.position_error_m, 0.0, 1e-6);
  EXPECT_EQ(s.formation_stats.samples, 2U);
  // More than one report period ahead: held until the report that brackets it.
  core.on_sample(own(2, 2.5, 2.5, -1.0, 0.0), at(2.5));
  s = core.snapshot(at(2.5));
  EXPECT_EQ(s.formation_stats.samples, 2U);
  EXPECT_NEAR(s.formation->at_t_s, 1.8, 1e-12);
  EXPECT_TRUE(s.vessel);
  EXPECT_NEAR(*s.vessel->north_m, 2.5, 1e-6);  // the vessel's picture updates at once
  core.on_sample(report(kLeader, 2, 3.0, 3.0, 0.0, 0.0, 1.0), at(3.0));
  s = core.snapshot(at(3.0));
  EXPECT_EQ(s.formation_stats.samples, 3U);
  EXPECT_NEAR(s.formation->at_t_s, 2.5, 1e-12);
  EXPECT_NEAR(s.formation->error.position_error_m, 0.0, 1e-6);  // interpolated: on station
  // Older than the history: skipped and counted.
  core.on_sample(own(3, -1.0, 0.0, 0.0, 0.0), at(3.0));
  s = core.snapshot(at(3.0));
  EXPECT_EQ(s.formation_stats.samples, 3U);
  EXPECT_EQ(s.formation_stats.skipped, 1U);
  EXPECT_NEAR(s.formation->at_t_s, 2.5, 1e-12);
}

TEST(MonitorCore, UsesTheOffsetOfTheNewestStatus) {
  MonitorCore core(config());
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0), at(0.0));
  ais::CoordinationStatus st = status(7, 0, 0.0);
  st.reference_distance_m = 2.0;
  st.reference_bearing_rad = kPi / 2;  // 2 m to starboard = east
  core.on_sample(st, at(0.0));
  EXPECT_NEAR(core.reference().distance_m, 2.0, 0.0);
  core.on_sample(own(0, 0.0, 0.0, 2.0, 0.0), at(0.0));
  const Snapshot s = core.snapshot(at(0.0));
  EXPECT_NEAR(s.formation->error.position_error_m, 0.0, 1e-6);
  EXPECT_NEAR(s.reference.bearing_rad, kPi / 2, 0.0);
}

TEST(MonitorCore, StatisticsStartAtSteadyFrom) {
  MonitorConfig c = config();
  c.steady_from_s = 1.0;
  MonitorCore core(c);
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0), at(0.0));
  core.on_sample(report(kLeader, 1, 0.1, 0.0, 0.0, 0.0), at(0.1));
  core.on_sample(own(0, 0.1, 5.0, -1.0, 0.0), at(0.1));  // 5 m off, before the window
  for (std::uint64_t k = 2; k <= 12; ++k) {
    const double t = 0.1 * static_cast<double>(k);
    core.on_sample(report(kLeader, k, t, 0.0, 0.0, 0.0), at(t));
  }
  core.on_sample(own(1, 1.0, 0.3, -1.0, 0.0), at(1.0));  // 0.3 m, at the window's start
  core.on_sample(own(2, 1.1, 0.0, -1.4, 0.2), at(1.1));  // 0.4 m, heading 0.2
  const FormationStats st = core.snapshot(at(1.2)).formation_stats;
  EXPECT_EQ(st.samples, 2U);
  EXPECT_EQ(st.since_t_s, 1.0);
  EXPECT_NEAR(*st.rms_position_error_m, std::sqrt((0.09 + 0.16) / 2), 1e-6);
  EXPECT_NEAR(*st.max_position_error_m, 0.4, 1e-6);
  EXPECT_NEAR(*st.max_abs_heading_error_rad, 0.2, 1e-9);
}

TEST(MonitorCore, SeparationIsToTheInterpolatedLeaderAndItsMinimumCoversTheWholeRun) {
  MonitorConfig c = config();
  c.steady_from_s = 100.0;  // the minimum is not limited to the steady window
  c.min_separation_m = 0.8;
  MonitorCore core(c);
  // Leader heading north at 1 m/s: N = t, E = 0.
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0, 1.0), at(0.0));
  core.on_sample(report(kLeader, 1, 1.0, 1.0, 0.0, 0.0, 1.0), at(1.0));
  // t = 0.5: leader at [0.5, 0]; vessel at [0.5, -1]: 1 m abeam.
  core.on_sample(own(0, 0.5, 0.5, -1.0, 0.0), at(1.0));
  Snapshot s = core.snapshot(at(1.0));
  ASSERT_TRUE(s.formation);
  EXPECT_NEAR(s.formation->separation_m, 1.0, 1e-6);
  EXPECT_EQ(s.formation_stats.samples, 0U);  // before the steady window
  ASSERT_TRUE(s.formation_stats.min_separation_m);
  EXPECT_NEAR(*s.formation_stats.min_separation_m, 1.0, 1e-6);
  EXPECT_NEAR(*s.formation_stats.min_separation_at_t_s, 0.5, 1e-12);
  EXPECT_TRUE(s.alarms.empty());
  // t = 0.75: vessel at [0.25, -0.6]: 0.5 m behind and 0.6 m to port of the interpolated
  // leader [0.75, 0]; sqrt(0.25 + 0.36) = 0.781 m < 0.8 m: separation_low.
  core.on_sample(own(1, 0.75, 0.25, -0.6, 0.0), at(1.0));
  s = core.snapshot(at(1.0));
  EXPECT_NEAR(s.formation->separation_m, std::sqrt(0.61), 1e-6);
  EXPECT_NEAR(*s.formation_stats.min_separation_m, std::sqrt(0.61), 1e-6);
  EXPECT_NEAR(*s.formation_stats.min_separation_at_t_s, 0.75, 1e-12);
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_EQ(s.alarms[0].kind, AlarmKind::kSeparationLow);
  EXPECT_NE(s.alarms[0].detail.find("separation_m=0.781"), std::string::npos) << s.alarms[0].detail;
  EXPECT_EQ(s.alarms[0].severity, AlarmSeverity::kAlarm);
  // Clear again at t = 0.9 (1.2 m abeam); the minimum stays. The alarm stays listed, cleared,
  // until acknowledged.
  core.on_sample(own(2, 0.9, 0.9, -1.2, 0.0), at(1.0));
  s = core.snapshot(at(1.0));
  EXPECT_NEAR(s.formation->separation_m, 1.2, 1e-6);
  EXPECT_EQ(active_count(s), 0U);
  ASSERT_EQ(s.alarms.size(), 1U);
  EXPECT_FALSE(s.alarms[0].active);
  EXPECT_NEAR(*s.formation_stats.min_separation_m, std::sqrt(0.61), 1e-6);
  EXPECT_NEAR(*s.formation_stats.min_separation_at_t_s, 0.75, 1e-12);
  EXPECT_EQ(alarm_name(AlarmKind::kSeparationLow), "separation_low");

  // 0 disables the alarm (the measurement stays).
  MonitorConfig off = config();
  off.min_separation_m = 0.0;
  MonitorCore quiet(off);
  quiet.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0), at(0.0));
  quiet.on_sample(own(0, 0.0, 0.0, -0.1, 0.0), at(0.0));
  s = quiet.snapshot(at(0.0));
  EXPECT_NEAR(s.formation->separation_m, 0.1, 1e-6);
  for (const Alarm& a : s.alarms) EXPECT_NE(a.kind, AlarmKind::kSeparationLow);
  // A negative or non-finite minimum is a bad config.
  MonitorConfig bad = config();
  bad.min_separation_m = -1.0;
  try {
    MonitorCore rejected(bad);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_separation_m"), std::string::npos) << e.what();
  }
}

TEST(MonitorCore, LinkCountsOfTheShellsReadersAppearPerTopic) {
  MonitorCore core(config());
  core.set_link_stats(Topic::kPositionReport, LinkCounts{11, 12, 1});
  core.set_link_stats(Topic::kThrustCommand, LinkCounts{0, 3, 0});
  Snapshot s = core.snapshot(at(0.0));
  const auto& pr = s.topics[static_cast<std::size_t>(Topic::kPositionReport)];
  EXPECT_EQ(pr.dds_lost, 11U);
  EXPECT_EQ(pr.deadline_missed, 12U);
  EXPECT_EQ(pr.alive_writers, 1);
  const auto& tc = s.topics[static_cast<std::size_t>(Topic::kThrustCommand)];
  EXPECT_EQ(tc.deadline_missed, 3U);
  EXPECT_EQ(tc.alive_writers, 0);
  EXPECT_EQ(s.topics[static_cast<std::size_t>(Topic::kOwnShipState)].dds_lost, 0U);
  // The newest counts win (the shell copies them before every snapshot).
  core.set_link_stats(Topic::kPositionReport, LinkCounts{13, 12, 0});
  s = core.snapshot(at(0.0));
  EXPECT_EQ(s.topics[0].dds_lost, 13U);
  EXPECT_EQ(s.topics[0].alive_writers, 0);
  const std::string text = render_display(s, false);
  EXPECT_NE(text.find("dds_lost"), std::string::npos) << text;
}

TEST(MonitorCore, CountsPerTopicLostAndLogsInvalidOncePerBurst) {
  MonitorCore core(config());
  EXPECT_TRUE(core.on_sample(report(kLeader, 0, 0.0, 0, 0, 0), at(0.0)).empty());
  ais::PositionReport bad = report(kLeader, 1, 0.1, 0, 0, 0);
  bad.latitude_deg = 95.0;
  const auto first = core.on_sample(bad, at(0.1));
  ASSERT_EQ(first.size(), 1U);
  EXPECT_EQ(first[0].severity, Severity::kWarn);
  EXPECT_NE(first[0].message.find("topic=position_report"), std::string::npos) << first[0].message;
  EXPECT_NE(first[0].message.find("mmsi=257000001"), std::string::npos);
  EXPECT_NE(first[0].message.find("sequence_number=1"), std::string::npos);
  EXPECT_NE(first[0].message.find("latitude_deg = 95"), std::string::npos) << first[0].message;
  bad.sog_kn = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(core.on_sample(bad, at(0.15)).empty());  // same burst: counted, not logged
  // Seq 1 and 2 never arrived valid: 3 after 0 is two lost.
  const auto back = core.on_sample(report(kLeader, 3, 0.3, 0, 0, 0), at(0.3));
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].severity, Severity::kInfo);
  EXPECT_NE(back[0].message.find("samples valid again"), std::string::npos);
  EXPECT_NE(back[0].message.find("invalid_in_burst=2"), std::string::npos);
  // The vessel's AIS is its own stream: no loss across MMSIs.
  core.on_sample(report(kVessel, 40, 0.3, 0, -1, 0), at(0.3));
  core.on_sample(report(kVessel, 41, 0.4, 0, -1, 0), at(0.4));
  // A restart (smaller sequence number) is no loss.
  core.on_sample(report(kLeader, 0, 0.5, 0, 0, 0), at(0.5));
  const Snapshot s = core.snapshot(at(0.5));
  const TopicStatus& t = topic(s, Topic::kPositionReport);
  EXPECT_EQ(t.received, 7U);
  EXPECT_EQ(t.accepted, 5U);
  EXPECT_EQ(t.rejected, 2U);
  EXPECT_EQ(t.unexpected_mmsi, 0U);
  EXPECT_EQ(t.lost, 2U);
  EXPECT_NEAR(t.rate_hz, 5.0, 1e-12);  // 5 accepted within the last 1 s
  ASSERT_TRUE(t.age_s);
  EXPECT_NEAR(*t.age_s, 0.0, 1e-12);
  EXPECT_EQ(s.rejected_total, 2U);
  EXPECT_TRUE(has_alarm(s, AlarmKind::kInvalidSamples));
  // The invalid ones leave the window after one period; the rate falls with them.
  const Snapshot later = core.snapshot(at(1.45));
  EXPECT_FALSE(has_alarm(later, AlarmKind::kInvalidSamples));
  EXPECT_NEAR(topic(later, Topic::kPositionReport).rate_hz, 1.0, 1e-12);  // the one at 0.5
  ASSERT_TRUE(s.leader);
  EXPECT_EQ(s.leader->mmsi, kLeader);
}

TEST(MonitorCore, SentinelsAreValidButGiveNoValue) {
  MonitorCore core(config());
  ais::PositionReport r = report(kLeader, 0, 0.0, 0, 0, 0);
  r.sog_kn = ais::kSogNotAvailableKn;
  r.true_heading_deg = ais::kHeadingNotAvailableDeg;
  EXPECT_TRUE(core.on_sample(r, at(0.0)).empty());
  const Snapshot s = core.snapshot(at(0.0));
  EXPECT_EQ(topic(s, Topic::kPositionReport).accepted, 1U);
  ASSERT_TRUE(s.leader);
  EXPECT_FALSE(s.leader->sog_mps);
  EXPECT_FALSE(s.leader->heading_rad);
  EXPECT_TRUE(s.leader->north_m);
  const auto j = nlohmann::json::parse(to_json_line(s, LineType::kStatus));
  EXPECT_TRUE(j["leader"]["sog_mps"].is_null());
  EXPECT_TRUE(j["leader"]["heading_rad"].is_null());
}

TEST(MonitorCore, ReportsUnexpectedMmsisOnceAndKeepsTheAlarmWhileTheyLast) {
  MonitorCore core(config());
  // Position reports and static data from other MMSIs are AIS traffic, not unexpected.
  EXPECT_TRUE(core.on_sample(report(257'000'099, 0, 0.0, 0, 0, 0), at(0.0)).empty());
  ais::StaticVoyageData sv;
  sv.mmsi = 257'000'099;
  sv.name = "STRANGER";
  EXPECT_TRUE(core.on_sample(sv, at(0.0)).empty());
  // The leader's MMSI on own_ship_state is unexpected there.
  ais::OwnShipState wrong = own(0, 0.2, 0, 0, 0);
  wrong.position.mmsi = kLeader;
  const auto first = core.on_sample(wrong, at(0.2));
  ASSERT_EQ(first.size(), 1U);
  EXPECT_NE(first[0].message.find("mmsi=257000001"), std::string::npos) << first[0].message;
  EXPECT_TRUE(core.on_sample(wrong, at(0.25)).empty());  // once per MMSI
  ais::ThrustCommand cmd = command(3, 0, 0.2);
  cmd.vessel_mmsi = 257'000'077;
  EXPECT_EQ(core.on_sample(cmd, at(0.2)).size(), 1U);
  ais::CoordinationStatus st = status(3, 0, 0.2);
  st.leader_mmsi = 257'000'088;
  EXPECT_EQ(core.on_sample(st, at(0.2)).size(), 1U);
  ais::StationSetpoint sp;
  sp.vessel_mmsi = 257'000'066;
  sp.leader_mmsi = kLeader;
  EXPECT_EQ(core.on_sample(sp, at(0.2)).size(), 1U);
  Snapshot s = core.snapshot(at(0.3));
  EXPECT_EQ(topic(s, Topic::kPositionReport).unexpected_mmsi, 0U);
  EXPECT_EQ(topic(s, Topic::kPositionReport).traffic, 1U);
  EXPECT_EQ(topic(s, Topic::kPositionReport).accepted, 0U);
  EXPECT_EQ(topic(s, Topic::kStaticVoyageData).traffic, 1U);
  EXPECT_EQ(topic(s, Topic::kOwnShipState).unexpected_mmsi, 2U);
  EXPECT_EQ(topic(s, Topic::kThrustCommand).unexpected_mmsi, 1U);
  EXPECT_EQ(topic(s, Topic::kCoordinationStatus).unexpected_mmsi, 1U);
  EXPECT_EQ(topic(s, Topic::kStationSetpoint).unexpected_mmsi, 1U);
  EXPECT_EQ(s.rejected_total, 5U);
  EXPECT_FALSE(s.follower);
  const Alarm* a = active_alarm(s, AlarmKind::kUnexpectedMmsi);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->detail, "mmsis=257000001,257000066,257000077,257000088");
  EXPECT_EQ(a->severity, AlarmSeverity::kWarning);
  // Gone for longer than the presence window: cleared.
  s = core.snapshot(at(0.25 + kPresenceWindowS + 0.01));
  EXPECT_FALSE(has_alarm(s, AlarmKind::kUnexpectedMmsi));
}

TEST(MonitorCore, SecondFollowerWithinFiveSeconds) {
  MonitorCore core(config());
  const auto a = core.on_sample(status(1, 0, 0.0), at(0.0));
  ASSERT_EQ(a.size(), 1U);
  EXPECT_EQ(a[0].severity, Severity::kInfo);
  EXPECT_FALSE(has_alarm(core.snapshot(at(0.0)), AlarmKind::kSecondFollower));
  const auto b = core.on_sample(command(2, 0, 4.0), at(4.0));
  ASSERT_EQ(b.size(), 1U);
  EXPECT_EQ(b[0].severity, Severity::kError);
  EXPECT_NE(b[0].message.find("follower_id=2"), std::string::npos) << b[0].message;
  EXPECT_TRUE(core.on_sample(command(2, 1, 4.1), at(4.1)).empty());  // once per id
  Snapshot s = core.snapshot(at(4.1));
  ASSERT_TRUE(has_alarm(s, AlarmKind::kSecondFollower));
  EXPECT_EQ(s.commands.followers, (std::vector<std::uint32_t>{2}));
  EXPECT_EQ(s.commands.received, 2U);
  EXPECT_EQ(s.commands.accepted, 2U);
  ASSERT_TRUE(s.commands.last);
  EXPECT_EQ(s.commands.last->follower_id, 2U);
  EXPECT_FALSE(s.commands.last->leader_report_age_s);
  // Follower 1 silent for more than 5 s: the alarm clears.
  s = core.snapshot(at(5.01));
  EXPECT_FALSE(has_alarm(s, AlarmKind::kSecondFollower));
  // A new follower long after the first went quiet is not a second one.
  MonitorCore other(config());
  other.on_sample(status(1, 0, 0.0), at(0.0));
  const auto c = other.on_sample(status(9, 0, 6.0), at(6.0));
  ASSERT_EQ(c.size(), 1U);
  EXPECT_EQ(c[0].severity, Severity::kInfo);
}

TEST(MonitorCore, AlarmsRaiseAndClear) {
  MonitorConfig cfg = config();
  MonitorCore core(cfg);
  AlarmLog log;
  // No leader report 1.5 s after start: report_gap.
  Snapshot s = core.snapshot(at(1.5));
  ASSERT_TRUE(has_alarm(s, AlarmKind::kReportGap));
  auto events = log.update(s.alarms);
  ASSERT_EQ(events.size(), 1U);
  EXPECT_NE(events[0].message.find("alarm raised kind=report_gap"), std::string::npos);
  EXPECT_TRUE(log.update(s.alarms).empty());  // still active: nothing new
  core.on_sample(report(kLeader, 0, 1.5, 0, 0, 0), at(1.5));
  s = core.snapshot(at(2.0));
  EXPECT_FALSE(has_alarm(s, AlarmKind::kReportGap));
  events = log.update(s.alarms);
  ASSERT_EQ(events.size(), 1U);
  EXPECT_NE(events[0].message.find("alarm cleared kind=report_gap"), std::string::npos);
  EXPECT_TRUE(has_alarm(core.snapshot(at(2.6)), AlarmKind::kReportGap));  // age 1.1 s

  // Vessel not under command: commands_stale; back under way: cleared.
  ais::OwnShipState st = own(0, 2.0, 0, -1, 0);
  st.position.navigation_status = 2;
  core.on_sample(st, at(2.0));
  s = core.snapshot(at(2.0));
  EXPECT_TRUE(has_alarm(s, AlarmKind::kCommandsStale));
  EXPECT_TRUE(*s.vessel->stale);
  st = own(1, 2.1, 0, -1, 0);
  core.on_sample(st, at(2.1));
  EXPECT_FALSE(has_alarm(core.snapshot(at(2.1)), AlarmKind::kCommandsStale));

  // Follower in safe mode.
  ais::CoordinationStatus cs = status(1, 0, 2.2);
  cs.mode = ais::CoordinationMode::kSafe;
  core.on_sample(cs, at(2.2));
  EXPECT_TRUE(has_alarm(core.snapshot(at(2.2)), AlarmKind::kFollowerSafe));
  cs = status(1, 1, 2.3);
  core.on_sample(cs, at(2.3));
  EXPECT_FALSE(has_alarm(core.snapshot(at(2.3)), AlarmKind::kFollowerSafe));
}

TEST(MonitorCore, JsonLineOfAKnownState) {
  MonitorCore core(config());
  ais::StaticVoyageData sv;
  sv.mmsi = kLeader;
  sv.name = "ALONGSIDE LEADER";
  sv.call_sign = "LEADER1";
  core.on_sample(sv, at(0.0));
  core.on_sample(report(kLeader, 0, 0.0, 0, 0, 0), at(0.0));
  core.on_sample(report(kLeader, 1, 0.1, 0, 0, 0), at(0.1));
  core.on_sample(own(0, 0.1, 0.1, -1.0, 0.0), at(0.1));
  ais::CoordinationStatus cs = status(42, 0, 0.1);
  cs.along_error_m = 0.1;
  cs.commands_sent = 10;
  cs.setpoints_refused = 1;
  cs.reports_deadline_missed = 5;
  cs.reports_dds_lost = 6;
  cs.leader_alive = true;
  cs.own_states_deadline_missed = 7;
  cs.commands_deadline_missed = 8;
  core.on_sample(cs, at(0.1));
  core.set_link_stats(Topic::kOwnShipState, LinkCounts{3, 4, 1});
  ais::ThrustCommand cmd = command(42, 0, 0.1);
  cmd.leader_report_time_ns = at(0.05);
  core.on_sample(cmd, at(0.1));
  const Snapshot s = core.snapshot(at(0.5));
  const std::string line = to_json_line(s, LineType::kFinal);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto j = nlohmann::json::parse(line);
  EXPECT_EQ(j["type"], "final");
  EXPECT_NEAR(j["t_s"].get<double>(), 0.5, 1e-9);
  EXPECT_EQ(j["unix_ns"].get<std::int64_t>(), at(0.5));
  for (const char* key : {"position_report", "static_voyage_data", "own_ship_state",
                          "thrust_command", "coordination_status", "station_setpoint"}) {
    ASSERT_TRUE(j["topics"].contains(key)) << key;
    for (const char* field : {"received", "accepted", "rejected", "unexpected_mmsi", "lost",
                              "rate_hz", "age_s", "dds_lost", "deadline_missed", "alive_writers"}) {
      EXPECT_TRUE(j["topics"][key].contains(field)) << key << "." << field;
    }
  }
  EXPECT_EQ(j["topics"]["own_ship_state"]["dds_lost"], 3);
  EXPECT_EQ(j["topics"]["own_ship_state"]["deadline_missed"], 4);
  EXPECT_EQ(j["topics"]["own_ship_state"]["alive_writers"], 1);
  EXPECT_EQ(j["topics"]["position_report"]["dds_lost"], 0);
  EXPECT_EQ(j["topics"]["position_report"]["accepted"], 2);
  EXPECT_NEAR(j["topics"]["position_report"]["age_s"].get<double>(), 0.4, 1e-9);
  EXPECT_TRUE(j["topics"]["station_setpoint"]["age_s"].is_null());
  EXPECT_EQ(j["rejected_total"], 0);
  EXPECT_EQ(j["leader"]["mmsi"], kLeader);
  EXPECT_EQ(j["leader"]["name"], "ALONGSIDE LEADER");
  EXPECT_FALSE(j["leader"].contains("stale"));
  EXPECT_TRUE(j["vessel"]["name"].is_null());
  EXPECT_EQ(j["vessel"]["stale"], false);
  EXPECT_NEAR(j["vessel"]["east_m"].get<double>(), -1.0, 1e-6);
  EXPECT_EQ(j["follower"]["follower_id"], 42);
  EXPECT_EQ(j["follower"]["mode"], "coordinating");
  EXPECT_EQ(j["follower"]["scheme"], "observer_controller");
  EXPECT_EQ(j["follower"]["feedback"], "state");
  EXPECT_EQ(j["follower"]["along_error_m"], 0.1);
  EXPECT_EQ(j["follower"]["commands_sent"], 10);
  EXPECT_EQ(j["follower"]["setpoints_refused"], 1);
  EXPECT_EQ(j["follower"]["reports_deadline_missed"], 5);
  EXPECT_EQ(j["follower"]["reports_dds_lost"], 6);
  EXPECT_EQ(j["follower"]["leader_alive"], true);
  EXPECT_EQ(j["follower"]["own_states_deadline_missed"], 7);
  EXPECT_EQ(j["follower"]["commands_deadline_missed"], 8);
  for (const char* field :
       {"across_error_m", "heading_error_rad", "report_age_s", "reports_received",
        "reports_rejected", "reports_lost", "own_states_received", "own_states_rejected",
        "own_states_lost", "setpoints_applied", "setpoints_rejected", "saturation_fraction",
        "reference", "age_s"}) {
    EXPECT_TRUE(j["follower"].contains(field)) << field;
  }
  EXPECT_NEAR(j["formation"]["along_m"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(j["formation"]["across_m"].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(j["formation"]["position_error_m"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(j["formation"]["at_t_s"].get<double>(), 0.1, 1e-9);
  // The vessel at [0.1, -1.0], the leader at the origin: sqrt(0.01 + 1).
  EXPECT_NEAR(j["formation"]["separation_m"].get<double>(), std::sqrt(1.01), 1e-6);
  EXPECT_NEAR(j["formation_stats"]["min_separation_m"].get<double>(), std::sqrt(1.01), 1e-6);
  EXPECT_NEAR(j["formation_stats"]["min_separation_at_t_s"].get<double>(), 0.1, 1e-9);
  EXPECT_EQ(j["formation_stats"]["samples"], 1);
  EXPECT_NEAR(j["formation_stats"]["rms_position_error_m"].get<double>(), 0.1, 1e-6);
  EXPECT_EQ(j["reference"]["distance_m"], 1.0);
  EXPECT_EQ(j["commands"]["received"], 1);
  EXPECT_EQ(j["commands"]["followers"], nlohmann::json::array({42}));
  EXPECT_NEAR(j["commands"]["last"]["leader_report_age_s"].get<double>(), 0.05, 1e-9);
  EXPECT_EQ(j["commands"]["last"]["force_y_n"], 2.5);
  ASSERT_TRUE(j["alarms"].is_array());
  EXPECT_TRUE(j["alarms"].empty()) << j["alarms"].dump();

  // Before anything: the nulls.
  const auto empty = nlohmann::json::parse(
      to_json_line(MonitorCore(config()).snapshot(at(0.0)), LineType::kStatus));
  EXPECT_EQ(empty["type"], "status");
  for (const char* key : {"leader", "vessel", "follower", "formation"}) {
    EXPECT_TRUE(empty[key].is_null()) << key;
  }
  EXPECT_TRUE(empty["formation_stats"]["rms_position_error_m"].is_null());
  EXPECT_TRUE(empty["formation_stats"]["min_separation_m"].is_null());
  EXPECT_TRUE(empty["formation_stats"]["min_separation_at_t_s"].is_null());
  EXPECT_EQ(empty["topics"]["position_report"]["alive_writers"], 0);
  EXPECT_TRUE(empty["commands"]["last"].is_null());
}

TEST(RenderDisplay, ShowsTheAlarmsAndErrorsInMillimetres) {
  MonitorCore core(config());
  core.on_sample(report(kLeader, 0, 0.0, 0, 0, 0), at(0.0));
  core.on_sample(report(kLeader, 1, 0.1, 0, 0, 0), at(0.1));
  core.on_sample(own(0, 0.1, 0.0125, -1.0, 0.0), at(0.1));
  core.on_sample(status(1, 0, 0.1), at(0.1));
  core.on_sample(status(2, 0, 0.1), at(0.1));
  const std::string plain = render_display(core.snapshot(at(0.2)), false);
  EXPECT_NE(plain.find("along 12.5 mm"), std::string::npos) << plain;
  EXPECT_NE(plain.find("ALARM second_follower"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("\x1b["), std::string::npos);
  const std::string ansi = render_display(core.snapshot(at(0.2)), true);
  EXPECT_NE(ansi.find("\x1b[1;31m"), std::string::npos);
}

}  // namespace
}  // namespace alongside::monitor
