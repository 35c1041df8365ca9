#pragma once
// The leader's own tracking controller: computed torque on its own (exactly known) model,
//   tau_n = M*(x) (x_ddot_d - K_d (x_dot - x_dot_d) - K_p (x - x_d)) + C*(x, x_dot) x_dot
//           + D*(x, x_dot) x_dot + g(x),          tau_b = R(psi)^T tau_n,
// so the tracking error obeys e_ddot + K_d e_dot + K_p e = 0 while the thrust stays inside its
// limits. K_p (1/s^2) and K_d (1/s) are acceleration-level NED gains. The heading error is
// wrapped to [-pi, pi). The follower never sees this controller, its plan or its model.

#include <Eigen/Core>
#include <optional>

#include "common/control/manoeuvre_plan.h"
#include "common/model/vessel.h"

namespace alongside::control {

struct AutopilotGains {
  Eigen::Matrix3d kp = Eigen::Matrix3d::Identity() * 0.25;
  Eigen::Matrix3d kd = Eigen::Matrix3d::Identity() * 1.0;
};

class LeaderAutopilot {
 public:
  LeaderAutopilot(const model::VesselModel& model, ManoeuvrePlan plan, AutopilotGains gains,
                  std::optional<model::ThrustLimits> limits);

  /// Body-frame thrust (N, N, N m) at time t_s for the leader's true pose and NED velocity.
  Eigen::Vector3d thrust_b(double t_s, const Eigen::Vector3d& eta_n,
                           const Eigen::Vector3d& eta_dot_n) const;
  const ManoeuvrePlan& plan() const { return plan_; }

 private:
  const model::VesselModel& model_;
  ManoeuvrePlan plan_;
  AutopilotGains gains_;
  std::optional<model::ThrustLimits> limits_;
};

}  // namespace alongside::control
