// alongside-follower as the fleet runs it: the real process on a test-unique DDS domain; this
// test plays the leader and the supply vessel with real DDS writers and listens to the
// follower's ThrustCommand and CoordinationStatus with real readers. Every wait has a
// deadline; nothing sleeps and hopes (the only sleeps pace the test's own publishers).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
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
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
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

// The follower's documented defaults (services/follower/main.cc).
constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};
constexpr double kTimeScale = 10.0;
constexpr std::int64_t kControlPeriodNs = 10'000'000;  // t5.1: control_rate_hz 100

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
  dds::Participant participant(options);
  PositionWriter leader_out(participant, "alongside/position_report", "position_report_writer");
  OwnStateWriter own_out(participant, "alongside/own_ship_state", "own_ship_state_writer");
  CommandReader commands(participant, "alongside/thrust_command", "thrust_command_reader",
                         std::size_t{100000});
  StatusReader statuses(participant, "alongside/coordination_status", "coordination_status_reader",
                        std::size_t{10000});

  const std::int64_t epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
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
                             "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
