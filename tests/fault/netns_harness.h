#pragma once
// Network-level fault harness for whole-process tests (issue 5): every process on a network
// namespace "host" of its own, the hosts joined by veth pairs to one "switch" namespace with a
// bridge, packets dropped with nftables (numgen random), links cut and restored, processes
// frozen (SIGSTOP/SIGCONT), killed (SIGKILL) and restarted.
//
//   fault::Network net("leader-cut");                // switch namespace + bridge, sweeps leftovers
//   fault::Host& leader = net.add_host("leader");      // alongside-<id>-leader, 10.77.0.2/24
//   fault::ProcessInNetns p(leader, {bin, args...}, dir);
//   net.link("leader").cut(); ... .restore();         // ip link set <switch port> down / up
//   fault::Drop d = net.drop("leader", fault::Direction::kOut, 20);   // nft table, counters
//   d.counters();                                      // {seen, dropped} UDP packets
//
// Names: every namespace is `alongside-<test id>-<name>`, every nft table
// `alongside_<test id>_<dir>` inside a host namespace, every veth lives only inside the
// harness's namespaces (created there directly: nothing is added to the root namespace). The
// test id is `p<pid>n<seq>`, so a sweep (sweep_leftovers(), run by every Network constructor,
// and tests/fault/cleanup.sh by hand) can tell a crashed run's leftovers (pid gone) from a
// concurrent run's (pid alive) and delete only the former.
//
// Why shell out to `ip` and `nft` (posix_spawn, checked exit codes, stderr captured into the
// exception message) instead of linking a library: Debian has no C++ library for network
// namespaces or nftables worth the dependency; libnl-route (veth, bridge, link state) and
// libnftnl + libmnl (rules, counters, in netlink byte code) would be several hundred lines of
// netlink plumbing for what a dozen iproute2/nft command lines say plainly, and the commands
// are the same a person types to reproduce or clean up by hand (cleanup.sh).
//
// Needs root (CAP_SYS_ADMIN, CAP_NET_ADMIN), iproute2 and nftables: unavailable_reason() says
// what is missing so a test can GTEST_SKIP with the reason.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace alongside::fault {

/// Prefix of every namespace ("alongside-<id>-<name>") and nft table ("alongside_<id>_...").
inline constexpr const char* kNetnsPrefix = "alongside-p";
inline constexpr const char* kTablePrefix = "alongside_p";

/// Exit code and captured output of a command.
struct CommandResult {
  int exit_code = -1;  ///< 128 + signal if killed by one
  std::string out;
  std::string err;
};

/// Runs argv (argv[0] looked up in PATH) and waits for it; stdout and stderr captured.
/// @throws std::runtime_error if it cannot be started.
CommandResult run_command(const std::vector<std::string>& argv);

/// run_command(); @throws std::runtime_error naming the command, exit code and stderr unless
/// it exits 0. @return its stdout.
std::string run_checked(const std::vector<std::string>& argv);

/// Why the harness cannot run here (not root, no `ip netns`, no `nft`), or nullopt if it can.
std::optional<std::string> unavailable_reason();

/// Deletes every namespace named kNetnsPrefix<pid>n... whose pid is not a live process (and any
/// root-namespace link or nft table with the harness prefix from such a run). @return what it
/// removed, one name per entry.
std::vector<std::string> sweep_leftovers();

/// Namespaces, root-namespace links and root-namespace nft tables whose names carry `test_id`
/// (all of the harness's if empty): what a test checks is empty after its Network is gone.
std::vector<std::string> leftovers(const std::string& test_id);

/// A fresh test id, `p<pid>n<seq>` (unique in this process, and against other live processes).
std::string new_test_id();

enum class Direction { kIn, kOut };

/// UDP packet counters of one Drop: seen on the host's interface in that direction (before the
/// drop rule) and dropped by it.
struct DropCounters {
  std::uint64_t seen = 0;
  std::uint64_t dropped = 0;
  double fraction() const {
    return seen == 0 ? 0.0 : static_cast<double>(dropped) / static_cast<double>(seen);
  }
};

/// A network namespace with lo up; deleted by the destructor (`ip netns delete`).
class Host {
 public:
  Host(std::string netns, std::string address);
  ~Host();
  Host(const Host&) = delete;
  Host& operator=(const Host&) = delete;

  const std::string& netns() const { return netns_; }
  /// IPv4 address of its interface eth0 on the switch (without the prefix length).
  const std::string& address() const { return address_; }

 private:
  std::string netns_;
  std::string address_;
};

/// The veth pair between a host (eth0) and the switch (port `p-<name>` on the bridge).
class Link {
 public:
  Link(std::string switch_netns, std::string port);
  ~Link();  // deletes the pair (from the switch side; the host end goes with it)
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;

  /// `ip link set <port> down` in the switch namespace: the host keeps its interface and
  /// addresses (no carrier), its datagrams go nowhere, nothing reaches it: a cut cable.
  void cut();
  /// `ip link set <port> up` (and back on the bridge's forwarding state).
  void restore();
  bool is_cut() const { return cut_; }

 private:
  std::string switch_netns_;
  std::string port_;
  bool cut_ = false;
};

/// A random drop of UDP packets on one host's eth0 in one direction: nft table
/// `inet alongside_<id>_<host>_<dir>` in the host namespace, a counting rule and
/// `numgen random mod 100 < P counter drop`. Deleted by the destructor.
class Drop {
 public:
  Drop(std::string netns, std::string table, Direction direction, int percent);
  ~Drop();
  Drop(Drop&& other) noexcept;
  Drop& operator=(Drop&&) = delete;
  Drop(const Drop&) = delete;
  Drop& operator=(const Drop&) = delete;

  /// Reads the counters back (`nft list table`).
  DropCounters counters() const;
  const std::string& table() const { return table_; }

 private:
  std::string netns_;
  std::string table_;
};

/// One switch namespace with a bridge (multicast snooping off, so SPDP's 239.255.0.1 floods to
/// every port) and the hosts on it, all on 10.77.0.0/24. The constructor sweeps leftovers of
/// dead runs first; the destructor deletes the hosts, links and the switch.
class Network {
 public:
  /// @param label a few characters for the test's own log lines (not part of any name).
  explicit Network(const std::string& label);
  ~Network();
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  /// Adds host `name` ([a-z][a-z0-9]{0,12}): namespace `alongside-<id>-<name>`, eth0 at
  /// 10.77.0.<n + 2>/24, up, a multicast route on eth0, its link on the bridge, and permanent
  /// ARP entries to and from every other host (no wall-clock ARP timers in a scaled run).
  Host& add_host(const std::string& name);
  Host& host(const std::string& name);
  Link& link(const std::string& host_name);
  /// Starts dropping `percent` % of the host's UDP in `direction` (at most one per host and
  /// direction at a time).
  Drop drop(const std::string& host_name, Direction direction, int percent);

  const std::string& test_id() const { return test_id_; }
  const std::string& switch_netns() const { return switch_netns_; }
  /// What the constructor's sweep removed.
  const std::vector<std::string>& swept() const { return swept_; }

 private:
  std::string test_id_;
  std::string switch_netns_;
  std::vector<std::string> swept_;
  bool switch_created_ = false;
  std::vector<std::string> order_;
  std::map<std::string, std::unique_ptr<Host>> hosts_;
  std::map<std::string, std::unique_ptr<Link>> links_;
  std::map<std::string, std::string> macs_;
};

/// A process run inside a host's namespace: fork, setns(CLONE_NEWNET) in the child, exec argv
/// (posix_spawn cannot setns). stdin /dev/null, stdout and stderr appended to files in `dir`
/// (a restart appends a marker line and goes on in the same files), the child gets
/// PR_SET_PDEATHSIG SIGKILL so a crashed test leaves no process behind. The destructor kills
/// and reaps a process still running.
class ProcessInNetns {
 public:
  ProcessInNetns(const Host& host, std::vector<std::string> argv, std::filesystem::path dir);
  ~ProcessInNetns();
  ProcessInNetns(const ProcessInNetns&) = delete;
  ProcessInNetns& operator=(const ProcessInNetns&) = delete;

  void signal(int sig) const;
  void freeze() const;  ///< SIGSTOP
  void thaw() const;    ///< SIGCONT
  /// SIGKILL and reap. @return the exit status (128 + 9).
  int kill();
  /// Starts argv again (same argv, same namespace, same files). Requires the process to have
  /// exited (wait() returned a code).
  void restart();
  /// Waits until the process exits or the deadline passes. @return its exit code (128 + signal
  /// if killed), or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds deadline);
  bool running();
  pid_t pid() const { return pid_; }
  int starts() const { return starts_; }

  std::string stdout_text() const;
  std::string stderr_text() const;
  /// stderr of the current incarnation only (since the last restart's marker).
  std::string current_stderr_text() const;
  const std::filesystem::path& stderr_path() const { return err_; }

 private:
  void spawn();
  std::string netns_;
  std::vector<std::string> argv_;
  std::filesystem::path out_, err_;
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  int starts_ = 0;
  std::uintmax_t current_err_offset_ = 0;
};

}  // namespace alongside::fault
