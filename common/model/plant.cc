#include "common/model/plant.h"

#include <cmath>

#include "common/model/rotation.h"

namespace alongside::model {
namespace {

struct Derivative {
  Eigen::Vector3d eta_dot_n;
  Eigen::Vector3d nu_dot_b;
};

Derivative derivative(const VesselModel& model, const Eigen::Vector3d& eta_n,
                      const Eigen::Vector3d& nu_b, const Eigen::Vector3d& force_b,
                      const OceanCurrent& current, double t_s) {
  const double c = std::cos(eta_n.z());
  const double s = std::sin(eta_n.z());
  Derivative d;
  d.eta_dot_n = rotate_nb(c, s, nu_b);
  if (current.is_zero()) {
    d.nu_dot_b = model.body_acceleration(nu_b, force_b);
  } else {
    d.nu_dot_b = model.body_acceleration(nu_b, force_b, rotate_bn(c, s, current.velocity_n(t_s)));
  }
  return d;
}

}  // namespace

Eigen::Vector3d VesselState::eta_dot_n() const {
  return rotate_nb(std::cos(eta_n.z()), std::sin(eta_n.z()), nu_b);
}

VesselState step_rk4(const VesselModel& model, const VesselState& state,
                     const Eigen::Vector3d& tau_b, const Eigen::Vector3d& w_b,
                     const OceanCurrent& current, double t_s, double dt_s) {
  const Eigen::Vector3d f = tau_b + w_b;
  const double h = dt_s;
  const Derivative k1 = derivative(model, state.eta_n, state.nu_b, f, current, t_s);
  const Derivative k2 = derivative(model, state.eta_n + 0.5 * h * k1.eta_dot_n,
                                   state.nu_b + 0.5 * h * k1.nu_dot_b, f, current, t_s + 0.5 * h);
  const Derivative k3 = derivative(model, state.eta_n + 0.5 * h * k2.eta_dot_n,
                                   state.nu_b + 0.5 * h * k2.nu_dot_b, f, current, t_s + 0.5 * h);
  const Derivative k4 = derivative(model, state.eta_n + h * k3.eta_dot_n,
                                   state.nu_b + h * k3.nu_dot_b, f, current, t_s + h);
  VesselState next;
  next.eta_n = state.eta_n +
               (h / 6.0) * (k1.eta_dot_n + 2.0 * k2.eta_dot_n + 2.0 * k3.eta_dot_n + k4.eta_dot_n);
  next.nu_b =
      state.nu_b + (h / 6.0) * (k1.nu_dot_b + 2.0 * k2.nu_dot_b + 2.0 * k3.nu_dot_b + k4.nu_dot_b);
  return next;
}

Eigen::Vector3d eta_ddot_n(const VesselModel& model, const VesselState& state,
                           const Eigen::Vector3d& tau_b, const Eigen::Vector3d& w_b,
                           const OceanCurrent& current, double t_s) {
  const Derivative d = derivative(model, state.eta_n, state.nu_b, tau_b + w_b, current, t_s);
  const double c = std::cos(state.eta_n.z());
  const double s = std::sin(state.eta_n.z());
  const Eigen::Vector3d s_nu(-state.nu_b.z() * state.nu_b.y(), state.nu_b.z() * state.nu_b.x(),
                             0.0);
  return rotate_nb(c, s, d.nu_dot_b + s_nu);
}

}  // namespace alongside::model
