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
