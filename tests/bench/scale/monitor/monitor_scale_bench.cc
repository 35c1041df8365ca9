// The monitor at scale (issue 10, docs/scale.md section 4): the real alongside-monitor process
// with N AIS vessels reporting at 1 Hz, published by the real alongside-traffic process, for
// N = 100, 1,000 and 10,000 (--vessels). Prints a table and the growth between the N values.
//
// Per N, on one claimed DDS domain (--domain, default 120), both processes on the wall clock
// (time scale 1) and one shared epoch:
//   alongside-monitor  as in a fleet (deploy/fleets/unrep*.pbtxt): --config t3.3
//                      --min-separation-m 0.5, its web console on (--http on --http-port 0),
//                      no terminal display (--display off), a JSON Lines status stream every
//                      scenario second (--status-out, the bench reads it);
//   alongside-traffic  --vessels N --rate-hz 1 in a square box of side --area-m (default: the
//                      side that keeps --density-per-km2 vessels per km^2, so the CPA search
//                      sees the same sea at every N), --seed 5.
// Secured by default, as the default deployment runs: the build's development PKI
// (build/security/dev-pki), identities "monitor" (operator role) and "traffic"; --insecure runs
// both with --insecure. Before measuring, the bench waits (deadline --fill-timeout-s) until the
// monitor's fleet table holds all N vessels, and checks that the console's /api/hello reports
// the expected security mode: the monitor really receives the traffic in that mode. Then a
// warm-up (--warmup-s, a time to pass, not a condition) and the window (--window-s):
//   monitor CPU        (utime + stime of /proc/<pid>/stat, all threads) / wall time of the
//                      window, % of one core; alongside-traffic's the same, for context;
//   RSS, peak RSS      /proc/<pid>/status VmRSS at the end of the window (and its maximum,
//                      sampled every 0.25 s in the window), VmHWM (the peak since start), MiB;
//   samples/s          the monitor's own count: topics.position_report.received of its status
//                      lines, difference over their t_s span (scenario s = wall s here), against
//                      N x rate sent; sequence gaps of the traffic (traffic_lost) per second.
// --baseline (default in the full run) adds N = 0: the monitor alone, no traffic, so the
// growth can also be read above the fixed cost. Growth between consecutive N: the log-log slope
// d ln(cost) / d ln(N) (1 = linear, 2 = quadratic), of the totals and of the part above the
// N = 0 baseline. Targets (issue 10): 10,000 vessels within one core (CPU < 100 %) and 1 GiB
// (peak RSS VmHWM < 1024 MiB), printed as met / missed.
//
//   alongside_monitor_scale_bench [--vessels 100,1000,10000] [--window-s 30] [--warmup-s 10]
//       [--rate-hz 1] [--secure | --insecure] [--security-dir DIR] [--domain 120]
//       [--density-per-km2 10 | --area-m M] [--consoles K] [--monitor-cpu C]
//       [--fill-timeout-s 90] [--baseline | --no-baseline] [--json-out FILE] [--check]
//       [--smoke] [--keep] [--monitor-bin PATH] [--traffic-bin PATH]
//
// --smoke (the CTest run): N = 100, 4 s window, 2 s warm-up, no baseline; checks that the
// traffic arrives in the chosen mode and the figures are finite, not the targets (unless
// --check). Exit codes: 0 measured (and, with --check, every target met); 1 bad option, or a
// run failed (a process died, the traffic never arrived, the console's security mode is not
// the one asked for, a figure is not finite); 2 with --check, a target missed (or the target's
// N was not measured).

#include <fcntl.h>
#include <netinet/in.h>
#include <sched.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/common/test_domain.h"

#ifndef ALONGSIDE_MONITOR_BIN
#define ALONGSIDE_MONITOR_BIN "alongside-monitor"
#endif
#ifndef ALONGSIDE_TRAFFIC_BIN
#define ALONGSIDE_TRAFFIC_BIN "alongside-traffic"
#endif
#ifndef ALONGSIDE_PROFILES_FILE
#define ALONGSIDE_PROFILES_FILE ""
#endif
#ifndef ALONGSIDE_DEV_PKI_DIR
#define ALONGSIDE_DEV_PKI_DIR ""
#endif

extern char** environ;

namespace alongside::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;
using std::chrono::milliseconds;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Issue 10's targets.
constexpr std::size_t kTargetVessels = 10'000;
constexpr double kTargetCpuPercent = 100.0;  // of one core
constexpr double kTargetMemoryMiB = 1024.0;  // 1 GiB

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitMissed = 2;

/// A run that cannot be measured (a process died, the traffic never arrived, ...).
class BenchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::vector<std::size_t> vessels = {100, 1000, 10000};
  double window_s = 30.0;
  double warmup_s = 10.0;
  double rate_hz = 1.0;
  bool insecure = false;
  std::string security_dir = ALONGSIDE_DEV_PKI_DIR;
  int domain = 120;
  bool domain_given = false;
  double density_per_km2 = 10.0;
  double area_m = 0.0;  // 0: from the density
  int consoles = 0;
  int monitor_cpu = -1;  // -1: not pinned
  double fill_timeout_s = 90.0;
  bool baseline = true;
  std::string json_out;
  bool check = false;
  bool smoke = false;
  bool keep = false;
  std::uint64_t seed = 5;
  std::string monitor_bin = ALONGSIDE_MONITOR_BIN;
  std::string traffic_bin = ALONGSIDE_TRAFFIC_BIN;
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
  std::size_t start = end;  // the '\n' before the first line kept, once found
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

// ---- child processes -------------------------------------------------------------------------

/// The environment the children get: ours without ALONGSIDE_* (no inherited security mode,
/// identity, fault profile or operator token: the bench passes every option explicitly).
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
      : name_(std::move(name)),
        out_(dir / (name_ + ".stdout")),
        err_(dir / (name_ + ".log")),
        command_(join(argv)) {
    // Everything the child needs is made before fork(): after it, only async-signal-safe calls.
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

  /// False once it has exited.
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
  static std::string join(const std::vector<std::string>& argv) {
    std::string s;
    for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
    return s;
  }
  std::string name_;
  fs::path out_, err_;
  std::string command_;
  pid_t pid_ = -1;
  std::optional<int> code_;
  bool killed_ = false;
};

// ---- /proc ---------------------------------------------------------------------------------

/// utime + stime of every thread of `pid`, s.
double cpu_seconds(pid_t pid) {
  static const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const std::string stat = slurp("/proc/" + std::to_string(pid) + "/stat");
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos) return kNaN;
  std::istringstream in(stat.substr(close + 2));
  // Field 3 (state) first: utime is field 14, stime field 15.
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

// ---- the monitor's status stream -----------------------------------------------------------

/// What the bench reads from one status line (services/monitor/main.cc, docs/monitor.md).
struct StatusLine {
  double t_s = 0.0;
  std::uint64_t received = 0;      ///< topics.position_report.received
  std::uint64_t traffic = 0;       ///< topics.position_report.traffic
  std::uint64_t traffic_lost = 0;  ///< topics.position_report.traffic_lost (sequence gaps)
  std::uint64_t dds_lost = 0;      ///< topics.position_report.dds_lost
  std::uint64_t static_received = 0;
  std::uint64_t fleet_count = 0;
  std::uint64_t fleet_dropped = 0;
  std::size_t alarms = 0;
};

/// Follows the monitor's --status-out file as it grows (complete lines only).
class StatusTail {
 public:
  explicit StatusTail(fs::path path) : path_(std::move(path)) {}

  void poll() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    offset_ += chunk.size();
    partial_ += chunk;
    std::size_t start = 0;
    for (std::size_t nl; (nl = partial_.find('\n', start)) != std::string::npos; start = nl + 1) {
      parse(partial_.substr(start, nl - start));
    }
    partial_.erase(0, start);
  }
  const std::optional<StatusLine>& last() const { return last_; }
  std::size_t lines() const { return lines_; }

 private:
  void parse(const std::string& line) {
    if (line.empty()) return;
    try {
      const json j = json::parse(line);
      if (j.value("type", "") != "status") return;
      const json& p = j.at("topics").at("position_report");
      StatusLine s;
      s.t_s = j.at("t_s").get<double>();
      s.received = p.at("received").get<std::uint64_t>();
      s.traffic = p.at("traffic").get<std::uint64_t>();
      s.traffic_lost = p.at("traffic_lost").get<std::uint64_t>();
      s.dds_lost = p.at("dds_lost").get<std::uint64_t>();
      s.static_received =
          j.at("topics").at("static_voyage_data").at("received").get<std::uint64_t>();
      s.fleet_count = j.at("fleet_count").get<std::uint64_t>();
      s.fleet_dropped = j.at("fleet_dropped").get<std::uint64_t>();
      s.alarms = j.at("alarms").size();
      last_ = s;
      ++lines_;
    } catch (const json::exception& e) {
      throw BenchError("the monitor's status line in " + path_.string() +
                       " is not as docs/monitor.md says (" + e.what() +
                       "): " + line.substr(0, 200));
    }
  }
  fs::path path_;
  std::size_t offset_ = 0;
  std::string partial_;
  std::optional<StatusLine> last_;
  std::size_t lines_ = 0;
};

// ---- the console -----------------------------------------------------------------------------

/// "http://127.0.0.1:PORT/" -> PORT (0 if not of that form: the console binds to loopback).
int url_port(const std::string& url) {
  const std::string prefix = "http://127.0.0.1:";
  if (url.rfind(prefix, 0) != 0) return 0;
  return std::atoi(url.c_str() + prefix.size());
}

/// A socket connected to 127.0.0.1:port with a receive timeout, or -1.
int connect_loopback(int port, milliseconds timeout) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((timeout.count() % 1000) * 1000);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool send_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::send(fd, s.data() + done, s.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

/// GET `path` from the console (HTTP/1.0, the body to the end). @throws BenchError.
std::string http_get(int port, const std::string& path) {
  const int fd = connect_loopback(port, milliseconds(5000));
  if (fd < 0)
    throw BenchError("cannot connect to the console on 127.0.0.1:" + std::to_string(port));
  std::string reply;
  if (send_all(fd, "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n")) {
    char buf[8192];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) {
      reply.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  const std::size_t body = reply.find("\r\n\r\n");
  if (reply.rfind("HTTP/1.", 0) != 0 || body == std::string::npos ||
      reply.find(" 200 ") == std::string::npos || reply.find(" 200 ") > reply.find("\r\n")) {
    throw BenchError("GET " + path +
                     " from the console did not answer 200: " + reply.substr(0, 200));
  }
  return reply.substr(body + 4);
}

/// A console reading the event stream /api/events (as the page does), counting its bytes.
class ConsoleReader {
 public:
  explicit ConsoleReader(int port) {
    thread_ = std::jthread([this, port](std::stop_token stop) { run(port, stop); });
  }
  std::uint64_t bytes() const { return bytes_.load(); }
  bool failed() const { return failed_.load(); }

 private:
  void run(int port, const std::stop_token& stop) {
    const int fd = connect_loopback(port, milliseconds(200));
    if (fd < 0 || !send_all(fd,
                            "GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: "
                            "text/event-stream\r\n\r\n")) {
      failed_ = true;
      if (fd >= 0) ::close(fd);
      return;
    }
    char buf[65536];
    while (!stop.stop_requested()) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n > 0) {
        bytes_ += static_cast<std::uint64_t>(n);
      } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        failed_ = true;  // the monitor closed the stream
        break;
      }
    }
    ::close(fd);
  }
  std::atomic<std::uint64_t> bytes_{0};
  std::atomic<bool> failed_{false};
  std::jthread thread_;
};

// ---- the DDS domain --------------------------------------------------------------------------

/// Holds <tmp>/alongside-test-domains/<domain>.lock (tests/common/test_domain.h's scheme), so
/// that no test claiming a domain that way takes ours while the bench runs.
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

// ---- one measurement -------------------------------------------------------------------------

struct Row {
  std::size_t vessels = 0;
  double area_m = 0.0;
  double window_s = kNaN;
  double monitor_cpu_pct = kNaN;
  double traffic_cpu_pct = kNaN;
  double rss_mib = kNaN;      ///< VmRSS at the end of the window
  double rss_max_mib = kNaN;  ///< max VmRSS sampled in the window
  double hwm_mib = kNaN;      ///< VmHWM at the end of the window (peak since start)
  double samples_per_s = kNaN;
  double expected_per_s = 0.0;
  double gaps_per_s = kNaN;      ///< traffic sequence gaps the monitor counted, per s
  double dds_lost_per_s = kNaN;  ///< its reader's on_sample_lost, per s
  double console_kib_per_s = kNaN;
  std::uint64_t fleet_count = 0;
  std::uint64_t fleet_dropped = 0;
  std::size_t alarms = 0;
  double fill_s = kNaN;  ///< wall s from the traffic's start until the fleet held every vessel
  double load_1min = kNaN;
};

double per_second(std::uint64_t a, std::uint64_t b, double span_s) {
  return span_s > 0.0 ? static_cast<double>(b - std::min(a, b)) / span_s : kNaN;
}

/// Polls every 100 ms until `done` holds, checking that `children` live. @return done held.
bool wait_for(const std::function<bool()>& done, double timeout_s,
              const std::vector<Child*>& children) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
  for (;;) {
    for (Child* c : children) c->require_running();
    if (done()) return true;
    if (Clock::now() >= end) return false;
    std::this_thread::sleep_for(milliseconds(100));
  }
}

class Bench {
 public:
  Bench(const Options& o, int domain, fs::path dir)
      : o_(o), domain_(domain), dir_(std::move(dir)) {}

  /// One N (0: the monitor alone). @throws BenchError.
  Row run(std::size_t n) {
    Row row;
    row.vessels = n;
    row.expected_per_s = static_cast<double>(n) * o_.rate_hz;
    row.area_m = o_.area_m > 0.0
                     ? o_.area_m
                     : 1000.0 * std::sqrt(static_cast<double>(std::max<std::size_t>(n, 1)) /
                                          o_.density_per_km2);
    const fs::path dir = dir_ / ("n" + std::to_string(n));
    fs::create_directories(dir);
    const fs::path status_path = dir / "monitor.jsonl";
    const fs::path url_path = dir / "monitor.url";
    // The processes' own end (scenario s = wall s), should the bench never stop them.
    const double guard_s = 3.0 + 30.0 + o_.fill_timeout_s + o_.warmup_s + o_.window_s + 120.0;
    const std::int64_t epoch_ns = unix_now_ns() + 3'000'000'000;
    const std::vector<std::string> common = {"--domain",        std::to_string(domain_),
                                             "--profiles",      o_.profiles,
                                             "--time-scale",    "1",
                                             "--epoch-unix-ns", std::to_string(epoch_ns),
                                             "--duration-s",    std::to_string(guard_s)};
    const auto security = [&](const std::string& identity) {
      return o_.insecure ? std::vector<std::string>{"--insecure"}
                         : std::vector<std::string>{"--security-dir", o_.security_dir, "--identity",
                                                    identity};
    };
    std::vector<std::string> monitor_argv = {o_.monitor_bin, "--config", "t3.3"};
    monitor_argv.insert(monitor_argv.end(), common.begin(), common.end());
    for (const char* a : {"--min-separation-m", "0.5", "--display", "off", "--http", "on",
                          "--http-port", "0", "--http-url-file", url_path.c_str(), "--status-out",
                          status_path.c_str(), "--status-period-s", "1", "--log-level", "info"}) {
      monitor_argv.emplace_back(a);
    }
    const std::vector<std::string> monitor_sec = security("monitor");
    monitor_argv.insert(monitor_argv.end(), monitor_sec.begin(), monitor_sec.end());

    spdlog::info("run vessels={} rate_hz={} area_m={:.0f} domain={} mode={} dir={}", n, o_.rate_hz,
                 row.area_m, domain_, o_.insecure ? "insecure" : "secured", dir.string());
    auto monitor = std::make_unique<Child>("monitor", monitor_argv, dir, o_.monitor_cpu);
    std::vector<Child*> alive = {monitor.get()};
    std::string url;
    if (!wait_for(
            [&] {
              const std::string text = slurp(url_path);
              if (text.empty() || text.back() != '\n') return false;
              url = text.substr(0, text.size() - 1);
              return true;
            },
            30.0, alive)) {
      throw BenchError("the monitor wrote no console URL to " + url_path.string() +
                       " within 30 s; last lines of its log:\n" + tail(monitor->log(), 15));
    }
    const int port = url_port(url);
    if (port <= 0)
      throw BenchError("the monitor's console URL is not http://127.0.0.1:PORT/: " + url);
    check_console_security(port);

    std::unique_ptr<Child> traffic;
    StatusTail status(status_path);
    if (n > 0) {
      std::vector<std::string> traffic_argv = {o_.traffic_bin,
                                               "--vessels",
                                               std::to_string(n),
                                               "--rate-hz",
                                               std::to_string(o_.rate_hz),
                                               "--area-m",
                                               std::to_string(row.area_m),
                                               "--seed",
                                               std::to_string(o_.seed)};
      traffic_argv.insert(traffic_argv.end(), common.begin(), common.end());
      const std::vector<std::string> traffic_sec = security("traffic");
      traffic_argv.insert(traffic_argv.end(), traffic_sec.begin(), traffic_sec.end());
      const auto traffic_start = Clock::now();
      traffic = std::make_unique<Child>("traffic", traffic_argv, dir, -1);
      alive.push_back(traffic.get());
      // The monitor really receives the traffic, in the mode asked for: every vessel heard.
      const bool full = wait_for(
          [&] {
            status.poll();
            // Position reports too: the fleet table also fills from static voyage data.
            return status.last() && status.last()->fleet_count >= n && status.last()->traffic > 0;
          },
          o_.fill_timeout_s + 3.0, alive);
      if (!full) {
        const std::uint64_t heard = status.last() ? status.last()->fleet_count : 0;
        const std::uint64_t got = status.last() ? status.last()->traffic : 0;
        throw BenchError("the monitor's fleet holds " + std::to_string(heard) + " of " +
                         std::to_string(n) + " vessels after " + std::to_string(o_.fill_timeout_s) +
                         " s (" + std::to_string(got) + " traffic reports received" +
                         (got == 0 && !o_.insecure
                              ? "; secured: do the monitor and traffic identities of " +
                                    o_.security_dir + " match?"
                              : "") +
                         "); last lines of the monitor's log:\n" + tail(monitor->log(), 10) +
                         "\nof the traffic's:\n" + tail(traffic->log(), 10));
      }
      row.fill_s = std::chrono::duration<double>(Clock::now() - traffic_start).count();
      spdlog::info("fleet full vessels={} after_s={:.1f} (traffic started)", n, row.fill_s);
    }

    // Warm-up: a time to pass, not a condition to wait for.
    wait_for([] { return false; }, o_.warmup_s, alive);

    // ---- the window --------------------------------------------------------------------------
    std::vector<std::unique_ptr<ConsoleReader>> consoles;
    for (int k = 0; k < o_.consoles; ++k) consoles.push_back(std::make_unique<ConsoleReader>(port));
    if (o_.consoles > 0) wait_for([] { return false; }, 1.0, alive);  // their hello out of the way
    std::uint64_t console0 = 0;
    for (const auto& c : consoles) console0 += c->bytes();
    status.poll();
    const std::optional<StatusLine> s0 = status.last();
    const auto t0 = Clock::now();
    const double cpu0 = cpu_seconds(monitor->pid());
    const double traffic_cpu0 = traffic ? cpu_seconds(traffic->pid()) : kNaN;
    row.rss_max_mib = status_mib(monitor->pid(), "VmRSS");
    const auto end = t0 + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(o_.window_s));
    while (Clock::now() < end) {
      for (Child* c : alive) c->require_running();
      std::this_thread::sleep_for(std::min<Clock::duration>(
          milliseconds(250),
          std::max<Clock::duration>(Clock::duration::zero(), end - Clock::now())));
      row.rss_max_mib = std::fmax(row.rss_max_mib, status_mib(monitor->pid(), "VmRSS"));
      status.poll();
    }
    const double cpu1 = cpu_seconds(monitor->pid());
    const double traffic_cpu1 = traffic ? cpu_seconds(traffic->pid()) : kNaN;
    row.window_s = std::chrono::duration<double>(Clock::now() - t0).count();
    row.rss_mib = status_mib(monitor->pid(), "VmRSS");
    row.rss_max_mib = std::fmax(row.rss_max_mib, row.rss_mib);
    row.hwm_mib = status_mib(monitor->pid(), "VmHWM");
    row.load_1min = load_average_1min();
    std::uint64_t console1 = 0;
    bool console_failed = false;
    for (const auto& c : consoles) {
      console1 += c->bytes();
      console_failed = console_failed || c->failed();
    }
    consoles.clear();
    status.poll();
    const std::optional<StatusLine> s1 = status.last();
    for (Child* c : alive) c->require_running();

    row.monitor_cpu_pct = 100.0 * (cpu1 - cpu0) / row.window_s;
    row.traffic_cpu_pct = 100.0 * (traffic_cpu1 - traffic_cpu0) / row.window_s;
    if (o_.consoles > 0) {
      row.console_kib_per_s =
          static_cast<double>(console1 - console0) / 1024.0 / row.window_s / o_.consoles;
      if (console_failed) spdlog::warn("a console's event stream ended during the window");
    }
    if (!s0 || !s1 || !(s1->t_s > s0->t_s)) {
      throw BenchError("the monitor wrote no status lines during the window (" +
                       status_path.string() + ", " + std::to_string(status.lines()) +
                       " lines in all)");
    }
    const double span_s = s1->t_s - s0->t_s;
    row.samples_per_s = per_second(s0->received, s1->received, span_s);
    row.gaps_per_s = per_second(s0->traffic_lost, s1->traffic_lost, span_s);
    row.dds_lost_per_s = per_second(s0->dds_lost, s1->dds_lost, span_s);
    row.fleet_count = s1->fleet_count;
    row.fleet_dropped = s1->fleet_dropped;
    row.alarms = s1->alarms;

    // ---- stop: the traffic, then the monitor (its final line) ---------------------------------
    bool shm_dirty = false;
    if (traffic) {
      const int code = traffic->stop(milliseconds(15000));
      shm_dirty = shm_dirty || traffic->killed();
      if (code != 0) spdlog::warn("traffic exited with code {}", code);
    }
    const int code = monitor->stop(milliseconds(20000));
    shm_dirty = shm_dirty || monitor->killed();
    if (shm_dirty) clean_shared_memory();
    if (code != 0) {
      throw BenchError("the monitor exited with code " + std::to_string(code) +
                       " after SIGTERM (expected 0); last lines of its log:\n" +
                       tail(monitor->log(), 10));
    }
    spdlog::info(
        "measured vessels={} window_s={:.1f} monitor_cpu_pct={:.1f} rss_mib={:.1f} "
        "hwm_mib={:.1f} samples_per_s={:.1f} expected_per_s={:.0f} gaps_per_s={:.2f}",
        n, row.window_s, row.monitor_cpu_pct, row.rss_mib, row.hwm_mib, row.samples_per_s,
        row.expected_per_s, row.gaps_per_s);
    return row;
  }

 private:
  /// The console's hello says the security mode asked for (secured: identity "monitor").
  void check_console_security(int port) const {
    const std::string body = http_get(port, "/api/hello");
    json hello;
    try {
      hello = json::parse(body);
    } catch (const json::exception& e) {
      throw BenchError(std::string("the console's /api/hello is not JSON: ") + e.what());
    }
    const json sec = hello.value("security", json::object());
    const std::string mode = sec.value("mode", "");
    const std::string want = o_.insecure ? "insecure" : "secured";
    const json identity = sec.contains("identity") ? sec["identity"] : json();
    if (mode != want || (!o_.insecure && identity != json("monitor"))) {
      throw BenchError("the console's /api/hello says security " + sec.dump() + ", expected mode " +
                       want + (o_.insecure ? "" : " identity monitor"));
    }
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
};

// ---- the report ------------------------------------------------------------------------------

/// d ln(b) / d ln(N): 1 linear, 2 quadratic (NaN unless both costs are positive).
double slope(double cost_a, double cost_b, std::size_t n_a, std::size_t n_b) {
  if (!(cost_a > 0.0) || !(cost_b > 0.0) || n_a == 0 || n_b <= n_a) return kNaN;
  return std::log(cost_b / cost_a) / std::log(static_cast<double>(n_b) / static_cast<double>(n_a));
}

std::string growth_word(double s) {
  if (!std::isfinite(s)) return "n/a";
  if (s < 0.3) return "flat";
  if (s < 0.8) return "sublinear";
  if (s < 1.25) return "linear";
  if (s < 1.75) return "superlinear";
  return "quadratic or worse";
}

std::string fmt_num(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

struct Growth {
  std::size_t from = 0, to = 0;
  double cpu = kNaN, rss = kNaN, hwm = kNaN, samples = kNaN;
  double cpu_above = kNaN, rss_above = kNaN;  // above the N = 0 baseline
};

struct Target {
  std::string what;
  double value = kNaN;
  double limit = kNaN;
  bool measured = false;
  bool met = false;
};

int report(const Options& o, int domain, const std::vector<Row>& rows, bool smoke_failed) {
  const Row* base = nullptr;
  std::vector<const Row*> measured;
  for (const Row& r : rows) {
    if (r.vessels == 0) {
      base = &r;
    } else {
      measured.push_back(&r);
    }
  }
  std::sort(measured.begin(), measured.end(),
            [](const Row* a, const Row* b) { return a->vessels < b->vessels; });
  const unsigned cores = std::thread::hardware_concurrency();
  const std::string model = cpu_model();

  std::printf(
      "\nalongside-monitor at scale: N AIS vessels (alongside-traffic) at %s Hz, time scale 1, "
      "%s, domain %d, %s s windows after %s s warm-up%s\nmachine: %u cores (%s), load average "
      "(1 min) at the end %s\n\n",
      fmt_num(o.rate_hz, 2).c_str(),
      o.insecure ? "INSECURE (--insecure)"
                 : ("secured (" + o.security_dir + ": identities monitor, traffic)").c_str(),
      domain, fmt_num(o.window_s, 0).c_str(), fmt_num(o.warmup_s, 0).c_str(),
      o.smoke ? " (smoke)" : "", cores, model.c_str(), fmt_num(load_average_1min(), 2).c_str());
  std::printf(
      "| N | box side (km) | monitor CPU (%% of 1 core) | RSS (MiB) | peak RSS VmHWM (MiB) | max "
      "RSS in window (MiB) | samples/s received | sent/s | received/sent | gaps/s | fleet | "
      "traffic CPU (%%) | load 1 min |\n"
      "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Row& r : rows) {
    const bool traffic = r.vessels > 0;
    std::printf(
        "| %zu | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", r.vessels,
        traffic ? fmt_num(r.area_m / 1000.0, 2).c_str() : "-",
        fmt_num(r.monitor_cpu_pct, 1).c_str(), fmt_num(r.rss_mib, 1).c_str(),
        fmt_num(r.hwm_mib, 1).c_str(), fmt_num(r.rss_max_mib, 1).c_str(),
        fmt_num(r.samples_per_s, 1).c_str(), fmt_num(r.expected_per_s, 0).c_str(),
        traffic ? (fmt_num(100.0 * r.samples_per_s / r.expected_per_s, 1) + " %").c_str() : "-",
        traffic ? fmt_num(r.gaps_per_s, 2).c_str() : "-", std::to_string(r.fleet_count).c_str(),
        traffic ? fmt_num(r.traffic_cpu_pct, 1).c_str() : "-", fmt_num(r.load_1min, 2).c_str());
  }
  if (o.consoles > 0) {
    std::printf("\nconsole event stream (%d reader%s): ", o.consoles, o.consoles > 1 ? "s" : "");
    for (const Row& r : rows) {
      std::printf("N=%zu %s KiB/s  ", r.vessels, fmt_num(r.console_kib_per_s, 1).c_str());
    }
    std::printf("\n");
  }
  std::printf(
      "\nsamples/s: the monitor's own count (topics.position_report.received of its status "
      "lines over their span); gaps/s: the traffic's sequence gaps it counted (traffic_lost).\n");

  std::vector<Growth> growth;
  for (std::size_t i = 0; i + 1 < measured.size(); ++i) {
    const Row& a = *measured[i];
    const Row& b = *measured[i + 1];
    Growth g;
    g.from = a.vessels;
    g.to = b.vessels;
    g.cpu = slope(a.monitor_cpu_pct, b.monitor_cpu_pct, a.vessels, b.vessels);
    g.rss = slope(a.rss_mib, b.rss_mib, a.vessels, b.vessels);
    g.hwm = slope(a.hwm_mib, b.hwm_mib, a.vessels, b.vessels);
    g.samples = slope(a.samples_per_s, b.samples_per_s, a.vessels, b.vessels);
    if (base) {
      g.cpu_above = slope(a.monitor_cpu_pct - base->monitor_cpu_pct,
                          b.monitor_cpu_pct - base->monitor_cpu_pct, a.vessels, b.vessels);
      g.rss_above =
          slope(a.rss_mib - base->rss_mib, b.rss_mib - base->rss_mib, a.vessels, b.vessels);
    }
    growth.push_back(g);
  }
  if (!growth.empty()) {
    std::printf(
        "\ngrowth, log-log slope d ln(cost) / d ln(N) (1 = linear, 2 = quadratic)%s:\n\n"
        "| N | CPU | RSS | peak RSS | samples/s | CPU above N=0 | RSS above N=0 |\n"
        "|---|---|---|---|---|---|---|\n",
        base ? "; 'above N=0': less the monitor alone" : "");
    for (const Growth& g : growth) {
      const auto cell = [](double s) { return fmt_num(s, 2) + " (" + growth_word(s) + ")"; };
      std::printf("| %zu -> %zu | %s | %s | %s | %s | %s | %s |\n", g.from, g.to,
                  cell(g.cpu).c_str(), cell(g.rss).c_str(), cell(g.hwm).c_str(),
                  cell(g.samples).c_str(), base ? cell(g.cpu_above).c_str() : "-",
                  base ? cell(g.rss_above).c_str() : "-");
    }
  }

  std::vector<Target> targets(2);
  targets[0].what = "10,000 vessels: monitor CPU < 100 % of one core";
  targets[0].limit = kTargetCpuPercent;
  targets[1].what = "10,000 vessels: monitor peak RSS (VmHWM) < 1 GiB";
  targets[1].limit = kTargetMemoryMiB;
  for (const Row* r : measured) {
    if (r->vessels != kTargetVessels) continue;
    targets[0].measured = targets[1].measured = true;
    targets[0].value = r->monitor_cpu_pct;
    // Only a monitor that received the load counts: under 90 % of the reports sent, the CPU
    // figure is for less than N vessels (the publisher or the link fell behind).
    const bool loaded = r->samples_per_s >= 0.9 * r->expected_per_s;
    if (!loaded) {
      targets[0].what += " [INVALID: received " + fmt_num(r->samples_per_s, 0) + " of " +
                         fmt_num(r->expected_per_s, 0) + " reports/s]";
    }
    targets[0].met = loaded && r->monitor_cpu_pct < kTargetCpuPercent;
    targets[1].value = r->hwm_mib;
    targets[1].met = r->hwm_mib < kTargetMemoryMiB;
  }
  std::printf("\ntargets (issue 10):\n");
  bool missed = false;
  for (const Target& t : targets) {
    if (!t.measured) {
      std::printf("  %-52s not measured (N = 10000 not in --vessels)\n", t.what.c_str());
      missed = true;
      continue;
    }
    std::printf("  %-52s %s (limit %s): %s\n", t.what.c_str(), fmt_num(t.value, 1).c_str(),
                fmt_num(t.limit, 0).c_str(), t.met ? "met" : "MISSED");
    missed = missed || !t.met;
  }
  std::fflush(stdout);

  if (!o.json_out.empty()) {
    json j;
    j["machine"] = {
        {"cores", cores}, {"cpu_model", model}, {"load_1min", num(load_average_1min())}};
    j["options"] = {{"vessels", o.vessels},   {"window_s", o.window_s},
                    {"warmup_s", o.warmup_s}, {"rate_hz", o.rate_hz},
                    {"secured", !o.insecure}, {"domain", domain},
                    {"area_m", o.area_m},     {"density_per_km2", o.density_per_km2},
                    {"consoles", o.consoles}, {"monitor_cpu", o.monitor_cpu},
                    {"smoke", o.smoke}};
    json jr = json::array();
    for (const Row& r : rows) {
      jr.push_back({{"vessels", r.vessels},
                    {"area_m", r.area_m},
                    {"window_s", num(r.window_s)},
                    {"monitor_cpu_pct", num(r.monitor_cpu_pct)},
                    {"traffic_cpu_pct", num(r.traffic_cpu_pct)},
                    {"rss_mib", num(r.rss_mib)},
                    {"rss_max_mib", num(r.rss_max_mib)},
                    {"hwm_mib", num(r.hwm_mib)},
                    {"samples_per_s", num(r.samples_per_s)},
                    {"expected_per_s", r.expected_per_s},
                    {"gaps_per_s", num(r.gaps_per_s)},
                    {"dds_lost_per_s", num(r.dds_lost_per_s)},
                    {"console_kib_per_s", num(r.console_kib_per_s)},
                    {"fleet_count", r.fleet_count},
                    {"fleet_dropped", r.fleet_dropped},
                    {"alarms", r.alarms},
                    {"fill_s", num(r.fill_s)},
                    {"load_1min", num(r.load_1min)}});
    }
    j["rows"] = std::move(jr);
    json jg = json::array();
    for (const Growth& g : growth) {
      jg.push_back({{"from", g.from},
                    {"to", g.to},
                    {"cpu_slope", num(g.cpu)},
                    {"rss_slope", num(g.rss)},
                    {"hwm_slope", num(g.hwm)},
                    {"samples_slope", num(g.samples)},
                    {"cpu_above_baseline_slope", num(g.cpu_above)},
                    {"rss_above_baseline_slope", num(g.rss_above)}});
    }
    j["growth"] = std::move(jg);
    json jt = json::array();
    for (const Target& t : targets) {
      jt.push_back({{"what", t.what},
                    {"measured", t.measured},
                    {"value", num(t.value)},
                    {"limit", t.limit},
                    {"met", t.measured && t.met}});
    }
    j["targets"] = std::move(jt);
    std::ofstream out(o.json_out, std::ios::trunc);
    out << j.dump(2) << "\n";
    if (!out) {
      spdlog::error("--json-out {}: cannot write", o.json_out);
      return kExitFailed;
    }
  }
  if (smoke_failed) return kExitFailed;
  return o.check && missed ? kExitMissed : kExitOk;
}

/// The smoke's checks: every figure finite, the traffic arrived. @return what failed, or empty.
std::string smoke_problems(const std::vector<Row>& rows) {
  std::string p;
  for (const Row& r : rows) {
    const std::string at = "N=" + std::to_string(r.vessels) + ": ";
    for (const auto& [name, v] : {std::pair{"monitor CPU", r.monitor_cpu_pct},
                                  {"RSS", r.rss_mib},
                                  {"peak RSS", r.hwm_mib},
                                  {"samples/s", r.samples_per_s}}) {
      if (!std::isfinite(v) || v < 0.0) p += at + name + " is " + fmt_num(v, 3) + "; ";
    }
    if (r.vessels > 0 && !(r.samples_per_s > 0.0)) p += at + "no traffic received in the window; ";
  }
  return p;
}

int run_main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "alongside_monitor_scale_bench: the real alongside-monitor (console on, no display) with N "
      "AIS vessels at 1 Hz from the real alongside-traffic; prints monitor CPU, RSS, peak RSS, "
      "samples received per second and the growth between the N values (docs/scale.md)."};
  app.add_option("--vessels", o.vessels, "Vessel counts N to measure, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(std::size_t{1}, std::size_t{100'000}))
      ->capture_default_str();
  app.add_option("--window-s", o.window_s, "Wall seconds of the measurement window per N")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_option("--warmup-s", o.warmup_s,
                 "Wall seconds between the monitor's fleet holding every vessel and the window")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "PositionReports per vessel per second")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  bool secure = false;  // the default; the flag only states it
  auto* secure_flag =
      app.add_flag("--secure", secure,
                   "DDS Security on (the default): --security-dir, identities monitor and traffic");
  auto* insecure_flag =
      app.add_flag("--insecure", o.insecure, "Both processes with --insecure (no DDS Security)");
  secure_flag->excludes(insecure_flag);
  app.add_option("--security-dir", o.security_dir,
                 "PKI directory of the secured runs (identities/monitor and identities/traffic)")
      ->capture_default_str();
  app.add_option("--domain", o.domain,
                 "DDS domain (claimed by a lock in <tmp>/alongside-test-domains; if held and not "
                 "given, another free test domain is used)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--density-per-km2", o.density_per_km2,
                 "Traffic density: the box side is sqrt(N / density) km (unless --area-m)")
      ->check(CLI::Range(0.001, 1e6))
      ->capture_default_str();
  app.add_option("--area-m", o.area_m,
                 "Side of the traffic's square box, m, the same for every N (density then grows "
                 "with N; default: from --density-per-km2)")
      ->check(CLI::Range(1.0, 1e6));
  app.add_option("--consoles", o.consoles,
                 "Console event streams (/api/events) read during the window, as open browser "
                 "consoles would")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  app.add_option("--monitor-cpu", o.monitor_cpu,
                 "Pin the monitor to this CPU (sched_setaffinity; default: not pinned)")
      ->check(CLI::Range(0, 1023));
  app.add_option("--fill-timeout-s", o.fill_timeout_s,
                 "Wall seconds to wait for the monitor's fleet to hold every vessel")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_flag("--baseline,!--no-baseline", o.baseline,
               "Also measure N = 0 (the monitor alone) for the growth above the fixed cost "
               "(default: on; off with --smoke)");
  app.add_option("--json-out", o.json_out, "Write the rows, growth and targets as JSON to FILE");
  app.add_flag("--check", o.check, "Exit 2 when a target is missed (or N = 10000 not measured)");
  app.add_flag("--smoke", o.smoke,
               "Short run for CTest: N = 100, 4 s window, 2 s warm-up, no baseline (each unless "
               "given)");
  app.add_flag("--keep", o.keep, "Keep the run directory (logs, status streams) after success");
  app.add_option("--seed", o.seed, "alongside-traffic --seed")->capture_default_str();
  app.add_option("--monitor-bin", o.monitor_bin, "alongside-monitor executable")
      ->capture_default_str();
  app.add_option("--traffic-bin", o.traffic_bin, "alongside-traffic executable")
      ->capture_default_str();
  app.add_option("--profiles", o.profiles, "Fast DDS profiles file of both processes")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitFailed;
  }
  o.domain_given = app.count("--domain") > 0;
  if (o.smoke) {
    if (app.count("--vessels") == 0) o.vessels = {100};
    if (app.count("--window-s") == 0) o.window_s = 4.0;
    if (app.count("--warmup-s") == 0) o.warmup_s = 2.0;
    if (app.count("--baseline") == 0) o.baseline = false;  // neither --baseline nor --no-baseline
  }
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e [%l] monitor_scale_bench: %v");

  // Bad input: named, before anything starts.
  for (const auto& [option, path] :
       {std::pair{"--monitor-bin", o.monitor_bin}, {"--traffic-bin", o.traffic_bin}}) {
    if (::access(path.c_str(), X_OK) != 0) {
      spdlog::error("option rejected: {} {}: not an executable file", option, path);
      return kExitFailed;
    }
  }
  if (std::error_code ec; !fs::is_regular_file(o.profiles, ec)) {
    spdlog::error("option rejected: --profiles {}: no such file", o.profiles);
    return kExitFailed;
  }
  if (!o.insecure) {
    for (const fs::path& p : {fs::path(o.security_dir) / "identity_ca.pem",
                              fs::path(o.security_dir) / "identities/monitor/cert.pem",
                              fs::path(o.security_dir) / "identities/traffic/cert.pem"}) {
      if (std::error_code ec; !fs::is_regular_file(p, ec)) {
        spdlog::error(
            "option rejected: --security-dir {}: no {} (build the alongside_dev_pki target, or "
            "give --insecure)",
            o.security_dir, p.string());
        return kExitFailed;
      }
    }
  }
  std::sort(o.vessels.begin(), o.vessels.end());
  o.vessels.erase(std::unique(o.vessels.begin(), o.vessels.end()), o.vessels.end());

  std::vector<Row> rows;
  fs::path dir;
  try {
    DomainClaim claim(o.domain, o.domain_given);
    dir =
        fs::temp_directory_path() / ("alongside_monitor_scale_bench_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    Bench bench(o, claim.domain(), dir);
    std::vector<std::size_t> ns;
    if (o.baseline) ns.push_back(0);
    ns.insert(ns.end(), o.vessels.begin(), o.vessels.end());
    for (const std::size_t n : ns) rows.push_back(bench.run(n));
    std::string problems = o.smoke ? smoke_problems(rows) : std::string();
    if (!problems.empty()) spdlog::error("smoke failed: {}", problems);
    const int rc = report(o, claim.domain(), rows, !problems.empty());
    if (rc == kExitFailed || o.keep) {
      spdlog::info("run directory kept: {}", dir.string());
    } else {
      fs::remove_all(dir);
    }
    return rc;
  } catch (const BenchError& e) {
    spdlog::error("{}", e.what());
  } catch (const std::exception& e) {  // filesystem, ...
    spdlog::error("failed: {}", e.what());
  }
  if (!dir.empty()) spdlog::error("run directory kept: {}", dir.string());
  return kExitFailed;
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) { return alongside::bench::run_main(argc, argv); }
