#pragma once
// Field validation of every wire type, before anything reaches an estimator (issue 4, "Bad
// input"). validate() returns the first bad field as a FieldError naming the field, the
// value and the accepted range; it never throws and never allocates.
//
// Rules (AIS units as in idl/alongside.idl; "n/a" = the field's 'not available' sentinel):
//   mmsi                      [100000000, 999999999] (9 digits; leading-zero MMSIs are group
//                             and coast-station identities, which send no position reports)
//   ais_class, enums          one of the declared values
//   source_time_ns            >= 0
//   navigation_status         0-14, or 15 n/a
//   rate_of_turn_deg_per_min  |rot| <= (127 / 4.733)^2 = 720.003, or -731.386 n/a (+-1e-3)
//   sog_kn                    [0, 102.2], or 102.3 n/a
//   longitude_deg             [-180, 180], or 181 n/a
//   latitude_deg              [-90, 90], or 91 n/a
//   cog_deg                   [0, 360), or 360 n/a (matched from above: [360, 360 + 1e-9])
//   true_heading_deg          [0, 360), or 511 n/a. AIS's own heading is an integer 0-359;
//                             at full precision every value below 360 is a real heading
//                             (359.6 deg is what psi = 6.276 rad publishes), so the check is
//                             < 360, not <= 359.
//   utc_second                0-59, or 60-63 n/a
//   manoeuvre_indicator       0 n/a, 1, 2
//   every double              finite (NaN and +-inf are rejected, sentinel fields included)
// Sentinels match within kSentinelTol (1e-9), so 1023 * 0.1 still reads as n/a; a value
// between the range and its sentinel (lat 90.5, SOG 102.25) is an error, not n/a.
// StaticVoyageData, OwnShipState and the SI link types: see the comments in validate.cc.

#include <cstdint>

#include "common/ais/messages.h"
#include "common/ais/result.h"

namespace alongside::ais {

/// 9 digits: [100000000, 999999999].
constexpr bool is_valid_mmsi(std::uint32_t mmsi) {
  return mmsi >= 100'000'000U && mmsi <= 999'999'999U;
}

// Sentinel predicates (n/a tests), for fields that validate() accepted.
bool is_rot_not_available(double rate_of_turn_deg_per_min);
bool is_sog_not_available(double sog_kn);
bool is_longitude_not_available(double longitude_deg);
bool is_latitude_not_available(double latitude_deg);
bool is_cog_not_available(double cog_deg);
bool is_heading_not_available(double true_heading_deg);

Validation validate(const PositionReport& report);
Validation validate(const StaticVoyageData& data);
Validation validate(const OwnShipState& state);
Validation validate(const ThrustCommand& command);
Validation validate(const StationSetpoint& setpoint);
Validation validate(const CoordinationStatus& status);

}  // namespace alongside::ais
