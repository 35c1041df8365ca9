#pragma once
// alongside::dds::ScaledClock: the shared scenario clock of issue 4, item 4. Every process runs
// on the wall clock (time scale 1) or on the same scaled clock (--time-scale 10 runs ten times
// faster): scenario time since a shared epoch = wall time since that epoch * time_scale. With
// one epoch (from the deployment) all processes agree on scenario time without talking.
//
// Shutdown: sleep_until_scenario() waits on a condition variable that stop() wakes, so a
// SIGINT/SIGTERM handler that only flips an atomic flag, seen by a thread that then calls
// stop() (stop() is not async-signal-safe), ends a long sleep at once.
//
// Wall time is std::chrono::system_clock (shared between processes and hosts, kept in step by
// NTP/PTP), read once at construction; after that the clock advances on
// std::chrono::steady_clock from that anchor. A step of the host's wall clock (an operator's
// `date -s`, a first NTP sync) therefore does not move this process's scenario time: no jump in
// the follower's report ages or control grid, no burst of catch-up steps, no frozen loop
// (coordination.md sec. 10; issue 5 "a clock step on one host does not make the follower
// jump"). The price is that a process keeps the offset it started with until it is
// restarted; NTP's slewing still reaches it, because it slews the monotonic clock's rate too.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace alongside::dds {

class ScaledClock {
 public:
  /// Largest accepted time scale.
  static constexpr double kMaxTimeScale = 1000.0;

  /// time_scale: scenario seconds per wall second, finite and in (0, kMaxTimeScale]; epoch:
  /// the wall instant of scenario time 0. Throws std::invalid_argument naming the bad value.
  ScaledClock(double time_scale, std::chrono::system_clock::time_point epoch);

  ScaledClock(const ScaledClock&) = delete;
  ScaledClock& operator=(const ScaledClock&) = delete;

  /// Scenario time since the epoch, ns (negative before the epoch).
  std::int64_t now_ns() const;

  /// Scenario time as ns since the Unix epoch: epoch (Unix ns) + now_ns(). What the processes
  /// put in source_time_ns (idl/alongside.idl).
  std::int64_t now_unix_ns() const;

  /// Blocks until now_ns() >= scenario_ns (returns true) or stop() is called (returns false,
  /// also when stop() came first). Returns at once if the time has passed.
  bool sleep_until_scenario(std::int64_t scenario_ns);

  /// As sleep_until_scenario(), but sleeps only until `spin` of wall time before the instant and
  /// then polls the clock (yielding the CPU between polls), so the return is within a few
  /// microseconds of the instant instead of one timer wake-up (tens of microseconds, more on
  /// a busy host) after it. For a publisher whose samples are stamped with the instant they
  /// were due (the leader's reports). stop() ends the poll too.
  bool sleep_until_scenario_precise(std::int64_t scenario_ns, std::chrono::nanoseconds spin);

  /// Wakes every sleep_until_scenario() and makes later ones return false at once. Thread-safe;
  /// not async-signal-safe (call it from a normal thread, not from a signal handler).
  void stop();

  /// True once stop() was called.
  bool stopped() const;

  double time_scale() const { return time_scale_; }
  std::chrono::system_clock::time_point epoch() const { return epoch_; }

  /// The wall instant at which scenario time reaches scenario_ns (rounded up).
  std::chrono::system_clock::time_point wall_time_of(std::int64_t scenario_ns) const;

 private:
  /// The wall time now, by the steady clock since the anchor.
  std::chrono::system_clock::time_point wall_now() const;
  /// The steady-clock instant of a wall time.
  std::chrono::steady_clock::time_point steady_of(std::chrono::system_clock::time_point t) const;

  const double time_scale_;
  const std::chrono::system_clock::time_point epoch_;
  // The steady anchor is read first: the wall time the clock gives is then never behind the
  // system clock's (it is ahead by the few ns between the two reads).
  const std::chrono::steady_clock::time_point steady_anchor_ = std::chrono::steady_clock::now();
  const std::chrono::system_clock::time_point system_anchor_ = std::chrono::system_clock::now();
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopped_ = false;
};

}  // namespace alongside::dds
