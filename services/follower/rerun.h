#pragma once
// alongside-follower --rerun (issue 8): the control step (Coordinator) re-run offline on a
// recorded voyage, and its thrust compared with the recorded ThrustCommands.
//
// How the inputs are fed. The recorded commands of the config's vessel are split into runs
// (one per follower_id; a sequence number that does not grow starts another), each re-run by a
// fresh Coordinator whose steps are k = ThrustCommand.sequence_number at now =
// ThrustCommand.source_time_ns (epoch = source_time_ns - k period_ns, checked on every
// command: a different --rate-hz is named). Before a recorded step k the Coordinator gets, in
// log order (the recorder's arrival order), every PositionReport of the leader MMSI with a
// source time <= the command's leader_report_time_ns, every OwnShipState of the vessel with a
// source time <= own_state_time_ns, and StationSetpoints until it has taken setpoints_taken of
// them; a sample whose source time is beyond the bound waits for a later step (it reached the
// follower late). The steps between recorded commands (no command published: waiting, SAFE
// slow_down; or lost by the recorder) are stepped too, with the samples logged by the step's
// time (the recorder's arrival), within the next recorded command's bounds. A run starts at
// its first CoordinationStatus (sequence 0: the live loop's first step k0; joined a running
// fleet when k0 period_ns > kJoinLateAfterNs) with the samples logged after step k0 - 1 (its
// readers came up just before its first step), else at its first command (noted) with the
// whole log before it (a restarted instance: from kJoinLateAfterNs before).
//
// What cannot be reproduced (noted where it shows): the report link's QoS events (deadline
// missed, liveliness lost: not in the log; the re-run has none, so a COASTING they caused
// diverges); the future-stamp check (SampleGate kFuture) uses the recorded log time instead of
// the listener's time; samples the recorder lost or got in another order than the follower;
// a run that began before the recording (its earlier state is not in the log); the instance's
// setpoint count when the recording began after it.
//
// Agreement of one axis (tolerance_n, N, and N m for the moment):
//   |tau_rerun - tau_recorded| <= tolerance_n * max(1, |tau_recorded|)
// (absolute below 1 N, relative above). The same build on the same log gives differences of
// exactly 0 (the step is deterministic); another compiler or CPU may differ by rounding.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/record/voyage.h"
#include "services/follower/coordinator.h"

namespace alongside::follower {

/// One recorded command beyond tolerance (the first kMaxListedDivergences are kept).
struct RerunDivergence {
  std::uint32_t follower_id = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  double recorded_x_n = 0.0, recorded_y_n = 0.0, recorded_z_nm = 0.0;
  double rerun_x_n = 0.0, rerun_y_n = 0.0, rerun_z_nm = 0.0;
};
inline constexpr std::size_t kMaxListedDivergences = 20;

struct RerunResult {
  /// Recorded commands the re-run also commanded (compared), that it did not command, and
  /// steps it commanded where no command is in the log.
  std::size_t compared = 0, missing_in_rerun = 0, extra_in_rerun = 0;
  double max_abs_diff_x_n = 0.0, max_abs_diff_y_n = 0.0, max_abs_diff_z_nm = 0.0;
  double rms_diff_x_n = 0.0, rms_diff_y_n = 0.0, rms_diff_z_nm = 0.0;
  /// Compared commands with an axis beyond tolerance; the first one's sequence number (of the
  /// first run that has one).
  std::size_t diverged = 0;
  std::optional<std::uint64_t> first_divergence_sequence;
  std::vector<RerunDivergence> divergences;
  /// Runs re-run, control steps stepped, setpoints the re-run applied / refused.
  std::size_t runs = 0, steps = 0, setpoints_applied = 0, setpoints_refused = 0;
  /// Recorded CoordinationStatus of the runs compared with the re-run's mode at their step,
  /// and how many differed (the first is in notes).
  std::size_t statuses_compared = 0, mode_mismatches = 0;
  double tolerance_n = 0.0;
  /// What could not be re-run or reproduced, one line each.
  std::vector<std::string> notes;

  /// Something compared, nothing beyond tolerance, missing or extra.
  bool within_tolerance() const {
    return compared > 0 && diverged == 0 && missing_in_rerun == 0 && extra_in_rerun == 0;
  }
};

/// Re-runs `voyage` through fresh Coordinators built from `config` (its ids say whose
/// commands; its origin is the local NED frame's) and compares the thrust (header comment).
/// Never throws on a bad voyage: what it could not use is in notes.
/// @throws std::invalid_argument as the Coordinator's constructor (a bad config).
RerunResult rerun(const record::Voyage& voyage, const FollowerConfig& config, double tolerance_n);

/// Whether rerun agrees with recorded within tolerance_n (header comment).
bool within_tolerance(double rerun, double recorded, double tolerance_n);

/// The comparison as a plain-text table (per axis max |diff|, rms; counts; notes).
std::string rerun_table(const RerunResult& r);
/// The comparison as one JSON document (nlohmann-json).
std::string rerun_json(const RerunResult& r);

}  // namespace alongside::follower
