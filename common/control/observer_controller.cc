#include "common/control/observer_controller.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/control/rk4_averaged.h"
#include "common/model/angles.h"

namespace alongside::control {
namespace {

using Vec3 = Eigen::Vector3d;
using Terms = model::EulerLagrangeModel<3>::Terms;

void check_spd(const Eigen::Matrix3d& k, const char* name) {
  std::ostringstream why;
  if (!k.allFinite()) {
    why << "gain " << name << " has a non-finite entry";
  } else if (!k.isApprox(k.transpose(), 1e-12)) {
    why << "gain " << name << " is not symmetric";
  } else if (Eigen::LLT<Eigen::Matrix3d>(k).info() != Eigen::Success) {
    why << "gain " << name << " is not positive definite (eigenvalues "
        << Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(k).eigenvalues().transpose() << ")";
  } else {
    return;
  }
  throw std::invalid_argument(why.str());
}

}  // namespace

void check_gains(const ObserverControllerGains& g, bool need_lambda) {
  check_spd(g.kp, "kp");
  check_spd(g.kd, "kd");
  check_spd(g.l1, "l1");
  check_spd(g.l2, "l2");
  if (need_lambda) check_spd(g.lambda, "lambda");
}

ObserverControllerBase::ObserverControllerBase(
    std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
    const ObserverControllerGains& gains, const ReferenceOffset& offset,
    const EstimatorInitialState& initial, Discretization discretization, bool need_lambda)
    : model_(std::move(control_model)),
      g_(gains),
      front_end_(offset),
      initial_(initial),
      discretization_(discretization) {
  if (!model_) throw std::invalid_argument("observer-controller: null control model");
  check_gains(g_, need_lambda);
}

Vec3 ObserverControllerBase::initial_pose_guess(const Vec3& x_n) const {
  Vec3 guess = initial_.follower_pose_guess_n;
  guess.z() = x_n.z() + model::wrap_to_pi(guess.z() - x_n.z());
  return guess;
}

Vec3 ObserverControllerBase::measured_velocity(const CoordinationMeasurements& m) const {
  if (m.follower_eta_dot_n) return *m.follower_eta_dot_n;
  if (m.reported.follower_eta_dot_n) return *m.reported.follower_eta_dot_n;
  return initial_.velocity_n;
}

void ObserverControllerBase::set_thrust(CoordinationCommand& cmd, const Vec3& x_n,
                                        const Vec3& mean_tau_b, const Vec3& first_tau_b) const {
  cmd.tau_b = discretization_ == Discretization::kRk4Averaged ? mean_tau_b : first_tau_b;
  cmd.tau_n = model_->generalized_from_actuator(x_n, cmd.tau_b);
}

// ---------------------------------------------------------------------------------------
// State feedback (Sec. 3.2)

namespace {

// Joint state over one step: [e, e_hat, s_hat, x, x_dot] (the first and the last two are the
// predicted measurements).
using SfZ = Eigen::Matrix<double, 15, 1>;

struct SfOut {
  Vec3 tau, tau_n, x_dot_r_hat, x_ddot_r_hat, e_tilde;
};

struct SfLaw {
  const model::EulerLagrangeModel<3>& m;
  const ObserverControllerGains& g;
  bool predict_measurement;

  std::pair<SfZ, SfOut> operator()(const SfZ& z) const {
    const Vec3 e = z.segment<3>(0), e_hat = z.segment<3>(3), s_hat = z.segment<3>(6);
    const Vec3 x = z.segment<3>(9), x_dot = z.segment<3>(12);
    const Terms t = m.terms(x, x_dot);
    SfOut o;
    o.e_tilde = e - e_hat;
    const Vec3 e_hat_dot = s_hat - g.lambda * e_hat + g.l1 * o.e_tilde;  // (3.10a)
    const Vec3 s_hat_dot =
        -t.inertia_inverse * (t.coriolis_damping * s_hat + g.kd * s_hat + g.kp * e_hat) +
        g.l2 * o.e_tilde;                                                           // (3.10b)
    const Vec3 y_hat_dot = x_dot - s_hat;                                           // (3.20)
    o.x_ddot_r_hat = -(t.inertia_inverse * (g.kp * o.e_tilde) + g.l2 * o.e_tilde);  // (C.14)
    const Vec3 y_hat_ddot = o.x_ddot_r_hat - g.lambda * e_hat_dot;                  // (C.15)
    o.tau_n = t.inertia * y_hat_ddot + t.coriolis_damping * y_hat_dot + t.gravity - g.kd * s_hat -
              g.kp * e;  // (3.9)
    o.tau = t.actuator * o.tau_n;
    o.x_dot_r_hat = y_hat_dot + g.lambda * e_hat;
    SfZ dz = SfZ::Zero();
    dz.segment<3>(3) = e_hat_dot;
    dz.segment<3>(6) = s_hat_dot;
    if (predict_measurement) {
      dz.segment<3>(0) = x_dot - o.x_dot_r_hat;
      dz.segment<3>(9) = x_dot;
      dz.segment<3>(12) = t.inertia_inverse * (o.tau_n - t.coriolis_damping * x_dot - t.gravity);
    }
    return {dz, o};
  }
};

}  // namespace

ObserverControllerStateFeedback::ObserverControllerStateFeedback(
    std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
    const ObserverControllerGains& gains, const ReferenceOffset& offset,
    const EstimatorInitialState& initial, Discretization discretization)
    : ObserverControllerBase(std::move(control_model), gains, offset, initial, discretization,
                             /*need_lambda=*/true) {}

CoordinationCommand ObserverControllerStateFeedback::step(const CoordinationMeasurements& m,
                                                          double dt_s) {
  const MeasurementFrontEnd::Processed in = front_end_.process(m, dt_s, /*need_velocity=*/true);
  CoordinationCommand cmd;
  if (!initialised_) {
    if (!in.x_r_n) return cmd;  // nothing to coordinate to yet: zero thrust
    if (from_measurements_) {
      const Vec3 x_dot = measured_velocity(m);
      const Vec3 e0 = in.x_n - *in.x_r_n;
      state_.e_hat_n = e0;
      state_.s_hat_n = (x_dot - in.x_dot_r_n.value_or(x_dot)) + g_.lambda * e0;
      from_measurements_ = false;
    } else {
      state_.e_hat_n = initial_pose_guess(in.x_n) - *in.x_r_n;
      state_.s_hat_n = initial_.velocity_n;
    }
    initialised_ = true;
  }
  const Vec3 e = in.x_r_n ? Vec3(in.x_n - *in.x_r_n) : state_.e_hat_n;

  SfZ z0;
  z0 << e, state_.e_hat_n, state_.s_hat_n, in.x_n, *in.x_dot_n;
  const SfLaw law{*model_, g_,
                  /*predict_measurement=*/discretization_ == Discretization::kRk4Averaged};
  const auto r = rk4_averaged<15>(z0, dt_s, law);
  state_.e_hat_n = r.z.segment<3>(3);
  state_.s_hat_n = r.z.segment<3>(6);

  set_thrust(cmd, in.x_n, r.mean_tau, r.first.tau);
  CoordinationEstimates& est = cmd.estimates;
  est.leader_fresh = in.x_r_n.has_value();
  est.e_n = e;
  est.e_hat_n = z0.segment<3>(3);
  est.e_tilde_n = r.first.e_tilde;
  est.s_hat_n = z0.segment<3>(6);
  est.x_r_n = in.x_n - e;
  est.x_dot_r_hat_n = r.first.x_dot_r_hat;
  est.x_ddot_r_hat_n = r.first.x_ddot_r_hat;
  est.x_hat_n = in.x_n;
  est.x_dot_hat_n = *in.x_dot_n;
  return cmd;
}

// ---------------------------------------------------------------------------------------
// Output feedback (Sec. 3.3)

namespace {

// Joint state over one step: [e, x, e_hat, e_dot_hat, x_hat, x_dot_hat]; e and x are the
// predicted measurements, driven by the estimated velocities.
using OfZ = Eigen::Matrix<double, 18, 1>;

struct OfOut {
  Vec3 tau, tau_n, x_dot_r_hat, x_ddot_r_hat, e_tilde;
};

struct OfLaw {
  const model::EulerLagrangeModel<3>& m;
  const ObserverControllerGains& g;
  bool predict_measurement;

  std::pair<OfZ, OfOut> operator()(const OfZ& z) const {
    const Vec3 e = z.segment<3>(0), x = z.segment<3>(3);
    const Vec3 e_hat = z.segment<3>(6), e_dot_hat = z.segment<3>(9);
    const Vec3 x_hat = z.segment<3>(12), x_dot_hat = z.segment<3>(15);
    const Terms t = m.terms(x, x_dot_hat);  // C*(x, x_dot_hat), D* linear (Assumption 3.1)
    OfOut o;
    o.e_tilde = e - e_hat;
    const Vec3 x_tilde = x - x_hat;
    const Vec3 cd_kd = t.coriolis_damping * e_dot_hat + g.kd * e_dot_hat;
    const Vec3 e_hat_dot = e_dot_hat + g.l1 * o.e_tilde;  // (3.34a)
    const Vec3 e_ddot_hat =
        -t.inertia_inverse * (cd_kd + g.kp * e_hat) + g.l2 * o.e_tilde;                // (3.34b)
    const Vec3 x_hat_dot = x_dot_hat + g.l1 * x_tilde;                                 // (3.36a)
    const Vec3 x_ddot_hat = -t.inertia_inverse * (cd_kd + g.kp * e) + g.l2 * x_tilde;  // (3.36b)
    o.x_dot_r_hat = x_dot_hat - e_dot_hat;                                             // (3.38)
    o.x_ddot_r_hat =
        -(t.inertia_inverse * (g.kp * o.e_tilde) + g.l2 * o.e_tilde) + g.l2 * x_tilde;  // (3.38)
    o.tau_n = t.inertia * o.x_ddot_r_hat + t.coriolis_damping * o.x_dot_r_hat + t.gravity -
              g.kd * e_dot_hat - g.kp * e;  // (3.33)
    o.tau = t.actuator * o.tau_n;
    OfZ dz = OfZ::Zero();
    if (predict_measurement) {
      dz.segment<3>(0) = x_dot_hat - o.x_dot_r_hat;  // = e_dot_hat
      dz.segment<3>(3) = x_dot_hat;
    }
    dz.segment<3>(6) = e_hat_dot;
    dz.segment<3>(9) = e_ddot_hat;
    dz.segment<3>(12) = x_hat_dot;
    dz.segment<3>(15) = x_ddot_hat;
    return {dz, o};
  }
};

}  // namespace

ObserverControllerOutputFeedback::ObserverControllerOutputFeedback(
    std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
    const ObserverControllerGains& gains, const ReferenceOffset& offset,
    const EstimatorInitialState& initial, Discretization discretization)
    : ObserverControllerBase(std::move(control_model), gains, offset, initial, discretization,
                             /*need_lambda=*/false) {}

CoordinationCommand ObserverControllerOutputFeedback::step(const CoordinationMeasurements& m,
                                                           double dt_s) {
  const MeasurementFrontEnd::Processed in = front_end_.process(m, dt_s, /*need_velocity=*/false);
  CoordinationCommand cmd;
  if (!initialised_) {
    if (!in.x_r_n) return cmd;
    if (from_measurements_) {
      const Vec3 x_dot = measured_velocity(m);
      state_.x_hat_n = in.x_n;
      state_.e_hat_n = in.x_n - *in.x_r_n;
      state_.e_dot_hat_n = x_dot - in.x_dot_r_n.value_or(x_dot);
      state_.x_dot_hat_n = x_dot;
      from_measurements_ = false;
    } else {
      state_.x_hat_n = initial_pose_guess(in.x_n);
      state_.e_hat_n = state_.x_hat_n - *in.x_r_n;
      state_.e_dot_hat_n.setZero();
      state_.x_dot_hat_n = initial_.velocity_n;
    }
    initialised_ = true;
  }
  const Vec3 e = in.x_r_n ? Vec3(in.x_n - *in.x_r_n) : state_.e_hat_n;

  OfZ z0;
  z0 << e, in.x_n, state_.e_hat_n, state_.e_dot_hat_n, state_.x_hat_n, state_.x_dot_hat_n;
  const OfLaw law{*model_, g_,
                  /*predict_measurement=*/discretization_ == Discretization::kRk4Averaged};
  const auto r = rk4_averaged<18>(z0, dt_s, law);
  state_.e_hat_n = r.z.segment<3>(6);
  state_.e_dot_hat_n = r.z.segment<3>(9);
  state_.x_hat_n = r.z.segment<3>(12);
  state_.x_dot_hat_n = r.z.segment<3>(15);

  set_thrust(cmd, in.x_n, r.mean_tau, r.first.tau);
  CoordinationEstimates& est = cmd.estimates;
  est.leader_fresh = in.x_r_n.has_value();
  est.e_n = e;
  est.e_hat_n = z0.segment<3>(6);
  est.e_tilde_n = r.first.e_tilde;
  est.s_hat_n = z0.segment<3>(9);
  est.x_r_n = in.x_n - e;
  est.x_dot_r_hat_n = r.first.x_dot_r_hat;
  est.x_ddot_r_hat_n = r.first.x_ddot_r_hat;
  est.x_hat_n = z0.segment<3>(12);
  est.x_dot_hat_n = z0.segment<3>(15);
  return cmd;
}

}  // namespace alongside::control
