#pragma once
// What a simulated ship says about itself on AIS, shared by alongside-leader and
// alongside-vessel: its position fix from the plant state, and its static data.
// DDS-free and logging-free (the processes' *_core libraries build on it).
//
// position_fix(x, frame, ...) in SI / NED of `frame` (the scenario's local NED plane):
//   position       = frame.to_geodetic_2d([N, E])
//   SOG            = |[N_dot, E_dot]|,  eta_dot_n = R(psi) nu_b
//   COG            = atan2(E_dot, N_dot), rotated to true north at the ship (heading_at);
//                    n/a below kCourseMinSpeedMps, where a course means nothing
//   true heading   = psi, rotated to true north at the ship
//   ROT            = r = nu_b[2] (rad/s, + to starboard)
//   UTC second     = of source_time_ns
// Class A, no special manoeuvre, high position accuracy (a simulated fix is exact), no RAIM.

#include <cstdint>
#include <string>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/ais/position_fix.h"
#include "common/model/plant.h"

namespace alongside::service {

/// Below this speed over ground (m/s) the course is reported n/a.
inline constexpr double kCourseMinSpeedMps = 1e-4;

/// Who the ship is on AIS.
struct ShipIdentity {
  std::uint32_t mmsi = 0;
  std::string name;
  std::string call_sign;
};

/// Hull and type in AIS message 5: distances from the AIS reference point (the point the
/// plant moves), m, and the ITU ship type.
struct Hull {
  std::uint8_t ship_type = 0;
  std::uint16_t to_bow_m = 0;
  std::uint16_t to_stern_m = 0;
  std::uint8_t to_port_m = 0;
  std::uint8_t to_starboard_m = 0;
};

/// The AIS class A position fix of a ship in state x (see the header comment).
ais::PositionFix position_fix(const model::VesselState& x, const ais::LocalNedFrame& frame,
                              std::uint32_t mmsi, std::uint64_t sequence_number,
                              std::int64_t source_time_ns, ais::NavigationStatus status);

/// AIS message 5 for a ship: class A, EPFD 1 (GPS), IMO, ETA, draught and destination n/a.
ais::StaticVoyageData static_voyage_data(const ShipIdentity& ship, const Hull& hull,
                                         std::uint64_t sequence_number,
                                         std::int64_t source_time_ns);

}  // namespace alongside::service
