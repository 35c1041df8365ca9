#pragma once
// The control step of alongside-follower (services/follower/main.cc's header comment says what
// it does; issue 8 moved it here from main's loop, unchanged in behaviour): the samples' gates,
// the newest / previous / fresh fixes, the measurements of one step (assemble,
// between_samples, add_reported_rates, hold_last_course), the operator's setpoints
// (StationControl::apply), the scheme's step, the declared modes (ModeMachine) with the SAFE
// break-away and the rejoin blend, and the ThrustCommand. No DDS, no clock, no logging
// (style.md "Math apart from middleware"): the DDS shell (main.cc) feeds it and logs what it
// returns, and alongside-follower --rerun (rerun.h) feeds it a recorded voyage.
//
// Two sides. The input side (on_report, on_own_state, on_setpoint, take_inputs and the status
// and counts accessors) is what the live follower's DDS listener threads and its control
// thread share: the caller guards it with one mutex. The control side (step(StepInputs), the
// modes, the scheme) is touched by the control thread only, outside that mutex, as before.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/control/coordination_law.h"
#include "common/sim/simulation.h"
#include "services/follower/follower_core.h"

namespace alongside::follower {

/// Scenario time past the epoch at start beyond which the follower counts as joining a running
/// fleet (a restart, Coordinator::join_running_fleet), not as starting with it.
inline constexpr std::int64_t kJoinLateAfterNs = 1'000'000'000;

/// Everything the control step needs that alongside-follower's options decide
/// (follower_options.h make_follower_config builds it from the command line; the re-run takes
/// the very same options).
struct FollowerConfig {
  /// The scenario (coordination, reference, follower model, thrust limits, control rate).
  sim::SimulationSetup setup;
  Identity ids;
  /// The instance's id in its ThrustCommand / CoordinationStatus (the live follower: its pid).
  std::uint32_t follower_id = 0;
  ModeConfig modes;
  GateLimits limits;
  StationOptions station_options;
  BetweenSamples between = BetweenSamples::kExtrapolate;
  /// Control period, scenario ns (llround(1e9 / rate_hz)); step k runs at t_k = k period_ns.
  std::int64_t period_ns = 10'000'000;
  /// ThrustCommand.valid_for_ns (command_valid_for_ns of the period, wall window, time scale).
  std::int64_t valid_for_ns = 30'000'000;
  /// The fleet's local NED origin (LocalNedFrame), WGS84 degrees.
  ais::GeoPoint origin;
};

/// One accepted setpoint waiting for the next step, and the gate's decoding of it.
struct PendingSetpoint {
  ais::StationSetpoint setpoint;
  control::ReferenceOffset offset;
  /// Who sent it, as the shell named it (the DDS writer's GUID; empty: unknown), for the audit.
  std::string origin;
};

/// What a step took from the input side (take_inputs), under the caller's mutex.
struct StepInputs {
  std::int64_t k = 0;
  std::int64_t now_unix_ns = 0;
  Assembly assembly;
  LinkEvents events;
  std::optional<LeaderFix> newest_leader, previous_leader;
  std::optional<OwnFix> own;
  std::vector<PendingSetpoint> setpoints;
  /// StationSetpoint samples taken by on_setpoint so far (any verdict), for the command.
  std::uint64_t setpoints_taken = 0;
};

/// An operator command applied (or refused) at a step, for the log.
struct SetpointOutcome {
  ais::StationSetpoint setpoint;
  CommandOutcome outcome;
  ais::CoordinationMode mode = ais::CoordinationMode::kWaiting;  ///< the mode it was applied in
  BreakAway broken_away = BreakAway::kNone;                      ///< after it
  std::string origin;                                            ///< PendingSetpoint::origin
};

/// The SAFE policy's break-away on entering SAFE (SafePolicy::kBreakAway).
struct SafeBreakAway {
  /// none: already broken away (broken_away says by whom).
  std::optional<CommandOutcome> outcome;
  double distance_m = 0.0;  ///< the station in force afterwards, m
  BreakAway broken_away = BreakAway::kNone;
};

/// Why a step stopped the follower (exit code 2).
struct StepFailure {
  std::string reason;  ///< "scheme_failed" (detail: the exception) or "non_finite"
  std::string detail;
};

/// What one control step did, for the shell to log and publish.
struct StepOutput {
  std::int64_t k = 0;
  double t_s = 0.0;  ///< k period, scenario s
  std::int64_t now_unix_ns = 0;
  /// The command to publish (leader_report_time_ns, own_state_time_ns, setpoints_taken filled);
  /// none while waiting, or in SAFE with slow_down once the thrust ramped to zero.
  std::optional<ais::ThrustCommand> command;
  std::vector<SetpointOutcome> setpoints;
  /// The waiting state when it changed this step (kNone: inputs complete again).
  std::optional<Waiting> waiting_change;
  /// The scheme ran this step (the shell counts the steps).
  bool stepped = false;
  /// StationControl::take_notes() of the step.
  std::vector<std::string> notes;
  /// Set: the step stopped here (nothing after the scheme's step was done).
  std::optional<StepFailure> failure;
  std::optional<ModeChange> mode_change;
  std::optional<SafeBreakAway> safe_break_away;  ///< with a change to SAFE under kBreakAway
  std::optional<CommandOutcome> rejoin;          ///< with a change to REJOINING
};

class Coordinator {
 public:
  /// @param frame the fleet's local NED frame (config.origin); must outlive the Coordinator.
  /// @throws std::invalid_argument as follower::validate(config.modes) and StationControl's
  ///         constructor.
  Coordinator(const FollowerConfig& config, const ais::LocalNedFrame& frame);
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  // ---- input side (the caller's mutex) -------------------------------------------------------
  /// A PositionReport as the listener took it. @param now_unix_ns the receiver's scenario time
  /// for SampleGate's kFuture check (none: not checked, before the control clock exists).
  Verdict<LeaderFix> on_report(const ais::PositionReport& report,
                               std::optional<std::int64_t> now_unix_ns);
  Verdict<OwnFix> on_own_state(const ais::OwnShipState& state,
                               std::optional<std::int64_t> now_unix_ns);
  /// Counted in setpoints_taken whatever the verdict; an accepted one is applied at the next
  /// step. @param now_unix_ns as on_report (SetpointGate's kTooOld check; none: not checked).
  /// @param origin who sent it (PendingSetpoint::origin), carried to its SetpointOutcome.
  Verdict<control::ReferenceOffset> on_setpoint(
      const ais::StationSetpoint& setpoint, std::optional<std::int64_t> now_unix_ns = std::nullopt,
      std::string origin = {});
  /// Takes step k's inputs at scenario Unix time now_unix_ns (= epoch + k period_ns): the
  /// measurements (if complete), the fixes, the pending setpoints, the link's QoS events.
  StepInputs take_inputs(std::int64_t k, std::int64_t now_unix_ns, const LinkEvents& events);

  const std::optional<LeaderFix>& newest_leader() const { return newest_leader_; }
  const std::optional<OwnFix>& own() const { return own_; }
  /// The leader reports' arrival rate (LinkTracker over their source times), Hz.
  double report_rate_hz() const { return reports_.report_rate_hz(); }
  const SampleGate& gate() const { return gate_; }
  const SetpointGate& setpoint_gate() const { return setpoint_gate_; }
  std::uint64_t setpoints_taken() const { return setpoints_taken_; }
  /// Everything a CoordinationStatus needs but the shell's own counts (sequence_number,
  /// source_time_ns, commands_sent are left for it; the counts point into this object).
  /// Reads both sides: call it from the control thread under the mutex.
  StatusInput status_input() const;

  // ---- control side (the control thread) -----------------------------------------------------
  /// One control step on what take_inputs took.
  StepOutput step(StepInputs inputs);
  /// take_inputs + step, for single-threaded callers (the re-run, tests).
  StepOutput step(std::int64_t k, std::int64_t now_unix_ns, const LinkEvents& events = {});

  /// A follower starting into a running fleet (ModeMachine and StationControl
  /// join_running_fleet).
  void join_running_fleet();

  ais::CoordinationMode mode() const { return machine_.mode(); }
  StationControl& station() { return station_; }
  const StationControl& station() const { return station_; }
  const ModeMachine& machine() const { return machine_; }
  const std::optional<control::CoordinationCommand>& last_command() const { return last_command_; }
  const std::array<bool, 3>& last_saturated() const { return last_saturated_; }
  std::uint64_t setpoints_applied() const { return setpoints_applied_; }
  std::uint64_t setpoints_refused() const { return setpoints_refused_; }
  std::uint64_t steps() const { return steps_; }
  const FollowerConfig& config() const { return config_; }

 private:
  FollowerConfig config_;
  const ais::LocalNedFrame& frame_;
  double dt_s_;

  // input side
  SampleGate gate_;
  SetpointGate setpoint_gate_;
  LinkTracker reports_;                     ///< report_rate_hz (the report times)
  std::optional<LeaderFix> newest_leader_;  ///< newest accepted
  std::optional<LeaderFix> previous_leader_;
  std::optional<LeaderFix> fresh_leader_;  ///< accepted, not yet used by a step
  std::optional<OwnFix> own_, previous_own_;
  std::vector<PendingSetpoint> pending_;
  std::uint64_t setpoints_taken_ = 0;

  // control side
  StationControl station_;
  ModeMachine machine_;
  LinkTracker saturation_;  ///< saturation_fraction (the steps' saturation)
  std::optional<control::CoordinationCommand> last_command_;
  /// The last thrust sent (zero while not commanding): REJOINING blends from it.
  Eigen::Vector3d last_sent_tau_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rejoin_from_tau_ = Eigen::Vector3d::Zero();
  std::array<bool, 3> last_saturated_{};
  /// The leader fixes the last step took (the status reports the step's, as before).
  std::optional<LeaderFix> step_newest_leader_, step_previous_leader_;
  Waiting waiting_ = Waiting::kNone;
  std::uint64_t setpoints_applied_ = 0, setpoints_refused_ = 0, steps_ = 0;
};

}  // namespace alongside::follower
