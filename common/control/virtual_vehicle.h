#pragma once
// Virtual-vehicle coordination (thesis Ch. 4; coordination.md sec. 5). A kinematic estimator
// of the leader, the virtual vehicle x_v, is driven towards the reference x_r; the follower
// tracks x_v with a model-based law. Vectors are in the task coordinates of the
// Euler-Lagrange model (NED for ships, operational space for manipulators); gains are
// symmetric positive definite N x N matrices (A, B positive diagonal).
//
// Virtual vehicle (Sec. 4.1), state (x_v, z):
//   e_v = x_v - x_r,   z_dot = e_v
//   x_dot_v = -L1 e_v - L2 z                                              (4.6)
//   x_ddot_v' = (L1^2 - L2) e_v + L1 L2 z  (available acceleration; the unknown remainder
//               L1 x_dot_r is the perturbation)                           (4.16)/(4.37)
//   option beyond the thesis (acceleration feedforward): use x_dot_v as the estimate of
//   x_dot_r, x_ddot_v = x_ddot_v' + L1 x_dot_v = -L2 e_v (removes the structural lag
//   K_p^-1 M* L1 x_dot_r; coordination.md 8b).
//
// State-feedback follower (Sec. 4.2):
//   e = x - x_v,  e_dot = x_dot - x_dot_v,  s = e_dot + Lambda e
//   y_dot_v = x_dot_v - Lambda e,  y_ddot_v' = x_ddot_v' - Lambda e_dot     (4.18)-(4.21)
//   tau* = M* y_ddot_v' + C*(x,x_dot) y_dot_v + D*(x,x_dot) y_dot_v + g - Kd s - Kp e   (4.24)
//
// Output-feedback follower (Sec. 4.3; no follower velocity):
//   e = x - x_v;  x_c_dot = -A (x_c + B e),  theta = x_c + B e  (filtered e_dot) (4.44)-(4.45)
//   tau* = M* x_ddot_v' + C*(x,x_dot_v) x_dot_v + D*(x,x_dot_v) x_dot_v + g
//          - Kd theta - Kp e                                                       (4.40)
//   (d* = D*(x, x_dot_v) x_dot_v with the control model's full damping.)
//
// Discrete time: as for the observer-controller, the law is integrated over the coming step
// by RK4 jointly with a causal prediction of the measurements, and the held actuator command
// is the RK4-weighted mean of the stage commands. Predictions: the reference moves at the
// virtual vehicle's velocity at the step start; the follower (state feedback) by the control
// model under the stage command, (output feedback) at x_dot_v + theta. With no leader report
// the reference is the prediction carried over from the previous step (innovation zero).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/control/coordination_law.h"
#include "common/control/measurement_front_end.h"
#include "common/control/rk4_averaged.h"
#include "common/model/euler_lagrange.h"

namespace alongside::control {

template <int N>
struct VirtualVehicleGains {
  using Matrix = Eigen::Matrix<double, N, N>;
  Matrix kp = Matrix::Identity();
  Matrix kd = Matrix::Identity();
  Matrix l1 = Matrix::Identity();
  Matrix l2 = Matrix::Identity();
  Matrix lambda = Matrix::Identity();  ///< state feedback only
  Matrix a = Matrix::Identity();       ///< output-feedback filter (4.44), positive diagonal
  Matrix b = Matrix::Identity();       ///< output-feedback filter (4.44), positive diagonal
};

enum class VirtualVehicleFeedback { kState, kOutput };

/// @throws std::invalid_argument naming the gain that breaks the law's conditions.
template <int N>
void check_gains(const VirtualVehicleGains<N>& g, VirtualVehicleFeedback feedback) {
  const auto spd = [](const auto& k, const char* name) {
    if (!k.allFinite() || !k.isApprox(k.transpose(), 1e-12) ||
        Eigen::LLT<Eigen::Matrix<double, N, N>>(k).info() != Eigen::Success) {
      throw std::invalid_argument(std::string("virtual vehicle: gain ") + name +
                                  " must be symmetric positive definite");
    }
  };
  const auto positive_diagonal = [](const auto& k, const char* name) {
    const bool diagonal = (k - Eigen::Matrix<double, N, N>(k.diagonal().asDiagonal())).isZero(0.0);
    if (!k.allFinite() || !diagonal || !(k.diagonal().array() > 0.0).all()) {
      throw std::invalid_argument(std::string("virtual vehicle: filter gain ") + name +
                                  " must be diagonal with positive entries (4.44)");
    }
  };
  spd(g.kp, "kp");
  spd(g.kd, "kd");
  spd(g.l1, "l1");
  spd(g.l2, "l2");
  if (feedback == VirtualVehicleFeedback::kState) {
    spd(g.lambda, "lambda");
  } else {
    positive_diagonal(g.a, "a");
    positive_diagonal(g.b, "b");
  }
}

/// The virtual-vehicle estimator and follower law on any Euler-Lagrange system, working on
/// the reference x_r directly (the vessel classes below add heading unwrapping and the
/// reference vehicle).
template <int N>
class VirtualVehicleCore {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  struct Output {
    Vector tau_act = Vector::Zero();         ///< actuator command to hold over the step
    Vector x_v = Vector::Zero();             ///< virtual vehicle at the step start
    Vector x_dot_v = Vector::Zero();         ///< its velocity: the leader-velocity estimate
    Vector x_ddot_v = Vector::Zero();        ///< the acceleration fed forward
    Vector x_r = Vector::Zero();             ///< reference used (measured or predicted)
    Vector s = Vector::Zero();               ///< s (state feedback) or theta (output feedback)
    Vector x_dot_follower = Vector::Zero();  ///< measured, or x_dot_v + theta
  };

  /// @param initial_x_v x_v(0); the integral state z and the filter start at zero.
  VirtualVehicleCore(std::shared_ptr<const model::EulerLagrangeModel<N>> control_model,
                     const VirtualVehicleGains<N>& gains, VirtualVehicleFeedback feedback,
                     bool acceleration_feedforward, const Vector& initial_x_v,
                     Discretization discretization = Discretization::kRk4Averaged)
      : model_(std::move(control_model)),
        g_(gains),
        feedback_(feedback),
        feedforward_(acceleration_feedforward),
        discretization_(discretization),
        x_v_(initial_x_v) {
    if (!model_) throw std::invalid_argument("virtual vehicle: null control model");
    check_gains(g_, feedback_);
    l1_sq_minus_l2_ = g_.l1 * g_.l1 - g_.l2;
    l1_l2_ = g_.l1 * g_.l2;
  }

  /// One control step. @param x_r measured reference, or nullopt to predict.
  /// @param x_dot follower velocity (required for state feedback).
  Output step(const std::optional<Vector>& x_r, const Vector& x, const std::optional<Vector>& x_dot,
              double dt_s) {
    if (feedback_ == VirtualVehicleFeedback::kState && !x_dot) {
      throw std::invalid_argument("virtual vehicle (state feedback): follower velocity missing");
    }
    const Vector r0 = x_r ? *x_r : predicted_x_r_;
    const Vector e_v0 = x_v_ - r0;
    const Vector v_ref = -g_.l1 * e_v0 - g_.l2 * z_;  // x_dot_v at the step start
    const bool predict = discretization_ == Discretization::kRk4Averaged;
    const auto& m = *model_;

    using Z = Eigen::Matrix<double, 5 * N, 1>;
    struct Stage {
      Vector tau, x_dot_v, x_ddot_v, s, x_dot_f;
    };
    const auto law = [&](const Z& z) -> std::pair<Z, Stage> {
      const Vector r = z.template segment<N>(0), xv = z.template segment<N>(N);
      const Vector zi = z.template segment<N>(2 * N), xf = z.template segment<N>(3 * N);
      const Vector w = z.template segment<N>(4 * N);  // x_dot (state) or x_c (output)
      Stage o;
      const Vector e_v = xv - r;
      o.x_dot_v = -g_.l1 * e_v - g_.l2 * zi;                                    // (4.6)
      o.x_ddot_v = feedforward_ ? Vector(-g_.l2 * e_v)                          // option, sec. 8b
                                : Vector(l1_sq_minus_l2_ * e_v + l1_l2_ * zi);  // (4.16)
      const Vector e = xf - xv;
      Z dz = Z::Zero();
      Vector tau_n;
      Matrix actuator;
      if (feedback_ == VirtualVehicleFeedback::kState) {
        const Vector& xd = w;
        const auto t = m.terms(xf, xd);
        actuator = t.actuator;
        const Vector e_dot = xd - o.x_dot_v;
        o.s = e_dot + g_.lambda * e;
        const Vector y_dot = o.x_dot_v - g_.lambda * e;        // (4.18)
        const Vector y_ddot = o.x_ddot_v - g_.lambda * e_dot;  // (4.21)
        tau_n = t.inertia * y_ddot + t.coriolis_damping * y_dot + t.gravity - g_.kd * o.s -
                g_.kp * e;  // (4.24)
        o.x_dot_f = xd;
        if (predict) {
          dz.template segment<N>(3 * N) = xd;
          dz.template segment<N>(4 * N) =
              t.inertia_inverse * (tau_n - t.coriolis_damping * xd - t.gravity);
        }
      } else {
        const Vector& xc = w;
        const auto t = m.terms(xf, o.x_dot_v);
        actuator = t.actuator;
        o.s = xc + g_.b * e;  // theta (4.44)
        tau_n = t.inertia * o.x_ddot_v + t.coriolis_damping * o.x_dot_v + t.gravity - g_.kd * o.s -
                g_.kp * e;  // (4.40)
        o.x_dot_f = o.x_dot_v + o.s;
        dz.template segment<N>(4 * N) = -g_.a * o.s;  // (4.45)
        if (predict) dz.template segment<N>(3 * N) = o.x_dot_f;
      }
      o.tau = actuator * tau_n;
      if (predict) dz.template segment<N>(0) = v_ref;
      dz.template segment<N>(N) = o.x_dot_v;
      dz.template segment<N>(2 * N) = e_v;
      return {dz, o};
    };

    Z z0;
    z0 << r0, x_v_, z_, x, (feedback_ == VirtualVehicleFeedback::kState ? *x_dot : x_c_);
    const auto res = rk4_averaged<5 * N>(z0, dt_s, law);

    Output out;
    out.tau_act = predict ? res.mean_tau : res.first.tau;
    out.x_v = x_v_;
    out.x_dot_v = res.first.x_dot_v;
    out.x_ddot_v = res.first.x_ddot_v;
    out.x_r = r0;
    out.s = res.first.s;
    out.x_dot_follower = res.first.x_dot_f;

    predicted_x_r_ = r0 + dt_s * v_ref;
    x_v_ = res.z.template segment<N>(N);
    z_ = res.z.template segment<N>(2 * N);
    if (feedback_ == VirtualVehicleFeedback::kOutput) x_c_ = res.z.template segment<N>(4 * N);
    return out;
  }

  const Vector& x_v() const { return x_v_; }
  const Vector& z() const { return z_; }
  /// Moves the virtual vehicle (used to start it a whole turn away from a compass angle).
  void set_x_v(const Vector& x_v) { x_v_ = x_v; }
  /// Sets the integral state so that the virtual vehicle moves at x_dot_v while it is on the
  /// reference (e_v = 0): z = -L2^-1 x_dot_v by (4.6); its steady state on a reference moving
  /// at x_dot_v.
  void set_velocity_on_reference(const Vector& x_dot_v) { z_ = -g_.l2.ldlt().solve(x_dot_v); }

 private:
  std::shared_ptr<const model::EulerLagrangeModel<N>> model_;
  VirtualVehicleGains<N> g_;
  VirtualVehicleFeedback feedback_;
  bool feedforward_;
  Discretization discretization_;
  Matrix l1_sq_minus_l2_, l1_l2_;
  Vector x_v_;
  Vector z_ = Vector::Zero();
  Vector x_c_ = Vector::Zero();
  Vector predicted_x_r_ = Vector::Zero();
};

/// Virtual-vehicle scheme for a surface vessel (N = 3, NED), state or output feedback.
class VirtualVehicle final : public CoordinationLaw {
 public:
  /// @param initial_x_v_n virtual vehicle start x_v(0) (its heading is moved by whole turns
  ///        next to the first follower heading).
  VirtualVehicle(std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
                 const VirtualVehicleGains<3>& gains, VirtualVehicleFeedback feedback,
                 bool acceleration_feedforward, const ReferenceOffset& offset,
                 const Eigen::Vector3d& initial_x_v_n,
                 Discretization discretization = Discretization::kRk4Averaged);

  CoordinationCommand step(const CoordinationMeasurements& m, double dt_s) override;
  MeasurementFrontEnd& front_end() override { return front_end_; }
  std::string_view scheme() const override { return "virtual_vehicle"; }
  std::string_view feedback() const override {
    return feedback_ == VirtualVehicleFeedback::kState ? "state" : "output";
  }

 protected:
  /// Restart from the measurements: at the next step with a leader report the virtual vehicle
  /// is put at the measured follower pose, x_v = x (= the shaped reference x_r + eps at the
  /// start of the re-entry glide), moving with the reported reference velocity
  /// (MeasurementFrontEnd::Processed::x_dot_r_n, else the measured follower velocity
  /// m.follower_eta_dot_n or m.reported.follower_eta_dot_n): its integral state is set to
  /// z = -L2^-1 x_dot_r (VirtualVehicleCore::set_velocity_on_reference), as the
  /// observer-controller's restart starts its leader velocity estimate at the reported one;
  /// with neither, z is kept. The output-feedback filter state is kept. (A freshly built
  /// virtual vehicle has z = 0: at rest, so without this a scheme switch or a join under way
  /// started it standing still, a 16 N thrust step on t5.2.)
  void restart_estimator() override { restart_ = true; }

 private:
  std::shared_ptr<const model::EulerLagrangeModel<3>> model_;
  VirtualVehicleFeedback feedback_;
  MeasurementFrontEnd front_end_;
  VirtualVehicleCore<3> core_;
  bool initialised_ = false;
  bool restart_ = false;
};

}  // namespace alongside::control
