#pragma once
// Dead reckoning between pose samples (coordination.md sec. 10, "Gaps" and "Timestamps"):
// what a follower that gets the leader's pose reports and its own fixes at their own rates
// uses as the measurement of a control step that falls between samples. The one definition
// shared by the distributed follower (services/follower) and the simulator's link model
// (common/sim, LinkModel), so that the offline twin predicts what the fleet does.
//
// Frames and units: eta_n = [N m, E m, psi rad] in the local NED plane; times are source times
// in integer ns (any epoch, as long as the samples and the query share it).

#include <Eigen/Core>
#include <cstdint>
#include <optional>

namespace alongside::control {

/// A pose as a report or fix says it, taken at source_time_ns.
struct PoseSample {
  std::int64_t source_time_ns = 0;
  /// x = [N m, E m, psi rad]; psi may be a compass angle in [0, 2 pi) (unwrapped here).
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
  /// Velocity over ground [N m/s, E m/s] (an AIS report's SOG and COG), if reported.
  std::optional<Eigen::Vector2d> ground_velocity_n;
  /// Rate of turn psi_dot, rad/s (an AIS report's ROT), if reported.
  std::optional<double> rate_of_turn_radps;
  /// Full NED velocity x_dot = [N m/s, E m/s, rad/s] (the own ship's R(psi) [u, v, r]), if
  /// measured.
  std::optional<Eigen::Vector3d> eta_dot_n;
};

/// Dead reckoning of the leader reaches at least this many report intervals (the span of the
/// two newest reports) past the newest report.
inline constexpr double kExtrapolateIntervals = 2.0;
/// ... and at least this long past it, s: the default dead-reckoning horizon, equal to the
/// follower's default staleness limit (follower::kSafeAfterS), so that the leader is dead
/// reckoned on its newest report through the whole of a gap the follower coasts through.
/// (A horizon of two report intervals, with the scheme predicting on its own beyond it, lost
/// t3.3 by decimetres and made t5.1 diverge in 1 s bursts of loss: docs/degradation.md.)
inline constexpr double kDeadReckonHorizonS = 10.0;
/// The first report alone (no interval known yet) is dead reckoned only if it carries a ground
/// velocity. Kept for the follower's "coordinating" age limit (follower::kPredictAfterS).
inline constexpr double kPredictAfterS = 1.0;

/// The leader's pose at time_ns from its newest report:
///   x_m(t) = x_m(t_n) + [v_g; psi_dot] (t - t_n)            for t >= t_n,
/// with v_g the reported velocity over ground and psi_dot the reported rate of turn (AIS's own
/// dead reckoning, available from the first report); a component the report lacks comes from
/// the finite difference of the two newest reports (x_m(t_n) - x_m(t_p)) / (t_n - t_p), the
/// heading difference wrapped to [-pi, pi) (so the result may leave [0, 2 pi)); zero rate when
/// there is only one report. For t < t_n with two reports, linear interpolation between them
/// (the same finite difference); with one, the report itself. eta_dot_n is not used.
/// @param previous the report before `newest`, if any (ignored unless t_p < t_n).
Eigen::Vector3d leader_pose_at(const PoseSample& newest, const std::optional<PoseSample>& previous,
                               std::int64_t time_ns);

/// The leader pose a control step at now_ns uses when dead reckoning between reports: the
/// leader_pose_at() value while now - t_n <= max(horizon_s, kExtrapolateIntervals (t_n - t_p))
/// with two reports, or now - t_n <= horizon_s with the first report if it carried a ground
/// velocity; nothing (the scheme predicts on its own, or uses the fresh report as it is) past
/// that horizon or when a single report lacks a ground velocity.
/// @param horizon_s how long past the newest report to dead reckon, s, > 0 (the follower's
///        staleness limit).
std::optional<Eigen::Vector3d> extrapolated_leader_pose(const PoseSample& newest,
                                                        const std::optional<PoseSample>& previous,
                                                        std::int64_t now_ns,
                                                        double horizon_s = kDeadReckonHorizonS);

/// The leader on its last course and speed past the dead-reckoning horizon (the follower's
/// SAFE mode, "hold the last relative course and speed"): the position as leader_pose_at()
/// (along the reported velocity over ground), the heading as leader_pose_at() at
/// min(time_ns, t_n + horizon_s), so it continues the dead reckoning without a step at the
/// horizon and then stops turning.
Eigen::Vector3d leader_pose_on_last_course(const PoseSample& newest,
                                           const std::optional<PoseSample>& previous,
                                           std::int64_t time_ns,
                                           double horizon_s = kDeadReckonHorizonS);

/// The own pose at time_ns from the newest fix: x(t) = x(t_n) + x_dot (t - t_n) with the fix's
/// measured eta_dot_n when it has one, else with the finite difference of the two newest fixes
/// (heading difference wrapped to [-pi, pi)), else the fix. Never backwards in time: for
/// t <= t_n, the fix. ground_velocity_n and rate_of_turn_radps are not used.
Eigen::Vector3d own_pose_at(const PoseSample& newest, const std::optional<PoseSample>& previous,
                            std::int64_t time_ns);

}  // namespace alongside::control
