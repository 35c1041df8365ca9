// The fleet through a Fast DDS Discovery Server pair, for real (issue 10, docs/discovery.md):
// alongside-fleet starts a primary and a backup `fast-discovery-server` and then the leader,
// vessel, follower and monitor as their clients (ROS_DISCOVERY_SERVER), on t3.3 at time scale 10.
//   - FleetConvergesAndOutlivesThePrimary: the formation converges as under simple discovery
//     (the monitor's RMS and maximum error after t = 150 s within 2x of the in-process
//     simulator's, as unrep_fleet_test judges it); the primary server's process group is
//     SIGKILLed at t ~ 80 s, and commands keep reaching the vessel at the rate they had before,
//     the follower stays coordinating and the formation still holds to the end; the launcher
//     reports the primary failed (exit 3), stops the backup last and every process cleanly.
//   - NoServerNoDiscovery: the same processes told of two servers that do not run never meet
//     (the vessel matches no command writer and accepts no command), which shows that the
//     servers are what the processes discover each other through.
// Every wait waits on a line in a log or the monitor's stream, with a deadline.
//
// Domain 126 and UDP ports 24126/24127 are this test's (RUN_SERIAL, RESOURCE_LOCK
// alongside_whole_fleet: nothing else runs beside it).

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr int kDomain = 126;
constexpr int kPrimaryPort = 24126;
constexpr int kBackupPort = 24127;
constexpr double kTimeScale = 10.0;
constexpr double kRunS = 300.0;
constexpr double kSteadyFromS = 150.0;
constexpr double kKillAtS = 80.0;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("alongside_discovery_server_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<json> read_lines(const fs::path& file) {
  std::vector<json> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    json j = json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!j.is_discarded()) out.push_back(std::move(j));  // a line still being written
  }
  return out;
}

std::optional<json> wait_for_line(const fs::path& file,
                                  const std::function<bool(const json&)>& pred,
                                  std::chrono::milliseconds deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (std::chrono::steady_clock::now() < end) {
    for (const json& j : read_lines(file)) {
      if (pred(j)) return j;
    }
    std::this_thread::sleep_for(200ms);
  }
  return std::nullopt;
}

/// The value of `key=` in the last line of `log` containing `marker`, or -1.
double logged_value(const std::string& log, const std::string& marker, const std::string& key) {
  const std::size_t line_at = log.rfind(marker);
  if (line_at == std::string::npos) return -1;
  const std::size_t end = log.find('\n', line_at);
  const std::string line = log.substr(line_at, end - line_at);
  const std::size_t at = line.find(" " + key + "=");
  if (at == std::string::npos) return -1;
  return std::stod(line.substr(at + key.size() + 2));
}

/// The security block of the deployments: the processes and the servers as the fleet runs.
const char* security_fields() { return "insecure: true\n"; }

/// The UNREP deployment of deploy/fleets/unrep_ds.pbtxt on this test's domain and ports: the two
/// servers (started here unless `remote_servers`), then the processes; `monitor_stream` empty:
/// no monitor.
fs::path write_deployment(const fs::path& dir, double duration_s, bool remote_servers,
                          const fs::path& monitor_stream) {
  const fs::path file = dir / "unrep_ds_test.pbtxt";
  const std::string remote = remote_servers ? " remote: true" : "";
  std::ofstream out(file);
  out << "# written by discovery_server_test\n"
      << "domain: " << kDomain << "\n"
      << "time_scale: " << kTimeScale << "\n"
      << "duration_s: " << duration_s << "\n"
      << "start_delay_s: 2\n"
      << "stop_timeout_s: 10\n"
      << "profiles: \"" << ALONGSIDE_PROFILES_FILE << "\"\n"
      << security_fields()
      << "discovery_server { name: \"ds-primary\" id: 0 address: \"127.0.0.1\" port: "
      << kPrimaryPort << remote << " }\n"
      << "discovery_server { name: \"ds-backup\" id: 1 address: \"127.0.0.1\" port: " << kBackupPort
      << remote << " }\n"
      << "process { name: \"leader\" kind: LEADER config: \"t3.3\" }\n"
      << "process { name: \"vessel\" kind: VESSEL config: \"t3.3\" }\n"
      << "process { name: \"follower\" kind: FOLLOWER config: \"t3.3\" args: [\"--safe-after-s\", "
         "\"3\", \"--safe-policy\", \"break_away\", \"--break-away-distance-m\", \"5\"] }\n";
  if (!monitor_stream.empty()) {
    out << "process { name: \"monitor\" kind: MONITOR config: \"t3.3\" args: [\"--status-out\", \""
        << monitor_stream.string() << "\", \"--steady-from-s\", \"" << kSteadyFromS
        << "\", \"--display\", \"off\", \"--http-port\", \"0\", \"--min-separation-m\", "
           "\"0.5\"] }\n";
  }
  return file;
}

/// alongside-fleet on a deployment; SIGTERMed and waited for if a test leaves it running.
class Fleet {
 public:
  Fleet(const fs::path& deployment, const fs::path& log_dir, const fs::path& dir)
      : process_({ALONGSIDE_FLEET_BIN, deployment.string(), "--log-dir", log_dir.string()}, dir) {}
  ~Fleet() {
    if (!code_) {
      process_.signal(SIGTERM);
      process_.wait(40s);
    }
  }
  std::optional<int> wait(std::chrono::milliseconds deadline) {
    code_ = process_.wait(deadline);
    return code_;
  }
  std::string err() const { return process_.stderr_text(); }
  /// The pid in "started name=<name> pid=N", once the launcher has logged it.
  std::optional<pid_t> pid_of(const std::string& name) {
    const std::string marker = "started name=" + name + " pid=";
    if (!process_.wait_for_stderr(marker, 20s)) return std::nullopt;
    std::smatch m;
    const std::string text = err();
    if (!std::regex_search(text, m, std::regex(marker + "([0-9]+)"))) return std::nullopt;
    return static_cast<pid_t>(std::stol(m[1]));
  }
  bool wait_for(const std::string& text, std::chrono::milliseconds deadline) {
    return process_.wait_for_stderr(text, deadline);
  }

 private:
  testing::Process process_;
  std::optional<int> code_;
};

TEST(DiscoveryServer, FleetConvergesAndOutlivesThePrimary) {
  sim::RunOptions options;
  options.steady_from_s = kSteadyFromS;
  const sim::Summary twin =
      sim::run(sim::setup_from_config(config::load_builtin_scenario("t3.3")), options);
  ASSERT_TRUE(twin.finite);

  const fs::path dir = scratch("pair");
  const fs::path logs = dir / "logs";
  const fs::path stream = dir / "monitor.jsonl";
  Fleet fleet(write_deployment(dir, kRunS, /*remote_servers=*/false, stream), logs, dir / "fleet");
  const std::optional<pid_t> primary = fleet.pid_of("ds-primary");
  ASSERT_TRUE(primary.has_value()) << fleet.err();
  ASSERT_TRUE(fleet.pid_of("ds-backup").has_value()) << fleet.err();
  // Both servers are in their own process group, led by themselves.
  EXPECT_EQ(::getpgid(*primary), *primary);

  // ---- converged through the servers ---------------------------------------------------------
  const std::optional<json> before = wait_for_line(
      stream,
      [](const json& j) {
        return j.value("t_s", 0.0) >= kKillAtS && j.contains("follower") &&
               j["follower"].is_object() && j["follower"].value("mode", "") == "coordinating";
      },
      std::chrono::milliseconds(static_cast<int>(15'000 + 2'000 * kKillAtS / kTimeScale)));
  ASSERT_TRUE(before.has_value()) << "the follower was not coordinating by t = " << kKillAtS
                                  << " s\n"
                                  << fleet.err();

  // ---- the primary goes, as a crash would take it ----------------------------------------------
  const std::string vessel_log_before = slurp(logs / "vessel.log");
  const double t_before_s = logged_value(vessel_log_before, "status t_s=", "t_s");
  const double accepted_before =
      logged_value(vessel_log_before, "status t_s=", "commands_accepted");
  ASSERT_GT(t_before_s, 0.0) << vessel_log_before;
  ASSERT_GT(accepted_before, 0.0) << vessel_log_before;
  ASSERT_EQ(::kill(-*primary, SIGKILL), 0);
  ASSERT_TRUE(fleet.wait_for("process died name=ds-primary", 20s)) << fleet.err();

  // ---- to the end of the run ------------------------------------------------------------------
  const std::optional<int> code =
      fleet.wait(std::chrono::milliseconds(static_cast<int>(40'000 + 2'000 * kRunS / kTimeScale)));
  ASSERT_TRUE(code.has_value()) << "the fleet did not end\n" << fleet.err();
  const std::string err = fleet.err();
  EXPECT_EQ(*code, 3) << "the primary's death is a failure of the run\n" << err;
  for (const char* name : {"leader", "vessel", "follower", "monitor"}) {
    EXPECT_TRUE(std::regex_search(
        err, std::regex(std::string("summary name=") + name + " pid=[0-9]+ code=0 .*result=ok")))
        << name << "\n"
        << err;
  }
  EXPECT_NE(err.find("result=failed"), std::string::npos) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=ds-primary .*result=failed"))) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=ds-backup .*result=stopped"))) << err;
  // The backup was stopped after every process had ended.
  const std::size_t alone_at = err.find("stopping discovery servers (every process has ended)");
  EXPECT_NE(alone_at, std::string::npos) << err;
  for (const char* name : {"leader", "vessel", "follower", "monitor"}) {
    const std::size_t exit_at = err.find(std::string("process exited name=") + name + " ");
    EXPECT_LT(exit_at, alone_at) << name << "\n" << err;
  }

  // Commands kept reaching the vessel at (nearly) the rate they had before the kill.
  const std::string vessel_log = slurp(logs / "vessel.log");
  const double t_end_s = logged_value(vessel_log, "stopped reason=", "t_s");
  const double accepted_end = logged_value(vessel_log, "stopped reason=", "commands_accepted");
  ASSERT_GT(t_end_s, t_before_s + 100.0) << vessel_log;
  const double rate_before_hz = accepted_before / t_before_s;
  const double rate_after_hz = (accepted_end - accepted_before) / (t_end_s - t_before_s);
  std::cout << "[ ds       ] commands at the vessel: " << rate_before_hz
            << " Hz before the kill (t " << t_before_s << " s), " << rate_after_hz
            << " Hz after (to t " << t_end_s << " s)\n";
  EXPECT_GT(rate_after_hz, 0.9 * rate_before_hz);

  // The formation held: the monitor's verdict, as unrep_fleet_test's.
  std::optional<json> final_line;
  for (const json& j : read_lines(stream)) {
    if (j.value("type", "") == "final") final_line = j;
  }
  ASSERT_TRUE(final_line.has_value()) << "no final line in " << stream;
  const json& f = *final_line;
  ASSERT_TRUE(f["formation_stats"]["rms_position_error_m"].is_number()) << f.dump(2);
  const double rms_m = f["formation_stats"]["rms_position_error_m"].get<double>();
  const double max_m = f["formation_stats"]["max_position_error_m"].get<double>();
  std::cout << "[ ds       ] steady from " << kSteadyFromS << " s (after the kill): rms "
            << rms_m * 1e3 << " mm, max " << max_m * 1e3 << " mm; in-process twin: rms "
            << twin.rms_position_error_m * 1e3 << " mm, max " << twin.max_position_error_m * 1e3
            << " mm\n";
  EXPECT_GT(f["formation_stats"]["samples"].get<std::uint64_t>(), 7'000U);
  EXPECT_LE(rms_m, 2.0 * twin.rms_position_error_m);
  EXPECT_LE(max_m, 2.0 * twin.max_position_error_m);
  ASSERT_TRUE(f["follower"].is_object()) << f.dump(2);
  EXPECT_EQ(f["follower"]["mode"].get<std::string>(), "coordinating");
  EXPECT_FALSE(f["follower"].value("broken_away", false));
  for (const json& alarm : f["alarms"]) {
    EXPECT_NE(alarm["kind"].get<std::string>(), "commands_stale") << alarm.dump();
    EXPECT_NE(alarm["kind"].get<std::string>(), "report_gap") << alarm.dump();
  }
}

TEST(DiscoveryServer, NoServerNoDiscovery) {
  const fs::path dir = scratch("none");
  const fs::path logs = dir / "logs";
  // 120 scenario s = 12 wall s: under simple discovery (or with a server) the vessel hears the
  // follower's commands within about 1 s.
  Fleet fleet(write_deployment(dir, 120.0, /*remote_servers=*/true, {}), logs, dir / "fleet");
  const std::optional<int> code = fleet.wait(60s);
  ASSERT_TRUE(code.has_value()) << fleet.err();
  EXPECT_EQ(*code, 0) << fleet.err();
  const std::string err = fleet.err();
  EXPECT_NE(err.find("ROS_DISCOVERY_SERVER=127.0.0.1:24126;127.0.0.1:24127"), std::string::npos)
      << err;
  EXPECT_EQ(err.find("started name=ds-"), std::string::npos) << "remote servers are not started";

  const std::string vessel_log = slurp(logs / "vessel.log");
  ASSERT_GT(logged_value(vessel_log, "stopped reason=", "t_s"), 100.0) << vessel_log;
  EXPECT_EQ(logged_value(vessel_log, "stopped reason=", "commands_accepted"), 0) << vessel_log;
  EXPECT_EQ(logged_value(vessel_log, "status t_s=", "writers_matched"), 0) << vessel_log;
  EXPECT_EQ(logged_value(vessel_log, "status t_s=", "readers_matched"), 0) << vessel_log;
  EXPECT_EQ(slurp(logs / "follower.log").find("coordinating t_s="), std::string::npos)
      << "the follower heard the leader and the vessel without a server";
}

TEST(DiscoveryServer, SecuredFleetIsRefusedWithTheReason) {
  // Fast DDS 2.9.1 (Debian 12's): secured participants never discover each other through a
  // Discovery Server (docs/discovery.md), so the launcher refuses the combination at --check.
  const fs::path dir = scratch("secured");
  const fs::path file = dir / "secured_ds.pbtxt";
  std::ofstream(file) << "domain: " << kDomain << "\n"
                      << "profiles: \"" << ALONGSIDE_PROFILES_FILE << "\"\n"
                      << "security_dir: \"" << ALONGSIDE_DEV_PKI_DIR << "\"\n"
                      << "discovery_server { name: \"ds-primary\" id: 0 address: \"127.0.0.1\" }\n"
                      << "process { name: \"leader\" kind: LEADER config: \"t3.3\" }\n";
  testing::Process check({ALONGSIDE_FLEET_BIN, file.string(), "--check"}, dir / "check");
  const std::optional<int> code = check.wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 1) << check.stderr_text();
  EXPECT_NE(check.stderr_text().find(
                "secured_ds.pbtxt:4: discovery_server: secured processes (DDS Security from "
                "deployment) do not discover each other through a Discovery Server"),
            std::string::npos)
      << check.stderr_text();
}

}  // namespace
}  // namespace alongside
