// alongside-follower as the fleet runs it: the real process on a test-unique DDS domain; this
// test plays the leader and the supply vessel with real DDS writers and listens to the
// follower's ThrustCommand and CoordinationStatus with real readers. Every wait has a
// deadline; nothing sleeps and hopes (the only sleeps pace the test's own publishers).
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
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/model/angles.h"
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
using OwnStateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using CommandReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using SetpointWriter = dds::Writer<dds::StationSetpoint, dds::StationSetpointPubSubType>;

// The follower's documented defaults (services/follower/main.cc).
constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};
constexpr double kTimeScale = 10.0;
constexpr std::int64_t kControlPeriodNs = 10'000'000;  // t5.1: control_rate_hz 100
constexpr double kPi = 3.14159265358979323846;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "follower_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A DDS domain no other test process holds while this one runs (tests/common/test_domain.h).
int test_domain() { return testing::test_domain(); }

std::vector<std::string> follower_args(std::vector<std::string> extra) {
  extra.insert(extra.begin(), ALONGSIDE_FOLLOWER_BIN);
  return extra;
}

/// A still ship's report at NED [n, e], heading psi (frame angles), as its transponder says it.
ais::PositionReport still_report(const ais::LocalNedFrame& frame, std::uint32_t mmsi,
                                 std::uint64_t seq, std::int64_t time_ns, double n, double e,
                                 double psi) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.sog_mps = 0.0;
  fix.rate_of_turn_radps = 0.0;
  fix.position_accuracy_high = true;
  const ais::GeoPoint p = frame.to_geodetic_2d(Eigen::Vector2d(n, e));
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(p, psi));
  fix.utc_second = ais::utc_second_of(time_ns);
  const ais::Result<ais::PositionReport> r = ais::encode(fix);
  if (!r) throw std::runtime_error(r.error().message());
  return r.value();
}

TEST(FollowerProcess, CommandsTowardsTheReferenceDropsBadReportsAndStopsOnSigterm) {
  dds::ParticipantOptions options;
  options.domain_id = test_domain();
  options.profiles_file = ALONGSIDE_PROFILES_FILE;
  options.insecure = true;  // the processes run insecure too (ALONGSIDE_INSECURE=1)
  dds::Participant participant(options);
  PositionWriter leader_out(participant, "alongside/position_report", "position_report_writer");
  OwnStateWriter own_out(participant, "alongside/own_ship_state", "own_ship_state_writer");
  CommandReader commands(participant, "alongside/thrust_command", "thrust_command_reader",
                         std::size_t{100000});
  StatusReader statuses(participant, "alongside/coordination_status", "coordination_status_reader",
                        std::size_t{10000});

  // The epoch half a wall second ahead: a follower slow to start on a loaded host (over 0.1
  // wall s = 1 scenario s at time scale 10) would otherwise join "a running fleet" and rejoin.
  const std::int64_t epoch_ns = testing::epoch_ahead_ns(0.5);
  dds::ScaledClock clock(kTimeScale,
                         std::chrono::system_clock::time_point(
                             std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                 std::chrono::nanoseconds(epoch_ns))));
  testing::Process follower(
      follower_args({"--config", "t5.1", "--time-scale", "10", "--epoch-unix-ns",
                     std::to_string(epoch_ns), "--duration-s", "0", "--domain",
                     std::to_string(test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE}),
      scratch("run"));
  ASSERT_TRUE(leader_out.wait_for_match(20s)) << follower.stderr_text();
  ASSERT_TRUE(own_out.wait_for_match(20s)) << follower.stderr_text();
  ASSERT_TRUE(commands.wait_for_match(20s)) << follower.stderr_text();

  // The leader sits still at the origin heading north; t5.1's reference is 1 m to its port
  // (west), x_r = [0, -1]; the vessel sits still 2 m further west, at [0, -3], heading north.
  // The error e = x - x_r = [0, -2] (across -2 m in the leader's frame): the follower must push
  // east, which for a vessel heading north is +Y (starboard) in its body frame.
  const ais::LocalNedFrame frame(kOrigin);
  std::vector<dds::ThrustCommand> got;
  std::uint64_t seq = 0;
  bool sent_bad = false;
  std::optional<std::chrono::steady_clock::time_point> first_at;
  const auto until = std::chrono::steady_clock::now() + 4s;
  while (std::chrono::steady_clock::now() < until) {
    const std::int64_t now_ns = clock.now_unix_ns();
    ASSERT_TRUE(leader_out.write(
        dds::to_dds(still_report(frame, kLeaderMmsi, seq, now_ns, 0.0, 0.0, 0.0))));
    ais::OwnShipState own;
    own.position = still_report(frame, kVesselMmsi, seq, now_ns, 0.0, -3.0, 0.0);
    own.linear_velocity_valid = true;
    own.yaw_rate_valid = true;
    ASSERT_TRUE(own_out.write(dds::to_dds(own)));
    ++seq;
    if (!sent_bad && first_at && std::chrono::steady_clock::now() > *first_at + 1s) {
      // A malformed report: latitude 95 (not the 91 sentinel). Dropped and counted.
      ais::PositionReport bad = still_report(frame, kLeaderMmsi, seq, now_ns, 0.0, 0.0, 0.0);
      bad.latitude_deg = 95.0;
      ASSERT_TRUE(leader_out.write(dds::to_dds(bad)));
      sent_bad = true;
    }
    // Reports every 0.1 scenario s (10 Hz, like the leader); drain what came meanwhile.
    const auto next = std::chrono::steady_clock::now() + 10ms;
    while (auto c = commands.try_take()) {
      if (!first_at) first_at = std::chrono::steady_clock::now();
      got.push_back(*c);
    }
    std::this_thread::sleep_until(next);
  }
  const auto last_at = std::chrono::steady_clock::now();
  while (auto c = commands.try_take()) got.push_back(*c);
  ASSERT_TRUE(first_at.has_value()) << "no ThrustCommand within 4 s\n" << follower.stderr_text();
  ASSERT_TRUE(sent_bad);

  // The status that counts the bad report (5 Hz scenario = 50 Hz wall; reliable).
  std::optional<ais::CoordinationStatus> counted;
  const auto status_until = std::chrono::steady_clock::now() + 5s;
  while (!counted && std::chrono::steady_clock::now() < status_until) {
    if (auto s = statuses.take(100ms)) {
      const ais::CoordinationStatus plain = dds::to_plain(*s);
      if (plain.reports_rejected >= 1) counted = plain;
    }
  }

  follower.signal(SIGTERM);
  const std::optional<int> code = follower.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM\n" << follower.stderr_text();
  EXPECT_EQ(*code, 0) << follower.stderr_text();
  const std::string err = follower.stderr_text();
  EXPECT_NE(err.find("stopped reason=signal"), std::string::npos) << err;
  EXPECT_NE(err.find("reports_invalid=1 "), std::string::npos) << err;
  EXPECT_NE(err.find("reason=invalid"), std::string::npos) << err;
  EXPECT_NE(err.find("latitude_deg"), std::string::npos) << err;

  ASSERT_TRUE(counted.has_value()) << "no CoordinationStatus with reports_rejected >= 1";
  EXPECT_TRUE(ais::validate(*counted).ok()) << ais::validate(*counted).error().message();
  EXPECT_EQ(counted->vessel_mmsi, kVesselMmsi);
  EXPECT_EQ(counted->leader_mmsi, kLeaderMmsi);
  EXPECT_EQ(counted->scheme, ais::Scheme::kObserverController);
  EXPECT_EQ(counted->feedback, ais::Feedback::kState);
  EXPECT_EQ(counted->mode, ais::CoordinationMode::kCoordinating);
  EXPECT_EQ(counted->reports_rejected, 1U);
  EXPECT_GT(counted->reports_received, 10U);
  EXPECT_LT(counted->report_age_s, 1.0);
  // Measured: the vessel sits 2 m to port of its station, level with the leader.
  EXPECT_NEAR(counted->across_error_m, -2.0, 1e-3);
  EXPECT_NEAR(counted->along_error_m, 0.0, 1e-3);
  EXPECT_NEAR(counted->heading_error_rad, 0.0, 1e-3);
  EXPECT_NEAR(counted->report_rate_hz, 10.0, 5.0);

  // ~the control rate: 100 Hz scenario at time scale 10 is 1000 commands per wall second.
  const double wall_s = std::chrono::duration<double>(last_at - *first_at).count();
  ASSERT_GT(wall_s, 2.0);
  const double expected = wall_s * kTimeScale * 1e9 / static_cast<double>(kControlPeriodNs);
  EXPECT_GT(static_cast<double>(got.size()), 0.5 * expected) << got.size() << " of " << expected;
  EXPECT_LT(static_cast<double>(got.size()), 1.2 * expected) << got.size() << " of " << expected;

  std::size_t pushing_east = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const ais::ThrustCommand c = dds::to_plain(got[i]);
    SCOPED_TRACE("sequence_number " + std::to_string(c.sequence_number));
    ASSERT_TRUE(ais::validate(c).ok()) << ais::validate(c).error().message();
    EXPECT_EQ(c.vessel_mmsi, kVesselMmsi);
    ASSERT_TRUE(std::isfinite(c.force_x_n) && std::isfinite(c.force_y_n) &&
                std::isfinite(c.moment_z_nm));
    // The larger of 3 control periods (30 ms) and the default 100 ms of wall time, which at
    // time scale 10 is 1 s of scenario time.
    EXPECT_EQ(c.valid_for_ns,
              std::max<std::int64_t>(3 * kControlPeriodNs, std::llround(0.1 * kTimeScale * 1e9)));
    // The newest report the step had (this test stamps its reports off the scenario grid).
    EXPECT_GT(c.leader_report_time_ns, 0);
    EXPECT_LT(std::abs(c.leader_report_time_ns - c.source_time_ns), 1'000'000'000);
    // Command k is step k of the control grid on the shared epoch.
    EXPECT_NEAR(
        static_cast<double>(c.source_time_ns - epoch_ns -
                            static_cast<std::int64_t>(c.sequence_number) * kControlPeriodNs),
        0.0, 1e3);
    if (i > 0) {
      EXPECT_GT(c.sequence_number, got[i - 1].sequence_number());
    }
    if (c.force_y_n > 0.0) ++pushing_east;
  }
  EXPECT_GT(static_cast<double>(pushing_east), 0.9 * static_cast<double>(got.size()))
      << pushing_east << " of " << got.size() << " commands push towards the reference";
  std::cout << "commands=" << got.size() << " expected=" << expected
            << " pushing_east=" << pushing_east << " first_force_y_n=" << got.front().force_y_n()
            << " last_force_y_n=" << got.back().force_y_n() << '\n';
}

// QoS events feed the modes (issue 5): at time scale 1 the reports' 200 ms wall deadline is
// 0.2 scenario s, so when the test's leader stops publishing the follower must be COASTING
// (reason deadline_missed) with the report age still well under --coast-after-s (1 s), its
// status counting the misses; the next fresh report brings COORDINATING back. Then the leader's
// writer goes away altogether: leader_alive false in the status, and COASTING again before the
// report age reaches 1 s. Every wait is a condition with a deadline.
TEST(FollowerProcess, DeadlineMissedAndLivelinessLostCoastBeforeTheReportAgeDoes) {
  dds::ParticipantOptions options;
  options.domain_id = test_domain();
  options.profiles_file = ALONGSIDE_PROFILES_FILE;
  options.insecure = true;  // the processes run insecure too (ALONGSIDE_INSECURE=1)
  dds::Participant participant(options);
  std::optional<PositionWriter> leader_out;
  leader_out.emplace(participant, "alongside/position_report", "position_report_writer");
  OwnStateWriter own_out(participant, "alongside/own_ship_state", "own_ship_state_writer");
  StatusReader statuses(participant, "alongside/coordination_status", "coordination_status_reader",
                        std::size_t{10000});
  constexpr double kScale = 1.0;
  const std::int64_t epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
  dds::ScaledClock clock(kScale,
                         std::chrono::system_clock::time_point(
                             std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                 std::chrono::nanoseconds(epoch_ns))));
  testing::Process follower(
      follower_args({"--config", "t5.1", "--time-scale", "1", "--epoch-unix-ns",
                     std::to_string(epoch_ns), "--duration-s", "0", "--domain",
                     std::to_string(test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE}),
      scratch("qos_modes"));
  ASSERT_TRUE(leader_out->wait_for_match(20s)) << follower.stderr_text();
  ASSERT_TRUE(own_out.wait_for_match(20s)) << follower.stderr_text();
  ASSERT_TRUE(statuses.wait_for_match(20s)) << follower.stderr_text();

  const ais::LocalNedFrame frame(kOrigin);
  std::uint64_t seq = 0;
  // One 10 Hz tick of the test's ships (the only sleep: pacing its own publishers); the leader
  // only while `leader_on`.
  const auto tick = [&](bool leader_on) {
    const std::int64_t now_ns = clock.now_unix_ns();
    if (leader_on) {
      EXPECT_TRUE(leader_out->write(
          dds::to_dds(still_report(frame, kLeaderMmsi, seq, now_ns, 0.0, 0.0, 0.0))));
    }
    ais::OwnShipState own;
    own.position = still_report(frame, kVesselMmsi, seq, now_ns, 0.0, -3.0, 0.0);
    own.linear_velocity_valid = true;
    own.yaw_rate_valid = true;
    EXPECT_TRUE(own_out.write(dds::to_dds(own)));
    ++seq;
  };
  // Publishes (leader per `leader_on`) until a status satisfies pred or the wall deadline
  // passes; returns that status.
  const auto until_status = [&](bool leader_on, std::chrono::milliseconds within,
                                const std::function<bool(const ais::CoordinationStatus&)>& pred)
      -> std::optional<ais::CoordinationStatus> {
    const auto until = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < until) {
      const auto next = std::chrono::steady_clock::now() + 100ms;
      tick(leader_on);
      while (auto st = statuses.try_take()) {
        const ais::CoordinationStatus plain = dds::to_plain(*st);
        if (pred(plain)) return plain;
      }
      std::this_thread::sleep_until(next);
    }
    return std::nullopt;
  };
  using M = ais::CoordinationMode;

  // 1. Coordinating on fresh reports.
  const std::optional<ais::CoordinationStatus> steady =
      until_status(true, 10s, [](const ais::CoordinationStatus& st) {
        return st.mode == M::kCoordinating && st.reports_received >= 10;
      });
  ASSERT_TRUE(steady.has_value()) << "never coordinating\n" << follower.stderr_text();
  EXPECT_TRUE(steady->leader_alive);
  EXPECT_LT(steady->report_age_s, 0.5);

  // 2. The leader stops publishing (its writer stays alive): deadline missed, COASTING while
  //    the report is younger than --coast-after-s.
  const std::optional<ais::CoordinationStatus> coasting = until_status(
      false, 5s, [](const ais::CoordinationStatus& st) { return st.mode == M::kPredicting; });
  ASSERT_TRUE(coasting.has_value()) << "never coasting\n" << follower.stderr_text();
  EXPECT_LT(coasting->report_age_s, 1.0) << "coasted only on the report age";
  EXPECT_GT(coasting->reports_deadline_missed, steady->reports_deadline_missed);
  EXPECT_TRUE(coasting->leader_alive);
  EXPECT_TRUE(ais::validate(*coasting).ok()) << ais::validate(*coasting).error().message();
  // The misses keep growing while the leader is silent.
  const std::optional<ais::CoordinationStatus> more =
      until_status(false, 3s, [&](const ais::CoordinationStatus& st) {
        return st.reports_deadline_missed > coasting->reports_deadline_missed;
      });
  ASSERT_TRUE(more.has_value()) << follower.stderr_text();
  EXPECT_EQ(more->mode, M::kPredicting);

  // 3. Reports again: COORDINATING on the next fresh report.
  const std::optional<ais::CoordinationStatus> back = until_status(
      true, 5s, [](const ais::CoordinationStatus& st) { return st.mode == M::kCoordinating; });
  ASSERT_TRUE(back.has_value()) << "never coordinating again\n" << follower.stderr_text();

  // 4. The leader's writer goes away: not alive, COASTING before the report age reaches 1 s.
  leader_out.reset();
  const std::optional<ais::CoordinationStatus> gone =
      until_status(false, 5s, [](const ais::CoordinationStatus& st) { return !st.leader_alive; });
  ASSERT_TRUE(gone.has_value()) << "leader_alive never false\n" << follower.stderr_text();
  EXPECT_EQ(gone->mode, M::kPredicting);

  follower.signal(SIGTERM);
  const std::optional<int> code = follower.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM\n" << follower.stderr_text();
  EXPECT_EQ(*code, 0) << follower.stderr_text();
  const std::string err = follower.stderr_text();
  EXPECT_NE(err.find("mode from=coordinating to=coasting"), std::string::npos) << err;
  EXPECT_NE(err.find("reason=\"deadline_missed report_age_s=0."), std::string::npos) << err;
  EXPECT_NE(err.find("mode from=coasting to=coordinating"), std::string::npos) << err;
  // Deleting the writer unmatches it at once (alive_writers 0); a deadline could not have
  // fired yet (0.2 s wall), so a status that young says the liveliness did it.
  if (gone->report_age_s < 0.2) {
    EXPECT_NE(err.find("reason=\"liveliness_lost report_age_s=0."), std::string::npos) << err;
  }
  std::cout << "coasting report_age_s=" << coasting->report_age_s
            << " reports_deadline_missed=" << coasting->reports_deadline_missed
            << " gone report_age_s=" << gone->report_age_s << '\n';
}

TEST(FollowerProcess, BadScenarioFieldExitsOneNamingIt) {
  const fs::path dir = scratch("bad_config");
  std::string text = config::builtin_scenario_text("t5.1");
  const std::string good = "distance_m: 1";
  const auto at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, good.size(), "distance_m: -1");
  const fs::path file = dir / "bad_follower.pbtxt";
  std::ofstream(file) << text;

  testing::Process follower(
      follower_args({"--config", file.string(), "--domain", std::to_string(test_domain()),
                     "--profiles", ALONGSIDE_PROFILES_FILE}),
      dir / "out");
  const std::optional<int> code = follower.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string err = follower.stderr_text();
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find("reference.distance_m"), std::string::npos) << err;
}

TEST(FollowerProcess, HelpListsEveryOption) {
  testing::Process follower(follower_args({"--help"}), scratch("help"));
  const std::optional<int> code = follower.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  const std::string out = follower.stdout_text();
  for (const char* option : {"--config",
                             "--set",
                             "--domain",
                             "--profiles",
                             "--time-scale",
                             "--epoch-unix-ns",
                             "--command-valid-wall-ms",
                             "--report-grace-ms",
                             "--between-samples",
                             "--coast-after-s",
                             "--safe-after-s",
                             "--safe-policy",
                             "--slow-down-s",
                             "--break-away-distance-m",
                             "--rejoin-ramp-s",
                             "--rejoin-error-m",
                             "--rejoin-hold-s",
                             "--future-tolerance-s",
                             "--leader-max-speed-mps",
                             "--leader-max-accel-mps2",
                             "--position-tolerance-m",
                             "--reanchor-after",
                             "--rate-hz",
                             "--leader-mmsi",
                             "--vessel-mmsi",
                             "--origin-lat-deg",
                             "--origin-lon-deg",
                             "--status-rate-hz",
                             "--duration-s",
                             "--log-level",
                             "--start-standby",
                             "--switch-ramp-s",
                             "--switch-config",
                             "--pairs",
                             "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

// ---- operator commands with the real vessel in the loop --------------------------------------

/// The real alongside-vessel next to the follower in the build tree (ALONGSIDE_VESSEL_BIN when
/// the build defines it).
std::string vessel_bin() {
#ifdef ALONGSIDE_VESSEL_BIN
  return ALONGSIDE_VESSEL_BIN;
#else
  return (fs::path(ALONGSIDE_FOLLOWER_BIN).parent_path().parent_path() / "vessel" /
          "alongside-vessel")
      .string();
#endif
}

/// A moving ship's report: NED [n, e], heading psi, speed over ground along psi.
ais::PositionReport moving_report(const ais::LocalNedFrame& frame, std::uint32_t mmsi,
                                  std::uint64_t seq, std::int64_t time_ns, double n, double e,
                                  double psi, double sog_mps) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.sequence_number = seq;
  fix.source_time_ns = time_ns;
  fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
  fix.sog_mps = sog_mps;
  fix.rate_of_turn_radps = 0.0;
  fix.position_accuracy_high = true;
  const ais::GeoPoint p = frame.to_geodetic_2d(Eigen::Vector2d(n, e));
  fix.position = p;
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(p, psi));
  fix.cog_rad = fix.heading_rad;
  fix.utc_second = ais::utc_second_of(time_ns);
  const ais::Result<ais::PositionReport> r = ais::encode(fix);
  if (!r) throw std::runtime_error(r.error().message());
  return r.value();
}

// Thrust steps on the wire are judged over the first control steps from the one that applied the
// command (its t_s from the follower's log): a missing glide or a bumped switch shows there at
// once (a 1 m step of the reference is K_p + M* L2 times 1 m: about 90 N on t5.2's virtual
// vehicle, 1450 N on t5.1's observer-controller; tests/unit/follower). The bound: the vessel's
// sway actuator limit, 1.5 N, above what the wire showed just before (the 0.1 s before the
// command). The wire carries the machine's scheduling: a stall of the processes (tens of ms
// wall on a loaded machine, times the time scale) brings late measurements, which the
// high-gain observers turn into thrust steps of N to tens of N for a few tenths of a second
// (measured up to 60 N at load average 6-16) and centimetres of motion; the steady and
// whole-glide figures printed below are that noise, not the law's. The law's own figures are
// the unit tests' (tests/unit/follower, StationControl).
constexpr double kStepBoundN = 1.5;
constexpr double kStepWindowS = 0.05;  // 5 control steps at 100 Hz

/// The follower and the real vessel on `scenario`, on one scaled clock; this test plays the leader
/// (north at kLeaderSpeed from the origin, reports at 10 Hz scenario) and the operator
/// (StationSetpoint), and hears ThrustCommand, CoordinationStatus and OwnShipState. The vessel,
/// the follower's estimator and the leader start in formation with the vessel `start_distance_m`
/// to port.
class OperatedFleet {
 public:
  /// Slower than the other tests' 10: a whole-machine stall (measured up to 0.3 s wall at load
  /// average 11 on the 2 cores) is 0.6 scenario s here, under --coast-after-s.
  static constexpr double kScale = 2.0;
  static constexpr double kLeaderSpeed = 0.1;  // m/s north

  OperatedFleet(const std::string& name, const std::string& scenario, double start_distance_m,
                const std::vector<std::string>& follower_extra)
      : participant_(options()),
        leader_out_(participant_, "alongside/position_report", "position_report_writer"),
        setpoints_out_(participant_, "alongside/station_setpoint", "station_setpoint_writer"),
        commands_in_(participant_, "alongside/thrust_command", "thrust_command_reader",
                     std::size_t{200000}),
        statuses_in_(participant_, "alongside/coordination_status", "coordination_status_reader",
                     std::size_t{20000}),
        states_in_(participant_, "alongside/own_ship_state", "own_ship_state_reader",
                   std::size_t{50000}),
        frame_(kOrigin),
        args_(scenario, test_domain(), ALONGSIDE_PROFILES_FILE, kScale,
              testing::epoch_ahead_ns(2.0)),
        clock_(kScale, std::chrono::system_clock::time_point(
                           std::chrono::duration_cast<std::chrono::system_clock::duration>(
                               std::chrono::nanoseconds(args_.epoch_unix_ns())))) {
    const std::string e = std::to_string(-start_distance_m);
    const std::string v = std::to_string(kLeaderSpeed);
    const std::vector<std::string> in_formation{
        "--set", "follower.initial_pose.north_m=0",
        "--set", "follower.initial_pose.east_m=" + e,
        "--set", "follower.initial_pose.heading_rad=0",
        "--set", "follower.initial_velocity.surge_m_s=" + v,
        "--set", "coordination.estimator.initial_pose.north_m=0",
        "--set", "coordination.estimator.initial_pose.east_m=" + e,
        "--set", "coordination.estimator.initial_pose.heading_rad=0",
        "--set", "coordination.estimator.initial_velocity_n.x=" + v};
    std::vector<std::string> vessel_extra = in_formation;
    vessel_extra.insert(vessel_extra.end(), {"--command-timeout-s", "1.5"});
    std::vector<std::string> f = in_formation;
    f.insert(f.end(), follower_extra.begin(), follower_extra.end());
    const fs::path dir = scratch(name);
    vessel_.emplace(args_(vessel_bin(), vessel_extra), dir / "vessel");
    follower_.emplace(args_(ALONGSIDE_FOLLOWER_BIN, f), dir / "follower");
    // The leader: its own thread on the 10 Hz scenario grid (the collecting loop below is busy
    // with 500 commands a wall second and must not make it late).
    leader_ = std::jthread([this](std::stop_token stop) {
      std::int64_t k = 0;
      while (!stop.stop_requested()) {
        const std::int64_t t_ns = k * kReportPeriodNs;
        if (!clock_.sleep_until_scenario(t_ns)) return;
        if (stop.stop_requested()) return;
        if (leader_on.load() && match_seen_.load()) {
          const double t = static_cast<double>(t_ns) * 1e-9;
          const Eigen::Vector3d x_m = leader_at(t);
          if (!leader_out_.write(dds::to_dds(moving_report(
                  frame_, kLeaderMmsi, static_cast<std::uint64_t>(k), args_.epoch_unix_ns() + t_ns,
                  x_m.x(), x_m.y(), x_m.z(), kLeaderSpeed)))) {
            write_failed_.fetch_add(1);
          }
        }
        // A late start (the epoch passed while the endpoints matched) joins the grid at now.
        k = std::max(k + 1, clock_.now_ns() / kReportPeriodNs + 1);
      }
    });
  }
  ~OperatedFleet() {
    leader_.request_stop();
    clock_.stop();
  }
  OperatedFleet(const OperatedFleet&) = delete;
  OperatedFleet& operator=(const OperatedFleet&) = delete;

  /// Whether both processes and every endpoint are up; call first (ASSERT on it).
  bool ready() {
    const bool up = fs::exists(vessel_bin()) && leader_out_.wait_for_match(20s) &&
                    commands_in_.wait_for_match(20s) && statuses_in_.wait_for_match(20s) &&
                    states_in_.wait_for_match(20s) && setpoints_out_.wait_for_match(20s);
    match_seen_.store(up);
    return up;
  }

  /// The leader's pose at scenario time t_s.
  static Eigen::Vector3d leader_at(double t_s) { return {kLeaderSpeed * t_s, 0.0, 0.0}; }
  double scenario_s(std::int64_t unix_ns) const {
    return static_cast<double>(unix_ns - args_.epoch_unix_ns()) * 1e-9;
  }

  /// Collects everything until a status satisfies `pred` or `within` (wall) passes (the leader
  /// publishes meanwhile, while `leader_on`); returns that status.
  std::optional<ais::CoordinationStatus> until(
      std::chrono::milliseconds within,
      const std::function<bool(const ais::CoordinationStatus&)>& pred) {
    const auto end = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < end) {
      const auto next = std::chrono::steady_clock::now() + 10ms;
      EXPECT_EQ(write_failed_.load(), 0U) << "the test's leader could not write a report";
      while (auto c = commands_in_.try_take()) commands.push_back(dds::to_plain(*c));
      while (auto st = states_in_.try_take()) {
        const ais::OwnShipState plain = dds::to_plain(*st);
        const ais::Result<ais::OwnShipFix> fix = ais::decode(plain);
        if (fix && fix.value().position.position) {
          const Eigen::Vector2d p = frame_.to_ned_2d(*fix.value().position.position);
          const double ts = scenario_s(plain.position.source_time_ns);
          distances.emplace_back(ts, (p - leader_at(ts).head<2>()).norm());
        }
      }
      std::optional<ais::CoordinationStatus> hit;
      while (auto st = statuses_in_.try_take()) {
        const ais::CoordinationStatus plain = dds::to_plain(*st);
        statuses.push_back(plain);
        if (!hit && pred(plain)) hit = plain;
      }
      if (hit) return hit;
      std::this_thread::sleep_until(next);
    }
    return std::nullopt;
  }
  /// Plays on until the statuses reach scenario time t_s.
  std::optional<ais::CoordinationStatus> until_time(double t_s) {
    return until(
        std::chrono::milliseconds(static_cast<int>(2000 + 2000 * (t_s - now_s()) / kScale)),
        [&](const ais::CoordinationStatus& st) { return scenario_s(st.source_time_ns) >= t_s; });
  }
  double now_s() const { return scenario_s(clock_.now_unix_ns()); }

  /// Sends an operator command; returns its scenario time.
  double send(ais::StationAction action, double d = 0.0, double gamma = 0.0,
              ais::Scheme scheme = ais::Scheme::kUnspecified,
              ais::Feedback feedback = ais::Feedback::kUnspecified) {
    ais::StationSetpoint sp;
    sp.vessel_mmsi = kVesselMmsi;
    sp.leader_mmsi = kLeaderMmsi;
    sp.sequence_number = ++setpoint_seq_;
    sp.source_time_ns = clock_.now_unix_ns();
    sp.distance_m = d;
    sp.bearing_rad = gamma;
    sp.scheme = scheme;
    sp.feedback = feedback;
    sp.action = action;
    EXPECT_TRUE(ais::validate(sp).ok()) << ais::validate(sp).error().message();
    EXPECT_TRUE(setpoints_out_.write(dds::to_dds(sp)));
    return scenario_s(sp.source_time_ns);
  }

  /// Largest |tau_k - tau_(k-1)| (any axis, consecutive sequence numbers) with source time in
  /// [from_s, to_s).
  double max_thrust_step(double from_s, double to_s) const {
    std::map<std::uint64_t, const ais::ThrustCommand*> by_seq;
    for (const ais::ThrustCommand& c : commands) by_seq[c.sequence_number] = &c;
    double m = 0.0;
    const ais::ThrustCommand* prev = nullptr;
    for (const auto& [seq, c] : by_seq) {
      const double t = scenario_s(c->source_time_ns);
      if (prev && prev->sequence_number + 1 == seq && t >= from_s && t < to_s) {
        const double step = std::max({std::abs(c->force_x_n - prev->force_x_n),
                                      std::abs(c->force_y_n - prev->force_y_n),
                                      std::abs(c->moment_z_nm - prev->moment_z_nm)});
        m = std::max(m, step);
      }
      prev = c;
    }
    return m;
  }
  /// The thrust steps of the control step at t_s and the ones after it in kStepWindowS, less
  /// three times those of the 0.1 s before (what the wire was doing anyway), at least 0.
  double step_at(double t_s) const {
    const double at = max_thrust_step(t_s - 0.005, t_s + kStepWindowS);
    const double before = max_thrust_step(t_s - 0.105, t_s - 0.005);
    return std::max(0.0, at - 3.0 * before);
  }
  /// Largest per-axis range of the thrust over [from_s, to_s).
  double thrust_spread(double from_s, double to_s) const {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const ais::ThrustCommand& c : commands) {
      const double t = scenario_s(c.source_time_ns);
      if (t < from_s || t >= to_s) continue;
      const Eigen::Vector3d tau(c.force_x_n, c.force_y_n, c.moment_z_nm);
      lo = lo.cwiseMin(tau);
      hi = hi.cwiseMax(tau);
    }
    return (hi - lo).maxCoeff();
  }
  /// Largest |error| of the statuses with source time in [from_s, to_s).
  double max_error(double from_s, double to_s) const {
    double m = 0.0;
    for (const ais::CoordinationStatus& st : statuses) {
      const double t = scenario_s(st.source_time_ns);
      if (t >= from_s && t < to_s) m = std::max(m, std::hypot(st.along_error_m, st.across_error_m));
    }
    return m;
  }
  /// Largest distance change between consecutive own-ship states with time in [from_s, to_s).
  double max_distance_jump(double from_s, double to_s) const {
    double m = 0.0;
    for (std::size_t i = 1; i < distances.size(); ++i) {
      if (distances[i].first >= from_s && distances[i].first < to_s) {
        m = std::max(m, std::abs(distances[i].second - distances[i - 1].second));
      }
    }
    return m;
  }
  /// Largest |x_hat_m - x_m| (and heading difference) of the valid leader estimates with
  /// source time in [from_s, to_s), COORDINATING on a report under 0.5 s old; the count of
  /// statuses there without one.
  struct EstimateCheck {
    double position_m = 0.0, heading_rad = 0.0;
    int invalid = 0, valid = 0;
  };
  EstimateCheck leader_estimates(double from_s, double to_s) const {
    EstimateCheck c;
    for (const ais::CoordinationStatus& st : statuses) {
      const double t = scenario_s(st.source_time_ns);
      if (t < from_s || t >= to_s) continue;
      // Judged where the estimator has the leader (a stall of the test's machine coasts it).
      if (st.mode != ais::CoordinationMode::kCoordinating || st.report_age_s > 0.5) continue;
      if (!st.leader_estimate_valid) {
        ++c.invalid;
        continue;
      }
      ++c.valid;
      const ais::GeoPoint p{st.leader_estimate_latitude_deg, st.leader_estimate_longitude_deg};
      const Eigen::Vector2d n = frame_.to_ned_2d(p);
      c.position_m = std::max(c.position_m, (n - leader_at(t).head<2>()).norm());
      c.heading_rad = std::max(
          c.heading_rad,
          std::abs(model::wrap_to_pi(frame_.heading_in_frame(p, st.leader_estimate_heading_rad))));
    }
    return c;
  }

  /// SIGTERM to both; both must exit 0. @return the follower's stderr.
  std::string stop() {
    follower_->signal(SIGTERM);
    vessel_->signal(SIGTERM);
    const std::optional<int> f = follower_->wait(20s);
    const std::optional<int> v = vessel_->wait(20s);
    EXPECT_EQ(f, std::optional<int>(0)) << follower_->stderr_text();
    EXPECT_EQ(v, std::optional<int>(0)) << vessel_->stderr_text();
    return follower_->stderr_text();
  }
  std::string follower_log() const { return follower_->stderr_text(); }
  /// The scenario time the follower logged for setpoint `seq` ("setpoint applied
  /// sequence_number=seq ... t_s=X"), or none.
  std::optional<double> applied_at_s(std::uint64_t seq) const {
    const std::string log = follower_log();
    const std::size_t at =
        log.find("setpoint applied sequence_number=" + std::to_string(seq) + " ");
    if (at == std::string::npos) return std::nullopt;
    const std::size_t t = log.find(" t_s=", at);
    if (t == std::string::npos) return std::nullopt;
    return std::stod(log.substr(t + 5));
  }

  std::vector<ais::ThrustCommand> commands;
  std::vector<ais::CoordinationStatus> statuses;
  std::vector<std::pair<double, double>> distances;  ///< (t_s, |vessel - leader|) of own states
  std::atomic<bool> leader_on{true};

 private:
  static dds::ParticipantOptions options() {
    dds::ParticipantOptions o;
    o.domain_id = test_domain();
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.insecure = true;  // the processes run insecure too (ALONGSIDE_INSECURE=1)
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
  std::optional<testing::Process> vessel_, follower_;
  std::uint64_t setpoint_seq_ = 0;
  static constexpr std::int64_t kReportPeriodNs = 100'000'000;  // 10 Hz scenario
  std::atomic<bool> match_seen_{false};
  std::atomic<std::uint64_t> write_failed_{0};
  std::jthread leader_;  // last: stopped and joined first
};

double error_of(const ais::CoordinationStatus& st) {
  return std::hypot(st.along_error_m, st.across_error_m);
}

// An operator's station change glides (dynamic synchronization): the measured error against
// the new station starts at the 1 m of the change and shrinks smoothly, the vessel's distance
// from the leader moves without a jump, and the thrust has no step. A scheme switch (virtual
// vehicle -> observer-controller, t5.2's gains suit both) changes the status's scheme without a
// thrust step and keeps the vessel on its station. A scheme field naming another scheme and a
// feedback change are refused and counted. The status carries the follower's leader estimate.
TEST(FollowerProcess, OperatorStationChangeGlidesAndSchemeSwitchIsBumpless) {
  OperatedFleet fleet("operator_station", "t5.2", 1.0, {});
  ASSERT_TRUE(fleet.ready()) << "vessel " << vessel_bin() << "\n" << fleet.follower_log();
  using M = ais::CoordinationMode;
  using A = ais::StationAction;

  // 1. In formation.
  const auto settled = fleet.until(40s, [&](const ais::CoordinationStatus& st) {
    return st.mode == M::kCoordinating && fleet.scenario_s(st.source_time_ns) > 10.0 &&
           error_of(st) < 0.03;
  });
  ASSERT_TRUE(settled.has_value()) << fleet.follower_log();
  EXPECT_EQ(settled->scheme, ais::Scheme::kVirtualVehicle);
  const double t0 = fleet.scenario_s(settled->source_time_ns);
  ASSERT_TRUE(fleet.until_time(t0 + 10.0));

  // 2. Station 1 m -> 2 m to port.
  fleet.send(A::kSetStation, 2.0, -kPi / 2);
  const auto moved = fleet.until(20s, [](const ais::CoordinationStatus& st) {
    return st.setpoints_applied == 1 && st.reference_distance_m == 2.0;
  });
  ASSERT_TRUE(moved.has_value()) << fleet.follower_log();
  // The vessel sits 1 m to starboard of its new station (the leader heads north).
  EXPECT_NEAR(moved->across_error_m, 1.0, 0.05);
  const auto arrived = fleet.until(60s, [](const ais::CoordinationStatus& st) {
    return st.reference_distance_m == 2.0 && error_of(st) < 0.03;
  });
  ASSERT_TRUE(arrived.has_value()) << fleet.follower_log();
  const double t_arrived = fleet.scenario_s(arrived->source_time_ns);
  ASSERT_TRUE(fleet.until_time(t_arrived + 5.0));
  const std::optional<double> t_change = fleet.applied_at_s(1);
  ASSERT_TRUE(t_change.has_value()) << fleet.follower_log();
  // Smooth: status to status (0.2 scenario s apart) the across error changes by centimetres
  // (the glide's top speed is under 0.1 m/s), never overshooting the station by more than
  // (4.80)'s few per cent; the vessel's own states (50 Hz) move by millimetres.
  double max_status_jump = 0.0, min_across = 1.0;
  for (std::size_t i = 1; i < fleet.statuses.size(); ++i) {
    const ais::CoordinationStatus& a = fleet.statuses[i - 1];
    const ais::CoordinationStatus& b = fleet.statuses[i];
    if (a.reference_distance_m != 2.0 || b.sequence_number != a.sequence_number + 1) continue;
    max_status_jump = std::max(max_status_jump, std::abs(b.across_error_m - a.across_error_m));
    min_across = std::min(min_across, b.across_error_m);
  }
  const double change_step = fleet.step_at(*t_change);
  const double glide_step = fleet.max_thrust_step(*t_change - 0.005, t_arrived);
  const double steady_step = fleet.max_thrust_step(t0, t0 + 10.0);
  const double steady_spread = fleet.thrust_spread(t0, t0 + 10.0);
  const double distance_jump = fleet.max_distance_jump(*t_change - 1.0, t_arrived);
  EXPECT_LT(max_status_jump, 0.1);
  EXPECT_GT(min_across, -0.1);
  EXPECT_LT(change_step, kStepBoundN) << "thrust step at the station change\n"
                                      << fleet.follower_log();
  ASSERT_FALSE(fleet.distances.empty());
  EXPECT_NEAR(fleet.distances.back().second, 2.0, 0.08);

  // 3. Switch to the observer-controller (the same gains).
  fleet.send(A::kSwitchScheme, 0.0, 0.0, ais::Scheme::kObserverController);
  const auto switched = fleet.until(20s, [](const ais::CoordinationStatus& st) {
    return st.scheme == ais::Scheme::kObserverController && st.setpoints_applied == 2;
  });
  ASSERT_TRUE(switched.has_value()) << fleet.follower_log();
  EXPECT_EQ(switched->feedback, ais::Feedback::kState);
  const std::optional<double> t_switch = fleet.applied_at_s(2);
  ASSERT_TRUE(t_switch.has_value()) << fleet.follower_log();
  ASSERT_TRUE(fleet.until_time(*t_switch + 20.0));
  const double switch_step = fleet.step_at(*t_switch);
  const double switch_error = fleet.max_error(*t_switch, *t_switch + 20.0);
  const double fade_error = fleet.max_error(*t_switch, *t_switch + 5.0);
  EXPECT_LT(switch_step, kStepBoundN) << "thrust step at the switch";
  EXPECT_LT(switch_error, 0.1) << "off station after the switch\n" << fleet.follower_log();

  // 4. Refused: a station naming the virtual vehicle (the observer-controller runs), and a
  //    feedback change; neither changes anything.
  fleet.send(A::kSetStation, 3.0, -kPi / 2, ais::Scheme::kVirtualVehicle);
  ASSERT_TRUE(fleet.until(10s, [](const ais::CoordinationStatus& st) {
    return st.setpoints_refused == 1;
  })) << fleet.follower_log();
  fleet.send(A::kSwitchScheme, 0.0, 0.0, ais::Scheme::kVirtualVehicle, ais::Feedback::kOutput);
  const auto refused =
      fleet.until(10s, [](const ais::CoordinationStatus& st) { return st.setpoints_refused == 2; });
  ASSERT_TRUE(refused.has_value()) << fleet.follower_log();
  EXPECT_EQ(refused->scheme, ais::Scheme::kObserverController);
  EXPECT_EQ(refused->reference_distance_m, 2.0);
  EXPECT_EQ(refused->setpoints_applied, 2U);
  EXPECT_FALSE(refused->broken_away);
  EXPECT_TRUE(ais::validate(*refused).ok()) << ais::validate(*refused).error().message();

  // 5. The leader estimate: valid in every status from formation on, on the leader's pose.
  const OperatedFleet::EstimateCheck est = fleet.leader_estimates(t0, fleet.now_s());
  EXPECT_EQ(est.invalid, 0);
  EXPECT_GT(est.valid, 100);
  EXPECT_LT(est.position_m, 0.15) << fleet.follower_log();
  EXPECT_LT(est.heading_rad, 0.05);

  const std::string log = fleet.stop();
  EXPECT_NE(log.find("setpoint applied sequence_number=1 action=set_station"), std::string::npos)
      << log;
  EXPECT_NE(log.find("scheme switched from=virtual_vehicle to=observer_controller"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("setpoint refused sequence_number=3 action=set_station"), std::string::npos)
      << log;
  EXPECT_NE(log.find("setpoint refused sequence_number=4 action=switch_scheme"), std::string::npos)
      << log;
  std::cout << "station change: thrust step at it " << change_step << " N, over the glide "
            << glide_step << " N (steady window: max step " << steady_step << " N, spread "
            << steady_spread << " N), status across-error step <= " << max_status_jump
            << " m, own-state distance step <= " << distance_jump
            << " m; switch: thrust step at it " << switch_step << " N, max |e| over the cross-fade "
            << fade_error << " m, in the 20 s after " << switch_error
            << " m; leader estimate off by <= " << est.position_m << " m, " << est.heading_rad
            << " rad\n";
}

// --start-standby: the follower waits broken away at the break-away station (3 d = 3 m) until an
// operator's approach; it then glides in to its 1 m station; an operator's break-away glides it
// out again while the mode stays COORDINATING. An approach with nothing kept, and one while
// SAFE (the leader silent past --safe-after-s), are refused and counted. t5.1: the
// observer-controller.
TEST(FollowerProcess, StandbyWaitsForTheApproachAndBreakAwayGlidesOut) {
  OperatedFleet fleet("operator_standby", "t5.1", 3.0, {"--start-standby", "--safe-after-s", "3"});
  ASSERT_TRUE(fleet.ready()) << "vessel " << vessel_bin() << "\n" << fleet.follower_log();
  using M = ais::CoordinationMode;
  using A = ais::StationAction;

  // 1. Standby: broken away at 3 m, and it stays there.
  const auto standing = fleet.until(40s, [&](const ais::CoordinationStatus& st) {
    return st.mode == M::kCoordinating && fleet.scenario_s(st.source_time_ns) > 10.0 &&
           error_of(st) < 0.03;
  });
  ASSERT_TRUE(standing.has_value()) << fleet.follower_log();
  EXPECT_TRUE(standing->broken_away);
  EXPECT_EQ(standing->reference_distance_m, 3.0);
  const double t0 = fleet.scenario_s(standing->source_time_ns);
  ASSERT_TRUE(fleet.until_time(t0 + 20.0));
  int standby_statuses = 0;
  for (const ais::CoordinationStatus& st : fleet.statuses) {
    if (fleet.scenario_s(st.source_time_ns) < t0) continue;
    ++standby_statuses;
    EXPECT_TRUE(st.broken_away);
    EXPECT_EQ(st.reference_distance_m, 3.0);
  }
  EXPECT_GT(standby_statuses, 50);
  ASSERT_FALSE(fleet.distances.empty());
  EXPECT_NEAR(fleet.distances.back().second, 3.0, 0.08);

  // 2. Approach: in to the kept 1 m station.
  fleet.send(A::kApproach);
  const auto approaching = fleet.until(20s, [](const ais::CoordinationStatus& st) {
    return !st.broken_away && st.reference_distance_m == 1.0;
  });
  ASSERT_TRUE(approaching.has_value()) << fleet.follower_log();
  EXPECT_EQ(approaching->setpoints_applied, 1U);
  const auto in = fleet.until(60s, [](const ais::CoordinationStatus& st) {
    return st.reference_distance_m == 1.0 && error_of(st) < 0.03;
  });
  ASSERT_TRUE(in.has_value()) << fleet.follower_log();
  const double t_alongside = fleet.scenario_s(in->source_time_ns);
  ASSERT_TRUE(fleet.until_time(t_alongside + 5.0));
  EXPECT_NEAR(fleet.distances.back().second, 1.0, 0.08);
  const std::optional<double> t_in = fleet.applied_at_s(1);
  ASSERT_TRUE(t_in.has_value()) << fleet.follower_log();
  const double in_step = fleet.step_at(*t_in);

  // 3. An approach with nothing kept and no station: refused.
  fleet.send(A::kApproach);
  ASSERT_TRUE(fleet.until(10s, [](const ais::CoordinationStatus& st) {
    return st.setpoints_refused == 1;
  })) << fleet.follower_log();

  // 4. Break away: out to 3 m, the mode unchanged.
  fleet.send(A::kBreakAway);
  const auto away = fleet.until(20s, [](const ais::CoordinationStatus& st) {
    return st.broken_away && st.reference_distance_m == 3.0;
  });
  ASSERT_TRUE(away.has_value()) << fleet.follower_log();
  EXPECT_EQ(away->mode, M::kCoordinating);
  const auto out = fleet.until(60s, [](const ais::CoordinationStatus& st) {
    return st.reference_distance_m == 3.0 && error_of(st) < 0.03;
  });
  ASSERT_TRUE(out.has_value()) << fleet.follower_log();
  EXPECT_EQ(out->mode, M::kCoordinating);
  const double t_out_done = fleet.scenario_s(out->source_time_ns);
  ASSERT_TRUE(fleet.until_time(t_out_done + 2.0));
  EXPECT_NEAR(fleet.distances.back().second, 3.0, 0.08);
  const std::optional<double> t_out = fleet.applied_at_s(3);
  ASSERT_TRUE(t_out.has_value()) << fleet.follower_log();
  const double out_step = fleet.step_at(*t_out);
  const double distance_jump = fleet.max_distance_jump(*t_in - 1.0, t_out_done);

  // 5. The leader falls silent: SAFE; an approach then is refused, the break-away held.
  fleet.leader_on.store(false);
  const auto safe =
      fleet.until(20s, [](const ais::CoordinationStatus& st) { return st.mode == M::kSafe; });
  ASSERT_TRUE(safe.has_value()) << fleet.follower_log();
  fleet.send(A::kApproach);
  const auto refused =
      fleet.until(10s, [](const ais::CoordinationStatus& st) { return st.setpoints_refused == 2; });
  ASSERT_TRUE(refused.has_value()) << fleet.follower_log();
  EXPECT_TRUE(refused->broken_away);
  EXPECT_EQ(refused->reference_distance_m, 3.0);
  EXPECT_EQ(refused->setpoints_applied, 2U);

  EXPECT_LT(in_step, kStepBoundN) << "thrust step on the approach";
  EXPECT_LT(out_step, kStepBoundN) << "thrust step on the break-away";
  const std::string log = fleet.stop();
  EXPECT_NE(log.find("start_standby=true"), std::string::npos) << log;
  EXPECT_NE(log.find("setpoint refused sequence_number=2 action=approach"), std::string::npos)
      << log;
  EXPECT_NE(log.find("reason=\"approach refused in SAFE"), std::string::npos) << log;
  std::cout << "standby at 3 m; approach: thrust step at it " << in_step
            << " N; break-away: thrust step at it " << out_step
            << " N; own-state distance step <= " << distance_jump << " m\n";
}

}  // namespace
}  // namespace alongside
