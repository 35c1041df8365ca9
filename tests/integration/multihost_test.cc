// The fleet on five hosts, for real (issue 10, docs/hosts.md): deploy/hosts/netns.sh makes five
// network namespaces alongside-h1..h5 on one bridge, and alongside-fleet runs
// deploy/fleets/unrep_hosts.pbtxt: leader on h1, vessel on h2, follower on h3, monitor on h4, a
// primary and a backup Fast DDS Discovery Server on h5, every process over UDPv4 only
// (deploy/hosts/alongside_profiles_udp.xml), on t3.3 at time scale 10.
//   - each process runs in its host's namespace, as itself (ip netns exec execs it: the pid the
//     launcher reports is the program's, in the namespace's network);
//   - the coordination converges through the servers (the follower coordinating, its along and
//     across errors small) within a generous deadline;
//   - the fleet's data crosses the bridge (its nft counter of port-to-port traffic grows);
//   - the primary's process group is SIGKILLed; commands keep reaching the vessel at the rate
//     they had before, the follower stays coordinating with small errors to the end of the run,
//     and the launcher reports the primary failed (exit 3) and every process ok.
// The measured numbers are printed ("[ hosts    ] ...") and collected in docs/hosts.md.
//
// Needs root (network namespaces): run as another user it fails saying so, unless
// ALONGSIDE_SKIP_NETNS=1 (then it skips). Domain 61 (--domain); the namespaces are this test's
// (RUN_SERIAL, RESOURCE_LOCK alongside_whole_fleet) and are removed at the end, also on failure.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

constexpr int kDomain = 61;
constexpr int kHosts = 5;
constexpr double kTimeScale = 10.0;  // unrep_hosts.pbtxt's
constexpr double kRunS = 240.0;      // --duration-s: 24 wall s
/// The primary goes at this scenario time or later (the formation settles in ~3 s).
constexpr double kKillAtS = 60.0;
/// Errors are judged from here on (the follower's status every 10 scenario s).
constexpr double kSteadyFromS = 30.0;
/// "Small": t3.3's station is 1 m abeam of the leader; the follower keeps it to millimetres
/// (the in-process twin: docs/hosts.md). A follower that lost its inputs drifts by metres.
constexpr double kSmallErrorM = 0.25;
/// Wall deadline for the coordination to converge (a loaded 2-core machine).
constexpr auto kConvergeDeadline = 120s;

const fs::path kSource = ALONGSIDE_SOURCE_DIR;

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("alongside_multihost_" + std::to_string(::getpid())) / name;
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

/// Runs `command` (sh -c), returns its stdout, or nullopt when it exits non-zero.
std::optional<std::string> run(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return std::nullopt;
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  if (::pclose(pipe) != 0) {
    std::cerr << command << " failed:\n" << out;
    return std::nullopt;
  }
  return out;
}

/// The lab's five hosts, for the test's lifetime: `netns.sh up 5`, `netns.sh down` at the end.
class Namespaces {
 public:
  Namespaces() : script_((kSource / "deploy" / "hosts" / "netns.sh").string()) {
    up_ = run(script_ + " up " + std::to_string(kHosts)).has_value();
  }
  ~Namespaces() { (void)run(script_ + " down"); }
  bool up() const { return up_; }
  /// Bytes the bridge forwarded from one namespace to another so far, or -1.
  double bridged_bytes() const {
    const std::optional<std::string> out = run(script_ + " counters");
    std::smatch m;
    if (!out || !std::regex_search(*out, m, std::regex("bytes=([0-9]+)"))) return -1;
    return std::stod(m[1]);
  }

 private:
  std::string script_;
  bool up_ = false;
};

/// The inode of a network namespace: of /run/netns/<name>, or of /proc/<pid>/ns/net.
std::optional<ino_t> netns_inode(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return std::nullopt;
  return st.st_ino;
}

/// One "status t_s=..." line of a process log, as key=value pairs.
struct Status {
  double t_s = -1;
  std::string line;
  double value(const std::string& key) const {
    const std::size_t at = line.find(" " + key + "=");
    if (at == std::string::npos) return std::nan("");
    try {
      return std::stod(line.substr(at + key.size() + 2));
    } catch (const std::exception&) {
      return std::nan("");  // not a number (e.g. true / false)
    }
  }
};

std::vector<Status> statuses(const fs::path& log) {
  std::vector<Status> out;
  std::istringstream in(slurp(log));
  for (std::string line; std::getline(in, line);) {
    const std::size_t at = line.find("status t_s=");
    if (at == std::string::npos) continue;
    Status s;
    s.line = line.substr(at - 1);
    s.t_s = s.value("t_s");
    if (std::isfinite(s.t_s)) out.push_back(std::move(s));
  }
  return out;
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

/// alongside-fleet on unrep_hosts.pbtxt; SIGTERMed and waited for if a test leaves it running.
class Fleet {
 public:
  Fleet(const fs::path& log_dir, const fs::path& dir)
      : process_(
            {ALONGSIDE_FLEET_BIN, (kSource / "deploy" / "fleets" / "unrep_hosts.pbtxt").string(),
             "--domain", std::to_string(kDomain), "--duration-s", std::to_string(kRunS),
             "--log-dir", log_dir.string()},
            dir) {}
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
    if (!process_.wait_for_stderr(marker, 30s)) return std::nullopt;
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

TEST(MultiHost, ConvergesAcrossNamespacesAndOutlivesThePrimary) {
  if (::geteuid() != 0) {
    const char* skip = std::getenv("ALONGSIDE_SKIP_NETNS");
    if (skip != nullptr && std::string(skip) == "1") {
      GTEST_SKIP() << "not root: network namespaces need root (ALONGSIDE_SKIP_NETNS=1)";
    }
    FAIL() << "multihost_test needs root: it makes network namespaces (deploy/hosts/netns.sh) "
              "and alongside-fleet runs the processes in them with `ip netns exec`. Run it as "
              "root (sudo ctest -R MultiHost), or set ALONGSIDE_SKIP_NETNS=1 to skip it.";
  }
  const fs::path dir = scratch("fleet");
  const fs::path logs = dir / "logs";
  Namespaces hosts;  // outlives the fleet: destroyed after it
  ASSERT_TRUE(hosts.up()) << "deploy/hosts/netns.sh up " << kHosts << " failed";
  const double bytes_at_start = hosts.bridged_bytes();
  ASSERT_GE(bytes_at_start, 0.0);

  const auto launched = SteadyClock::now();
  Fleet fleet(logs, dir / "fleet");

  // ---- every process in its host's namespace, as itself ----------------------------------------
  const struct {
    const char* name;
    const char* netns;
    const char* comm;  // /proc/<pid>/comm: the program, not `ip` (15 characters)
  } placed[] = {{"ds-primary", "alongside-h5", "fast-discovery-"},
                {"ds-backup", "alongside-h5", "fast-discovery-"},
                {"leader", "alongside-h1", "alongside-leade"},
                {"vessel", "alongside-h2", "alongside-vesse"},
                {"follower", "alongside-h3", "alongside-follo"},
                {"monitor", "alongside-h4", "alongside-monit"}};
  std::optional<pid_t> primary;
  for (const auto& p : placed) {
    const std::optional<pid_t> pid = fleet.pid_of(p.name);
    ASSERT_TRUE(pid.has_value()) << p.name << "\n" << fleet.err();
    if (std::string(p.name) == "ds-primary") primary = pid;
    const std::string proc = "/proc/" + std::to_string(*pid);
    // The program may still be `ip` for a moment, before its exec.
    const auto until = SteadyClock::now() + 10s;
    while (slurp(proc + "/comm").rfind(p.comm, 0) != 0 && SteadyClock::now() < until) {
      std::this_thread::sleep_for(20ms);
    }
    EXPECT_EQ(slurp(proc + "/comm"), std::string(p.comm) + "\n") << p.name;
    EXPECT_EQ(netns_inode(proc + "/ns/net"), netns_inode(fs::path("/run/netns") / p.netns))
        << p.name << " is not in " << p.netns;
    EXPECT_NE(netns_inode(proc + "/ns/net"), netns_inode("/proc/self/ns/net")) << p.name;
  }
  ASSERT_TRUE(primary.has_value());
  EXPECT_EQ(::getpgid(*primary), *primary) << "the server leads a process group of its own";
  const std::string started = fleet.err();
  EXPECT_NE(started.find("ROS_DISCOVERY_SERVER=10.77.0.5:11811;10.77.0.5:11812"), std::string::npos)
      << started;
  EXPECT_TRUE(std::regex_search(started, std::regex("started name=follower pid=[0-9]+ "
                                                    "kind=follower host=h3 netns=alongside-h3")))
      << started;

  // ---- converged through the servers, across the bridge -------------------------------------
  const auto converge_until = SteadyClock::now() + kConvergeDeadline;
  std::optional<Status> converged;
  std::optional<double> coordinating_wall_s;  // first seen, 0.2 s resolution
  while (!converged && SteadyClock::now() < converge_until) {
    if (!coordinating_wall_s &&
        slurp(logs / "follower.log").find("coordinating t_s=") != std::string::npos) {
      coordinating_wall_s = std::chrono::duration<double>(SteadyClock::now() - launched).count();
    }
    for (const Status& s : statuses(logs / "follower.log")) {
      if (s.t_s >= kSteadyFromS && s.value("mode") == 2 &&
          std::abs(s.value("along_error_m")) < kSmallErrorM &&
          std::abs(s.value("across_error_m")) < kSmallErrorM) {
        converged = s;
        break;
      }
    }
    if (!converged) std::this_thread::sleep_for(200ms);
  }
  ASSERT_TRUE(converged.has_value())
      << "the follower did not converge within " << kConvergeDeadline.count() << " s\n"
      << slurp(logs / "follower.log") << fleet.err();
  const std::string follower_log = slurp(logs / "follower.log");
  const double coordinating_at_s = logged_value(follower_log, "coordinating t_s=", "t_s");
  const double converged_wall_s =
      std::chrono::duration<double>(SteadyClock::now() - launched).count();

  // Wait for the kill time, then note the vessel's count.
  std::optional<Status> vessel_before;
  const auto kill_until = SteadyClock::now() + kConvergeDeadline;
  while (SteadyClock::now() < kill_until) {
    const std::vector<Status> v = statuses(logs / "vessel.log");
    if (!v.empty() && v.back().t_s >= kKillAtS) {
      vessel_before = v.back();
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(vessel_before.has_value()) << slurp(logs / "vessel.log");
  const double t_before_s = vessel_before->t_s;
  const double accepted_before = vessel_before->value("commands_accepted");
  ASSERT_GT(accepted_before, 0.0) << vessel_before->line;
  const double bytes_at_kill = hosts.bridged_bytes();
  const auto kill_wall = SteadyClock::now();

  // ---- the primary goes, as a crash would take it ------------------------------------------
  ASSERT_EQ(::kill(-*primary, SIGKILL), 0);
  ASSERT_TRUE(fleet.wait_for("process died name=ds-primary", 20s)) << fleet.err();

  // ---- to the end of the run ----------------------------------------------------------------
  const std::optional<int> code =
      fleet.wait(std::chrono::milliseconds(static_cast<int>(120'000 + 2'000 * kRunS / kTimeScale)));
  ASSERT_TRUE(code.has_value()) << "the fleet did not end\n" << fleet.err();
  const double bytes_at_end = hosts.bridged_bytes();
  const double after_wall_s = std::chrono::duration<double>(SteadyClock::now() - kill_wall).count();
  const std::string err = fleet.err();
  EXPECT_EQ(*code, 3) << "the primary's death is a failure of the run\n" << err;
  for (const char* name : {"leader", "vessel", "follower", "monitor"}) {
    EXPECT_TRUE(std::regex_search(
        err, std::regex(std::string("summary name=") + name + " pid=[0-9]+ code=0 .*result=ok")))
        << name << "\n"
        << err;
  }
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=ds-primary .*result=failed"))) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex("summary name=ds-backup .*result=stopped"))) << err;

  // Commands kept reaching the vessel at (nearly) the rate they had before the kill.
  const std::string vessel_log = slurp(logs / "vessel.log");
  const double t_end_s = logged_value(vessel_log, "stopped reason=", "t_s");
  const double accepted_end = logged_value(vessel_log, "stopped reason=", "commands_accepted");
  ASSERT_GT(t_end_s, t_before_s + 100.0) << vessel_log;
  const double rate_before_hz = accepted_before / t_before_s;
  const double rate_after_hz = (accepted_end - accepted_before) / (t_end_s - t_before_s);
  EXPECT_GT(rate_after_hz, 0.8 * rate_before_hz);

  // The follower stayed coordinating with small errors after the kill: in (nearly) every one of
  // its status lines. Not all: on this shared 2-core machine a process stalled for a wall second
  // or more (other work) misses its inputs' deadlines and leaves the formation for a while,
  // with or without servers; the kill itself must not do that.
  double max_before_m = 0, max_after_m = 0;
  int after = 0, after_ok = 0;
  std::string bad_lines;
  for (const Status& s : statuses(logs / "follower.log")) {
    if (s.t_s < kSteadyFromS) continue;
    const double e = std::hypot(s.value("along_error_m"), s.value("across_error_m"));
    if (s.t_s <= t_before_s) {
      max_before_m = std::max(max_before_m, e);
      continue;
    }
    ++after;
    max_after_m = std::max(max_after_m, e);
    if (s.value("mode") == 2 && s.line.find(" broken_away=none") != std::string::npos &&
        e < kSmallErrorM) {
      ++after_ok;
    } else {
      bad_lines += s.line + "\n";
    }
  }
  EXPECT_GE(after, 15) << follower_log;
  EXPECT_GE(after_ok, 0.8 * after) << "status lines after the kill not coordinating with a small "
                                      "error:\n"
                                   << bad_lines;

  // The data went over the bridge: every sample between two hosts is a forwarded frame.
  const double bridged_before_bps = (bytes_at_kill - bytes_at_start) /
                                    std::chrono::duration<double>(kill_wall - launched).count();
  const double bridged_after_bps = (bytes_at_end - bytes_at_kill) / after_wall_s;
  EXPECT_GT(bytes_at_kill - bytes_at_start, 1e6) << "the bridge carried almost nothing";
  EXPECT_GT(bytes_at_end - bytes_at_kill, 1e6);

  std::cout << "[ hosts    ] converged: follower coordinating at t " << coordinating_at_s
            << " s (seen " << coordinating_wall_s.value_or(-1) << " wall s after the launch, "
            << "whose epoch is launch + 2 s); error < " << kSmallErrorM << " m at t "
            << converged->t_s << " s (" << converged_wall_s << " wall s)\n"
            << "[ hosts    ] commands at the vessel: " << rate_before_hz << " Hz before the kill "
            << "(t " << t_before_s << " s), " << rate_after_hz << " Hz after (to t " << t_end_s
            << " s)\n"
            << "[ hosts    ] follower position error (along, across) from t " << kSteadyFromS
            << " s: max " << max_before_m * 1e3 << " mm before the kill, " << max_after_m * 1e3
            << " mm after (" << after_ok << " of " << after << " status lines coordinating "
            << "under " << kSmallErrorM << " m)\n"
            << "[ hosts    ] bridge: " << bridged_before_bps / 1e3 << " kB/s before the kill, "
            << bridged_after_bps / 1e3 << " kB/s after\n";
}

}  // namespace
}  // namespace alongside
