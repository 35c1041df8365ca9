#pragma once
// The logic of alongside-follower, apart from its DDS shell (style.md "Math apart from
// middleware"): which samples reach the estimator (validate, decode to SI / NED, MMSI,
// duplicates and order), how one control step's measurements are assembled, the follower's
// error in the leader's frame, and the ThrustCommand / CoordinationStatus it publishes.
// Eigen, model, control, sim and ais only; no DDS, no logging, no clock.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/control/coordination_law.h"
#include "common/control/dead_reckoning.h"
#include "common/control/reference_vehicle.h"
#include "common/model/vessel.h"
#include "common/sim/simulation.h"

namespace alongside::follower {

/// Why a sample did not reach the estimator.
enum class Reject : std::uint8_t {
  kInvalid = 0,     ///< a field failed ais::validate (non-finite, out of range, bad enum)
  kNoPosition,      ///< latitude or longitude n/a
  kNoHeading,       ///< true heading n/a (the schemes need a pose)
  kUnexpectedMmsi,  ///< neither the leader nor the own vessel
  kOwnVessel,       ///< a PositionReport of the own vessel (its AIS): ignored, not an error
  kDuplicate,       ///< same sequence number as the newest accepted one
  kOutOfOrder,      ///< older than the newest accepted one (sequence or source time)
  kOtherVessel,     ///< a StationSetpoint for another vessel: ignored, not an error
  kFuture,          ///< source time beyond now + GateLimits::future_tolerance_s
  kOutlier,         ///< a jump the leader's speed / acceleration bounds cannot explain
  /// A PositionReport of another ship (AIS traffic on the topic, issue 6): ignored, not an
  /// error, checked before anything else (a traffic report's bad field is not ours to count).
  kTraffic,
  /// Source time before now - GateLimits::max_age_s (issue 9: a replay of recorded samples),
  /// judged on its own, so that it fires on the first sample too.
  kTooOld,
};
inline constexpr std::size_t kRejectCount = 12;
/// "invalid", "no_position", "no_heading", "unexpected_mmsi", "own_vessel", "duplicate",
/// "out_of_order", "other_vessel", "future", "outlier", "traffic", "too_old" (the key=value
/// names of the logs and the audit log's reasons).
std::string_view reject_name(Reject reason);

/// Who is who.
struct Identity {
  std::uint32_t leader_mmsi = 0;
  std::uint32_t vessel_mmsi = 0;
};

/// An accepted leader PositionReport in the local NED plane.
struct LeaderFix {
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  /// x_m = [N m, E m, psi rad]; psi measured from the frame's north, in [0, 2 pi).
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
  /// Velocity over ground [N m/s, E m/s] from the report's SOG and COG (COG turned into the
  /// frame like the heading), when both were available; SOG 0 with COG n/a counts as still.
  std::optional<Eigen::Vector2d> ground_velocity_n;
  /// The report's rate of turn, rad/s, when available and not AIS's "more than 5 deg / 30 s"
  /// bound.
  std::optional<double> rate_of_turn_radps;
};

/// An accepted OwnShipState in the local NED plane.
struct OwnFix {
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
  /// x_dot = R(psi) [u, v, r] when both the linear velocity and the yaw rate were measured.
  std::optional<Eigen::Vector3d> eta_dot_n;
};

/// A sample's verdict: the value, or why not (and, for kInvalid, the validator's message).
template <typename T>
struct Verdict {
  std::optional<T> value;
  std::optional<Reject> reason;
  std::string detail;
  explicit operator bool() const { return value.has_value(); }
};

/// Counts per reason of one stream, and accepted samples and sequence gaps.
struct StreamCounts {
  std::uint64_t accepted = 0;
  std::uint64_t lost = 0;  ///< sequence numbers skipped between accepted samples
  std::array<std::uint64_t, kRejectCount> rejected{};
  std::uint64_t of(Reject r) const { return rejected[static_cast<std::size_t>(r)]; }
  /// Rejections that are errors (all but kOwnVessel and kOtherVessel).
  std::uint64_t errors() const;
};

/// Acceptance of the two measurement streams. Rules, in order: MMSI and ais::validate
/// (PositionReport: own vessel kOwnVessel, another ship kTraffic -- both kUnexpectedMmsi when
/// GateLimits::leader_partition_bound -- then kInvalid; OwnShipState: kInvalid, then own vessel,
/// else kUnexpectedMmsi); position and heading present; a source time before now -
/// GateLimits::max_age_s kTooOld; then order against the newest accepted sample of the stream:
/// same sequence number kDuplicate, a smaller one or an older source time kOutOfOrder; a source
/// time beyond now + GateLimits::future_tolerance_s kFuture; for the leader, a position its
/// speed and acceleration bounds cannot explain from the newest accepted report kOutlier
/// (GateLimits). The time checks need now (accept()'s now_unix_ns). Accepted positions go
/// through `frame` (to_ned_2d, heading_in_frame).
/// Plausibility limits of the leader's reports (coordination.md sec. 10, thesis Assumption
/// 2.1: the leader's speed and acceleration are bounded) and of every sample's time.
struct GateLimits {
  /// A sample stamped later than now + this (scenario s) is dropped as kFuture: a sender's
  /// clock ahead of ours, or a corrupted stamp. Only checked when accept() is given now.
  double future_tolerance_s = 0.5;
  /// A sample stamped earlier than now - this (scenario s) is dropped as kTooOld: a replay of
  /// recorded samples, or one held up far beyond any use (the follower coasts after 1 s). Only
  /// checked when accept() is given now. Setpoints too (SetpointGate).
  double max_age_s = 5.0;
  /// The leader's reports come from a DDS partition only the leader's identity may publish in
  /// (DDS Security, partition "mmsi.<leader>"): a report there naming another MMSI (the own
  /// vessel's included) is a per-MMSI binding violation, kUnexpectedMmsi, not kTraffic /
  /// kOwnVessel (insecure, every ship's reports share the default partition).
  bool leader_partition_bound = false;
  /// Leader speed bound, m/s: a report implying more since the newest accepted one is kOutlier.
  double leader_max_speed_mps = 15.0;
  /// Leader acceleration bound, m/s^2: a report off the position dead-reckoned from the newest
  /// accepted one (leader_pose_at) by more than 0.5 a dt^2 + position_tolerance_m is kOutlier.
  double leader_max_accel_mps2 = 1.0;
  /// What the reports' position error may add to that, m (GNSS noise, quantization).
  double position_tolerance_m = 0.5;
  /// This many outliers in a row that agree with each other (each passes the test against the
  /// one before) re-anchor the track: the leader really is there (a corrected fix, a long
  /// gap), and one corrupted report still cannot pull the follower.
  int reanchor_after = 3;
};

class SampleGate {
 public:
  SampleGate(const ais::LocalNedFrame& frame, Identity ids, GateLimits limits = {})
      : frame_(frame), ids_(ids), limits_(limits) {}

  /// @param now_unix_ns the receiver's scenario time (Unix ns), for the kFuture check; none:
  ///        not checked.
  Verdict<LeaderFix> accept(const ais::PositionReport& report,
                            std::optional<std::int64_t> now_unix_ns = std::nullopt);
  Verdict<OwnFix> accept(const ais::OwnShipState& state,
                         std::optional<std::int64_t> now_unix_ns = std::nullopt);
  const GateLimits& limits() const { return limits_; }

  const StreamCounts& leader_counts() const { return leader_; }
  const StreamCounts& own_counts() const { return own_; }

 private:
  struct Newest {
    std::uint64_t sequence_number = 0;
    std::int64_t source_time_ns = 0;
  };
  std::optional<Reject> check_order(const std::optional<Newest>& newest, std::uint64_t seq,
                                    std::int64_t time_ns) const;
  template <typename T>
  Verdict<T> reject(StreamCounts& counts, Reject r, std::string detail = {});

  /// Whether `fix` is what the leader's bounds allow from `from` (see GateLimits).
  bool plausible(const LeaderFix& from, const LeaderFix& fix) const;

  const ais::LocalNedFrame& frame_;
  Identity ids_;
  GateLimits limits_;
  std::optional<LeaderFix> last_leader_;   ///< the newest accepted leader fix
  std::optional<LeaderFix> last_outlier_;  ///< the newest outlier, while a run of them lasts
  int outlier_run_ = 0;                    ///< consistent outliers in a row
  std::optional<Newest> newest_leader_, newest_own_;
  StreamCounts leader_, own_;
};

/// Station setpoints: ais::validate (kInvalid), vessel_mmsi (kOtherVessel), leader_mmsi
/// (kUnexpectedMmsi), a source time before now - GateLimits::max_age_s (kTooOld, with now),
/// order per stream (kDuplicate / kOutOfOrder). The offset it yields still goes through
/// CoordinationLaw::set_reference, which may refuse it.
class SetpointGate {
 public:
  explicit SetpointGate(Identity ids, GateLimits limits = {}) : ids_(ids), limits_(limits) {}
  /// @param now_unix_ns the receiver's scenario time (Unix ns), for the kTooOld check; none:
  ///        not checked.
  Verdict<control::ReferenceOffset> accept(const ais::StationSetpoint& setpoint,
                                           std::optional<std::int64_t> now_unix_ns = std::nullopt);
  const StreamCounts& counts() const { return counts_; }

 private:
  Identity ids_;
  GateLimits limits_;
  std::optional<std::uint64_t> newest_seq_;
  StreamCounts counts_;
};

/// Why no measurements could be assembled this step.
enum class Waiting : std::uint8_t { kNone, kLeader, kOwnState, kVelocity };
std::string_view waiting_name(Waiting w);  ///< "none", "leader", "own_state", "velocity"

/// One control step's input: the newest own-ship fix and, if a leader report came since the
/// last step, that one (else the scheme predicts). State feedback needs the fix's velocity.
struct Assembly {
  std::optional<control::CoordinationMeasurements> measurements;
  Waiting waiting = Waiting::kNone;
};
/// @param leader_fresh the leader report not yet used by a step, if any.
/// @param leader_seen whether any leader report was accepted so far.
Assembly assemble(double t_s, const std::optional<LeaderFix>& leader_fresh, bool leader_seen,
                  const std::optional<OwnFix>& own, sim::Feedback feedback);

/// What a control step does between samples.
enum class BetweenSamples : std::uint8_t {
  /// The thesis's discrete form: a leader report is used at the step after it arrives and the
  /// scheme predicts (zero innovation) at the others; the own fix is held.
  kHold,
  /// Dead reckoning on the sample times (the default): the leader pose and the own fix are
  /// brought to the step's time by leader_pose_at() / own_pose_at(), the leader's up to the
  /// dead-reckoning horizon past its newest report (the staleness limit, safe_after_s; then
  /// kHold's prediction), from the first report on (it carries SOG, COG and ROT).
  /// The observers were designed for a measurement at every step; 10 Hz AIS reports with zero
  /// innovation at 9 of 10 steps of a 100 Hz loop cut the effective observer gain tenfold,
  /// and with output feedback (t3.3) that is enough to lose the formation by metres.
  kExtrapolate,
};
inline constexpr double kExtrapolateIntervals = control::kExtrapolateIntervals;
std::string_view between_samples_name(BetweenSamples b);  ///< "hold", "extrapolate"

/// Applies `mode` to a step's measurements at scenario Unix time now_unix_ns: kExtrapolate
/// replaces the leader pose with leader_pose_at(newest, previous, now) while
/// now - newest.t <= max(dead_reckon_horizon_s, kExtrapolateIntervals (newest.t - previous.t))
/// (with the first report only: if it carried SOG and COG; it is left as it is otherwise;
/// control::extrapolated_leader_pose), and the follower pose with own_pose_at(own,
/// previous_own, now).
/// @param dead_reckon_horizon_s s, > 0; the follower passes its ModeConfig::safe_after_s.
void between_samples(control::CoordinationMeasurements& m, BetweenSamples mode,
                     std::int64_t now_unix_ns, const std::optional<LeaderFix>& newest,
                     const std::optional<LeaderFix>& previous, const OwnFix& own,
                     const std::optional<OwnFix>& previous_own,
                     double dead_reckon_horizon_s = control::kDeadReckonHorizonS);

/// In SAFE, with no leader measurement left (past the dead-reckoning horizon): the leader on
/// its last course and speed (control::leader_pose_on_last_course), so that the station, the
/// break-away station included, is held relative to where the leader is heading rather than
/// to the scheme's own open-loop prediction.
void hold_last_course(control::CoordinationMeasurements& m, std::int64_t now_unix_ns,
                      const std::optional<LeaderFix>& newest,
                      const std::optional<LeaderFix>& previous, double dead_reckon_horizon_s);

/// Fills m.reported (read by a scheme only when it restarts from the measurements): the
/// leader's x_dot_m = [v_g; ROT] from the newest report's SOG, COG and ROT (when it had both;
/// a missing ROT as 0), and the own fix's measured NED velocity.
void add_reported_rates(control::CoordinationMeasurements& m,
                        const std::optional<LeaderFix>& newest, const OwnFix& own);

/// The own pose at time_ns: from the fix's measured NED velocity when it has one, else
/// linearly from the two newest fixes (heading unwrapped), else the fix. Never backwards in
/// time (time_ns before the fix: the fix).
Eigen::Vector3d own_pose_at(const OwnFix& newest, const std::optional<OwnFix>& previous,
                            std::int64_t time_ns);

/// x - x_r in the leader's body frame.
struct LeaderFrameError {
  double along_m = 0.0;      ///< forward +
  double across_m = 0.0;     ///< starboard +
  double heading_rad = 0.0;  ///< psi - psi_r wrapped to [-pi, pi)
};
/// [along, across] = R(psi_m)^T [e_N, e_E]; heading = wrap(e_psi).
LeaderFrameError leader_frame_error(const Eigen::Vector3d& e_n, double leader_heading_rad);

/// The leader's body velocity nu_m = [u, v, r] implied by the estimated reference velocity:
/// x_dot_m = x_dot_r - R(psi_m) S(r) d_r, r = x_dot_r[2], nu_m = R(psi_m)^T x_dot_m.
Eigen::Vector3d leader_body_velocity(const Eigen::Vector3d& x_dot_r_hat_n,
                                     double leader_heading_rad,
                                     const control::ReferenceOffset& offset);

/// How long a ThrustCommand stays valid, in scenario ns: at least kCommandValidPeriods control
/// periods, and at least `min_valid_wall_s` of wall time (min_valid_wall_s * time_scale in
/// scenario time), so that on a scaled clock the window does not shrink below what a loaded
/// machine's scheduling and transport need (3 periods at 100 Hz and time scale 10 are 3 ms).
inline constexpr std::int64_t kCommandValidPeriods = 3;
std::int64_t command_valid_for_ns(std::int64_t control_period_ns, double min_valid_wall_s,
                                  double time_scale);

/// @param leader_report_time_ns source time of the newest leader report the estimate had.
ais::ThrustCommand make_command(const Identity& ids, std::uint32_t follower_id,
                                std::uint64_t sequence_number, std::int64_t source_time_ns,
                                std::int64_t valid_for_ns, std::int64_t leader_report_time_ns,
                                const Eigen::Vector3d& tau_b);

/// The leader's pose at `time_ns` by dead reckoning from its newest fix: position along the
/// fix's reported velocity over ground (SOG, COG) and heading at its reported rate of turn
/// (AIS's own dead reckoning, available from the first report); where the report lacked one,
/// linearly from the two newest fixes (heading unwrapped between them, so it may leave
/// [0, 2 pi)); the fix itself when neither is there. For time_ns before the newest fix
/// (and both fixes), interpolation between the two.
Eigen::Vector3d leader_pose_at(const LeaderFix& newest, const std::optional<LeaderFix>& previous,
                               std::int64_t time_ns);

/// Modes by the age of the newest leader report: coordinating up to kPredictAfterS,
/// predicting up to kSafeAfterS, safe beyond (the follower then stops commanding and the
/// vessel's stale-command alarm takes over).
inline constexpr double kPredictAfterS = 1.0;
inline constexpr double kSafeAfterS = 10.0;
ais::CoordinationMode mode_for(bool have_command, double report_age_s);

/// The names of the modes: "unspecified", "waiting", "coordinating", "coasting"
/// (MODE_PREDICTING on the wire), "safe", "rejoining" (MODE_REENTERING).
std::string_view mode_name(ais::CoordinationMode m);

/// What the follower does once the leader's reports have been missing for safe_after_s.
enum class SafePolicy : std::uint8_t {
  kHold,       ///< keep following the predicted leader (last relative course and speed)
  kSlowDown,   ///< keep predicting, but scale the thrust down to zero over slow_down_s, then
               ///< stop commanding (the vessel's stale-command ramp and alarm take over)
  kBreakAway,  ///< keep predicting, with the station moved out to break_away_distance_m on
               ///< the same bearing: open the distance while the leader is unseen
};
std::string_view safe_policy_name(SafePolicy p);  ///< "hold", "slow_down", "break_away"

/// Thresholds and policy of the declared modes (coordination.md sec. 10; issue 5):
///   WAITING -> COORDINATING       inputs complete (a leader report and an own state)
///   COORDINATING -> COASTING      newest report older than coast_after_s (the estimator
///                                 predicts without correction; dead reckoning first)
///   COASTING -> COORDINATING      reports fresh again before safe_after_s
///   COASTING / REJOINING -> SAFE  report age beyond safe_after_s: alarm, safe_policy
///   SAFE -> REJOINING             reports fresh again: the station is restored (break-away
///                                 undone) and the thrust blends from the last command to
///                                 the scheme's over rejoin_ramp_s, so there is no spike
///   REJOINING -> COORDINATING     |e| under rejoin_error_m for rejoin_hold_s
///   REJOINING -> COASTING         reports late again
/// (On the wire COASTING is MODE_PREDICTING and REJOINING MODE_REENTERING.)
struct ModeConfig {
  double coast_after_s = kPredictAfterS;
  double safe_after_s = kSafeAfterS;
  SafePolicy safe_policy = SafePolicy::kBreakAway;
  double slow_down_s = 5.0;
  /// kBreakAway's station distance, m; 0: three times the station's distance.
  double break_away_distance_m = 0.0;
  double rejoin_ramp_s = 5.0;
  double rejoin_error_m = 0.1;
  double rejoin_hold_s = 5.0;
};
/// @throws std::invalid_argument naming the field unless 0 < coast_after_s < safe_after_s
///         and every duration and distance is finite and >= 0 (rejoin_ramp_s, slow_down_s > 0).
void validate(const ModeConfig& c);

/// A mode change, for the log and the status.
struct ModeChange {
  ais::CoordinationMode from = ais::CoordinationMode::kWaiting;
  ais::CoordinationMode to = ais::CoordinationMode::kWaiting;
  std::string reason;
};

/// The QoS events of the leader's report link, as the DDS shell saw them (its reader's
/// listener counts; the machine itself knows no DDS). Both are judged against the newest
/// accepted report, so the next fresh report clears them.
struct LinkEvents {
  /// The report reader's requested deadline (a wall-time period) was missed since the newest
  /// accepted report came.
  bool deadline_missed = false;
  /// The leader's report writer lost its liveliness since the newest accepted report came (it
  /// had been alive; no writer is alive now).
  bool liveliness_lost = false;
  /// The reports' interval, scenario s (1 / the measured report rate); 0: not known yet. A
  /// deadline miss counts only once the newest report is older than
  /// kDeadlineOverdueIntervals of these: the deadline is wall time, and at a time scale below
  /// 1 (reports further apart in wall time than the deadline) it fires between reports that
  /// are on time.
  double report_interval_s = 0.0;
};
inline constexpr double kDeadlineOverdueIntervals = 1.5;

/// The follower's declared modes, stepped once per control step. Besides the report age,
/// LinkEvents make the follower at least COASTING at once (COORDINATING or REJOINING ->
/// COASTING, reason "deadline_missed ..." or "liveliness_lost ...") while they last, without
/// waiting for coast_after_s; it leaves COASTING (SAFE) for COORDINATING (REJOINING) only on
/// a fresh report with no event.
class ModeMachine {
 public:
  explicit ModeMachine(ModeConfig config);

  /// @param t_s the step's scenario time.
  /// @param inputs_complete the scheme could step (a leader report and an own state came).
  /// @param report_age_s age of the newest leader report (none before the first).
  /// @param position_error_m measured |x - x_r| (none when not measurable yet).
  /// @param events the report link's QoS events (ignored before the first report).
  /// @return the change this step made, if any.
  std::optional<ModeChange> step(double t_s, bool inputs_complete,
                                 std::optional<double> report_age_s,
                                 std::optional<double> position_error_m,
                                 const LinkEvents& events = {});

  /// A follower that starts into a running fleet (a restart) finds its vessel under way and
  /// its estimator cold: it then enters REJOINING instead of COORDINATING when its inputs are
  /// complete, so its thrust blends in from zero over rejoin_ramp_s.
  void join_running_fleet() { join_late_ = true; }

  ais::CoordinationMode mode() const { return mode_; }
  /// When the current mode began, scenario s.
  double since_s() const { return since_s_; }
  /// Whether to send commands at t_s (not in WAITING, not in SAFE with kSlowDown once the
  /// thrust has ramped to zero).
  bool commanding(double t_s) const;
  /// The factor on the scheme's thrust at t_s: 1, or kSlowDown's ramp in SAFE.
  double thrust_scale(double t_s) const;
  /// REJOINING's blend weight of the scheme's thrust at t_s, in [0, 1] (1 outside REJOINING).
  double rejoin_weight(double t_s) const;
  const ModeConfig& config() const { return config_; }

 private:
  ModeChange enter(ais::CoordinationMode to, double t_s, std::string reason);

  ModeConfig config_;
  ais::CoordinationMode mode_ = ais::CoordinationMode::kWaiting;
  double since_s_ = 0.0;
  std::optional<double> settled_since_s_;  ///< REJOINING: |e| under the threshold since
  bool join_late_ = false;
};

/// The measured error of `own` against the station of the leader brought to the own fix's
/// time (as make_status), or none without both fixes.
std::optional<LeaderFrameError> measured_error(const std::optional<LeaderFix>& newest_leader,
                                               const std::optional<LeaderFix>& previous_leader,
                                               const std::optional<OwnFix>& own,
                                               const control::ReferenceOffset& offset);

/// Arrival rate of the newest reports (from their source times) and recent saturation.
class LinkTracker {
 public:
  void on_report(std::int64_t source_time_ns);
  /// (n - 1) / span over the last kWindow reports; 0 with fewer than two.
  double report_rate_hz() const;
  /// Records one control step's saturation; fraction over the last kWindow steps.
  void on_step(bool saturated);
  double saturation_fraction() const;
  static constexpr std::size_t kWindow = 100;

 private:
  std::deque<std::int64_t> report_times_;
  std::deque<bool> saturated_;
  std::size_t saturated_count_ = 0;
};

/// Per-axis saturation of tau_b against limits (none: never saturated).
std::array<bool, 3> saturation(const Eigen::Vector3d& tau_b,
                               const std::optional<model::ThrustLimits>& limits);

ais::Scheme to_ais(sim::Scheme s);
ais::Feedback to_ais(sim::Feedback f);
/// "observer_controller", "virtual_vehicle".
std::string_view scheme_name(sim::Scheme s);

/// The scheme's estimate x_hat_m of the leader's pose at the step's time (NED; heading
/// continuous, in the frame's angles), from its estimate of the (shaped) reference x_r':
///   observer-controller: x - e_hat (its observer estimates e = x - x_r'; x = x_r_n + e_n),
///   virtual vehicle:     x_v (its kinematic estimator of x_r', coordination.md sec. 5),
/// the shaping of dynamic synchronization taken off (x_r = x_r' - sync_offset_n, the front
/// end's last_sync_offset_n()), and the station inverted (Sec. 2.2.5):
///   psi_m = psi_r - alpha,   [N, E]_m = [N, E]_r - R(psi_m) [d cos gamma, d sin gamma].
/// The CoordinationEstimates expose no x_hat_m of their own; these are what each scheme
/// estimates of the leader (the velocity estimate x_dot_r_hat comes from the same estimator).
Eigen::Vector3d leader_pose_estimate(sim::Scheme scheme, const control::CoordinationEstimates& est,
                                     const Eigen::Vector3d& sync_offset_n,
                                     const control::ReferenceOffset& offset);

/// ais::station_action_name: "set_station", "switch_scheme", "approach", "break_away".
std::string_view action_name(ais::StationAction a);

/// Why the station in force is the break-away station (CoordinationStatus.broken_away while
/// not kNone).
enum class BreakAway : std::uint8_t {
  kNone,        ///< on the station
  kSafePolicy,  ///< SafePolicy::kBreakAway on entering SAFE: the rejoin restores the station
  kOperator,    ///< an operator's kBreakAway: held, across SAFE and a rejoin, until kApproach
  kStandby,     ///< --start-standby: held until an operator's kApproach
};
std::string_view break_away_name(BreakAway b);  ///< "none", "safe_policy", "operator", "standby"

/// What an operator command did (counted setpoints_applied) or why not (setpoints_refused),
/// for the log.
struct CommandOutcome {
  bool applied = false;
  std::string detail;
};

struct StationOptions {
  /// --start-standby: start broken away (StationControl::BreakAway::kStandby).
  bool start_standby = false;
  /// A scheme switch cross-fades the thrust from the outgoing scheme (still stepped) to the
  /// incoming one over this many scenario s; 0: the incoming scheme's thrust at once.
  double switch_ramp_s = 5.0;
  /// --switch-config: a scenario naming the other scheme (and the same feedback) whose
  /// coordination gains, estimator initial state and acceleration feedforward a switch to that
  /// scheme uses. None: the running scenario's (the schemes' gain tables differ: t5.1's
  /// observer-controller gains leave the virtual vehicle 1 m behind its station on the sine
  /// track, t5.2's suit both).
  std::optional<sim::SimulationSetup> switch_setup;
};

/// The scheme in charge and the station it keeps, under the operator's commands (issue 6,
/// StationSetpoint.action) and the SAFE break-away policy. Applied at the control step after
/// a command arrives (the shell calls apply() before step()):
///
///   kSetStation    every change of (d, gamma, alpha) goes through dynamic synchronization
///                  (thesis (4.80), coordination.md sec. 6; MeasurementFrontEnd::glide_to): the
///                  shaped reference stays continuous and glides to the new station, so it is
///                  never a step of the reference, for either scheme (before the first leader
///                  report, as after a restart, the glide starts at the follower's actual
///                  offset; in formation the two differ by the tracking error, and starting at
///                  the actual offset stepped the thrust by M* L2 |e|: 2.4 N at 60 s and 16 N at
///                  140 s on t5.1). Broken away: the new station is kept for the next approach
///                  or rejoin instead. (The glides of kBreakAway, kApproach and the SAFE
///                  policy's break-away are the same.)
///   kSwitchScheme  the other scheme is built (sim::make_coordination_law with the scheme
///                  changed: same gains, model, limits, dynamic synchronization; the station
///                  in force), restarted from the measurements (restart_from_measurements:
///                  its estimator starts on the measured state, its reference on the actual
///                  offset) and takes over at the first step that has a leader pose; the
///                  outgoing one keeps stepping while the thrust cross-fades to the incoming
///                  one over switch_ramp_s. Switching to the scheme running (or pending) is a
///                  no-op (applied); a feedback other than the running one is refused (the
///                  vessel's sensors decide it).
///   kBreakAway     as SafePolicy::kBreakAway: the station is kept and the reference glides out
///                  to break_away_distance_m (0: 3 d) on the same bearing; the mode is not
///                  changed. Refused if that distance is not beyond the station's.
///   kApproach      the reference glides in from where it is to the kept station (not
///                  broken away: to the setpoint's (d, gamma, alpha) if d > 0, refused
///                  otherwise). Refused in SAFE: the leader is not seen, and an approach on its
///                  dead-reckoned pose is what SAFE exists to avoid; the operator approaches
///                  once it is back (REJOINING or later).
/// Every action other than kSwitchScheme is refused when its scheme names another scheme than
/// the running (or pending) one, and every action when its feedback names another feedback.
/// A distance under the scenario's minimum separation is refused.
///
/// Who broke away decides the rejoin (SAFE -> REJOINING): the SAFE policy's break-away is
/// undone (the station restored, as before issue 6); an operator's or the standby start's is
/// kept (the estimator restarts, the reference glides to the break-away station), since an
/// automatic rejoin must not bring the ship alongside against the operator's command.
/// An operator's kBreakAway while the SAFE policy has broken away makes it the operator's.
class StationControl {
 public:
  /// @throws std::invalid_argument for a scheme sim::make_coordination_law refuses,
  ///         --start-standby with a break-away distance not beyond the station's, or a
  ///         switch_setup that names the running scheme or another feedback.
  StationControl(sim::SimulationSetup setup, const ModeConfig& modes, StationOptions options = {});

  /// Applies one accepted StationSetpoint (SetpointGate) in mode `mode`.
  CommandOutcome apply(const ais::StationSetpoint& setpoint, ais::CoordinationMode mode);
  /// SAFE entered with SafePolicy::kBreakAway: none when already broken away.
  std::optional<CommandOutcome> break_away_for_safe();
  /// SAFE -> REJOINING: every scheme restarts from the measurements (a cross-fade ends) and the
  /// station is restored if the SAFE policy broke away.
  CommandOutcome rejoin();
  /// A follower starting into a running fleet: restart_from_measurements().
  void join_running_fleet();

  /// One control step of the scheme(s); a pending switch happens first if m has a leader pose.
  /// @throws std::invalid_argument as CoordinationLaw::step.
  control::CoordinationCommand step(const control::CoordinationMeasurements& m, double dt_s);

  /// What happened inside step() for the log (the switch, the end of its cross-fade); cleared.
  std::vector<std::string> take_notes();

  /// A further check of every station an operator's setpoint would put in force or keep
  /// (kSetStation, kApproach and kBreakAway's break-away station; not the SAFE policy's
  /// automatic break-away): a reason refuses the setpoint. Issue 10: the pairs of one leader keep
  /// a minimum separation between their stations (pairs.h check_station_against).
  using StationGuard =
      std::function<std::optional<std::string>(const control::ReferenceOffset& station)>;
  void set_station_guard(StationGuard guard) { guard_ = std::move(guard); }

  /// The scheme in charge (whose estimates the status reports).
  sim::Scheme scheme() const { return setup_.scheme; }
  sim::Feedback feedback() const { return setup_.feedback; }
  std::optional<sim::Scheme> pending_scheme() const { return pending_; }
  bool cross_fading() const { return outgoing_ != nullptr; }
  control::CoordinationLaw& law() { return *law_; }
  /// The station in force (the break-away station while broken away), as the scheme has it.
  const control::ReferenceOffset& station() const { return law_->front_end().reference(); }
  /// The station to return to while broken away.
  const std::optional<control::ReferenceOffset>& kept_station() const { return kept_; }
  BreakAway broken_away() const { return broken_; }
  /// The break-away station for `station`: break_away_distance_m (0: 3 d), same bearing.
  control::ReferenceOffset away_from(const control::ReferenceOffset& station) const;
  /// x_hat_m after the last step (leader_pose_estimate), none before the scheme's first
  /// estimate (a step with a leader pose).
  const std::optional<Eigen::Vector3d>& leader_estimate_n() const { return leader_estimate_n_; }

 private:
  std::unique_ptr<control::CoordinationLaw> build(sim::Scheme scheme) const;
  /// Dynamic-synchronization glide of every scheme stepping to `offset` (already checked).
  void glide_to(const control::ReferenceOffset& offset);
  std::optional<std::string> check_distance(const control::ReferenceOffset& offset) const;

  sim::SimulationSetup setup_;
  ModeConfig modes_;
  StationOptions options_;
  std::unique_ptr<control::CoordinationLaw> law_;
  std::unique_ptr<control::CoordinationLaw> outgoing_;  ///< during a cross-fade
  sim::Scheme outgoing_scheme_ = sim::Scheme::kObserverController;
  std::optional<double> fade_start_s_;  ///< set at the first step after the switch
  std::optional<sim::Scheme> pending_;
  std::optional<control::ReferenceOffset> kept_;
  BreakAway broken_ = BreakAway::kNone;
  std::optional<Eigen::Vector3d> leader_estimate_n_;
  bool estimator_cold_ = true;  ///< no step with a leader pose since the (re)start
  std::vector<std::string> notes_;
  StationGuard guard_;
};

/// Everything a CoordinationStatus says, from the follower's state.
struct StatusInput {
  Identity ids;
  std::uint32_t follower_id = 0;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  ais::CoordinationMode mode = ais::CoordinationMode::kWaiting;
  sim::Scheme scheme = sim::Scheme::kObserverController;
  sim::Feedback feedback = sim::Feedback::kState;
  /// The last step's command, if a step ran; its estimates give the leader velocity.
  std::optional<control::CoordinationCommand> command;
  /// The newest accepted fixes: the errors are measured, e = x - reference_pose(x_m(t_own),
  /// offset) with x_m(t_own) = leader_pose_at(newest, previous, own time) (not the scheme's
  /// predicted error between reports).
  std::optional<LeaderFix> newest_leader;
  /// The accepted fix before newest_leader: the leader's pose is brought to the own fix's
  /// time with leader_pose_at() so that the error is not biased by the reports' age.
  std::optional<LeaderFix> previous_leader;
  std::optional<OwnFix> own;
  control::ReferenceOffset offset;
  const StreamCounts* leader_counts = nullptr;
  const StreamCounts* own_counts = nullptr;
  const StreamCounts* setpoint_counts = nullptr;
  std::uint64_t setpoints_applied = 0;
  std::uint64_t setpoints_refused = 0;
  std::uint64_t commands_sent = 0;
  /// The scheme's estimate of the leader's pose at source_time_ns (StationControl::
  /// leader_estimate_n), and the frame it is converted to WGS84 with; none / null: not valid.
  std::optional<Eigen::Vector3d> leader_estimate_n;
  const ais::LocalNedFrame* frame = nullptr;
  bool broken_away = false;
  double report_rate_hz = 0.0;
  std::array<bool, 3> saturated{};
  double saturation_fraction = 0.0;
};
/// Errors are 0 until both fixes came, leader velocity until a step ran, report_age_s until a
/// report came; leader_estimate_* is valid with a leader_estimate_n and a frame (position
/// through LocalNedFrame::to_geodetic_2d, heading from the frame's north to true north there,
/// wrapped to [0, 2 pi)), else 91 / 181 / 0.
ais::CoordinationStatus make_status(const StatusInput& in);

}  // namespace alongside::follower
