// The follower at scale (issue 10, docs/scale.md): follower CPU per coordination pair at 50 Hz
// control for K = 1, 10, 100, 500 pairs in one real alongside-follower process. Prints a table
// and the growth of the CPU with K; target (issue 10): 100 pairs at 50 Hz within one core.
//
// Per K, on one claimed DDS domain (--domain, default 63), time scale 1 and one shared epoch
// (--epoch-unix-ns, the same for both processes), insecure (default partition):
//   alongside-follower  --rate-hz 50 --config t5.1 --insecure; K > 1: --pairs FILE, a pairs
//                       file (services/follower/pairs.proto) with pair i = leader MMSI
//                       201000000 + i, vessel 202000000 + i, leader_source REPORT; K = 1 without
//                       --pairs support (or --follower-mode single): --leader-mmsi /
//                       --vessel-mmsi. Each pair's estimator starts on its leader's initial pose
//                       (per-pair --set coordination.estimator.initial_pose.*).
//   this process        ONE DDS participant (profile alongside_participant_high_rate) that
//                       plays the K leaders and the K vessels:
//                         K leaders: PositionReport at --report-rate-hz (10, as alongside-leader)
//                           on topic alongside/position_report (profile position_report_writer),
//                           report k the state at t_k = k / rate, stamped epoch + t_k, sequence
//                           number k; leader i on a straight track north at --leader-speed-mps
//                           from its own lane of a grid (--lane-spacing-m), within the
//                           follower's speed and acceleration gates;
//                         K vessels: OwnShipState at --state-rate-hz (50, as alongside-vessel)
//                           kinematically on their station (the scenario's reference: d, gamma,
//                           alpha) with body velocity valid, so every pair is in formation and
//                           commands every control step;
//                         ThrustCommand (alongside/thrust_command) and CoordinationStatus
//                           (alongside/coordination_status) readers: commands received per
//                           vessel (and their last sequence number: the follower's steps) and
//                           each pair's last mode.
//                       The profiles are the deployment's (deploy/qos/alongside_profiles.xml):
//                       one writer per leader and per vessel (as separate processes have; or
//                       --shared-writers); the bench's command and status readers, which carry
//                       every pair's instance, get the same profiles with room for kMaxPairs
//                       instances (Fast DDS keeps 10 by default), derived at run time (bench_
//                       prefix, derived_profile()). --follower-profiles derived gives the
//                       follower the deployment file with such room in its per-pair endpoints
//                       (kPerPairEndpoints): without it, a follower with K > 10 starves.
// The bench waits (deadline --ready-timeout-s) until every pair has commanded, then a warm-up
// (--warmup-s, a time to pass) and the window (--window-s):
//   follower CPU      utime + stime of /proc/<pid>/stat (all threads) / window wall time, % of
//                     one core; per pair: / K; per pair-step: CPU s / commands received, us;
//   RSS               /proc/<pid>/status VmRSS at the end (max sampled every 0.25 s), VmHWM;
//   command rate      commands received per vessel / window, median and min over the pairs;
//                     follower steps per pair from the sequence numbers (its loop's rate);
//   command delay     reception time - source time of every command (time scale 1: wall
//                     seconds), median and 99th percentile: how late the loop is;
//   modes             pairs whose last CoordinationStatus says COORDINATING at the window's end;
//   bench CPU         this process's (it publishes K x 60 samples/s and competes for the cores).
// A row is INVALID when the median command rate is under 45 Hz or not every pair commanded in
// the window. Growth: log-log slopes d ln(CPU) / d ln(K) between consecutive valid K and a
// least-squares fit CPU = a + b K over the valid rows; then whether 100 pairs fit within one
// core (measured at K = 100, and from the fit).
//
//   alongside_follower_scale_bench [--pairs-list 1,10,100,500] [--warmup-s 10] [--window-s 30]
//       [--domain 63] [--follower BIN] [--follower-mode auto|pairs|single] [--config t5.1]
//       [--rate-hz 50] [--report-rate-hz 10] [--state-rate-hz 50] [--leader-speed-mps 0.1]
//       [--lane-spacing-m 100] [--ready-timeout-s S] [--follower-cpu C] [--json-out FILE]
//       [--follower-profiles deployment|derived] [--shared-writers] [--check] [--smoke]
//       [--keep] [--profiles FILE]
//
// --follower-mode auto: --pairs when the follower's --help offers it, else the single-pair
// follower for K = 1 (and K > 1 is skipped, said so in the table); single with K > 1: the
// single-pair follower follows pair 0 among K - 1 foreign ships (INVALID rows: the bench's load
// only). --smoke (the CTest run):
// K = 1, 4 s window, 2 s warm-up; checks that commands arrive and the figures are finite.
// Exit codes: 0 measured (and, with --check, 100 pairs fit in one core); 1 bad option or a run
// failed (a process died, the follower never commanded); 2 with --check, the target missed or
// not measured.

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/model/plant.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/fleet.h"
#include "services/common/ship.h"
#include "tests/common/test_domain.h"

#ifndef ALONGSIDE_FOLLOWER_BIN
#define ALONGSIDE_FOLLOWER_BIN "alongside-follower"
#endif
#ifndef ALONGSIDE_PROFILES_FILE
#define ALONGSIDE_PROFILES_FILE ""
#endif

extern char** environ;

namespace alongside::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;
using std::chrono::milliseconds;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Issue 10's target: 100 pairs at 50 Hz within one core.
constexpr std::size_t kTargetPairs = 100;
constexpr double kTargetCpuPercent = 100.0;
/// A row is valid only if the median command rate per pair is at least this (of 50 Hz).
constexpr double kValidMedianRateHz = 45.0;

/// MMSIs of pair i (fictitious, MID 201/202: not the fleet's 257 defaults).
constexpr std::uint32_t kLeaderMmsiBase = 201'000'000;
constexpr std::uint32_t kVesselMmsiBase = 202'000'000;
/// Lanes per row of the leaders' grid.
constexpr std::size_t kLanesPerRow = 25;
/// Room for every pair's instances in the bench's derived profiles.
constexpr std::size_t kMaxPairs = 2000;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitMissed = 2;

/// A run that cannot be measured (a process died, the follower never commanded, ...).
class BenchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class FollowerMode { kAuto, kPairs, kSingle };

struct Options {
  std::vector<std::size_t> pairs = {1, 10, 100, 500};
  double window_s = 30.0;
  double warmup_s = 10.0;
  int domain = 63;
  bool domain_given = false;
  std::string follower_bin = ALONGSIDE_FOLLOWER_BIN;
  FollowerMode mode = FollowerMode::kAuto;
  std::string config = "t5.1";
  double rate_hz = 50.0;
  double report_rate_hz = 10.0;
  double state_rate_hz = 50.0;
  double leader_speed_mps = 0.1;
  double lane_spacing_m = 100.0;
  double ready_timeout_s = 0.0;  // 0: 30 s + 0.1 s per pair
  int follower_cpu = -1;
  bool shared_writers = false;
  bool derived_follower_profiles = false;
  std::string json_out;
  bool check = false;
  bool smoke = false;
  bool keep = false;
  std::string profiles = ALONGSIDE_PROFILES_FILE;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The last `n` lines of `text`.
std::string tail(const std::string& text, std::size_t n) {
  std::size_t end = text.size();
  if (end > 0 && text[end - 1] == '\n') --end;
  std::size_t start = end;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t nl = start == 0 ? std::string::npos : text.rfind('\n', start - 1);
    if (nl == std::string::npos) return text.substr(0, end);
    start = nl;
  }
  return text.substr(start + 1, end - start - 1);
}

std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- child processes (as tests/bench/scale/monitor/monitor_scale_bench.cc) --------------------

/// Our environment without ALONGSIDE_* (no inherited security mode, identity, fault profile or
/// audit log location: the bench passes every option explicitly).
std::vector<std::string> child_environment() {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "ALONGSIDE_", 10) != 0) env.emplace_back(*e);
  }
  return env;
}

/// One real process: stdout and stderr to files in `dir`, SIGTERM to it if the bench dies
/// (PR_SET_PDEATHSIG), stopped (SIGTERM, then SIGKILL) when destroyed.
class Child {
 public:
  Child(std::string name, const std::vector<std::string>& argv, const fs::path& dir, int cpu)
      : name_(std::move(name)), out_(dir / (name_ + ".stdout")), err_(dir / (name_ + ".log")) {
    for (const auto& a : argv) command_ += (command_.empty() ? "" : " ") + a;
    const std::vector<std::string> env = child_environment();
    std::vector<char*> args, envp;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    const std::string out = out_.string(), err = err_.string();
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw BenchError("fork failed for " + name_ + ": " + std::strerror(errno));
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);
      const int in_fd = ::open("/dev/null", O_RDONLY);
      const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in_fd < 0 || out_fd < 0 || err_fd < 0) ::_exit(126);
      ::dup2(in_fd, 0);
      ::dup2(out_fd, 1);
      ::dup2(err_fd, 2);
      ::execve(args[0], args.data(), envp.data());
      ::_exit(127);
    }
    pid_ = pid;
    if (cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      if (::sched_setaffinity(pid_, sizeof set, &set) != 0) {
        spdlog::warn("cannot pin {} to cpu {}: {}", name_, cpu, std::strerror(errno));
      }
    }
    spdlog::info("started {} pid={} command=\"{}\"", name_, pid_, command_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (!code_) stop(milliseconds(5000));
  }

  pid_t pid() const { return pid_; }
  std::string log() const { return slurp(err_); }
  const fs::path& log_path() const { return err_; }

  bool running() {
    if (code_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) code_ = decode(status);
    return !code_;
  }

  /// SIGTERM, then SIGKILL after `grace`. @return its exit code (128 + signal if killed).
  int stop(milliseconds grace) {
    if (!running()) return *code_;
    ::kill(pid_, SIGTERM);
    const auto end = Clock::now() + grace;
    while (running() && Clock::now() < end) std::this_thread::sleep_for(milliseconds(20));
    if (running()) {
      spdlog::warn("{} pid={} still running {} ms after SIGTERM: SIGKILL", name_, pid_,
                   grace.count());
      killed_ = true;
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      code_ = decode(status);
    }
    return *code_;
  }
  bool killed() const { return killed_; }

  /// Throws BenchError (with its log's tail) if it has exited.
  void require_running() {
    if (running()) return;
    throw BenchError(name_ + " exited (code " + std::to_string(*code_) + "); last lines of " +
                     err_.string() + ":\n" + tail(log(), 15));
  }

 private:
  static int decode(int status) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  std::string name_;
  fs::path out_, err_;
  std::string command_;
  pid_t pid_ = -1;
  std::optional<int> code_;
  bool killed_ = false;
};

/// Runs `argv` to the end (stdout and stderr captured, at most `timeout`). @return the output.
std::string run_capture(const std::vector<std::string>& argv, const fs::path& dir,
                        milliseconds timeout) {
  Child c("probe", argv, dir, -1);
  const auto end = Clock::now() + timeout;
  while (c.running() && Clock::now() < end) std::this_thread::sleep_for(milliseconds(20));
  c.stop(milliseconds(1000));
  return slurp(dir / "probe.stdout") + slurp(dir / "probe.log");
}

// ---- /proc -----------------------------------------------------------------------------------

/// utime + stime of every thread of `pid` ("self" for this process), s.
double cpu_seconds(const std::string& pid) {
  static const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const std::string stat = slurp("/proc/" + pid + "/stat");
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos) return kNaN;
  std::istringstream in(stat.substr(close + 2));
  std::string field;
  double utime = kNaN, stime = kNaN;
  for (int f = 3; f <= 15 && in >> field; ++f) {
    if (f == 14) utime = std::strtod(field.c_str(), nullptr);
    if (f == 15) stime = std::strtod(field.c_str(), nullptr);
  }
  return (utime + stime) / ticks;
}

/// A "Key:   N kB" line of /proc/<pid>/status, MiB (NaN if absent).
double status_mib(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      return std::strtod(line.c_str() + key.size() + 1, nullptr) / 1024.0;
    }
  }
  return kNaN;
}

double load_average_1min() {
  std::ifstream in("/proc/loadavg");
  double l = kNaN;
  in >> l;
  return l;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown";
}

// ---- the DDS domain (as the monitor bench) ---------------------------------------------------

/// Holds <tmp>/alongside-test-domains/<domain>.lock (tests/common/test_domain.h's scheme).
class DomainClaim {
 public:
  /// @param required fail if `preferred` is held; else fall back to testing::test_domain().
  DomainClaim(int preferred, bool required) {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path dir = fs::path(tmp && *tmp ? tmp : "/tmp") / "alongside-test-domains";
    fs::create_directories(dir);
    const std::string path = (dir / (std::to_string(preferred) + ".lock")).string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
      domain_ = preferred;
      return;
    }
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    if (required) {
      throw BenchError("--domain " + std::to_string(preferred) + ": held by another process (" +
                       path + ")");
    }
    domain_ = testing::test_domain();
    spdlog::warn("domain {} is held by another process ({}); using domain {}", preferred, path,
                 domain_);
  }
  DomainClaim(const DomainClaim&) = delete;
  DomainClaim& operator=(const DomainClaim&) = delete;
  ~DomainClaim() {
    if (fd_ >= 0) ::close(fd_);
  }
  int domain() const { return domain_; }

 private:
  int fd_ = -1;
  int domain_ = 0;
};

// ---- the bench's derived profiles ------------------------------------------------------------

/// The deployment profile `name` (a <data_writer> or <data_reader> element of the profiles
/// file `xml`) renamed bench_<name>, with a resourceLimitsQos for kMaxPairs instances of its
/// history depth if it has none (Fast DDS's default is 10 instances: one writer or reader of
/// the bench carries every pair's instance). Everything else -- reliability, deadline,
/// liveliness, lifespan, heartbeat -- stays the deployment's, so matching is the same.
/// @throws BenchError if the element is not in `xml`.
std::string derived_profile(const std::string& xml, const std::string& kind,
                            const std::string& name, const std::string& prefix = "bench_") {
  const std::string open = "<" + kind + " profile_name=\"" + name + "\">";
  const std::string close = "</" + kind + ">";
  const std::size_t begin = xml.find(open);
  const std::size_t end = begin == std::string::npos ? begin : xml.find(close, begin);
  if (end == std::string::npos) {
    throw BenchError("profile " + name + " (" + kind + ") not found in the profiles file");
  }
  std::string block = xml.substr(begin, end + close.size() - begin);
  block.replace(0, open.size(), "<" + kind + " profile_name=\"" + prefix + name + "\">");
  if (block.find("<resourceLimitsQos>") == std::string::npos) {
    std::size_t depth = 1;
    const std::size_t d = block.find("<depth>");
    if (d != std::string::npos) depth = std::strtoul(block.c_str() + d + 7, nullptr, 10);
    depth = std::max<std::size_t>(depth, 1);
    const std::size_t history_end = block.find("</historyQos>");
    if (history_end == std::string::npos) {
      throw BenchError("profile " + name + " has no historyQos inside <topic>");
    }
    const std::string limits =
        "\n        <resourceLimitsQos><max_samples>" + std::to_string(kMaxPairs * depth) +
        "</max_samples><max_instances>" + std::to_string(kMaxPairs) +
        "</max_instances><max_samples_per_instance>" + std::to_string(depth) +
        "</max_samples_per_instance><allocated_samples>16</allocated_samples>"
        "</resourceLimitsQos>";
    block.insert(history_end + std::string("</historyQos>").size(), limits);
  }
  return block;
}

/// The follower's endpoints that carry one instance per pair (vessel MMSI) in one DDS
/// participant, and have Fast DDS's default of 10 instances in the deployment's profiles.
constexpr std::pair<const char*, const char*> kPerPairEndpoints[] = {
    {"data_reader", "own_ship_state_reader"},      {"data_writer", "thrust_command_writer"},
    {"data_writer", "coordination_status_writer"}, {"data_reader", "coordination_status_reader"},
    {"data_reader", "station_setpoint_reader"},
};

/// --follower-profiles derived: the deployment file `profiles` with room for kMaxPairs
/// instances (derived_profile, names kept) in the kPerPairEndpoints, written to `out`.
/// @throws BenchError.
void write_follower_profiles(const std::string& profiles, const fs::path& out) {
  std::string xml = slurp(profiles);
  for (const auto& [kind, name] : kPerPairEndpoints) {
    const std::string open = std::string("<") + kind + " profile_name=\"" + name + "\">";
    const std::string close = std::string("</") + kind + ">";
    const std::size_t begin = xml.find(open);
    const std::size_t end = begin == std::string::npos ? begin : xml.find(close, begin);
    if (end == std::string::npos) {
      throw BenchError(std::string("profile ") + name + " not found in " + profiles);
    }
    xml.replace(begin, end + close.size() - begin, derived_profile(xml, kind, name, ""));
  }
  std::ofstream f(out, std::ios::trunc);
  f << xml;
  if (!f) throw BenchError("cannot write " + out.string());
}

/// Writes the bench's derived profiles (derived_profile) of the deployment file `profiles` to
/// `out` and loads them into this process's Fast DDS (profiles are process-wide; the bench's
/// Participant then loads the deployment file itself). @throws BenchError.
void load_bench_profiles(const std::string& profiles, const fs::path& out) {
  const std::string xml = slurp(profiles);
  std::string doc =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
      "<!-- Derived by alongside_follower_scale_bench from " +
      profiles +
      ": the deployment's profiles with room for every pair's instance. -->\n"
      "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n  <profiles>\n";
  for (const auto& [kind, name] : {std::pair{"data_writer", "own_ship_state_writer"},
                                   {"data_writer", "position_report_writer"},
                                   {"data_reader", "thrust_command_reader"},
                                   {"data_reader", "coordination_status_reader"}}) {
    doc += "    " + derived_profile(xml, kind, name) + "\n";
  }
  doc += "  </profiles>\n</dds>\n";
  {
    std::ofstream f(out, std::ios::trunc);
    f << doc;
    if (!f) throw BenchError("cannot write " + out.string());
  }
  auto* factory = eprosima::fastdds::dds::DomainParticipantFactory::get_instance();
  using eprosima::fastrtps::types::ReturnCode_t;
  if (factory->load_profiles() != ReturnCode_t::RETCODE_OK ||
      factory->load_XML_profiles_file(out.string()) != ReturnCode_t::RETCODE_OK) {
    throw BenchError("Fast DDS refused the bench's derived profiles " + out.string());
  }
}

// ---- the simulated fleet ---------------------------------------------------------------------

/// Pair i's leader: straight north at speed_mps from its lane's start, heading 0 (north).
struct Lane {
  Eigen::Vector2d start_n_m;  ///< [N, E] at t = 0, m
};

Lane lane_of(std::size_t i, double spacing_m) {
  return Lane{Eigen::Vector2d(static_cast<double>(i / kLanesPerRow) * spacing_m,
                              static_cast<double>(i % kLanesPerRow) * spacing_m)};
}

/// The leader's state at t_s (NED: eta_n = [N, E, psi], nu_b = [u, v, r]).
model::VesselState leader_state(const Lane& lane, double speed_mps, double t_s) {
  model::VesselState x;
  x.eta_n = Eigen::Vector3d(lane.start_n_m.x() + speed_mps * t_s, lane.start_n_m.y(), 0.0);
  x.nu_b = Eigen::Vector3d(speed_mps, 0.0, 0.0);
  return x;
}

/// The vessel on its station: x_r = x_m + R(psi_m) [d cos g, d sin g], psi_r = psi_m + alpha,
/// moving with the leader (no turn: the NED velocity is the leader's), body velocity
/// nu_b = R(psi_r)^T eta_dot_n.
model::VesselState station_state(const model::VesselState& leader, double d_m, double gamma_rad,
                                 double alpha_rad) {
  const double psi_m = leader.eta_n.z();
  const double c = std::cos(psi_m), s = std::sin(psi_m);
  const Eigen::Vector2d offset_b(d_m * std::cos(gamma_rad), d_m * std::sin(gamma_rad));
  const Eigen::Vector2d offset_n(c * offset_b.x() - s * offset_b.y(),
                                 s * offset_b.x() + c * offset_b.y());
  model::VesselState x;
  const double psi_r = psi_m + alpha_rad;
  x.eta_n =
      Eigen::Vector3d(leader.eta_n.x() + offset_n.x(), leader.eta_n.y() + offset_n.y(), psi_r);
  const Eigen::Vector3d v_n = leader.eta_dot_n();
  const double cr = std::cos(psi_r), sr = std::sin(psi_r);
  x.nu_b = Eigen::Vector3d(cr * v_n.x() + sr * v_n.y(), -sr * v_n.x() + cr * v_n.y(), 0.0);
  return x;
}

/// What the readers count, per pair (index = MMSI - base), from the Fast DDS listener threads.
struct PairCounters {
  explicit PairCounters(std::size_t k)
      : commands(k), last_seq(k), last_mode(k), follower_id(k), statuses(k) {
    for (std::size_t i = 0; i < k; ++i) {
      commands[i] = 0;
      last_seq[i] = 0;
      last_mode[i] = 0;
      follower_id[i] = 0;
      statuses[i] = 0;
    }
  }
  std::vector<std::atomic<std::uint64_t>> commands;
  std::vector<std::atomic<std::uint64_t>> last_seq;  ///< the newest command's sequence number
  std::vector<std::atomic<std::uint32_t>> last_mode;
  std::vector<std::atomic<std::uint32_t>> follower_id;
  std::vector<std::atomic<std::uint64_t>> statuses;
  std::atomic<std::uint64_t> foreign{0};  ///< commands or statuses for MMSIs not ours

  /// Command delays (reception - source time, ns) while recording.
  std::mutex delay_mutex;
  bool recording = false;
  std::vector<std::int64_t> delays_ns;
};

using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using StateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using CommandReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;

/// The K leaders and K vessels of one run, and the readers, on one participant; publishes from
/// its own thread on the shared scaled clock until destroyed.
class Fleet {
 public:
  struct Station {
    double distance_m = 1.0, bearing_rad = -std::numbers::pi / 2, heading_offset_rad = 0.0;
  };

  Fleet(const Options& o, int domain, std::size_t k, std::int64_t epoch_unix_ns, Station station)
      : o_(o),
        k_(k),
        station_(station),
        counters_(k),
        frame_(ais::GeoPoint{service::kDefaultOriginLatDeg, service::kDefaultOriginLonDeg}),
        clock_(1.0, service::unix_ns_time_point(epoch_unix_ns)),
        epoch_unix_ns_(epoch_unix_ns) {
    dds::ParticipantOptions po;
    po.domain_id = domain;
    po.profiles_file = o.profiles;
    po.profile = "alongside_participant_high_rate";
    po.insecure = true;
    participant_.emplace(po);
    // Per ship (the default): one writer per leader and per vessel, with the deployment's
    // profiles, as K leader and K vessel processes have. Shared: one writer per topic carrying
    // every ship's instance (bench_* profiles); cheaper to create, but Fast DDS 2.9 scans every
    // instance of a writer with a deadline on each write (DataWriterHistory::get_next_deadline),
    // O(K) per sample, which makes the bench itself the bottleneck at K = 500.
    const std::size_t writers = o.shared_writers ? 1 : k;
    for (std::size_t i = 0; i < writers; ++i) {
      reports_.push_back(std::make_unique<PositionWriter>(
          *participant_, service::topics::kPositionReport,
          o.shared_writers ? "bench_position_report_writer" : "position_report_writer"));
      states_.push_back(std::make_unique<StateWriter>(
          *participant_, service::topics::kOwnShipState,
          o.shared_writers ? "bench_own_ship_state_writer" : "own_ship_state_writer"));
    }
    commands_.emplace(
        *participant_, service::topics::kThrustCommand, "bench_thrust_command_reader",
        dds::Partitions{},
        CommandReader::OriginCallback(
            [this](const dds::ThrustCommand& c, const dds::SampleOrigin& origin) {
              const std::int64_t i = static_cast<std::int64_t>(c.vessel_mmsi()) - kVesselMmsiBase;
              if (i < 0 || i >= static_cast<std::int64_t>(k_)) {
                counters_.foreign.fetch_add(1);
                return;
              }
              const auto u = static_cast<std::size_t>(i);
              counters_.commands[u].fetch_add(1, std::memory_order_relaxed);
              counters_.last_seq[u].store(c.sequence_number(), std::memory_order_relaxed);
              counters_.follower_id[u].store(c.follower_id(), std::memory_order_relaxed);
              std::lock_guard<std::mutex> lock(counters_.delay_mutex);
              if (counters_.recording) {
                counters_.delays_ns.push_back(origin.reception_timestamp_ns - c.source_time_ns());
              }
            }));
    statuses_.emplace(
        *participant_, service::topics::kCoordinationStatus, "bench_coordination_status_reader",
        dds::Partitions{}, StatusReader::Callback([this](const dds::CoordinationStatus& s) {
          const std::int64_t i = static_cast<std::int64_t>(s.vessel_mmsi()) - kVesselMmsiBase;
          if (i < 0 || i >= static_cast<std::int64_t>(k_)) {
            counters_.foreign.fetch_add(1);
            return;
          }
          const auto u = static_cast<std::size_t>(i);
          counters_.last_mode[u].store(static_cast<std::uint32_t>(s.mode()),
                                       std::memory_order_relaxed);
          counters_.statuses[u].fetch_add(1, std::memory_order_relaxed);
        }));
    thread_ = std::thread([this] { publish(); });
  }
  Fleet(const Fleet&) = delete;
  Fleet& operator=(const Fleet&) = delete;
  ~Fleet() {
    clock_.stop();
    if (thread_.joinable()) thread_.join();
  }

  PairCounters& counters() { return counters_; }
  std::uint64_t write_failed() const { return write_failed_.load(); }
  std::uint64_t published() const { return published_.load(); }
  /// Ticks skipped: the publisher was behind its grid by more than one state period.
  std::uint64_t late_ticks() const { return late_ticks_.load(); }

 private:
  /// Tick j at t_j = j / state_rate: every vessel's OwnShipState; every leader's report when
  /// t_j is on the report grid (k / report_rate).
  void publish() {
    const auto state_period_ns = static_cast<std::int64_t>(std::llround(1e9 / o_.state_rate_hz));
    const auto report_period_ns = static_cast<std::int64_t>(std::llround(1e9 / o_.report_rate_hz));
    std::vector<Lane> lanes;
    for (std::size_t i = 0; i < k_; ++i) lanes.push_back(lane_of(i, o_.lane_spacing_m));
    std::int64_t next_report_ns = 0;
    std::uint64_t report_seq = 0;
    bool warned = false;
    for (std::int64_t j = 0;; ++j) {
      if (!clock_.sleep_until_scenario(j * state_period_ns)) return;
      // Behind by more than a period (the machine is loaded): skip to the current tick rather
      // than publish stale samples (counted; the follower sees the gap as lost samples).
      if (const std::int64_t now_j = clock_.now_ns() / state_period_ns; now_j > j) {
        late_ticks_.fetch_add(static_cast<std::uint64_t>(now_j - j));
        j = now_j;
      }
      const std::int64_t t_ns = j * state_period_ns;
      const double t_s = static_cast<double>(t_ns) * 1e-9;
      const std::int64_t stamp_ns = epoch_unix_ns_ + t_ns;
      const bool report_due = t_ns >= next_report_ns;
      if (report_due) next_report_ns += report_period_ns;
      for (std::size_t i = 0; i < k_; ++i) {
        const model::VesselState leader = leader_state(lanes[i], o_.leader_speed_mps, t_s);
        if (report_due) {
          const ais::Result<ais::PositionReport> r = ais::encode(service::position_fix(
              leader, frame_, kLeaderMmsiBase + static_cast<std::uint32_t>(i), report_seq, stamp_ns,
              ais::NavigationStatus::kUnderWayUsingEngine));
          write(r, *reports_[o_.shared_writers ? 0 : i], warned);
        }
        const model::VesselState v = station_state(
            leader, station_.distance_m, station_.bearing_rad, station_.heading_offset_rad);
        ais::OwnShipFix fix;
        fix.position = service::position_fix(
            v, frame_, kVesselMmsiBase + static_cast<std::uint32_t>(i),
            static_cast<std::uint64_t>(j), stamp_ns, ais::NavigationStatus::kUnderWayUsingEngine);
        fix.velocity_uv_b_mps = Eigen::Vector2d(v.nu_b.x(), v.nu_b.y());
        fix.yaw_rate_radps = v.nu_b.z();
        write(ais::encode(fix), *states_[o_.shared_writers ? 0 : i], warned);
      }
      if (report_due) ++report_seq;
    }
  }

  template <typename Plain, typename W>
  void write(const ais::Result<Plain>& sample, W& writer, bool& warned) {
    if (sample && writer.write(dds::to_dds(sample.value()))) {
      published_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    write_failed_.fetch_add(1);
    if (!warned) {
      spdlog::warn("publish failed topic={} ({})", writer.topic(),
                   sample ? std::string("Fast DDS refused the sample") : sample.error().message());
      warned = true;
    }
  }

  const Options& o_;
  std::size_t k_;
  Station station_;
  PairCounters counters_;
  ais::LocalNedFrame frame_;
  dds::ScaledClock clock_;
  std::int64_t epoch_unix_ns_;
  std::optional<dds::Participant> participant_;
  std::vector<std::unique_ptr<PositionWriter>> reports_;
  std::vector<std::unique_ptr<StateWriter>> states_;
  std::optional<CommandReader> commands_;
  std::optional<StatusReader> statuses_;
  std::atomic<std::uint64_t> write_failed_{0}, published_{0}, late_ticks_{0};
  std::thread thread_;
};

// ---- one measurement -------------------------------------------------------------------------

/// v with `decimals` decimals, "n/a" if not finite.
std::string fmt_num(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

struct Row {
  std::size_t pairs = 0;
  std::string follower_mode;  ///< "pairs" or "single"
  bool skipped = false;       ///< not run (no --pairs support)
  double window_s = kNaN;
  double follower_cpu_pct = kNaN;
  double cpu_per_pair_pct = kNaN;
  double us_per_pair_step = kNaN;
  double rss_mib = kNaN, rss_max_mib = kNaN, hwm_mib = kNaN;
  double rate_median_hz = kNaN, rate_min_hz = kNaN;
  double steps_median_hz = kNaN;  ///< the follower's steps per pair (sequence numbers)
  double delay_p50_ms = kNaN, delay_p99_ms = kNaN;
  std::size_t pairs_commanding = 0;    ///< pairs with commands in the window
  std::size_t pairs_coordinating = 0;  ///< last status COORDINATING at the window's end
  double ready_s = kNaN;  ///< wall s from the follower's start to every pair commanding
  double bench_cpu_pct = kNaN;
  std::uint64_t bench_write_failed = 0;
  std::uint64_t bench_late_ticks = 0;
  std::size_t follower_warnings = 0;  ///< "[warning]" / "[error]" lines in the follower's log
  double load_1min = kNaN;
  bool valid = false;
  std::string invalid_reason;
};

/// Nearest-rank percentile p in [0, 100] of `v` (sorted in place); NaN if empty.
template <typename T>
double percentile(std::vector<T>& v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return static_cast<double>(v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)]);
}

/// Sleeps in 100 ms steps until `done` holds or timeout_s passes, checking that `child` lives.
bool wait_for(const std::function<bool()>& done, double timeout_s, Child& child) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
  for (;;) {
    child.require_running();
    if (done()) return true;
    if (Clock::now() >= end) return false;
    std::this_thread::sleep_for(milliseconds(100));
  }
}

std::size_t count_warnings(const std::string& log) {
  std::size_t n = 0;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find("dds security OFF") != std::string::npos) continue;  // asked for: --insecure
    if (line.find(" warning ") != std::string::npos || line.find(" error ") != std::string::npos ||
        line.find("[warning]") != std::string::npos || line.find("[error]") != std::string::npos) {
      ++n;
    }
  }
  return n;
}

class Bench {
 public:
  Bench(const Options& o, int domain, fs::path dir, bool pairs_supported, Fleet::Station station,
        std::string follower_profiles)
      : o_(o),
        domain_(domain),
        dir_(std::move(dir)),
        pairs_supported_(pairs_supported),
        station_(station),
        follower_profiles_(std::move(follower_profiles)) {}

  /// One K. @throws BenchError.
  Row run(std::size_t k) {
    Row row;
    row.pairs = k;
    const bool use_pairs =
        o_.mode == FollowerMode::kPairs || (o_.mode == FollowerMode::kAuto && pairs_supported_);
    row.follower_mode = use_pairs ? "pairs" : "single";
    // The single-pair follower with K > 1 (--follower-mode single only): it follows pair 0, the
    // other K - 1 leaders and vessels are foreign ships on its topics (counted, dropped). Not a
    // K-pair figure (the row is INVALID), but the bench's own load at K is the same.
    const bool single_of_many = !use_pairs && k > 1;
    if (single_of_many && o_.mode == FollowerMode::kAuto) {
      row.skipped = true;
      row.invalid_reason = "not run: the follower has no --pairs";
      spdlog::warn("K={} skipped: {} has no --pairs (single-pair follower: K = 1 only)", k,
                   o_.follower_bin);
      return row;
    }
    const fs::path dir = dir_ / ("k" + std::to_string(k));
    fs::create_directories(dir);
    const double ready_timeout_s =
        o_.ready_timeout_s > 0.0 ? o_.ready_timeout_s : 30.0 + 0.1 * static_cast<double>(k);
    const double guard_s = 5.0 + ready_timeout_s + o_.warmup_s + o_.window_s + 60.0;
    const std::int64_t epoch_ns = unix_now_ns() + 2'000'000'000;

    std::vector<std::string> argv = {o_.follower_bin,
                                     "--config",
                                     o_.config,
                                     "--rate-hz",
                                     fmt_hz(o_.rate_hz),
                                     "--domain",
                                     std::to_string(domain_),
                                     "--insecure",
                                     "--profiles",
                                     follower_profiles_,
                                     "--time-scale",
                                     "1",
                                     "--epoch-unix-ns",
                                     std::to_string(epoch_ns),
                                     "--duration-s",
                                     std::to_string(guard_s),
                                     "--log-level",
                                     "info"};
    if (use_pairs) {
      const fs::path pairs_file = dir / "pairs.pbtxt";
      write_pairs_file(pairs_file, k);
      argv.insert(argv.end(), {"--pairs", pairs_file.string()});
    } else {
      argv.insert(argv.end(), {"--leader-mmsi", std::to_string(kLeaderMmsiBase), "--vessel-mmsi",
                               std::to_string(kVesselMmsiBase)});
      for (const std::string& s : estimator_start(0)) argv.insert(argv.end(), {"--set", s});
    }

    spdlog::info("run pairs={} mode={} domain={} dir={}", k, row.follower_mode, domain_,
                 dir.string());
    Fleet fleet(o_, domain_, k, epoch_ns, station_);
    PairCounters& c = fleet.counters();
    const auto start = Clock::now();
    Child follower("follower", argv, dir, o_.follower_cpu);

    // Every pair commands (or the deadline passes: the row is then INVALID, still measured).
    const std::size_t commanding_pairs = single_of_many ? 1 : k;
    const auto all_commanding = [&] {
      for (std::size_t i = 0; i < commanding_pairs; ++i) {
        if (c.commands[i].load() == 0) return false;
      }
      return true;
    };
    if (wait_for(all_commanding, ready_timeout_s, follower)) {
      row.ready_s = std::chrono::duration<double>(Clock::now() - start).count();
      spdlog::info("every pair commands pairs={} after_s={:.1f}", k, row.ready_s);
    } else {
      std::size_t n = 0;
      for (std::size_t i = 0; i < k; ++i) n += c.commands[i].load() > 0 ? 1 : 0;
      if (n == 0) {
        throw BenchError("no ThrustCommand from the follower within " +
                         std::to_string(ready_timeout_s) + " s (K=" + std::to_string(k) +
                         "); last lines of its log:\n" + tail(follower.log(), 15));
      }
      spdlog::warn("only {} of {} pairs command after {:.0f} s: measuring anyway (INVALID row)", n,
                   k, ready_timeout_s);
    }

    wait_for([] { return false; }, o_.warmup_s, follower);

    // ---- the window --------------------------------------------------------------------------
    std::vector<std::uint64_t> n0(k), s0(k);
    const auto snapshot = [&](std::vector<std::uint64_t>& n, std::vector<std::uint64_t>& s) {
      for (std::size_t i = 0; i < k; ++i) {
        n[i] = c.commands[i].load();
        s[i] = c.last_seq[i].load();
      }
    };
    {
      std::lock_guard<std::mutex> lock(c.delay_mutex);
      c.delays_ns.clear();
      c.delays_ns.reserve(
          static_cast<std::size_t>(static_cast<double>(k) * o_.rate_hz * (o_.window_s + 2.0)));
      c.recording = true;
    }
    const std::string pid = std::to_string(follower.pid());
    const auto t0 = Clock::now();
    snapshot(n0, s0);
    const double cpu0 = cpu_seconds(pid);
    const double self0 = cpu_seconds("self");
    const std::uint64_t late0 = fleet.late_ticks();
    row.rss_max_mib = status_mib(follower.pid(), "VmRSS");
    const auto end = t0 + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(o_.window_s));
    while (Clock::now() < end) {
      follower.require_running();
      std::this_thread::sleep_for(std::min<Clock::duration>(
          milliseconds(250),
          std::max<Clock::duration>(Clock::duration::zero(), end - Clock::now())));
      row.rss_max_mib = std::fmax(row.rss_max_mib, status_mib(follower.pid(), "VmRSS"));
    }
    const double cpu1 = cpu_seconds(pid);
    const double self1 = cpu_seconds("self");
    std::vector<std::uint64_t> n1(k), s1(k);
    snapshot(n1, s1);
    row.window_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::vector<std::int64_t> delays;
    {
      std::lock_guard<std::mutex> lock(c.delay_mutex);
      c.recording = false;
      delays.swap(c.delays_ns);
    }
    row.rss_mib = status_mib(follower.pid(), "VmRSS");
    row.rss_max_mib = std::fmax(row.rss_max_mib, row.rss_mib);
    row.hwm_mib = status_mib(follower.pid(), "VmHWM");
    row.load_1min = load_average_1min();
    follower.require_running();

    std::vector<double> rates, steps;
    std::uint64_t commands = 0;
    for (std::size_t i = 0; i < k; ++i) {
      const std::uint64_t got = n1[i] - n0[i];
      commands += got;
      rates.push_back(static_cast<double>(got) / row.window_s);
      steps.push_back(
          s1[i] >= s0[i] && s0[i] > 0 ? static_cast<double>(s1[i] - s0[i]) / row.window_s : 0.0);
      row.pairs_commanding += got > 0 ? 1 : 0;
      row.pairs_coordinating +=
          c.last_mode[i].load() == static_cast<std::uint32_t>(ais::CoordinationMode::kCoordinating)
              ? 1
              : 0;
    }
    row.rate_median_hz = percentile(rates, 50.0);
    row.rate_min_hz = rates.empty() ? kNaN : rates.front();  // sorted by percentile()
    row.steps_median_hz = percentile(steps, 50.0);
    row.delay_p50_ms = percentile(delays, 50.0) * 1e-6;
    row.delay_p99_ms = percentile(delays, 99.0) * 1e-6;
    row.follower_cpu_pct = 100.0 * (cpu1 - cpu0) / row.window_s;
    row.cpu_per_pair_pct = row.follower_cpu_pct / static_cast<double>(k);
    row.us_per_pair_step =
        commands > 0 ? (cpu1 - cpu0) / static_cast<double>(commands) * 1e6 : kNaN;
    row.bench_cpu_pct = 100.0 * (self1 - self0) / row.window_s;
    row.bench_write_failed = fleet.write_failed();
    row.bench_late_ticks = fleet.late_ticks() - late0;

    std::vector<std::string> why;
    if (single_of_many) why.push_back("single-pair follower: it follows pair 0 only");
    if (!(row.rate_median_hz >= kValidMedianRateHz)) {
      why.push_back("median command rate " + fmt_num(row.rate_median_hz, 1) + " Hz < " +
                    fmt_num(kValidMedianRateHz, 0));
    }
    if (row.pairs_commanding < k) {
      why.push_back(std::to_string(k - row.pairs_commanding) + " of " + std::to_string(k) +
                    " pairs sent no command in the window");
    }
    row.valid = why.empty();
    for (const std::string& w : why)
      row.invalid_reason += (row.invalid_reason.empty() ? "" : "; ") + w;

    // ---- stop ----------------------------------------------------------------------------------
    const int code = follower.stop(milliseconds(20000));
    row.follower_warnings = count_warnings(follower.log());
    if (follower.killed()) clean_shared_memory();
    if (code != 0) {
      throw BenchError("the follower exited with code " + std::to_string(code) +
                       " after SIGTERM (expected 0); last lines of its log:\n" +
                       tail(follower.log(), 10));
    }
    spdlog::info(
        "measured pairs={} window_s={:.1f} follower_cpu_pct={:.1f} us_per_pair_step={:.1f} "
        "rss_mib={:.1f} rate_median_hz={:.1f} rate_min_hz={:.1f} coordinating={} "
        "bench_cpu_pct={:.1f} load={:.2f}{}",
        k, row.window_s, row.follower_cpu_pct, row.us_per_pair_step, row.rss_mib,
        row.rate_median_hz, row.rate_min_hz, row.pairs_coordinating, row.bench_cpu_pct,
        row.load_1min, row.valid ? "" : " INVALID: " + row.invalid_reason);
    return row;
  }

 private:
  static std::string fmt_hz(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  /// --set overrides that start pair i's estimator on its leader's initial pose.
  std::vector<std::string> estimator_start(std::size_t i) const {
    const Lane lane = lane_of(i, o_.lane_spacing_m);
    return {"coordination.estimator.initial_pose.north_m=" + fmt_num(lane.start_n_m.x(), 3),
            "coordination.estimator.initial_pose.east_m=" + fmt_num(lane.start_n_m.y(), 3),
            "coordination.estimator.initial_pose.heading_rad=0"};
  }

  /// services/follower/pairs.proto, text format: K pairs, each its own leader and vessel.
  void write_pairs_file(const fs::path& path, std::size_t k) const {
    std::ofstream f(path, std::ios::trunc);
    f << "# alongside_follower_scale_bench: " << k
      << " pairs, leader 201000000 + i, vessel 202000000 + i\n";
    for (std::size_t i = 0; i < k; ++i) {
      f << "pair { name: \"p" << i << "\" leader_mmsi: " << kLeaderMmsiBase + i
        << " vessel_mmsi: " << kVesselMmsiBase + i << " leader_source: LEADER_SOURCE_REPORT";
      const std::vector<std::string> sets = estimator_start(i);
      f << " set: [";
      for (std::size_t j = 0; j < sets.size(); ++j) f << (j ? ", " : "") << '"' << sets[j] << '"';
      f << "] }\n";
    }
    if (!f) throw BenchError("cannot write " + path.string());
  }

  /// Shared-memory segments a SIGKILLed process left behind (fastdds-notes.md).
  static void clean_shared_memory() {
    spdlog::warn("a process was killed: fastdds shm clean");
    const int rc = std::system("fastdds shm clean >/dev/null 2>&1");
    if (rc != 0) spdlog::warn("fastdds shm clean exited with {}", rc);
  }

  const Options& o_;
  int domain_;
  fs::path dir_;
  bool pairs_supported_;
  Fleet::Station station_;
  std::string follower_profiles_;
};

// ---- the report ------------------------------------------------------------------------------

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// d ln(b) / d ln(K): 1 linear, 2 quadratic (NaN unless both are positive).
double slope(double a, double b, std::size_t ka, std::size_t kb) {
  if (!(a > 0.0) || !(b > 0.0) || ka == 0 || kb <= ka) return kNaN;
  return std::log(b / a) / std::log(static_cast<double>(kb) / static_cast<double>(ka));
}

std::string growth_word(double s) {
  if (!std::isfinite(s)) return "n/a";
  if (s < 0.3) return "flat";
  if (s < 0.8) return "sublinear";
  if (s < 1.25) return "linear";
  if (s < 1.75) return "superlinear";
  return "quadratic or worse";
}

/// Least squares y = a + b x. @return {a, b} (NaN with fewer than 2 distinct x).
std::pair<double, double> linear_fit(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<double>(x.size());
  if (x.size() < 2) return {kNaN, kNaN};
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double den = n * sxx - sx * sx;
  if (!(std::fabs(den) > 0.0)) return {kNaN, kNaN};
  const double b = (n * sxy - sx * sy) / den;
  return {(sy - b * sx) / n, b};
}

int report(const Options& o, int domain, const std::vector<Row>& rows) {
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf(
      "\nalongside-follower at scale: K pairs at %s Hz control, leaders' reports %s Hz, vessels' "
      "states %s Hz, scenario %s, time scale 1, INSECURE (--insecure), domain %d, %s s windows "
      "after %s s warm-up%s\nfollower profiles: %s; bench writers: %s\nmachine: %u cores (%s); "
      "load "
      "average (1 min) at the end %s\n\n",
      fmt_num(o.rate_hz, 0).c_str(), fmt_num(o.report_rate_hz, 0).c_str(),
      fmt_num(o.state_rate_hz, 0).c_str(), o.config.c_str(), domain, fmt_num(o.window_s, 0).c_str(),
      fmt_num(o.warmup_s, 0).c_str(), o.smoke ? " (smoke)" : "",
      o.derived_follower_profiles
          ? "DERIVED (deployment's + room for 2000 instances per per-pair endpoint)"
          : "deployment's as they are",
      o.shared_writers ? "one per topic (shared)" : "one per ship", cores, cpu_model().c_str(),
      fmt_num(load_average_1min(), 2).c_str());
  std::printf(
      "| K | follower | CPU (%% of 1 core) | CPU per pair (%%) | us per pair-step | RSS (MiB) | "
      "VmHWM (MiB) | commands/s per pair median / min | steps/s median | command delay p50 / "
      "p99 (ms) | pairs commanding | coordinating | bench CPU (%%) | load 1 min | valid |\n"
      "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  for (const Row& r : rows) {
    if (r.skipped) {
      std::printf("| %zu | - | | | | | | | | | | | | | %s |\n", r.pairs, r.invalid_reason.c_str());
      continue;
    }
    std::printf(
        "| %zu | %s | %s | %s | %s | %s | %s | %s / %s | %s | %s / %s | %zu / %zu | %zu | %s | %s "
        "| %s |\n",
        r.pairs, r.follower_mode.c_str(), fmt_num(r.follower_cpu_pct, 1).c_str(),
        fmt_num(r.cpu_per_pair_pct, 3).c_str(), fmt_num(r.us_per_pair_step, 1).c_str(),
        fmt_num(r.rss_mib, 1).c_str(), fmt_num(r.hwm_mib, 1).c_str(),
        fmt_num(r.rate_median_hz, 1).c_str(), fmt_num(r.rate_min_hz, 1).c_str(),
        fmt_num(r.steps_median_hz, 1).c_str(), fmt_num(r.delay_p50_ms, 2).c_str(),
        fmt_num(r.delay_p99_ms, 2).c_str(), r.pairs_commanding, r.pairs, r.pairs_coordinating,
        fmt_num(r.bench_cpu_pct, 1).c_str(), fmt_num(r.load_1min, 2).c_str(),
        r.valid ? "yes" : ("INVALID: " + r.invalid_reason).c_str());
  }
  std::printf(
      "\nCPU: utime + stime of the follower (/proc/<pid>/stat) over the window; per pair-step: "
      "follower CPU s / commands received. commands/s: received by this process per vessel; "
      "steps/s: the follower's steps per pair (command sequence numbers). delay: reception - "
      "source time of each command. bench CPU: this process (K leaders + K vessels publishing, "
      "readers), competing with the follower for the %u cores.\n",
      cores);
  for (const Row& r : rows) {
    if (r.skipped) continue;
    std::printf(
        "  K=%zu: ready after %s s, bench write failures %llu, bench ticks skipped (behind) %llu, "
        "follower "
        "log warnings/errors %zu\n",
        r.pairs, fmt_num(r.ready_s, 1).c_str(),
        static_cast<unsigned long long>(r.bench_write_failed),
        static_cast<unsigned long long>(r.bench_late_ticks), r.follower_warnings);
  }

  std::vector<const Row*> valid;
  for (const Row& r : rows) {
    if (!r.skipped && r.valid) valid.push_back(&r);
  }
  std::sort(valid.begin(), valid.end(),
            [](const Row* a, const Row* b) { return a->pairs < b->pairs; });
  json jgrowth = json::array();
  if (valid.size() >= 2) {
    std::printf(
        "\ngrowth of follower CPU with K (valid rows), log-log slope d ln(CPU) / d ln(K) "
        "(1 = linear, 2 = quadratic; a fixed cost makes it < 1 at small K):\n");
    for (std::size_t i = 0; i + 1 < valid.size(); ++i) {
      const double s = slope(valid[i]->follower_cpu_pct, valid[i + 1]->follower_cpu_pct,
                             valid[i]->pairs, valid[i + 1]->pairs);
      std::printf("  K %zu -> %zu: %s (%s)\n", valid[i]->pairs, valid[i + 1]->pairs,
                  fmt_num(s, 2).c_str(), growth_word(s).c_str());
      jgrowth.push_back(
          {{"from", valid[i]->pairs}, {"to", valid[i + 1]->pairs}, {"slope", num(s)}});
    }
  }
  std::vector<double> xs, ys;
  for (const Row* r : valid) {
    xs.push_back(static_cast<double>(r->pairs));
    ys.push_back(r->follower_cpu_pct);
  }
  const auto [a, b] = linear_fit(xs, ys);
  if (std::isfinite(b)) {
    std::printf(
        "linear fit CPU = a + b K (least squares, valid rows): a = %s %% (fixed), b = %s %% per "
        "pair = %s us per pair-step at %s Hz; one core holds about %s pairs\n",
        fmt_num(a, 2).c_str(), fmt_num(b, 4).c_str(),
        fmt_num(b / 100.0 / o.rate_hz * 1e6, 1).c_str(), fmt_num(o.rate_hz, 0).c_str(),
        b > 0.0 ? fmt_num((kTargetCpuPercent - a) / b, 0).c_str() : "n/a");
  } else {
    std::printf("\nlinear fit: needs at least 2 valid rows\n");
  }

  // The target: 100 pairs at 50 Hz within one core.
  const Row* at_target = nullptr;
  for (const Row& r : rows) {
    if (!r.skipped && r.pairs == kTargetPairs) at_target = &r;
  }
  bool met = false, measured = false;
  std::printf("\ntarget (issue 10): %zu pairs at %s Hz within one core: ", kTargetPairs,
              fmt_num(o.rate_hz, 0).c_str());
  if (at_target && at_target->valid) {
    measured = true;
    met = at_target->follower_cpu_pct < kTargetCpuPercent;
    std::printf("measured %s %% of one core at K = %zu: %s\n",
                fmt_num(at_target->follower_cpu_pct, 1).c_str(), kTargetPairs,
                met ? "met" : "MISSED");
  } else if (at_target) {
    std::printf("K = %zu INVALID (%s): not met", kTargetPairs, at_target->invalid_reason.c_str());
  } else {
    std::printf("K = %zu not measured", kTargetPairs);
  }
  if (!measured && std::isfinite(b)) {
    const double predicted = a + b * static_cast<double>(kTargetPairs);
    std::printf("; the linear fit predicts %s %% (%s, not measured)\n",
                fmt_num(predicted, 1).c_str(),
                predicted < kTargetCpuPercent ? "would fit" : "would not fit");
  } else if (!measured) {
    std::printf("\n");
  }
  std::fflush(stdout);

  if (!o.json_out.empty()) {
    json j;
    j["machine"] = {
        {"cores", cores}, {"cpu_model", cpu_model()}, {"load_1min", num(load_average_1min())}};
    j["options"] = {{"pairs", o.pairs},
                    {"window_s", o.window_s},
                    {"warmup_s", o.warmup_s},
                    {"rate_hz", o.rate_hz},
                    {"config", o.config},
                    {"report_rate_hz", o.report_rate_hz},
                    {"state_rate_hz", o.state_rate_hz},
                    {"domain", domain},
                    {"smoke", o.smoke},
                    {"follower_profiles", o.derived_follower_profiles ? "derived" : "deployment"},
                    {"shared_writers", o.shared_writers}};
    json jr = json::array();
    for (const Row& r : rows) {
      jr.push_back({{"pairs", r.pairs},
                    {"follower_mode", r.follower_mode},
                    {"skipped", r.skipped},
                    {"valid", r.valid},
                    {"invalid_reason", r.invalid_reason},
                    {"window_s", num(r.window_s)},
                    {"follower_cpu_pct", num(r.follower_cpu_pct)},
                    {"cpu_per_pair_pct", num(r.cpu_per_pair_pct)},
                    {"us_per_pair_step", num(r.us_per_pair_step)},
                    {"rss_mib", num(r.rss_mib)},
                    {"rss_max_mib", num(r.rss_max_mib)},
                    {"hwm_mib", num(r.hwm_mib)},
                    {"rate_median_hz", num(r.rate_median_hz)},
                    {"rate_min_hz", num(r.rate_min_hz)},
                    {"steps_median_hz", num(r.steps_median_hz)},
                    {"delay_p50_ms", num(r.delay_p50_ms)},
                    {"delay_p99_ms", num(r.delay_p99_ms)},
                    {"pairs_commanding", r.pairs_commanding},
                    {"pairs_coordinating", r.pairs_coordinating},
                    {"ready_s", num(r.ready_s)},
                    {"bench_cpu_pct", num(r.bench_cpu_pct)},
                    {"bench_write_failed", r.bench_write_failed},
                    {"bench_late_ticks", r.bench_late_ticks},
                    {"follower_warnings", r.follower_warnings},
                    {"load_1min", num(r.load_1min)}});
    }
    j["rows"] = std::move(jr);
    j["growth"] = std::move(jgrowth);
    j["linear_fit"] = {{"a_pct", num(a)}, {"b_pct_per_pair", num(b)}};
    j["target"] = {{"pairs", kTargetPairs}, {"measured", measured}, {"met", measured && met}};
    std::ofstream out(o.json_out, std::ios::trunc);
    out << j.dump(2) << "\n";
    if (!out) {
      spdlog::error("--json-out {}: cannot write", o.json_out);
      return kExitFailed;
    }
  }
  return o.check && !(measured && met) ? kExitMissed : kExitOk;
}

/// The smoke's checks: commands arrive, figures finite. @return what failed, or empty.
std::string smoke_problems(const std::vector<Row>& rows) {
  std::string p;
  for (const Row& r : rows) {
    if (r.skipped) continue;
    const std::string at = "K=" + std::to_string(r.pairs) + ": ";
    for (const auto& [name, v] : {std::pair{"follower CPU", r.follower_cpu_pct},
                                  {"RSS", r.rss_mib},
                                  {"command rate", r.rate_median_hz}}) {
      if (!std::isfinite(v) || v < 0.0) p += at + name + " is " + fmt_num(v, 3) + "; ";
    }
    if (r.pairs_commanding < r.pairs) p += at + "not every pair commanded; ";
  }
  return p;
}

int run_main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "alongside_follower_scale_bench: the real alongside-follower with K coordination pairs at "
      "50 Hz control; this process plays the K leaders (PositionReport 10 Hz) and the K vessels "
      "(OwnShipState 50 Hz, on station) and counts the ThrustCommands; prints follower CPU per "
      "pair, RSS, achieved command rates and the growth with K (docs/scale.md)."};
  app.add_option("--pairs-list", o.pairs, "Pair counts K to measure, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(std::size_t{1}, kMaxPairs))
      ->capture_default_str();
  app.add_option("--window-s", o.window_s, "Wall seconds of the measurement window per K")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_option("--warmup-s", o.warmup_s,
                 "Wall seconds between every pair commanding and the window")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--domain", o.domain,
                 "DDS domain (claimed by a lock in <tmp>/alongside-test-domains; if held and not "
                 "given, another free test domain is used)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--follower", o.follower_bin, "alongside-follower executable")
      ->capture_default_str();
  app.add_option("--follower-mode", o.mode,
                 "pairs (--pairs FILE for every K), single (--leader-mmsi / --vessel-mmsi: K = 1 "
                 "only) or auto (pairs if the follower's --help offers --pairs)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, FollowerMode>{{"auto", FollowerMode::kAuto},
                                              {"pairs", FollowerMode::kPairs},
                                              {"single", FollowerMode::kSingle}},
          CLI::ignore_case))
      ->default_str("auto");
  app.add_option("--config", o.config, "The follower's scenario (--config)")->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "The follower's control rate (--rate-hz)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--report-rate-hz", o.report_rate_hz, "Leader PositionReports per second")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  app.add_option("--state-rate-hz", o.state_rate_hz, "Vessel OwnShipStates per second")
      ->check(CLI::Range(1.0, 200.0))
      ->capture_default_str();
  app.add_option("--leader-speed-mps", o.leader_speed_mps,
                 "The leaders' speed (straight north), m/s")
      ->check(CLI::Range(0.0, 14.0))
      ->capture_default_str();
  app.add_option("--lane-spacing-m", o.lane_spacing_m,
                 "Distance between the leaders' lanes (a grid of 25 per row), m")
      ->check(CLI::Range(10.0, 10000.0))
      ->capture_default_str();
  app.add_option("--ready-timeout-s", o.ready_timeout_s,
                 "Wall seconds to wait for every pair to command (default 30 + 0.1 K)")
      ->check(CLI::Range(1.0, 3600.0));
  std::string follower_profiles = "deployment";
  app.add_option("--follower-profiles", follower_profiles,
                 "deployment (the follower gets --profiles as it is) or derived (the same with "
                 "room for 2000 instances in the endpoints that carry one per pair: "
                 "own_ship_state_reader, thrust_command_writer, coordination_status_writer and "
                 "_reader, station_setpoint_reader; Fast DDS's default is 10)")
      ->check(CLI::IsMember({"deployment", "derived"}))
      ->capture_default_str();
  app.add_flag("--shared-writers", o.shared_writers,
               "One writer per topic for all ships (default: one per leader and per vessel, as "
               "separate processes have; shared is O(K) per write in Fast DDS 2.9: see Fleet)");
  app.add_option("--follower-cpu", o.follower_cpu,
                 "Pin the follower to this CPU (sched_setaffinity; default: not pinned)")
      ->check(CLI::Range(0, 1023));
  app.add_option("--json-out", o.json_out, "Write the rows, growth and target as JSON to FILE");
  app.add_flag("--check", o.check, "Exit 2 unless 100 pairs are measured within one core");
  app.add_flag("--smoke", o.smoke,
               "Short run for CTest: K = 1, 4 s window, 2 s warm-up (each unless given)");
  app.add_flag("--keep", o.keep, "Keep the run directory (logs, pairs files) after success");
  app.add_option("--profiles", o.profiles, "Fast DDS profiles file of the follower and the bench")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitFailed;
  }
  o.domain_given = app.count("--domain") > 0;
  o.derived_follower_profiles = follower_profiles == "derived";
  if (o.smoke) {
    if (app.count("--pairs-list") == 0) o.pairs = {1};
    if (app.count("--window-s") == 0) o.window_s = 4.0;
    if (app.count("--warmup-s") == 0) o.warmup_s = 2.0;
  }
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e [%l] follower_scale_bench: %v");

  if (::access(o.follower_bin.c_str(), X_OK) != 0) {
    spdlog::error("option rejected: --follower {}: not an executable file", o.follower_bin);
    return kExitFailed;
  }
  if (std::error_code ec; !fs::is_regular_file(o.profiles, ec)) {
    spdlog::error("option rejected: --profiles {}: no such file", o.profiles);
    return kExitFailed;
  }
  std::sort(o.pairs.begin(), o.pairs.end());
  o.pairs.erase(std::unique(o.pairs.begin(), o.pairs.end()), o.pairs.end());

  std::vector<Row> rows;
  fs::path dir;
  try {
    DomainClaim claim(o.domain, o.domain_given);
    dir = fs::temp_directory_path() /
          ("alongside_follower_scale_bench_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string help = run_capture({o.follower_bin, "--help"}, dir, milliseconds(10000));
    // An option line of CLI11's help ("  --pairs FILE  ..."), not a mention in the description.
    const bool pairs_supported = std::regex_search(help, std::regex(R"((^|\n)[ \t]+--pairs\b)"));
    spdlog::info("follower {} {} --pairs", o.follower_bin,
                 pairs_supported ? "offers" : "does not offer");
    if (o.mode == FollowerMode::kPairs && !pairs_supported) {
      throw BenchError("--follower-mode pairs: " + o.follower_bin + " has no --pairs option");
    }
    // The follower's station (the vessels hold it): the scenario's reference.
    Fleet::Station station;
    {
      const std::optional<sim::SimulationSetup> setup =
          service::load_ship_scenario(o.config, {}, "no vessels");
      if (!setup) throw BenchError("--config " + o.config + ": scenario rejected");
      station.distance_m = setup->reference.distance_m;
      station.bearing_rad = setup->reference.bearing_rad;
      station.heading_offset_rad = setup->reference.heading_offset_rad;
    }
    load_bench_profiles(o.profiles, dir / "bench_profiles.xml");
    std::string follower_profiles_file = o.profiles;
    if (o.derived_follower_profiles) {
      follower_profiles_file = (dir / "follower_profiles.xml").string();
      write_follower_profiles(o.profiles, follower_profiles_file);
      spdlog::info("the follower gets derived profiles {}", follower_profiles_file);
    }
    Bench bench(o, claim.domain(), dir, pairs_supported, station, follower_profiles_file);
    for (const std::size_t k : o.pairs) rows.push_back(bench.run(k));
    const std::string problems = o.smoke ? smoke_problems(rows) : std::string();
    if (!problems.empty()) spdlog::error("smoke failed: {}", problems);
    int rc = report(o, claim.domain(), rows);
    if (!problems.empty()) rc = kExitFailed;
    if (rc == kExitFailed || o.keep) {
      spdlog::info("run directory kept: {}", dir.string());
    } else {
      fs::remove_all(dir);
    }
    return rc;
  } catch (const BenchError& e) {
    spdlog::error("{}", e.what());
  } catch (const std::exception& e) {
    spdlog::error("failed: {}", e.what());
  }
  if (!rows.empty()) report(o, o.domain, rows);
  if (!dir.empty()) spdlog::error("run directory kept: {}", dir.string());
  return kExitFailed;
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) { return alongside::bench::run_main(argc, argv); }
