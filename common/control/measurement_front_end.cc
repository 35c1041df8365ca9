#include "common/control/measurement_front_end.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/model/rotation.h"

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
  std::optional<double> psi_m;  // the leader's continuous heading, when it came
  if (m.leader_eta_n) {
    Eigen::Vector3d eta_m = *m.leader_eta_n;
    eta_m.z() = leader_heading_.unwrap(eta_m.z());
    psi_m = eta_m.z();
    if (pending_) {
      if (sync_ && sync_started_) {
        // Keep the shaped reference continuous across the change, then glide (4.80).
        const Eigen::Vector3d jump =
            reference_pose(eta_m, offset_) - reference_pose(eta_m, *pending_);
        eps_ += leader_frame_eps_ ? Eigen::Vector3d(model::rotation_nb(*psi_m).transpose() * jump)
                                  : jump;
      }
      offset_ = *pending_;
      pending_.reset();
    }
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
  if (m.leader_eta_n && m.reported.leader_eta_dot_n) {
    const Eigen::Vector3d& v_m = *m.reported.leader_eta_dot_n;
    require_finite(v_m, "reported.leader_eta_dot_n", m.t_s);
    // x_dot_r = x_dot_m + d/dt [R(psi_m) d_b] = x_dot_m + R(psi_m) S(psi_dot_m) d_b (2.49,
    // Sec. 2.2.5); S d_b has no heading part.
    out.x_dot_r_n =
        v_m + model::rotation_nb(*psi_m) * (model::skew_yaw(v_m.z()) * offset_.offset_b());
  }
  if (m.reported.follower_eta_dot_n) {
    require_finite(*m.reported.follower_eta_dot_n, "reported.follower_eta_dot_n", m.t_s);
  }

  last_sync_offset_n_.setZero();
  if (sync_) {
    if (!sync_started_ && out.x_r_n) {
      // Start at the follower's actual offset.
      const Eigen::Vector3d actual = out.x_n - *out.x_r_n;
      eps_ = leader_frame_eps_ ? Eigen::Vector3d(model::rotation_nb(*psi_m).transpose() * actual)
                               : actual;
      eps_dot_.setZero();
      eps_ddot_.setZero();
      sync_started_ = true;
    }
    if (out.x_r_n && leader_frame_eps_) {
      // eps in the leader's body frame: x_r' = x_r + R(psi_m) eps, so the glide turns with the
      // leader; d/dt adds psi_dot R(psi_m) S eps when the leader's rate is reported.
      const Eigen::Matrix3d rot = model::rotation_nb(*psi_m);
      *out.x_r_n += rot * eps_;
      if (out.x_dot_r_n) {
        const double r = m.reported.leader_eta_dot_n->z();
        *out.x_dot_r_n += rot * (eps_dot_ + model::skew_yaw(r) * eps_);
      }
    } else if (out.x_r_n) {
      *out.x_r_n += eps_;
      if (out.x_dot_r_n) *out.x_dot_r_n += eps_dot_;
    }
    if (sync_started_) {
      // The shaping this step's reference carries (before eps advances to the next step).
      last_sync_offset_n_ = eps_;
      if (leader_frame_eps_ && (psi_m || leader_heading_.initialised())) {
        last_sync_offset_n_ = model::rotation_nb(psi_m.value_or(leader_heading_.last_rad())) * eps_;
      }
      advance_sync(dt_s);
    }
    if (temporary_sync_ && sync_started_ && !pending_ && eps_.norm() < 1e-4 &&
        eps_dot_.norm() < 1e-5) {
      sync_.reset();  // the re-entry glide is over: the configured (unshaped) reference again
      temporary_sync_ = false;
      sync_started_ = false;
      eps_.setZero();
      eps_dot_.setZero();
      eps_ddot_.setZero();
    }
  }
  return out;
}

void MeasurementFrontEnd::restart_sync_from_actual(const DynamicSyncParams& params) {
  leader_frame_eps_ = true;
  if (!sync_) {
    enable_dynamic_sync(params);
    temporary_sync_ = true;
  }
  sync_started_ = false;  // eps restarts at the actual offset at the next leader report
}

void MeasurementFrontEnd::glide_to(const ReferenceOffset& offset, const DynamicSyncParams& params) {
  MeasurementFrontEnd check(offset_);
  check.enable_dynamic_sync(params);  // throws before anything changed
  set_reference(offset);              // throws before anything changed
  if (!leader_heading_.initialised() || (sync_ && !sync_started_)) {
    // No reference yet, or a restart pending: the glide starts at the actual offset.
    restart_sync_from_actual(params);
    return;
  }
  if (!sync_) {
    // Shaping from here: eps = 0 in the leader's frame, started, so that the pending offset's
    // jump x_r(old) - x_r(new) goes into eps at the next step with a leader report.
    sync_ = params;
    temporary_sync_ = true;
    leader_frame_eps_ = true;
    sync_started_ = true;
    eps_.setZero();
    eps_dot_.setZero();
    eps_ddot_.setZero();
  }
}

void MeasurementFrontEnd::set_reference(const ReferenceOffset& offset) {
  if (!std::isfinite(offset.distance_m) || !std::isfinite(offset.bearing_rad) ||
      !std::isfinite(offset.heading_offset_rad)) {
    throw std::invalid_argument("reference offset must be finite");
  }
  if (offset.distance_m < min_separation_m_) {
    throw std::invalid_argument("reference distance " + std::to_string(offset.distance_m) +
                                " m is under the minimum separation " +
                                std::to_string(min_separation_m_) + " m: refused");
  }
  pending_ = offset;
}

void MeasurementFrontEnd::set_min_separation(double min_separation_m) {
  if (!std::isfinite(min_separation_m) || min_separation_m < 0.0) {
    throw std::invalid_argument("minimum separation must be finite and >= 0");
  }
  if (reference().distance_m < min_separation_m) {
    throw std::invalid_argument("reference distance " + std::to_string(reference().distance_m) +
                                " m is under the minimum separation " +
                                std::to_string(min_separation_m) + " m");
  }
  min_separation_m_ = min_separation_m;
}

void MeasurementFrontEnd::enable_dynamic_sync(const DynamicSyncParams& params) {
  if (!(params.lambda > 0.0) || !std::isfinite(params.lambda) ||
      !(params.omega_rad_s.array() > 0.0).all() || !params.omega_rad_s.allFinite()) {
    throw std::invalid_argument("dynamic synchronization needs lambda > 0 and Omega > 0");
  }
  sync_ = params;
}

void MeasurementFrontEnd::advance_sync(double dt_s) {
  // d3(eps) = Omega^3 (eps_d - eps) - (2 lambda + 1) (Omega^2 d(eps) + Omega d2(eps)), eps_d = 0.
  const Eigen::Array3d w = sync_->omega_rad_s.array();
  const double k = 2.0 * sync_->lambda + 1.0;
  const auto jerk = [&](const Eigen::Vector3d& e, const Eigen::Vector3d& ed,
                        const Eigen::Vector3d& edd) -> Eigen::Vector3d {
    return (-w.cube() * e.array() - k * w.square() * ed.array() - k * w * edd.array()).matrix();
  };
  const double h = dt_s;
  const Eigen::Vector3d e0 = eps_, v0 = eps_dot_, a0 = eps_ddot_;
  const Eigen::Vector3d j1 = jerk(e0, v0, a0);
  const Eigen::Vector3d e2 = e0 + 0.5 * h * v0, v2 = v0 + 0.5 * h * a0, a2 = a0 + 0.5 * h * j1;
  const Eigen::Vector3d j2 = jerk(e2, v2, a2);
  const Eigen::Vector3d e3 = e0 + 0.5 * h * v2, v3 = v0 + 0.5 * h * a2, a3 = a0 + 0.5 * h * j2;
  const Eigen::Vector3d j3 = jerk(e3, v3, a3);
  const Eigen::Vector3d e4 = e0 + h * v3, v4 = v0 + h * a3, a4 = a0 + h * j3;
  const Eigen::Vector3d j4 = jerk(e4, v4, a4);
  eps_ = e0 + (h / 6.0) * (v0 + 2.0 * v2 + 2.0 * v3 + v4);
  eps_dot_ = v0 + (h / 6.0) * (a0 + 2.0 * a2 + 2.0 * a3 + a4);
  eps_ddot_ = a0 + (h / 6.0) * (j1 + 2.0 * j2 + 2.0 * j3 + j4);
}

void CoordinationLaw::set_reference(const ReferenceOffset& offset) {
  front_end().set_reference(offset);
}

void CoordinationLaw::restart_from_measurements(const DynamicSyncParams& sync) {
  front_end().restart_sync_from_actual(sync);
  restart_estimator();
}

}  // namespace alongside::control
