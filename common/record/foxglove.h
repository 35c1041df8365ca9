#pragma once
// Foxglove views of the fleet for alongside-record (issue 8): foxglove.LocationFix (the Map
// panel) and foxglove.SceneUpdate (the 3D panel), built from the Foxglove published schemas
// in idl/foxglove/ (https://docs.foxglove.dev/docs/sdk/schemas).
//
// Scene frame "fleet_enu" (kSceneFrame): the fleet's local tangent plane at its WGS84 origin
// as ENU, x east, y north, z up, metres, because Foxglove's 3D panel is z-up and right-handed.
// Our local frame elsewhere is NED (common/ais LocalNedFrame), so a pose arrives here as
// (north_m, east_m, compass heading) and is turned into ENU in this one file:
//   x_enu = east_m,  y_enu = north_m,  yaw_enu = pi/2 - heading_rad   (enu_yaw_rad()).
// Compass heading is clockwise from true north; ENU yaw is counter-clockwise from east, so
// north (heading 0) -> yaw pi/2, east (heading pi/2) -> yaw 0.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "foxglove/LocationFix.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace alongside::record {

/// The 3D scene's frame: ENU at the fleet origin (x east, y north, z up), metres.
inline constexpr std::string_view kSceneFrame = "fleet_enu";

/// Hull size used when AIS says n/a (0) or the value is not finite, m. A supply vessel's size.
inline constexpr double kDefaultLengthM = 80.0;
inline constexpr double kDefaultBeamM = 18.0;
/// Height of the hull box drawn, m (not in AIS: only for the picture).
inline constexpr double kHullHeightM = 4.0;

/// Compass heading (rad, clockwise from true north) -> ENU yaw (rad, counter-clockwise from
/// +x = east) wrapped to (-pi, pi]. The one place this conversion happens.
double enu_yaw_rad(double heading_rad);

/// A fix for the Map panel; nullopt when latitude or longitude is n/a (AIS 91 / 181), out of
/// range or not finite. Altitude 0, covariance UNKNOWN. timestamp = source_time_ns.
std::optional<foxglove::LocationFix> location_fix(double latitude_deg, double longitude_deg,
                                                  std::int64_t source_time_ns,
                                                  std::string_view frame_id);

enum class SceneRole { kLeader, kVessel, kTraffic };
/// "leader", "vessel", "traffic".
std::string_view scene_role_name(SceneRole role);

/// One ship's pose and AIS dimensions. The position is the AIS antenna (GNSS reference point)
/// in the fleet's local NED plane.
struct ScenePose {
  std::uint32_t mmsi = 0;
  std::string name;      ///< shown in the label; empty: the MMSI only
  double north_m = 0.0;  ///< antenna, north of the fleet origin, m
  double east_m = 0.0;   ///< antenna, east of the fleet origin, m
  /// Compass heading, rad, clockwise from true north; not finite: n/a (no arrow, hull drawn
  /// north-up, label says so).
  double heading_rad = 0.0;
  double length_m = 0.0;  ///< overall length (AIS to_bow + to_stern); <= 0 or not finite: n/a
  double beam_m = 0.0;    ///< beam (AIS to_port + to_starboard); <= 0 or not finite: n/a
  /// Antenna to bow / to port side, m; n/a (<= 0, not finite, or beyond the hull): the antenna
  /// is taken at the hull's centre.
  double to_bow_m = 0.0;
  double to_port_m = 0.0;
  std::int64_t source_time_ns = 0;  ///< ns since the Unix epoch, the entity's timestamp
  SceneRole role = SceneRole::kVessel;
};

/// One entity per ship (id "ship/<mmsi>", frame kSceneFrame, metadata mmsi / role / name):
/// a cube for the hull (AIS dimensions, kDefault* when n/a, centred from the antenna offsets),
/// an arrow along the heading from the antenna, and a billboard text label "name (mmsi)".
/// Colours by role: leader blue, vessel orange, traffic grey.
foxglove::SceneUpdate scene_update(const std::vector<ScenePose>& poses);

}  // namespace alongside::record
