// The whole fleet, for real: alongside-leader, -vessel, -follower and -monitor as four processes
// on one DDS domain and one scaled clock (time scale 10), on the default UNREP scenario t3.3
// (observer-controller, output feedback, leader on the sine track, supply vessel 1 m abeam to
// starboard), for 300 s of scenario time (30 s of wall time). Everything is judged from the
// monitor's JSON Lines stream, which measures the formation itself (docs/monitor.md), and
// from the exit codes:
//   - the follower converged: the monitor's RMS position error after settling (t >= 150 s,
//     the simulator's default steady window) is within 2x of the in-process simulator's on
//     the same scenario (sim::run), and so is the maximum;
//   - no sample anywhere was rejected (monitor: rejected_total 0, no invalid-sample or
//     unexpected-MMSI alarm; follower: no report, own state or setpoint rejected; vessel: no
//     command dropped);
//   - every process exits 0 on SIGTERM.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "tests/common/fleet_args.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

constexpr const char* kScenario = "t3.3";
constexpr double kTimeScale = 10.0;
constexpr double kRunS = 300.0;
constexpr double kSteadyFromS = 150.0;

std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("alongside_unrep_fleet_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<json> read_lines(const std::filesystem::path& file) {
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

/// Waits until the stream has a line satisfying pred, or the deadline passes.
std::optional<json> wait_for_line(const std::filesystem::path& file,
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
long long logged_count(const std::string& log, const std::string& marker, const std::string& key) {
  const std::size_t line_at = log.rfind(marker);
  if (line_at == std::string::npos) return -1;
  const std::size_t end = log.find('\n', line_at);
  const std::string line = log.substr(line_at, end - line_at);
  const std::size_t at = line.find(" " + key + "=");
  if (at == std::string::npos) return -1;
  return std::stoll(line.substr(at + key.size() + 2));
}

TEST(UnrepFleet, FourProcessesConvergeLikeTheSimulatorRejectNothingAndStopOnSigterm) {
  // ---- the in-process twin on the same scenario ---------------------------------------------
  sim::RunOptions options;
  options.steady_from_s = kSteadyFromS;
  const sim::Summary twin =
      sim::run(sim::setup_from_config(config::load_builtin_scenario(kScenario)), options);
  ASSERT_TRUE(twin.finite);
  ASSERT_GT(twin.rms_position_error_m, 0.0);

  // ---- the fleet -----------------------------------------------------------------------------
  const std::filesystem::path dir = scratch("fleet");
  const std::filesystem::path stream = dir / "monitor.jsonl";
  const testing::FleetArgs args(kScenario, testing::test_domain(), ALONGSIDE_PROFILES_FILE,
                                kTimeScale, testing::epoch_ahead_ns(3.0));
  testing::Process monitor(
      args(ALONGSIDE_MONITOR_BIN,
           {"--status-out", stream.string(), "--steady-from-s", std::to_string(kSteadyFromS),
            "--display", "off", "--http-port", "0"}),
      dir / "monitor");
  testing::Process vessel(args(ALONGSIDE_VESSEL_BIN, {}), dir / "vessel");
  testing::Process follower(args(ALONGSIDE_FOLLOWER_BIN, {}), dir / "follower");
  testing::Process leader(args(ALONGSIDE_LEADER_BIN, {}), dir / "leader");

  // 300 scenario s are 30 wall s after the epoch; allow a loaded machine twice that.
  const std::optional<json> done = wait_for_line(
      stream, [](const json& j) { return j.value("t_s", 0.0) >= kRunS; },
      std::chrono::milliseconds(static_cast<int>(3'000 + 2'000 * kRunS / kTimeScale)));
  ASSERT_TRUE(done.has_value()) << "the monitor's stream never reached t = " << kRunS
                                << " s\nmonitor stderr:\n"
                                << monitor.stderr_text() << "\nfollower stderr:\n"
                                << follower.stderr_text();

  // ---- SIGTERM: every process stops cleanly ---------------------------------------------------
  for (testing::Process* p : {&leader, &follower, &vessel, &monitor}) p->signal(SIGTERM);
  const std::pair<const char*, testing::Process*> all[] = {
      {"leader", &leader}, {"vessel", &vessel}, {"follower", &follower}, {"monitor", &monitor}};
  for (const auto& [name, p] : all) {
    const std::optional<int> code = p->wait(20s);
    ASSERT_TRUE(code.has_value()) << name << " did not exit within 20 s of SIGTERM";
    EXPECT_EQ(*code, 0) << name << " exit code; stderr:\n" << p->stderr_text();
  }

  // ---- the monitor's verdict ------------------------------------------------------------------
  std::optional<json> final_line;
  for (const json& j : read_lines(stream)) {
    if (j.value("type", "") == "final") final_line = j;
  }
  ASSERT_TRUE(final_line.has_value()) << "no final line in " << stream;
  const json& f = *final_line;
  ASSERT_TRUE(f["formation_stats"]["rms_position_error_m"].is_number()) << f.dump(2);
  const double rms_m = f["formation_stats"]["rms_position_error_m"].get<double>();
  const double max_m = f["formation_stats"]["max_position_error_m"].get<double>();
  const auto samples = f["formation_stats"]["samples"].get<std::uint64_t>();
  std::cout << "[ fleet    ] steady from " << kSteadyFromS << " s: rms " << rms_m * 1e3
            << " mm, max " << max_m * 1e3 << " mm over " << samples
            << " own-ship states; in-process twin: rms " << twin.rms_position_error_m * 1e3
            << " mm, max " << twin.max_position_error_m * 1e3 << " mm\n";
  // t = 150..300 s of 50 Hz own-ship states: about 7,500 (a few are skipped at most).
  EXPECT_GT(samples, 7'000U);
  EXPECT_LE(rms_m, 2.0 * twin.rms_position_error_m);
  EXPECT_LE(max_m, 2.0 * twin.max_position_error_m);

  EXPECT_EQ(f["rejected_total"].get<std::uint64_t>(), 0U) << f["topics"].dump(2);
  for (const json& alarm : f["alarms"]) {
    const std::string kind = alarm["kind"].get<std::string>();
    EXPECT_NE(kind, "invalid_samples") << alarm.dump();
    EXPECT_NE(kind, "unexpected_mmsi") << alarm.dump();
    EXPECT_NE(kind, "second_follower") << alarm.dump();
  }
  ASSERT_TRUE(f["follower"].is_object()) << f.dump(2);
  const json& fo = f["follower"];
  EXPECT_EQ(fo["mode"].get<std::string>(), "coordinating");
  EXPECT_EQ(fo["scheme"].get<std::string>(), "observer_controller");
  EXPECT_EQ(fo["feedback"].get<std::string>(), "output");
  EXPECT_EQ(fo["reports_rejected"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(fo["own_states_rejected"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(fo["setpoints_rejected"].get<std::uint64_t>(), 0U);
  // 10 Hz reports for 300 s: about 3,000 reached the follower.
  EXPECT_GT(fo["reports_received"].get<std::uint64_t>(), 2'900U);

  // The vessel dropped no command (every drop reason is in its stop line).
  const std::string vessel_log = vessel.stderr_text();
  for (const char* key : {"commands_other_mmsi", "commands_non_finite", "commands_invalid",
                          "commands_old", "commands_expired", "commands_other_follower"}) {
    EXPECT_EQ(logged_count(vessel_log, "stopped reason=", key), 0) << key << "\n" << vessel_log;
  }
  EXPECT_GT(logged_count(vessel_log, "stopped reason=", "commands_accepted"), 29'000);
  EXPECT_EQ(logged_count(vessel_log, "stopped reason=", "states_rejected"), 0);
}

}  // namespace
}  // namespace alongside
