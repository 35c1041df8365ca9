// alongside-follower --pairs (issue 10) as a fleet runs it: one real follower process running
// three pairs, three real alongside-vessel processes, on a test-unique DDS domain; this test
// plays the leader (real DDS writer) and an operator, and hears every ThrustCommand,
// CoordinationStatus and OwnShipState with real readers. Every wait has a deadline.
//
//   pair "port"      leader L (the test's reports)  -> vessel V1, station 2 m to port
//   pair "starboard" leader L                       -> vessel V2, station 2 m to starboard
//   pair "astern"    leader V1 (its OwnShipState)   -> vessel V3, 2 m astern of V1 (a convoy)
//
// V2 starts 0.5 m to starboard of L, 2.5 m from V1: under min_separation_m 3, so both shared-
// leader pairs raise separation_alarm until V2 reaches its station (4 m from V1's). Then an
// operator's station for "starboard" 0.5 m from "port"'s is refused, V2's vessel is killed and
// the two other pairs go on commanding at the control rate, on station.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/fleet_args.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using CommandReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using SetpointWriter = dds::Writer<dds::StationSetpoint, dds::StationSetpointPubSubType>;

constexpr std::uint32_t kLeader = 257'000'001;
constexpr std::uint32_t kV1 = 257'000'011, kV2 = 257'000'012, kV3 = 257'000'013;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};
constexpr double kPi = std::numbers::pi;
/// Slow enough that a stall of the loaded 2-core machine stays under --coast-after-s.
constexpr double kScale = 2.0;
constexpr double kLeaderSpeed = 0.1;  // m/s north
constexpr double kMinSeparationM = 3.0;
constexpr std::int64_t kReportPeriodNs = 100'000'000;  // 10 Hz scenario
constexpr double kControlRateHz = 100.0;               // t5.1

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "follower_pairs_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

ais::PositionReport moving_report(const ais::LocalNedFrame& frame, std::uint64_t seq,
                                  std::int64_t time_ns, double n, double e) {
  ais::PositionFix fix;
  fix.mmsi = kLeader;
  fix.sequence_number = seq;
  fix.source_time_ns = time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.sog_mps = kLeaderSpeed;
  fix.rate_of_turn_radps = 0.0;
  fix.position_accuracy_high = true;
  const ais::GeoPoint p = frame.to_geodetic_2d(Eigen::Vector2d(n, e));
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(p, 0.0));
  fix.cog_rad = fix.heading_rad;
  fix.utc_second = ais::utc_second_of(time_ns);
  const ais::Result<ais::PositionReport> r = ais::encode(fix);
  if (!r) throw std::runtime_error(r.error().message());
  return r.value();
}

std::string vessel_bin() {
  return (fs::path(ALONGSIDE_FOLLOWER_BIN).parent_path().parent_path() / "vessel" /
          "alongside-vessel")
      .string();
}

/// A ship starting at NED [n, e], heading north at the leader's speed, for the scenario of the
/// vessel process (its true initial state) and the follower's pair (its estimator's).
std::vector<std::string> start_at(const char* prefix, double n, double e) {
  const std::string v = std::to_string(kLeaderSpeed);
  const std::string p(prefix);
  if (p == "follower") {
    return {"follower.initial_pose.north_m=" + std::to_string(n),
            "follower.initial_pose.east_m=" + std::to_string(e),
            "follower.initial_pose.heading_rad=0", "follower.initial_velocity.surge_m_s=" + v};
  }
  return {"coordination.estimator.initial_pose.north_m=" + std::to_string(n),
          "coordination.estimator.initial_pose.east_m=" + std::to_string(e),
          "coordination.estimator.initial_pose.heading_rad=0",
          "coordination.estimator.initial_velocity_n.x=" + v};
}

std::string quoted_list(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", \"" : "\"") + v[i] + "\"";
  return s + "]";
}

class PairsFleet {
 public:
  PairsFleet()
      : participant_(options()),
        leader_out_(participant_, "alongside/position_report", "position_report_writer"),
        setpoints_out_(participant_, "alongside/station_setpoint", "station_setpoint_writer"),
        commands_in_(participant_, "alongside/thrust_command", "thrust_command_reader",
                     std::size_t{400000}),
        statuses_in_(participant_, "alongside/coordination_status", "coordination_status_reader",
                     std::size_t{20000}),
        states_in_(participant_, "alongside/own_ship_state", "own_ship_state_reader",
                   std::size_t{50000}),
        frame_(kOrigin),
        args_("t5.1", testing::test_domain(), ALONGSIDE_PROFILES_FILE, kScale,
              testing::epoch_ahead_ns(3.0)),
        clock_(kScale, std::chrono::system_clock::time_point(
                           std::chrono::duration_cast<std::chrono::system_clock::duration>(
                               std::chrono::nanoseconds(args_.epoch_unix_ns())))) {
    const fs::path dir = scratch("fleet");
    // The stations, and where each vessel starts (NED, the leader at the origin heading north).
    const auto station = [](double d, double gamma) {
      return std::vector<std::string>{"reference.distance_m=" + std::to_string(d),
                                      "reference.bearing_rad=" + std::to_string(gamma)};
    };
    struct Ship {
      const char* pair;
      std::uint32_t vessel, leader;
      const char* source;
      std::vector<std::string> station;
      double n, e;
    };
    const std::vector<Ship> ships = {
        {"port", kV1, kLeader, "LEADER_SOURCE_REPORT", station(2.0, -kPi / 2), 0.0, -2.0},
        {"starboard", kV2, kLeader, "LEADER_SOURCE_REPORT", station(2.0, kPi / 2), 0.0, 0.5},
        {"astern", kV3, kV1, "LEADER_SOURCE_VESSEL", station(2.0, 3.14159), -2.0, -2.0},
    };
    std::ofstream pairs(dir / "pairs.pbtxt");
    pairs << "min_separation_m: " << kMinSeparationM << "\n";
    for (const Ship& s : ships) {
      std::vector<std::string> sets = s.station;
      for (const std::string& x : start_at("estimator", s.n, s.e)) sets.push_back(x);
      pairs << "pair { name: \"" << s.pair << "\" leader_mmsi: " << s.leader
            << " vessel_mmsi: " << s.vessel << " leader_source: " << s.source
            << " set: " << quoted_list(sets) << " }\n";
      std::vector<std::string> vessel_args{"--mmsi", std::to_string(s.vessel),
                                           "--command-timeout-s", "1.5"};
      for (const std::string& x : start_at("follower", s.n, s.e)) {
        vessel_args.insert(vessel_args.end(), {"--set", x});
      }
      vessels_.emplace(s.vessel, std::make_unique<testing::Process>(
                                     args_(vessel_bin(), vessel_args), dir / s.pair));
    }
    pairs.close();
    follower_.emplace(
        args_(ALONGSIDE_FOLLOWER_BIN, {"--pairs", (dir / "pairs.pbtxt").string(), "--audit-log",
                                       (dir / "audit.jsonl").string()}),
        dir / "follower");
    audit_path_ = dir / "audit.jsonl";
    leader_ = std::jthread([this](std::stop_token stop) {
      std::int64_t k = 0;
      while (!stop.stop_requested()) {
        const std::int64_t t_ns = k * kReportPeriodNs;
        if (!clock_.sleep_until_scenario(t_ns)) return;
        if (stop.stop_requested()) return;
        if (match_seen_.load()) {
          const double t = static_cast<double>(t_ns) * 1e-9;
          if (!leader_out_.write(dds::to_dds(moving_report(frame_, static_cast<std::uint64_t>(k),
                                                           args_.epoch_unix_ns() + t_ns,
                                                           kLeaderSpeed * t, 0.0)))) {
            write_failed_.fetch_add(1);
          }
        }
        k = std::max(k + 1, clock_.now_ns() / kReportPeriodNs + 1);
      }
    });
  }
  ~PairsFleet() {
    leader_.request_stop();
    clock_.stop();
  }
  PairsFleet(const PairsFleet&) = delete;
  PairsFleet& operator=(const PairsFleet&) = delete;

  bool ready() {
    const bool up = leader_out_.wait_for_match(30s) && commands_in_.wait_for_match(30s) &&
                    statuses_in_.wait_for_match(30s) && states_in_.wait_for_match(30s) &&
                    setpoints_out_.wait_for_match(30s);
    match_seen_.store(up);
    return up;
  }

  double scenario_s(std::int64_t unix_ns) const {
    return static_cast<double>(unix_ns - args_.epoch_unix_ns()) * 1e-9;
  }
  double now_s() const { return scenario_s(clock_.now_unix_ns()); }

  /// Collects until `pred` holds on the newest statuses of the three vessels, or `within` passes.
  bool until(
      std::chrono::milliseconds within,
      const std::function<bool(const std::map<std::uint32_t, ais::CoordinationStatus>&)>& pred) {
    const auto end = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < end) {
      const auto next = std::chrono::steady_clock::now() + 10ms;
      while (auto c = commands_in_.try_take()) {
        const ais::ThrustCommand plain = dds::to_plain(*c);
        commands[plain.vessel_mmsi].push_back(scenario_s(plain.source_time_ns));
      }
      while (auto st = states_in_.try_take()) states.push_back(dds::to_plain(*st));
      bool changed = false;
      while (auto st = statuses_in_.try_take()) {
        const ais::CoordinationStatus plain = dds::to_plain(*st);
        EXPECT_TRUE(ais::validate(plain).ok()) << ais::validate(plain).error().message();
        newest[plain.vessel_mmsi] = plain;
        history.push_back(plain);
        changed = true;
      }
      if (changed && newest.size() == 3 && pred(newest)) return true;
      std::this_thread::sleep_until(next);
    }
    return false;
  }

  void set_station(std::uint32_t vessel, double d, double gamma) {
    ais::StationSetpoint sp;
    sp.vessel_mmsi = vessel;
    sp.leader_mmsi = kLeader;
    sp.distance_m = d;
    sp.bearing_rad = gamma;
    sp.action = ais::StationAction::kSetStation;
    write_setpoint(sp);
  }
  /// Writes `sp` as it is (a bad one too), stamped and numbered.
  void write_setpoint(ais::StationSetpoint sp) {
    sp.sequence_number = ++setpoint_seq_;
    sp.source_time_ns = clock_.now_unix_ns();
    EXPECT_TRUE(setpoints_out_.write(dds::to_dds(sp)));
  }

  /// Commands for `vessel` with source time in [from_s, to_s).
  std::size_t commands_between(std::uint32_t vessel, double from_s, double to_s) const {
    const auto it = commands.find(vessel);
    if (it == commands.end()) return 0;
    return static_cast<std::size_t>(std::count_if(
        it->second.begin(), it->second.end(), [&](double t) { return t >= from_s && t < to_s; }));
  }

  testing::Process& vessel(std::uint32_t mmsi) { return *vessels_.at(mmsi); }
  testing::Process& follower() { return *follower_; }
  std::string logs() const {
    std::string s = "---- follower stderr (tail) ----\n";
    const std::string f = follower_->stderr_text();
    s += f.substr(f.size() > 6000 ? f.size() - 6000 : 0);
    return s;
  }
  std::string audit_text() const {
    std::ifstream in(audit_path_);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }

  std::map<std::uint32_t, std::vector<double>> commands;  ///< scenario times per vessel
  std::map<std::uint32_t, ais::CoordinationStatus> newest;
  std::vector<ais::CoordinationStatus> history;
  std::vector<ais::OwnShipState> states;

 private:
  static dds::ParticipantOptions options() {
    dds::ParticipantOptions o;
    o.domain_id = testing::test_domain();
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.insecure = true;  // the processes run insecure too (ALONGSIDE_INSECURE=1)
    // UDP only: this test SIGKILLs a vessel, and Fast DDS 2.9.1's shared-memory transport then
    // may lock a mutex in the dead peer's unmapped segment when this participant goes (seen
    // once in CI: SIGSEGV in pthread_mutex_clocklock at the end of the test).
    o.profile = "alongside_participant_udp";
    return o;
  }

  dds::Participant participant_;
  PositionWriter leader_out_;
  SetpointWriter setpoints_out_;
  CommandReader commands_in_;
  StatusReader statuses_in_;
  OwnStateReader states_in_;
  ais::LocalNedFrame frame_;
  testing::FleetArgs args_;
  dds::ScaledClock clock_;
  std::map<std::uint32_t, std::unique_ptr<testing::Process>> vessels_;
  std::optional<testing::Process> follower_;
  fs::path audit_path_;
  std::jthread leader_;
  std::atomic<bool> match_seen_{false};
  std::atomic<std::uint64_t> write_failed_{0};
  std::uint64_t setpoint_seq_ = 0;
};

bool coordinating(const ais::CoordinationStatus& s) {
  return s.mode == ais::CoordinationMode::kCoordinating;
}
double error_m(const ais::CoordinationStatus& s) {
  return std::hypot(s.along_error_m, s.across_error_m);
}

TEST(FollowerPairs, ThreePairsWithAConvoyAndASharedLeaderConvergeAlarmAndStayIsolated) {
  PairsFleet fleet;
  ASSERT_TRUE(fleet.ready()) << fleet.logs();

  // 1. V2 starts 2.5 m from V1: both shared-leader pairs raise the separation alarm, naming
  // each other; the convoy pair (another leader) does not.
  ASSERT_TRUE(fleet.until(60s, [](const auto& st) {
    return st.at(kV1).separation_alarm && st.at(kV2).separation_alarm;
  })) << fleet.logs();
  EXPECT_EQ(fleet.newest.at(kV1).nearest_follower_mmsi, kV2);
  EXPECT_EQ(fleet.newest.at(kV2).nearest_follower_mmsi, kV1);
  EXPECT_LT(fleet.newest.at(kV1).nearest_follower_distance_m, kMinSeparationM);
  EXPECT_FALSE(fleet.newest.at(kV3).separation_alarm);
  EXPECT_EQ(fleet.newest.at(kV3).nearest_follower_mmsi, 0u);

  // 2. Every pair converges on its station, the convoy's on V1; the alarm clears once V2 is
  // on its station (4 m from V1's).
  const bool converged = fleet.until(150s, [](const auto& st) {
    for (const std::uint32_t v : {kV1, kV2, kV3}) {
      if (!coordinating(st.at(v)) || error_m(st.at(v)) > 0.05) return false;
    }
    return !st.at(kV1).separation_alarm && !st.at(kV2).separation_alarm;
  });
  std::printf("[ pairs    ] t_s=%.1f |e| port %.4f starboard %.4f astern %.4f m; V1-V2 %.2f m\n",
              fleet.now_s(), error_m(fleet.newest.at(kV1)), error_m(fleet.newest.at(kV2)),
              error_m(fleet.newest.at(kV3)), fleet.newest.at(kV1).nearest_follower_distance_m);
  ASSERT_TRUE(converged) << fleet.logs();
  EXPECT_NEAR(fleet.newest.at(kV1).nearest_follower_distance_m, 4.0, 0.2);
  EXPECT_EQ(fleet.newest.at(kV3).leader_mmsi, kV1);
  for (const std::uint32_t v : {kV1, kV2, kV3}) EXPECT_FALSE(fleet.newest.at(v).pair_failed);

  // 3. A station for "starboard" 0.5 m from "port"'s is refused; "port" never hears of it.
  const std::uint64_t refused_before = fleet.newest.at(kV2).setpoints_refused;
  fleet.set_station(kV2, 2.5, -kPi / 2);
  ASSERT_TRUE(fleet.until(30s, [&](const auto& st) {
    return st.at(kV2).setpoints_refused == refused_before + 1;
  })) << fleet.logs();
  EXPECT_NEAR(fleet.newest.at(kV2).reference_distance_m, 2.0, 1e-9);
  // Bad data for one pair stays that pair's: a setpoint with a NaN distance is rejected at
  // starboard's gate and counted there only.
  ais::StationSetpoint bad;
  bad.vessel_mmsi = kV2;
  bad.leader_mmsi = kLeader;
  bad.distance_m = std::nan("");
  fleet.write_setpoint(bad);
  ASSERT_TRUE(fleet.until(30s, [](const auto& st) { return st.at(kV2).setpoints_rejected == 1; }))
      << fleet.logs();
  EXPECT_EQ(fleet.newest.at(kV1).setpoints_refused + fleet.newest.at(kV1).setpoints_applied +
                fleet.newest.at(kV1).setpoints_rejected,
            0u);
  EXPECT_EQ(fleet.newest.at(kV3).setpoints_rejected, 0u);

  // 4. V2's vessel dies: its pair hears no own state any more, while the other two pairs
  // command every control step and stay on station.
  fleet.vessel(kV2).signal(SIGKILL);
  const double killed_s = fleet.now_s();
  ASSERT_TRUE(fleet.until(60s, [&](const auto& st) {
    return fleet.now_s() > killed_s + 10.0 && st.at(kV2).source_time_ns > 0;
  })) << fleet.logs();
  const double from_s = killed_s + 2.0, to_s = killed_s + 9.0;
  const double expected = (to_s - from_s) * kControlRateHz;
  const std::size_t port = fleet.commands_between(kV1, from_s, to_s);
  const std::size_t astern = fleet.commands_between(kV3, from_s, to_s);
  const std::size_t starboard = fleet.commands_between(kV2, from_s, to_s);
  std::printf(
      "[ pairs    ] after V2 died: commands in %.0f scenario s port %zu astern %zu starboard %zu "
      "(expected %.0f each while coordinating)\n",
      to_s - from_s, port, astern, starboard, expected);
  EXPECT_GE(static_cast<double>(port), 0.95 * expected) << fleet.logs();
  EXPECT_GE(static_cast<double>(astern), 0.95 * expected) << fleet.logs();
  EXPECT_TRUE(coordinating(fleet.newest.at(kV1)));
  EXPECT_TRUE(coordinating(fleet.newest.at(kV3)));
  EXPECT_LT(error_m(fleet.newest.at(kV1)), 0.05);
  EXPECT_LT(error_m(fleet.newest.at(kV3)), 0.05);
  // Starboard hears no own state any more (its count stands still); it is not failed.
  std::optional<std::uint64_t> own_at_from;
  for (const ais::CoordinationStatus& st : fleet.history) {
    if (st.vessel_mmsi == kV2 && fleet.scenario_s(st.source_time_ns) >= from_s) {
      own_at_from = st.own_states_received;
      break;
    }
  }
  ASSERT_TRUE(own_at_from.has_value());
  EXPECT_EQ(fleet.newest.at(kV2).own_states_received, *own_at_from);
  EXPECT_GT(fleet.newest.at(kV1).own_states_received, *own_at_from);
  EXPECT_FALSE(fleet.newest.at(kV2).pair_failed);

  // 5. SIGTERM: a clean stop, one summary line per pair and the audit records of the pairs
  // (the vessels stop first, as a fleet does; they exit 0 too).
  for (const std::uint32_t v : {kV1, kV3}) {
    fleet.vessel(v).signal(SIGTERM);
    const std::optional<int> vessel_code = fleet.vessel(v).wait(30s);
    ASSERT_TRUE(vessel_code.has_value()) << v;
    EXPECT_EQ(*vessel_code, 0) << v;
  }
  fleet.follower().signal(SIGTERM);
  const std::optional<int> code = fleet.follower().wait(30s);
  ASSERT_TRUE(code.has_value()) << fleet.logs();
  EXPECT_EQ(*code, 0) << fleet.logs();
  const std::string err = fleet.follower().stderr_text();
  for (const char* p : {"pair=port stopped reason=signal", "pair=starboard stopped reason=signal",
                        "pair=astern stopped reason=signal", "stopped pairs=3 failed=0",
                        "pair=port separation alarm alarm=separation_low",
                        "pair=starboard separation restored", "pair=starboard setpoint refused"}) {
    EXPECT_NE(err.find(p), std::string::npos) << p << "\n" << fleet.logs();
  }
  const std::string audit = fleet.audit_text();
  EXPECT_NE(audit.find("\"event\":\"separation_alarm\""), std::string::npos);
  EXPECT_NE(audit.find("\"event\":\"setpoint_refused\""), std::string::npos);
  EXPECT_NE(audit.find("\"pair\":\"starboard\""), std::string::npos);
}

TEST(FollowerPairs, StationsTooCloseOrABadPairsFileExitOneNamingIt) {
  const fs::path dir = scratch("bad");
  const auto run = [&](const std::string& text, const std::vector<std::string>& extra = {}) {
    std::ofstream(dir / "p.pbtxt") << text;
    std::vector<std::string> argv{ALONGSIDE_FOLLOWER_BIN,
                                  "--insecure",
                                  "--domain",
                                  std::to_string(testing::test_domain()),
                                  "--pairs",
                                  (dir / "p.pbtxt").string(),
                                  "--duration-s",
                                  "1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    testing::Process p(argv, dir / "run");
    const std::optional<int> exit = p.wait(30s);
    EXPECT_TRUE(exit.has_value());
    return std::make_pair(exit.value_or(-1), p.stderr_text());
  };
  // Two pairs of one leader at the same station.
  auto [code, err] =
      run("pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 }\n"
          "pair { name: \"b\" leader_mmsi: 257000001 vessel_mmsi: 257000003 }\n");
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("pairs 'a' and 'b' follow leader_mmsi=257000001 at stations 0.000 m apart, "
                     "under min_separation_m 5 m"),
            std::string::npos)
      << err;
  // A typo names the file, line and field.
  std::tie(code, err) =
      run("pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 }\n"
          "pair { name: \"b\" leader_msi: 257000001 vessel_mmsi: 257000003 }\n");
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("p.pbtxt:2: Message type \"alongside.follower_pairs.Pair\" has no field named "
                     "\"leader_msi\""),
            std::string::npos)
      << err;
  // --pairs and --vessel-mmsi exclude each other.
  std::tie(code, err) = run("pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 }\n",
                            {"--vessel-mmsi", "257000009"});
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("--pairs"), std::string::npos);
  EXPECT_NE(err.find("--vessel-mmsi exclude each other"), std::string::npos) << err;
  // A pair's bad scenario override names the pair.
  std::tie(code, err) =
      run("pair { name: \"a\" leader_mmsi: 257000001 vessel_mmsi: 257000002 "
          "set: \"reference.distanse_m=2\" }\n");
  EXPECT_EQ(code, 1) << err;
  EXPECT_NE(err.find("pair 'a' rejected"), std::string::npos) << err;
  EXPECT_NE(err.find("distanse_m"), std::string::npos) << err;
}

}  // namespace
}  // namespace alongside
