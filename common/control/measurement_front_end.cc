#include "common/control/measurement_front_end.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace alongside::control {
namespace {

void require_finite(const Eigen::Vector3d& v, const char* field, double t_s) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i])) {
      throw std::invalid_argument(std::string("coordination input ") + field + "[" +
                                  std::to_string(i) + "] is " + std::to_string(v[i]) +
                                  " at t = " + std::to_string(t_s) + " s");
    }
  }
}

}  // namespace

MeasurementFrontEnd::Processed MeasurementFrontEnd::process(const CoordinationMeasurements& m,
                                                            double dt_s, bool need_velocity) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("coordination step dt_s must be finite and > 0, got " +
                                std::to_string(dt_s));
  }
  if (!std::isfinite(m.t_s)) throw std::invalid_argument("coordination input t_s is not finite");
  require_finite(m.follower_eta_n, "follower_eta_n", m.t_s);
  if (m.leader_eta_n) require_finite(*m.leader_eta_n, "leader_eta_n", m.t_s);
  if (m.follower_eta_dot_n) require_finite(*m.follower_eta_dot_n, "follower_eta_dot_n", m.t_s);
  if (need_velocity && !m.follower_eta_dot_n) {
    throw std::invalid_argument(
        "coordination input follower_eta_dot_n is required by a state-feedback scheme");
  }

  Processed out;
  if (m.leader_eta_n) {
    Eigen::Vector3d eta_m = *m.leader_eta_n;
    eta_m.z() = leader_heading_.unwrap(eta_m.z());
    out.x_r_n = reference_pose(eta_m, offset_);
  }
  out.x_n = m.follower_eta_n;
  if (!follower_heading_.initialised() && out.x_r_n) {
    // Start the follower's continuous heading within pi of the reference heading, so a
    // 359 deg / 1 deg pair starts as a 2 deg error, not a 358 deg one.
    follower_heading_.reset(out.x_r_n->z() + model::wrap_to_pi(out.x_n.z() - out.x_r_n->z()));
    out.x_n.z() = follower_heading_.last_rad();
  } else {
    out.x_n.z() = follower_heading_.unwrap(out.x_n.z());
  }
  out.x_dot_n = m.follower_eta_dot_n;
  return out;
}

}  // namespace alongside::control
