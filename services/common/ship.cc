#include "services/common/ship.h"

#include <cmath>

#include "common/ais/units.h"

namespace alongside::service {

ais::PositionFix position_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                              std::uint32_t mmsi, std::uint64_t sequence_number,
                              std::int64_t source_time_ns, ais::NavigationStatus status) {
  ais::PositionFix fix;
  fix.mmsi = mmsi;
  fix.ais_class = ais::AisClass::kA;
  fix.sequence_number = sequence_number;
  fix.source_time_ns = source_time_ns;
  fix.navigation_status = status;
  fix.rate_of_turn_radps = x.nu_b.z();
  const Eigen::Vector3d eta_dot_n = x.eta_dot_n();
  const double sog_mps = eta_dot_n.head<2>().norm();
  fix.sog_mps = sog_mps;
  fix.position_accuracy_high = true;
  const ais::GeoPoint point = frame.to_geodetic_2d(x.eta_n.head<2>());
  fix.position = point;
  if (sog_mps >= kCourseMinSpeedMps) {
    const double chi_frame_rad = std::atan2(eta_dot_n.y(), eta_dot_n.x());
    fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(point, chi_frame_rad));
  }
  fix.heading_rad = ais::wrap_rad_2pi(frame.heading_at(point, x.eta_n.z()));
  fix.utc_second = ais::utc_second_of(source_time_ns);
  fix.special_manoeuvre = false;
  fix.raim = false;
  return fix;
}

ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, const Hull& hull,
                                         std::uint64_t sequence_number,
                                         std::int64_t source_time_ns) {
  ais::StaticVoyageData d;
  d.mmsi = ship.mmsi;
  d.ais_class = ais::AisClass::kA;
  d.sequence_number = sequence_number;
  d.source_time_ns = source_time_ns;
  d.imo = 0;
  d.call_sign = ship.call_sign;
  d.name = ship.name;
  d.ship_type = hull.ship_type;
  d.to_bow_m = hull.to_bow_m;
  d.to_stern_m = hull.to_stern_m;
  d.to_port_m = hull.to_port_m;
  d.to_starboard_m = hull.to_starboard_m;
  d.epfd_type = 1;
  return d;
}

}  // namespace alongside::service
