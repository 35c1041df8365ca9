#include "services/fleet/launcher.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace alongside::fleet {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<int> g_stop_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free int");
int g_wake_pipe[2] = {-1, -1};

extern "C" void on_launcher_signal(int sig) {
  const int saved_errno = errno;
  if (sig != SIGCHLD) g_stop_signals.fetch_add(1);
  const char byte = 0;
  // Non-blocking: when the pipe is full the loop is awake anyway.
  [[maybe_unused]] const ssize_t n = ::write(g_wake_pipe[1], &byte, 1);
  errno = saved_errno;
}

/// Lines kept per process for the report of its death.
constexpr std::size_t kLastLines = 8;
/// A line longer than this is passed on in pieces.
constexpr std::size_t kMaxLine = 64 * 1024;
/// After the last child is reaped, how long output still held open (by a grandchild) is read.
constexpr auto kDrainGrace = std::chrono::seconds(2);

std::string signal_name(int sig) {
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

void write_all(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // stderr gone (EPIPE): nothing to do about it
    off += static_cast<std::size_t>(n);
  }
}

enum class Result { kRunning, kOk, kStopped, kFailed, kKilled, kNotStarted };

const char* result_name(Result r) {
  switch (r) {
    case Result::kRunning:
      return "running";
    case Result::kOk:
      return "ok";
    case Result::kStopped:
      return "stopped";
    case Result::kFailed:
      return "failed";
    case Result::kKilled:
      return "killed";
    case Result::kNotStarted:
      break;
  }
  return "not_started";
}

struct Stream {
  int fd = -1;
  std::string partial;
};

struct Child {
  const ProcessPlan* plan = nullptr;
  /// A Discovery Server: in its own process group (signalled as a group, so that a wrapper such
  /// as `fastdds discovery` and the server it runs go together), stopped after the processes.
  const ServerPlan* server = nullptr;
  std::vector<std::string> argv;
  pid_t pid = -1;
  Stream out, err;  // out.fd stays -1 for a console process (stdout inherited)
  std::ofstream log;
  std::deque<std::string> last_lines;
  Clock::time_point started, ended;
  Result result = Result::kNotStarted;
  int status = 0;
  bool term_sent = false;
  bool kill_sent = false;
};

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

class Fleet {
 public:
  Fleet(const Plan& plan, const LaunchSettings& settings) : plan_(plan), settings_(settings) {}

  int run() {
    const auto now_unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
    epoch_unix_ns_ = now_unix_ns + std::llround(plan_.start_delay_s * 1e9);
    spdlog::info(
        "fleet start name={} file={} processes={} domain={} time_scale={} duration_s={} "
        "epoch_unix_ns={} start_in_s={} stop_timeout_s={} stop_on_failure={} profiles={} "
        "log_dir={}",
        plan_.name, plan_.file.string(), plan_.processes.size(), plan_.domain, plan_.time_scale,
        plan_.duration_s > 0.0 ? fmt::format("{}", plan_.duration_s) : "until_stopped",
        epoch_unix_ns_, plan_.start_delay_s, plan_.stop_timeout_s, settings_.stop_on_failure,
        plan_.profiles.string(), settings_.log_dir.string());

    if (!plan_.discovery_servers.empty()) {
      spdlog::info("discovery servers={} ROS_DISCOVERY_SERVER={} (every process is their client)",
                   plan_.discovery_servers.size(), discovery_server_list(plan_));
    } else if (const char* inherited = std::getenv("ROS_DISCOVERY_SERVER");
               inherited != nullptr && *inherited != '\0') {
      spdlog::warn(
          "ROS_DISCOVERY_SERVER={} inherited from the environment: every process is a client of "
          "those Discovery Servers, not on simple discovery (docs/discovery.md)",
          inherited);
    }
    children_.reserve(plan_.processes.size() + plan_.discovery_servers.size());
    // The servers first (the clients keep asking until one answers), then the processes.
    server_plans_.reserve(plan_.discovery_servers.size());
    for (const ServerPlan& s : plan_.discovery_servers) {
      if (s.remote) continue;
      ProcessPlan as_process;
      as_process.name = s.name;
      as_process.kind = ProcessKind::kOther;
      as_process.binary = s.binary;
      as_process.binary_from = s.binary_from;
      server_plans_.push_back(std::move(as_process));
      children_.push_back(std::make_unique<Child>());
      Child& c = *children_.back();
      c.plan = &server_plans_.back();
      c.server = &s;
      c.argv = on_host(plan_, s.host, server_command_line(s));
      if (g_stop_signals.load() > 0 || stopping_) continue;
      start(c);
    }
    for (const ProcessPlan& p : plan_.processes) {
      children_.push_back(std::make_unique<Child>());
      Child& c = *children_.back();
      c.plan = &p;
      c.argv = on_host(plan_, p.host, command_line(plan_, p, epoch_unix_ns_));
      if (g_stop_signals.load() > 0 || stopping_) continue;  // stopped while starting
      start(c);
    }
    loop();
    return finish();
  }

 private:
  void start(Child& c) {
    const fs::path log_path = settings_.log_dir / (c.plan->name + ".log");
    c.log.open(log_path, std::ios::out | std::ios::app);
    if (!c.log) spdlog::error("cannot write log file={}", log_path.string());

    int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1};
    if ((!c.plan->console && ::pipe2(out_pipe, O_CLOEXEC) != 0) ||
        ::pipe2(err_pipe, O_CLOEXEC) != 0) {
      fail_to_start(c, std::strerror(errno));
      for (int* fd : {&out_pipe[0], &out_pipe[1], &err_pipe[0], &err_pipe[1]}) close_fd(*fd);
      return;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (!c.plan->console) posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
    posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
    // The child gets default dispositions and an empty mask, whatever the launcher has.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t defaults, empty;
    sigemptyset(&defaults);
    for (int sig : {SIGINT, SIGTERM, SIGCHLD, SIGPIPE, SIGHUP}) sigaddset(&defaults, sig);
    sigemptyset(&empty);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setsigmask(&attr, &empty);
    int flags = POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK;
    if (c.server != nullptr) {
      posix_spawnattr_setpgroup(&attr, 0);  // its own group, led by itself: pgid = pid
      flags |= POSIX_SPAWN_SETPGROUP;
    }
    posix_spawnattr_setflags(&attr, static_cast<short>(flags));

    // A server gets the launcher's environment without ROS_DISCOVERY_SERVER (it is no client).
    std::vector<std::string> env_strings =
        c.server != nullptr ? std::vector<std::string>{"ROS_DISCOVERY_SERVER="}
                            : fleet_environment(plan_, *c.plan, epoch_unix_ns_, settings_.log_dir);
    std::vector<char*> envp;
    for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
      const std::string_view entry(*e);
      const std::string_view key = entry.substr(0, entry.find('='));
      bool replaced = false;
      for (const auto& ours : env_strings) {
        if (std::string_view(ours).substr(0, ours.find('=')) == key) replaced = true;
      }
      if (!replaced) envp.push_back(*e);
    }
    for (auto& s : env_strings) envp.push_back(s.data());
    envp.push_back(nullptr);
    std::vector<char*> args;
    for (auto& a : c.argv) args.push_back(a.data());
    args.push_back(nullptr);

    const int rc = ::posix_spawn(&c.pid, args[0], &fa, &attr, args.data(), envp.data());
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    close_fd(out_pipe[1]);
    close_fd(err_pipe[1]);
    if (rc != 0) {
      close_fd(out_pipe[0]);
      close_fd(err_pipe[0]);
      c.pid = -1;
      fail_to_start(c, std::strerror(rc));
      return;
    }
    c.out.fd = out_pipe[0];
    c.err.fd = err_pipe[0];
    for (int fd : {c.out.fd, c.err.fd}) {
      if (fd >= 0) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    }
    c.started = Clock::now();
    c.result = Result::kRunning;
    // On a netns host argv is `ip netns exec NS program ...` (ip execs the program: c.pid is
    // the program's); the log shows where it runs and the program's own arguments.
    const std::string& host = c.server != nullptr ? c.server->host : c.plan->host;
    const HostPlan* on = find_host(plan_, host);
    const std::size_t skip = on != nullptr && !on->netns.empty() ? 5 : 1;
    const std::string where =
        on == nullptr ? std::string()
                      : fmt::format(" host={}{}", on->name,
                                    on->netns.empty() ? std::string() : " netns=" + on->netns);
    const std::string shown_args = shell_quoted(
        std::vector<std::string>(c.argv.begin() + static_cast<long>(skip), c.argv.end()));
    if (c.server != nullptr) {
      spdlog::info(
          "started name={} pid={} kind=discovery_server pgid={} id={} listen={}:{}{} binary={} "
          "binary_from={} log={} args={}",
          c.plan->name, c.pid, c.pid, c.server->id, c.server->address, c.server->port, where,
          c.plan->binary.string(), c.plan->binary_from, log_path.string(), shown_args);
      return;
    }
    spdlog::info(
        "started name={} pid={} kind={}{} binary={} binary_from={} console={} log={} args={}",
        c.plan->name, c.pid, kind_name(c.plan->kind), where, c.plan->binary.string(),
        c.plan->binary_from, c.plan->console, log_path.string(), shown_args);
  }

  void fail_to_start(Child& c, const std::string& why) {
    c.result = Result::kNotStarted;
    any_failed_ = true;
    spdlog::error("process did not start name={} binary={} error=\"{}\"", c.plan->name,
                  c.plan->binary.string(), why);
    begin_stop("start_failed");
  }

  void begin_stop(const std::string& reason) {
    if (stopping_) return;
    stopping_ = true;
    stop_reason_ = reason;
    kill_deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(plan_.stop_timeout_s));
    int running = 0;
    for (auto& c : children_) running += c->result == Result::kRunning ? 1 : 0;
    spdlog::info("stopping reason={} running={} stop_timeout_s={}", reason, running,
                 plan_.stop_timeout_s);
    for (auto& c : children_) {
      if (c->result != Result::kRunning || c->server != nullptr) continue;
      ::kill(c->pid, SIGTERM);
      c->term_sent = true;
    }
    // The Discovery Servers go once every process has ended (stop_servers_when_alone).
  }

  /// Signals a child: a server's whole process group, a process itself.
  static void signal_child(const Child& c, int sig) {
    ::kill(c.server != nullptr ? -c.pid : c.pid, sig);
  }

  bool any_process_running() const {
    for (const auto& c : children_) {
      if (c->server == nullptr && c->result == Result::kRunning) return true;
    }
    return false;
  }

  /// Once no process runs any more (stopped, or at the end of duration_s), the Discovery
  /// Servers are stopped: SIGINT to each one's group (the servers' own clean stop), SIGKILL
  /// after stop_timeout_s.
  void stop_servers_when_alone() {
    if (servers_stopping_ || any_process_running()) return;
    bool any = false;
    for (auto& c : children_) any = any || (c->server != nullptr && c->result == Result::kRunning);
    if (!any) return;
    servers_stopping_ = true;
    servers_kill_deadline_ =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(plan_.stop_timeout_s));
    spdlog::info("stopping discovery servers (every process has ended) stop_timeout_s={}",
                 plan_.stop_timeout_s);
    for (auto& c : children_) {
      if (c->server == nullptr || c->result != Result::kRunning) continue;
      signal_child(*c, SIGINT);
      c->term_sent = true;
    }
  }

  /// SIGKILL to the running processes, and to the servers too when `servers`.
  void kill_remaining(const std::string& why, bool servers = true) {
    for (auto& c : children_) {
      if (c->result != Result::kRunning || c->kill_sent) continue;
      if (c->server != nullptr && !servers) continue;
      spdlog::error("killing name={} pid={} reason={} (SIGKILL{})", c->plan->name, c->pid, why,
                    c->server != nullptr ? " to its process group" : "");
      signal_child(*c, SIGKILL);
      c->kill_sent = true;
    }
  }

  void on_stop_signals() {
    const int n = g_stop_signals.load();
    if (n == signals_seen_) return;
    signals_seen_ = n;
    if (!stopping_) {
      begin_stop("signal");
    } else {
      kill_remaining("signal_while_stopping");
    }
  }

  void emit(Child& c, bool from_stderr, std::string line) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (c.log) c.log << line << '\n';
    c.last_lines.push_back(line);
    if (c.last_lines.size() > kLastLines) c.last_lines.pop_front();
    (void)from_stderr;
    write_all(STDERR_FILENO, "[" + c.plan->name + "] " + line + "\n");
  }

  /// Reads what is there; closes the stream at EOF. @return true if it read anything.
  bool read_stream(Child& c, Stream& s, bool from_stderr) {
    if (s.fd < 0) return false;
    bool got = false;
    char buf[8192];
    for (;;) {
      const ssize_t n = ::read(s.fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;  // EAGAIN: nothing more for now
      if (n == 0) {      // EOF
        if (!s.partial.empty()) emit(c, from_stderr, std::move(s.partial));
        s.partial.clear();
        close_fd(s.fd);
        break;
      }
      got = true;
      s.partial.append(buf, static_cast<std::size_t>(n));
      std::size_t begin = 0;
      for (std::size_t nl; (nl = s.partial.find('\n', begin)) != std::string::npos;
           begin = nl + 1) {
        emit(c, from_stderr, s.partial.substr(begin, nl - begin));
      }
      s.partial.erase(0, begin);
      if (s.partial.size() > kMaxLine) {
        emit(c, from_stderr, std::move(s.partial));
        s.partial.clear();
      }
    }
    if (got && c.log) c.log.flush();
    return got;
  }

  void reap() {
    for (;;) {
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid <= 0) return;
      for (auto& c : children_) {
        if (c->pid == pid && c->result == Result::kRunning) on_exit(*c, status);
      }
    }
  }

  void on_exit(Child& c, int status) {
    // A Ctrl-C reaches the whole foreground group at once; our own handler has run by now
    // (see launcher.h), so look at it before judging this exit.
    on_stop_signals();
    c.ended = Clock::now();
    c.status = status;
    read_stream(c, c.out, false);  // its last words, before reporting it
    read_stream(c, c.err, true);
    const double runtime_s = seconds(c.ended - c.started);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : -1;
    const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    if (c.kill_sent) {
      c.result = Result::kKilled;
      spdlog::error(
          "process killed name={} pid={} signal=SIGKILL runtime_s={:.3f} (did not stop "
          "within stop_timeout_s={})",
          c.plan->name, c.pid, runtime_s, plan_.stop_timeout_s);
    } else if (exited && code == 0) {
      c.result = stopping_ || c.term_sent ? Result::kStopped : Result::kOk;
      if (!stopping_ && !c.term_sent && (plan_.duration_s == 0.0 || c.server != nullptr)) {
        spdlog::warn(
            "process exited name={} pid={} code=0 runtime_s={:.3f} (before the fleet "
            "was stopped)",
            c.plan->name, c.pid, runtime_s);
      } else {
        spdlog::info("process exited name={} pid={} code=0 runtime_s={:.3f}", c.plan->name, c.pid,
                     runtime_s);
      }
    } else if ((stopping_ || c.server != nullptr) && c.term_sent &&
               (sig == SIGTERM || sig == SIGINT)) {
      // Killed by our own stop signal before it had its handler in place: a stop, not a death.
      c.result = Result::kStopped;
      spdlog::info("process exited name={} pid={} signal={} runtime_s={:.3f} (on stop)",
                   c.plan->name, c.pid, signal_name(sig), runtime_s);
    } else {
      c.result = Result::kFailed;
      spdlog::error("process died name={} pid={} {} runtime_s={:.3f} last_lines={}", c.plan->name,
                    c.pid, exited ? fmt::format("code={}", code) : "signal=" + signal_name(sig),
                    runtime_s, c.last_lines.size());
      for (const auto& line : c.last_lines) spdlog::error("  [{}] {}", c.plan->name, line);
      if (c.server != nullptr) {
        // Its group too: a wrapper's server (fastdds discovery) must not outlive it.
        signal_child(c, SIGKILL);
        spdlog::warn(
            "discovery server gone name={} id={}: the processes keep their matches and use the "
            "other servers for new peers",
            c.plan->name, c.server->id);
      }
    }
    if (c.result == Result::kFailed || c.result == Result::kKilled) any_failed_ = true;
    if (c.result == Result::kFailed && !stopping_) {
      if (settings_.stop_on_failure) {
        begin_stop("failure");
      } else {
        int running = 0;
        for (auto& other : children_) running += other->result == Result::kRunning ? 1 : 0;
        spdlog::warn("fleet continues running={} (stop_on_failure off)", running);
      }
    }
  }

  void loop() {
    std::optional<Clock::time_point> all_reaped_at;
    for (;;) {
      on_stop_signals();
      reap();
      bool running = false, open = false;
      for (auto& c : children_) {
        running = running || c->result == Result::kRunning;
        open = open || c->out.fd >= 0 || c->err.fd >= 0;
      }
      stop_servers_when_alone();
      const auto now = Clock::now();
      if (!running) {
        if (!open) return;
        if (!all_reaped_at) all_reaped_at = now;
        if (now - *all_reaped_at > kDrainGrace) {
          for (auto& c : children_) {
            close_fd(c->out.fd);
            close_fd(c->err.fd);
          }
          return;
        }
      }
      if (stopping_ && any_process_running() && now >= kill_deadline_) {
        kill_remaining("stop_timeout", /*servers=*/false);
      }
      if (servers_stopping_ && running && now >= servers_kill_deadline_) {
        kill_remaining("stop_timeout");
      }

      std::vector<pollfd> fds{{g_wake_pipe[0], POLLIN, 0}};
      std::vector<std::pair<Child*, Stream*>> owners{{nullptr, nullptr}};
      for (auto& c : children_) {
        for (Stream* s : {&c->out, &c->err}) {
          if (s->fd < 0) continue;
          fds.push_back({s->fd, POLLIN, 0});
          owners.emplace_back(c.get(), s);
        }
      }
      int timeout_ms = 500;
      for (const auto& [active, deadline] :
           {std::pair{stopping_ && running, kill_deadline_},
            std::pair{servers_stopping_ && running, servers_kill_deadline_}}) {
        if (!active || now >= deadline) continue;
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
        timeout_ms =
            std::min(timeout_ms, static_cast<int>(std::clamp<long long>(left + 1, 1, 500)));
      }
      const int n = ::poll(fds.data(), fds.size(), timeout_ms);
      if (n < 0 && errno != EINTR) {
        spdlog::error("poll failed: {}", std::strerror(errno));
        return;
      }
      if (n <= 0) continue;
      if ((fds[0].revents & POLLIN) != 0) {
        char drain[64];
        while (::read(g_wake_pipe[0], drain, sizeof drain) > 0) {
        }
      }
      for (std::size_t i = 1; i < fds.size(); ++i) {
        if (fds[i].revents == 0) continue;
        Child& c = *owners[i].first;
        read_stream(c, *owners[i].second, owners[i].second == &c.err);
      }
    }
  }

  int finish() {
    if (!stopping_) stop_reason_ = "finished";
    for (auto& c : children_) {
      const std::string code = c->result == Result::kNotStarted ? "code=none"
                               : WIFEXITED(c->status)
                                   ? fmt::format("code={}", WEXITSTATUS(c->status))
                                   : "signal=" + signal_name(WTERMSIG(c->status));
      spdlog::info("summary name={} pid={} {} runtime_s={:.3f} result={}", c->plan->name, c->pid,
                   code, c->result == Result::kNotStarted ? 0.0 : seconds(c->ended - c->started),
                   result_name(c->result));
      if (c->result == Result::kNotStarted) any_failed_ = true;
    }
    const int exit_code = any_failed_ ? kFleetFailed : kFleetOk;
    spdlog::info("fleet stopped reason={} exit_code={} logs={}", stop_reason_, exit_code,
                 settings_.log_dir.string());
    return exit_code;
  }

  const Plan& plan_;
  const LaunchSettings& settings_;
  std::int64_t epoch_unix_ns_ = 0;
  std::vector<std::unique_ptr<Child>> children_;
  std::vector<ProcessPlan> server_plans_;  ///< the servers' names and binaries, as Child wants
  bool stopping_ = false;
  bool servers_stopping_ = false;
  Clock::time_point servers_kill_deadline_;
  bool any_failed_ = false;
  std::string stop_reason_;
  Clock::time_point kill_deadline_;
  int signals_seen_ = 0;
};

}  // namespace

void install_launcher_signals() {
  if (::pipe2(g_wake_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error(std::string("cannot create the signal pipe: ") + std::strerror(errno));
  }
  struct sigaction sa {};
  sa.sa_handler = on_launcher_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART | SA_NOCLDSTOP;
  for (int sig : {SIGINT, SIGTERM, SIGCHLD}) ::sigaction(sig, &sa, nullptr);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ::sigaction(SIGPIPE, &ignore, nullptr);
}

int run_fleet(const Plan& plan, const LaunchSettings& settings) {
  return Fleet(plan, settings).run();
}

}  // namespace alongside::fleet
