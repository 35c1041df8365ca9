#pragma once
// Two-link planar manipulator with geared motors at the joints (thesis Sec. 2.2.3 and the
// Sec. 4.4.4 example: the two-link arm of Sciavicco and Siciliano (1996), whose Sec. 6.7 the
// thesis takes the parameters from; coordination.md sec. 7).
//
// Frames and units: the base frame has its origin on joint 1's axis, x and y in the plane of
// motion (horizontal, so gravity does no work: g = 0). Joint angles q = [q1, q2] (rad), q1 of
// link 1 from the base x axis, q2 of link 2 relative to link 1, both counter-clockwise. End
// effector position x = [x, y] (m) in the base frame. Joint torques tau_q (N m), task forces
// tau* (N).
//
// Joint space (2.40), (2.45) with viscous friction only:
//   B(q) q_ddot + C(q, q_dot) q_dot + F_v q_dot + g(q) = tau_q,   g = 0,
//   b11 = I_l1 + m_l1 l1^2 + k_r1^2 I_m1 + I_l2 + m_l2 (a1^2 + l2^2 + 2 a1 l2 c2) + I_m2
//         + m_m2 a1^2
//   b12 = b21 = I_l2 + m_l2 (l2^2 + a1 l2 c2) + k_r2 I_m2
//   b22 = I_l2 + m_l2 l2^2 + k_r2^2 I_m2
//   C from the Christoffel symbols, h = -m_l2 a1 l2 s2:
//   C = [[h q2_dot, h (q1_dot + q2_dot)], [-h q1_dot, 0]],  so B_dot - 2 C is skew-symmetric.
//   (Motor 2 sits at the elbow on link 1: its mass m_m2 at distance a1 and its rotor inertia
//   enter b11; its rotor spins at q1_dot + k_r2 q2_dot, giving k_r2 I_m2 in b12. Motor 1 sits on
//   the base axis, so m_m1 does not appear. Both links have the same m_l, I_l; both motors the
//   same m_m, I_m, k_r.)
//
// Kinematics (2.41)-(2.42):
//   f(q) = [a1 c1 + a2 c12, a1 s1 + a2 s12],   x_dot = J(q) q_dot,
//   J(q) = [[-a1 s1 - a2 s12, -a2 s12], [a1 c1 + a2 c12, a2 c12]],   det J = a1 a2 s2,
//   x_ddot = J q_ddot + J_dot(q, q_dot) q_dot.
//   Singular at s2 = 0 (arm stretched or folded).
//
// Operational space (2.43)-(2.44), valid only away from singularities:
//   M*(x) = J^-T B J^-1,   C*(x, x_dot) = J^-T (C - B J^-1 J_dot) J^-1,
//   D*(x, x_dot) = J^-T F_v J^-1,   g*(x) = J^-T g = 0,   tau* = J^-T tau_q (tau_q = J^T tau*),
//   with q = f^-1(x) on the model's elbow branch and q_dot = J^-1 x_dot. M*_dot - 2 C* is then
//   skew-symmetric (P3) because B_dot - 2 C is.
//
// Since f is not one-to-one, the operational-space functions (the EulerLagrangeModel overrides
// taking x) recover q by inverse kinematics on the branch fixed at construction (elbow
// down/up), in every call. Use the *_at_joint_state functions where q is measured.

#include <Eigen/Core>
#include <string>

#include "common/model/euler_lagrange.h"

namespace alongside::model {

/// Parameters of a two-link planar arm; both links and both motors are equal except for the
/// link lengths.
struct TwoLinkArmParameters {
  std::string name;
  double a1_m, a2_m;                    ///< link lengths (joint axis to joint axis / end effector)
  double l1_m, l2_m;                    ///< joint axis to link centre of mass
  double link_mass_kg;                  ///< m_l1 = m_l2
  double link_inertia_kg_m2;            ///< I_l1 = I_l2, about the link's centre of mass
  double gear_ratio;                    ///< k_r1 = k_r2 (motor angle / joint angle)
  double motor_mass_kg;                 ///< m_m1 = m_m2
  double motor_inertia_kg_m2;           ///< I_m1 = I_m2, rotor about its own axis
  double viscous_friction_n_m_s = 0.0;  ///< joint viscous friction F_v, diagonal, N m s/rad
};

/// The thesis's leader arm (Sec. 4.4.4): a1 = a2 = 1 m, l1 = l2 = 0.5 m, m_l = 50 kg,
/// I_l = 10 kg m^2, k_r = 100, m_m = 5 kg, I_m = 0.01 kg m^2, F_v = 0.
///
/// I_m: the OCR of Sec. 4.4.4 reads 0.001 kg m^2 but coordination.md sec. 7 (authoritative)
/// and Sciavicco-Siciliano give 0.01 kg m^2, used here (k_r^2 I_m = 100 kg m^2 per joint).
/// F_v: the thesis lists a motor-side viscous friction F_m = 0.001 N m s/rad (k_r^2 F_m = 10
/// N m s/rad at the joint) for its voltage-driven actuators; this torque-driven model leaves it
/// out (F_v = 0) so the thesis arm is lossless; set viscous_friction_n_m_s to add it.
TwoLinkArmParameters thesis_leader_arm();
/// The thesis's follower arm: "equal to the leader parameters, apart from a1 = a2 = 1.2 m"
/// (Sec. 4.4.4), so l1 = l2 stay 0.5 m.
TwoLinkArmParameters thesis_follower_arm();

/// Inverse-kinematics branch, by the sign of the elbow angle: kDown: q2 in [0, pi]
/// (s2 >= 0); kUp: q2 in [-pi, 0] (s2 <= 0). (Spong's naming; the two meet at singularities.)
enum class Elbow { kDown, kUp };

/// Joint-space state of an arm: q (rad), q_dot (rad/s).
struct ArmState {
  Eigen::Vector2d q_rad = Eigen::Vector2d::Zero();
  Eigen::Vector2d q_dot_rad_s = Eigen::Vector2d::Zero();
};

class TwoLinkArmModel final : public EulerLagrangeModel<2> {
 public:
  /// @param elbow inverse-kinematics branch used by the operational-space functions.
  /// @param singularity_threshold_m2 |det J| below which J counts as singular (m^2): a
  ///        numerical guard; J^-1 and M* grow like 1/det J and 1/det J^2 near it.
  /// @throws std::invalid_argument for non-physical parameters.
  explicit TwoLinkArmModel(TwoLinkArmParameters params, Elbow elbow = Elbow::kDown,
                           double singularity_threshold_m2 = 1e-3);

  const TwoLinkArmParameters& parameters() const { return params_; }
  Elbow elbow() const { return elbow_; }
  double singularity_threshold_m2() const { return singularity_threshold_m2_; }

  // --- Kinematics (2.41)-(2.42) ---
  /// f(q): end-effector position in the base frame, m.
  Eigen::Vector2d forward_kinematics(const Eigen::Vector2d& q_rad) const;
  /// J(q) = df/dq, m/rad.
  Eigen::Matrix2d jacobian(const Eigen::Vector2d& q_rad) const;
  /// J_dot(q, q_dot), m/rad per s.
  Eigen::Matrix2d jacobian_rate(const Eigen::Vector2d& q_rad,
                                const Eigen::Vector2d& q_dot_rad_s) const;
  /// q = f^-1(x) on the given branch, q1 in [-pi, pi), q2 in [-pi, pi].
  /// @throws std::domain_error naming x if it is out of reach (|x| outside
  ///         [|a1 - a2|, a1 + a2], up to rounding) or not finite. Does not check singularity.
  Eigen::Vector2d inverse_kinematics(const Eigen::Vector2d& x_m, Elbow elbow) const;
  /// q = f^-1(x) on the model's branch.
  Eigen::Vector2d inverse_kinematics(const Eigen::Vector2d& x_m) const {
    return inverse_kinematics(x_m, elbow_);
  }
  /// det J(q) = a1 a2 sin q2, m^2.
  double jacobian_determinant(const Eigen::Vector2d& q_rad) const;
  /// @throws std::domain_error naming q if |det J(q)| < singularity_threshold_m2.
  void check_nonsingular(const Eigen::Vector2d& q_rad) const;

  // --- Joint space (2.40), (2.45) ---
  /// B(q), kg m^2.
  Eigen::Matrix2d joint_inertia(const Eigen::Vector2d& q_rad) const;
  /// C(q, q_dot) from the Christoffel symbols, kg m^2/s.
  Eigen::Matrix2d joint_coriolis(const Eigen::Vector2d& q_rad,
                                 const Eigen::Vector2d& q_dot_rad_s) const;
  /// F_v, N m s/rad.
  Eigen::Matrix2d joint_damping() const;
  /// g(q) = 0 (horizontal plane), N m.
  Eigen::Vector2d joint_gravity(const Eigen::Vector2d& q_rad) const;
  /// q_ddot = B^-1 (tau_q - C q_dot - F_v q_dot - g), rad/s^2.
  Eigen::Vector2d joint_acceleration(const Eigen::Vector2d& q_rad,
                                     const Eigen::Vector2d& q_dot_rad_s,
                                     const Eigen::Vector2d& tau_q_nm) const;
  /// 1/2 q_dot^T B(q) q_dot, J.
  double kinetic_energy(const Eigen::Vector2d& q_rad, const Eigen::Vector2d& q_dot_rad_s) const;

  // --- Operational space (2.43)-(2.44), at a known joint state (no inverse kinematics) ---
  /// M*, M*^-1, C* + D*, g* at the task state of (q, q_dot).
  /// @throws std::domain_error naming q near a singularity.
  Terms terms_at_joint_state(const Eigen::Vector2d& q_rad,
                             const Eigen::Vector2d& q_dot_rad_s) const;

  // --- Operational space (2.43)-(2.44), EulerLagrangeModel<2>; x in m, x_dot in m/s ---
  // Each call runs inverse kinematics on the model's branch, and throws std::domain_error if x
  // is out of reach or the arm is singular there.
  Matrix inertia(const Vector& x_m) const override;
  Matrix coriolis(const Vector& x_m, const Vector& x_dot_m_s) const override;
  Matrix damping(const Vector& x_m, const Vector& x_dot_m_s) const override;
  Vector gravity(const Vector& x_m) const override;
  Vector inertia_times(const Vector& x_m, const Vector& v) const override;
  Vector inertia_inverse_times(const Vector& x_m, const Vector& v) const override;
  Vector coriolis_damping_times(const Vector& x_m, const Vector& x_dot_m_s,
                                const Vector& v) const override;
  /// One inverse kinematics and one J per call.
  Terms terms(const Vector& x_m, const Vector& x_dot_m_s) const override;
  /// tau_q = J^T tau* (N m from N).
  Vector actuator_from_generalized(const Vector& x_m, const Vector& tau_star_n) const override;
  /// tau* = J^-T tau_q (N from N m).
  Vector generalized_from_actuator(const Vector& x_m, const Vector& tau_q_nm) const override;

 private:
  // q, J and J^-1 at one configuration, checked for singularity.
  struct Configuration {
    Eigen::Vector2d q;
    Eigen::Matrix2d j;
    Eigen::Matrix2d j_inv;
  };
  Configuration configuration_at_joint(const Eigen::Vector2d& q_rad) const;
  Configuration configuration_at_task(const Eigen::Vector2d& x_m) const;
  Terms terms_at(const Configuration& c, const Eigen::Vector2d& q_dot_rad_s) const;

  TwoLinkArmParameters params_;
  Elbow elbow_;
  double singularity_threshold_m2_;
  // Constant parts of B(q): b11 = b11_0 + 2 beta c2, b12 = b12_0 + beta c2, b22.
  double b11_0_, b12_0_, b22_, beta_;
};

// --- Joint-space plant ---

/// One classic RK4 step of the joint-space dynamics of length dt_s, torque tau_q (N m) held
/// over the step (zero-order hold).
ArmState step_rk4(const TwoLinkArmModel& model, const ArmState& state,
                  const Eigen::Vector2d& tau_q_nm, double dt_s);

/// End-effector position x = f(q), m.
Eigen::Vector2d end_effector_position_m(const TwoLinkArmModel& model, const ArmState& state);
/// End-effector velocity x_dot = J(q) q_dot, m/s.
Eigen::Vector2d end_effector_velocity_m_s(const TwoLinkArmModel& model, const ArmState& state);
/// End-effector acceleration x_ddot = J q_ddot + J_dot q_dot under tau_q, m/s^2.
Eigen::Vector2d end_effector_acceleration_m_s2(const TwoLinkArmModel& model, const ArmState& state,
                                               const Eigen::Vector2d& tau_q_nm);
/// The joint state with end effector at x (model's elbow branch) moving at x_dot:
/// q = f^-1(x), q_dot = J^-1 x_dot. For initialisation.
/// @throws std::domain_error if x is out of reach or singular.
ArmState arm_state_from_task(const TwoLinkArmModel& model, const Eigen::Vector2d& x_m,
                             const Eigen::Vector2d& x_dot_m_s = Eigen::Vector2d::Zero());

}  // namespace alongside::model
