#include "common/dds/adapter.h"

#include <cstdint>
#include <type_traits>

namespace alongside::dds {
namespace {

// The IDL constants and enumerators and their plain mirrors must agree. The double sentinels
// are not constant expressions in the generated header (plain `const double`); the unit test
// compares them.
static_assert(NAVIGATION_STATUS_NOT_AVAILABLE == ais::kNavigationStatusNotAvailable);
static_assert(UTC_SECOND_NOT_AVAILABLE == ais::kUtcSecondNotAvailable);
static_assert(MANOEUVRE_NOT_AVAILABLE == ais::kManoeuvreNotAvailable);
static_assert(AIS_CLASS_A == static_cast<std::uint32_t>(ais::AisClass::kA));
static_assert(AIS_CLASS_B == static_cast<std::uint32_t>(ais::AisClass::kB));
static_assert(SCHEME_UNSPECIFIED == static_cast<std::uint32_t>(ais::Scheme::kUnspecified));
static_assert(SCHEME_OBSERVER_CONTROLLER ==
              static_cast<std::uint32_t>(ais::Scheme::kObserverController));
static_assert(SCHEME_VIRTUAL_VEHICLE == static_cast<std::uint32_t>(ais::Scheme::kVirtualVehicle));
static_assert(FEEDBACK_UNSPECIFIED == static_cast<std::uint32_t>(ais::Feedback::kUnspecified));
static_assert(FEEDBACK_STATE == static_cast<std::uint32_t>(ais::Feedback::kState));
static_assert(FEEDBACK_OUTPUT == static_cast<std::uint32_t>(ais::Feedback::kOutput));
static_assert(MODE_UNSPECIFIED == static_cast<std::uint32_t>(ais::CoordinationMode::kUnspecified));
static_assert(MODE_WAITING == static_cast<std::uint32_t>(ais::CoordinationMode::kWaiting));
static_assert(MODE_COORDINATING ==
              static_cast<std::uint32_t>(ais::CoordinationMode::kCoordinating));
static_assert(MODE_PREDICTING == static_cast<std::uint32_t>(ais::CoordinationMode::kPredicting));
static_assert(MODE_SAFE == static_cast<std::uint32_t>(ais::CoordinationMode::kSafe));
static_assert(MODE_REENTERING == static_cast<std::uint32_t>(ais::CoordinationMode::kReentering));

/// Enum to enum by numeric value (out-of-range values survive, for validate() to reject).
template <typename To, typename From>
To cast_enum(From value) {
  static_assert(sizeof(To) == sizeof(std::uint32_t) && sizeof(From) == sizeof(std::uint32_t));
  return static_cast<To>(static_cast<std::uint32_t>(value));
}

// The position fields PositionReport and OwnShipState share, copied both ways.
template <typename Dds>
void position_to_plain(const Dds& m, ais::PositionReport& p) {
  p.mmsi = m.mmsi();
  p.ais_class = cast_enum<ais::AisClass>(m.ais_class());
  p.sequence_number = m.sequence_number();
  p.source_time_ns = m.source_time_ns();
  p.navigation_status = m.navigation_status();
  p.rate_of_turn_deg_per_min = m.rate_of_turn_deg_per_min();
  p.sog_kn = m.sog_kn();
  p.position_accuracy_high = m.position_accuracy_high();
  p.longitude_deg = m.longitude_deg();
  p.latitude_deg = m.latitude_deg();
  p.cog_deg = m.cog_deg();
  p.true_heading_deg = m.true_heading_deg();
  p.utc_second = m.utc_second();
  p.manoeuvre_indicator = m.manoeuvre_indicator();
  p.raim = m.raim();
}

template <typename Dds>
void position_to_dds(const ais::PositionReport& p, Dds& m) {
  m.mmsi(p.mmsi);
  m.ais_class(cast_enum<AisClass>(p.ais_class));
  m.sequence_number(p.sequence_number);
  m.source_time_ns(p.source_time_ns);
  m.navigation_status(p.navigation_status);
  m.rate_of_turn_deg_per_min(p.rate_of_turn_deg_per_min);
  m.sog_kn(p.sog_kn);
  m.position_accuracy_high(p.position_accuracy_high);
  m.longitude_deg(p.longitude_deg);
  m.latitude_deg(p.latitude_deg);
  m.cog_deg(p.cog_deg);
  m.true_heading_deg(p.true_heading_deg);
  m.utc_second(p.utc_second);
  m.manoeuvre_indicator(p.manoeuvre_indicator);
  m.raim(p.raim);
}

}  // namespace

ais::PositionReport to_plain(const PositionReport& msg) {
  ais::PositionReport p;
  position_to_plain(msg, p);
  return p;
}

PositionReport to_dds(const ais::PositionReport& msg) {
  PositionReport m;
  position_to_dds(msg, m);
  return m;
}

ais::StaticVoyageData to_plain(const StaticVoyageData& msg) {
  ais::StaticVoyageData p;
  p.mmsi = msg.mmsi();
  p.ais_class = cast_enum<ais::AisClass>(msg.ais_class());
  p.sequence_number = msg.sequence_number();
  p.source_time_ns = msg.source_time_ns();
  p.imo = msg.imo();
  p.call_sign = msg.call_sign().to_string();
  p.name = msg.name().to_string();
  p.ship_type = msg.ship_type();
  p.to_bow_m = msg.to_bow_m();
  p.to_stern_m = msg.to_stern_m();
  p.to_port_m = msg.to_port_m();
  p.to_starboard_m = msg.to_starboard_m();
  p.epfd_type = msg.epfd_type();
  p.eta_month = msg.eta_month();
  p.eta_day = msg.eta_day();
  p.eta_hour = msg.eta_hour();
  p.eta_minute = msg.eta_minute();
  p.draught_m = msg.draught_m();
  p.destination = msg.destination().to_string();
  return p;
}

StaticVoyageData to_dds(const ais::StaticVoyageData& msg) {
  StaticVoyageData m;
  m.mmsi(msg.mmsi);
  m.ais_class(cast_enum<AisClass>(msg.ais_class));
  m.sequence_number(msg.sequence_number);
  m.source_time_ns(msg.source_time_ns);
  m.imo(msg.imo);
  m.call_sign(msg.call_sign);  // fixed_string<7>: truncates
  m.name(msg.name);            // fixed_string<20>: truncates
  m.ship_type(msg.ship_type);
  m.to_bow_m(msg.to_bow_m);
  m.to_stern_m(msg.to_stern_m);
  m.to_port_m(msg.to_port_m);
  m.to_starboard_m(msg.to_starboard_m);
  m.epfd_type(msg.epfd_type);
  m.eta_month(msg.eta_month);
  m.eta_day(msg.eta_day);
  m.eta_hour(msg.eta_hour);
  m.eta_minute(msg.eta_minute);
  m.draught_m(msg.draught_m);
  m.destination(msg.destination);  // fixed_string<20>: truncates
  return m;
}

ais::OwnShipState to_plain(const OwnShipState& msg) {
  ais::OwnShipState p;
  position_to_plain(msg, p.position);
  p.linear_velocity_valid = msg.linear_velocity_valid();
  p.surge_mps = msg.surge_mps();
  p.sway_mps = msg.sway_mps();
  p.yaw_rate_valid = msg.yaw_rate_valid();
  p.yaw_rate_radps = msg.yaw_rate_radps();
  return p;
}

OwnShipState to_dds(const ais::OwnShipState& msg) {
  OwnShipState m;
  position_to_dds(msg.position, m);
  m.linear_velocity_valid(msg.linear_velocity_valid);
  m.surge_mps(msg.surge_mps);
  m.sway_mps(msg.sway_mps);
  m.yaw_rate_valid(msg.yaw_rate_valid);
  m.yaw_rate_radps(msg.yaw_rate_radps);
  return m;
}

ais::ThrustCommand to_plain(const ThrustCommand& msg) {
  ais::ThrustCommand p;
  p.vessel_mmsi = msg.vessel_mmsi();
  p.follower_id = msg.follower_id();
  p.sequence_number = msg.sequence_number();
  p.source_time_ns = msg.source_time_ns();
  p.valid_for_ns = msg.valid_for_ns();
  p.leader_report_time_ns = msg.leader_report_time_ns();
  p.own_state_time_ns = msg.own_state_time_ns();
  p.setpoints_taken = msg.setpoints_taken();
  p.force_x_n = msg.force_x_n();
  p.force_y_n = msg.force_y_n();
  p.moment_z_nm = msg.moment_z_nm();
  return p;
}

ThrustCommand to_dds(const ais::ThrustCommand& msg) {
  ThrustCommand m;
  m.vessel_mmsi(msg.vessel_mmsi);
  m.follower_id(msg.follower_id);
  m.sequence_number(msg.sequence_number);
  m.source_time_ns(msg.source_time_ns);
  m.valid_for_ns(msg.valid_for_ns);
  m.leader_report_time_ns(msg.leader_report_time_ns);
  m.own_state_time_ns(msg.own_state_time_ns);
  m.setpoints_taken(msg.setpoints_taken);
  m.force_x_n(msg.force_x_n);
  m.force_y_n(msg.force_y_n);
  m.moment_z_nm(msg.moment_z_nm);
  return m;
}

ais::StationSetpoint to_plain(const StationSetpoint& msg) {
  ais::StationSetpoint p;
  p.vessel_mmsi = msg.vessel_mmsi();
  p.leader_mmsi = msg.leader_mmsi();
  p.sequence_number = msg.sequence_number();
  p.source_time_ns = msg.source_time_ns();
  p.distance_m = msg.distance_m();
  p.bearing_rad = msg.bearing_rad();
  p.heading_offset_rad = msg.heading_offset_rad();
  p.scheme = cast_enum<ais::Scheme>(msg.scheme());
  p.feedback = cast_enum<ais::Feedback>(msg.feedback());
  p.action = cast_enum<ais::StationAction>(msg.action());
  return p;
}

StationSetpoint to_dds(const ais::StationSetpoint& msg) {
  StationSetpoint m;
  m.vessel_mmsi(msg.vessel_mmsi);
  m.leader_mmsi(msg.leader_mmsi);
  m.sequence_number(msg.sequence_number);
  m.source_time_ns(msg.source_time_ns);
  m.distance_m(msg.distance_m);
  m.bearing_rad(msg.bearing_rad);
  m.heading_offset_rad(msg.heading_offset_rad);
  m.scheme(cast_enum<Scheme>(msg.scheme));
  m.feedback(cast_enum<Feedback>(msg.feedback));
  m.action(cast_enum<StationAction>(msg.action));
  return m;
}

ais::CoordinationStatus to_plain(const CoordinationStatus& msg) {
  ais::CoordinationStatus p;
  p.vessel_mmsi = msg.vessel_mmsi();
  p.follower_id = msg.follower_id();
  p.leader_mmsi = msg.leader_mmsi();
  p.sequence_number = msg.sequence_number();
  p.source_time_ns = msg.source_time_ns();
  p.mode = cast_enum<ais::CoordinationMode>(msg.mode());
  p.scheme = cast_enum<ais::Scheme>(msg.scheme());
  p.feedback = cast_enum<ais::Feedback>(msg.feedback());
  p.along_error_m = msg.along_error_m();
  p.across_error_m = msg.across_error_m();
  p.heading_error_rad = msg.heading_error_rad();
  p.reference_distance_m = msg.reference_distance_m();
  p.reference_bearing_rad = msg.reference_bearing_rad();
  p.reference_heading_offset_rad = msg.reference_heading_offset_rad();
  p.leader_surge_mps = msg.leader_surge_mps();
  p.leader_sway_mps = msg.leader_sway_mps();
  p.leader_yaw_rate_radps = msg.leader_yaw_rate_radps();
  p.report_age_s = msg.report_age_s();
  p.report_rate_hz = msg.report_rate_hz();
  p.reports_received = msg.reports_received();
  p.reports_rejected = msg.reports_rejected();
  p.reports_lost = msg.reports_lost();
  p.reports_deadline_missed = msg.reports_deadline_missed();
  p.reports_dds_lost = msg.reports_dds_lost();
  p.leader_alive = msg.leader_alive();
  p.own_states_received = msg.own_states_received();
  p.own_states_rejected = msg.own_states_rejected();
  p.own_states_lost = msg.own_states_lost();
  p.own_states_deadline_missed = msg.own_states_deadline_missed();
  p.setpoints_applied = msg.setpoints_applied();
  p.setpoints_refused = msg.setpoints_refused();
  p.setpoints_rejected = msg.setpoints_rejected();
  p.commands_sent = msg.commands_sent();
  p.commands_deadline_missed = msg.commands_deadline_missed();
  p.saturated_x = msg.saturated_x();
  p.saturated_y = msg.saturated_y();
  p.saturated_z = msg.saturated_z();
  p.saturation_fraction = msg.saturation_fraction();
  p.leader_estimate_valid = msg.leader_estimate_valid();
  p.leader_estimate_latitude_deg = msg.leader_estimate_latitude_deg();
  p.leader_estimate_longitude_deg = msg.leader_estimate_longitude_deg();
  p.leader_estimate_heading_rad = msg.leader_estimate_heading_rad();
  p.broken_away = msg.broken_away();
  p.nearest_follower_mmsi = msg.nearest_follower_mmsi();
  p.nearest_follower_distance_m = msg.nearest_follower_distance_m();
  p.separation_alarm = msg.separation_alarm();
  p.pair_failed = msg.pair_failed();
  return p;
}

CoordinationStatus to_dds(const ais::CoordinationStatus& msg) {
  CoordinationStatus m;
  m.vessel_mmsi(msg.vessel_mmsi);
  m.follower_id(msg.follower_id);
  m.leader_mmsi(msg.leader_mmsi);
  m.sequence_number(msg.sequence_number);
  m.source_time_ns(msg.source_time_ns);
  m.mode(cast_enum<CoordinationMode>(msg.mode));
  m.scheme(cast_enum<Scheme>(msg.scheme));
  m.feedback(cast_enum<Feedback>(msg.feedback));
  m.along_error_m(msg.along_error_m);
  m.across_error_m(msg.across_error_m);
  m.heading_error_rad(msg.heading_error_rad);
  m.reference_distance_m(msg.reference_distance_m);
  m.reference_bearing_rad(msg.reference_bearing_rad);
  m.reference_heading_offset_rad(msg.reference_heading_offset_rad);
  m.leader_surge_mps(msg.leader_surge_mps);
  m.leader_sway_mps(msg.leader_sway_mps);
  m.leader_yaw_rate_radps(msg.leader_yaw_rate_radps);
  m.report_age_s(msg.report_age_s);
  m.report_rate_hz(msg.report_rate_hz);
  m.reports_received(msg.reports_received);
  m.reports_rejected(msg.reports_rejected);
  m.reports_lost(msg.reports_lost);
  m.reports_deadline_missed(msg.reports_deadline_missed);
  m.reports_dds_lost(msg.reports_dds_lost);
  m.leader_alive(msg.leader_alive);
  m.own_states_received(msg.own_states_received);
  m.own_states_rejected(msg.own_states_rejected);
  m.own_states_lost(msg.own_states_lost);
  m.own_states_deadline_missed(msg.own_states_deadline_missed);
  m.setpoints_applied(msg.setpoints_applied);
  m.setpoints_refused(msg.setpoints_refused);
  m.setpoints_rejected(msg.setpoints_rejected);
  m.commands_sent(msg.commands_sent);
  m.commands_deadline_missed(msg.commands_deadline_missed);
  m.saturated_x(msg.saturated_x);
  m.saturated_y(msg.saturated_y);
  m.saturated_z(msg.saturated_z);
  m.saturation_fraction(msg.saturation_fraction);
  m.leader_estimate_valid(msg.leader_estimate_valid);
  m.leader_estimate_latitude_deg(msg.leader_estimate_latitude_deg);
  m.leader_estimate_longitude_deg(msg.leader_estimate_longitude_deg);
  m.leader_estimate_heading_rad(msg.leader_estimate_heading_rad);
  m.broken_away(msg.broken_away);
  m.nearest_follower_mmsi(msg.nearest_follower_mmsi);
  m.nearest_follower_distance_m(msg.nearest_follower_distance_m);
  m.separation_alarm(msg.separation_alarm);
  m.pair_failed(msg.pair_failed);
  return m;
}

}  // namespace alongside::dds
