#pragma once
// AIS <-> SI: decode() validates a report and turns it into SI units and NED angles with
// std::optional for every 'not available' field; encode() goes the other way for the
// publishers (leader, vessel). Formulas in common/ais/units.h; ranges in validate.h.
//
//   sog_mps            = sog_kn * 1852 / 3600
//   cog_rad, heading_rad = compass_deg * pi / 180 in [0, 2 pi)  (NED: from north towards east)
//   rate_of_turn_radps = rot_deg_per_min * (pi / 180) / 60      (+ = to starboard = NED +r)
//   position           = WGS84 latitude/longitude in degrees, unchanged; the local NED
//                        plane is LocalNedFrame's job (common/ais/local_ned_frame.h)
//
// Neither throws: bad input comes back as a FieldError naming the field and the value.

#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "common/ais/messages.h"
#include "common/ais/result.h"

namespace alongside::ais {

/// AIS navigation status (ITU-R M.1371); 9-13 are reserved and pass through as numbers.
enum class NavigationStatus : std::uint8_t {
  kUnderWayUsingEngine = 0,
  kAtAnchor = 1,
  kNotUnderCommand = 2,
  kRestrictedManoeuvrability = 3,
  kConstrainedByDraught = 4,
  kMoored = 5,
  kAground = 6,
  kEngagedInFishing = 7,
  kUnderWaySailing = 8,
  kAisSart = 14,
};

/// WGS84 geodetic position on the ellipsoid, degrees (north and east positive).
struct GeoPoint {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  bool operator==(const GeoPoint&) const = default;
};

/// A PositionReport in SI / NED; std::nullopt where AIS said 'not available'.
struct PositionFix {
  std::uint32_t mmsi = 0;
  AisClass ais_class = AisClass::kA;
  std::uint64_t sequence_number = 0;
  std::int64_t source_time_ns = 0;
  std::optional<NavigationStatus> navigation_status;
  /// r, rad/s, + = turning to starboard. +-kRotMaxDegPerMin (AIS raw +-127, "more than 5 deg
  /// per 30 s, no turn indicator") decodes as +-0.2095 rad/s: a bound, not a measurement.
  std::optional<double> rate_of_turn_radps;
  /// Speed over ground, m/s, >= 0. 102.2 kn (52.58 m/s) means "that or more".
  std::optional<double> sog_mps;
  bool position_accuracy_high = false;
  /// Both coordinates, or none: a report with either one n/a has no position (OpenCPN).
  std::optional<GeoPoint> position;
  /// Course over ground chi, rad in [0, 2 pi), NED (from north towards east).
  std::optional<double> cog_rad;
  /// True heading psi, rad in [0, 2 pi), NED. Unwrap before an observer (model/angles.h).
  std::optional<double> heading_rad;
  /// 0-59; AIS's 60 (n/a), 61 (manual), 62 (dead reckoning), 63 (inoperative) are nullopt.
  std::optional<std::uint8_t> utc_second;
  /// Manoeuvre indicator: false = 1 (none), true = 2 (special), nullopt = 0 (n/a).
  std::optional<bool> special_manoeuvre;
  bool raim = false;

  bool operator==(const PositionFix&) const = default;
};

/// validate(report), then converts. Never throws.
Result<PositionFix> decode(const PositionReport& report);

/// SI -> AIS units, nullopt -> sentinel. Angles are wrapped into [0, 360) deg and longitude
/// into [-180, 180]; SOG above 102.2 kn is sent as 102.2 ("or more"), |ROT| above 720.003
/// deg/min as +-720.003 (AIS's raw +-127). Errors (field named "PositionFix.<field>"): an
/// invalid MMSI or class, a negative source time, a non-finite value, a negative SOG, a
/// latitude outside [-90, 90], a navigation status above 14 or a UTC second above 59 (use
/// nullopt for n/a). What encode() returns always passes validate().
Result<PositionReport> encode(const PositionFix& fix);

/// An OwnShipState in SI: the position part as PositionFix, plus the measured body velocity.
struct OwnShipFix {
  PositionFix position;
  /// [u, v] (surge, sway), m/s, body frame (x forward, y starboard); nullopt if not measured.
  std::optional<Eigen::Vector2d> velocity_uv_b_mps;
  /// r, rad/s, + = to starboard; nullopt if not measured.
  std::optional<double> yaw_rate_radps;

  bool operator==(const OwnShipFix&) const = default;
};

/// validate(state), then converts. Never throws.
Result<OwnShipFix> decode(const OwnShipState& state);
/// As encode(PositionFix); an unmeasured velocity is sent as 0 with its flag false.
Result<OwnShipState> encode(const OwnShipFix& fix);

/// The UTC second (0-59) of a time in ns since the Unix epoch (floor, also before 1970).
std::uint8_t utc_second_of(std::int64_t time_ns);

/// Hull size and where the GNSS antenna (the AIS reference point) sits on it.
struct HullGeometry {
  double length_m = 0.0;  ///< to_bow + to_stern
  double beam_m = 0.0;    ///< to_port + to_starboard
  /// Hull centre relative to the antenna in the body frame (x forward, y starboard), m:
  /// [(to_bow - to_stern) / 2, (to_starboard - to_port) / 2]. The centre's position is
  /// p_centre_n = p_antenna_n + R(psi) [x, y].
  Eigen::Vector2d antenna_to_centre_b_m = Eigen::Vector2d::Zero();
};

/// Hull geometry from a StaticVoyageData that passed validate(); nullopt if any of the four
/// dimensions is 0 (n/a). 511 / 63 ("or more") are taken at face value.
std::optional<HullGeometry> hull_geometry(const StaticVoyageData& data);
/// Draught in m from a StaticVoyageData that passed validate(); nullopt for 0 (n/a).
std::optional<double> draught_m(const StaticVoyageData& data);

}  // namespace alongside::ais
