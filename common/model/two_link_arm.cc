#include "common/model/two_link_arm.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/model/angles.h"

namespace alongside::model {
namespace {

std::string format_vector(const Eigen::Vector2d& v) {
  std::ostringstream out;
  out.precision(9);
  out << '[' << v.x() << ", " << v.y() << ']';
  return out.str();
}

std::string format_double(double v) {
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

// Closed-form inverse of a 2x2 matrix with determinant det (checked by the caller).
Eigen::Matrix2d inverse_2x2(const Eigen::Matrix2d& m, double det) {
  Eigen::Matrix2d inv;
  inv << m(1, 1), -m(0, 1), -m(1, 0), m(0, 0);
  return inv / det;
}

TwoLinkArmParameters thesis_arm(std::string name, double link_length_m) {
  TwoLinkArmParameters p;
  p.name = std::move(name);
  p.a1_m = link_length_m;
  p.a2_m = link_length_m;
  p.l1_m = 0.5;
  p.l2_m = 0.5;
  p.link_mass_kg = 50.0;
  p.link_inertia_kg_m2 = 10.0;
  p.gear_ratio = 100.0;
  p.motor_mass_kg = 5.0;
  p.motor_inertia_kg_m2 = 0.01;
  p.viscous_friction_n_m_s = 0.0;
  return p;
}

}  // namespace

TwoLinkArmParameters thesis_leader_arm() { return thesis_arm("thesis_leader_arm", 1.0); }

TwoLinkArmParameters thesis_follower_arm() { return thesis_arm("thesis_follower_arm", 1.2); }

TwoLinkArmModel::TwoLinkArmModel(TwoLinkArmParameters params, Elbow elbow,
                                 double singularity_threshold_m2)
    : params_(std::move(params)),
      elbow_(elbow),
      singularity_threshold_m2_(singularity_threshold_m2) {
  const std::string where = "TwoLinkArmModel " + params_.name + ": ";
  const auto require = [&where](bool ok, const char* parameter, double value, const char* rule) {
    if (!ok || !std::isfinite(value)) {
      throw std::invalid_argument(where + parameter + " must be finite and " + rule + ", got " +
                                  format_double(value));
    }
  };
  const TwoLinkArmParameters& p = params_;
  require(p.a1_m > 0.0, "a1_m", p.a1_m, "> 0");
  require(p.a2_m > 0.0, "a2_m", p.a2_m, "> 0");
  require(p.l1_m >= 0.0, "l1_m", p.l1_m, ">= 0");
  require(p.l2_m >= 0.0, "l2_m", p.l2_m, ">= 0");
  require(p.link_mass_kg >= 0.0, "link_mass_kg", p.link_mass_kg, ">= 0");
  require(p.link_inertia_kg_m2 >= 0.0, "link_inertia_kg_m2", p.link_inertia_kg_m2, ">= 0");
  require(p.gear_ratio > 0.0, "gear_ratio", p.gear_ratio, "> 0");
  require(p.motor_mass_kg >= 0.0, "motor_mass_kg", p.motor_mass_kg, ">= 0");
  require(p.motor_inertia_kg_m2 >= 0.0, "motor_inertia_kg_m2", p.motor_inertia_kg_m2, ">= 0");
  require(p.viscous_friction_n_m_s >= 0.0, "viscous_friction_n_m_s", p.viscous_friction_n_m_s,
          ">= 0");
  require(singularity_threshold_m2_ > 0.0, "singularity_threshold_m2", singularity_threshold_m2_,
          "> 0");

  const double m = p.link_mass_kg;
  const double i_l = p.link_inertia_kg_m2;
  const double kr = p.gear_ratio;
  const double i_m = p.motor_inertia_kg_m2;
  b11_0_ = i_l + m * p.l1_m * p.l1_m + kr * kr * i_m + i_l +
           m * (p.a1_m * p.a1_m + p.l2_m * p.l2_m) + i_m + p.motor_mass_kg * p.a1_m * p.a1_m;
  b12_0_ = i_l + m * p.l2_m * p.l2_m + kr * i_m;
  b22_ = i_l + m * p.l2_m * p.l2_m + kr * kr * i_m;
  beta_ = m * p.a1_m * p.l2_m;
  // det B(c2) is concave in c2, so positive definiteness on c2 in [-1, 1] is decided at the ends.
  for (const double c2 : {-1.0, 1.0}) {
    const double b11 = b11_0_ + 2.0 * beta_ * c2;
    const double b12 = b12_0_ + beta_ * c2;
    if (!(b22_ > 0.0) || !(b11 * b22_ - b12 * b12 > 0.0)) {
      throw std::invalid_argument(
          where + "inertia B(q) is not positive definite (b22 = " + format_double(b22_) +
          " kg m^2, det B = " + format_double(b11 * b22_ - b12 * b12) +
          " at cos q2 = " + format_double(c2) + ")");
    }
  }
}

// --- Kinematics ---

Eigen::Vector2d TwoLinkArmModel::forward_kinematics(const Eigen::Vector2d& q_rad) const {
  const double q12 = q_rad.x() + q_rad.y();
  return {params_.a1_m * std::cos(q_rad.x()) + params_.a2_m * std::cos(q12),
          params_.a1_m * std::sin(q_rad.x()) + params_.a2_m * std::sin(q12)};
}

Eigen::Matrix2d TwoLinkArmModel::jacobian(const Eigen::Vector2d& q_rad) const {
  const double a1 = params_.a1_m;
  const double a2 = params_.a2_m;
  const double c1 = std::cos(q_rad.x());
  const double s1 = std::sin(q_rad.x());
  const double c12 = std::cos(q_rad.x() + q_rad.y());
  const double s12 = std::sin(q_rad.x() + q_rad.y());
  Eigen::Matrix2d j;
  j << -a1 * s1 - a2 * s12, -a2 * s12, a1 * c1 + a2 * c12, a2 * c12;
  return j;
}

Eigen::Matrix2d TwoLinkArmModel::jacobian_rate(const Eigen::Vector2d& q_rad,
                                               const Eigen::Vector2d& q_dot_rad_s) const {
  const double a1 = params_.a1_m;
  const double a2 = params_.a2_m;
  const double c1 = std::cos(q_rad.x());
  const double s1 = std::sin(q_rad.x());
  const double c12 = std::cos(q_rad.x() + q_rad.y());
  const double s12 = std::sin(q_rad.x() + q_rad.y());
  const double w1 = q_dot_rad_s.x();
  const double w12 = q_dot_rad_s.x() + q_dot_rad_s.y();
  Eigen::Matrix2d j_dot;
  j_dot << -a1 * c1 * w1 - a2 * c12 * w12, -a2 * c12 * w12, -a1 * s1 * w1 - a2 * s12 * w12,
      -a2 * s12 * w12;
  return j_dot;
}

Eigen::Vector2d TwoLinkArmModel::inverse_kinematics(const Eigen::Vector2d& x_m, Elbow elbow) const {
  const double a1 = params_.a1_m;
  const double a2 = params_.a2_m;
  double c2 = (x_m.squaredNorm() - a1 * a1 - a2 * a2) / (2.0 * a1 * a2);
  constexpr double kRoundingTolerance = 1e-12;
  if (!x_m.allFinite() || std::abs(c2) > 1.0 + kRoundingTolerance) {
    throw std::domain_error("TwoLinkArmModel " + params_.name + ": x = " + format_vector(x_m) +
                            " m is out of reach (|x| must lie in [" +
                            format_double(std::abs(a1 - a2)) + ", " + format_double(a1 + a2) +
                            "] m)");
  }
  c2 = std::clamp(c2, -1.0, 1.0);
  const double s2_abs = std::sqrt(1.0 - c2 * c2);
  const double s2 = elbow == Elbow::kDown ? s2_abs : -s2_abs;
  const double q2 = std::atan2(s2, c2);
  const double q1 = std::atan2(x_m.y(), x_m.x()) - std::atan2(a2 * s2, a1 + a2 * c2);
  return {wrap_to_pi(q1), q2};
}

double TwoLinkArmModel::jacobian_determinant(const Eigen::Vector2d& q_rad) const {
  return params_.a1_m * params_.a2_m * std::sin(q_rad.y());
}

void TwoLinkArmModel::check_nonsingular(const Eigen::Vector2d& q_rad) const {
  const double det = jacobian_determinant(q_rad);
  if (!(std::abs(det) >= singularity_threshold_m2_)) {
    throw std::domain_error("TwoLinkArmModel " + params_.name +
                            ": Jacobian singular at q = " + format_vector(q_rad) +
                            " rad (|det J| = " + format_double(std::abs(det)) + " m^2 < " +
                            format_double(singularity_threshold_m2_) + " m^2)");
  }
}

// --- Joint space ---

Eigen::Matrix2d TwoLinkArmModel::joint_inertia(const Eigen::Vector2d& q_rad) const {
  const double c2 = std::cos(q_rad.y());
  const double b12 = b12_0_ + beta_ * c2;
  Eigen::Matrix2d b;
  b << b11_0_ + 2.0 * beta_ * c2, b12, b12, b22_;
  return b;
}

Eigen::Matrix2d TwoLinkArmModel::joint_coriolis(const Eigen::Vector2d& q_rad,
                                                const Eigen::Vector2d& q_dot_rad_s) const {
  const double h = -beta_ * std::sin(q_rad.y());
  Eigen::Matrix2d c;
  c << h * q_dot_rad_s.y(), h * (q_dot_rad_s.x() + q_dot_rad_s.y()), -h * q_dot_rad_s.x(), 0.0;
  return c;
}

Eigen::Matrix2d TwoLinkArmModel::joint_damping() const {
  return Eigen::Matrix2d::Identity() * params_.viscous_friction_n_m_s;
}

Eigen::Vector2d TwoLinkArmModel::joint_gravity(const Eigen::Vector2d& /*q_rad*/) const {
  return Eigen::Vector2d::Zero();
}

Eigen::Vector2d TwoLinkArmModel::joint_acceleration(const Eigen::Vector2d& q_rad,
                                                    const Eigen::Vector2d& q_dot_rad_s,
                                                    const Eigen::Vector2d& tau_q_nm) const {
  const Eigen::Matrix2d b = joint_inertia(q_rad);
  const Eigen::Vector2d rhs = tau_q_nm - joint_coriolis(q_rad, q_dot_rad_s) * q_dot_rad_s -
                              params_.viscous_friction_n_m_s * q_dot_rad_s - joint_gravity(q_rad);
  return inverse_2x2(b, b.determinant()) * rhs;
}

double TwoLinkArmModel::kinetic_energy(const Eigen::Vector2d& q_rad,
                                       const Eigen::Vector2d& q_dot_rad_s) const {
  return 0.5 * q_dot_rad_s.dot(joint_inertia(q_rad) * q_dot_rad_s);
}

// --- Operational space ---

TwoLinkArmModel::Configuration TwoLinkArmModel::configuration_at_joint(
    const Eigen::Vector2d& q_rad) const {
  check_nonsingular(q_rad);
  Configuration c;
  c.q = q_rad;
  c.j = jacobian(q_rad);
  c.j_inv = inverse_2x2(c.j, c.j.determinant());
  return c;
}

TwoLinkArmModel::Configuration TwoLinkArmModel::configuration_at_task(
    const Eigen::Vector2d& x_m) const {
  return configuration_at_joint(inverse_kinematics(x_m, elbow_));
}

TwoLinkArmModel::Terms TwoLinkArmModel::terms_at(const Configuration& c,
                                                 const Eigen::Vector2d& q_dot_rad_s) const {
  const Eigen::Matrix2d b = joint_inertia(c.q);
  const Eigen::Matrix2d b_inv = inverse_2x2(b, b.determinant());
  const Eigen::Matrix2d j_inv_t = c.j_inv.transpose();
  const Eigen::Matrix2d cd_q = joint_coriolis(c.q, q_dot_rad_s) + joint_damping() -
                               b * c.j_inv * jacobian_rate(c.q, q_dot_rad_s);
  return {j_inv_t * b * c.j_inv, c.j * b_inv * c.j.transpose(), j_inv_t * cd_q * c.j_inv,
          j_inv_t * joint_gravity(c.q), c.j.transpose()};
}

TwoLinkArmModel::Terms TwoLinkArmModel::terms_at_joint_state(
    const Eigen::Vector2d& q_rad, const Eigen::Vector2d& q_dot_rad_s) const {
  return terms_at(configuration_at_joint(q_rad), q_dot_rad_s);
}

TwoLinkArmModel::Matrix TwoLinkArmModel::inertia(const Vector& x_m) const {
  const Configuration c = configuration_at_task(x_m);
  return c.j_inv.transpose() * joint_inertia(c.q) * c.j_inv;
}

TwoLinkArmModel::Matrix TwoLinkArmModel::coriolis(const Vector& x_m,
                                                  const Vector& x_dot_m_s) const {
  const Configuration c = configuration_at_task(x_m);
  const Eigen::Vector2d q_dot = c.j_inv * x_dot_m_s;
  return c.j_inv.transpose() *
         (joint_coriolis(c.q, q_dot) - joint_inertia(c.q) * c.j_inv * jacobian_rate(c.q, q_dot)) *
         c.j_inv;
}

TwoLinkArmModel::Matrix TwoLinkArmModel::damping(const Vector& x_m,
                                                 const Vector& /*x_dot_m_s*/) const {
  const Configuration c = configuration_at_task(x_m);
  return params_.viscous_friction_n_m_s * c.j_inv.transpose() * c.j_inv;
}

TwoLinkArmModel::Vector TwoLinkArmModel::gravity(const Vector& /*x_m*/) const {
  return Vector::Zero();
}

TwoLinkArmModel::Vector TwoLinkArmModel::inertia_times(const Vector& x_m, const Vector& v) const {
  const Configuration c = configuration_at_task(x_m);
  return c.j_inv.transpose() * (joint_inertia(c.q) * (c.j_inv * v));
}

TwoLinkArmModel::Vector TwoLinkArmModel::inertia_inverse_times(const Vector& x_m,
                                                               const Vector& v) const {
  const Configuration c = configuration_at_task(x_m);
  const Eigen::Matrix2d b = joint_inertia(c.q);
  return c.j * (inverse_2x2(b, b.determinant()) * (c.j.transpose() * v));
}

TwoLinkArmModel::Vector TwoLinkArmModel::coriolis_damping_times(const Vector& x_m,
                                                                const Vector& x_dot_m_s,
                                                                const Vector& v) const {
  const Configuration c = configuration_at_task(x_m);
  const Eigen::Vector2d q_dot = c.j_inv * x_dot_m_s;
  const Eigen::Vector2d w = c.j_inv * v;
  const Eigen::Vector2d joint = joint_coriolis(c.q, q_dot) * w +
                                params_.viscous_friction_n_m_s * w -
                                joint_inertia(c.q) * (c.j_inv * (jacobian_rate(c.q, q_dot) * w));
  return c.j_inv.transpose() * joint;
}

TwoLinkArmModel::Terms TwoLinkArmModel::terms(const Vector& x_m, const Vector& x_dot_m_s) const {
  const Configuration c = configuration_at_task(x_m);
  return terms_at(c, c.j_inv * x_dot_m_s);
}

TwoLinkArmModel::Vector TwoLinkArmModel::actuator_from_generalized(const Vector& x_m,
                                                                   const Vector& tau_star_n) const {
  return configuration_at_task(x_m).j.transpose() * tau_star_n;
}

TwoLinkArmModel::Vector TwoLinkArmModel::generalized_from_actuator(const Vector& x_m,
                                                                   const Vector& tau_q_nm) const {
  return configuration_at_task(x_m).j_inv.transpose() * tau_q_nm;
}

// --- Plant ---

ArmState step_rk4(const TwoLinkArmModel& model, const ArmState& state,
                  const Eigen::Vector2d& tau_q_nm, double dt_s) {
  const double h = dt_s;
  const auto accel = [&](const Eigen::Vector2d& q, const Eigen::Vector2d& q_dot) {
    return model.joint_acceleration(q, q_dot, tau_q_nm);
  };
  const Eigen::Vector2d& q = state.q_rad;
  const Eigen::Vector2d& w = state.q_dot_rad_s;
  const Eigen::Vector2d k1_q = w;
  const Eigen::Vector2d k1_w = accel(q, w);
  const Eigen::Vector2d k2_q = w + 0.5 * h * k1_w;
  const Eigen::Vector2d k2_w = accel(q + 0.5 * h * k1_q, k2_q);
  const Eigen::Vector2d k3_q = w + 0.5 * h * k2_w;
  const Eigen::Vector2d k3_w = accel(q + 0.5 * h * k2_q, k3_q);
  const Eigen::Vector2d k4_q = w + h * k3_w;
  const Eigen::Vector2d k4_w = accel(q + h * k3_q, k4_q);
  ArmState next;
  next.q_rad = q + (h / 6.0) * (k1_q + 2.0 * k2_q + 2.0 * k3_q + k4_q);
  next.q_dot_rad_s = w + (h / 6.0) * (k1_w + 2.0 * k2_w + 2.0 * k3_w + k4_w);
  return next;
}

Eigen::Vector2d end_effector_position_m(const TwoLinkArmModel& model, const ArmState& state) {
  return model.forward_kinematics(state.q_rad);
}

Eigen::Vector2d end_effector_velocity_m_s(const TwoLinkArmModel& model, const ArmState& state) {
  return model.jacobian(state.q_rad) * state.q_dot_rad_s;
}

Eigen::Vector2d end_effector_acceleration_m_s2(const TwoLinkArmModel& model, const ArmState& state,
                                               const Eigen::Vector2d& tau_q_nm) {
  return model.jacobian(state.q_rad) *
             model.joint_acceleration(state.q_rad, state.q_dot_rad_s, tau_q_nm) +
         model.jacobian_rate(state.q_rad, state.q_dot_rad_s) * state.q_dot_rad_s;
}

ArmState arm_state_from_task(const TwoLinkArmModel& model, const Eigen::Vector2d& x_m,
                             const Eigen::Vector2d& x_dot_m_s) {
  ArmState s;
  s.q_rad = model.inverse_kinematics(x_m);
  model.check_nonsingular(s.q_rad);
  s.q_dot_rad_s = model.jacobian(s.q_rad).partialPivLu().solve(x_dot_m_s);
  return s;
}

}  // namespace alongside::model
