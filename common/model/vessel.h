#pragma once
// 3-DOF surface vessel (thesis Sec. 2.2, App. E).
//
// Body frame (2.48):  M nu_dot + C(nu) nu + D(nu) nu = tau_b
//   M = [[m11, 0, 0], [0, m22, m23], [0, m23, m33]]
//   C(nu) = [[0, 0, -(m22 v + m23 r)], [0, 0, m11 u], [m22 v + m23 r, -m11 u, 0]]
//   D(nu) = D_L + D_N(nu)
// NED frame (2.51)-(2.52), x = eta_n = [N, E, psi], x_dot = R(psi) nu_b:
//   M*(x) = R M R^T,  C*(x, x_dot) = R [C(nu) - M S(r)] R^T,  D*(x, x_dot) = R D(nu) R^T,
//   tau* = R tau_b,  g = 0.
// Units: N, E in m; psi in rad; u, v in m/s; r in rad/s; tau_X, tau_Y in N; tau_N in N m.

#include <Eigen/Core>
#include <string>

#include "common/model/euler_lagrange.h"

namespace alongside::model {

/// Nonlinear damping coefficients of D_N(nu) (App. E.3.1):
///   d11 = x_u |u| + x_uu u^2
///   d22 = y_v |v| + y_r |r|,   d23 = y_v_r |v| + y_r_r |r|
///   d32 = n_v |v| + n_r |r|,   d33 = n_v_r |v| + n_r_r |r|
struct NonlinearDamping {
  double x_u = 0.0, x_uu = 0.0;
  double y_v = 0.0, y_r = 0.0, y_v_r = 0.0, y_r_r = 0.0;
  double n_v = 0.0, n_r = 0.0, n_v_r = 0.0, n_r_r = 0.0;
};

/// Body-frame thrust limits |tau_X| <= surge_n, |tau_Y| <= sway_n, |tau_N| <= yaw_nm.
struct ThrustLimits {
  double surge_n = 2.0;
  double sway_n = 1.5;
  double yaw_nm = 1.5;
};

/// Parameters of a 3-DOF vessel model.
struct VesselParameters {
  std::string name;
  /// Rigid-body plus added mass, body frame (kg, kg m, kg m^2). Symmetric, m12 = m13 = 0.
  Eigen::Matrix3d mass_b;
  /// Linear damping D_L, body frame.
  Eigen::Matrix3d linear_damping_b;
  NonlinearDamping nonlinear;
  /// Actuator limits of the real ship.
  ThrustLimits thrust_limits;
  /// Hull size of the model, m (the console draws the ships to scale). Length overall: thesis
  /// App. E.2.1 / E.2.2 (Cybership II "length 1.3 m", given as 1.255 m in the spec's
  /// transcription, coordination.md sec. 1; Cybership III "overall length 2.27 m"). The thesis
  /// gives no beam: Cybership II's 0.29 m is its published main particular (used in
  /// docs/fault_harness.md), Cybership III's 0.4 m an estimate (L/B ~ 5.7, as Cybership II's).
  double length_m = 0.0;
  double beam_m = 0.0;
};

/// Cybership II, 1:70 supply-vessel model (App. E.3.1): 1.255 m, 23.8 kg.
VesselParameters cybership_ii();
/// Cybership III, 1:30 main-ship model (App. E.3.2): 2.27 m, ~75 kg, linear damping only.
VesselParameters cybership_iii();

/// Froude's law of similitude (model-basin practice): a model of length scale 1 : lambda
/// scaled to full scale at the same Froude number Fn = U / sqrt(g L) (same g), with the
/// water's density multiplied by rho = density_ratio (1 for the same water; 1025 / 1000 for a
/// fresh-water basin model as a sea-going ship). Base scales: length lambda, time sqrt(lambda),
/// mass rho lambda^3. Every quantity then scales by its dimensions:
///
///   quantity                                   dimension      factor
///   length_m, beam_m, positions N, E           m              lambda
///   time, 1 / frequency                        s              lambda^0.5
///   u, v (velocity)                            m/s            lambda^0.5
///   r (yaw rate)                               rad/s          lambda^-0.5
///   m11, m22 (mass)                            kg             rho lambda^3
///   m23 = m32                                  kg m           rho lambda^4
///   m33 (inertia)                              kg m^2         rho lambda^5
///   D_L d11, d22 (force / velocity)            kg/s           rho lambda^2.5
///   D_L d23 (force / yaw rate), d32 (moment / velocity)  kg m/s  rho lambda^3.5
///   D_L d33 (moment / yaw rate)                kg m^2/s       rho lambda^4.5
///   x_u, y_v (d11, d22 per |u|, |v|)           kg/m           rho lambda^2
///   x_uu (d11 per u^2)                         kg s/m^2       rho lambda^1.5
///   y_r (d22 per |r|), y_v_r, n_v (d23, d32 per |v|)  kg, kg   rho lambda^3
///   y_r_r, n_r (d23, d32 per |r|), n_v_r (d33 per |v|)  kg m   rho lambda^4
///   n_r_r (d33 per |r|)                        kg m^2         rho lambda^5
///   thrust limits surge_n, sway_n (force)      N              rho lambda^3
///   thrust limit yaw_nm (moment)               N m            rho lambda^4
///
/// Similarity (asserted by FroudeScaling.FullScaleRunIsTheModelRunScaled): under the forces
/// tau_fs(t_fs) = rho lambda^3 [X, Y] / rho lambda^4 N of tau(t_fs / sqrt(lambda)) the scaled
/// ship's state is eta_fs(t_fs) = [lambda N, lambda E, psi](t_fs / sqrt(lambda)),
/// nu_fs = [sqrt(lambda) u, sqrt(lambda) v, r / sqrt(lambda)]. lambda 1 and rho 1 return p
/// unchanged. The name gets "@1:<lambda>" appended.
/// @throws std::invalid_argument naming the argument unless lambda >= 1 and density_ratio > 0,
///         both finite.
VesselParameters froude_scaled(VesselParameters p, double lambda, double density_ratio = 1.0);

/// Sea water over the fresh water of a model basin, 1025 / 1000 (kg/m^3 over kg/m^3).
inline constexpr double kSeaOverFreshWaterDensity = 1025.0 / 1000.0;

/// Control-model errors (Sec. 5.3, (E.1)-(E.3)): every parameter of M, D_L and D_N scaled by
/// `parameter_scale`; `linear_damping_only` drops D_N.
VesselParameters with_model_errors(VesselParameters p, double parameter_scale,
                                   bool linear_damping_only);

/// Body-frame model of one vessel, and its NED-frame Euler-Lagrange form.
class VesselModel final : public EulerLagrangeModel<3> {
 public:
  explicit VesselModel(VesselParameters params);

  const VesselParameters& parameters() const { return params_; }

  // --- Body frame (2.48) ---
  /// C(nu) built from M (skew-symmetric).
  Eigen::Matrix3d coriolis_b(const Eigen::Vector3d& nu_b) const;
  /// D(nu) = D_L + D_N(nu).
  Eigen::Matrix3d damping_b(const Eigen::Vector3d& nu_b) const;
  /// nu_dot = M^-1 (tau_b + w_b - C(nu_r) nu_r - D(nu_r) nu_r), with nu_r = nu_b - nu_c_b the
  /// velocity relative to the water (nu_c_b: current in body axes; zero for still water).
  Eigen::Vector3d body_acceleration(const Eigen::Vector3d& nu_b, const Eigen::Vector3d& tau_b,
                                    const Eigen::Vector3d& nu_c_b = Eigen::Vector3d::Zero()) const;
  /// Kinetic energy 1/2 nu^T M nu, J.
  double kinetic_energy(const Eigen::Vector3d& nu_b) const;

  // --- NED frame (2.51)-(2.52) ---
  Matrix inertia(const Vector& eta_n) const override;
  Matrix coriolis(const Vector& eta_n, const Vector& eta_dot_n) const override;
  Matrix damping(const Vector& eta_n, const Vector& eta_dot_n) const override;
  Vector gravity(const Vector& eta_n) const override;
  Vector inertia_times(const Vector& eta_n, const Vector& v_n) const override;
  Vector inertia_inverse_times(const Vector& eta_n, const Vector& v_n) const override;
  Vector coriolis_damping_times(const Vector& eta_n, const Vector& eta_dot_n,
                                const Vector& v_n) const override;
  Terms terms(const Vector& eta_n, const Vector& eta_dot_n) const override;
  Vector actuator_from_generalized(const Vector& eta_n, const Vector& tau_n) const override;
  Vector generalized_from_actuator(const Vector& eta_n, const Vector& tau_b) const override;

 private:
  Eigen::Vector3d damping_times_b(const Eigen::Vector3d& nu_b, const Eigen::Vector3d& v_b) const;
  Eigen::Vector3d coriolis_times_b(const Eigen::Vector3d& nu_b, const Eigen::Vector3d& v_b) const;

  VesselParameters params_;
  Eigen::Matrix3d mass_inverse_b_;
  bool has_nonlinear_damping_;
};

/// Saturates body-frame thrust per axis. @return true if any axis was clipped.
bool saturate(Eigen::Vector3d& tau_b, const ThrustLimits& limits);

}  // namespace alongside::model
