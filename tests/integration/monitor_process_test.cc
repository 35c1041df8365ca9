// alongside-monitor as the fleet runs it: the real process on a test-unique DDS domain; this
// test plays the leader, the vessel and two followers with real DDS writers and reads the
// monitor's JSON Lines status stream from a file. Every wait has a deadline and waits for a
// line that matches; nothing sleeps and hopes (the only sleeps pace the test's own publishers).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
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
using json = nlohmann::json;
using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using OwnStateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StatusWriter = dds::Writer<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;

// The monitor's documented defaults (services/monitor/main.cc, services/common/fleet.h).
constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr std::uint32_t kStrangerMmsi = 257'000'099;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};
constexpr double kPi = std::numbers::pi;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "monitor_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A DDS domain no other test process holds while this one runs (tests/common/test_domain.h).
int test_domain() { return testing::test_domain(); }

/// The monitor's command line: an ephemeral console port, so monitors of parallel tests (and a
/// demo on 8080) never collide.
std::vector<std::string> monitor_args(std::vector<std::string> extra) {
  extra.insert(extra.begin(), {ALONGSIDE_MONITOR_BIN, "--http-port", "0"});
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

/// t5.1's station (1 m to port) as the follower reports it.
ais::CoordinationStatus follower_status(std::uint32_t follower_id, std::uint64_t seq,
                                        std::int64_t time_ns) {
  ais::CoordinationStatus s;
  s.vessel_mmsi = kVesselMmsi;
  s.leader_mmsi = kLeaderMmsi;
  s.follower_id = follower_id;
  s.sequence_number = seq;
  s.source_time_ns = time_ns;
  s.mode = ais::CoordinationMode::kCoordinating;
  s.scheme = ais::Scheme::kObserverController;
  s.feedback = ais::Feedback::kState;
  s.reference_distance_m = 1.0;
  s.reference_bearing_rad = -kPi / 2;
  return s;
}

/// Reads the complete lines appended to a file since the last call.
class LineTail {
 public:
  explicit LineTail(fs::path path) : path_(std::move(path)) {}
  std::vector<json> next() {
    std::vector<json> out;
    std::ifstream in(path_);
    if (!in) return out;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // no newline yet: a partial line, read it next time
      offset_ += line.size() + 1;
      out.push_back(json::parse(line));
    }
    return out;
  }

 private:
  fs::path path_;
  std::size_t offset_ = 0;
};

bool has_alarm(const json& line, const std::string& kind) {
  for (const json& a : line["alarms"]) {
    if (a["kind"] == kind) return true;
  }
  return false;
}

/// The test's fleet: a still leader at the origin heading north, the vessel at [n, e] heading
/// north, CoordinationStatus from two follower ids every tenth step.
class FakeFleet {
 public:
  explicit FakeFleet(int domain) : participant_(options(domain)) {}

  bool wait_for_monitor() {
    return leader_out_.wait_for_match(20s) && own_out_.wait_for_match(20s) &&
           status_out_.wait_for_match(20s);
  }

  /// One 10 Hz scenario step at time scale 10.
  void step(std::int64_t now_ns, double vessel_n, double vessel_e) {
    ASSERT_TRUE(
        leader_out_.write(dds::to_dds(still_report(frame_, kLeaderMmsi, seq_, now_ns, 0, 0, 0))));
    ais::OwnShipState own;
    own.position = still_report(frame_, kVesselMmsi, seq_, now_ns, vessel_n, vessel_e, 0.0);
    ASSERT_TRUE(own_out_.write(dds::to_dds(own)));
    if (seq_ % 10 == 0) {
      ASSERT_TRUE(status_out_.write(dds::to_dds(follower_status(1001, status_seq_, now_ns))));
      ASSERT_TRUE(status_out_.write(dds::to_dds(follower_status(1002, status_seq_, now_ns))));
      ++status_seq_;
    }
    ++seq_;
  }

  /// A malformed leader report (latitude 95, not the 91 sentinel) with the next sequence
  /// number, which the next valid report reuses (so no loss is counted).
  void send_invalid(std::int64_t now_ns) {
    ais::PositionReport bad = still_report(frame_, kLeaderMmsi, seq_, now_ns, 0, 0, 0);
    bad.latitude_deg = 95.0;
    ASSERT_TRUE(leader_out_.write(dds::to_dds(bad)));
  }

  /// The stranger's AIS PositionReport (traffic for the fleet list, issue 6) and an
  /// OwnShipState it has no business sending (unexpected).
  void send_stranger(std::int64_t now_ns) {
    ASSERT_TRUE(
        leader_out_.write(dds::to_dds(still_report(frame_, kStrangerMmsi, 0, now_ns, 50, 50, 0))));
    ais::OwnShipState own;
    own.position = still_report(frame_, kStrangerMmsi, 0, now_ns, 50, 50, 0);
    ASSERT_TRUE(own_out_.write(dds::to_dds(own)));
  }

 private:
  static dds::ParticipantOptions options(int domain) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.insecure = true;  // the monitor runs insecure too (ALONGSIDE_INSECURE=1)
    return o;
  }
  const ais::LocalNedFrame frame_{kOrigin};
  dds::Participant participant_;
  PositionWriter leader_out_{participant_, "alongside/position_report", "position_report_writer"};
  OwnStateWriter own_out_{participant_, "alongside/own_ship_state", "own_ship_state_writer"};
  StatusWriter status_out_{participant_, "alongside/coordination_status",
                           "coordination_status_writer"};
  std::uint64_t seq_ = 0, status_seq_ = 0;
};

TEST(MonitorProcess, CountsAlarmsFormationAndFinalLineOnSigterm) {
  const fs::path dir = scratch("run");
  const fs::path stream = dir / "status.jsonl";
  FakeFleet fleet(test_domain());
  const std::int64_t epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count();
  dds::ScaledClock clock(10.0, std::chrono::system_clock::time_point(
                                   std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                       std::chrono::nanoseconds(epoch_ns))));
  testing::Process monitor(
      monitor_args({"--config", "t5.1", "--time-scale", "10", "--epoch-unix-ns",
                    std::to_string(epoch_ns), "--domain", std::to_string(test_domain()),
                    "--profiles", ALONGSIDE_PROFILES_FILE, "--status-out", stream.string(),
                    "--status-period-s", "0.5", "--display", "off",
                    // The separation alarm's threshold comes from the scenario by default.
                    "--set", "reference.min_separation_m=0.5"}),
      dir / "out");
  ASSERT_TRUE(fleet.wait_for_monitor()) << monitor.stderr_text();
  LineTail tail(stream);
  std::vector<json> seen;

  // Publishes at 10 Hz scenario (every 10 ms wall) with the vessel at [n, e] until a status
  // line satisfies `done` or the deadline passes. @return that line.
  const auto run_until = [&](double n, double e, const std::function<bool(const json&)>& done,
                             std::chrono::seconds deadline,
                             const std::function<void(int)>& extra = {}) -> std::optional<json> {
    const auto until = std::chrono::steady_clock::now() + deadline;
    for (int i = 0; std::chrono::steady_clock::now() < until; ++i) {
      const auto next = std::chrono::steady_clock::now() + 10ms;
      fleet.step(clock.now_unix_ns(), n, e);
      if (extra) extra(i);
      for (json& line : tail.next()) {
        seen.push_back(line);
        if (line["type"] == "status" && done(line)) return line;
      }
      std::this_thread::sleep_until(next);
    }
    return std::nullopt;
  };

  // Phase 1: the vessel exactly on its station, 1 m abeam to port: error ~ 0.
  const std::optional<json> on_station = run_until(
      0.0, -1.0,
      [](const json& l) {
        return !l["formation"].is_null() && !l["follower"].is_null() &&
               l["formation_stats"]["samples"].get<int>() > 5;
      },
      10s);
  ASSERT_TRUE(on_station) << "no status line with a formation\n" << monitor.stderr_text();
  EXPECT_NEAR((*on_station)["formation"]["position_error_m"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR((*on_station)["formation"]["along_m"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR((*on_station)["formation"]["across_m"].get<double>(), 0.0, 1e-3);

  // Phase 2: 0.1 m ahead of the station; one malformed report, and a stranger's AIS report
  // (traffic, not an error) and own-ship state (unexpected).
  const auto shifted = [](const json& l) {
    return !l["formation"].is_null() &&
           std::abs(l["formation"]["along_m"].get<double>() - 0.1) < 1e-3 &&
           l["topics"]["position_report"]["rejected"] == 1 &&
           l["topics"]["position_report"]["traffic"] == 1 &&
           l["topics"]["own_ship_state"]["unexpected_mmsi"] == 1 &&
           has_alarm(l, "second_follower") && has_alarm(l, "unexpected_mmsi");
  };
  const std::optional<json> got = run_until(0.1, -1.0, shifted, 10s, [&](int i) {
    if (i == 5) fleet.send_invalid(clock.now_unix_ns());
    if (i == 6) fleet.send_stranger(clock.now_unix_ns());
  });
  ASSERT_TRUE(got) << "no status line with the rejections, alarms and 0.1 m along\nlast: "
                   << (seen.empty() ? std::string("none") : seen.back().dump()) << "\n"
                   << monitor.stderr_text();
  const json& l = *got;
  EXPECT_NEAR(l["formation"]["across_m"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR(l["formation"]["heading_rad"].get<double>(), 0.0, 1e-6);
  EXPECT_EQ(l["rejected_total"], 2);  // the malformed report and the stranger's own-ship state
  EXPECT_EQ(l["topics"]["position_report"]["unexpected_mmsi"], 0);
  EXPECT_GT(l["topics"]["position_report"]["accepted"].get<int>(), 10);
  EXPECT_GT(l["topics"]["own_ship_state"]["accepted"].get<int>(), 10);
  EXPECT_GT(l["topics"]["coordination_status"]["accepted"].get<int>(), 2);
  EXPECT_EQ(l["topics"]["coordination_status"]["rejected"], 0);
  EXPECT_NEAR(l["topics"]["position_report"]["rate_hz"].get<double>(), 10.0, 5.0);
  EXPECT_EQ(l["leader"]["mmsi"], kLeaderMmsi);
  EXPECT_NEAR(l["vessel"]["north_m"].get<double>(), 0.1, 1e-6);
  EXPECT_EQ(l["vessel"]["stale"], false);
  EXPECT_EQ(l["follower"]["mode"], "coordinating");
  EXPECT_EQ(l["reference"]["distance_m"], 1.0);
  bool detail_names_both = false;
  for (const json& a : l["alarms"]) {
    if (a["kind"] == "second_follower") {
      const std::string d = a["detail"];
      detail_names_both =
          d.find("1001") != std::string::npos && d.find("1002") != std::string::npos;
    }
  }
  EXPECT_TRUE(detail_names_both) << l["alarms"].dump();
  // The monitor's own readers' QoS counts, per topic: the test's writers are alive.
  EXPECT_GE(l["topics"]["position_report"]["alive_writers"].get<int>(), 1);
  EXPECT_GE(l["topics"]["own_ship_state"]["alive_writers"].get<int>(), 1);
  EXPECT_EQ(l["topics"]["station_setpoint"]["alive_writers"], 0);
  for (const char* key : {"dds_lost", "deadline_missed"}) {
    EXPECT_TRUE(l["topics"]["position_report"][key].is_number_unsigned()) << key;
  }
  EXPECT_NEAR(l["formation"]["separation_m"].get<double>(), std::hypot(0.1, 1.0), 1e-3);
  EXPECT_FALSE(has_alarm(l, "separation_low")) << l["alarms"].dump();
  // Status lines on the 0.5 s grid, in order.
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GT(seen[i]["t_s"].get<double>(), seen[i - 1]["t_s"].get<double>());
  }

  // Phase 3: the vessel closes to 0.3 m abeam of the leader's centre, under the scenario's
  // min_separation_m 0.5: separation_low, and the run's minimum.
  const std::optional<json> close = run_until(
      0.0, -0.3, [](const json& x) { return has_alarm(x, "separation_low"); }, 10s);
  ASSERT_TRUE(close) << "no separation_low\nlast: "
                     << (seen.empty() ? std::string("none") : seen.back().dump()) << "\n"
                     << monitor.stderr_text();
  EXPECT_NEAR((*close)["formation"]["separation_m"].get<double>(), 0.3, 1e-3);
  EXPECT_NEAR((*close)["formation_stats"]["min_separation_m"].get<double>(), 0.3, 1e-3);
  EXPECT_GT((*close)["formation_stats"]["min_separation_at_t_s"].get<double>(), 0.0);
  // Back out to 1 m: the alarm clears, the minimum stays.
  const std::optional<json> apart = run_until(
      0.0, -1.0, [](const json& x) { return !has_alarm(x, "separation_low"); }, 10s);
  ASSERT_TRUE(apart) << monitor.stderr_text();
  EXPECT_NEAR((*apart)["formation_stats"]["min_separation_m"].get<double>(), 0.3, 1e-3);

  monitor.signal(SIGTERM);
  const std::optional<int> code = monitor.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM\n" << monitor.stderr_text();
  EXPECT_EQ(*code, 0) << monitor.stderr_text();
  std::vector<json> rest = tail.next();
  ASSERT_FALSE(rest.empty());
  const json& final_line = rest.back();
  EXPECT_EQ(final_line["type"], "final");
  EXPECT_EQ(final_line["rejected_total"], 2);
  EXPECT_EQ(final_line["topics"]["position_report"]["rejected"], 1);
  const std::string err = monitor.stderr_text();
  EXPECT_NE(err.find("stopped reason=signal"), std::string::npos) << err;
  EXPECT_NE(err.find("latitude_deg"), std::string::npos) << err;
  EXPECT_NE(err.find("mmsi=257000099"), std::string::npos) << err;
  EXPECT_NE(err.find("second follower"), std::string::npos) << err;
  EXPECT_NE(err.find("min_separation_m=0.5"), std::string::npos) << err;
  EXPECT_NE(err.find("alarm raised kind=separation_low"), std::string::npos) << err;
  std::cout << "status_lines=" << seen.size() + rest.size() << " final=" << final_line.dump()
            << '\n';
}

TEST(MonitorProcess, DurationEndsWithAFinalLineAndPlainDisplay) {
  const fs::path dir = scratch("duration");
  const fs::path stream = dir / "status.jsonl";
  testing::Process monitor(
      monitor_args({"--time-scale", "10", "--duration-s", "2", "--domain",
                    std::to_string(test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE,
                    "--status-out", stream.string(), "--display", "on"}),
      dir / "out");
  const std::optional<int> code = monitor.wait(30s);
  ASSERT_TRUE(code.has_value()) << monitor.stderr_text();
  EXPECT_EQ(*code, 0) << monitor.stderr_text();
  std::vector<json> lines = LineTail(stream).next();
  ASSERT_GE(lines.size(), 2U);
  EXPECT_EQ(lines.back()["type"], "final");
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) EXPECT_EQ(lines[i]["type"], "status");
  EXPECT_TRUE(lines.back()["leader"].is_null());
  EXPECT_TRUE(has_alarm(lines.back(), "report_gap"));  // no leader at all
  const std::string out = monitor.stdout_text();
  EXPECT_NE(out.find("alongside-monitor  t"), std::string::npos) << out;
  EXPECT_NE(out.find("ALARM report_gap"), std::string::npos) << out;
  EXPECT_EQ(out.find("\x1b["), std::string::npos) << "ANSI codes when stdout is not a tty";
  EXPECT_NE(monitor.stderr_text().find("stopped reason=duration"), std::string::npos);
}

TEST(MonitorProcess, BadScenarioFieldExitsOneNamingIt) {
  const fs::path dir = scratch("bad_config");
  std::string text = config::builtin_scenario_text("t5.1");
  const std::string good = "distance_m: 1";
  const auto at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, good.size(), "distance_m: -1");
  const fs::path file = dir / "bad_monitor.pbtxt";
  std::ofstream(file) << text;
  testing::Process monitor(
      monitor_args({"--config", file.string(), "--domain", std::to_string(test_domain()),
                    "--profiles", ALONGSIDE_PROFILES_FILE}),
      dir / "out");
  const std::optional<int> code = monitor.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1);
  const std::string err = monitor.stderr_text();
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find("reference.distance_m"), std::string::npos) << err;
}

TEST(MonitorProcess, BadOptionsExitOneNamingThem) {
  struct Case {
    std::vector<std::string> args;
    std::string want;  // in stderr
  };
  const std::vector<Case> cases = {
      {{"--status-out", "-", "--display", "on"}, "--display on and --status-out -"},
      {{"--status-out", "/nonexistent-dir/x.jsonl"}, "--status-out /nonexistent-dir/x.jsonl"},
      {{"--status-period-s", "0"}, "--status-period-s"},
      {{"--display", "maybe"}, "--display"},
      {{"--leader-mmsi", "257000002"}, "--leader-mmsi and --vessel-mmsi"},
  };
  int i = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.want);
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--domain", std::to_string(test_domain()), "--duration-s", "0.1"});
    testing::Process monitor(monitor_args(args), scratch("bad_option_" + std::to_string(i++)));
    const std::optional<int> code = monitor.wait(30s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 1);
    const std::string err = monitor.stderr_text();
    EXPECT_NE(err.find(c.want), std::string::npos) << err;
  }
}

TEST(MonitorProcess, HelpListsEveryOption) {
  testing::Process monitor(monitor_args({"--help"}), scratch("help"));
  const std::optional<int> code = monitor.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  const std::string out = monitor.stdout_text();
  for (const char* option :
       {"--config", "--set", "--domain", "--profiles", "--time-scale", "--epoch-unix-ns",
        "--duration-s", "--origin-lat-deg", "--origin-lon-deg", "--log-level", "--leader-mmsi",
        "--vessel-mmsi", "--status-out", "--status-period-s", "--steady-from-s", "--display",
        "--stale-after-s", "--min-separation-m", "--help"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << " missing from\n" << out;
  }
}

}  // namespace
}  // namespace alongside
