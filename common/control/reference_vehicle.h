#pragma once
// Reference vehicle (thesis Sec. 2.2.5, App. B; coordination.md sec. 2):
//   x_r = x_m + R(psi_m) d_r,   d_r = [d cos(gamma), d sin(gamma), 0],   psi_r = psi_m + alpha
// d >= 0 is the distance (m), gamma the bearing from the leader's bow (rad, positive clockwise
// seen from above in NED: +pi/2 is starboard), alpha the heading offset (rad).

#include <Eigen/Core>

namespace alongside::control {

/// Where the follower should be, relative to the leader.
struct ReferenceOffset {
  double distance_m = 0.0;
  double bearing_rad = 0.0;
  double heading_offset_rad = 0.0;

  /// d_r in the leader's body frame plus the heading offset: [d cos g, d sin g, alpha].
  Eigen::Vector3d offset_b() const;
};

/// x_r from the leader pose eta_m_n (m, m, rad).
Eigen::Vector3d reference_pose(const Eigen::Vector3d& eta_m_n, const ReferenceOffset& offset);
/// x_r_dot = x_m_dot + R(psi_m) S(psi_m_dot) d_r, from the leader's NED velocity.
Eigen::Vector3d reference_velocity(const Eigen::Vector3d& eta_m_n,
                                   const Eigen::Vector3d& eta_dot_m_n,
                                   const ReferenceOffset& offset);
/// x_r_ddot = x_m_ddot + R (S(r)^2 + S(r_dot)) d_r.
Eigen::Vector3d reference_acceleration(const Eigen::Vector3d& eta_m_n,
                                       const Eigen::Vector3d& eta_dot_m_n,
                                       const Eigen::Vector3d& eta_ddot_m_n,
                                       const ReferenceOffset& offset);

}  // namespace alongside::control
