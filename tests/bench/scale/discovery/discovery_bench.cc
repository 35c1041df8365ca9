// alongside_discovery_bench: discovery time with P participants, simple discovery against the
// Fast DDS Discovery Server (issue 10 part 2, docs/scale.md). For each P in --participants and
// each mode in --modes it starts P alongside-discovery-probe processes at once (one DDS
// participant each, discovery_probe.cc) and measures, from the instant it began launching them
// (system_clock, the same host's clock the probes stamp with):
//
//   last      until the LAST probe had matched every other probe's writer and reader
//   median    the median probe's time to that point
//   ready     until the last probe had created its participant, writer and reader (process
//             start-up on this machine, before discovery proper)
//
// Modes:
//   simple    SPDP multicast + SEDP, Fast DDS's default; ROS_DISCOVERY_SERVER removed from the
//             probes' environment
//   server    first a primary and a backup Discovery Server, each `fastdds discovery -i <id>
//             -l 127.0.0.1 -p <port>` (the Python wrapper of fast-discovery-server, in its own
//             process group, stopped by signalling the group), the backup with -i 1 on port+1
//             (and `-b`, a backup file, with --server-backup-file); the probes get
//             ROS_DISCOVERY_SERVER="127.0.0.1:<p0>;127.0.0.1:<p1>" (the list position is the
//             server id, so the servers' -i must be 0 and 1), which makes each a CLIENT of both.
//             Before the first server round a control run checks that the probes really use the
//             servers: --control-probes probes with that environment and no server running
//             must not match within --control-s seconds.
//
// Rounds: --rounds per (P, mode), the modes alternating within a round (simple, server; then
// server, simple; ...) so a busy minute on a shared host falls on both. The table gives the
// median over rounds (and the range of `last`), and per mode the growth between successive P
// as a log-log slope (1: linear, 2: quadratic) plus a least-squares slope over all P.
// --count-datagrams runs every probe on a pass-through fault profile (count_only.pbtxt: UDPv4
// only through the fault transport, which counts datagrams by class) and adds the discovery
// datagrams the probes had sent until each matched (the servers' own are not counted).
//
// Domains: 122 (simple), 123 (server), 124 (control) by default; the bench holds the
// alongside-test-domains lock of each while it runs (tests/common/test_domain.h), so tests that
// claim a domain keep off them. Probes run insecure (a benchmark participant on its own topic).
//
//   alongside_discovery_bench [--participants 10,30,60] [--modes simple,server] [--rounds 3]
//                             [--json-out FILE] [--smoke] [--count-datagrams] [--timeout-s S]
//                             [--control-s S] [--server-port P] [--server-backup-file]
//                             [--work-dir DIR] [--probe-bin F] [--fastdds-bin F] [--profiles F]
//
// Exit codes: 0 every round completed; 1 bad command line, a process could not start, a round
// timed out or a probe exited early, or the control run matched; 3 --json-out not writable;
// 77 server mode requested and no `fastdds` (Debian fastdds-tools) found.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/utsname.h>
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
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

#ifndef ALONGSIDE_DISCOVERY_PROBE_BIN
#define ALONGSIDE_DISCOVERY_PROBE_BIN "alongside-discovery-probe"
#endif
#ifndef ALONGSIDE_FASTDDS_BIN
#define ALONGSIDE_FASTDDS_BIN ""
#endif
#ifndef ALONGSIDE_PROFILES_FILE
#define ALONGSIDE_PROFILES_FILE ""
#endif
#ifndef ALONGSIDE_DISCOVERY_COUNT_PROFILE
#define ALONGSIDE_DISCOVERY_COUNT_PROFILE ""
#endif

namespace alongside::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kOutputFailed = 3;
constexpr int kSkipped = 77;

/// Environment variables the probes must not inherit (they would change discovery, profiles,
/// transport or security behind the bench's back); the bench sets what it means to.
const std::vector<std::string> kStrippedEnv = {"ROS_DISCOVERY_SERVER",
                                               "ROS_SUPER_CLIENT",
                                               "ALONGSIDE_FAULT_PROFILE",
                                               "FASTDDS_DEFAULT_PROFILES_FILE",
                                               "FASTRTPS_DEFAULT_PROFILES_FILE",
                                               "ALONGSIDE_SECURITY_DIR",
                                               "ROS_LOCALHOST_ONLY",
                                               "ROS_DOMAIN_ID"};

struct Options {
  std::vector<int> participants{10, 30, 60};
  std::vector<std::string> modes{"simple", "server"};
  int rounds = 3;
  std::string json_out;
  bool smoke = false;
  bool count_datagrams = false;
  double timeout_s = 180.0;
  double stop_timeout_s = 30.0;
  double server_start_timeout_s = 20.0;
  double control_s = 5.0;
  int control_probes = 3;
  int server_port = 22020;
  bool server_backup_file = false;
  int domain_simple = 122;
  int domain_server = 123;
  int domain_control = 124;
  std::string work_dir;
  std::string probe_bin = ALONGSIDE_DISCOVERY_PROBE_BIN;
  std::string fastdds_bin = ALONGSIDE_FASTDDS_BIN;
  std::string profiles = ALONGSIDE_PROFILES_FILE;
  std::string count_profile = ALONGSIDE_DISCOVERY_COUNT_PROFILE;
  std::string participant_profile;
  std::string extra_profiles;
  std::string log_level = "info";
};

/// SIGINT/SIGTERM to the bench: the handler only counts; the round in progress stops its
/// processes and the bench exits 1 (the probes and servers are in their own process groups, so
/// a terminal's Ctrl-C reaches only the bench).
std::atomic<int> g_signals{0};
void on_signal(int) { g_signals.fetch_add(1); }

std::int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The last `n` lines of a file, for error messages.
std::string tail(const fs::path& p, int n) {
  const std::string text = slurp(p);
  std::size_t pos = text.size();
  for (int i = 0; i <= n && pos > 0; ++i) {
    pos = text.rfind('\n', pos - 1);
    if (pos == std::string::npos) return text;
  }
  return text.substr(pos + 1);
}

/// key=value tokens of a probe line after its first word.
std::map<std::string, std::string> fields(const std::string& line) {
  std::map<std::string, std::string> out;
  std::istringstream in(line);
  std::string token;
  in >> token;  // the line's kind
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq != std::string::npos) out[token.substr(0, eq)] = token.substr(eq + 1);
  }
  return out;
}

/// A child process started with posix_spawn: stdout to a pipe the bench reads (or a file),
/// stderr to a file, its own working directory and environment, in a given process group.
class Child {
 public:
  /// @param pgid 0: a new process group led by the child; > 0: join that group.
  Child(const std::vector<std::string>& argv, const std::vector<std::string>& env,
        const fs::path& cwd, const fs::path& stderr_file, bool stdout_pipe, pid_t pgid)
      : stderr_file_(stderr_file) {
    int fds[2] = {-1, -1};
    const fs::path stdout_file = cwd / "stdout.txt";
    if (stdout_pipe && ::pipe2(fds, O_CLOEXEC) != 0) {
      throw std::runtime_error("pipe2 failed for " + argv[0] + ": " + std::strerror(errno));
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (stdout_pipe) {
      posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
    } else {
      posix_spawn_file_actions_addopen(&fa, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
    }
    posix_spawn_file_actions_addopen(&fa, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(
        &attr,
        static_cast<short>(POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF));
    posix_spawnattr_setpgroup(&attr, pgid);
    sigset_t none, defaults;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    sigaddset(&defaults, SIGPIPE);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    std::vector<char*> args, envp;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    const int rc = posix_spawnp(&pid_, args[0], &fa, &attr, args.data(), envp.data());
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    if (stdout_pipe) ::close(fds[1]);
    if (rc != 0) {
      if (stdout_pipe) ::close(fds[0]);
      throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
    }
    fd_ = stdout_pipe ? fds[0] : -1;
  }
  ~Child() {
    if (fd_ >= 0) ::close(fd_);
    if (!exit_code_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  int fd() const { return fd_; }
  const fs::path& stderr_file() const { return stderr_file_; }

  /// Reads what the pipe holds; returns the complete lines. Sets eof() at end of stream.
  std::vector<std::string> read_lines() {
    std::vector<std::string> lines;
    if (fd_ < 0) return lines;
    char buf[4096];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n <= 0) {
      if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        ::close(fd_);
        fd_ = -1;
        eof_ = true;
      }
      return lines;
    }
    pending_.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = pending_.find('\n')) != std::string::npos) {
      lines.push_back(pending_.substr(0, nl));
      pending_.erase(0, nl + 1);
    }
    return lines;
  }
  bool eof() const { return eof_; }

  /// Non-blocking: the exit code (128 + signal if killed) once the process has exited.
  std::optional<int> poll_exit() {
    if (exit_code_) return exit_code_;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return exit_code_;
  }
  bool exited() { return poll_exit().has_value(); }

 private:
  fs::path stderr_file_;
  pid_t pid_ = -1;
  int fd_ = -1;
  bool eof_ = false;
  std::string pending_;
  std::optional<int> exit_code_;
};

/// Waits until every child has exited or the deadline passes (polling waitpid with WNOHANG).
bool wait_all_exited(std::vector<Child*>& children, double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    bool all = true;
    for (Child* c : children) all = c->exited() && all;
    if (all) return true;
    if (Clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

/// The environment of a child: the bench's, less kStrippedEnv, plus `extra` (NAME=value).
std::vector<std::string> child_env(const std::vector<std::string>& extra) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string entry(*e);
    const std::string name = entry.substr(0, entry.find('='));
    if (std::find(kStrippedEnv.begin(), kStrippedEnv.end(), name) == kStrippedEnv.end()) {
      env.push_back(entry);
    }
  }
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

/// True when a UDP socket is bound to 127.0.0.1:port (or 0.0.0.0:port), from /proc/net/udp.
bool udp_port_bound(int port) {
  std::ifstream in("/proc/net/udp");
  std::string line;
  char want_lo[32], want_any[32];
  std::snprintf(want_lo, sizeof want_lo, "0100007F:%04X", static_cast<unsigned>(port));
  std::snprintf(want_any, sizeof want_any, "00000000:%04X", static_cast<unsigned>(port));
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string slot, local;
    s >> slot >> local;
    if (local == want_lo || local == want_any) return true;
  }
  return false;
}

/// True while any process of group `pgid` exists.
bool group_alive(pid_t pgid) { return ::kill(-pgid, 0) == 0 || errno == EPERM; }

/// The Discovery Servers of one server-mode round: primary (-i 0, port) and backup (-i 1,
/// port + 1), each in its own process group; the destructor stops both groups.
class DiscoveryServers {
 public:
  DiscoveryServers(const Options& o, const fs::path& dir) {
    for (int id = 0; id < 2; ++id) {
      const int port = o.server_port + id;
      const fs::path sdir = dir / ("server" + std::to_string(id));
      fs::create_directories(sdir);
      std::vector<std::string> argv{o.fastdds_bin, "discovery", "-i", std::to_string(id),
                                    "-l",          "127.0.0.1", "-p", std::to_string(port)};
      if (id == 1 && o.server_backup_file) argv.push_back("-b");
      if (udp_port_bound(port)) {
        throw std::runtime_error("discovery server port " + std::to_string(port) +
                                 " is already bound (another server running?); choose "
                                 "--server-port");
      }
      servers_.push_back(
          std::make_unique<Child>(argv, child_env({}), sdir, sdir / "stderr.txt", false, 0));
      ports_.push_back(port);
    }
    const auto start = Clock::now();
    for (std::size_t i = 0; i < servers_.size(); ++i) {
      while (!udp_port_bound(ports_[i])) {
        if (servers_[i]->exited()) {
          throw std::runtime_error("discovery server " + std::to_string(i) + " exited with " +
                                   std::to_string(*servers_[i]->poll_exit()) + ": " +
                                   tail(servers_[i]->stderr_file(), 5));
        }
        if (g_signals.load() > 0) throw std::runtime_error("interrupted by a signal");
        if (seconds_since(start) > o.server_start_timeout_s) {
          throw std::runtime_error("discovery server " + std::to_string(i) + " not listening on " +
                                   "127.0.0.1:" + std::to_string(ports_[i]) + " within " +
                                   std::to_string(o.server_start_timeout_s) + " s");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    started_s_ = seconds_since(start);
  }
  ~DiscoveryServers() { stop(); }
  DiscoveryServers(const DiscoveryServers&) = delete;
  DiscoveryServers& operator=(const DiscoveryServers&) = delete;

  /// "127.0.0.1:p0;127.0.0.1:p1": the clients' ROS_DISCOVERY_SERVER.
  std::string client_list() const {
    std::string s;
    for (std::size_t i = 0; i < ports_.size(); ++i) {
      if (i) s += ';';
      s += "127.0.0.1:" + std::to_string(ports_[i]);
    }
    return s;
  }
  double started_s() const { return started_s_; }

  /// SIGINT to each group (fast-discovery-server waits for Ctrl-C; the wrapper and it are both
  /// in the group), then SIGTERM, then SIGKILL, each time waiting up to 5 s for the whole group
  /// (wrapper and server) to be gone.
  void stop() {
    for (int sig : {SIGINT, SIGTERM, SIGKILL}) {
      bool any = false;
      for (auto& s : servers_) {
        if (group_alive(s->pid())) {
          ::kill(-s->pid(), sig);
          any = true;
        }
      }
      if (!any) break;
      const auto end = Clock::now() + std::chrono::seconds(5);
      for (;;) {
        bool alive = false;
        for (auto& s : servers_) {
          s->poll_exit();  // reap the wrapper
          alive = group_alive(s->pid()) || alive;
        }
        if (!alive || Clock::now() >= end) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    servers_.clear();
  }

 private:
  std::vector<std::unique_ptr<Child>> servers_;
  std::vector<int> ports_;
  double started_s_ = 0.0;
};

struct ProbeResult {
  std::optional<double> ready_s, matched_s;
  std::optional<std::uint64_t> discovery_sent, discovery_received;
};

struct RoundResult {
  int participants = 0;
  std::string mode;
  int round = 0;
  bool ok = false;
  std::string error;
  double server_start_s = 0.0;
  std::vector<ProbeResult> probes;
  int matched = 0;
  double last_s = 0.0, median_s = 0.0, last_ready_s = 0.0;
  std::optional<std::uint64_t> discovery_sent;  ///< sum over probes, until each matched
  int killed_at_stop = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Starts `n` probes on `domain` with `extra_env`, reads their lines until all matched, the
/// deadline passes, or one exits early; then stops them. Fills `r`.
void run_probes(const Options& o, int n, int domain, const std::vector<std::string>& extra_env,
                const fs::path& dir, double timeout_s, bool expect_match, RoundResult& r) {
  std::vector<std::unique_ptr<Child>> probes;
  r.probes.assign(static_cast<std::size_t>(n), ProbeResult{});
  std::vector<std::string> more_env = extra_env;
  if (!o.extra_profiles.empty())
    more_env.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" + o.extra_profiles);
  const std::vector<std::string> env = child_env(more_env);
  const auto start = Clock::now();
  const std::int64_t launch_ns = unix_ns_now();
  const auto since_launch = [launch_ns](const std::string& ns) {
    return static_cast<double>(std::stoll(ns) - launch_ns) * 1e-9;
  };
  pid_t pgid = 0;
  try {
    for (int i = 0; i < n; ++i) {
      const fs::path pdir = dir / ("probe" + std::to_string(i));
      fs::create_directories(pdir);
      std::vector<std::string> argv{o.probe_bin,
                                    "--expect",
                                    std::to_string(n - 1),
                                    "--domain",
                                    std::to_string(domain),
                                    "--insecure",
                                    "--stop-with-parent",
                                    "--match-timeout-s",
                                    std::to_string(timeout_s + 10.0)};
      if (!o.profiles.empty()) argv.insert(argv.end(), {"--profiles", o.profiles});
      if (!o.participant_profile.empty()) {
        argv.insert(argv.end(), {"--participant-profile", o.participant_profile});
      }
      if (o.count_datagrams) argv.insert(argv.end(), {"--fault-profile", o.count_profile});
      probes.push_back(std::make_unique<Child>(argv, env, pdir, pdir / "stderr.txt", true, pgid));
      if (pgid == 0) pgid = probes.back()->pid();
    }
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  const double spawn_s = seconds_since(start);
  spdlog::debug("spawned probes={} spawn_s={:.3f}", probes.size(), spawn_s);

  std::vector<pollfd> pfds;
  while (r.error.empty()) {
    pfds.clear();
    std::vector<Child*> open;
    for (auto& p : probes) {
      if (p->fd() >= 0) {
        pfds.push_back({p->fd(), POLLIN, 0});
        open.push_back(p.get());
      }
    }
    if (r.matched == n) break;
    if (g_signals.load() > 0) {
      r.error = "interrupted by a signal";
      break;
    }
    const double left_s = timeout_s - seconds_since(start);
    if (left_s <= 0.0) {
      if (expect_match) {
        r.error = "timeout: " + std::to_string(r.matched) + " of " + std::to_string(n) +
                  " probes matched within " + std::to_string(timeout_s) + " s";
      }
      break;
    }
    if (open.empty()) break;
    const int rc =
        ::poll(pfds.data(), pfds.size(), static_cast<int>(std::min(left_s * 1000.0, 1000.0)) + 1);
    if (rc < 0 && errno != EINTR) {
      r.error = std::string("poll failed: ") + std::strerror(errno);
      break;
    }
    for (std::size_t k = 0; k < pfds.size(); ++k) {
      if (pfds[k].revents == 0) continue;
      Child* c = open[k];
      const std::size_t i = static_cast<std::size_t>(
          std::find_if(probes.begin(), probes.end(), [c](auto& p) { return p.get() == c; }) -
          probes.begin());
      for (const std::string& line : c->read_lines()) {
        const auto f = fields(line);
        if (line.rfind("ready ", 0) == 0 && f.count("unix_ns")) {
          r.probes[i].ready_s = since_launch(f.at("unix_ns"));
        } else if (line.rfind("matched_all ", 0) == 0 && f.count("unix_ns")) {
          r.probes[i].matched_s = since_launch(f.at("unix_ns"));
          if (f.count("discovery_sent")) {
            r.probes[i].discovery_sent = std::stoull(f.at("discovery_sent"));
            r.probes[i].discovery_received = std::stoull(f.at("discovery_received"));
          }
          ++r.matched;
        }
      }
      if (c->eof() && !r.probes[i].matched_s) {
        c->poll_exit();
        r.error = "probe" + std::to_string(i) +
                  " closed its output before matching: " + tail(c->stderr_file(), 5);
      }
    }
  }

  // Stop: SIGTERM every probe, then SIGKILL what is left after --stop-timeout-s.
  std::vector<Child*> all;
  for (auto& p : probes) {
    ::kill(p->pid(), SIGTERM);
    all.push_back(p.get());
  }
  if (!wait_all_exited(all, o.stop_timeout_s)) {
    for (Child* c : all) {
      if (!c->exited()) {
        ::kill(c->pid(), SIGKILL);
        ++r.killed_at_stop;
      }
    }
    wait_all_exited(all, 5.0);
  }
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const std::optional<int> code = probes[i]->poll_exit();
    if (code && *code != 0 && code != 128 + SIGKILL && r.error.empty()) {
      r.error = "probe" + std::to_string(i) + " exited with " + std::to_string(*code) + ": " +
                tail(probes[i]->stderr_file(), 5);
    }
  }
  if (r.killed_at_stop > 0) {
    spdlog::warn(
        "probes killed at stop killed={} (no exit within {} s of SIGTERM); cleaning "
        "their shared memory",
        r.killed_at_stop, o.stop_timeout_s);
    if (!o.fastdds_bin.empty()) {
      Child clean({o.fastdds_bin, "shm", "clean"}, child_env({}), dir, dir / "shm_clean.txt", false,
                  0);
      std::vector<Child*> one{&clean};
      wait_all_exited(one, 30.0);
    }
  }

  std::vector<double> matched, ready;
  std::uint64_t sent = 0;
  bool counted = false;
  for (const auto& p : r.probes) {
    if (p.matched_s) matched.push_back(*p.matched_s);
    if (p.ready_s) ready.push_back(*p.ready_s);
    if (p.discovery_sent) {
      sent += *p.discovery_sent;
      counted = true;
    }
  }
  if (!matched.empty()) {
    r.last_s = *std::max_element(matched.begin(), matched.end());
    r.median_s = median(matched);
  }
  if (!ready.empty()) r.last_ready_s = *std::max_element(ready.begin(), ready.end());
  if (counted) r.discovery_sent = sent;
  r.ok = r.error.empty() && r.matched == n;
}

/// Holds the alongside-test-domains lock of a domain (test_domain.h) while the bench runs.
class DomainLock {
 public:
  explicit DomainLock(int domain) {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path dir = fs::path(tmp && *tmp ? tmp : "/tmp") / "alongside-test-domains";
    std::error_code ec;
    fs::create_directories(dir, ec);
    const std::string path = (dir / (std::to_string(domain) + ".lock")).string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      spdlog::warn("domain {} is held by another test process ({}); running on it anyway", domain,
                   path);
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~DomainLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  DomainLock(const DomainLock&) = delete;
  DomainLock& operator=(const DomainLock&) = delete;

 private:
  int fd_ = -1;
};

std::string machine_line() {
  std::string model = "unknown CPU";
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname u{};
  ::uname(&u);
  std::string load = slurp("/proc/loadavg");
  if (!load.empty() && load.back() == '\n') load.pop_back();
  return std::to_string(std::thread::hardware_concurrency()) + " cores (" + model + "), " +
         u.sysname + " " + u.release + ", loadavg " + load;
}

/// "a,b,c" of a list of numbers or strings.
template <typename T>
std::string join(const std::vector<T>& items) {
  std::ostringstream s;
  for (std::size_t i = 0; i < items.size(); ++i) s << (i ? "," : "") << items[i];
  return s.str();
}

/// Least-squares slope of log(y) on log(x).
double loglog_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double d = static_cast<double>(n) * sxx - sx * sx;
  return d == 0.0 ? std::nan("") : (static_cast<double>(n) * sxy - sx * sy) / d;
}

std::string growth_word(double slope) {
  if (!std::isfinite(slope)) return "n/a";
  if (slope < 0.5) return "sub-linear";
  if (slope < 1.4) return "about linear";
  if (slope < 1.7) return "between linear and quadratic";
  if (slope < 2.4) return "about quadratic";
  return "super-quadratic";
}

std::string num(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

struct Summary {
  int participants = 0;
  std::string mode;
  int rounds_ok = 0, rounds = 0;
  double last_s = NAN, last_min_s = NAN, last_max_s = NAN, median_s = NAN, ready_s = NAN;
  double datagrams = NAN;
};

int run(int argc, char** argv) {
  CLI::App app{
      "alongside_discovery_bench: time until P alongside-discovery-probe processes have all "
      "discovered each other, with simple discovery and with a primary + backup Fast DDS "
      "Discovery Server; prints a table and the growth with P (log-log slope)."};
  Options o;
  app.add_option("--participants", o.participants, "Participant counts P (each >= 2)")
      ->delimiter(',')
      ->check(CLI::Range(2, 500))
      ->capture_default_str();
  app.add_option("--modes", o.modes, "Discovery modes: simple, server")
      ->delimiter(',')
      ->check(CLI::IsMember({"simple", "server"}))
      ->capture_default_str();
  app.add_option("--rounds", o.rounds, "Rounds per (P, mode); the table gives medians")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--json-out", o.json_out, "Write every round's figures as JSON to this file");
  app.add_flag("--smoke", o.smoke,
               "Short run: P = 10, both modes, 1 round, 3 s control run (the CTest smoke)");
  app.add_flag("--count-datagrams", o.count_datagrams,
               "Probes on a pass-through fault profile (UDPv4 only) to count the discovery "
               "datagrams they send until matched");
  app.add_option("--timeout-s", o.timeout_s, "Deadline per round for every probe to match")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  app.add_option("--stop-timeout-s", o.stop_timeout_s,
                 "After SIGTERM, seconds before the probes left are SIGKILLed")
      ->check(CLI::Range(0.1, 600.0))
      ->capture_default_str();
  app.add_option("--control-s", o.control_s,
                 "Server mode: seconds the control probes (ROS_DISCOVERY_SERVER set, no server "
                 "running) must stay unmatched (0: no control run)")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--control-probes", o.control_probes, "Probes in the control run")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  app.add_option("--server-port", o.server_port,
                 "UDP port of the primary Discovery Server on 127.0.0.1; the backup's is +1")
      ->check(CLI::Range(1024, 65534))
      ->capture_default_str();
  app.add_flag("--server-backup-file", o.server_backup_file,
               "Start the backup server with -b (BACKUP type: keeps a backup file to restore "
               "its state after a crash)");
  app.add_option("--domain-simple", o.domain_simple, "DDS domain of the simple rounds")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--domain-server", o.domain_server, "DDS domain of the server rounds")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--domain-control", o.domain_control, "DDS domain of the control run")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--work-dir", o.work_dir,
                 "Directory for the processes' logs (default: a new /tmp/alongside-discovery-*)");
  app.add_option("--probe-bin", o.probe_bin, "alongside-discovery-probe executable")
      ->capture_default_str();
  app.add_option("--fastdds-bin", o.fastdds_bin, "fastdds executable (Debian fastdds-tools)")
      ->capture_default_str();
  app.add_option("--profiles", o.profiles, "QoS profiles file for the probes")
      ->capture_default_str();
  app.add_option("--participant-profile", o.participant_profile,
                 "Participant profile of the probes (default: the probes' alongside_participant)");
  app.add_option(
         "--extra-profiles", o.extra_profiles,
         "A profiles file the probes' Fast DDS loads first (FASTRTPS_DEFAULT_PROFILES_FILE), "
         "e.g. discovery_profiles.xml with discovery variants for --participant-profile")
      ->check(CLI::ExistingFile);
  app.add_option("--count-profile", o.count_profile,
                 "Fault profile of the probes with --count-datagrams: count_only.pbtxt passes "
                 "everything; loss20_discovery.pbtxt drops 20 % of what each probe sends")
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kFailed;
  }
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l alongside_discovery_bench: %v");
  spdlog::set_level(spdlog::level::from_str(o.log_level));
  if (o.smoke) {
    o.participants = {10};
    o.modes = {"simple", "server"};
    o.rounds = 1;
    o.control_s = std::min(o.control_s, 3.0);
    o.timeout_s = std::min(o.timeout_s, 90.0);
  }
  std::sort(o.participants.begin(), o.participants.end());
  o.participants.erase(std::unique(o.participants.begin(), o.participants.end()),
                       o.participants.end());
  const bool server_mode = std::count(o.modes.begin(), o.modes.end(), "server") > 0;
  if (server_mode && o.fastdds_bin.empty()) {
    spdlog::error(
        "--fastdds-bin: no fastdds executable (install Debian fastdds-tools); server "
        "mode cannot run");
    return kSkipped;
  }
  if (server_mode && !fs::exists(o.fastdds_bin)) {
    spdlog::error("--fastdds-bin {}: no such file (install Debian fastdds-tools)", o.fastdds_bin);
    return kSkipped;
  }
  if (!fs::exists(o.probe_bin)) {
    spdlog::error("--probe-bin {}: no such file (build alongside-discovery-probe)", o.probe_bin);
    return kFailed;
  }
  if (o.count_datagrams && !fs::exists(o.count_profile)) {
    spdlog::error("--count-profile {}: no such file", o.count_profile);
    return kFailed;
  }
  fs::path work;
  if (o.work_dir.empty()) {
    std::string tmpl = (fs::temp_directory_path() / "alongside-discovery-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) {
      spdlog::error("cannot make a work directory from {}: {}", tmpl, std::strerror(errno));
      return kFailed;
    }
    work = tmpl;
  } else {
    work = o.work_dir;
    std::error_code ec;
    fs::create_directories(work, ec);
    if (ec) {
      spdlog::error("--work-dir {}: {}", o.work_dir, ec.message());
      return kFailed;
    }
  }
  ::signal(SIGPIPE, SIG_IGN);
  ::signal(SIGINT, on_signal);
  ::signal(SIGTERM, on_signal);
  DomainLock lock_simple(o.domain_simple), lock_server(o.domain_server),
      lock_control(o.domain_control);
  const std::string machine = machine_line();
  spdlog::info(
      "start participants={} modes={} rounds={} count_datagrams={} participant_profile={} "
      "extra_profiles={} work_dir={} machine=\"{}\"",
      join(o.participants), join(o.modes), o.rounds, o.count_datagrams,
      o.participant_profile.empty() ? "default" : o.participant_profile,
      o.extra_profiles.empty() ? "none" : o.extra_profiles, work.string(), machine);

  nlohmann::json json;
  json["machine"] = machine;
  json["count_datagrams"] = o.count_datagrams;
  json["participant_profile"] = o.participant_profile;
  json["extra_profiles"] = o.extra_profiles;
  json["rounds"] = nlohmann::json::array();
  bool failed = false;

  // Control: with ROS_DISCOVERY_SERVER pointing at servers that are not running, nothing matches.
  std::optional<bool> control_passed;
  if (server_mode && o.control_s > 0.0) {
    RoundResult c;
    c.participants = o.control_probes;
    c.mode = "control";
    const std::string list = "127.0.0.1:" + std::to_string(o.server_port) +
                             ";127.0.0.1:" + std::to_string(o.server_port + 1);
    if (udp_port_bound(o.server_port) || udp_port_bound(o.server_port + 1)) {
      spdlog::error("control run impossible: a server already listens on --server-port {} or {}",
                    o.server_port, o.server_port + 1);
      return kFailed;
    }
    run_probes(o, o.control_probes, o.domain_control, {"ROS_DISCOVERY_SERVER=" + list},
               work / "control", o.control_s, false, c);
    const bool all_ready = std::all_of(c.probes.begin(), c.probes.end(), [](const ProbeResult& pr) {
      return pr.ready_s.has_value();
    });
    if (!all_ready && c.error.empty()) c.error = "not every control probe came up (no ready line)";
    control_passed = c.matched == 0 && c.error.empty();
    spdlog::info("control run (no server running) probes={} matched={} within_s={} -> {}",
                 o.control_probes, c.matched, o.control_s,
                 *control_passed ? "PASS: the probes depend on the servers"
                                 : "FAIL: probes matched without a server");
    json["control"] = {{"probes", o.control_probes},
                       {"seconds", o.control_s},
                       {"matched", c.matched},
                       {"passed", *control_passed},
                       {"error", c.error}};
    if (!*control_passed) failed = true;
  }

  std::vector<RoundResult> results;
  for (int p : o.participants) {
    for (int round = 0; round < o.rounds; ++round) {
      std::vector<std::string> order = o.modes;
      if (round % 2 == 1) std::reverse(order.begin(), order.end());
      for (const std::string& mode : order) {
        if (g_signals.load() > 0) break;
        RoundResult r;
        r.participants = p;
        r.mode = mode;
        r.round = round;
        const fs::path dir =
            work / (mode + "_p" + std::to_string(p) + "_r" + std::to_string(round));
        fs::create_directories(dir);
        try {
          if (mode == "server") {
            DiscoveryServers servers(o, dir);
            r.server_start_s = servers.started_s();
            run_probes(o, p, o.domain_server, {"ROS_DISCOVERY_SERVER=" + servers.client_list()},
                       dir, o.timeout_s, true, r);
          } else {
            run_probes(o, p, o.domain_simple, {}, dir, o.timeout_s, true, r);
          }
        } catch (const std::exception& e) {
          r.error = e.what();
          r.ok = false;
        }
        if (r.ok) {
          spdlog::info(
              "round P={} mode={} round={} last_s={:.3f} median_s={:.3f} "
              "last_ready_s={:.3f} discovery_sent={} killed_at_stop={}",
              p, mode, round, r.last_s, r.median_s, r.last_ready_s,
              r.discovery_sent ? std::to_string(*r.discovery_sent) : "-", r.killed_at_stop);
        } else {
          failed = true;
          spdlog::error("round P={} mode={} round={} failed: {} (logs: {})", p, mode, round,
                        r.error, dir.string());
        }
        nlohmann::json jr{{"participants", p},
                          {"mode", mode},
                          {"round", round},
                          {"ok", r.ok},
                          {"error", r.error},
                          {"matched", r.matched},
                          {"last_s", r.last_s},
                          {"median_s", r.median_s},
                          {"last_ready_s", r.last_ready_s},
                          {"server_start_s", r.server_start_s},
                          {"killed_at_stop", r.killed_at_stop}};
        if (r.discovery_sent) jr["discovery_datagrams_sent"] = *r.discovery_sent;
        nlohmann::json probes = nlohmann::json::array();
        for (const auto& pr : r.probes) {
          nlohmann::json jp;
          jp["ready_s"] = pr.ready_s ? nlohmann::json(*pr.ready_s) : nlohmann::json();
          jp["matched_s"] = pr.matched_s ? nlohmann::json(*pr.matched_s) : nlohmann::json();
          if (pr.discovery_sent) jp["discovery_sent"] = *pr.discovery_sent;
          if (pr.discovery_received) jp["discovery_received"] = *pr.discovery_received;
          probes.push_back(jp);
        }
        jr["probes"] = probes;
        json["rounds"].push_back(jr);
        results.push_back(std::move(r));
      }
    }
  }

  if (g_signals.load() > 0) {
    spdlog::error("interrupted by a signal: the table has the rounds that ran");
    failed = true;
  }

  // Summaries per (P, mode): medians over the rounds that completed.
  std::vector<Summary> summaries;
  for (const std::string& mode : o.modes) {
    for (int p : o.participants) {
      Summary s;
      s.participants = p;
      s.mode = mode;
      std::vector<double> last, med, ready, dg;
      for (const auto& r : results) {
        if (r.participants != p || r.mode != mode) continue;
        ++s.rounds;
        if (!r.ok) continue;
        ++s.rounds_ok;
        last.push_back(r.last_s);
        med.push_back(r.median_s);
        ready.push_back(r.last_ready_s);
        if (r.discovery_sent) dg.push_back(static_cast<double>(*r.discovery_sent));
      }
      if (!last.empty()) {
        s.last_s = median(last);
        s.last_min_s = *std::min_element(last.begin(), last.end());
        s.last_max_s = *std::max_element(last.begin(), last.end());
        s.median_s = median(med);
        s.ready_s = median(ready);
      }
      if (!dg.empty()) s.datagrams = median(dg);
      summaries.push_back(s);
    }
  }

  std::ostringstream t;
  t << "\n## Discovery time, simple discovery vs Discovery Server (primary + backup)\n\n"
    << "Machine: " << machine << ". Probes: one process = one participant, StaticVoyageData "
    << "writer + reader (RELIABLE, TRANSIENT_LOCAL), "
    << (o.count_datagrams ? "UDPv4 only (pass-through fault transport, counting)"
                          : "default transports (shared memory + UDPv4)")
    << ", participant profile "
    << (o.participant_profile.empty() ? "alongside_participant" : o.participant_profile)
    << ". Times from the launch of the first probe; medians over rounds.\n\n"
    << "| P | mode | rounds ok | last matched s | last range s | median probe s | last ready s |"
    << (o.count_datagrams ? " disc. datagrams sent | per probe |" : "") << "\n"
    << "|---:|---|---:|---:|---:|---:|---:|" << (o.count_datagrams ? "---:|---:|" : "") << "\n";
  for (const auto& s : summaries) {
    t << "| " << s.participants << " | " << s.mode << " | " << s.rounds_ok << "/" << s.rounds
      << " | " << num(s.last_s) << " | " << num(s.last_min_s) << "-" << num(s.last_max_s) << " | "
      << num(s.median_s) << " | " << num(s.ready_s) << " |";
    if (o.count_datagrams) {
      t << " " << num(s.datagrams, 0) << " | " << num(s.datagrams / s.participants, 0) << " |";
    }
    t << "\n";
  }
  if (control_passed) {
    t << "\nControl (ROS_DISCOVERY_SERVER set, no server running, " << o.control_probes
      << " probes, " << num(o.control_s, 0) << " s): "
      << (*control_passed ? "none matched (PASS: the probes discover only through the servers)"
                          : "FAIL: probes matched without a server")
      << "\n";
  }
  nlohmann::json growth = nlohmann::json::array();
  if (o.participants.size() >= 2) {
    t << "\nGrowth with P (log-log slope of the median over rounds: 1 linear, 2 quadratic):\n\n"
      << "| mode | figure | P range | slope | reads as |\n|---|---|---|---:|---|\n";
    for (const std::string& mode : o.modes) {
      struct Figure {
        const char* name;
        double Summary::*field;
      };
      std::vector<Figure> figures{{"last matched", &Summary::last_s},
                                  {"median probe", &Summary::median_s},
                                  {"last ready", &Summary::ready_s}};
      if (o.count_datagrams) figures.push_back({"disc. datagrams", &Summary::datagrams});
      for (const auto& f : figures) {
        std::vector<double> xs, ys;
        for (const auto& s : summaries) {
          if (s.mode != mode || !std::isfinite(s.*(f.field)) || !(s.*(f.field) > 0.0)) continue;
          xs.push_back(s.participants);
          ys.push_back(s.*(f.field));
        }
        for (std::size_t i = 1; i < xs.size(); ++i) {
          const double slope = loglog_slope({xs[i - 1], xs[i]}, {ys[i - 1], ys[i]});
          t << "| " << mode << " | " << f.name << " | " << xs[i - 1] << "-" << xs[i] << " | "
            << num(slope) << " | " << growth_word(slope) << " |\n";
          growth.push_back({{"mode", mode},
                            {"figure", f.name},
                            {"from", xs[i - 1]},
                            {"to", xs[i]},
                            {"slope", slope}});
        }
        if (xs.size() >= 3) {
          const double slope = loglog_slope(xs, ys);
          t << "| " << mode << " | " << f.name << " | " << xs.front() << "-" << xs.back()
            << " (fit) | " << num(slope) << " | " << growth_word(slope) << " |\n";
          growth.push_back({{"mode", mode},
                            {"figure", f.name},
                            {"from", xs.front()},
                            {"to", xs.back()},
                            {"slope", slope},
                            {"fit", true}});
        }
      }
    }
  }
  std::cout << t.str() << "\nLogs: " << work.string() << "\n" << std::flush;

  json["growth"] = growth;
  nlohmann::json js = nlohmann::json::array();
  for (const auto& s : summaries) {
    js.push_back({{"participants", s.participants},
                  {"mode", s.mode},
                  {"rounds_ok", s.rounds_ok},
                  {"rounds", s.rounds},
                  {"last_s", s.last_s},
                  {"last_min_s", s.last_min_s},
                  {"last_max_s", s.last_max_s},
                  {"median_s", s.median_s},
                  {"last_ready_s", s.ready_s},
                  {"discovery_datagrams_sent",
                   std::isfinite(s.datagrams) ? nlohmann::json(s.datagrams) : nlohmann::json()}});
  }
  json["summary"] = js;
  if (!o.json_out.empty()) {
    std::ofstream out(o.json_out, std::ios::out | std::ios::trunc);
    out << json.dump(2) << "\n";
    out.flush();
    if (!out) {
      spdlog::error("--json-out {} cannot be written", o.json_out);
      return kOutputFailed;
    }
  }
  return failed ? kFailed : kOk;
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) {
  try {
    return alongside::bench::run(argc, argv);
  } catch (const std::exception& e) {
    spdlog::error("failed: {}", e.what());
    return 1;
  }
}
