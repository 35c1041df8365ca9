// Issue 5's fault matrix on the whole fleet, without root: alongside-leader, -vessel, -follower
// and -monitor as four real processes on one test-unique DDS domain and one scaled clock
// (t3.3, time scale 10), with the leader's PositionReports faulted from the start by the
// in-process fault transport (docs/fault_injection.md: the leader's --fault-profile, a rule on
// topic "alongside/position_report" only; the leader's other traffic, the commands, the own-ship
// states and discovery are untouched). The blackouts and kills are the root-only netns cases
// (fault_netns_test.cc).
//
// The fault transport acts in wall time: every scenario duration of a fault is scaled by
// 1 / time scale in the profile (a 1 s burst is mean_burst_s 0.1, 300 ms late is delay_ms 30).
//
// Cases: lossless (the same transport, p = 0: the reference), Bernoulli 10 / 30 / 50 %,
// Gilbert-Elliott bursts of 1 s mean at 20 % loss, 300 ms late with 100 ms jitter,
// duplicated reports, reordered reports. Every case asserts: no "non-finite" in any process log,
// no unparsable monitor line, every process exits 0 on SIGTERM, the modes that may / must
// appear, a steady-state error bound, the recovery after every report gap that left the
// follower coasting, no reliable command lost (monitor: thrust_command lost 0; follower's
// commands_sent = the monitor's and the vessel's commands within a few; the vessel dropped
// none), and that the fault was really injected (the monitor's and the follower's report-loss
// fractions near the profile's). Issue 5's target: the steady RMS at 30 % Bernoulli loss is
// under 1.25 x the lossless run's. Three points (Bernoulli 30 %, 50 %, bursts) are checked
// against the offline twin (sim::run with the scenario's `link` set like the fault, several
// seeds). Every figure is printed on a "[ matrix   ]" line.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "tests/common/fleet_args.h"
#include "tests/common/monitor_stream.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using testing::error_of;
using testing::max_error;
using testing::mode_of;
using testing::stale_of;
using testing::Stream;
using testing::t_of;
using testing::topic_count;

constexpr const char* kScenario = "t3.3";
constexpr double kTimeScale = 10.0;
constexpr double kStatusPeriodS = 0.1;
/// Scenario length of every run and start of its steady window (the monitor's formation_stats
/// and the twin's): 20 wall s a run, 100 s of steady state.
constexpr double kRunS = 200.0;
constexpr double kSteadyS = 100.0;
/// After this the follower must have settled (t3.3 converges in ~3 s; the first command comes
/// once the first report and own state are in).
constexpr double kSettledS = 10.0;
/// Commands the follower may have sent that neither the monitor nor the vessel counted: the
/// last ones before its writer went away at SIGTERM.
constexpr std::uint64_t kCommandSlack = 5;

// Steady-state bounds (t >= kSteadyS), set from the measured runs on the 2-core VM with
// margin for scheduling. Lossless, 10 % and 30 % loss, duplicates and reordering measured
// 1.56..1.74 mm RMS and 2.2..3.3 mm max (the netns baseline once saw a 6.1 mm max from one late
// report over UDP).
constexpr double kCleanRmsM = 0.0035;
constexpr double kCleanMaxM = 0.010;

void print(const std::string& what) { std::cout << "[ matrix   ] " << what << std::endl; }

std::string mm(double m) {
  std::ostringstream os;
  os.precision(4);
  os << m * 1e3 << " mm";
  return os.str();
}
std::string pct(double f) {
  std::ostringstream os;
  os.precision(3);
  os << f * 100.0 << " %";
  return os.str();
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

/// The line of `log` containing `marker` (the last one), or "".
std::string logged_line(const std::string& log, const std::string& marker) {
  const std::size_t at = log.rfind(marker);
  if (at == std::string::npos) return "";
  const std::size_t end = log.find('\n', at);
  return log.substr(at, end - at);
}

/// A fault profile: one rule on the leader's PositionReports (send side) with `body`.
std::string profile_text(const std::string& name, const std::string& body, int seed) {
  return "# fault_matrix_test: " + name + " (durations are wall time: scenario / " +
         std::to_string(static_cast<int>(kTimeScale)) + ")\nseed: " + std::to_string(seed) +
         "\nrule {\n  name: \"" + name +
         "\"\n  direction: SEND\n  topic: \"alongside/position_report\"\n" + body + "}\n";
}

/// One coasting episode of the follower, from the monitor's stream.
struct Episode {
  double start_s = 0.0;  ///< first line in coasting
  double end_s = 0.0;    ///< first line back in coordinating
  double max_age_s = 0.0;
  double peak_error_m = 0.0;          ///< from start to 5 s after the end
  std::optional<double> recovered_s;  ///< after the end, error back under the recovery bound
  double clear_until_s = 0.0;         ///< next episode's start, or the end of the run
};

/// What a run gave: the stream, the logs, the counts.
struct FleetRun {
  std::string name;
  std::vector<json> lines;  ///< status lines with t <= kRunS
  json final_line;
  int unparsable = 0;
  std::string leader_log, vessel_log, follower_log, monitor_log;
  double rms_m = 0.0, max_m = 0.0;
  std::uint64_t samples = 0;
  double monitor_loss = 0.0, follower_loss = 0.0;
  std::uint64_t monitor_reports = 0, follower_reports = 0;
  long long commands_sent = -1, vessel_accepted = -1;
  std::uint64_t monitor_commands = 0, monitor_commands_lost = 0;
  double max_report_age_s = 0.0;
  long long leader_dropped = -1;           ///< the leader's fault transport: user datagrams dropped
  std::uint64_t final_reports_lost = 0;    ///< the monitor's final line (after the leader stopped)
  std::vector<std::string> mode_sequence;  ///< collapsed runs of modes, from the first status
  std::vector<Episode> episodes;
};

/// The scratch directories (logs, stream, profile) of the runs of the current test: removed when
/// it passes, kept (and named) when it fails.
std::vector<std::filesystem::path>& run_dirs() {
  static std::vector<std::filesystem::path> dirs;
  return dirs;
}

/// Runs the fleet with `profile` on the leader for kRunS and stops it; fills `out`. Asserts
/// what every case needs: the stream reached kRunS, SIGTERM -> exit 0 for all, no non-finite.
void run_fleet(const std::string& name, const std::string& profile, FleetRun* out) {
  out->name = name;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("alongside_fault_matrix_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  run_dirs().push_back(dir);
  const std::filesystem::path profile_path = dir / "leader_faults.pbtxt";
  std::ofstream(profile_path) << profile;
  const std::filesystem::path stream_path = dir / "monitor.jsonl";
  const testing::FleetArgs args(kScenario, testing::test_domain(), ALONGSIDE_PROFILES_FILE,
                                kTimeScale, testing::epoch_ahead_ns(3.0));
  testing::Process monitor(
      args(ALONGSIDE_MONITOR_BIN,
           {"--status-out", stream_path.string(), "--steady-from-s", std::to_string(kSteadyS),
            "--status-period-s", std::to_string(kStatusPeriodS), "--display", "off", "--http-port",
            "0"}),
      dir / "monitor");
  testing::Process vessel(args(ALONGSIDE_VESSEL_BIN, {}), dir / "vessel");
  testing::Process follower(args(ALONGSIDE_FOLLOWER_BIN, {}), dir / "follower");
  testing::Process leader(args(ALONGSIDE_LEADER_BIN, {"--fault-profile", profile_path.string()}),
                          dir / "leader");
  Stream stream(stream_path);
  // kRunS scenario s are kRunS / 10 wall s after the epoch; a loaded machine gets twice that.
  const auto reached = stream.wait_for_t(
      kRunS, std::chrono::milliseconds(static_cast<int>(5'000 + 2'000 * kRunS / kTimeScale)));
  ASSERT_TRUE(reached.has_value())
      << name << ": the stream never reached t = " << kRunS << " s\nfollower:\n"
      << follower.stderr_text() << "\nleader:\n"
      << leader.stderr_text();

  // Stop: the follower first, so that every command it sent has had time to reach the monitor
  // and the vessel (reliable) before they stop; then the others.
  follower.signal(SIGTERM);
  const std::optional<int> follower_code = follower.wait(20s);
  std::this_thread::sleep_for(300ms);
  for (testing::Process* p : {&leader, &vessel, &monitor}) p->signal(SIGTERM);
  const std::pair<const char*, testing::Process*> all[] = {
      {"leader", &leader}, {"vessel", &vessel}, {"monitor", &monitor}};
  EXPECT_TRUE(follower_code.has_value()) << "follower did not exit within 20 s of SIGTERM";
  if (follower_code) {
    EXPECT_EQ(*follower_code, 0) << "follower exit code; stderr:\n" << follower.stderr_text();
  }
  for (const auto& [pname, p] : all) {
    const std::optional<int> code = p->wait(20s);
    EXPECT_TRUE(code.has_value()) << pname << " did not exit within 20 s of SIGTERM";
    if (code) {
      EXPECT_EQ(*code, 0) << pname << " exit code; stderr:\n" << p->stderr_text();
    }
  }
  out->leader_log = leader.stderr_text() + leader.stdout_text();
  out->vessel_log = vessel.stderr_text() + vessel.stdout_text();
  out->follower_log = follower.stderr_text() + follower.stdout_text();
  out->monitor_log = monitor.stderr_text() + monitor.stdout_text();
  for (const auto& [pname, log] :
       {std::pair<const char*, const std::string*>{"leader", &out->leader_log},
        {"vessel", &out->vessel_log},
        {"follower", &out->follower_log},
        {"monitor", &out->monitor_log}}) {
    EXPECT_EQ(log->find("non-finite"), std::string::npos) << pname << " logged non-finite:\n"
                                                          << *log;
  }
  // The profile was in force on the leader.
  EXPECT_NE(out->leader_log.find("fault injection active"), std::string::npos) << out->leader_log;

  stream.poll();
  out->unparsable = stream.unparsable();
  ASSERT_TRUE(stream.final_line().has_value()) << "no final line in " << stream_path;
  out->final_line = *stream.final_line();
  for (const json& j : stream.lines()) {
    if (t_of(j) <= kRunS + 1e-6) out->lines.push_back(j);
  }
  ASSERT_FALSE(out->lines.empty());
  const json& last = out->lines.back();
  const json& stats = last["formation_stats"];
  ASSERT_TRUE(stats["rms_position_error_m"].is_number()) << stats.dump();
  out->rms_m = stats["rms_position_error_m"].get<double>();
  out->max_m = stats["max_position_error_m"].get<double>();
  out->samples = stats["samples"].get<std::uint64_t>();

  // Report losses over the whole run, as the monitor and the follower counted them.
  const double mon_rx = static_cast<double>(topic_count(last, "position_report", "accepted"));
  const double mon_lost = static_cast<double>(topic_count(last, "position_report", "lost"));
  out->monitor_reports = static_cast<std::uint64_t>(mon_rx);
  out->monitor_loss = mon_lost / std::max(1.0, mon_rx + mon_lost);
  ASSERT_TRUE(last["follower"].is_object()) << last.dump();
  const double fo_rx =
      static_cast<double>(last["follower"]["reports_received"].get<std::uint64_t>());
  const double fo_lost = static_cast<double>(last["follower"]["reports_lost"].get<std::uint64_t>());
  out->follower_reports = static_cast<std::uint64_t>(fo_rx);
  out->follower_loss = fo_lost / std::max(1.0, fo_rx + fo_lost);

  // Commands: the follower's own count at its stop, against the monitor's and the vessel's.
  out->commands_sent = logged_count(out->follower_log, "stopped reason=", "commands_sent");
  out->vessel_accepted = logged_count(out->vessel_log, "stopped reason=", "commands_accepted");
  out->monitor_commands = topic_count(out->final_line, "thrust_command", "received");
  out->monitor_commands_lost = topic_count(out->final_line, "thrust_command", "lost");
  out->leader_dropped = logged_count(out->leader_log, "fault injection stopped", "dropped");
  out->final_reports_lost = topic_count(out->final_line, "position_report", "lost");

  // Modes and coasting episodes.
  for (const json& j : out->lines) {
    const std::string m = mode_of(j);
    if (m.empty()) continue;
    if (out->mode_sequence.empty() || out->mode_sequence.back() != m) {
      out->mode_sequence.push_back(m);
    }
    if (t_of(j) >= kSettledS && j["follower"]["report_age_s"].is_number()) {
      out->max_report_age_s =
          std::max(out->max_report_age_s, j["follower"]["report_age_s"].get<double>());
    }
  }
  std::optional<Episode> open;
  for (const json& j : out->lines) {
    const std::string m = mode_of(j);
    if (m == "coasting") {
      if (!open) open = Episode{t_of(j), 0.0, 0.0, 0.0, std::nullopt};
      if (j["follower"]["report_age_s"].is_number()) {
        open->max_age_s = std::max(open->max_age_s, j["follower"]["report_age_s"].get<double>());
      }
    } else if (open && m == "coordinating") {
      open->end_s = t_of(j);
      out->episodes.push_back(*open);
      open.reset();
    }
  }
  if (open) {
    open->end_s = std::numeric_limits<double>::infinity();  // never came back before kRunS
    out->episodes.push_back(*open);
  }
}

/// The recovery bound on the position error after a coasting episode: back within 5 mm (t3.3's
/// lossless steady max is 2..3.3 mm in the fleet).
constexpr double kRecoveredM = 0.005;

void measure_recovery(FleetRun* run) {
  for (std::size_t i = 0; i < run->episodes.size(); ++i) {
    Episode& e = run->episodes[i];
    e.peak_error_m = max_error(run->lines, e.start_s, e.end_s + 5.0);
    if (!std::isfinite(e.end_s)) continue;
    // Until the next episode (or the end of the run): recovered from the first line after
    // which the error stays under the bound; not recovered if it is still above at the end.
    e.clear_until_s = i + 1 < run->episodes.size() ? run->episodes[i + 1].start_s : kRunS;
    std::optional<double> from = e.end_s;
    for (const json& j : run->lines) {
      if (t_of(j) < e.end_s || t_of(j) >= e.clear_until_s) continue;
      const auto err = error_of(j);
      if (!err || *err >= kRecoveredM) {
        from.reset();
      } else if (!from) {
        from = t_of(j);
      }
    }
    if (from) e.recovered_s = *from - e.end_s;
  }
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " -> ") + x;
  return s;
}

void print_run(const FleetRun& r) {
  print(r.name + ": steady (t >= " + std::to_string(static_cast<int>(kSteadyS)) + " s) rms " +
        mm(r.rms_m) + ", max " + mm(r.max_m) + " over " + std::to_string(r.samples) +
        " own-ship states; report loss at the monitor " + pct(r.monitor_loss) + " (" +
        std::to_string(r.monitor_reports) + " accepted), at the follower " + pct(r.follower_loss) +
        " (" + std::to_string(r.follower_reports) + " received); max report age after settling " +
        std::to_string(r.max_report_age_s) + " s");
  print(r.name + ": commands sent by the follower " + std::to_string(r.commands_sent) +
        ", received by the monitor " + std::to_string(r.monitor_commands) + " (lost " +
        std::to_string(r.monitor_commands_lost) + "), accepted by the vessel " +
        std::to_string(r.vessel_accepted) + "; modes " + join(r.mode_sequence) +
        "; unparsable lines " + std::to_string(r.unparsable));
  const std::string fault = logged_line(r.leader_log, "fault injection stopped");
  print(r.name + ": leader " + (fault.empty() ? "(no fault counters logged)" : fault));
  if (!r.episodes.empty()) {
    double longest = 0.0, worst_peak = 0.0, worst_recovery = 0.0;
    int unrecovered = 0;
    for (const Episode& e : r.episodes) {
      longest = std::max(longest, e.end_s - e.start_s);
      worst_peak = std::max(worst_peak, e.peak_error_m);
      if (e.recovered_s) {
        worst_recovery = std::max(worst_recovery, *e.recovered_s);
      } else {
        ++unrecovered;
      }
    }
    for (std::size_t i = 0; i < r.episodes.size(); ++i) {
      const Episode& e = r.episodes[i];
      print(r.name + ": episode " + std::to_string(i + 1) + ": coasting " +
            std::to_string(e.start_s) + " .. " + std::to_string(e.end_s) + " s, report age up to " +
            std::to_string(e.max_age_s) + " s, peak error " + mm(e.peak_error_m) + ", error < " +
            mm(kRecoveredM) + " " +
            (e.recovered_s
                 ? std::to_string(*e.recovered_s) + " s after"
                 : "not before the next gap at " + std::to_string(e.clear_until_s) + " s"));
    }
    print(r.name + ": " + std::to_string(r.episodes.size()) + " coasting episodes; longest " +
          std::to_string(longest) + " s; worst peak error " + mm(worst_peak) +
          "; recovery (coordinating again -> error < " + mm(kRecoveredM) + ") worst " +
          std::to_string(worst_recovery) + " s; not recovered " + std::to_string(unrecovered));
  }
}

/// The checks every case shares; `coasting_allowed`: the follower may coast after settling
/// (never safe, rejoining or waiting; every coasting episode returns to coordinating and the
/// error recovers within `max_recovery_s`).
void check_common(FleetRun* r, bool coasting_allowed, double max_recovery_s = 10.0) {
  measure_recovery(r);
  print_run(*r);
  EXPECT_EQ(r->unparsable, 0) << r->name << ": unparsable monitor lines";
  EXPECT_EQ(r->final_line["rejected_total"].get<std::uint64_t>(), 0U) << r->name;
  // ~kRunS - kSteadyS of 50 Hz own-ship states.
  EXPECT_GT(r->samples, static_cast<std::uint64_t>(0.9 * 50.0 * (kRunS - kSteadyS))) << r->name;
  // Modes.
  ASSERT_FALSE(r->mode_sequence.empty());
  EXPECT_TRUE(r->mode_sequence.front() == "waiting" || r->mode_sequence.front() == "coordinating")
      << join(r->mode_sequence);
  std::size_t bad_lines = 0, coasting_lines = 0, stale_lines = 0;
  for (const json& j : r->lines) {
    if (t_of(j) < kSettledS) continue;
    const std::string m = mode_of(j);
    if (m == "coasting") {
      ++coasting_lines;
    } else if (m != "coordinating") {
      ++bad_lines;
    }
    if (stale_of(j)) ++stale_lines;
  }
  EXPECT_EQ(bad_lines, 0U) << r->name << ": lines after " << kSettledS
                           << " s neither coordinating nor coasting; modes "
                           << join(r->mode_sequence);
  if (!coasting_allowed) {
    EXPECT_EQ(coasting_lines, 0U) << r->name << ": coasting; modes " << join(r->mode_sequence);
  }
  EXPECT_EQ(r->follower_log.find("to=safe"), std::string::npos) << r->name;
  EXPECT_EQ(stale_lines, 0U) << r->name << ": the vessel went stale";
  EXPECT_EQ(mode_of(r->lines.back()), "coordinating") << r->name;
  for (const Episode& e : r->episodes) {
    EXPECT_TRUE(std::isfinite(e.end_s))
        << r->name << ": the coasting episode from " << e.start_s << " s never ended";
    // Judged where the link then stayed clear (no new coasting) for max_recovery_s.
    if (std::isfinite(e.end_s) && e.clear_until_s - e.end_s >= max_recovery_s) {
      ASSERT_TRUE(e.recovered_s.has_value())
          << r->name << ": no recovery after the episode " << e.start_s << ".." << e.end_s;
      EXPECT_LT(*e.recovered_s, max_recovery_s)
          << r->name << ": episode " << e.start_s << ".." << e.end_s;
    }
  }
  // No reliable command lost: the link of the commands was up all along.
  ASSERT_GT(r->commands_sent, 0) << r->follower_log;
  EXPECT_EQ(r->monitor_commands_lost, 0U) << r->name;
  EXPECT_LE(r->monitor_commands, static_cast<std::uint64_t>(r->commands_sent));
  EXPECT_LE(static_cast<std::uint64_t>(r->commands_sent) - r->monitor_commands, kCommandSlack)
      << r->name;
  EXPECT_LE(r->vessel_accepted, r->commands_sent);
  EXPECT_LE(r->commands_sent - r->vessel_accepted, static_cast<long long>(kCommandSlack))
      << r->name;
  EXPECT_EQ(r->vessel_log.find("command dropped"), std::string::npos) << r->vessel_log;
  for (const char* key : {"commands_other_mmsi", "commands_non_finite", "commands_invalid",
                          "commands_old", "commands_expired", "commands_other_follower"}) {
    EXPECT_EQ(logged_count(r->vessel_log, "stopped reason=", key), 0) << r->name << " " << key;
  }
  // The follower rejected no report (late, duplicated or reordered ones included).
  EXPECT_EQ(r->lines.back()["follower"]["reports_rejected"].get<std::uint64_t>(), 0U) << r->name;
}

/// The lossless reference: the same transport with p = 0. Run once per process (the 30 % case
/// compares with it; under ctest, where each case is a process of its own, it runs it again).
const FleetRun& lossless() {
  static std::optional<FleetRun> run;
  if (!run) {
    FleetRun r;
    run_fleet("lossless", profile_text("lossless", "  loss { bernoulli { p: 0 } }\n", 1), &r);
    run = std::move(r);
  }
  return *run;
}

/// The losses the monitor counted are the transport's: each report the leader's fault transport
/// dropped is a sequence gap at the monitor (its final line, after the leader stopped), except
/// those after the last report it received (at most one burst: 60).
void check_dropped_by_the_transport(const FleetRun& r) {
  const auto dropped = static_cast<std::uint64_t>(std::max(0LL, r.leader_dropped));
  print(r.name + ": the leader's transport dropped " + std::to_string(r.leader_dropped) +
        " datagrams; the monitor counted " + std::to_string(r.final_reports_lost) +
        " reports lost in all");
  EXPECT_GT(r.leader_dropped, 0) << r.leader_log;
  EXPECT_LE(r.final_reports_lost, dropped) << r.name;
  EXPECT_LE(dropped, r.final_reports_lost + 60) << r.name;
}

/// One twin run: steady RMS and max, and the share of reports its link lost.
struct TwinPoint {
  int seed = 0;
  double rms_m = 0.0, max_m = 0.0, loss = 0.0;
};

/// The offline twin on the same link: t3.3 for kRunS, 10 Hz reports, 50 Hz own fixes, dead
/// reckoning (the follower's), `link` overrides, seeds 1..seeds; steady window as the fleet's.
std::vector<TwinPoint> twin_runs(const std::vector<std::string>& link, int seeds) {
  std::vector<TwinPoint> out;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::vector<std::string> o = {"duration_s=" + std::to_string(kRunS), "link.report_period_s=0.1",
                                  "link.own_state_period_s=0.02",
                                  "link.between_samples=extrapolate",
                                  "seed=" + std::to_string(seed)};
    o.insert(o.end(), link.begin(), link.end());
    sim::RunOptions options;
    options.steady_from_s = kSteadyS;
    const sim::Summary s =
        sim::run(sim::setup_from_config(config::load_builtin_scenario(kScenario, o)), options);
    TwinPoint t;
    t.seed = seed;
    t.rms_m = s.finite ? s.rms_position_error_m : std::numeric_limits<double>::infinity();
    t.max_m = s.finite ? s.max_position_error_m : std::numeric_limits<double>::infinity();
    if (s.link && s.link->sent > 0) {
      t.loss = static_cast<double>(s.link->lost) / static_cast<double>(s.link->sent);
    }
    out.push_back(t);
  }
  return out;
}

/// The distributed steady RMS against the twin's seeds: inside [min / band, max * band].
void check_against_twin(const FleetRun& r, const std::vector<std::string>& link, int seeds,
                        double band) {
  const std::vector<TwinPoint> twin = twin_runs(link, seeds);
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  std::string each;
  for (const TwinPoint& t : twin) {
    lo = std::min(lo, t.rms_m);
    hi = std::max(hi, t.rms_m);
    each += (each.empty() ? "" : "; ") + std::string("seed ") + std::to_string(t.seed) + " rms " +
            mm(t.rms_m) + " max " + mm(t.max_m) + " loss " + pct(t.loss);
  }
  print(r.name + ": twin (" + std::to_string(seeds) + " seeds) " + each);
  print(r.name + ": distributed steady rms " + mm(r.rms_m) + " (loss " + pct(r.monitor_loss) +
        ") against the twin's seeds " + mm(lo) + " .. " + mm(hi) + "; band x" +
        std::to_string(band) + ": " + mm(lo / band) + " .. " + mm(hi * band));
  ASSERT_TRUE(std::isfinite(hi)) << "a twin run diverged";
  EXPECT_GE(r.rms_m, lo / band) << r.name << " vs the twin";
  EXPECT_LE(r.rms_m, hi * band) << r.name << " vs the twin";
}

// The twin bands. Independent losses: the twin's seeds agree within 3 % (1.56..1.57 mm at
// 30 %, 1.63..1.68 mm at 50 %) and the distributed runs came within 1 % of them, but two
// distributed lossless runs differed by 10 % (1.58 / 1.74 mm: scheduling on two loaded cores),
// so x1.3. Bursts: what a run costs depends on its realisation (how many spells outlast the 1 s
// coast threshold, and by how much): over 10 seeds the twin's RMS spans 3.3..13.6 mm (x4), and
// the fleet has one realisation (the profile seed's: 11.5 mm at seed 3; 2.6 mm at seed 20, a
// mild one with 14.7 % lost), so x2 around the seeds' range.
constexpr double kBernoulliBand = 1.3;
constexpr double kBurstBand = 2.0;

std::string bernoulli(double p) {
  return "  loss { bernoulli { p: " + std::to_string(p) + " } }\n";
}

class FaultMatrix : public ::testing::Test {
 protected:
  void TearDown() override {
    for (const std::filesystem::path& dir : run_dirs()) {
      if (HasFailure()) {
        std::cout << "[ matrix   ] logs, stream and profile kept in " << dir.string() << "\n";
      } else {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
        std::filesystem::remove(dir.parent_path(), ec);  // only if empty
      }
    }
    run_dirs().clear();
  }
};

TEST_F(FaultMatrix, LosslessReference) {
  // Copy: the reference is shared with the 30 % case.
  FleetRun r = lossless();
  ASSERT_FALSE(r.lines.empty());
  check_common(&r, /*coasting_allowed=*/false);
  EXPECT_LT(r.monitor_loss, 0.01);
  EXPECT_LT(r.follower_loss, 0.01);
  EXPECT_LT(r.max_report_age_s, 0.5);
  EXPECT_EQ(r.leader_dropped, 0) << r.leader_log;
  // The twin: 1.6 mm steady RMS on t3.3 (docs/degradation.md).
  EXPECT_LT(r.rms_m, kCleanRmsM);
  EXPECT_LT(r.max_m, kCleanMaxM);
}

TEST_F(FaultMatrix, BernoulliTenPercentKeepsCoordinating) {
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("bernoulli_10", profile_text("bernoulli_10", bernoulli(0.1), 10), &r));
  check_common(&r, /*coasting_allowed=*/false);
  check_dropped_by_the_transport(r);
  EXPECT_NEAR(r.monitor_loss, 0.10, 0.03);
  EXPECT_NEAR(r.follower_loss, 0.10, 0.03);
  EXPECT_LT(r.max_report_age_s, 1.0);
  EXPECT_LT(r.rms_m, kCleanRmsM);
  EXPECT_LT(r.max_m, kCleanMaxM);
}

TEST_F(FaultMatrix, BernoulliThirtyPercentMeetsTheIssueTarget) {
  const FleetRun& ref = lossless();
  ASSERT_FALSE(ref.lines.empty()) << "the lossless reference failed";
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("bernoulli_30", profile_text("bernoulli_30", bernoulli(0.3), 30), &r));
  check_common(&r, /*coasting_allowed=*/false);
  check_dropped_by_the_transport(r);
  EXPECT_NEAR(r.monitor_loss, 0.30, 0.04);
  EXPECT_NEAR(r.follower_loss, 0.30, 0.04);
  EXPECT_LT(r.max_report_age_s, 1.0);
  const double growth = r.rms_m / ref.rms_m - 1.0;
  print("bernoulli_30: steady rms " + mm(r.rms_m) + " vs lossless " + mm(ref.rms_m) + ": " +
        (growth >= 0 ? "+" : "") + pct(growth) + " (issue 5 target: < +25 %)");
  EXPECT_LT(r.rms_m, 1.25 * ref.rms_m) << "issue 5: RMS at 30 % loss under 1.25 x lossless";
  EXPECT_LT(r.rms_m, kCleanRmsM);
  EXPECT_LT(r.max_m, kCleanMaxM);
  check_against_twin(r, {"link.loss.rate=0.3"}, 5, kBernoulliBand);
}

TEST_F(FaultMatrix, BernoulliFiftyPercentMayCoastNeverSafe) {
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("bernoulli_50", profile_text("bernoulli_50", bernoulli(0.5), 50), &r));
  check_common(&r, /*coasting_allowed=*/true);
  check_dropped_by_the_transport(r);
  EXPECT_NEAR(r.monitor_loss, 0.50, 0.04);
  EXPECT_NEAR(r.follower_loss, 0.50, 0.04);
  EXPECT_LT(r.max_report_age_s, 5.0);
  // Measured 1.63 mm / 3.3 mm (twin 1.63..1.68 mm RMS); a run of 10 losses (p ~ 1e-3 per
  // report) costs a peak of some mm.
  EXPECT_LT(r.rms_m, 0.004);
  EXPECT_LT(r.max_m, 0.030);
  check_against_twin(r, {"link.loss.rate=0.5"}, 5, kBernoulliBand);
}

TEST_F(FaultMatrix, BurstsOfOneSecondCoastAndRecover) {
  // Gilbert-Elliott in continuous time: 20 % long-run loss in bad spells of 1 scenario s mean.
  // The chain steps once per report at a steady 10 wall ms, so the profile seed fixes the
  // realisation (four runs of seed 20: 14.7 % lost each, the same to the report). Seed 3 is one
  // near the nominal rate: stepping fault_model's chain as the leader does gives 21.2 % over
  // the run and 21.8 % in the steady window (seed 20: 14.7 % and 15.1 %, longest spell 2.5 s).
  constexpr int kBurstSeed = 3;
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("bursts_20",
                profile_text("bursts_20",
                             "  loss { gilbert_elliott { loss_rate: 0.2 mean_burst_s: " +
                                 std::to_string(1.0 / kTimeScale) + " } }\n",
                             kBurstSeed),
                &r));
  // Recovery: after a coasting spell the error is back under 5 mm within 15 s wherever the
  // link then stays clear that long (measured: 0 .. 5.9 s, the worst after a 4.5 s gap).
  check_common(&r, /*coasting_allowed=*/true, /*max_recovery_s=*/15.0);
  check_dropped_by_the_transport(r);
  EXPECT_FALSE(r.episodes.empty()) << "1 s bursts and the follower never coasted";
  EXPECT_NEAR(r.monitor_loss, 0.212, 0.04);
  EXPECT_NEAR(r.follower_loss, r.monitor_loss, 0.03);
  EXPECT_LT(r.max_report_age_s, 9.0);
  // Measured 11.5 mm RMS, 80 mm max (the twin's 10 seeds: 3.3..13.6 mm, 23..111 mm). The max is
  // under issue 5's 0.2 m excursion bound for a 2 s gap.
  EXPECT_LT(r.rms_m, 0.030);
  EXPECT_LT(r.max_m, 0.200);
  check_against_twin(r, {"link.loss.rate=0.2", "link.loss.mean_burst_s=1"}, 10, kBurstBand);
}

TEST_F(FaultMatrix, LateReportsWithJitterKeepCoordinating) {
  // 300 ms late +- 100 ms (uniform): 30 +- 10 wall ms at time scale 10. Jitter larger than half
  // the report interval (10 wall ms) lets a report overtake its predecessor, which the
  // best-effort reader then drops (docs/fault_injection.md): with uniform offsets in +- 10 ms
  // that is P(X1 - X2 > 10 ms) = 1/8 of the reports.
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("late_300ms",
                profile_text("late_300ms",
                             "  delay_ms: " + std::to_string(300.0 / kTimeScale) +
                                 "\n  jitter_ms: " + std::to_string(100.0 / kTimeScale) + "\n",
                             300),
                &r));
  check_common(&r, /*coasting_allowed=*/false);
  EXPECT_NEAR(r.monitor_loss, 0.125, 0.05);
  EXPECT_NEAR(r.follower_loss, 0.125, 0.05);
  // Every report is 0.2 .. 0.4 s old when it arrives.
  EXPECT_GT(r.max_report_age_s, 0.3);
  EXPECT_LT(r.max_report_age_s, 1.0);
  // Measured 1.88 mm RMS, 8.1 mm max.
  EXPECT_LT(r.rms_m, 0.004);
  EXPECT_LT(r.max_m, 0.020);
}

TEST_F(FaultMatrix, DuplicatedReportsAreHarmless) {
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(
      run_fleet("duplicates", profile_text("duplicates", "  duplicate_p: 0.2\n", 2), &r));
  check_common(&r, /*coasting_allowed=*/false);
  // Duplicates are discarded by DDS (each sample taken once): nothing lost, nothing rejected.
  EXPECT_LT(r.monitor_loss, 0.01);
  EXPECT_LT(r.follower_loss, 0.01);
  const long long duplicated = logged_count(r.leader_log, "fault injection stopped", "duplicated");
  EXPECT_GT(duplicated, 0) << logged_line(r.leader_log, "fault injection stopped");
  EXPECT_LT(r.rms_m, kCleanRmsM);
  EXPECT_LT(r.max_m, kCleanMaxM);
}

TEST_F(FaultMatrix, ReorderedReportsAreDroppedAndHarmless) {
  // 10 % of the reports held back 1.5 report intervals (15 wall ms; a shorter hold than one
  // interval would let nothing overtake): the next report overtakes each, and the best-effort
  // reader drops the held one when it comes (older than the newest delivered).
  FleetRun r;
  ASSERT_NO_FATAL_FAILURE(run_fleet(
      "reorder",
      profile_text(
          "reorder",
          "  reorder_p: 0.1\n  reorder_window_ms: " + std::to_string(150.0 / kTimeScale) + "\n", 5),
      &r));
  check_common(&r, /*coasting_allowed=*/false);
  // A held report is lost unless the next one is held too: 0.1 x 0.9 = 9 %.
  EXPECT_NEAR(r.monitor_loss, 0.09, 0.03);
  EXPECT_NEAR(r.follower_loss, 0.09, 0.03);
  const long long reordered = logged_count(r.leader_log, "fault injection stopped", "reordered");
  EXPECT_GT(reordered, 0) << logged_line(r.leader_log, "fault injection stopped");
  EXPECT_LT(r.max_report_age_s, 1.0);
  EXPECT_LT(r.rms_m, kCleanRmsM);
  EXPECT_LT(r.max_m, kCleanMaxM);
}

}  // namespace
}  // namespace alongside
