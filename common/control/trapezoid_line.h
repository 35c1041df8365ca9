#pragma once
// Leader motion for the manipulator scenario (thesis Sec. 4.4.4): the leader arm's end effector
// tracks a rectilinear path from x_d(0) = [0.2, 0.2] m to x_d(t_f) = [0.1, -0.6] m in
// t_f = 25 s with a trapezoidal velocity profile, under an operational-space inverse-dynamics
// (computed torque) controller on its own model. Positions are in the arm's base frame (m).
//
// Trapezoidal profile (the standard one of Sciavicco and Siciliano's trajectory planning): the
// arc length s(t) along the line p(t) = p0 + s(t) u, u = (p1 - p0) / L, L = |p1 - p0|, has
// constant acceleration a for t_c, constant speed v for T - 2 t_c and constant deceleration
// -a for t_c, with t_c = alpha T, 0 < alpha <= 1/2:
//   a = L / (t_c (T - t_c)),   v = a t_c = L / (T - t_c),
//   s = a t^2 / 2                    for 0 <= t < t_c
//   s = v (t - t_c / 2)              for t_c <= t < T - t_c
//   s = L - a (T - t)^2 / 2          for T - t_c <= t < T
// Position and velocity are continuous; the acceleration steps at t = 0, t_c, T - t_c and T.
// Before t = 0 the point holds p0, from t = T on it holds p1 (zero velocity and acceleration).
// The default alpha = 1/3 (a third accelerating, cruising and decelerating) gives
// v = 3 L / (2 T) and a = 9 L / (2 T^2); alpha = 1/2 is the triangular profile (no cruise, the
// least acceleration a = 4 L / T^2, v = 2 L / T). For the thesis line (L = 0.806 m, T = 25 s)
// and alpha = 1/3: v = 0.0484 m/s, a = 0.0058 m/s^2, far inside the thesis's 1 m/s limit.

#include <Eigen/Core>

#include "common/model/two_link_arm.h"

namespace alongside::control {

/// Desired end-effector position, velocity and acceleration (m, m/s, m/s^2), base frame.
struct TrajectoryPoint2 {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_m_s = Eigen::Vector2d::Zero();
  Eigen::Vector2d acceleration_m_s2 = Eigen::Vector2d::Zero();
};

class TrapezoidalLine {
 public:
  /// @param p0_m, p1_m start and end points (m); p0 = p1 gives a point at rest.
  /// @param duration_s T > 0.
  /// @param acceleration_fraction alpha = t_c / T in (0, 1/2].
  /// @throws std::invalid_argument naming the parameter and value.
  TrapezoidalLine(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& p1_m, double duration_s,
                  double acceleration_fraction = 1.0 / 3.0);

  /// Desired point at time t_s since the start (any t_s; held at p0 before 0, p1 after T).
  TrajectoryPoint2 at(double t_s) const;

  const Eigen::Vector2d& start_m() const { return p0_m_; }
  const Eigen::Vector2d& end_m() const { return p1_m_; }
  double duration_s() const { return duration_s_; }
  /// t_c = alpha T, s.
  double acceleration_time_s() const { return acceleration_time_s_; }
  /// L = |p1 - p0|, m.
  double length_m() const { return length_m_; }
  /// Cruise speed v = L / (T - t_c), m/s.
  double peak_speed_m_s() const { return peak_speed_m_s_; }
  /// Acceleration magnitude a = L / (t_c (T - t_c)), m/s^2.
  double acceleration_m_s2() const { return acceleration_m_s2_; }

 private:
  Eigen::Vector2d p0_m_, p1_m_, direction_;
  double duration_s_, acceleration_time_s_, length_m_, peak_speed_m_s_, acceleration_m_s2_;
};

/// The thesis's leader path (Sec. 4.4.4): [0.2, 0.2] m to [0.1, -0.6] m in 25 s, alpha = 1/3.
TrapezoidalLine thesis_manipulator_line();

/// Acceleration-level gains of ArmTrackingController (symmetric positive definite, base frame).
/// The defaults place both error poles at -5 rad/s (critically damped). The thesis's leader
/// used K_p = 200 I, K_d = 150 I (Sec. 4.4.4: poles near -1.35 and -149 rad/s).
struct ArmTrackingGains {
  Eigen::Matrix2d kp_1_s2 = Eigen::Matrix2d::Identity() * 25.0;  ///< K_p, 1/s^2
  Eigen::Matrix2d kd_1_s = Eigen::Matrix2d::Identity() * 10.0;   ///< K_d, 1/s
};

/// The leader arm's own tracking controller: computed torque in operational space on its own,
/// exactly known, model (the thesis's "inverse dynamic trajectory tracking scheme in the
/// operational space", Sec. 4.4.4, with the terms of (2.44)):
///   tau* = M*(x) (x_ddot_d - K_d (x_dot - x_dot_d) - K_p (x - x_d)) + C*(x, x_dot) x_dot
///          + D*(x, x_dot) x_dot + g*(x),          tau_q = J(q)^T tau*,
/// so e = x - x_d obeys e_ddot + K_d e_dot + K_p e = 0. No torque limits. The follower never
/// sees this controller, its path or its model. Keeps a reference to the model: the model must
/// outlive the controller.
class ArmTrackingController {
 public:
  /// @throws std::invalid_argument if a gain is not symmetric positive definite.
  explicit ArmTrackingController(const model::TwoLinkArmModel& model, ArmTrackingGains gains = {});

  /// Joint torques tau_q (N m) for the measured joint state; uses q directly (no inverse
  /// kinematics). @throws std::domain_error near a singularity.
  Eigen::Vector2d joint_torque_nm(const model::ArmState& state,
                                  const TrajectoryPoint2& desired) const;
  /// Task force tau* (N) at the end-effector state (x, x_dot), q from the model's elbow branch.
  Eigen::Vector2d task_force_n(const Eigen::Vector2d& x_m, const Eigen::Vector2d& x_dot_m_s,
                               const TrajectoryPoint2& desired) const;

  const ArmTrackingGains& gains() const { return gains_; }

 private:
  Eigen::Vector2d commanded_acceleration(const Eigen::Vector2d& x_m,
                                         const Eigen::Vector2d& x_dot_m_s,
                                         const TrajectoryPoint2& desired) const;

  const model::TwoLinkArmModel& model_;
  ArmTrackingGains gains_;
};

}  // namespace alongside::control
