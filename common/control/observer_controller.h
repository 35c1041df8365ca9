#pragma once
// Observer-controller coordination schemes (thesis Ch. 3; coordination.md sec. 3 and 4).
// All vectors NED (m, m, rad and rates); gains are symmetric positive definite 3x3 NED
// matrices. The reference x_r is formed from the leader pose by the MeasurementFrontEnd.
//
// State feedback (Sec. 3.2; follower x and x_dot measured), observer state (e_hat, s_hat):
//   e = x - x_r,   e_tilde = e - e_hat
//   de_hat/dt = s_hat - Lambda e_hat + L1 e_tilde                                     (3.10a)
//   ds_hat/dt = -M*^-1 [C*(x,x_dot) s_hat + D*(x,x_dot) s_hat + Kd s_hat + Kp e_hat]
//               + L2 e_tilde                                                          (3.10b)
//   y_hat_dot  = x_dot - s_hat                                                        (3.20)
//   x_ddot_r_hat = -(M*^-1 Kp + L2) e_tilde                                           (C.14)
//   y_hat_ddot = x_ddot_r_hat - Lambda de_hat/dt                                      (C.15/C.18)
//   tau* = M* y_hat_ddot + C* y_hat_dot + D* y_hat_dot + g - Kd s_hat - Kp e           (3.9)
//   x_dot_r_hat = y_hat_dot + Lambda e_hat
//
// Output feedback (Sec. 3.3; follower position only; linear damping in the control model,
// Assumption 3.1: D* = R D_L R^T), observer state (e_hat, e_dot_hat, x_hat, x_dot_hat) with
// L_e1 = L_x1 = L1, L_e2 = L_x2 = L2 (3.43):
//   x_tilde = x - x_hat
//   de_hat/dt     = e_dot_hat + L1 e_tilde                                            (3.34a)
//   de_dot_hat/dt = -M*^-1 [C*(x,x_dot_hat) e_dot_hat + D* e_dot_hat + Kd e_dot_hat
//                   + Kp e_hat] + L2 e_tilde                                          (3.34b)
//   dx_hat/dt     = x_dot_hat + L1 x_tilde                                            (3.36a)
//   dx_dot_hat/dt = -M*^-1 [C*(x,x_dot_hat) e_dot_hat + D* e_dot_hat + Kd e_dot_hat
//                   + Kp e] + L2 x_tilde                                              (3.36b)
//   x_dot_r_hat = x_dot_hat - e_dot_hat,
//   x_ddot_r_hat = -(M*^-1 Kp + L2) e_tilde + L2 x_tilde                              (3.38)
//   tau* = M* x_ddot_r_hat + C*(x,x_dot_hat) x_dot_r_hat + D* x_dot_r_hat + g
//          - Kd e_dot_hat - Kp e                                                      (3.33)
//
// Discrete time (coordination.md sec. 8b, 10): with Discretization::kRk4Averaged the law is
// integrated over the coming step by classic RK4 together with a prediction of the
// measurements from x_k and the estimator state (state feedback: x_dot from the control model
// driven by the stage thrust; output feedback: x_dot = x_dot_hat), and the thrust held over
// the step is the RK4-weighted mean of the four stage thrusts (taken in the body frame).
// With no leader report in a step the measured error is replaced by its estimate (e = e_hat,
// so the innovation is zero and Kp e becomes Kp e_hat).

#include <Eigen/Core>
#include <memory>

#include "common/control/coordination_law.h"
#include "common/control/measurement_front_end.h"
#include "common/model/euler_lagrange.h"

namespace alongside::control {

/// Gains of the observer-controller schemes (NED, symmetric positive definite).
struct ObserverControllerGains {
  Eigen::Matrix3d kp = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d kd = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d l1 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d l2 = Eigen::Matrix3d::Identity();
  /// Lambda; state feedback only.
  Eigen::Matrix3d lambda = Eigen::Matrix3d::Identity();
};

/// Estimator initial state. `follower_pose_guess_n` is the observer's guess of the follower
/// pose: e_hat(0) = guess - x_r(0) (taken at the first step with a leader report), and for
/// output feedback also x_hat(0) = guess. `velocity_n` seeds s_hat(0) (state feedback) or
/// x_dot_hat(0) (output feedback); e_dot_hat(0) = 0.
struct EstimatorInitialState {
  Eigen::Vector3d follower_pose_guess_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_n = Eigen::Vector3d::Zero();
};

// Restart from the measurements (CoordinationLaw::restart_from_measurements; issue 5 re-entry),
// at the next step with a leader report, e = x - x_r (the shaped reference, so e = 0 when the
// re-entry glide starts at the actual offset) and x_dot the measured follower velocity
// (m.follower_eta_dot_n, else m.reported.follower_eta_dot_n, else velocity_n), x_dot_r the
// reported reference velocity (MeasurementFrontEnd::Processed::x_dot_r_n, else x_dot):
//   output feedback (3.34, 3.36):  x_hat = x, x_dot_hat = x_dot, e_hat = e,
//                                  e_dot_hat = x_dot - x_dot_r
//   state feedback (3.10):         e_hat = e, s_hat = (x_dot - x_dot_r) + Lambda e
// (s = e_dot + Lambda e, by (3.10a) with e_tilde = 0), so the observer's leader velocity
// estimate x_dot_r_hat starts at what the leader reports and no innovation step follows.

/// @throws std::invalid_argument if a gain is not symmetric positive definite (names it).
void check_gains(const ObserverControllerGains& gains, bool need_lambda);

/// What both observer-controllers share: the control model, gains, measurement front end
/// and estimator initialisation.
class ObserverControllerBase : public CoordinationLaw {
 public:
  MeasurementFrontEnd& front_end() override { return front_end_; }
  std::string_view scheme() const override { return "observer_controller"; }

 protected:
  void restart_estimator() override {
    initialised_ = false;
    from_measurements_ = true;
  }
  /// x_dot for a restart from the measurements (see above).
  Eigen::Vector3d measured_velocity(const CoordinationMeasurements& m) const;
  /// @throws std::invalid_argument for a null model or gains that are not SPD.
  ObserverControllerBase(std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
                         const ObserverControllerGains& gains, const ReferenceOffset& offset,
                         const EstimatorInitialState& initial, Discretization discretization,
                         bool need_lambda);

  /// The guess of the follower pose, its heading moved by whole turns to within pi of the
  /// measured heading (so a compass-angle guess cannot start the observer a turn off).
  Eigen::Vector3d initial_pose_guess(const Eigen::Vector3d& x_n) const;
  /// Thrust to hold and its NED form, from the RK4 stages (or the first stage when the
  /// measurement is held).
  void set_thrust(CoordinationCommand& cmd, const Eigen::Vector3d& x_n,
                  const Eigen::Vector3d& mean_tau_b, const Eigen::Vector3d& first_tau_b) const;

  std::shared_ptr<const model::EulerLagrangeModel<3>> model_;
  ObserverControllerGains g_;
  MeasurementFrontEnd front_end_;
  EstimatorInitialState initial_;
  Discretization discretization_;
  bool initialised_ = false;
  bool from_measurements_ = false;  ///< the next initialisation is a restart (see above)
};

class ObserverControllerStateFeedback final : public ObserverControllerBase {
 public:
  /// @param control_model the follower's model as the controller knows it (may differ from
  ///        the plant: Sec. 5.3 model errors).
  ObserverControllerStateFeedback(std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
                                  const ObserverControllerGains& gains,
                                  const ReferenceOffset& offset,
                                  const EstimatorInitialState& initial,
                                  Discretization discretization = Discretization::kRk4Averaged);

  CoordinationCommand step(const CoordinationMeasurements& m, double dt_s) override;
  std::string_view feedback() const override { return "state"; }

  struct State {
    Eigen::Vector3d e_hat_n = Eigen::Vector3d::Zero();
    Eigen::Vector3d s_hat_n = Eigen::Vector3d::Zero();
  };
  const State& state() const { return state_; }

 private:
  State state_;
};

class ObserverControllerOutputFeedback final : public ObserverControllerBase {
 public:
  /// @param control_model the follower's control model; must use linear damping only
  ///        (Assumption 3.1), e.g. model::with_model_errors(p, scale, true).
  ObserverControllerOutputFeedback(
      std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
      const ObserverControllerGains& gains, const ReferenceOffset& offset,
      const EstimatorInitialState& initial,
      Discretization discretization = Discretization::kRk4Averaged);

  CoordinationCommand step(const CoordinationMeasurements& m, double dt_s) override;
  std::string_view feedback() const override { return "output"; }

  struct State {
    Eigen::Vector3d e_hat_n = Eigen::Vector3d::Zero();
    Eigen::Vector3d e_dot_hat_n = Eigen::Vector3d::Zero();
    Eigen::Vector3d x_hat_n = Eigen::Vector3d::Zero();
    Eigen::Vector3d x_dot_hat_n = Eigen::Vector3d::Zero();
  };
  const State& state() const { return state_; }

 private:
  State state_;
};

}  // namespace alongside::control
