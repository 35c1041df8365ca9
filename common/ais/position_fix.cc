#include "common/ais/position_fix.h"

#include <algorithm>
#include <cmath>

#include "common/ais/units.h"
#include "common/ais/validate.h"

namespace alongside::ais {
namespace {

PositionFix decode_valid(const PositionReport& r) {
  PositionFix fix;
  fix.mmsi = r.mmsi;
  fix.ais_class = r.ais_class;
  fix.sequence_number = r.sequence_number;
  fix.source_time_ns = r.source_time_ns;
  if (r.navigation_status != kNavigationStatusNotAvailable) {
    fix.navigation_status = static_cast<NavigationStatus>(r.navigation_status);
  }
  if (!is_rot_not_available(r.rate_of_turn_deg_per_min)) {
    fix.rate_of_turn_radps = deg_per_min_to_radps(r.rate_of_turn_deg_per_min);
  }
  if (!is_sog_not_available(r.sog_kn)) fix.sog_mps = knots_to_mps(r.sog_kn);
  fix.position_accuracy_high = r.position_accuracy_high;
  if (!is_latitude_not_available(r.latitude_deg) && !is_longitude_not_available(r.longitude_deg)) {
    fix.position = GeoPoint{r.latitude_deg, r.longitude_deg};
  }
  if (!is_cog_not_available(r.cog_deg)) fix.cog_rad = compass_deg_to_ned_rad(r.cog_deg);
  if (!is_heading_not_available(r.true_heading_deg)) {
    fix.heading_rad = compass_deg_to_ned_rad(r.true_heading_deg);
  }
  if (r.utc_second < kUtcSecondNotAvailable) fix.utc_second = r.utc_second;
  if (r.manoeuvre_indicator != kManoeuvreNotAvailable) {
    fix.special_manoeuvre = r.manoeuvre_indicator == 2;
  }
  fix.raim = r.raim;
  return fix;
}

FieldError non_finite(std::string_view field, double value) {
  return FieldError{field, value, "a finite number"};
}

}  // namespace

Result<PositionFix> decode(const PositionReport& report) {
  if (auto v = validate(report); !v) return v.error();
  return decode_valid(report);
}

Result<PositionReport> encode(const PositionFix& fix) {
  PositionReport r;
  if (!is_valid_mmsi(fix.mmsi)) {
    return FieldError{"PositionFix.mmsi", static_cast<double>(fix.mmsi),
                      "9 digits, [100000000, 999999999]"};
  }
  r.mmsi = fix.mmsi;
  if (fix.ais_class != AisClass::kA && fix.ais_class != AisClass::kB) {
    return FieldError{"PositionFix.ais_class", static_cast<double>(fix.ais_class),
                      "0 (A) or 1 (B)"};
  }
  r.ais_class = fix.ais_class;
  r.sequence_number = fix.sequence_number;
  if (fix.source_time_ns < 0) {
    return FieldError{"PositionFix.source_time_ns", static_cast<double>(fix.source_time_ns),
                      "ns since the Unix epoch, >= 0"};
  }
  r.source_time_ns = fix.source_time_ns;

  r.navigation_status = kNavigationStatusNotAvailable;
  if (fix.navigation_status) {
    const auto status = static_cast<std::uint8_t>(*fix.navigation_status);
    if (status > 14) {
      return FieldError{"PositionFix.navigation_status", static_cast<double>(status),
                        "0-14 (nullopt for n/a)"};
    }
    r.navigation_status = status;
  }

  r.rate_of_turn_deg_per_min = kRotNotAvailableDegPerMin;
  if (fix.rate_of_turn_radps) {
    if (!std::isfinite(*fix.rate_of_turn_radps)) {
      return non_finite("PositionFix.rate_of_turn_radps", *fix.rate_of_turn_radps);
    }
    r.rate_of_turn_deg_per_min = std::clamp(radps_to_deg_per_min(*fix.rate_of_turn_radps),
                                            -kRotMaxDegPerMin, kRotMaxDegPerMin);
  }

  r.sog_kn = kSogNotAvailableKn;
  if (fix.sog_mps) {
    if (!std::isfinite(*fix.sog_mps)) return non_finite("PositionFix.sog_mps", *fix.sog_mps);
    if (*fix.sog_mps < 0.0) {
      return FieldError{"PositionFix.sog_mps", *fix.sog_mps, ">= 0 m/s (a speed, not a velocity)"};
    }
    r.sog_kn = std::min(mps_to_knots(*fix.sog_mps), kSogMaxKn);
  }

  r.position_accuracy_high = fix.position_accuracy_high;
  r.latitude_deg = kLatitudeNotAvailableDeg;
  r.longitude_deg = kLongitudeNotAvailableDeg;
  if (fix.position) {
    const double lat = fix.position->latitude_deg;
    const double lon = fix.position->longitude_deg;
    if (!(std::isfinite(lat) && lat >= -90.0 && lat <= 90.0)) {
      return FieldError{"PositionFix.position.latitude_deg", lat, "[-90, 90] deg"};
    }
    if (!std::isfinite(lon)) return non_finite("PositionFix.position.longitude_deg", lon);
    r.latitude_deg = lat;
    // remainder() gives [-180, 180]; keep +180 rather than turn it into -180.
    r.longitude_deg = (lon >= -180.0 && lon <= 180.0) ? lon : std::remainder(lon, 360.0);
  }

  r.cog_deg = kCogNotAvailableDeg;
  if (fix.cog_rad) {
    if (!std::isfinite(*fix.cog_rad)) return non_finite("PositionFix.cog_rad", *fix.cog_rad);
    r.cog_deg = ned_rad_to_compass_deg(*fix.cog_rad);
  }
  r.true_heading_deg = kHeadingNotAvailableDeg;
  if (fix.heading_rad) {
    if (!std::isfinite(*fix.heading_rad)) {
      return non_finite("PositionFix.heading_rad", *fix.heading_rad);
    }
    r.true_heading_deg = ned_rad_to_compass_deg(*fix.heading_rad);
  }

  r.utc_second = kUtcSecondNotAvailable;
  if (fix.utc_second) {
    if (*fix.utc_second > 59) {
      return FieldError{"PositionFix.utc_second", static_cast<double>(*fix.utc_second),
                        "0-59 (nullopt for n/a)"};
    }
    r.utc_second = *fix.utc_second;
  }
  r.manoeuvre_indicator = kManoeuvreNotAvailable;
  if (fix.special_manoeuvre) r.manoeuvre_indicator = *fix.special_manoeuvre ? 2 : 1;
  r.raim = fix.raim;
  return r;
}

Result<OwnShipFix> decode(const OwnShipState& state) {
  if (auto v = validate(state); !v) return v.error();
  OwnShipFix fix;
  fix.position = decode_valid(state.position);
  if (state.linear_velocity_valid) {
    fix.velocity_uv_b_mps = Eigen::Vector2d(state.surge_mps, state.sway_mps);
  }
  if (state.yaw_rate_valid) fix.yaw_rate_radps = state.yaw_rate_radps;
  return fix;
}

Result<OwnShipState> encode(const OwnShipFix& fix) {
  auto position = encode(fix.position);
  if (!position) return position.error();
  OwnShipState state;
  state.position = std::move(position).value();
  if (fix.velocity_uv_b_mps) {
    const Eigen::Vector2d& uv = *fix.velocity_uv_b_mps;
    if (!std::isfinite(uv.x())) return non_finite("OwnShipFix.velocity_uv_b_mps.u", uv.x());
    if (!std::isfinite(uv.y())) return non_finite("OwnShipFix.velocity_uv_b_mps.v", uv.y());
    state.linear_velocity_valid = true;
    state.surge_mps = uv.x();
    state.sway_mps = uv.y();
  }
  if (fix.yaw_rate_radps) {
    if (!std::isfinite(*fix.yaw_rate_radps)) {
      return non_finite("OwnShipFix.yaw_rate_radps", *fix.yaw_rate_radps);
    }
    state.yaw_rate_valid = true;
    state.yaw_rate_radps = *fix.yaw_rate_radps;
  }
  return state;
}

std::uint8_t utc_second_of(std::int64_t time_ns) {
  constexpr std::int64_t kNsPerSecond = 1'000'000'000;
  std::int64_t seconds = time_ns / kNsPerSecond;
  if (time_ns % kNsPerSecond < 0) --seconds;  // floor for times before the epoch
  std::int64_t second = seconds % 60;
  if (second < 0) second += 60;
  return static_cast<std::uint8_t>(second);
}

std::optional<HullGeometry> hull_geometry(const StaticVoyageData& d) {
  if (d.to_bow_m == 0 || d.to_stern_m == 0 || d.to_port_m == 0 || d.to_starboard_m == 0) {
    return std::nullopt;
  }
  const double bow = d.to_bow_m;
  const double stern = d.to_stern_m;
  const double port = d.to_port_m;
  const double starboard = d.to_starboard_m;
  HullGeometry hull;
  hull.length_m = bow + stern;
  hull.beam_m = port + starboard;
  hull.antenna_to_centre_b_m = Eigen::Vector2d((bow - stern) / 2.0, (starboard - port) / 2.0);
  return hull;
}

std::optional<double> draught_m(const StaticVoyageData& d) {
  if (d.draught_m == 0.0) return std::nullopt;
  return d.draught_m;
}

}  // namespace alongside::ais
