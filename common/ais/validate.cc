#include "common/ais/validate.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>

namespace alongside::ais {
namespace {

using std::string_view;

// Field names as literals, per type, so a FieldError can point at static storage.
struct PositionFieldNames {
  string_view mmsi, ais_class, source_time_ns, navigation_status, rate_of_turn, sog, longitude,
      latitude, cog, heading, utc_second, manoeuvre;
};
constexpr PositionFieldNames kReportNames{"PositionReport.mmsi",
                                          "PositionReport.ais_class",
                                          "PositionReport.source_time_ns",
                                          "PositionReport.navigation_status",
                                          "PositionReport.rate_of_turn_deg_per_min",
                                          "PositionReport.sog_kn",
                                          "PositionReport.longitude_deg",
                                          "PositionReport.latitude_deg",
                                          "PositionReport.cog_deg",
                                          "PositionReport.true_heading_deg",
                                          "PositionReport.utc_second",
                                          "PositionReport.manoeuvre_indicator"};
constexpr PositionFieldNames kOwnShipNames{"OwnShipState.mmsi",
                                           "OwnShipState.ais_class",
                                           "OwnShipState.source_time_ns",
                                           "OwnShipState.navigation_status",
                                           "OwnShipState.rate_of_turn_deg_per_min",
                                           "OwnShipState.sog_kn",
                                           "OwnShipState.longitude_deg",
                                           "OwnShipState.latitude_deg",
                                           "OwnShipState.cog_deg",
                                           "OwnShipState.true_heading_deg",
                                           "OwnShipState.utc_second",
                                           "OwnShipState.manoeuvre_indicator"};

constexpr string_view kMmsiRange = "9 digits, [100000000, 999999999]";
constexpr string_view kAisClassRange = "0 (A) or 1 (B)";
constexpr string_view kTimeRange = "ns since the Unix epoch, >= 0";

bool near(double value, double sentinel, double tol) { return std::abs(value - sentinel) <= tol; }

std::optional<FieldError> check_mmsi(string_view field, std::uint32_t mmsi) {
  if (is_valid_mmsi(mmsi)) return std::nullopt;
  return FieldError{field, static_cast<double>(mmsi), kMmsiRange};
}

std::optional<FieldError> check_time(string_view field, std::int64_t time_ns) {
  if (time_ns >= 0) return std::nullopt;
  return FieldError{field, static_cast<double>(time_ns), kTimeRange};
}

/// Finite and in [lo, hi].
std::optional<FieldError> check_closed(string_view field, double value, double lo, double hi,
                                       string_view expected) {
  if (std::isfinite(value) && value >= lo && value <= hi) return std::nullopt;
  return FieldError{field, value, expected};
}

std::optional<FieldError> check_finite(string_view field, double value) {
  if (std::isfinite(value)) return std::nullopt;
  return FieldError{field, value, "a finite number"};
}

template <typename Enum>
std::optional<FieldError> check_enum(string_view field, Enum value, Enum last,
                                     string_view expected) {
  const auto raw = static_cast<std::uint32_t>(value);
  if (raw <= static_cast<std::uint32_t>(last)) return std::nullopt;
  return FieldError{field, static_cast<double>(raw), expected};
}

/// Strings in the AIS six-bit set: ASCII 0x20 (space) to 0x5F ('_'), at most max_length.
std::optional<FieldError> check_six_bit(string_view field, const std::string& text,
                                        std::size_t max_length, string_view expected) {
  if (text.size() > max_length)
    return FieldError{field, static_cast<double>(text.size()), expected};
  for (const char c : text) {
    const auto code = static_cast<unsigned char>(c);
    if (code < 0x20 || code > 0x5F) return FieldError{field, static_cast<double>(code), expected};
  }
  return std::nullopt;
}

std::optional<FieldError> check_position_fields(const PositionReport& r,
                                                const PositionFieldNames& n) {
  if (auto e = check_mmsi(n.mmsi, r.mmsi)) return e;
  if (auto e = check_enum(n.ais_class, r.ais_class, AisClass::kB, kAisClassRange)) return e;
  if (auto e = check_time(n.source_time_ns, r.source_time_ns)) return e;
  if (r.navigation_status > kNavigationStatusNotAvailable) {
    return FieldError{n.navigation_status, static_cast<double>(r.navigation_status),
                      "0-14, or 15 (n/a)"};
  }
  if (!is_rot_not_available(r.rate_of_turn_deg_per_min)) {
    if (auto e = check_closed(n.rate_of_turn, r.rate_of_turn_deg_per_min,
                              -kRotMaxDegPerMin - kSentinelTol, kRotMaxDegPerMin + kSentinelTol,
                              "[-720.003, 720.003] deg/min, or -731.386 (n/a)")) {
      return e;
    }
  }
  if (!is_sog_not_available(r.sog_kn)) {
    if (auto e = check_closed(n.sog, r.sog_kn, 0.0, kSogMaxKn, "[0, 102.2] kn, or 102.3 (n/a)")) {
      return e;
    }
  }
  if (!is_longitude_not_available(r.longitude_deg)) {
    if (auto e = check_closed(n.longitude, r.longitude_deg, -180.0, 180.0,
                              "[-180, 180] deg, or 181 (n/a)")) {
      return e;
    }
  }
  if (!is_latitude_not_available(r.latitude_deg)) {
    if (auto e =
            check_closed(n.latitude, r.latitude_deg, -90.0, 90.0, "[-90, 90] deg, or 91 (n/a)")) {
      return e;
    }
  }
  if (!is_cog_not_available(r.cog_deg)) {
    if (!(std::isfinite(r.cog_deg) && r.cog_deg >= 0.0 && r.cog_deg < 360.0)) {
      return FieldError{n.cog, r.cog_deg, "[0, 360) deg, or 360 (n/a)"};
    }
  }
  if (!is_heading_not_available(r.true_heading_deg)) {
    if (!(std::isfinite(r.true_heading_deg) && r.true_heading_deg >= 0.0 &&
          r.true_heading_deg < 360.0)) {
      return FieldError{n.heading, r.true_heading_deg, "[0, 360) deg, or 511 (n/a)"};
    }
  }
  if (r.utc_second > 63) {
    return FieldError{n.utc_second, static_cast<double>(r.utc_second), "0-59, or 60-63 (n/a)"};
  }
  if (r.manoeuvre_indicator > 2) {
    return FieldError{n.manoeuvre, static_cast<double>(r.manoeuvre_indicator),
                      "0 (n/a), 1 (none) or 2 (special)"};
  }
  return std::nullopt;
}

Validation to_validation(std::optional<FieldError> error) {
  if (error) return *error;
  return Valid{};
}

}  // namespace

std::string FieldError::message() const {
  char number[32];
  const auto [end, ec] = std::to_chars(number, number + sizeof(number), value);
  std::string text;
  text.reserve(field.size() + expected.size() + 48);
  text.append(field).append(" = ");
  if (ec == std::errc{}) {
    text.append(number, end);
  } else {
    text.append("?");
  }
  text.append(": expected ").append(expected);
  return text;
}

bool is_rot_not_available(double rate_of_turn_deg_per_min) {
  return near(rate_of_turn_deg_per_min, kRotNotAvailableDegPerMin, kRotSentinelTolDegPerMin);
}
bool is_sog_not_available(double sog_kn) { return near(sog_kn, kSogNotAvailableKn, kSentinelTol); }
bool is_longitude_not_available(double longitude_deg) {
  return near(longitude_deg, kLongitudeNotAvailableDeg, kSentinelTol);
}
bool is_latitude_not_available(double latitude_deg) {
  return near(latitude_deg, kLatitudeNotAvailableDeg, kSentinelTol);
}
// From above only: 360 - 1e-12 is a valid course a hair west of north.
bool is_cog_not_available(double cog_deg) {
  return cog_deg >= kCogNotAvailableDeg && cog_deg <= kCogNotAvailableDeg + kSentinelTol;
}
bool is_heading_not_available(double true_heading_deg) {
  return near(true_heading_deg, kHeadingNotAvailableDeg, kSentinelTol);
}

Validation validate(const PositionReport& report) {
  return to_validation(check_position_fields(report, kReportNames));
}

// OwnShipState: the position fields as PositionReport; the body velocity must be finite
// (whether or not its flag says it was measured: a publisher writes 0 when it was not).
Validation validate(const OwnShipState& state) {
  if (auto e = check_position_fields(state.position, kOwnShipNames)) return *e;
  if (auto e = check_finite("OwnShipState.surge_mps", state.surge_mps)) return *e;
  if (auto e = check_finite("OwnShipState.sway_mps", state.sway_mps)) return *e;
  if (auto e = check_finite("OwnShipState.yaw_rate_radps", state.yaw_rate_radps)) return *e;
  return Valid{};
}

// StaticVoyageData: IMO 0 (n/a) or 7 digits; strings within AIS's lengths and six-bit set;
// dimensions within their bit widths (bow/stern 9 bits, port/starboard 6 bits); EPFD 0-15;
// ETA month 0-12, day 0-31, hour 0-24, minute 0-60 (the top and 0 values are n/a); draught
// [0, 25.5] m. Ship type is not checked: every octet is defined or reserved by ITU-R M.1371.
Validation validate(const StaticVoyageData& d) {
  if (auto e = check_mmsi("StaticVoyageData.mmsi", d.mmsi)) return *e;
  if (auto e =
          check_enum("StaticVoyageData.ais_class", d.ais_class, AisClass::kB, kAisClassRange)) {
    return *e;
  }
  if (auto e = check_time("StaticVoyageData.source_time_ns", d.source_time_ns)) return *e;
  if (d.imo != 0 && (d.imo < 1'000'000U || d.imo > 9'999'999U)) {
    return FieldError{"StaticVoyageData.imo", static_cast<double>(d.imo),
                      "0 (n/a) or 7 digits, [1000000, 9999999]"};
  }
  if (auto e = check_six_bit("StaticVoyageData.call_sign", d.call_sign, 7,
                             "<= 7 characters of the AIS six-bit set (ASCII 0x20-0x5F)")) {
    return *e;
  }
  if (auto e = check_six_bit("StaticVoyageData.name", d.name, 20,
                             "<= 20 characters of the AIS six-bit set (ASCII 0x20-0x5F)")) {
    return *e;
  }
  if (d.to_bow_m > 511) {
    return FieldError{"StaticVoyageData.to_bow_m", static_cast<double>(d.to_bow_m),
                      "0 (n/a) to 511 m"};
  }
  if (d.to_stern_m > 511) {
    return FieldError{"StaticVoyageData.to_stern_m", static_cast<double>(d.to_stern_m),
                      "0 (n/a) to 511 m"};
  }
  if (d.to_port_m > 63) {
    return FieldError{"StaticVoyageData.to_port_m", static_cast<double>(d.to_port_m),
                      "0 (n/a) to 63 m"};
  }
  if (d.to_starboard_m > 63) {
    return FieldError{"StaticVoyageData.to_starboard_m", static_cast<double>(d.to_starboard_m),
                      "0 (n/a) to 63 m"};
  }
  if (d.epfd_type > 15) {
    return FieldError{"StaticVoyageData.epfd_type", static_cast<double>(d.epfd_type), "0-15"};
  }
  if (d.eta_month > 12) {
    return FieldError{"StaticVoyageData.eta_month", static_cast<double>(d.eta_month),
                      "1-12, or 0 (n/a)"};
  }
  if (d.eta_day > 31) {
    return FieldError{"StaticVoyageData.eta_day", static_cast<double>(d.eta_day),
                      "1-31, or 0 (n/a)"};
  }
  if (d.eta_hour > 24) {
    return FieldError{"StaticVoyageData.eta_hour", static_cast<double>(d.eta_hour),
                      "0-23, or 24 (n/a)"};
  }
  if (d.eta_minute > 60) {
    return FieldError{"StaticVoyageData.eta_minute", static_cast<double>(d.eta_minute),
                      "0-59, or 60 (n/a)"};
  }
  if (auto e = check_closed("StaticVoyageData.draught_m", d.draught_m, 0.0, 25.5,
                            "(0, 25.5] m, or 0 (n/a)")) {
    return *e;
  }
  if (auto e = check_six_bit("StaticVoyageData.destination", d.destination, 20,
                             "<= 20 characters of the AIS six-bit set (ASCII 0x20-0x5F)")) {
    return *e;
  }
  return Valid{};
}

// ThrustCommand: valid vessel MMSI, source time >= 0, a positive validity window, finite
// force and moment (saturation is the vessel's job, not a reason to drop).
Validation validate(const ThrustCommand& c) {
  if (auto e = check_mmsi("ThrustCommand.vessel_mmsi", c.vessel_mmsi)) return *e;
  if (auto e = check_time("ThrustCommand.source_time_ns", c.source_time_ns)) return *e;
  if (c.valid_for_ns <= 0) {
    return FieldError{"ThrustCommand.valid_for_ns", static_cast<double>(c.valid_for_ns), "> 0 ns"};
  }
  if (auto e = check_time("ThrustCommand.leader_report_time_ns", c.leader_report_time_ns)) {
    return *e;
  }
  if (auto e = check_time("ThrustCommand.own_state_time_ns", c.own_state_time_ns)) return *e;
  if (auto e = check_finite("ThrustCommand.force_x_n", c.force_x_n)) return *e;
  if (auto e = check_finite("ThrustCommand.force_y_n", c.force_y_n)) return *e;
  if (auto e = check_finite("ThrustCommand.moment_z_nm", c.moment_z_nm)) return *e;
  return Valid{};
}

// StationSetpoint: the scenario schema's ranges (common/config/scenario.proto, Reference):
// d in [0, 1e4] m, gamma and alpha in [-pi, pi] rad. Scheme / feedback kUnspecified means
// "keep the current one".
Validation validate(const StationSetpoint& s) {
  constexpr double kPi = std::numbers::pi;
  if (auto e = check_mmsi("StationSetpoint.vessel_mmsi", s.vessel_mmsi)) return *e;
  if (auto e = check_mmsi("StationSetpoint.leader_mmsi", s.leader_mmsi)) return *e;
  if (auto e = check_time("StationSetpoint.source_time_ns", s.source_time_ns)) return *e;
  if (auto e = check_closed("StationSetpoint.distance_m", s.distance_m, 0.0, 1e4, "[0, 10000] m")) {
    return *e;
  }
  if (auto e =
          check_closed("StationSetpoint.bearing_rad", s.bearing_rad, -kPi, kPi, "[-pi, pi] rad")) {
    return *e;
  }
  if (auto e = check_closed("StationSetpoint.heading_offset_rad", s.heading_offset_rad, -kPi, kPi,
                            "[-pi, pi] rad")) {
    return *e;
  }
  if (auto e = check_enum("StationSetpoint.scheme", s.scheme, Scheme::kVirtualVehicle,
                          "0 (unspecified), 1 (observer-controller) or 2 (virtual vehicle)")) {
    return *e;
  }
  if (auto e = check_enum("StationSetpoint.feedback", s.feedback, Feedback::kOutput,
                          "0 (unspecified), 1 (state) or 2 (output)")) {
    return *e;
  }
  if (auto e = check_enum("StationSetpoint.action", s.action, StationAction::kBreakAway,
                          "0 (set station), 1 (switch scheme), 2 (approach) or 3 (break away)")) {
    return *e;
  }
  if (s.action == StationAction::kSwitchScheme && s.scheme == Scheme::kUnspecified) {
    return FieldError{"StationSetpoint.scheme", 0.0,
                      "1 (observer-controller) or 2 (virtual vehicle) with action 1 (switch "
                      "scheme)"};
  }
  return Valid{};
}

// CoordinationStatus: MMSIs, enums, every double finite, heading error in [-pi, pi], report
// age and rate >= 0, saturation fraction in [0, 1].
Validation validate(const CoordinationStatus& s) {
  constexpr double kPi = std::numbers::pi;
  constexpr double kMax = std::numeric_limits<double>::max();
  if (auto e = check_mmsi("CoordinationStatus.vessel_mmsi", s.vessel_mmsi)) return *e;
  if (auto e = check_mmsi("CoordinationStatus.leader_mmsi", s.leader_mmsi)) return *e;
  if (auto e = check_time("CoordinationStatus.source_time_ns", s.source_time_ns)) return *e;
  if (auto e = check_enum("CoordinationStatus.mode", s.mode, CoordinationMode::kReentering,
                          "0-5 (CoordinationMode)")) {
    return *e;
  }
  if (auto e = check_enum("CoordinationStatus.scheme", s.scheme, Scheme::kVirtualVehicle,
                          "0 (unspecified), 1 (observer-controller) or 2 (virtual vehicle)")) {
    return *e;
  }
  if (auto e = check_enum("CoordinationStatus.feedback", s.feedback, Feedback::kOutput,
                          "0 (unspecified), 1 (state) or 2 (output)")) {
    return *e;
  }
  if (auto e = check_finite("CoordinationStatus.along_error_m", s.along_error_m)) return *e;
  if (auto e = check_finite("CoordinationStatus.across_error_m", s.across_error_m)) return *e;
  if (auto e = check_closed("CoordinationStatus.heading_error_rad", s.heading_error_rad, -kPi, kPi,
                            "[-pi, pi] rad")) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.reference_distance_m", s.reference_distance_m, 0.0,
                            1e4, "[0, 10000] m")) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.reference_bearing_rad", s.reference_bearing_rad,
                            -kPi, kPi, "[-pi, pi] rad")) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.reference_heading_offset_rad",
                            s.reference_heading_offset_rad, -kPi, kPi, "[-pi, pi] rad")) {
    return *e;
  }
  if (auto e = check_finite("CoordinationStatus.leader_surge_mps", s.leader_surge_mps)) return *e;
  if (auto e = check_finite("CoordinationStatus.leader_sway_mps", s.leader_sway_mps)) return *e;
  if (auto e = check_finite("CoordinationStatus.leader_yaw_rate_radps", s.leader_yaw_rate_radps)) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.report_age_s", s.report_age_s, 0.0, kMax,
                            ">= 0 s, finite")) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.report_rate_hz", s.report_rate_hz, 0.0, kMax,
                            ">= 0 Hz, finite")) {
    return *e;
  }
  if (auto e = check_closed("CoordinationStatus.saturation_fraction", s.saturation_fraction, 0.0,
                            1.0, "[0, 1]")) {
    return *e;
  }
  if (s.leader_estimate_valid) {
    if (auto e = check_closed("CoordinationStatus.leader_estimate_latitude_deg",
                              s.leader_estimate_latitude_deg, -90.0, 90.0, "[-90, 90] deg")) {
      return *e;
    }
    if (auto e = check_closed("CoordinationStatus.leader_estimate_longitude_deg",
                              s.leader_estimate_longitude_deg, -180.0, 180.0, "[-180, 180] deg")) {
      return *e;
    }
    if (auto e = check_closed("CoordinationStatus.leader_estimate_heading_rad",
                              s.leader_estimate_heading_rad, 0.0, 2.0 * kPi, "[0, 2 pi] rad")) {
      return *e;
    }
  }
  if (s.nearest_follower_mmsi != 0) {
    if (auto e = check_mmsi("CoordinationStatus.nearest_follower_mmsi", s.nearest_follower_mmsi)) {
      return *e;
    }
  }
  if (auto e = check_closed("CoordinationStatus.nearest_follower_distance_m",
                            s.nearest_follower_distance_m, 0.0, kMax, ">= 0 m, finite")) {
    return *e;
  }
  // The counts (reports_*, own_states_*, setpoints_*, commands_*, the QoS event counts
  // reports_deadline_missed, reports_dds_lost, own_states_deadline_missed,
  // commands_deadline_missed) are unsigned and every value is valid; so is the boolean
  // leader_alive.
  return Valid{};
}

}  // namespace alongside::ais
