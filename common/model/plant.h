#pragma once
// Vessel plant: kinematics (2.49) and kinetics (2.48) integrated together with classic RK4 at
// a fixed step, thrust and force bias held constant over the step (zero-order hold).
//   eta_dot_n = R(psi) nu_b
//   M nu_dot_b = tau_b + w_b - C(nu_r) nu_r - D(nu_r) nu_r,   nu_r = nu_b - R(psi)^T v_c_n(t)
// The ocean current v_c_n (5.6) enters through the relative velocity nu_r only.

#include <Eigen/Core>

#include "common/model/disturbances.h"
#include "common/model/vessel.h"

namespace alongside::model {

/// True state of one vessel: NED pose (m, m, rad; heading continuous) and body velocity
/// (m/s, m/s, rad/s).
struct VesselState {
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d nu_b = Eigen::Vector3d::Zero();

  /// NED velocity x_dot_n = R(psi) nu_b.
  Eigen::Vector3d eta_dot_n() const;
};

/// One RK4 step of length dt_s from t_s.
/// @param tau_b thrust held over the step, body frame (N, N, N m).
/// @param w_b force bias held over the step, body frame (N, N, N m).
/// @param current ocean current, evaluated at each RK4 stage time.
VesselState step_rk4(const VesselModel& model, const VesselState& state,
                     const Eigen::Vector3d& tau_b, const Eigen::Vector3d& w_b,
                     const OceanCurrent& current, double t_s, double dt_s);

/// NED acceleration x_ddot_n = R (nu_dot + S(r) nu) of the plant, for reference signals.
Eigen::Vector3d eta_ddot_n(const VesselModel& model, const VesselState& state,
                           const Eigen::Vector3d& tau_b, const Eigen::Vector3d& w_b,
                           const OceanCurrent& current, double t_s);

}  // namespace alongside::model
