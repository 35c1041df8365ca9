#include "common/control/virtual_vehicle.h"

#include "common/model/angles.h"

namespace alongside::control {

template class VirtualVehicleCore<3>;

VirtualVehicle::VirtualVehicle(std::shared_ptr<const model::EulerLagrangeModel<3>> control_model,
                               const VirtualVehicleGains<3>& gains, VirtualVehicleFeedback feedback,
                               bool acceleration_feedforward, const ReferenceOffset& offset,
                               const Eigen::Vector3d& initial_x_v_n, Discretization discretization)
    : model_(control_model),
      feedback_(feedback),
      front_end_(offset),
      core_(std::move(control_model), gains, feedback, acceleration_feedforward, initial_x_v_n,
            discretization) {}

CoordinationCommand VirtualVehicle::step(const CoordinationMeasurements& m, double dt_s) {
  const MeasurementFrontEnd::Processed in =
      front_end_.process(m, dt_s, feedback_ == VirtualVehicleFeedback::kState);
  CoordinationCommand cmd;
  if (!initialised_) {
    if (!in.x_r_n) return cmd;  // nothing to coordinate to yet: zero thrust
    Eigen::Vector3d x_v = core_.x_v();
    x_v.z() = in.x_n.z() + model::wrap_to_pi(x_v.z() - in.x_n.z());
    core_.set_x_v(x_v);
    initialised_ = true;
  }
  if (restart_ && in.x_r_n) {
    core_.set_x_v(in.x_n);
    std::optional<Eigen::Vector3d> v = in.x_dot_r_n;
    if (!v) v = m.follower_eta_dot_n ? m.follower_eta_dot_n : m.reported.follower_eta_dot_n;
    if (v) core_.set_velocity_on_reference(*v);
    restart_ = false;
  }
  const VirtualVehicleCore<3>::Output o = core_.step(in.x_r_n, in.x_n, in.x_dot_n, dt_s);
  cmd.tau_b = o.tau_act;
  cmd.tau_n = model_->generalized_from_actuator(in.x_n, cmd.tau_b);
  CoordinationEstimates& est = cmd.estimates;
  est.leader_fresh = in.x_r_n.has_value();
  est.x_r_n = o.x_r;
  est.x_dot_r_hat_n = o.x_dot_v;
  est.x_ddot_r_hat_n = o.x_ddot_v;
  est.e_n = in.x_n - o.x_r;
  est.e_hat_n = o.x_v - o.x_r;     // e_v: the virtual vehicle's offset from the reference
  est.e_tilde_n = in.x_n - o.x_v;  // e - e_v = x - x_v: the follower's tracking error
  est.s_hat_n = o.s;
  est.x_hat_n = in.x_n;
  est.x_dot_hat_n = o.x_dot_follower;
  est.x_v_n = o.x_v;
  return cmd;
}

}  // namespace alongside::control
