#pragma once
// WGS84 latitude/longitude <-> the local NED tangent plane, through GeographicLib's
// LocalCartesian (no hand-written geodesy).
//
// LocalCartesian works in ENU (x east, y north, z up) about its origin; NED is the axis swap
//   p_n = [N, E, D] = [y_enu, x_enu, -z_enu],    R_ned = P R_enu P,  P = [[0,1,0],[1,0,0],[0,0,-1]]
// (P is its own inverse). The origin sits on the ellipsoid (h0 = 0), which stands in for
// sea level.
//
// Two views:
// - 3D: to_ned(point, h) / to_geodetic(p_n) are LocalCartesian exactly: a point on the sea
//   surface away from the origin lies below the tangent plane (D = +d^2 / 2R, 7.8 m at
//   10 km).
// - Sea surface, what the ships use: to_ned_2d() keeps [N, E] of the surface point and drops
//   D; to_geodetic_2d() returns the surface point (h = 0) whose [N, E] those are (a few
//   fixed-point steps on the height). The pair round-trips to ~1e-9 m at any range; taking
//   to_geodetic([N, E, 0]) instead would lift the point off the surface and come back
//   d^3 / 2R^2 off (12 mm at 10 km).
//
// Headings: a report's heading is measured from true north at the ship, which at range is
// rotated from the frame's north (meridian convergence, ~ d/R tan(lat): 0.15 deg at 10 km
// east of the origin at 60 N). heading_in_frame() / heading_at() rotate between the two.
//
// The conversions assume validated input (latitude in [-90, 90], finite): decode() in
// position_fix.h guarantees it. They do not throw; out-of-range input gives unspecified
// numbers.

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>
#include <stdexcept>

#include "common/ais/position_fix.h"

namespace alongside::ais {

/// Caller error at set-up: a frame origin that is not a position on Earth.
class FrameOriginError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A geodetic point with its height above the WGS84 ellipsoid.
struct GeoPosition {
  GeoPoint point;
  double height_m = 0.0;
};

class LocalNedFrame {
 public:
  /// @param origin the tangent point, on the ellipsoid (h = 0).
  /// @throws FrameOriginError naming the field and value if latitude is outside [-90, 90],
  ///   longitude outside [-180, 180], or either is not finite.
  explicit LocalNedFrame(const GeoPoint& origin);

  const GeoPoint& origin() const { return origin_; }

  /// Geodetic -> p_n = [N, E, D], m. @param height_m above the ellipsoid.
  Eigen::Vector3d to_ned(const GeoPoint& point, double height_m = 0.0) const;
  /// p_n = [N, E, D], m -> geodetic with height above the ellipsoid.
  GeoPosition to_geodetic(const Eigen::Vector3d& p_n_m) const;

  /// Sea-surface point -> its horizontal NED position [N, E], m (D dropped).
  Eigen::Vector2d to_ned_2d(const GeoPoint& point) const;
  /// Horizontal NED position [N, E], m -> the sea-surface point (h = 0) with that [N, E].
  GeoPoint to_geodetic_2d(const Eigen::Vector2d& p_n_m) const;

  /// Rotation from the local NED axes at `point` (on the surface) to this frame's NED axes:
  /// v_frame = R v_local.
  Eigen::Matrix3d rotation_to_frame(const GeoPoint& point) const;
  /// A heading or course measured from true north at `point` -> the same direction as an
  /// angle from this frame's N axis, rad (any range; wrap or unwrap as needed).
  double heading_in_frame(const GeoPoint& point, double heading_local_rad) const;
  /// Inverse of heading_in_frame: the frame's angle -> from true north at `point`, rad.
  double heading_at(const GeoPoint& point, double heading_frame_rad) const;

 private:
  GeoPoint origin_;
  GeographicLib::LocalCartesian enu_;
};

}  // namespace alongside::ais
