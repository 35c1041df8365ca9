// alongside_latency_bench: issue 4's latency benchmark (docs/latency.md). In one invocation,
// one after the other on one DDS domain, it runs
//
//   (a) the pipeline: the real alongside-leader, alongside-follower and alongside-vessel on a
//       shared epoch (now + 2 s). The vessel's --latency-log has one row per leader report whose
//       first ThrustCommand reached it: wall instant the report was due (its source time, scenario
//       time converted to wall time) -> wall instant (system_clock) the command arrived in the
//       vessel's listener. Two hops (PositionReport, ThrustCommand) plus the follower's control
//       step, plus the leader's publish wake-up lateness.
//   (b) the bare transport: alongside-pingpong, pong then ping, the same types and QoS
//       profiles, round-trip time (steady_clock just before write -> ping's listener). Two hops.
//
// and prints a markdown table (samples, p50, p90, p99, p99.9, max in µs; nearest rank) of both
// and their difference, with the machine and the transport, and PASS / FAIL against the
// target p99(pipeline) - p99(ping-pong) < --target-us (100 µs).
//
// DDS Security (issue 9): --security both (the default) runs (a) and (b) twice in one
// invocation, unsecured (every child with --insecure) and then secured (a PKI made with
// make-pki.sh dev-fleet in the run directory, plus the ping-pong's identities bench_ping,
// bench_ping_reader and bench_pong; the children with --security-dir), and the table adds the
// ratios secured / unsecured per percentile with PASS / FAIL against p99(secured pipeline) <
// --security-ratio-target (2) x p99(unsecured pipeline). --security on|off runs one of them.
// The samples are taken in --rounds (4) rounds, the two modes alternating (off, on, on, off,
// ...) and pooled per mode, so that a busy minute on a shared host falls on both modes rather
// than on one: run one after the other, whole, the ratio measured the host's minutes.
//
//   alongside_latency_bench [--samples N] [--warmup W] [--report-rate-hz R] [--time-scale S]
//                           [--domain D] [--profiles FILE] [--keep DIR] [--bin-dir DIR]
//                           [--target-us US] [--security both|on|off]
//                           [--security-ratio-target X] [--rounds K] [--require-target]
//
// Exit codes: 0 both runs completed (whatever the target verdict, unless --require-target);
// 1 bad command line, a process failed to start, exited early or non-zero, a deadline passed,
// too few samples, or the PKI could not be made; with --require-target also 1 on a FAIL
// (either target).

#include <fastdds/rtps/transport/TCPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/TCPv6TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv6TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <fstream>
#include <future>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/runtime.h"
#include "tests/bench/latency/percentile.h"
#include "tests/common/fleet_args.h"
#include "tests/common/test_domain.h"
#include "tests/integration/process.h"

#ifndef ALONGSIDE_LEADER_BIN
#define ALONGSIDE_LEADER_BIN "alongside-leader"
#endif
#ifndef ALONGSIDE_FOLLOWER_BIN
#define ALONGSIDE_FOLLOWER_BIN "alongside-follower"
#endif
#ifndef ALONGSIDE_VESSEL_BIN
#define ALONGSIDE_VESSEL_BIN "alongside-vessel"
#endif
#ifndef ALONGSIDE_PINGPONG_BIN
#define ALONGSIDE_PINGPONG_BIN "alongside-pingpong"
#endif
#ifndef ALONGSIDE_PROFILES_FILE
#define ALONGSIDE_PROFILES_FILE ""
#endif
#ifndef ALONGSIDE_MAKE_PKI
#define ALONGSIDE_MAKE_PKI "deploy/security/make-pki.sh"
#endif

namespace alongside::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::Process;

constexpr int kOk = 0;
constexpr int kFailed = 1;

/// The scenario of the pipeline run: observer-controller, control rate 100 Hz.
constexpr const char* kScenario = "t3.3";
/// The follower's control rate in t3.3 (per scenario second); reports faster than this would
/// share a control step, so --report-rate-hz is capped here.
constexpr double kControlRateHz = 100.0;
/// Wall seconds from start to the shared epoch (processes start and match in this time).
constexpr double kEpochLeadS = 2.0;
/// Wall seconds of slack on every deadline, and of extra scenario run time (times the scale).
constexpr double kSlackS = 30.0;
/// Wall time allowed for a process to exit after SIGTERM.
constexpr std::chrono::seconds kStopDeadline{15};

std::atomic<int> g_signals{0};
extern "C" void on_signal(int) { g_signals.fetch_add(1); }

struct Options {
  std::size_t samples = 10'000;
  std::size_t warmup = 100;
  double report_rate_hz = 100.0;
  double time_scale = 1.0;
  std::optional<int> domain;
  std::string profiles = ALONGSIDE_PROFILES_FILE;
  std::string keep;
  std::string bin_dir;
  double target_us = 100.0;
  bool require_target = false;
  /// Run the two figures at the same time (the default), so that both see the same host: on
  /// a shared VM the p99 moves by hundreds of microseconds from one minute to the next, and
  /// one after the other the two figures would sample different minutes.
  bool concurrent = true;
  /// both, on or off: which of the unsecured and secured runs to make.
  std::string security = "both";
  double security_ratio_target = 2.0;
  std::size_t rounds = 4;
  std::string make_pki = ALONGSIDE_MAKE_PKI;
};

/// How the children of one run authenticate: pki empty: --insecure.
struct Security {
  std::string pki;
  bool on() const { return !pki.empty(); }
  std::vector<std::string> args() const {
    return on() ? std::vector<std::string>{"--security-dir", pki}
                : std::vector<std::string>{"--insecure"};
  }
  const char* name() const { return on() ? "secured" : "unsecured"; }
};

struct Binaries {
  std::string leader = ALONGSIDE_LEADER_BIN;
  std::string follower = ALONGSIDE_FOLLOWER_BIN;
  std::string vessel = ALONGSIDE_VESSEL_BIN;
  std::string pingpong = ALONGSIDE_PINGPONG_BIN;
};

/// A run that could not produce its samples; what() says which process and why.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The last `lines` lines of `text`, for error messages.
std::string tail(const std::string& text, int lines = 15) {
  std::size_t pos = text.size();
  for (int i = 0; i <= lines && pos > 0; ++i) {
    pos = text.rfind('\n', pos - 1);
    if (pos == std::string::npos) return text;
  }
  return text.substr(pos + 1);
}

/// Data rows (lines after the header) in a CSV file that is being written; 0 if absent.
std::size_t csv_rows(const fs::path& file) {
  std::ifstream in(file);
  std::size_t lines = 0;
  std::string line;
  while (std::getline(in, line)) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

/// Splits one CSV line at commas (no quoting in these files).
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string field;
  while (std::getline(s, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

/// A named child process (Process) with its log directory.
struct Child {
  std::string name;
  std::unique_ptr<Process> process;
};

/// Exits already seen are returned; the rest get SIGTERM and kStopDeadline. Throws RunError
/// unless every child exited 0.
void stop_all(std::vector<Child>& children) {
  for (Child& c : children) {
    if (!c.process->wait(std::chrono::milliseconds(0))) c.process->signal(SIGTERM);
  }
  std::string failures;
  for (Child& c : children) {
    const std::optional<int> code = c.process->wait(kStopDeadline);
    if (!code) {
      failures += c.name + " did not exit within " + std::to_string(kStopDeadline.count()) +
                  " s of SIGTERM\n" + tail(c.process->stderr_text());
    } else if (*code != 0) {
      failures +=
          c.name + " exited " + std::to_string(*code) + ":\n" + tail(c.process->stderr_text());
    }
  }
  if (!failures.empty()) throw RunError(failures);
}

/// Throws RunError naming the first child that has already exited (they should not yet).
void require_running(std::vector<Child>& children) {
  for (Child& c : children) {
    if (const std::optional<int> code = c.process->wait(std::chrono::milliseconds(0))) {
      throw RunError(c.name + " exited early with " + std::to_string(*code) + ":\n" +
                     tail(c.process->stderr_text()));
    }
  }
}

std::chrono::milliseconds seconds_ms(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(s * 1000.0)));
}

/// What one run gave: the latencies (ns) of the measured samples and how many are missing.
struct RunResult {
  std::vector<std::int64_t> latency_ns;
  std::size_t missing = 0;
  std::string note;  ///< what "missing" means for this run
};

/// (a) leader -> follower -> vessel; the vessel's latency log.
RunResult run_pipeline(const Options& o, const Binaries& bin, int domain, const fs::path& dir,
                       const Security& sec) {
  const std::size_t want = o.samples + o.warmup;
  const double wall_rate_hz = o.report_rate_hz * o.time_scale;
  const double run_wall_s = static_cast<double>(want) / wall_rate_hz;
  const double duration_s = (run_wall_s + kSlackS) * o.time_scale;  // scenario seconds
  const fs::path log = dir / "pipeline_latency.csv";
  const testing::FleetArgs args(kScenario, domain, o.profiles, o.time_scale,
                                testing::epoch_ahead_ns(kEpochLeadS), duration_s);
  spdlog::info("pipeline {}: {} samples (+{} warm-up) at {} Hz scenario ({} Hz wall), ~{:.0f} s",
               sec.name(), o.samples, o.warmup, o.report_rate_hz, wall_rate_hz,
               kEpochLeadS + run_wall_s);
  const auto with = [&sec](std::vector<std::string> a) {
    for (const std::string& s : sec.args()) a.push_back(s);
    return a;
  };
  std::vector<Child> children;
  children.push_back(
      {"alongside-vessel",
       std::make_unique<Process>(args(bin.vessel, with({"--latency-log", log.string()})),
                                 dir / "vessel")});
  children.push_back({"alongside-follower",
                      std::make_unique<Process>(args(bin.follower, with({})), dir / "follower")});
  children.push_back({"alongside-leader",
                      std::make_unique<Process>(
                          args(bin.leader, with({"--rate-hz", std::to_string(o.report_rate_hz)})),
                          dir / "leader")});

  const auto deadline = Clock::now() + seconds_ms(kEpochLeadS + run_wall_s + kSlackS);
  std::size_t rows = 0;
  while ((rows = csv_rows(log)) < want) {
    if (g_signals.load() > 0) {
      stop_all(children);
      throw RunError("interrupted");
    }
    if (Clock::now() > deadline) {
      std::string logs;
      for (Child& c : children) logs += c.name + ":\n" + tail(c.process->stderr_text(), 5);
      stop_all(children);
      throw RunError(std::string("pipeline ") + sec.name() + ": " + std::to_string(rows) + " of " +
                     std::to_string(want) + " latency rows before the deadline\n" + logs);
    }
    require_running(children);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  stop_all(children);

  // Rows warmup .. warmup + samples - 1; a report without a row (lost, or not the first one a
  // command carried) shows as a gap in leader_report_time_ns.
  const std::int64_t report_period_ns = std::llround(1e9 / o.report_rate_hz);
  std::ifstream in(log);
  std::string line;
  std::getline(in, line);  // header
  RunResult r;
  r.note = "reports without a row (gaps in leader_report_time_ns)";
  std::size_t index = 0;
  std::int64_t previous_report_ns = 0;
  while (std::getline(in, line) && r.latency_ns.size() < o.samples) {
    const std::vector<std::string> f = split(line);
    if (f.size() < 5) throw RunError("pipeline: bad row in " + log.string() + ": " + line);
    const std::int64_t report_ns = std::stoll(f[1]);
    if (index++ < o.warmup) {
      previous_report_ns = report_ns;
      continue;
    }
    if (previous_report_ns > 0 && report_ns - previous_report_ns > report_period_ns) {
      r.missing +=
          static_cast<std::size_t>((report_ns - previous_report_ns) / report_period_ns) - 1;
    }
    previous_report_ns = report_ns;
    r.latency_ns.push_back(std::stoll(f[4]));
  }
  if (r.latency_ns.size() < o.samples) {
    throw RunError("pipeline: only " + std::to_string(r.latency_ns.size()) + " rows in " +
                   log.string());
  }
  return r;
}

/// (b) alongside-pingpong pong, then ping; ping's RTT CSV.
RunResult run_pingpong(const Options& o, const Binaries& bin, int domain, const fs::path& dir,
                       const Security& sec) {
  const std::size_t want = o.samples + o.warmup;
  const double wall_rate_hz = o.report_rate_hz * o.time_scale;
  const double run_wall_s = static_cast<double>(want) / wall_rate_hz;
  const fs::path csv = dir / "pingpong_rtt.csv";
  std::vector<std::string> common{"--domain",  std::to_string(domain), "--profiles", o.profiles,
                                  "--samples", std::to_string(want)};
  // Secured: the default identities bench_ping, bench_ping_reader, bench_pong (make_pki()).
  for (const std::string& a : sec.args()) common.push_back(a);
  auto args = [&](std::vector<std::string> role) {
    std::vector<std::string> a{bin.pingpong};
    a.insert(a.end(), role.begin(), role.end());
    a.insert(a.end(), common.begin(), common.end());
    return a;
  };
  spdlog::info("ping-pong {}: {} samples (+{} warm-up) at {} Hz wall, ~{:.0f} s", sec.name(),
               o.samples, o.warmup, wall_rate_hz, run_wall_s);
  std::vector<Child> pong;
  pong.push_back({"alongside-pingpong pong",
                  std::make_unique<Process>(args({"--role", "pong"}), dir / "pong")});
  Process ping(args({"--role", "ping", "--rate-hz", std::to_string(wall_rate_hz), "--out",
                     csv.string(), "--match-timeout-s", "15", "--drain-s", "2"}),
               dir / "ping");
  const auto deadline = Clock::now() + seconds_ms(30.0 + run_wall_s + 2.0 + kSlackS);
  std::optional<int> code;
  while (!(code = ping.wait(std::chrono::milliseconds(0)))) {
    if (g_signals.load() > 0) ping.signal(SIGTERM);
    if (Clock::now() > deadline) {
      ping.signal(SIGTERM);
      ping.wait(kStopDeadline);
      stop_all(pong);
      throw RunError("ping-pong: ping did not finish before the deadline\n" +
                     tail(ping.stderr_text()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  stop_all(pong);
  if (*code != 0) {
    throw RunError("ping-pong: ping exited " + std::to_string(*code) + ":\n" +
                   tail(ping.stderr_text()));
  }
  if (g_signals.load() > 0) throw RunError("interrupted");

  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  RunResult r;
  r.note = "replies missing";
  std::size_t index = 0, rows = 0;
  while (std::getline(in, line) && rows < o.samples) {
    if (index++ < o.warmup) continue;
    ++rows;
    const std::vector<std::string> f = split(line);
    if (f.size() < 2 || f[1].empty()) {
      ++r.missing;
      continue;
    }
    r.latency_ns.push_back(std::stoll(f[1]));
  }
  if (rows < o.samples || r.latency_ns.empty()) {
    throw RunError("ping-pong: only " + std::to_string(r.latency_ns.size()) + " RTTs in " +
                   csv.string());
  }
  return r;
}

/// The secured runs' PKI in `pki`: make-pki.sh dev-fleet (leader, follower, vessel) and the
/// ping-pong's identities on MMSIs of their own (alongside-pingpong's header). Throws RunError.
void make_pki(const Options& o, const fs::path& pki) {
  const fs::path log = pki.parent_path() / "make-pki.log";
  const std::string script = "bash '" + o.make_pki + "'";
  const std::string dir = "'" + pki.string() + "'";
  const std::vector<std::string> steps{
      script + " dev-fleet " + dir,
      script + " issue " + dir + " bench_ping leader --mmsi 257000101",
      script + " issue " + dir + " bench_ping_reader vessel --mmsi 257000102",
      script + " issue " + dir + " bench_pong follower --mmsi 257000102 --leader-mmsi 257000101"};
  for (const std::string& step : steps) {
    const int rc = std::system((step + " >>'" + log.string() + "' 2>&1").c_str());
    if (rc != 0) {
      std::ifstream in(log);
      std::stringstream text;
      text << in.rdbuf();
      throw RunError("PKI: '" + step + "' failed (" + std::to_string(rc) + "):\n" +
                     tail(text.str()));
    }
  }
}

/// Both figures of one security mode.
struct ModeResult {
  Security security;
  RunResult pipeline, pingpong;
  Summary p, b;
};

ModeResult run_mode(const Options& o, const Binaries& bin, int domain, const fs::path& dir,
                    const Security& sec) {
  ModeResult m;
  m.security = sec;
  if (o.concurrent) {
    auto pipeline_run = std::async(
        std::launch::async, [&] { return run_pipeline(o, bin, domain, dir / "pipeline", sec); });
    auto pingpong_run = std::async(
        std::launch::async, [&] { return run_pingpong(o, bin, domain, dir / "pingpong", sec); });
    // A process that cannot be spawned throws std::runtime_error (tests/integration/process.h).
    std::optional<RunError> failed;
    try {
      m.pipeline = pipeline_run.get();
    } catch (const std::exception& e) {
      failed = RunError(e.what());
    }
    try {
      m.pingpong = pingpong_run.get();
    } catch (const std::exception& e) {
      if (!failed) failed = RunError(e.what());
    }
    if (failed) throw *failed;
  } else {
    m.pipeline = run_pipeline(o, bin, domain, dir / "pipeline", sec);
    m.pingpong = run_pingpong(o, bin, domain, dir / "pingpong", sec);
  }
  m.p = summarize(m.pipeline.latency_ns);
  m.b = summarize(m.pingpong.latency_ns);
  return m;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  }
  return "unknown";
}

std::string kernel() {
  utsname u{};
  if (uname(&u) != 0) return "unknown";
  return std::string(u.sysname) + " " + u.release + " " + u.machine;
}

/// The transports the participant profile `profile` in `file` selects, as every process of
/// the benchmark creates it (dds::Participant).
std::string transport_of(const std::string& file, const std::string& profile) {
  namespace fdds = eprosima::fastdds::dds;
  namespace rtps = eprosima::fastdds::rtps;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(file) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return "unknown (" + file + " did not load)";
  }
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile, qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return "unknown (no participant profile " + profile + ")";
  }
  std::vector<std::string> kinds;
  if (qos.transport().use_builtin_transports) {
    kinds.push_back("SHM + UDPv4 (Fast DDS builtin; on one host the data goes over SHM)");
  }
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<rtps::SharedMemTransportDescriptor>(t)) {
      kinds.push_back("SHM");
    } else if (std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(t)) {
      kinds.push_back("UDPv4");
    } else if (std::dynamic_pointer_cast<rtps::UDPv6TransportDescriptor>(t)) {
      kinds.push_back("UDPv6");
    } else if (std::dynamic_pointer_cast<rtps::TCPv4TransportDescriptor>(t)) {
      kinds.push_back("TCPv4");
    } else if (std::dynamic_pointer_cast<rtps::TCPv6TransportDescriptor>(t)) {
      kinds.push_back("TCPv6");
    } else {
      kinds.push_back("other");
    }
  }
  std::string out;
  for (const auto& k : kinds) out += (out.empty() ? "" : ", ") + k;
  return out.empty() ? "none" : out;
}

/// ns as µs with one decimal.
std::string us(std::int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", static_cast<double>(ns) * 1e-3);
  return buf;
}

/// a / b as "1.23x" ("n/a" when b is 0).
std::string ratio(std::int64_t a, std::int64_t b) {
  if (b <= 0) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2fx", static_cast<double>(a) / static_cast<double>(b));
  return buf;
}

std::string ratio_row(const std::string& name, const Summary& a, const Summary& b) {
  return "| " + name + " | | " + ratio(a.p50, b.p50) + " | " + ratio(a.p90, b.p90) + " | " +
         ratio(a.p99, b.p99) + " | " + ratio(a.p999, b.p999) + " | " + ratio(a.max, b.max) + " |\n";
}

std::string row(const std::string& name, const Summary& s) {
  return "| " + name + " | " + std::to_string(s.samples) + " | " + us(s.p50) + " | " + us(s.p90) +
         " | " + us(s.p99) + " | " + us(s.p999) + " | " + us(s.max) + " |\n";
}

std::string number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

int run(int argc, char** argv) {
  CLI::App app{
      "alongside_latency_bench: leader report source time -> ThrustCommand at the vessel "
      "(alongside-leader, -follower, -vessel) next to a bare Fast DDS ping-pong "
      "(alongside-pingpong) with the same types and QoS, in one run; prints a markdown table."};
  Options o;
  app.add_option("--samples", o.samples, "Measured samples per figure")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10'000'000}))
      ->capture_default_str();
  app.add_option("--warmup", o.warmup,
                 "Samples discarded at the start of each run (start-up transients)")
      ->capture_default_str();
  app.add_option("--report-rate-hz", o.report_rate_hz,
                 "Leader report rate per scenario second (the leader's own default is 10 Hz; at "
                 "most t3.3's control rate, 100 Hz); the ping-pong runs at the same wall rate, "
                 "report rate x time scale")
      ->check(CLI::Range(0.1, kControlRateHz))
      ->capture_default_str();
  app.add_option("--time-scale", o.time_scale,
                 "Scenario seconds per wall second for the pipeline (1: scenario time is wall "
                 "time)")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  app.add_option("--domain", o.domain,
                 "DDS domain id (default: one claimed like the tests' (tests/common/"
                 "test_domain.h), 10..229, free of other test processes)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profiles", o.profiles, "QoS profiles file for every process")
      ->capture_default_str();
  app.add_option("--keep", o.keep,
                 "Directory for the CSVs and the processes' logs, kept (default: a temporary "
                 "directory, removed after a successful run)");
  app.add_option("--bin-dir", o.bin_dir,
                 "Directory holding alongside-leader, -follower, -vessel and alongside-pingpong "
                 "(default: the build tree's targets)");
  app.add_option("--target-us", o.target_us,
                 "Target for p99(pipeline) - p99(ping-pong), µs (issue 4: 100)")
      ->capture_default_str();
  app.add_flag("--require-target", o.require_target, "Exit 1 when the target is missed (FAIL)");
  app.add_option("--security", o.security,
                 "DDS Security of the runs: both (unsecured, then secured, and their ratio), on "
                 "(secured only) or off (unsecured only); secured uses a PKI made in the run "
                 "directory with make-pki.sh")
      ->check(CLI::IsMember({"both", "on", "off"}))
      ->capture_default_str();
  app.add_option("--security-ratio-target", o.security_ratio_target,
                 "Target for p99(secured pipeline) / p99(unsecured pipeline) (issue 9: 2)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--rounds", o.rounds,
                 "Rounds the samples are taken in, per mode, the modes alternating; each round "
                 "starts the processes afresh and drops --warmup samples")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100}))
      ->capture_default_str();
  app.add_option("--make-pki", o.make_pki, "deploy/security/make-pki.sh")->capture_default_str();
  app.add_flag("--sequential,!--concurrent", o.concurrent,
               "Run the pipeline and then the ping-pong instead of both at once (default: "
               "concurrent, so both figures see the same host conditions)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kFailed;
  }
  // Progress to stderr, the table alone to stdout.
  spdlog::set_default_logger(spdlog::stderr_color_mt("alongside_latency_bench"));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  Binaries bin;
  if (!o.bin_dir.empty()) {
    const fs::path d(o.bin_dir);
    bin = {(d / "alongside-leader").string(), (d / "alongside-follower").string(),
           (d / "alongside-vessel").string(), (d / "alongside-pingpong").string()};
  }
  for (const std::string& b : {bin.leader, bin.follower, bin.vessel, bin.pingpong}) {
    if (::access(b.c_str(), X_OK) != 0) {
      spdlog::error("not an executable: {} (see --bin-dir)", b);
      return kFailed;
    }
  }
  if (o.profiles.empty() || !fs::exists(o.profiles)) {
    spdlog::error("--profiles {} does not exist", o.profiles);
    return kFailed;
  }
  o.profiles = fs::absolute(o.profiles).string();

  fs::path dir;
  const bool temporary = o.keep.empty();
  if (temporary) {
    const char* tmp = std::getenv("TMPDIR");
    std::string templ =
        (fs::path(tmp && *tmp ? tmp : "/tmp") / "alongside-latency-XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) {
      spdlog::error("cannot create a temporary directory {}", templ);
      return kFailed;
    }
    dir = templ;
  } else {
    dir = fs::absolute(o.keep);
    fs::create_directories(dir);
  }
  int domain = 0;
  try {
    domain = o.domain ? *o.domain : testing::test_domain();
  } catch (const std::runtime_error& e) {
    spdlog::error("{}", e.what());
    return kFailed;
  }
  spdlog::info("domain={} profiles={} dir={}", domain, o.profiles, dir.string());

  // Every child is told explicitly: --insecure or --security-dir (never the environment).
  ::unsetenv("ALONGSIDE_INSECURE");
  ::unsetenv("ALONGSIDE_SECURITY_DIR");
  ::unsetenv("ALONGSIDE_IDENTITY");
  std::vector<Security> modes;
  if (o.security != "on") modes.push_back(Security{});
  if (o.security != "off") modes.push_back(Security{(dir / "pki").string()});
  std::vector<ModeResult> results;
  try {
    if (o.security != "off") {
      fs::remove_all(dir / "pki");
      make_pki(o, dir / "pki");
    }
    // Round r runs the modes in order (r even) or reversed (r odd); samples pooled per mode.
    Options per_round = o;
    per_round.samples = (o.samples + o.rounds - 1) / o.rounds;
    results.resize(modes.size());
    for (std::size_t r = 0; r < o.rounds; ++r) {
      for (std::size_t k = 0; k < modes.size(); ++k) {
        const std::size_t i = r % 2 == 0 ? k : modes.size() - 1 - k;
        const Security& sec = modes[i];
        spdlog::info("round {} of {}: {}", r + 1, o.rounds, sec.name());
        ModeResult m = run_mode(per_round, bin, domain,
                                dir / sec.name() / ("round" + std::to_string(r + 1)), sec);
        ModeResult& pooled = results[i];
        pooled.security = sec;
        for (auto [to, from] :
             {std::pair{&pooled.pipeline, &m.pipeline}, std::pair{&pooled.pingpong, &m.pingpong}}) {
          to->latency_ns.insert(to->latency_ns.end(), from->latency_ns.begin(),
                                from->latency_ns.end());
          to->missing += from->missing;
          to->note = from->note;
        }
      }
    }
    for (ModeResult& m : results) {
      m.p = summarize(m.pipeline.latency_ns);
      m.b = summarize(m.pingpong.latency_ns);
    }
  } catch (const std::exception& e) {
    spdlog::error("{} (logs in {})", e.what(), dir.string());
    return kFailed;
  }

  const std::string participant_profile = dds::ParticipantOptions{}.profile;
  const double wall_rate_hz = o.report_rate_hz * o.time_scale;
  bool pass = true;

  std::ostringstream t;
  t << "## Alongside latency benchmark\n\n"
    << "- pipeline: alongside-leader -> alongside-follower (" << kScenario
    << ", control 100 Hz) -> alongside-vessel; leader reports at " << number(o.report_rate_hz)
    << " Hz per scenario second, time scale " << number(o.time_scale) << " ("
    << number(wall_rate_hz)
    << " Hz wall). The leader's default is 10 Hz; 10,000 samples at 10 Hz would take 1000 s, so "
       "the benchmark raises the rate.\n"
    << "- pipeline figure: report source time (scenario time converted to the wall instant it was "
       "due) -> ThrustCommand arrival in the vessel's listener, system_clock; 2 hops + control "
       "step + the leader's publish wake-up lateness.\n"
    << "- ping-pong figure: alongside-pingpong round trip, PositionReport "
       "(position_report_writer/reader) out and ThrustCommand (thrust_command_writer/reader) "
       "back, steady_clock just before write -> ping's listener; 2 hops, at "
    << number(wall_rate_hz) << " Hz.\n"
    << "- security: " << (o.security == "both" ? "unsecured, then secured" : o.security)
    << "; unsecured: every process --insecure; secured: DDS Security (PKI-DH, "
       "Access-Permissions, AES-GCM-GMAC; make-pki.sh dev-fleet governance: position reports "
       "signed, commands encrypted), the fleet's identities for the pipeline, bench_ping / "
       "bench_ping_reader / bench_pong on the same topics for the ping-pong.\n"
    << "- " << o.rounds << " round(s) per mode"
    << (modes.size() > 1 ? ", the modes alternating (unsecured, secured, secured, unsecured, ...)"
                         : "")
    << ", samples pooled; " << o.warmup
    << " warm-up samples dropped at the start of each run; percentiles are "
       "nearest rank; in each run the two figures ran "
    << (o.concurrent ? "at the same time (same host conditions)" : "one after the other") << ".\n"
    << "- machine: nproc " << std::thread::hardware_concurrency() << ", CPU " << cpu_model()
    << ", kernel " << kernel() << "\n"
    << "- transport: participant profile " << participant_profile << " in " << o.profiles << ": "
    << transport_of(o.profiles, participant_profile) << "; DDS domain " << domain << "\n\n"
    << "| figure | samples | p50 (µs) | p90 (µs) | p99 (µs) | p99.9 (µs) | max (µs) |\n"
    << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const ModeResult& m : results) {
    const std::string n = m.security.name();
    t << row("pipeline, " + n + ": report -> command at vessel (2 hops + control step)", m.p)
      << row("bare ping-pong RTT, " + n + " (2 hops)", m.b) << "| difference, " << n
      << " (pipeline - ping-pong) | | " << us(m.p.p50 - m.b.p50) << " | " << us(m.p.p90 - m.b.p90)
      << " | " << us(m.p.p99 - m.b.p99) << " | " << us(m.p.p999 - m.b.p999) << " | "
      << us(m.p.max - m.b.max) << " |\n";
  }
  const ModeResult* off = nullptr;
  const ModeResult* on = nullptr;
  for (const ModeResult& m : results) (m.security.on() ? on : off) = &m;
  if (off && on) {
    t << ratio_row("ratio pipeline secured / unsecured", on->p, off->p)
      << ratio_row("ratio ping-pong secured / unsecured", on->b, off->b);
  }
  t << "\n";
  for (const ModeResult& m : results) {
    const std::int64_t diff_p99 = m.p.p99 - m.b.p99;
    const bool ok = static_cast<double>(diff_p99) * 1e-3 < o.target_us;
    pass = pass && ok;
    t << "- " << m.security.name() << ": missing: pipeline " << m.pipeline.missing << " "
      << m.pipeline.note << "; ping-pong " << m.pingpong.missing << " " << m.pingpong.note << "\n"
      << "- " << m.security.name() << ": target p99(pipeline) - p99(ping-pong) < "
      << number(o.target_us) << " µs: " << us(diff_p99) << " µs **" << (ok ? "PASS" : "FAIL")
      << "**\n";
  }
  if (off && on) {
    const double r99 = static_cast<double>(on->p.p99) / static_cast<double>(off->p.p99);
    const bool ok = r99 < o.security_ratio_target;
    pass = pass && ok;
    t << "- security target p99(secured pipeline) / p99(unsecured pipeline) < "
      << number(o.security_ratio_target) << ": " << ratio(on->p.p99, off->p.p99) << " (p50 "
      << ratio(on->p.p50, off->p.p50) << ") **" << (ok ? "PASS" : "FAIL") << "**\n";
  }
  std::cout << t.str() << std::flush;
  {
    std::ofstream table(dir / "table.md");
    table << t.str();
  }

  if (temporary) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  } else {
    spdlog::info("CSVs, logs and table.md in {}", dir.string());
  }
  return (o.require_target && !pass) ? kFailed : kOk;
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) { return alongside::bench::run(argc, argv); }
