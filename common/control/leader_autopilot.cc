#include "common/control/leader_autopilot.h"

#include <utility>

#include "common/model/angles.h"

namespace alongside::control {

LeaderAutopilot::LeaderAutopilot(const model::VesselModel& model, ManoeuvrePlan plan,
                                 AutopilotGains gains, std::optional<model::ThrustLimits> limits)
    : model_(model), plan_(std::move(plan)), gains_(std::move(gains)), limits_(limits) {}

Eigen::Vector3d LeaderAutopilot::thrust_b(double t_s, const Eigen::Vector3d& eta_n,
                                          const Eigen::Vector3d& eta_dot_n) const {
  const TrajectoryPoint d = plan_.at(t_s);
  Eigen::Vector3d e = eta_n - d.eta_n;
  e.z() = model::wrap_to_pi(e.z());
  const Eigen::Vector3d e_dot = eta_dot_n - d.eta_dot_n;
  const Eigen::Vector3d a = d.eta_ddot_n - gains_.kd * e_dot - gains_.kp * e;
  const Eigen::Vector3d tau_n = model_.inertia_times(eta_n, a) +
                                model_.coriolis_damping_times(eta_n, eta_dot_n, eta_dot_n) +
                                model_.gravity(eta_n);
  Eigen::Vector3d tau_b = model_.actuator_from_generalized(eta_n, tau_n);
  if (limits_) model::saturate(tau_b, *limits_);
  return tau_b;
}

}  // namespace alongside::control
