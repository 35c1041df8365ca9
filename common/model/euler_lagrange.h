#pragma once
// Generic Euler-Lagrange system in the coordinates the coordination laws use (thesis
// (2.51)-(2.52) for ships, (2.44) for manipulators in operational space):
//
//   M*(x) x_ddot + C*(x, x_dot) x_dot + D*(x, x_dot) x_dot + g(x) = tau*
//
// with the passivity property P3: M*_dot - 2 C* is skew-symmetric. Every observer and
// controller in common/control is written against this interface, so the schemes apply to
// any such system: the surface vessel (N = 3, NED frame) here, the two-link manipulator
// (N = 2, operational space) in a later issue.

#include <Eigen/Core>
#include <Eigen/LU>

namespace alongside::model {

template <int N>
class EulerLagrangeModel {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  virtual ~EulerLagrangeModel() = default;

  /// M*(x), inertia in the task coordinates.
  virtual Matrix inertia(const Vector& x) const = 0;
  /// C*(x, x_dot), Coriolis and centripetal matrix; M*_dot - 2 C* is skew-symmetric.
  virtual Matrix coriolis(const Vector& x, const Vector& x_dot) const = 0;
  /// D*(x, x_dot), damping matrix.
  virtual Matrix damping(const Vector& x, const Vector& x_dot) const = 0;
  /// g(x), gravity and restoring forces (zero for surface vessels).
  virtual Vector gravity(const Vector& x) const = 0;

  /// M*(x) v. Override with a matrix-free form where it is cheaper.
  virtual Vector inertia_times(const Vector& x, const Vector& v) const { return inertia(x) * v; }
  /// M*(x)^-1 v.
  virtual Vector inertia_inverse_times(const Vector& x, const Vector& v) const {
    return inertia(x).partialPivLu().solve(v);
  }
  /// (C*(x, x_dot) + D*(x, x_dot)) v: the velocity-dependent terms applied to v.
  virtual Vector coriolis_damping_times(const Vector& x, const Vector& x_dot,
                                        const Vector& v) const {
    return (coriolis(x, x_dot) + damping(x, x_dot)) * v;
  }
  /// Everything a control law needs at one (x, x_dot), evaluated once.
  struct Terms {
    Matrix inertia;           ///< M*(x)
    Matrix inertia_inverse;   ///< M*(x)^-1
    Matrix coriolis_damping;  ///< C*(x, x_dot) + D*(x, x_dot)
    Vector gravity;           ///< g(x)
    Matrix actuator;          ///< tau_act = actuator * tau* (ship: R^T; arm: J^T)
  };
  /// M*, M*^-1, C* + D*, g and the actuator map at (x, x_dot). Override where a closed form is
  /// cheaper.
  virtual Terms terms(const Vector& x, const Vector& x_dot) const {
    const Matrix m = inertia(x);
    Matrix actuator;
    for (int i = 0; i < N; ++i) {
      actuator.col(i) = actuator_from_generalized(x, Vector::Unit(i));
    }
    return {m, m.inverse(), coriolis(x, x_dot) + damping(x, x_dot), gravity(x), actuator};
  }

  /// Maps a generalized force tau* to actuator inputs (ship: tau_b = R^T tau*).
  virtual Vector actuator_from_generalized(const Vector& x, const Vector& tau_star) const = 0;
  /// Maps actuator inputs to the generalized force (ship: tau* = R tau_b).
  virtual Vector generalized_from_actuator(const Vector& x, const Vector& tau_act) const = 0;

  /// Forward dynamics x_ddot = M*^-1 (tau* - (C* + D*) x_dot - g).
  Vector acceleration(const Vector& x, const Vector& x_dot, const Vector& tau_star) const {
    return inertia_inverse_times(x,
                                 tau_star - coriolis_damping_times(x, x_dot, x_dot) - gravity(x));
  }
};

}  // namespace alongside::model
