#pragma once
// Kinematics of a surface vessel in the local NED tangent plane (thesis (2.49)):
//   x_dot_n = R(psi) nu_b,  R(psi) = [[c, -s, 0], [s, c, 0], [0, 0, 1]],
//   R_dot = R S(r),  S(r) = [[0, -r, 0], [r, 0, 0], [0, 0, 0]].

#include <Eigen/Core>
#include <cmath>

namespace alongside::model {

/// Rotation from body to NED, R_nb(psi). @param heading_rad psi, rad.
inline Eigen::Matrix3d rotation_nb(double heading_rad) {
  const double c = std::cos(heading_rad);
  const double s = std::sin(heading_rad);
  Eigen::Matrix3d r;
  r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return r;
}

/// Skew matrix S(r) with R_dot = R S(r). @param yaw_rate_rad_s r, rad/s.
inline Eigen::Matrix3d skew_yaw(double yaw_rate_rad_s) {
  Eigen::Matrix3d s;
  s << 0.0, -yaw_rate_rad_s, 0.0, yaw_rate_rad_s, 0.0, 0.0, 0.0, 0.0, 0.0;
  return s;
}

/// R(psi) v without forming the matrix (body -> NED).
inline Eigen::Vector3d rotate_nb(double c, double s, const Eigen::Vector3d& v_b) {
  return {c * v_b.x() - s * v_b.y(), s * v_b.x() + c * v_b.y(), v_b.z()};
}

/// R(psi)^T v without forming the matrix (NED -> body).
inline Eigen::Vector3d rotate_bn(double c, double s, const Eigen::Vector3d& v_n) {
  return {c * v_n.x() + s * v_n.y(), -s * v_n.x() + c * v_n.y(), v_n.z()};
}

}  // namespace alongside::model
