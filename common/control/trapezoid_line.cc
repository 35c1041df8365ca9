#include "common/control/trapezoid_line.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace alongside::control {
namespace {

std::string format_double(double v) {
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

std::string format_matrix(const Eigen::Matrix2d& m) {
  std::ostringstream out;
  out.precision(9);
  out << "[[" << m(0, 0) << ", " << m(0, 1) << "], [" << m(1, 0) << ", " << m(1, 1) << "]]";
  return out.str();
}

void require_spd(const Eigen::Matrix2d& m, const char* name) {
  const bool symmetric = m.allFinite() && m(0, 1) == m(1, 0);
  if (!symmetric || Eigen::LLT<Eigen::Matrix2d>(m).info() != Eigen::Success) {
    throw std::invalid_argument(std::string("ArmTrackingController: ") + name +
                                " must be symmetric positive definite, got " + format_matrix(m));
  }
}

}  // namespace

TrapezoidalLine::TrapezoidalLine(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& p1_m,
                                 double duration_s, double acceleration_fraction)
    : p0_m_(p0_m), p1_m_(p1_m), duration_s_(duration_s) {
  if (!p0_m.allFinite() || !p1_m.allFinite()) {
    throw std::invalid_argument("TrapezoidalLine: p0_m and p1_m must be finite");
  }
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("TrapezoidalLine: duration_s must be finite and > 0, got " +
                                format_double(duration_s));
  }
  if (!(acceleration_fraction > 0.0 && acceleration_fraction <= 0.5)) {
    throw std::invalid_argument("TrapezoidalLine: acceleration_fraction must be in (0, 0.5], got " +
                                format_double(acceleration_fraction));
  }
  const Eigen::Vector2d delta = p1_m - p0_m;
  length_m_ = delta.norm();
  direction_ = length_m_ > 0.0 ? Eigen::Vector2d(delta / length_m_) : Eigen::Vector2d::Zero();
  acceleration_time_s_ = acceleration_fraction * duration_s;
  peak_speed_m_s_ = length_m_ / (duration_s - acceleration_time_s_);
  acceleration_m_s2_ = peak_speed_m_s_ / acceleration_time_s_;
}

TrajectoryPoint2 TrapezoidalLine::at(double t_s) const {
  const double t_c = acceleration_time_s_;
  const double big_t = duration_s_;
  const double a = acceleration_m_s2_;
  const double v = peak_speed_m_s_;
  double s = 0.0, s_dot = 0.0, s_ddot = 0.0;
  if (t_s <= 0.0) {
    // Holds p0.
  } else if (t_s < t_c) {
    s = 0.5 * a * t_s * t_s;
    s_dot = a * t_s;
    s_ddot = a;
  } else if (t_s < big_t - t_c) {
    s = v * (t_s - 0.5 * t_c);
    s_dot = v;
  } else if (t_s < big_t) {
    const double rest = big_t - t_s;
    s = length_m_ - 0.5 * a * rest * rest;
    s_dot = a * rest;
    s_ddot = -a;
  } else {
    s = length_m_;
  }
  TrajectoryPoint2 out;
  out.position_m = t_s >= big_t ? p1_m_ : Eigen::Vector2d(p0_m_ + s * direction_);
  out.velocity_m_s = s_dot * direction_;
  out.acceleration_m_s2 = s_ddot * direction_;
  return out;
}

TrapezoidalLine thesis_manipulator_line() {
  return TrapezoidalLine(Eigen::Vector2d(0.2, 0.2), Eigen::Vector2d(0.1, -0.6), 25.0);
}

ArmTrackingController::ArmTrackingController(const model::TwoLinkArmModel& model,
                                             ArmTrackingGains gains)
    : model_(model), gains_(std::move(gains)) {
  require_spd(gains_.kp_1_s2, "gains.kp_1_s2");
  require_spd(gains_.kd_1_s, "gains.kd_1_s");
}

Eigen::Vector2d ArmTrackingController::commanded_acceleration(
    const Eigen::Vector2d& x_m, const Eigen::Vector2d& x_dot_m_s,
    const TrajectoryPoint2& desired) const {
  return desired.acceleration_m_s2 - gains_.kd_1_s * (x_dot_m_s - desired.velocity_m_s) -
         gains_.kp_1_s2 * (x_m - desired.position_m);
}

Eigen::Vector2d ArmTrackingController::joint_torque_nm(const model::ArmState& state,
                                                       const TrajectoryPoint2& desired) const {
  const Eigen::Matrix2d j = model_.jacobian(state.q_rad);
  const Eigen::Vector2d x = model_.forward_kinematics(state.q_rad);
  const Eigen::Vector2d x_dot = j * state.q_dot_rad_s;
  const auto t = model_.terms_at_joint_state(state.q_rad, state.q_dot_rad_s);
  const Eigen::Vector2d tau_star = t.inertia * commanded_acceleration(x, x_dot, desired) +
                                   t.coriolis_damping * x_dot + t.gravity;
  return j.transpose() * tau_star;
}

Eigen::Vector2d ArmTrackingController::task_force_n(const Eigen::Vector2d& x_m,
                                                    const Eigen::Vector2d& x_dot_m_s,
                                                    const TrajectoryPoint2& desired) const {
  const auto t = model_.terms(x_m, x_dot_m_s);
  return t.inertia * commanded_acceleration(x_m, x_dot_m_s, desired) +
         t.coriolis_damping * x_dot_m_s + t.gravity;
}

}  // namespace alongside::control
