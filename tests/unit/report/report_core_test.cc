// report_core on the synthetic voyage of synthetic_voyage.h (expected values derived there):
// runs split at a restart, phases where the rules put them, Table 3.4 means and maxes, settling
// times, thrust impulse over a missing command, saturation and mode shares, counter
// increments, leader loss / duplicates / gaps, tracks on the NED plane, and the bad inputs.

#include "services/report/report_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "tests/unit/report/synthetic_voyage.h"

namespace alongside::report {
namespace {

using test::kLeader;
using test::kTraffic;
using test::kVessel;
using M = ais::CoordinationMode;

constexpr double kTimeTol = 1e-9;

bool has_note(const std::vector<std::string>& notes, const std::string& part) {
  return std::any_of(notes.begin(), notes.end(),
                     [&](const std::string& n) { return n.find(part) != std::string::npos; });
}

class SyntheticReport : public ::testing::Test {
 protected:
  void SetUp() override { rep = analyse(test::synthetic_voyage(), ReportOptions{}); }
  Report rep;
};

TEST_F(SyntheticReport, TimeBaseAndCounts) {
  EXPECT_EQ(rep.t0_unix_ns, test::kEpochNs);
  EXPECT_EQ(rep.t0_source, "fleet epoch_unix_ns");
  EXPECT_NEAR(rep.duration_s, 64.5, kTimeTol);  // run 2's last status
  EXPECT_EQ(rep.samples.at("CoordinationStatus"), 110u);
  EXPECT_EQ(rep.samples.at("ThrustCommand"), 99u);
  EXPECT_EQ(rep.samples.at("PositionReport"), 93u);  // 89 + 1 duplicate + 3 traffic
  ASSERT_EQ(rep.log_notes.size(), 1u);
  EXPECT_NE(rep.log_notes[0].find("torn tail at offset 1234"), std::string::npos);
}

TEST_F(SyntheticReport, RestartSplitsRuns) {
  ASSERT_EQ(rep.runs.size(), 2u);
  const report::Run& r1 = rep.runs[0];
  EXPECT_EQ(r1.number, 1);
  EXPECT_EQ(r1.vessel_mmsi, kVessel);
  EXPECT_EQ(r1.follower_id, 1u);
  EXPECT_EQ(r1.leader_mmsi, kLeader);
  EXPECT_EQ(r1.first_sequence, 1u);
  EXPECT_EQ(r1.last_sequence, 100u);
  EXPECT_EQ(r1.scheme, ais::Scheme::kObserverController);
  EXPECT_NEAR(r1.whole.start_s, 0.0, kTimeTol);
  EXPECT_NEAR(r1.whole.end_s, 50.0, kTimeTol);  // last status + the median interval
  const report::Run& r2 = rep.runs[1];
  EXPECT_EQ(r2.number, 2);
  EXPECT_EQ(r2.first_sequence, 1u);
  EXPECT_EQ(r2.last_sequence, 10u);
  EXPECT_NEAR(r2.whole.start_s, 60.0, kTimeTol);
  EXPECT_NEAR(r2.whole.end_s, 65.0, kTimeTol);
}

TEST_F(SyntheticReport, PhasesSplitWhereTheRulesSay) {
  const report::Run& r = rep.runs[0];
  ASSERT_EQ(r.phases.size(), 5u);
  const struct {
    PhaseKind kind;
    int number;
    double start, end;
    std::size_t samples;
  } want[] = {{PhaseKind::kApproach, 1, 0.0, 5.0, 10},
              {PhaseKind::kAlongside, 1, 5.0, 25.0, 40},  // the SET_STATION cut at k 41 merged
              {PhaseKind::kBreakaway, 1, 25.0, 35.0, 20},
              {PhaseKind::kApproach, 2, 35.0, 40.0, 10},
              {PhaseKind::kAlongside, 2, 40.0, 50.0, 20}};
  for (std::size_t i = 0; i < 5; ++i) {
    SCOPED_TRACE("phase " + std::to_string(i));
    EXPECT_EQ(r.phases[i].kind, want[i].kind);
    EXPECT_EQ(r.phases[i].number, want[i].number);
    EXPECT_NEAR(r.phases[i].stats.start_s, want[i].start, kTimeTol);
    EXPECT_NEAR(r.phases[i].stats.end_s, want[i].end, kTimeTol);
    EXPECT_EQ(r.phases[i].stats.errors.samples, want[i].samples);
  }
  ASSERT_TRUE(r.phases[0].settling_time_s);
  EXPECT_NEAR(*r.phases[0].settling_time_s, 5.0, kTimeTol);
  ASSERT_TRUE(r.phases[3].settling_time_s);
  EXPECT_NEAR(*r.phases[3].settling_time_s, 5.0, kTimeTol);
  ASSERT_TRUE(r.settling_time_s);
  EXPECT_NEAR(*r.settling_time_s, 5.0, kTimeTol);
  // The APPROACH at 22.25 s was never applied (setpoints_applied did not grow): no cut, a note.
  EXPECT_TRUE(has_note(r.notes, "setpoint 2 (approach) at t = 22.25 s: not applied"));
}

TEST_F(SyntheticReport, ShortRunThatNeverHoldsIsAnUnsettledApproach) {
  const report::Run& r = rep.runs[1];
  ASSERT_EQ(r.phases.size(), 1u);
  EXPECT_EQ(r.phases[0].kind, PhaseKind::kApproach);
  EXPECT_FALSE(r.phases[0].settling_time_s);
  EXPECT_FALSE(r.settling_time_s);
  EXPECT_TRUE(has_note(r.notes, "no ThrustCommand"));
  // No leader report in [60, 65): the whole window is one gap.
  EXPECT_EQ(r.whole.link.received, 0u);
  EXPECT_NEAR(r.whole.link.longest_gap_s, 5.0, kTimeTol);
  EXPECT_EQ(r.whole.link.gaps_over, 1u);
}

TEST_F(SyntheticReport, Table34MeansAndMaxes) {
  const report::Run& r = rep.runs[0];
  const ErrorStats& a1 = r.phases[0].stats.errors;
  EXPECT_DOUBLE_EQ(a1.mean_abs_along_m, 2.0);
  EXPECT_DOUBLE_EQ(a1.max_abs_along_m, 2.0);
  EXPECT_DOUBLE_EQ(a1.mean_abs_across_m, 1.0);
  EXPECT_DOUBLE_EQ(a1.mean_abs_heading_rad, 0.1);
  EXPECT_DOUBLE_EQ(a1.max_position_m, std::sqrt(5.0));
  const ErrorStats& s1 = r.phases[1].stats.errors;
  EXPECT_DOUBLE_EQ(s1.mean_abs_along_m, 0.25);
  EXPECT_DOUBLE_EQ(s1.mean_abs_across_m, 0.125);  // |-0.125|
  EXPECT_DOUBLE_EQ(s1.max_abs_heading_rad, 0.02);
  const ErrorStats& b1 = r.phases[2].stats.errors;
  EXPECT_DOUBLE_EQ(b1.mean_abs_across_m, 3.0);
  EXPECT_DOUBLE_EQ(b1.max_abs_along_m, 0.0);
  const ErrorStats& w = r.whole.errors;
  EXPECT_EQ(w.samples, 100u);
  // (10 * 2 + 40 * 0.25 + 10 * 1 + 20 * 0.125) / 100 and (10 * 1 + 40 * 0.125 + 20 * 3) / 100.
  EXPECT_NEAR(w.mean_abs_along_m, 0.425, 1e-12);
  EXPECT_NEAR(w.mean_abs_across_m, 0.75, 1e-12);
  EXPECT_DOUBLE_EQ(w.max_abs_across_m, 3.0);
  EXPECT_DOUBLE_EQ(w.max_abs_along_m, 2.0);
}

TEST_F(SyntheticReport, PhasesOfAKindCombined) {
  const report::Run& r = rep.runs[0];
  ASSERT_EQ(r.by_kind.size(), 3u);
  EXPECT_EQ(r.by_kind[0].first, PhaseKind::kApproach);
  EXPECT_EQ(r.by_kind[1].first, PhaseKind::kAlongside);
  EXPECT_EQ(r.by_kind[2].first, PhaseKind::kBreakaway);
  const WindowStats& along = r.by_kind[1].second;
  EXPECT_EQ(along.errors.samples, 60u);
  EXPECT_NEAR(along.duration_s(), 30.0, kTimeTol);                 // 20 s + 10 s
  EXPECT_NEAR(along.errors.mean_abs_along_m, 12.5 / 60.0, 1e-12);  // (40 x 0.25 + 20 x 0.125) / 60
  EXPECT_DOUBLE_EQ(along.errors.max_abs_along_m, 0.25);
  EXPECT_NEAR(along.thrust.impulse_x_ns, 300.0, 1e-9);  // 200 + 100
  EXPECT_EQ(along.link.lost, 3u);
  EXPECT_NEAR(along.modes.share(M::kCoordinating), 1.0, 1e-12);
  const WindowStats& approach = r.by_kind[0].second;
  EXPECT_EQ(approach.errors.samples, 20u);
  EXPECT_NEAR(approach.errors.mean_abs_along_m, 1.5, 1e-12);
  EXPECT_NEAR(approach.modes.share(M::kWaiting), 0.1, 1e-12);  // 1 s of 10 s
  EXPECT_NEAR(r.by_kind[2].second.duration_s(), 10.0, kTimeTol);
}

TEST_F(SyntheticReport, ThrustAndImpulseOverAMissingCommand) {
  const report::Run& r = rep.runs[0];
  const ThrustStats& a1 = r.phases[0].stats.thrust;
  EXPECT_EQ(a1.commands, 10u);
  EXPECT_DOUBLE_EQ(a1.mean_abs_x_n, 100.0);
  EXPECT_DOUBLE_EQ(a1.mean_abs_y_n, 50.0);
  EXPECT_DOUBLE_EQ(a1.max_abs_n_nm, 2.0);
  EXPECT_NEAR(a1.impulse_x_ns, 500.0, 1e-9);  // 10 x 100 N x 0.5 s
  EXPECT_NEAR(a1.impulse_y_ns, 250.0, 1e-9);
  EXPECT_NEAR(a1.impulse_n_nms, 10.0, 1e-9);
  // Command k 30 is missing: k 29 holds 1.0 s (its validity is 1.5 s), so the impulse is whole.
  const ThrustStats& s1 = r.phases[1].stats.thrust;
  EXPECT_EQ(s1.commands, 39u);
  EXPECT_NEAR(s1.impulse_x_ns, 200.0, 1e-9);  // 10 N over 20 s
  EXPECT_EQ(r.whole.thrust.commands, 99u);
  EXPECT_NEAR(r.whole.thrust.impulse_x_ns, 950.0, 1e-9);  // 500 + 200 + 50 x 10 N x 0.5 s
}

TEST_F(SyntheticReport, SaturationModesAndCounters) {
  const report::Run& r = rep.runs[0];
  const SaturationStats& sat = r.phases[0].stats.saturation;
  EXPECT_DOUBLE_EQ(sat.mean_fraction, 0.2);  // 5 x 0.4 / 10
  EXPECT_DOUBLE_EQ(sat.share_y, 0.5);
  EXPECT_DOUBLE_EQ(sat.share_x, 0.0);
  EXPECT_DOUBLE_EQ(r.phases[1].stats.saturation.share_y, 0.0);

  const ModeTimes& all = r.whole.modes;
  EXPECT_NEAR(all.total_s(), 50.0, kTimeTol);
  EXPECT_NEAR(all.share(M::kWaiting), 0.02, 1e-12);
  EXPECT_NEAR(all.share(M::kCoordinating), 0.90, 1e-12);
  EXPECT_NEAR(all.share(M::kPredicting), 0.04, 1e-12);
  EXPECT_NEAR(all.share(M::kSafe), 0.02, 1e-12);
  EXPECT_NEAR(all.share(M::kReentering), 0.02, 1e-12);
  const ModeTimes& away = r.phases[2].stats.modes;
  EXPECT_NEAR(away.share(M::kCoordinating), 0.6, 1e-12);
  EXPECT_NEAR(away.share(M::kPredicting), 0.2, 1e-12);
  EXPECT_NEAR(away.share(M::kSafe), 0.1, 1e-12);
  EXPECT_NEAR(away.share(M::kReentering), 0.1, 1e-12);
  EXPECT_NEAR(r.phases[0].stats.modes.share(M::kWaiting), 0.2, 1e-12);

  EXPECT_EQ(r.phases[0].stats.counters.commands_deadline_missed, 1u);
  EXPECT_EQ(r.phases[1].stats.counters.commands_deadline_missed, 0u);
  EXPECT_EQ(r.phases[1].stats.counters.setpoints_applied, 1u);
  EXPECT_EQ(r.phases[2].stats.counters.reports_deadline_missed, 2u);
  EXPECT_EQ(r.phases[2].stats.counters.setpoints_applied, 1u);
  EXPECT_EQ(r.whole.counters.reports_deadline_missed, 2u);
  EXPECT_EQ(r.whole.counters.setpoints_applied, 3u);
}

TEST_F(SyntheticReport, LeaderLossGapsAndDuplicates) {
  const report::Run& r = rep.runs[0];
  const LinkStats& a1 = r.phases[0].stats.link;
  EXPECT_EQ(a1.received, 10u);
  EXPECT_EQ(a1.duplicates, 1u);
  EXPECT_EQ(a1.lost, 0u);
  EXPECT_EQ(a1.gaps_over, 0u);
  const LinkStats& s1 = r.phases[1].stats.link;
  EXPECT_EQ(s1.received, 37u);  // seq 11..50 less 21..23
  EXPECT_EQ(s1.lost, 3u);
  EXPECT_NEAR(s1.longest_gap_s, 2.0, kTimeTol);  // 9.75 s -> 11.75 s
  EXPECT_EQ(s1.gaps_over, 1u);
  const LinkStats& b1 = r.phases[2].stats.link;
  EXPECT_EQ(b1.received, 12u);
  EXPECT_EQ(b1.lost, 8u);
  EXPECT_NEAR(b1.longest_gap_s, 4.5, kTimeTol);  // 29.75 s -> 34.25 s
  EXPECT_EQ(b1.gaps_over, 1u);
  EXPECT_EQ(r.whole.link.lost, 11u);
  EXPECT_EQ(r.whole.link.gaps_over, 2u);
  ASSERT_TRUE(r.leader_nominal_interval_s);
  EXPECT_NEAR(*r.leader_nominal_interval_s, 0.5, kTimeTol);
  EXPECT_EQ(r.leader_report_t_s.size(), 89u);

  ASSERT_EQ(rep.links.size(), 2u);
  const MmsiLink& leader = rep.links[0];
  EXPECT_EQ(leader.mmsi, kLeader);
  EXPECT_EQ(leader.role, "leader");
  EXPECT_EQ(leader.link.received, 89u);
  EXPECT_EQ(leader.link.lost, 11u);
  EXPECT_EQ(leader.link.duplicates, 1u);
  EXPECT_NEAR(leader.link.longest_gap_s, 4.5, kTimeTol);
  ASSERT_TRUE(leader.link.mean_latency_s);
  EXPECT_NEAR(*leader.link.mean_latency_s, 0.02, 1e-9);
  const MmsiLink& traffic = rep.links[1];
  EXPECT_EQ(traffic.mmsi, kTraffic);
  EXPECT_EQ(traffic.role, "traffic");
  EXPECT_EQ(traffic.link.received, 3u);
  ASSERT_TRUE(traffic.nominal_interval_s);
  EXPECT_NEAR(*traffic.nominal_interval_s, 1.0, kTimeTol);
}

TEST_F(SyntheticReport, TracksInTheLocalNedPlane) {
  ASSERT_TRUE(rep.origin_lat_deg);
  EXPECT_DOUBLE_EQ(*rep.origin_lat_deg, 63.45);
  EXPECT_DOUBLE_EQ(*rep.origin_lon_deg, 10.38);
  EXPECT_EQ(rep.origin_source, "fleet metadata");
  ASSERT_EQ(rep.tracks.size(), 3u);
  const auto find = [&](std::uint32_t mmsi) {
    return *std::find_if(rep.tracks.begin(), rep.tracks.end(),
                         [mmsi](const Track& t) { return t.mmsi == mmsi; });
  };
  const Track leader = find(kLeader);
  EXPECT_EQ(leader.role, "leader");
  EXPECT_EQ(leader.source, "PositionReport");
  ASSERT_EQ(leader.points.size(), 90u);
  EXPECT_NEAR(leader.points.front().north_m, 0.0, 1e-6);
  // 99e-5 deg of latitude at 63.45 N: about 110.3 m north, nothing east.
  EXPECT_NEAR(leader.points.back().north_m, 110.3, 1.0);
  EXPECT_NEAR(leader.points.back().east_m, 0.0, 1e-6);
  const Track vessel = find(kVessel);
  EXPECT_EQ(vessel.source, "OwnShipState");
  EXPECT_EQ(vessel.role, "vessel");
  ASSERT_EQ(vessel.points.size(), 5u);
  // 4e-5 deg of longitude at 63.45 N: 2.0 m east.
  EXPECT_NEAR(vessel.points.back().east_m, 2.0, 0.05);
  EXPECT_EQ(find(kTraffic).role, "traffic");
}

TEST(ReportCore, NoStatusStillReportsLinkAndTracks) {
  record::Voyage v = test::synthetic_voyage();
  v.coordination_statuses.clear();
  v.thrust_commands.clear();
  v.station_setpoints.clear();
  v.fleet.erase("origin_lat_deg");
  ReportOptions o;
  o.leader_mmsi = kLeader;
  const Report rep = analyse(v, o);
  EXPECT_TRUE(rep.runs.empty());
  EXPECT_NE(rep.no_runs_reason.find("no CoordinationStatus"), std::string::npos);
  ASSERT_EQ(rep.links.size(), 2u);
  EXPECT_EQ(rep.links[0].role, "leader");
  EXPECT_EQ(rep.links[0].link.lost, 11u);
  ASSERT_TRUE(rep.leader_nominal_interval_s);
  EXPECT_NEAR(*rep.leader_nominal_interval_s, 0.5, kTimeTol);
  EXPECT_EQ(rep.tracks.size(), 3u);
  // Half the origin in the metadata: the first leader report is the origin.
  EXPECT_EQ(rep.origin_source, "first leader report");
  EXPECT_DOUBLE_EQ(*rep.origin_lat_deg, 63.45);
}

TEST(ReportCore, VesselFilterWithNoMatchSaysWhy) {
  ReportOptions o;
  o.vessel_mmsi = 123;
  const Report rep = analyse(test::synthetic_voyage(), o);
  EXPECT_TRUE(rep.runs.empty());
  EXPECT_NE(rep.no_runs_reason.find("no CoordinationStatus of vessel 123"), std::string::npos);
  EXPECT_NE(rep.no_runs_reason.find(std::to_string(kVessel)), std::string::npos);
}

TEST(ReportCore, EmptyVoyage) {
  const Report rep = analyse(record::Voyage{}, ReportOptions{});
  EXPECT_TRUE(rep.runs.empty());
  EXPECT_TRUE(rep.tracks.empty());
  EXPECT_TRUE(rep.links.empty());
  EXPECT_TRUE(has_note(rep.notes, "no Alongside sample"));
}

// Settling rules, table-driven: |e| inside for k 0..4, outside at k 5, inside 6..19 (0.5 s
// steps, run end 10 s).
TEST(ReportCore, SettleHoldRules) {
  record::Voyage v;
  for (int k = 0; k < 20; ++k) {
    ais::CoordinationStatus s =
        test::status(static_cast<std::uint64_t>(k) + 1, test::kEpochNs + k * test::kStepNs);
    s.along_error_m = k == 5 ? 0.8 : 0.1;
    v.coordination_statuses.push_back(test::stamped(s.source_time_ns, s));
  }
  v.fleet["epoch_unix_ns"] = std::to_string(test::kEpochNs);
  const struct {
    double hold_s;
    std::optional<double> settling_s;
    std::size_t phases;
  } cases[] = {
      {0.0, 3.0, 2},            // classic: after the last excursion (k 6)
      {2.0, 0.0, 1},            // inside 2.5 s from k 0: settled at once, empty approach
      {10.0, std::nullopt, 1},  // no 10 s stretch before the run's end
  };
  for (const auto& c : cases) {
    SCOPED_TRACE("hold " + std::to_string(c.hold_s));
    ReportOptions o;
    o.settle_hold_s = c.hold_s;
    const Report rep = analyse(v, o);
    ASSERT_EQ(rep.runs.size(), 1u);
    EXPECT_EQ(rep.runs[0].phases.size(), c.phases);
    ASSERT_EQ(rep.runs[0].settling_time_s.has_value(), c.settling_s.has_value());
    if (c.settling_s) {
      EXPECT_NEAR(*rep.runs[0].settling_time_s, *c.settling_s, kTimeTol);
    }
  }
  ReportOptions wide;
  wide.settle_band_m = 1.0;  // k 5 inside too
  wide.settle_hold_s = 0.0;
  EXPECT_NEAR(*analyse(v, wide).runs[0].settling_time_s, 0.0, kTimeTol);
}

// The heading band: |e| inside from the start, |heading error| 0.2 rad (11.5 deg) for k 0..3.
TEST(ReportCore, HeadingBandDelaysSettling) {
  record::Voyage v;
  for (int k = 0; k < 40; ++k) {
    ais::CoordinationStatus s =
        test::status(static_cast<std::uint64_t>(k) + 1, test::kEpochNs + k * test::kStepNs);
    s.along_error_m = 0.1;
    s.heading_error_rad = k < 4 ? -0.2 : 0.01;
    v.coordination_statuses.push_back(test::stamped(s.source_time_ns, s));
  }
  v.fleet["epoch_unix_ns"] = std::to_string(test::kEpochNs);
  const Report with = analyse(v, ReportOptions{});  // 5 deg by default
  ASSERT_TRUE(with.runs[0].settling_time_s);
  EXPECT_NEAR(*with.runs[0].settling_time_s, 2.0, kTimeTol);  // k 4
  ASSERT_EQ(with.runs[0].phases.size(), 2u);
  EXPECT_DOUBLE_EQ(with.runs[0].phases[1].stats.errors.max_abs_heading_rad, 0.01);
  ReportOptions position_only;
  position_only.settle_heading_band_rad = 0.0;
  const Report without = analyse(v, position_only);
  EXPECT_NEAR(*without.runs[0].settling_time_s, 0.0, kTimeTol);
  EXPECT_EQ(without.runs[0].phases.size(), 1u);
}

TEST(ReportCore, LeaderRestartIsNotLoss) {
  record::Voyage v;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::uint64_t seq = 1; seq <= 5; ++seq) {
      const std::int64_t t =
          test::kEpochNs + (pass * 10 + static_cast<std::int64_t>(seq)) * test::kStepNs;
      v.position_reports.push_back(test::stamped(t, test::report(kLeader, seq, t, 63.45, 10.38)));
    }
  }
  ReportOptions o;
  o.leader_mmsi = kLeader;
  const Report rep = analyse(v, o);
  ASSERT_EQ(rep.links.size(), 1u);
  EXPECT_EQ(rep.links[0].link.received, 10u);
  EXPECT_EQ(rep.links[0].link.restarts, 1u);
  EXPECT_EQ(rep.links[0].link.lost, 0u);
  EXPECT_EQ(rep.links[0].link.duplicates, 0u);
  EXPECT_EQ(rep.t0_source, "first sample");
}

TEST(ReportCore, InvalidPositionsAreNotedNotTracked) {
  record::Voyage v;
  v.position_reports.push_back(test::stamped(
      test::kEpochNs, test::report(kLeader, 1, test::kEpochNs, ais::kLatitudeNotAvailableDeg,
                                   ais::kLongitudeNotAvailableDeg)));
  const Report rep = analyse(v, ReportOptions{});
  EXPECT_TRUE(rep.tracks.empty());
  EXPECT_FALSE(rep.origin_lat_deg);
  EXPECT_TRUE(has_note(rep.notes, "no valid position"));
}

TEST(ReportCore, OptionsOutOfRangeThrowNamingTheOption) {
  const auto throws_naming = [](ReportOptions o, const std::string& name) {
    try {
      analyse(record::Voyage{}, o);
    } catch (const OptionError& e) {
      return std::string(e.what()).find(name) != std::string::npos;
    }
    return false;
  };
  ReportOptions band;
  band.settle_band_m = 0.0;
  EXPECT_TRUE(throws_naming(band, "settle_band_m"));
  ReportOptions hold;
  hold.settle_hold_s = -1.0;
  EXPECT_TRUE(throws_naming(hold, "settle_hold_s"));
  ReportOptions heading;
  heading.settle_heading_band_rad = -0.1;
  EXPECT_TRUE(throws_naming(heading, "settle_heading_band_rad"));
  ReportOptions gaps;
  gaps.gap_intervals = 1.0;
  EXPECT_TRUE(throws_naming(gaps, "gap_intervals"));
  ReportOptions interval;
  interval.report_interval_s = std::nan("");
  EXPECT_TRUE(throws_naming(interval, "report_interval_s"));
}

}  // namespace
}  // namespace alongside::report
