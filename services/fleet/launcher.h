#pragma once
// Runs a fleet Plan on this machine: starts every process (posix_spawn) with the shared epoch,
// files and prefixes its output, reports a process that ends, and stops the fleet on SIGINT /
// SIGTERM (SIGTERM to every child, SIGKILL after stop_timeout_s).
//
// Signals: the handler only bumps a lock-free counter and writes one byte to a self-pipe
// (async-signal-safe); the poll loop does the rest. The children stay in the launcher's process
// group and session, so a Ctrl-C in a terminal reaches them and the launcher at once: each
// child stops by itself on its SIGINT (exit 0), and the launcher, woken by the same SIGINT,
// sends SIGTERM to those still running (harmless for one already stopping) and collects every
// exit code. The kernel queues the group's SIGINT on every member at once, so by the time the
// launcher can reap a child that stopped on it, its own handler has run: such an exit counts as
// "stopped", not "died".
//
// Discovery Servers (deployment discovery_server, docs/discovery.md) start before the processes,
// each in a process group of its own (so a terminal's Ctrl-C does not reach them: they must
// outlive the processes' own shutdown), and are stopped, group-wide, with SIGINT once every
// process has ended (SIGKILL to the group after stop_timeout_s). A server that dies while the
// fleet runs is reported like any process (and its group killed); the processes keep running.
//
// Hosts (deployment host, docs/hosts.md): a process or server on a host with a netns is spawned
// as `ip netns exec NETNS program args...` (plan.ip_binary; check_hosts_runnable first). ip
// enters the namespace and execs the program in the same process, so the pid the launcher gets
// is the program's: its signals, process group (the launcher's for a process, its own for a
// server), exit status and pipes are as without a host. Only the network differs.

#include <filesystem>

#include "services/fleet/deployment.h"

namespace alongside::fleet {

/// Exit codes of alongside-fleet.
inline constexpr int kFleetOk = 0;        ///< every process exited 0 (or stopped on our signal)
inline constexpr int kFleetBadInput = 1;  ///< bad options or deployment
inline constexpr int kFleetFailed = 3;    ///< a process failed, was killed, or did not start

struct LaunchSettings {
  std::filesystem::path log_dir;  ///< exists; <name>.log per process is written here
  bool stop_on_failure = false;
};

/// Installs the SIGINT / SIGTERM / SIGCHLD handlers (self-pipe) and ignores SIGPIPE. Call once,
/// before run_fleet. @throws std::runtime_error if the pipe cannot be made.
void install_launcher_signals();

/// Starts the plan and supervises it until every process has ended. @return kFleetOk or
/// kFleetFailed.
int run_fleet(const Plan& plan, const LaunchSettings& settings);

}  // namespace alongside::fleet
