#pragma once
// The one place where AIS units become SI / NED and back (style.md: "Degrees, knots and
// compass bearings appear only at the AIS and console edges, converted in one place").
//
//   speed:     v_mps = v_kn * 1852 / 3600                   (1 kn = 1 nmi/h, 1 nmi = 1852 m)
//   angle:     a_rad = a_deg * pi / 180
//   heading:   psi_rad = heading_deg * pi / 180, in [0, 2 pi)
//   course:    chi_rad = cog_deg * pi / 180, in [0, 2 pi)
//   turn rate: r_radps = rot_deg_per_min * (pi / 180) / 60
//
// Compass headings and courses (degrees clockwise from true north, seen from above) and the
// NED heading psi (rotation about the down axis from north towards east) are the same angle
// in different units: no sign flip, no offset. Same for ROT: AIS's positive ROT (turning to
// starboard, clockwise) is a positive NED yaw rate r. Going back, angles are wrapped into
// [0, 360) deg, so a heading just below 2 pi rad reads 359.99... deg and never 360 (which
// would be COG's n/a sentinel).
//
// No validation here: these are the bare formulas for finite inputs. Sentinels and ranges
// are handled by validate() and decode() / encode().

#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace alongside::ais {

inline constexpr double kMetresPerNauticalMile = 1852.0;
inline constexpr double kMpsPerKnot = kMetresPerNauticalMile / 3600.0;  ///< 0.514444... m/s

/// v_mps = v_kn * 1852 / 3600.
constexpr double knots_to_mps(double speed_kn) { return speed_kn * kMpsPerKnot; }
/// v_kn = v_mps * 3600 / 1852.
constexpr double mps_to_knots(double speed_mps) { return speed_mps / kMpsPerKnot; }

/// a_rad = a_deg * pi / 180.
constexpr double deg_to_rad(double angle_deg) { return angle_deg * (std::numbers::pi / 180.0); }
/// a_deg = a_rad * 180 / pi.
constexpr double rad_to_deg(double angle_rad) { return angle_rad * (180.0 / std::numbers::pi); }

/// r_radps = rot_deg_per_min * (pi / 180) / 60.
constexpr double deg_per_min_to_radps(double rate_deg_per_min) {
  return deg_to_rad(rate_deg_per_min) / 60.0;
}
/// rot_deg_per_min = r_radps * 60 * 180 / pi.
constexpr double radps_to_deg_per_min(double rate_radps) { return rad_to_deg(rate_radps) * 60.0; }

/// Wraps any finite angle into [0, 360) deg. Exactly: a result that rounds up to 360 (an
/// input a hair below a multiple of 360) is returned as 0.
inline double wrap_deg_360(double angle_deg) {
  double wrapped = std::fmod(angle_deg, 360.0);
  if (wrapped < 0.0) wrapped += 360.0;
  if (wrapped >= 360.0) wrapped = 0.0;
  return wrapped;
}

/// Wraps any finite angle into [0, 2 pi) rad (same rounding rule as wrap_deg_360).
inline double wrap_rad_2pi(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle_rad, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  if (wrapped >= kTwoPi) wrapped = 0.0;
  return wrapped;
}

/// Compass heading or COG (deg, clockwise from true north) -> NED angle psi / chi in
/// [0, 2 pi) rad: psi_rad = wrap(heading_deg) * pi / 180.
inline double compass_deg_to_ned_rad(double compass_deg) {
  return wrap_rad_2pi(deg_to_rad(wrap_deg_360(compass_deg)));
}

/// NED angle psi / chi (rad, any range) -> compass degrees in [0, 360):
/// heading_deg = wrap(psi_rad * 180 / pi). -0.01 rad -> 359.43 deg; 2 pi - 1e-12 -> 359.99...
inline double ned_rad_to_compass_deg(double angle_rad) {
  return wrap_deg_360(rad_to_deg(angle_rad));
}

/// Velocity over ground in NED from speed and course: v_n = sog [cos chi, sin chi] (m/s, N, E).
inline Eigen::Vector2d course_velocity_n(double sog_mps, double cog_rad) {
  return {sog_mps * std::cos(cog_rad), sog_mps * std::sin(cog_rad)};
}

}  // namespace alongside::ais
