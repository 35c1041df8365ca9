#include "common/model/vessel.h"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/model/rotation.h"

namespace alongside::model {

VesselParameters cybership_ii() {
  VesselParameters p;
  p.name = "cybership_ii";
  p.mass_b << 25.8, 0.0, 0.0, 0.0, 33.8, 1.0115, 0.0, 1.0115, 2.76;
  p.linear_damping_b << 0.72, 0.0, 0.0, 0.0, 0.8896, 7.25, 0.0, 0.0313, 1.90;
  p.nonlinear = {.x_u = 1.33,
                 .x_uu = 5.87,
                 .y_v = 36.5,
                 .y_r = 0.805,
                 .y_v_r = 0.845,
                 .y_r_r = 3.45,
                 .n_v = 3.96,
                 .n_r = -0.130,
                 .n_v_r = -0.080,
                 .n_r_r = 0.75};
  p.thrust_limits = {.surge_n = 2.0, .sway_n = 1.5, .yaw_nm = 1.5};
  p.length_m = 1.255;  // App. E.2.1 (1.3 m rounded); coordination.md sec. 1
  p.beam_m = 0.29;     // not in the thesis (vessel.h)
  return p;
}

VesselParameters cybership_iii() {
  VesselParameters p;
  p.name = "cybership_iii";
  p.mass_b << 76.9, 0.0, 0.0, 0.0, 76.9, 2.77, 0.0, 2.77, 20.4;
  p.linear_damping_b << 12.2, 0.0, 0.0, 0.0, 11.9, 0.59, 0.0, 0.59, 4.37;
  p.nonlinear = {};
  // Not given in the thesis; generous limits for the larger model.
  p.thrust_limits = {.surge_n = 10.0, .sway_n = 10.0, .yaw_nm = 10.0};
  p.length_m = 2.27;  // App. E.2.2
  p.beam_m = 0.4;     // not in the thesis: an estimate (vessel.h)
  return p;
}

VesselParameters froude_scaled(VesselParameters p, double lambda, double density_ratio) {
  if (!std::isfinite(lambda) || !(lambda >= 1.0)) {
    throw std::invalid_argument("froude_scaled: lambda must be finite and >= 1, got " +
                                std::to_string(lambda));
  }
  if (!std::isfinite(density_ratio) || !(density_ratio > 0.0)) {
    throw std::invalid_argument("froude_scaled: density_ratio must be finite and > 0, got " +
                                std::to_string(density_ratio));
  }
  if (lambda == 1.0 && density_ratio == 1.0) return p;
  const double rho = density_ratio;
  const auto f = [rho, lambda](double exponent) { return rho * std::pow(lambda, exponent); };
  // Exponents of lambda per entry of a 3x3 matrix acting on nu = [u, v, r] and giving
  // [X, Y, N]: rows force (3) or moment (4), columns velocity (+0.5, i.e. divide by it: -0.5)
  // or yaw rate (divide by lambda^-0.5: +0.5). Mass: per acceleration [m/s^2 ~ lambda^0,
  // rad/s^2 ~ lambda^-1].
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double row = i < 2 ? 3.0 : 4.0;
      p.mass_b(i, j) *= f(row + (j < 2 ? 0.0 : 1.0));
      p.linear_damping_b(i, j) *= f(row + (j < 2 ? -0.5 : 0.5));
    }
  }
  NonlinearDamping& n = p.nonlinear;
  // D_N entry (i, j) is a sum of coefficient * |u|, u^2, |v| or |r|: the coefficient scales
  // as the entry over its speed factor (|u|, |v|: lambda^0.5; u^2: lambda; |r|: lambda^-0.5).
  n.x_u *= f(2.5 - 0.5);
  n.x_uu *= f(2.5 - 1.0);
  n.y_v *= f(2.5 - 0.5);
  n.y_r *= f(2.5 + 0.5);
  n.y_v_r *= f(3.5 - 0.5);
  n.y_r_r *= f(3.5 + 0.5);
  n.n_v *= f(3.5 - 0.5);
  n.n_r *= f(3.5 + 0.5);
  n.n_v_r *= f(4.5 - 0.5);
  n.n_r_r *= f(4.5 + 0.5);
  p.thrust_limits.surge_n *= f(3.0);
  p.thrust_limits.sway_n *= f(3.0);
  p.thrust_limits.yaw_nm *= f(4.0);
  p.length_m *= lambda;
  p.beam_m *= lambda;
  std::string tag = std::to_string(lambda);
  tag.erase(tag.find_last_not_of('0') + 1);
  if (!tag.empty() && tag.back() == '.') tag.pop_back();
  p.name += "@1:" + tag;
  return p;
}

VesselParameters with_model_errors(VesselParameters p, double parameter_scale,
                                   bool linear_damping_only) {
  if (!(parameter_scale > 0.0) || !std::isfinite(parameter_scale)) {
    throw std::invalid_argument("with_model_errors: parameter_scale must be finite and > 0, got " +
                                std::to_string(parameter_scale));
  }
  p.mass_b *= parameter_scale;
  p.linear_damping_b *= parameter_scale;
  NonlinearDamping& n = p.nonlinear;
  if (linear_damping_only) {
    n = {};
  } else {
    for (double* c : {&n.x_u, &n.x_uu, &n.y_v, &n.y_r, &n.y_v_r, &n.y_r_r, &n.n_v, &n.n_r, &n.n_v_r,
                      &n.n_r_r}) {
      *c *= parameter_scale;
    }
  }
  return p;
}

VesselModel::VesselModel(VesselParameters params) : params_(std::move(params)) {
  const Eigen::Matrix3d& m = params_.mass_b;
  if (!m.allFinite() || !params_.linear_damping_b.allFinite()) {
    throw std::invalid_argument("VesselModel " + params_.name + ": non-finite parameter");
  }
  if (m(0, 1) != 0.0 || m(0, 2) != 0.0 || m(1, 0) != 0.0 || m(2, 0) != 0.0 || m(1, 2) != m(2, 1)) {
    throw std::invalid_argument("VesselModel " + params_.name +
                                ": mass_b must be symmetric with m12 = m13 = 0");
  }
  if (m(0, 0) <= 0.0 || m(1, 1) <= 0.0 || m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2) <= 0.0) {
    throw std::invalid_argument("VesselModel " + params_.name + ": mass_b not positive definite");
  }
  mass_inverse_b_ = m.inverse();
  const NonlinearDamping& n = params_.nonlinear;
  has_nonlinear_damping_ = n.x_u != 0.0 || n.x_uu != 0.0 || n.y_v != 0.0 || n.y_r != 0.0 ||
                           n.y_v_r != 0.0 || n.y_r_r != 0.0 || n.n_v != 0.0 || n.n_r != 0.0 ||
                           n.n_v_r != 0.0 || n.n_r_r != 0.0;
}

Eigen::Matrix3d VesselModel::coriolis_b(const Eigen::Vector3d& nu_b) const {
  const Eigen::Matrix3d& m = params_.mass_b;
  const double a = m(1, 1) * nu_b.y() + m(1, 2) * nu_b.z();
  const double b = m(0, 0) * nu_b.x();
  Eigen::Matrix3d c;
  c << 0.0, 0.0, -a, 0.0, 0.0, b, a, -b, 0.0;
  return c;
}

Eigen::Matrix3d VesselModel::damping_b(const Eigen::Vector3d& nu_b) const {
  Eigen::Matrix3d d = params_.linear_damping_b;
  if (has_nonlinear_damping_) {
    const NonlinearDamping& n = params_.nonlinear;
    const double au = std::abs(nu_b.x());
    const double av = std::abs(nu_b.y());
    const double ar = std::abs(nu_b.z());
    d(0, 0) += n.x_u * au + n.x_uu * nu_b.x() * nu_b.x();
    d(1, 1) += n.y_v * av + n.y_r * ar;
    d(1, 2) += n.y_v_r * av + n.y_r_r * ar;
    d(2, 1) += n.n_v * av + n.n_r * ar;
    d(2, 2) += n.n_v_r * av + n.n_r_r * ar;
  }
  return d;
}

Eigen::Vector3d VesselModel::coriolis_times_b(const Eigen::Vector3d& nu_b,
                                              const Eigen::Vector3d& v_b) const {
  const Eigen::Matrix3d& m = params_.mass_b;
  const double a = m(1, 1) * nu_b.y() + m(1, 2) * nu_b.z();
  const double b = m(0, 0) * nu_b.x();
  return {-a * v_b.z(), b * v_b.z(), a * v_b.x() - b * v_b.y()};
}

Eigen::Vector3d VesselModel::damping_times_b(const Eigen::Vector3d& nu_b,
                                             const Eigen::Vector3d& v_b) const {
  if (!has_nonlinear_damping_) return params_.linear_damping_b * v_b;
  return damping_b(nu_b) * v_b;
}

Eigen::Vector3d VesselModel::body_acceleration(const Eigen::Vector3d& nu_b,
                                               const Eigen::Vector3d& tau_b,
                                               const Eigen::Vector3d& nu_c_b) const {
  const Eigen::Vector3d nu_r = nu_b - nu_c_b;
  return mass_inverse_b_ * (tau_b - coriolis_times_b(nu_r, nu_r) - damping_times_b(nu_r, nu_r));
}

double VesselModel::kinetic_energy(const Eigen::Vector3d& nu_b) const {
  return 0.5 * nu_b.dot(params_.mass_b * nu_b);
}

VesselModel::Matrix VesselModel::inertia(const Vector& eta_n) const {
  const Eigen::Matrix3d r = rotation_nb(eta_n.z());
  return r * params_.mass_b * r.transpose();
}

VesselModel::Matrix VesselModel::coriolis(const Vector& eta_n, const Vector& eta_dot_n) const {
  const Eigen::Matrix3d r = rotation_nb(eta_n.z());
  const Eigen::Vector3d nu_b = r.transpose() * eta_dot_n;
  return r * (coriolis_b(nu_b) - params_.mass_b * skew_yaw(nu_b.z())) * r.transpose();
}

VesselModel::Matrix VesselModel::damping(const Vector& eta_n, const Vector& eta_dot_n) const {
  const Eigen::Matrix3d r = rotation_nb(eta_n.z());
  const Eigen::Vector3d nu_b = r.transpose() * eta_dot_n;
  return r * damping_b(nu_b) * r.transpose();
}

VesselModel::Vector VesselModel::gravity(const Vector& /*eta_n*/) const { return Vector::Zero(); }

VesselModel::Vector VesselModel::inertia_times(const Vector& eta_n, const Vector& v_n) const {
  const double c = std::cos(eta_n.z());
  const double s = std::sin(eta_n.z());
  return rotate_nb(c, s, params_.mass_b * rotate_bn(c, s, v_n));
}

VesselModel::Vector VesselModel::inertia_inverse_times(const Vector& eta_n,
                                                       const Vector& v_n) const {
  const double c = std::cos(eta_n.z());
  const double s = std::sin(eta_n.z());
  return rotate_nb(c, s, mass_inverse_b_ * rotate_bn(c, s, v_n));
}

VesselModel::Vector VesselModel::coriolis_damping_times(const Vector& eta_n,
                                                        const Vector& eta_dot_n,
                                                        const Vector& v_n) const {
  const double c = std::cos(eta_n.z());
  const double s = std::sin(eta_n.z());
  const Eigen::Vector3d nu_b = rotate_bn(c, s, eta_dot_n);
  const Eigen::Vector3d v_b = rotate_bn(c, s, v_n);
  // [C(nu) - M S(r) + D(nu)] v_b, with S(r) v_b = [-r v_y, r v_x, 0].
  const Eigen::Vector3d s_v(-nu_b.z() * v_b.y(), nu_b.z() * v_b.x(), 0.0);
  return rotate_nb(c, s,
                   coriolis_times_b(nu_b, v_b) - params_.mass_b * s_v + damping_times_b(nu_b, v_b));
}

VesselModel::Terms VesselModel::terms(const Vector& eta_n, const Vector& eta_dot_n) const {
  const Eigen::Matrix3d r = rotation_nb(eta_n.z());
  const Eigen::Vector3d nu_b = r.transpose() * eta_dot_n;
  const Eigen::Matrix3d& m = params_.mass_b;
  const Eigen::Matrix3d cd_b = coriolis_b(nu_b) - m * skew_yaw(nu_b.z()) + damping_b(nu_b);
  return {r * m * r.transpose(), r * mass_inverse_b_ * r.transpose(), r * cd_b * r.transpose(),
          Vector::Zero(), r.transpose()};
}

VesselModel::Vector VesselModel::actuator_from_generalized(const Vector& eta_n,
                                                           const Vector& tau_n) const {
  return rotate_bn(std::cos(eta_n.z()), std::sin(eta_n.z()), tau_n);
}

VesselModel::Vector VesselModel::generalized_from_actuator(const Vector& eta_n,
                                                           const Vector& tau_b) const {
  return rotate_nb(std::cos(eta_n.z()), std::sin(eta_n.z()), tau_b);
}

bool saturate(Eigen::Vector3d& tau_b, const ThrustLimits& limits) {
  const Eigen::Vector3d lim(limits.surge_n, limits.sway_n, limits.yaw_nm);
  bool clipped = false;
  for (int i = 0; i < 3; ++i) {
    if (tau_b[i] > lim[i]) {
      tau_b[i] = lim[i];
      clipped = true;
    } else if (tau_b[i] < -lim[i]) {
      tau_b[i] = -lim[i];
      clipped = true;
    }
  }
  return clipped;
}

}  // namespace alongside::model
