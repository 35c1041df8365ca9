#include "common/control/reference_vehicle.h"

#include <cmath>

namespace alongside::control {

Eigen::Vector3d ReferenceOffset::offset_b() const {
  return {distance_m * std::cos(bearing_rad), distance_m * std::sin(bearing_rad),
          heading_offset_rad};
}

Eigen::Vector3d reference_pose(const Eigen::Vector3d& eta_m_n, const ReferenceOffset& offset) {
  const Eigen::Vector3d d = offset.offset_b();
  const double c = std::cos(eta_m_n.z());
  const double s = std::sin(eta_m_n.z());
  return {eta_m_n.x() + c * d.x() - s * d.y(), eta_m_n.y() + s * d.x() + c * d.y(),
          eta_m_n.z() + d.z()};
}

Eigen::Vector3d reference_velocity(const Eigen::Vector3d& eta_m_n,
                                   const Eigen::Vector3d& eta_dot_m_n,
                                   const ReferenceOffset& offset) {
  const Eigen::Vector3d d = offset.offset_b();
  const double c = std::cos(eta_m_n.z());
  const double s = std::sin(eta_m_n.z());
  const double r = eta_dot_m_n.z();
  // R S(r) d = r [-s dx - c dy, c dx - s dy, 0]
  return eta_dot_m_n +
         Eigen::Vector3d(r * (-s * d.x() - c * d.y()), r * (c * d.x() - s * d.y()), 0.0);
}

Eigen::Vector3d reference_acceleration(const Eigen::Vector3d& eta_m_n,
                                       const Eigen::Vector3d& eta_dot_m_n,
                                       const Eigen::Vector3d& eta_ddot_m_n,
                                       const ReferenceOffset& offset) {
  const Eigen::Vector3d d = offset.offset_b();
  const double c = std::cos(eta_m_n.z());
  const double s = std::sin(eta_m_n.z());
  const double r = eta_dot_m_n.z();
  const double r_dot = eta_ddot_m_n.z();
  // d^2/dt^2 (R d) = R (S(r)^2 + S(r_dot)) d;  S(r)^2 d = -r^2 [dx, dy, 0], S(rd) d = rd [-dy, dx,
  // 0]
  const double bx = -r * r * d.x() - r_dot * d.y();
  const double by = -r * r * d.y() + r_dot * d.x();
  return eta_ddot_m_n + Eigen::Vector3d(c * bx - s * by, s * bx + c * by, 0.0);
}

}  // namespace alongside::control
