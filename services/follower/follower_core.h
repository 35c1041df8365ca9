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
#include <optional>
#include <string>
#include <string_view>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/control/coordination_law.h"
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
};
inline constexpr std::size_t kRejectCount = 8;
/// "invalid", "no_position", "no_heading", "unexpected_mmsi", "own_vessel", "duplicate",
/// "out_of_order", "other_vessel" (the key=value names of the logs).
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

/// Acceptance of the two measurement streams. Rules, in order: ais::validate (kInvalid);
/// MMSI (PositionReport: leader accepted, own vessel kOwnVessel, else kUnexpectedMmsi;
/// OwnShipState: own vessel, else kUnexpectedMmsi); position and heading present;
/// then order against the newest accepted sample of the stream: same sequence number
/// kDuplicate, a smaller one or an older source time kOutOfOrder. Accepted positions go
/// through `frame` (to_ned_2d, heading_in_frame).
class SampleGate {
 public:
  SampleGate(const ais::LocalNedFrame& frame, Identity ids) : frame_(frame), ids_(ids) {}

  Verdict<LeaderFix> accept(const ais::PositionReport& report);
  Verdict<OwnFix> accept(const ais::OwnShipState& state);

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

  const ais::LocalNedFrame& frame_;
  Identity ids_;
  std::optional<Newest> newest_leader_, newest_own_;
  StreamCounts leader_, own_;
};

/// Station setpoints: ais::validate (kInvalid), vessel_mmsi (kOtherVessel), leader_mmsi
/// (kUnexpectedMmsi), order per stream (kDuplicate / kOutOfOrder). The offset it yields still
/// goes through CoordinationLaw::set_reference, which may refuse it.
class SetpointGate {
 public:
  explicit SetpointGate(Identity ids) : ids_(ids) {}
  Verdict<control::ReferenceOffset> accept(const ais::StationSetpoint& setpoint);
  const StreamCounts& counts() const { return counts_; }

 private:
  Identity ids_;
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
  /// brought to the step's time by leader_pose_at() / own_pose_at(), the leader's for at most
  /// kExtrapolateIntervals report intervals past its newest report (then kHold's prediction),
  /// from the first report on (it carries SOG, COG and ROT).
  /// The observers were designed for a measurement at every step; 10 Hz AIS reports with zero
  /// innovation at 9 of 10 steps of a 100 Hz loop cut the effective observer gain tenfold,
  /// and with output feedback (t3.3) that is enough to lose the formation by metres.
  kExtrapolate,
};
inline constexpr double kExtrapolateIntervals = 2.0;
std::string_view between_samples_name(BetweenSamples b);  ///< "hold", "extrapolate"

/// Applies `mode` to a step's measurements at scenario Unix time now_unix_ns: kExtrapolate
/// replaces the leader pose with leader_pose_at(newest, previous, now) while
/// now - newest.t <= kExtrapolateIntervals (newest.t - previous.t), or, with the first report
/// only, kPredictAfterS if it carried SOG and COG (and leaves it as it is otherwise), and the
/// follower pose with own_pose_at(own, previous_own, now).
void between_samples(control::CoordinationMeasurements& m, BetweenSamples mode,
                     std::int64_t now_unix_ns, const std::optional<LeaderFix>& newest,
                     const std::optional<LeaderFix>& previous, const OwnFix& own,
                     const std::optional<OwnFix>& previous_own);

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
  double report_rate_hz = 0.0;
  std::array<bool, 3> saturated{};
  double saturation_fraction = 0.0;
};
/// Errors are 0 until both fixes came, leader velocity until a step ran, report_age_s until a
/// report came.
ais::CoordinationStatus make_status(const StatusInput& in);

}  // namespace alongside::follower
