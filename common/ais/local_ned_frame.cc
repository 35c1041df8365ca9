#include "common/ais/local_ned_frame.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

namespace alongside::ais {
namespace {

// ENU <-> NED axis swap; its own inverse.
Eigen::Matrix3d enu_ned_swap() {
  Eigen::Matrix3d p;
  p << 0.0, 1.0, 0.0,  //
      1.0, 0.0, 0.0,   //
      0.0, 0.0, -1.0;
  return p;
}

const GeoPoint& checked_origin(const GeoPoint& origin) {
  const FieldError lat{"LocalNedFrame.origin.latitude_deg", origin.latitude_deg, "[-90, 90] deg"};
  const FieldError lon{"LocalNedFrame.origin.longitude_deg", origin.longitude_deg,
                       "[-180, 180] deg"};
  if (!(std::isfinite(origin.latitude_deg) && std::abs(origin.latitude_deg) <= 90.0)) {
    throw FrameOriginError(lat.message());
  }
  if (!(std::isfinite(origin.longitude_deg) && std::abs(origin.longitude_deg) <= 180.0)) {
    throw FrameOriginError(lon.message());
  }
  return origin;
}

}  // namespace

LocalNedFrame::LocalNedFrame(const GeoPoint& origin)
    : origin_(checked_origin(origin)), enu_(origin.latitude_deg, origin.longitude_deg, 0.0) {}

Eigen::Vector3d LocalNedFrame::to_ned(const GeoPoint& point, double height_m) const {
  double east = 0.0;
  double north = 0.0;
  double up = 0.0;
  enu_.Forward(point.latitude_deg, point.longitude_deg, height_m, east, north, up);
  return {north, east, -up};
}

GeoPosition LocalNedFrame::to_geodetic(const Eigen::Vector3d& p_n_m) const {
  GeoPosition out;
  enu_.Reverse(p_n_m.y(), p_n_m.x(), -p_n_m.z(), out.point.latitude_deg, out.point.longitude_deg,
               out.height_m);
  return out;
}

Eigen::Vector2d LocalNedFrame::to_ned_2d(const GeoPoint& point) const {
  return to_ned(point, 0.0).head<2>();
}

GeoPoint LocalNedFrame::to_geodetic_2d(const Eigen::Vector2d& p_n_m) const {
  // Find the up coordinate u (along the origin's vertical) at which the point [E, N, u] lies
  // on the ellipsoid: u <- u - h(u). dh/du = cos(d / R) ~ 1, so it converges in 2-3 steps.
  constexpr int kMaxSteps = 6;
  constexpr double kHeightTol = 1e-10;  // m
  GeoPoint point;
  double up = 0.0;
  double height = 0.0;
  for (int step = 0; step < kMaxSteps; ++step) {
    enu_.Reverse(p_n_m.y(), p_n_m.x(), up, point.latitude_deg, point.longitude_deg, height);
    if (std::abs(height) <= kHeightTol) break;
    up -= height;
  }
  return point;
}

Eigen::Matrix3d LocalNedFrame::rotation_to_frame(const GeoPoint& point) const {
  double east = 0.0;
  double north = 0.0;
  double up = 0.0;
  std::vector<double> m(9);  // row-major: v_enu_origin = M v_enu_point
  enu_.Forward(point.latitude_deg, point.longitude_deg, 0.0, east, north, up, m);
  Eigen::Matrix3d r_enu;
  r_enu << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  const Eigen::Matrix3d p = enu_ned_swap();
  return p * r_enu * p;
}

double LocalNedFrame::heading_in_frame(const GeoPoint& point, double heading_local_rad) const {
  const Eigen::Vector3d d_local(std::cos(heading_local_rad), std::sin(heading_local_rad), 0.0);
  const Eigen::Vector3d d_frame = rotation_to_frame(point) * d_local;
  // The tilt of the local horizontal out of the frame's is second order; the N-E projection
  // keeps the direction.
  return std::atan2(d_frame.y(), d_frame.x());
}

double LocalNedFrame::heading_at(const GeoPoint& point, double heading_frame_rad) const {
  // The local horizontal direction whose projection on the frame's N-E plane has heading
  // psi_frame: the intersection of the local horizontal plane (normal n = R e_D) with the
  // frame's vertical plane through that heading (normal w = [-sin, cos, 0]). The exact inverse
  // of heading_in_frame().
  const Eigen::Matrix3d r = rotation_to_frame(point);
  const Eigen::Vector3d along(std::cos(heading_frame_rad), std::sin(heading_frame_rad), 0.0);
  const Eigen::Vector3d w(-along.y(), along.x(), 0.0);
  Eigen::Vector3d v = w.cross(r.col(2));
  if (v.dot(along) < 0.0) v = -v;
  const Eigen::Vector3d d_local = r.transpose() * v;
  return std::atan2(d_local.y(), d_local.x());
}

}  // namespace alongside::ais
