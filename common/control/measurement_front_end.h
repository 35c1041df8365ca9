#pragma once
// Shared input stage of every vessel coordination scheme: checks the measurements, unwraps
// both headings into continuous angles (coordination.md sec. 10), forms the reference
// vehicle pose x_r = x_m + R(psi_m) d_r (Sec. 2.2.5), and optionally shapes it by dynamic
// synchronization (Sec. 4.5, coordination.md sec. 6):
//
//   x_r' = x_r + eps,
//   d3(eps) + (2 lambda + 1) Omega d2(eps) + (2 lambda + 1) Omega^2 d(eps)
//           + Omega^3 eps = Omega^3 eps_d,   eps_d = 0                                (4.80)
//
// (a first-order low-pass cascaded with a mass-spring-damper, per axis, NED; dk = k-th time
// derivative). eps starts at the follower's actual offset from the reference,
// eps(0) = x(0) - x_r(0), so the approach from a distant start is smooth; when the offset
// (d, gamma, alpha) changes, eps jumps by x_r(old) - x_r(new) so the shaped reference is
// continuous, then glides to the new station. The scheme's estimator sees the shaped
// reference (its motion is part of what it estimates); eps is integrated by RK4 at the
// control step.

#include <Eigen/Core>
#include <optional>

#include "common/control/coordination_law.h"
#include "common/model/angles.h"

namespace alongside::control {

class MeasurementFrontEnd {
 public:
  explicit MeasurementFrontEnd(const ReferenceOffset& offset) : offset_(offset) {}

  struct Processed {
    Eigen::Vector3d x_n;                     ///< follower pose, heading continuous
    std::optional<Eigen::Vector3d> x_dot_n;  ///< follower NED velocity
    std::optional<Eigen::Vector3d> x_r_n;    ///< reference pose if a leader report came
    /// Reference velocity x_dot_r = x_dot_m + psi_dot_m R(psi_m) S d_r (+ d(eps)/dt), when a
    /// leader report came with m.reported.leader_eta_dot_n (its SOG, COG and ROT).
    std::optional<Eigen::Vector3d> x_dot_r_n;
  };

  /// @throws std::invalid_argument naming the field for a non-finite value, dt_s <= 0, or a
  ///         missing velocity when `need_velocity`.
  Processed process(const CoordinationMeasurements& m, double dt_s, bool need_velocity);

  /// Changes the offset from the leader: at once without dynamic synchronization, smoothly
  /// with it (from the next step).
  /// @throws std::invalid_argument for a non-finite offset or a distance under the minimum
  ///         separation (refused, never clamped).
  void set_reference(const ReferenceOffset& offset);
  const ReferenceOffset& reference() const { return pending_ ? *pending_ : offset_; }

  /// @throws std::invalid_argument unless lambda > 0 and every Omega > 0.
  void enable_dynamic_sync(const DynamicSyncParams& params);
  bool dynamic_sync_enabled() const { return sync_.has_value(); }
  /// The shaping offset eps, zero without dynamic synchronization: NED, or the leader's body
  /// frame once a re-entry glide started (restart_sync_from_actual); see last_sync_offset_n().
  const Eigen::Vector3d& sync_offset_n() const { return eps_; }
  /// The shaping the last process() applied, NED: x_r' - x_r of that step (eps, or
  /// R(psi_m) eps in the leader's frame, psi_m the leader's newest heading when the step had no
  /// report); zero without dynamic synchronization or before the glide started. What takes an
  /// estimate of the shaped reference back to the station (the follower's leader estimate).
  const Eigen::Vector3d& last_sync_offset_n() const { return last_sync_offset_n_; }
  /// Re-entry: from the next step with a leader report, eps starts again at the follower's
  /// actual offset x - x_r (its rates at zero) and glides to zero by (4.80). From then on eps is
  /// kept in the leader's body frame (x_r' = x_r + R(psi_m) eps), so the glide turns with the
  /// leader: held fixed in NED, a glide of metres swings by the leader's heading change towards
  /// or across it (measured: 0.41 m centre to centre after a 3.4 m drift on t3.3). Without dynamic
  /// synchronization enabled, `params` are used for this glide only: once |eps| < 0.1 mm and
  /// |d(eps)/dt| < 0.01 mm/s the shaping is switched off again (a step of under 0.1 mm).
  /// @throws std::invalid_argument unless lambda > 0 and every Omega > 0.
  void restart_sync_from_actual(const DynamicSyncParams& params);
  /// An operator's change of the offset (d, gamma, alpha) by dynamic synchronization (Sec. 4.5),
  /// never a step of the reference: from the next step with a leader report, eps takes up
  /// x_r(old) - x_r(new) so the shaped reference x_r' is continuous, with its rates (a glide
  /// under way goes on from where it is), and glides to the new station by (4.80). Without
  /// dynamic synchronization enabled, `params` are used for this glide only (eps in the
  /// leader's frame, switched off at its end as restart_sync_from_actual's). Before the first
  /// leader report, or while a restart_sync_from_actual is pending: the glide starts at the
  /// follower's actual offset (restart_sync_from_actual). In formation the shaped reference
  /// and the actual offset differ by the tracking error e; starting at the actual offset would
  /// step e to 0, and an observer with innovation gain L2 turns that into a thrust step of
  /// about M* L2 |e| (measured 16 N at |e| = 16 mm on t5.1's gains, thrust limits 2 N).
  /// @throws std::invalid_argument as set_reference, or unless lambda > 0 and every Omega > 0
  ///         (nothing changed then).
  void glide_to(const ReferenceOffset& offset, const DynamicSyncParams& params);
  /// Whether a re-entry glide (restart_sync_from_actual) is under way.
  bool reentry_glide_active() const { return sync_started_ && temporary_sync_; }

  /// Smallest distance d that set_reference accepts, m (default 0).
  /// @throws std::invalid_argument if the current offset is already closer.
  void set_min_separation(double min_separation_m);

 private:
  void advance_sync(double dt_s);

  ReferenceOffset offset_;
  std::optional<ReferenceOffset> pending_;
  double min_separation_m_ = 0.0;
  std::optional<DynamicSyncParams> sync_;
  bool sync_started_ = false;
  bool temporary_sync_ = false;    ///< sync_ enabled by restart_sync_from_actual only
  bool leader_frame_eps_ = false;  ///< eps in the leader's body frame (since a re-entry)
  Eigen::Vector3d eps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d eps_dot_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d eps_ddot_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_sync_offset_n_ = Eigen::Vector3d::Zero();
  model::AngleUnwrapper leader_heading_;
  model::AngleUnwrapper follower_heading_;
};

}  // namespace alongside::control
