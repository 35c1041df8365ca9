// alongside-follower --pairs (issue 10): the pairs file and the checks between pairs of one
// leader (services/follower/pairs.h), and StationControl's station guard that applies them to
// the operator's setpoints.
#include "services/follower/pairs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "services/follower/follower_core.h"

namespace alongside::follower {
namespace {

constexpr double kPi = std::numbers::pi;

/// The error parse_pairs throws for `text`, or "" if it parsed.
std::string error_of(const std::string& text) {
  try {
    (void)parse_pairs(text, "p.pbtxt");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Pairs, ParsesEveryFieldWithDefaults) {
  const PairsSpec spec = parse_pairs(R"(
    pair { name: "port" leader_mmsi: 257000001 vessel_mmsi: 257000002 }
    pair {
      name: "starboard" leader_mmsi: 257000001 vessel_mmsi: 257000003
      config: "t5.2" set: ["reference.bearing_rad=-1.5707963", "reference.distance_m=3"]
    }
    pair { name: "astern" leader_mmsi: 257000002 vessel_mmsi: 257000004
           leader_source: LEADER_SOURCE_VESSEL }
  )",
                                     "p.pbtxt");
  ASSERT_EQ(spec.pairs.size(), 3u);
  EXPECT_EQ(spec.min_separation_m, kDefaultPairSeparationM);
  EXPECT_EQ(spec.pairs[0].name, "port");
  EXPECT_EQ(spec.pairs[0].leader_source, LeaderSource::kReport);
  EXPECT_EQ(spec.pairs[0].line, 2);
  EXPECT_EQ(spec.pairs[1].config, "t5.2");
  EXPECT_EQ(spec.pairs[1].sets, (std::vector<std::string>{"reference.bearing_rad=-1.5707963",
                                                          "reference.distance_m=3"}));
  EXPECT_EQ(spec.pairs[1].line, 3);
  EXPECT_EQ(spec.pairs[2].leader_mmsi, 257000002u);
  EXPECT_EQ(spec.pairs[2].leader_source, LeaderSource::kVessel);
  EXPECT_EQ(parse_pairs("min_separation_m: 12.5 pair { name: \"a\" leader_mmsi: 257000001 "
                        "vessel_mmsi: 257000002 }",
                        "p")
                .min_separation_m,
            12.5);
}

TEST(Pairs, BadFilesNameTheLineThePairAndTheField) {
  const std::string one = "pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 }\n";
  struct Case {
    std::string text;
    std::string expected;  // a part of the error
  };
  const std::vector<Case> cases = {
      {one + "pair { name: \"b\" leader_mmsi: 257000001 vesel_mmsi: 257000003 }",
       "p.pbtxt:2: Message type \"alongside.follower_pairs.Pair\" has no field named "
       "\"vesel_mmsi\""},
      {"", "p.pbtxt: no pair"},
      {one + "pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000003 }",
       "p.pbtxt:2: pair 'a' name: given to an earlier pair too"},
      {one + "pair { name: \"b c\" leader_mmsi: 257000001 vessel_mmsi: 257000003 }",
       "pair 'b c' name: must be 1-32 characters"},
      {one + "pair { name: \"b\" leader_mmsi: 2570001 vessel_mmsi: 257000003 }",
       "p.pbtxt:2: pair 'b' leader_mmsi: must have 9 digits, got 2570001"},
      {one + "pair { name: \"b\" leader_mmsi: 257000001 }",
       "pair 'b' vessel_mmsi: must have 9 digits, got 0"},
      {one + "pair { name: \"b\" leader_mmsi: 257000003 vessel_mmsi: 257000003 }",
       "pair 'b' vessel_mmsi: the same as leader_mmsi (257000003)"},
      {one + "pair { name: \"b\" leader_mmsi: 257000005 vessel_mmsi: 257000002 }",
       "pair 'b' vessel_mmsi: 257000002 is pair 'a''s vessel already"},
      {one + "min_separation_m: 0", "p.pbtxt: min_separation_m: must be > 0 m and finite"},
      {one + "min_separation_m: -3", "min_separation_m: must be > 0 m"},
      {one + "pair { name: \"b\" leader_mmsi: 257000001 vessel_mmsi: 257000003 leader_source: "
             "LEADER_SOURCE_BOAT }",
       "p.pbtxt:2: Unknown enumeration value of \"LEADER_SOURCE_BOAT\""},
      // A convoy whose leaders lead each other in a circle: a needs b's vessel, b needs a's.
      {"pair { name: \"a\" leader_mmsi: 257000003 vessel_mmsi: 257000002 }\n"
       "pair { name: \"b\" leader_mmsi: 257000002 vessel_mmsi: 257000003 }",
       "p.pbtxt:1: pair 'a' leader_mmsi: the pairs lead each other in a circle ('a' -> 'b' -> "
       "'a')"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string error = error_of(c.text);
    EXPECT_NE(error.find(c.expected), std::string::npos) << error;
  }
  // A chain that ends at a leader outside the file is a convoy, not a circle.
  EXPECT_EQ(error_of("pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 }\n"
                     "pair { name: \"b\" leader_mmsi: 257000002 vessel_mmsi: 257000003 }\n"
                     "pair { name: \"c\" leader_mmsi: 257000003 vessel_mmsi: 257000004 }"),
            "");
  EXPECT_NE(std::string(error_of("")).find("no pair"), std::string::npos);
  EXPECT_THROW((void)load_pairs("/nonexistent/pairs.pbtxt"), std::invalid_argument);
}

// The example file of deploy/pairs parses, and its shared-leader stations keep its minimum.
TEST(Pairs, TheDeployedExampleParsesAndKeepsItsSeparation) {
  const PairsSpec spec = load_pairs(ALONGSIDE_SOURCE_DIR "/deploy/pairs/unrep_three.pbtxt");
  ASSERT_EQ(spec.pairs.size(), 3u);
  EXPECT_EQ(spec.pairs[2].leader_source, LeaderSource::kVessel);
  EXPECT_EQ(spec.pairs[2].leader_mmsi, spec.pairs[0].vessel_mmsi);
  const control::ReferenceOffset port{2.0, -kPi / 2, 0.0}, starboard{2.0, kPi / 2, 0.0};
  EXPECT_TRUE(station_conflicts({spec.pairs[0].leader_mmsi, spec.pairs[1].leader_mmsi},
                                {port, starboard}, spec.min_separation_m)
                  .empty());
}

TEST(Pairs, StationDistancesAreTakenInTheLeadersFrame) {
  // 10 m abeam to port and to starboard: 20 m apart; 10 m ahead and abeam: 10 sqrt(2).
  const control::ReferenceOffset port{10.0, -kPi / 2, 0.0}, starboard{10.0, kPi / 2, 0.0},
      ahead{10.0, 0.0, 0.0};
  EXPECT_NEAR(station_distance_m(port, starboard), 20.0, 1e-9);
  EXPECT_NEAR(station_distance_m(ahead, starboard), 10.0 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(station_position_b(starboard).y(), 10.0, 1e-9);
  // The heading offset does not move the station.
  EXPECT_NEAR(station_distance_m(ahead, control::ReferenceOffset{10.0, 0.0, 1.0}), 0.0, 1e-12);

  const std::vector<std::uint32_t> leaders = {1, 1, 2, 1};
  const std::vector<control::ReferenceOffset> stations = {
      port, {12.0, -kPi / 2, 0.0}, port, starboard};
  const std::vector<StationConflict> c = station_conflicts(leaders, stations, 5.0);
  // Pairs 0 and 1 (one leader, 2 m apart) conflict; pair 2 has another leader; 3 is 20+ m off.
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].a, 0u);
  EXPECT_EQ(c[0].b, 1u);
  EXPECT_NEAR(c[0].distance_m, 2.0, 1e-9);
  EXPECT_TRUE(station_conflicts(leaders, stations, 1.9).empty());
}

TEST(Pairs, NearestVesselOfTheSameLeaderFromFreshFixesOnly) {
  const std::int64_t now = 1'000'000'000'000;
  std::vector<VesselFix> fixes = {
      {1, 101, Eigen::Vector2d(0.0, 0.0), now},
      {1, 102, Eigen::Vector2d(3.0, 4.0), now - 100'000'000},
      {1, 103, Eigen::Vector2d(0.0, 1.0), now - 5'000'000'000},  // stale: 5 s old
      {2, 201, Eigen::Vector2d(0.5, 0.0), now},                  // another leader's
      {1, 104, std::nullopt, now},                               // no fix yet
  };
  const std::vector<Nearest> n = nearest_of_same_leader(fixes, now, 2'000'000'000);
  ASSERT_EQ(n.size(), fixes.size());
  EXPECT_EQ(n[0].vessel_mmsi, 102u);
  EXPECT_NEAR(n[0].distance_m, 5.0, 1e-12);
  EXPECT_EQ(n[1].vessel_mmsi, 101u);
  EXPECT_EQ(n[2].vessel_mmsi, 0u);  // stale: nobody's neighbour, and none of its own
  EXPECT_EQ(n[3].vessel_mmsi, 0u);  // alone with its leader
  EXPECT_EQ(n[4].vessel_mmsi, 0u);
  // Once fresh, 103 is 101's nearest (1 m).
  fixes[2].source_time_ns = now;
  EXPECT_EQ(nearest_of_same_leader(fixes, now, 2'000'000'000)[0].vessel_mmsi, 103u);
  EXPECT_NEAR(nearest_of_same_leader(fixes, now, 2'000'000'000)[0].distance_m, 1.0, 1e-12);
}

TEST(Pairs, StationGuardRefusesSetpointsThatCloseOnAnotherPairsStation) {
  const sim::SimulationSetup setup = sim::setup_from_config(config::load_scenario("t5.1"));
  StationControl control(setup, ModeConfig{});
  const control::ReferenceOffset start = control.station();
  // Another pair of the leader keeps station 6 m further out on the same bearing.
  const control::ReferenceOffset other{start.distance_m + 6.0, start.bearing_rad, 0.0};
  control.set_station_guard([&](const control::ReferenceOffset& s) {
    return check_station_against(s, {{"starboard", other}}, 5.0);
  });
  ais::StationSetpoint sp;
  sp.vessel_mmsi = 257000002;
  sp.leader_mmsi = 257000001;
  sp.action = ais::StationAction::kSetStation;
  sp.bearing_rad = start.bearing_rad;
  sp.distance_m = start.distance_m + 3.0;  // 3 m from the other station: refused
  const CommandOutcome near = control.apply(sp, ais::CoordinationMode::kCoordinating);
  EXPECT_FALSE(near.applied);
  EXPECT_NE(near.detail.find("from pair 'starboard''s station"), std::string::npos) << near.detail;
  EXPECT_NEAR(control.station().distance_m, start.distance_m, 1e-12);  // unchanged
  sp.distance_m = start.distance_m + 0.5;                              // 5.5 m from it: applied
  EXPECT_TRUE(control.apply(sp, ais::CoordinationMode::kCoordinating).applied);
  // A break-away to 3 d on the same bearing would end up next to the other station: refused.
  ais::StationSetpoint away = sp;
  away.action = ais::StationAction::kBreakAway;
  const double away_d = control.away_from(control.station()).distance_m;
  ASSERT_LT(std::abs(away_d - other.distance_m), 5.0) << "t5.1's station changed: move `other`";
  const CommandOutcome b = control.apply(away, ais::CoordinationMode::kCoordinating);
  EXPECT_FALSE(b.applied);
  EXPECT_NE(b.detail.find("break-away station"), std::string::npos) << b.detail;
  EXPECT_EQ(control.broken_away(), BreakAway::kNone);
  // Without the guard the near station is accepted: the guard is what refused it.
  control.set_station_guard(nullptr);
  sp.distance_m = start.distance_m + 3.0;
  EXPECT_TRUE(control.apply(sp, ais::CoordinationMode::kCoordinating).applied);
}

}  // namespace
}  // namespace alongside::follower
