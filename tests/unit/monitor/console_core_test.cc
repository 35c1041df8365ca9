// monitor_core for the console (issue 6): the fleet table (traffic, n/a fields, hull sizes,
// expiry, bound), link rows and their states, the new alarms (thrust saturated, cpa, outliers
// rejected) with hold and acknowledgement, the reference point, the follower's leader estimate
// and the thrust against its limits.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/ais/units.h"
#include "services/monitor/monitor_core.h"
#include "tests/unit/monitor/samples.h"

namespace alongside::monitor {
namespace {

using namespace samples;  // NOLINT(build/namespaces): the test samples

constexpr std::uint32_t kShipA = 231'000'001;
constexpr std::uint32_t kShipB = 231'000'002;
constexpr std::uint32_t kShipC = 231'000'003;

const FleetVessel* row(const Snapshot& s, std::uint32_t mmsi) {
  for (const FleetVessel& v : s.fleet) {
    if (v.mmsi == mmsi) return &v;
  }
  return nullptr;
}

const LinkRow* link(const Snapshot& s, Topic t, std::uint32_t key) {
  for (const LinkRow& r : s.links) {
    if (r.topic == t && r.key == key) return &r;
  }
  return nullptr;
}

ais::StaticVoyageData voyage(std::uint32_t mmsi, std::uint64_t seq, double t_s,
                             const std::string& name) {
  ais::StaticVoyageData d;
  d.mmsi = mmsi;
  d.sequence_number = seq;
  d.source_time_ns = at(t_s);
  d.name = name;
  d.ship_type = 70;
  d.to_bow_m = 80;
  d.to_stern_m = 20;
  d.to_port_m = 6;
  d.to_starboard_m = 10;
  return d;
}

// ---- fleet table ---------------------------------------------------------------------------

TEST(Fleet, TrafficIsKeptPerMmsiWithNotAvailableAsNullopt) {
  MonitorConfig c = config();
  c.hulls[kLeader] = {2.27, 0.4};
  MonitorCore core(c);
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0, 0.1), at(0.0));
  core.on_sample(own(0, 0.0, 0.0, -1.0, 0.0), at(0.0));
  // Ship A: full report; ship B: heading, SOG, COG and navigation status n/a, class B.
  core.on_sample(report(kShipA, 5, 0.0, 100.0, -50.0, kPi / 2, 3.0), at(0.0));
  ais::PositionReport b = report(kShipB, 0, 0.5, -20.0, 30.0, 0.0);
  b.true_heading_deg = ais::kHeadingNotAvailableDeg;
  b.sog_kn = ais::kSogNotAvailableKn;
  b.cog_deg = ais::kCogNotAvailableDeg;
  b.navigation_status = ais::kNavigationStatusNotAvailable;
  b.ais_class = ais::AisClass::kB;
  core.on_sample(b, at(0.5));
  core.on_sample(voyage(kShipA, 0, 0.2, "NORDIC \"STAR\""), at(0.2));
  // Ship A's sequence jumps 5 -> 8: two traffic samples lost.
  core.on_sample(report(kShipA, 8, 1.0, 103.0, -50.0, kPi / 2, 3.0), at(1.0));
  // C: only static data, no dimensions (n/a).
  ais::StaticVoyageData sc = voyage(kShipC, 0, 1.0, "");
  sc.to_bow_m = 0;
  sc.ship_type = 0;
  core.on_sample(sc, at(1.0));

  Snapshot s = core.snapshot(at(1.5));
  EXPECT_TRUE(s.fleet.empty());  // rows only when asked for
  EXPECT_EQ(s.fleet_count, 5U);
  s = core.snapshot(at(1.5), true);
  ASSERT_EQ(s.fleet.size(), 5U);
  for (std::size_t i = 1; i < s.fleet.size(); ++i) EXPECT_LT(s.fleet[i - 1].mmsi, s.fleet[i].mmsi);
  EXPECT_EQ(topic(s, Topic::kPositionReport).traffic, 3U);
  EXPECT_EQ(topic(s, Topic::kPositionReport).traffic_lost, 2U);
  EXPECT_EQ(topic(s, Topic::kPositionReport).lost, 0U);  // the formation streams only
  EXPECT_EQ(topic(s, Topic::kPositionReport).accepted, 1U);
  EXPECT_EQ(topic(s, Topic::kStaticVoyageData).traffic, 2U);
  EXPECT_EQ(topic(s, Topic::kPositionReport).unexpected_mmsi, 0U);
  EXPECT_FALSE(has_alarm(s, AlarmKind::kUnexpectedMmsi));

  const FleetVessel* a = row(s, kShipA);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->role, FleetRole::kTraffic);
  EXPECT_EQ(a->name, "NORDIC \"STAR\"");
  EXPECT_EQ(a->ship_type, 70);
  EXPECT_NEAR(*a->north_m, 103.0, 1e-6);
  EXPECT_NEAR(*a->east_m, -50.0, 1e-6);
  EXPECT_NEAR(*a->heading_rad, kPi / 2, 1e-6);
  EXPECT_NEAR(*a->cog_rad, kPi / 2, 1e-6);
  EXPECT_NEAR(*a->sog_mps, 3.0, 1e-9);
  EXPECT_NEAR(*a->at_t_s, 1.0, 1e-9);
  EXPECT_NEAR(*a->age_s, 0.5, 1e-9);
  EXPECT_EQ(a->length_m, 100.0);
  EXPECT_EQ(a->beam_m, 16.0);
  EXPECT_EQ(a->nav_status, 0);
  EXPECT_EQ(a->ais_class, ais::AisClass::kA);
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(103.0, -50.0));
  EXPECT_NEAR(*a->lat_deg, p.latitude_deg, 1e-9);
  EXPECT_NEAR(*a->lon_deg, p.longitude_deg, 1e-9);

  const FleetVessel* bb = row(s, kShipB);
  ASSERT_TRUE(bb);
  EXPECT_FALSE(bb->heading_rad);
  EXPECT_FALSE(bb->sog_mps);
  EXPECT_FALSE(bb->cog_rad);
  EXPECT_FALSE(bb->nav_status);
  EXPECT_FALSE(bb->name);
  EXPECT_FALSE(bb->length_m);
  EXPECT_EQ(bb->ais_class, ais::AisClass::kB);
  EXPECT_NEAR(*bb->north_m, -20.0, 1e-6);

  const FleetVessel* cc = row(s, kShipC);
  ASSERT_TRUE(cc);
  EXPECT_FALSE(cc->north_m);  // no position heard
  EXPECT_FALSE(cc->at_t_s);
  EXPECT_FALSE(cc->length_m);  // one dimension n/a: no size
  EXPECT_FALSE(cc->ship_type);
  EXPECT_FALSE(cc->name);
  EXPECT_NEAR(*cc->age_s, 0.5, 1e-9);

  const FleetVessel* leader = row(s, kLeader);
  ASSERT_TRUE(leader);
  EXPECT_EQ(leader->role, FleetRole::kLeader);
  EXPECT_EQ(leader->length_m, 2.27);  // the configured hull wins
  EXPECT_EQ(leader->beam_m, 0.4);
  const FleetVessel* vessel = row(s, kVessel);
  ASSERT_TRUE(vessel);  // from its OwnShipState
  EXPECT_EQ(vessel->role, FleetRole::kVessel);
  EXPECT_NEAR(*vessel->east_m, -1.0, 1e-6);
}

TEST(Fleet, AnOlderReportDoesNotMoveTheShip) {
  MonitorCore core(config());
  core.on_sample(report(kShipA, 1, 2.0, 10.0, 0.0, 0.0), at(2.0));
  core.on_sample(report(kShipA, 0, 1.0, 5.0, 0.0, 0.0), at(2.1));  // late, reordered
  const Snapshot s = core.snapshot(at(2.2), true);
  EXPECT_NEAR(*row(s, kShipA)->north_m, 10.0, 1e-6);
  EXPECT_EQ(topic(s, Topic::kPositionReport).traffic, 2U);
}

TEST(Fleet, UnheardVesselsExpire) {
  MonitorConfig c = config();
  c.vessel_timeout_s = 10.0;
  MonitorCore core(c);
  core.on_sample(report(kShipA, 0, 0.0, 0, 0, 0), at(0.0));
  core.on_sample(report(kShipB, 0, 5.0, 0, 0, 0), at(5.0));
  Snapshot s = core.snapshot(at(10.0), true);
  EXPECT_EQ(s.fleet_count, 2U);
  s = core.snapshot(at(10.01), true);  // A unheard for more than 10 s
  EXPECT_EQ(s.fleet_count, 1U);
  EXPECT_FALSE(row(s, kShipA));
  EXPECT_TRUE(row(s, kShipB));
  EXPECT_EQ(s.fleet_expired, 1U);
  // Heard again: back, a new stream (no loss counted for the gap).
  core.on_sample(report(kShipA, 40, 11.0, 1, 1, 0), at(11.0));
  s = core.snapshot(at(11.0), true);
  EXPECT_TRUE(row(s, kShipA));
  EXPECT_EQ(topic(s, Topic::kPositionReport).traffic_lost, 0U);
}

TEST(Fleet, TheTableIsBoundedDroppingTheLeastRecentlyHeard) {
  MonitorConfig c = config();
  c.max_vessels = 3;
  MonitorCore core(c);
  core.on_sample(report(kShipA, 0, 0.0, 0, 0, 0), at(0.0));
  core.on_sample(report(kLeader, 0, 0.1, 0, 0, 0), at(0.1));
  core.on_sample(report(kShipB, 0, 0.2, 0, 0, 0), at(0.2));
  core.on_sample(report(kShipA, 1, 0.3, 0, 0, 0), at(0.3));  // A heard again: B is the oldest
  core.on_sample(report(kLeader, 1, 0.35, 0, 0, 0), at(0.35));
  core.on_sample(report(kShipC, 0, 0.4, 0, 0, 0), at(0.4));
  const Snapshot s = core.snapshot(at(0.5), true);
  EXPECT_EQ(s.fleet_count, 3U);
  EXPECT_EQ(s.fleet_dropped, 1U);
  EXPECT_FALSE(row(s, kShipB));
  EXPECT_TRUE(row(s, kShipA));
  EXPECT_TRUE(row(s, kShipC));
  EXPECT_TRUE(row(s, kLeader));
  MonitorConfig bad = config();
  bad.max_vessels = 1;
  EXPECT_THROW(MonitorCore{bad}, std::invalid_argument);
}

// ---- link rows -----------------------------------------------------------------------------

TEST(Links, TheFormationRowsAreListedFromTheStart) {
  MonitorCore core(config());
  const Snapshot s = core.snapshot(at(0.0));
  ASSERT_EQ(s.links.size(), 3U);
  EXPECT_EQ(s.links[0].topic, Topic::kPositionReport);
  EXPECT_EQ(s.links[0].role, LinkRole::kLeader);
  EXPECT_EQ(s.links[0].key, kLeader);
  EXPECT_EQ(s.links[1].topic, Topic::kStaticVoyageData);
  EXPECT_EQ(s.links[2].topic, Topic::kOwnShipState);
  EXPECT_EQ(s.links[2].role, LinkRole::kVessel);
  for (const LinkRow& r : s.links) {
    EXPECT_EQ(r.state, LinkState::kNone);
    EXPECT_FALSE(r.age_s);
    EXPECT_FALSE(r.latency_s);
    EXPECT_EQ(r.loss_fraction, 0.0);
  }
}

TEST(Links, CountsRateLatencyAndStatesOfTheLeadersReports) {
  MonitorCore core(config());
  core.set_link_stats(Topic::kPositionReport, LinkCounts{0, 4, 1});
  // 10 Hz for 1 s, each taken 20 ms after its source time; seq 5 and 6 never come.
  std::uint64_t seq = 0;
  for (int k = 0; k <= 10; ++k, ++seq) {
    if (seq == 5) seq = 7;
    const double t = 0.1 * k;
    core.on_sample(report(kLeader, seq, t, 0, 0, 0), at(t + 0.02));
  }
  Snapshot s = core.snapshot(at(1.02));
  const LinkRow* r = link(s, Topic::kPositionReport, kLeader);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->role, LinkRole::kLeader);
  EXPECT_EQ(r->received, 11U);
  EXPECT_EQ(r->lost, 2U);
  EXPECT_NEAR(r->loss_fraction, 2.0 / 13.0, 1e-12);
  EXPECT_NEAR(r->rate_hz, 10.0, 1e-12);  // 10 taken in (0.02, 1.02]
  ASSERT_TRUE(r->latency_s);
  EXPECT_NEAR(*r->latency_s, 0.02, 1e-9);
  EXPECT_NEAR(*r->period_s, 0.1, 1e-9);
  EXPECT_NEAR(*r->age_s, 0.02, 1e-9);
  EXPECT_EQ(r->deadline_missed, 4U);
  EXPECT_EQ(r->alive_writers, 1);
  EXPECT_EQ(r->state, LinkState::kOk);
  // 0.15 s after the newest: 1.5 periods, still ok; past it late; past stale_after_s stale.
  EXPECT_EQ(link(core.snapshot(at(1.15)), Topic::kPositionReport, kLeader)->state, LinkState::kOk);
  EXPECT_EQ(link(core.snapshot(at(1.16)), Topic::kPositionReport, kLeader)->state,
            LinkState::kLate);
  s = core.snapshot(at(2.03));
  r = link(s, Topic::kPositionReport, kLeader);
  EXPECT_EQ(r->state, LinkState::kStale);
  EXPECT_FALSE(r->latency_s);  // nothing in the last period
  EXPECT_EQ(r->rate_hz, 0.0);
}

TEST(Links, FollowersByIdAndOneRowForAllTraffic) {
  MonitorConfig c = config();
  c.vessel_timeout_s = 20.0;
  MonitorCore core(c);
  core.set_link_stats(Topic::kThrustCommand, LinkCounts{0, 2, 1});
  core.set_link_stats(Topic::kCoordinationStatus, LinkCounts{0, 0, 3});
  for (int k = 0; k < 5; ++k) {
    const double t = 0.2 * k;
    core.on_sample(status(7, k, t), at(t));
    core.on_sample(command(7, k, t), at(t));
    // Two traffic ships at 1 Hz: the traffic row's period is each ship's, 1 s.
    core.on_sample(report(kShipA, k, static_cast<double>(k), 0, 0, 0), at(static_cast<double>(k)));
    core.on_sample(report(kShipB, k, k + 0.5, 50, 0, 0), at(k + 0.5));
  }
  core.on_sample(voyage(kShipA, 0, 1.0, "A"), at(1.0));
  Snapshot s = core.snapshot(at(4.6));
  const LinkRow* st = link(s, Topic::kCoordinationStatus, 7);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->role, LinkRole::kFollower);
  EXPECT_EQ(st->received, 5U);
  EXPECT_FALSE(st->alive_writers);          // no liveliness lease on coordination_status
  EXPECT_EQ(st->state, LinkState::kStale);  // 3.8 s since the newest
  const LinkRow* cmd = link(s, Topic::kThrustCommand, 7);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->alive_writers, 1);
  EXPECT_EQ(cmd->deadline_missed, 2U);
  const LinkRow* traffic = link(s, Topic::kPositionReport, 0);
  ASSERT_TRUE(traffic);
  EXPECT_EQ(traffic->role, LinkRole::kTraffic);
  EXPECT_EQ(traffic->received, 10U);
  EXPECT_NEAR(*traffic->period_s, 1.0, 1e-9);
  EXPECT_NEAR(traffic->rate_hz, 2.0, 1e-12);  // 3.6 < t <= 4.6: 4.0 and 4.5
  EXPECT_EQ(traffic->state, LinkState::kOk);
  const LinkRow* voyages = link(s, Topic::kStaticVoyageData, 0);
  ASSERT_TRUE(voyages);
  EXPECT_EQ(voyages->state, LinkState::kOk);  // sent once: never late
  // Order: by topic, then role, then key.
  for (std::size_t i = 1; i < s.links.size(); ++i) {
    const LinkRow& x = s.links[i - 1];
    const LinkRow& y = s.links[i];
    EXPECT_LE(static_cast<int>(x.topic), static_cast<int>(y.topic));
  }
  // The traffic stops: late past 1.5 s, stale past max(stale_after_s, 3 periods) = 3 s.
  EXPECT_EQ(link(core.snapshot(at(6.1)), Topic::kPositionReport, 0)->state, LinkState::kLate);
  EXPECT_EQ(link(core.snapshot(at(7.6)), Topic::kPositionReport, 0)->state, LinkState::kStale);
  // Unheard for vessel_timeout_s: the follower's rows go; the placeholders stay.
  s = core.snapshot(at(25.0));
  EXPECT_FALSE(link(s, Topic::kCoordinationStatus, 7));
  EXPECT_FALSE(link(s, Topic::kPositionReport, 0));
  EXPECT_TRUE(link(s, Topic::kPositionReport, kLeader));
}

// ---- alarms --------------------------------------------------------------------------------

TEST(ConsoleAlarms, ThrustSaturatedForLongerThanTheSetTime) {
  MonitorConfig c = config();
  c.saturation_alarm_s = 5.0;
  c.stale_after_s = 1.0;
  MonitorCore core(c);
  for (int k = 0; k <= 26; ++k) {  // 5 Hz from t = 0 to 5.2, saturated in sway
    const double t = 0.2 * k;
    ais::CoordinationStatus st = status(1, k, t);
    st.saturated_y = true;
    core.on_sample(st, at(t));
    if (k == 25) {
      EXPECT_FALSE(has_alarm(core.snapshot(at(t)), AlarmKind::kThrustSaturated));
    }
  }
  Snapshot s = core.snapshot(at(5.2));
  const Alarm* a = active_alarm(s, AlarmKind::kThrustSaturated);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id, "thrust_saturated");
  EXPECT_EQ(a->severity, AlarmSeverity::kWarning);
  EXPECT_NE(a->detail.find("source=coordination_status axes=y for_s=5.2"), std::string::npos)
      << a->detail;
  // One unsaturated status ends the run.
  core.on_sample(status(1, 27, 5.4), at(5.4));
  EXPECT_FALSE(has_alarm(core.snapshot(at(5.4)), AlarmKind::kThrustSaturated));

  // Commands at the configured limits (sway 1.5 N) count too; the run starts again.
  MonitorConfig c2 = config();
  c2.thrust_limits = {2.0, 1.5, 1.5};
  MonitorCore cmds(c2);
  for (int k = 0; k <= 60; ++k) {
    const double t = 0.1 * k;
    ais::ThrustCommand cmd = command(1, k, t);
    cmd.force_y_n = k == 20 ? 1.2 : -1.5;  // one under the limit at t = 2
    cmds.on_sample(cmd, at(t));
  }
  EXPECT_FALSE(has_alarm(cmds.snapshot(at(6.0)), AlarmKind::kThrustSaturated));  // 3.9 s
  for (int k = 61; k <= 72; ++k) {
    ais::ThrustCommand cmd = command(1, k, 0.1 * k);
    cmd.force_y_n = -1.5;
    cmds.on_sample(cmd, at(0.1 * k));
  }
  s = cmds.snapshot(at(7.2));
  a = active_alarm(s, AlarmKind::kThrustSaturated);
  ASSERT_TRUE(a);  // 5.1 s since t = 2.1
  EXPECT_NE(a->detail.find("source=thrust_command axes=y"), std::string::npos) << a->detail;
  // The commands stop: the picture is no longer fresh after stale_after_s.
  EXPECT_TRUE(has_alarm(cmds.snapshot(at(8.1)), AlarmKind::kThrustSaturated));
  EXPECT_FALSE(has_alarm(cmds.snapshot(at(8.3)), AlarmKind::kThrustSaturated));
}

TEST(ConsoleAlarms, OutliersRejectedWhileTheCountRoseWithinTheHold) {
  MonitorConfig c = config();
  c.alarm_hold_s = 10.0;
  MonitorCore core(c);
  ais::CoordinationStatus st = status(1, 0, 0.0);
  st.reports_rejected = 3;  // rejected before the monitor saw it: no alarm
  core.on_sample(st, at(0.0));
  EXPECT_FALSE(has_alarm(core.snapshot(at(0.0)), AlarmKind::kOutliersRejected));
  st = status(1, 1, 1.0);
  st.reports_rejected = 5;
  core.on_sample(st, at(1.0));
  Snapshot s = core.snapshot(at(1.0));
  const Alarm* a = active_alarm(s, AlarmKind::kOutliersRejected);
  ASSERT_TRUE(a);
  EXPECT_NE(a->detail.find("follower_id=1 reports_rejected=5 rose_by=2"), std::string::npos)
      << a->detail;
  st = status(1, 2, 2.0);
  st.reports_rejected = 5;  // no new rejection
  core.on_sample(st, at(2.0));
  EXPECT_TRUE(has_alarm(core.snapshot(at(11.0)), AlarmKind::kOutliersRejected));
  EXPECT_FALSE(has_alarm(core.snapshot(at(11.01)), AlarmKind::kOutliersRejected));
  // A new follower id starts its own count.
  st = status(2, 0, 12.0);
  st.reports_rejected = 9;
  core.on_sample(st, at(12.0));
  EXPECT_FALSE(has_alarm(core.snapshot(at(12.0)), AlarmKind::kOutliersRejected));
}

TEST(ConsoleAlarms, CpaForAnyPairButTheFormationOncePerPeriod) {
  MonitorConfig c = config();
  c.min_separation_m = 0.8;
  c.cpa_min_m = 10.0;
  c.tcpa_max_s = 60.0;
  c.stale_after_s = 100.0;
  MonitorCore core(c);
  core.snapshot(at(0.0));  // a search now, with nothing
  // Head-on: A northbound at 1 m/s from the origin, B southbound from 100 m north, 5 m east.
  core.on_sample(report(kShipB, 0, 0.0, 100.0, 5.0, kPi, 1.0), at(0.0));
  core.on_sample(report(kShipA, 0, 0.0, 0.0, 0.0, 0.0, 1.0), at(0.0));
  // The leader and the vessel side by side, 1 m apart (the formation pair: excepted), 500 m
  // away.
  core.on_sample(report(kLeader, 0, 0.0, 500.0, 500.0, 0.0, 0.5), at(0.0));
  core.on_sample(own(0, 0.0, 500.0, 499.0, 0.0), at(0.0));
  EXPECT_FALSE(has_alarm(core.snapshot(at(0.5)), AlarmKind::kCpa));  // searched at most each 1 s
  Snapshot s = core.snapshot(at(1.0));
  ASSERT_EQ(s.cpa_stats.tracks, 4U);
  const Alarm* a = active_alarm(s, AlarmKind::kCpa);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id, "cpa:231000001-231000002");
  EXPECT_EQ(a->subject, "231000001-231000002");
  EXPECT_EQ(a->severity, AlarmSeverity::kAlarm);
  // Dead-reckoned to t = 1: 98 m apart north, TCPA 49 s, CPA 5 m.
  EXPECT_NE(a->detail.find("cpa_m=5.00"), std::string::npos) << a->detail;
  EXPECT_NE(a->detail.find("tcpa_s=4"), std::string::npos) << a->detail;
  std::size_t cpa_alarms = 0;
  for (const Alarm& x : s.alarms) cpa_alarms += x.kind == AlarmKind::kCpa ? 1 : 0;
  EXPECT_EQ(cpa_alarms, 1U);  // not the formation pair
  // A traffic ship heading for the leader is a pair too.
  core.on_sample(report(kShipC, 0, 1.0, 540.0, 500.0, kPi, 1.0), at(1.0));
  s = core.snapshot(at(2.0));
  EXPECT_TRUE(listed(s, "cpa:231000003-257000001"));
  // The minimum defaults to min_separation_m; no CPA alarm with both 0.
  MonitorConfig off = config();
  off.min_separation_m = 0.0;
  MonitorCore none(off);
  none.on_sample(report(kShipA, 0, 0.0, 0.0, 0.0, 0.0, 1.0), at(0.0));
  none.on_sample(report(kShipB, 0, 0.0, 0.1, 0.0, kPi, 1.0), at(0.0));
  EXPECT_FALSE(has_alarm(none.snapshot(at(0.0)), AlarmKind::kCpa));
}

TEST(ConsoleAlarms, AcknowledgeThroughTheCoreAndNoStormWithinTheHold) {
  MonitorConfig c = config();
  c.alarm_hold_s = 10.0;
  MonitorCore core(c);
  Snapshot s = core.snapshot(at(1.5));  // no leader yet: report_gap
  const Alarm* gap = active_alarm(s, AlarmKind::kReportGap);
  ASSERT_TRUE(gap);
  EXPECT_EQ(gap->raised_t_s, 1.5);
  EXPECT_EQ(core.ack("report_gap", at(1.6)), AckResult::kAcked);
  EXPECT_EQ(core.ack("report_gap", at(1.7)), AckResult::kAlreadyAcked);
  EXPECT_EQ(core.ack("cpa:1-2", at(1.7)), AckResult::kUnknown);
  // The leader reports now and then: the gap comes and goes, one acknowledged alarm.
  for (int k = 0; k < 5; ++k) {
    const double t = 2.0 + 2.0 * k;
    core.on_sample(report(kLeader, k, t, 0, 0, 0), at(t));
    s = core.snapshot(at(t + 0.5));
    EXPECT_FALSE(listed(s, "report_gap")) << t;  // cleared and acknowledged: not listed
    s = core.snapshot(at(t + 1.5));
    gap = active_alarm(s, AlarmKind::kReportGap);
    ASSERT_TRUE(gap) << t;
    EXPECT_EQ(gap->raised_t_s, 1.5) << t;
    EXPECT_TRUE(gap->acked) << t;
  }
}

// ---- the formation picture ----------------------------------------------------------------

TEST(ConsolePicture, ReferencePointEstimateAndThrust) {
  MonitorConfig c = config();
  c.thrust_limits = {2.0, 1.5, 1.5};
  MonitorCore core(c);
  EXPECT_FALSE(core.snapshot(at(0.0)).reference_point);
  // Leader heading east at 1 m/s; station 1 m to port = 1 m north of it.
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, kPi / 2, 1.0), at(0.0));
  core.on_sample(report(kLeader, 1, 0.1, 0.0, 0.1, kPi / 2, 1.0), at(0.1));
  Snapshot s = core.snapshot(at(0.15));  // extrapolated to E = 0.15
  ASSERT_TRUE(s.reference_point);
  EXPECT_NEAR(s.reference_point->north_m, 1.0, 1e-6);
  EXPECT_NEAR(s.reference_point->east_m, 0.15, 1e-6);
  EXPECT_NEAR(s.reference_point->heading_rad, kPi / 2, 1e-6);
  s = core.snapshot(at(5.0));  // too far ahead: held at the newest report
  EXPECT_NEAR(s.reference_point->east_m, 0.1, 1e-6);

  // The follower's estimate: 5 m north, 3 m east, heading east, u = 1, v = 0.5 (starboard,
  // i.e. south when heading east).
  ais::CoordinationStatus st = status(1, 0, 0.1);
  EXPECT_FALSE(st.leader_estimate_valid);
  core.on_sample(st, at(0.1));
  EXPECT_FALSE(core.snapshot(at(0.1)).estimate);
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(5.0, 3.0));
  st = status(1, 1, 0.2);
  st.leader_estimate_valid = true;
  st.leader_estimate_latitude_deg = p.latitude_deg;
  st.leader_estimate_longitude_deg = p.longitude_deg;
  st.leader_estimate_heading_rad = ais::wrap_rad_2pi(frame().heading_at(p, kPi / 2));
  st.leader_surge_mps = 1.0;
  st.leader_sway_mps = 0.5;
  st.leader_yaw_rate_radps = 0.01;
  st.broken_away = true;
  core.on_sample(st, at(0.2));
  s = core.snapshot(at(0.3));
  ASSERT_TRUE(s.estimate);
  EXPECT_NEAR(s.estimate->north_m, 5.0, 1e-6);
  EXPECT_NEAR(s.estimate->east_m, 3.0, 1e-6);
  EXPECT_NEAR(s.estimate->heading_rad, kPi / 2, 1e-9);
  EXPECT_NEAR(s.estimate->velocity_north_mps, -0.5, 1e-9);
  EXPECT_NEAR(s.estimate->velocity_east_mps, 1.0, 1e-9);
  EXPECT_EQ(s.estimate->yaw_rate_radps, 0.01);
  EXPECT_NEAR(s.estimate->at_t_s, 0.2, 1e-9);
  ASSERT_TRUE(s.follower);
  EXPECT_TRUE(s.follower->status.broken_away);

  EXPECT_FALSE(s.thrust);
  ais::ThrustCommand cmd = command(1, 0, 0.25);
  cmd.force_x_n = 0.5;
  cmd.moment_z_nm = -0.2;
  core.on_sample(cmd, at(0.25));
  s = core.snapshot(at(0.3));
  ASSERT_TRUE(s.thrust);
  EXPECT_EQ(s.thrust->force_x_n, 0.5);
  EXPECT_EQ(s.thrust->force_y_n, 2.5);
  EXPECT_EQ(s.thrust->moment_z_nm, -0.2);
  EXPECT_NEAR(s.thrust->age_s, 0.05, 1e-9);
  EXPECT_EQ(s.thrust->limits.sway_n, 1.5);
}

TEST(ConsoleConfig, EachNewFieldIsCheckedByName) {
  const auto rejects = [](void (*edit)(MonitorConfig&), const std::string& field) {
    MonitorConfig c = config();
    edit(c);
    try {
      check(c);
      ADD_FAILURE() << field << ": no throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejects([](MonitorConfig& c) { c.thrust_limits.surge_n = 0.0; }, "thrust_limits.surge_n");
  rejects([](MonitorConfig& c) { c.thrust_limits.sway_n = NAN; }, "thrust_limits.sway_n");
  rejects([](MonitorConfig& c) { c.thrust_limits.yaw_nm = -1.0; }, "thrust_limits.yaw_nm");
  rejects([](MonitorConfig& c) { c.hulls[12] = {1.0, 0.3}; }, "hulls[12]");
  rejects([](MonitorConfig& c) { c.hulls[kLeader] = {0.0, 0.3}; }, "hulls[257000001].length_m");
  rejects([](MonitorConfig& c) { c.hulls[kLeader] = {1.0, -0.3}; }, "hulls[257000001].beam_m");
  rejects([](MonitorConfig& c) { c.cpa_min_m = -1.0; }, "cpa_min_m");
  rejects([](MonitorConfig& c) { c.tcpa_max_s = 0.0; }, "tcpa_max_s");
  rejects([](MonitorConfig& c) { c.saturation_alarm_s = INFINITY; }, "saturation_alarm_s");
  rejects([](MonitorConfig& c) { c.alarm_hold_s = -0.1; }, "alarm_hold_s");
  rejects([](MonitorConfig& c) { c.max_vessels = 0; }, "max_vessels");
  rejects([](MonitorConfig& c) { c.vessel_timeout_s = 0.0; }, "vessel_timeout_s");
  rejects([](MonitorConfig& c) { c.cpa_period_s = -1.0; }, "cpa_period_s");
  MonitorConfig ok = config();
  ok.hulls[kLeader] = {2.27, 0.4};
  EXPECT_NO_THROW(check(ok));
  EXPECT_EQ(ok.effective_cpa_min_m(), 0.0);
  ok.min_separation_m = 0.8;
  EXPECT_EQ(ok.effective_cpa_min_m(), 0.8);
  ok.cpa_min_m = 2.0;
  EXPECT_EQ(ok.effective_cpa_min_m(), 2.0);
}

TEST(VesselParameters, HullDimensionsOfTheModels) {
  EXPECT_EQ(model::cybership_ii().length_m, 1.255);
  EXPECT_EQ(model::cybership_ii().beam_m, 0.29);
  EXPECT_EQ(model::cybership_iii().length_m, 2.27);
  EXPECT_GT(model::cybership_iii().beam_m, 0.0);
}

}  // namespace
}  // namespace alongside::monitor
