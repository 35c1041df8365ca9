#pragma once
// Samples for the record tests: every field set to a distinct non-default (non-zero) value,
// so a field the codec forgets shows up as a difference.

#include "common/ais/messages.h"

namespace alongside::record::test {

inline ais::PositionReport sample_position_report(std::uint64_t seq = 7) {
  ais::PositionReport p;
  p.mmsi = 257'000'001;
  p.ais_class = ais::AisClass::kB;
  p.sequence_number = seq;
  p.source_time_ns = 1'765'000'000'123'456'789 + static_cast<std::int64_t>(seq);
  p.navigation_status = 3;
  p.rate_of_turn_deg_per_min = -12.345678901234567;
  p.sog_kn = 9.8765432101234;
  p.position_accuracy_high = true;
  p.longitude_deg = 10.381234567890123;
  p.latitude_deg = 63.451234567890123;
  p.cog_deg = 359.99999999999;
  p.true_heading_deg = 123.456789012345;
  p.utc_second = 42;
  p.manoeuvre_indicator = 2;
  p.raim = true;
  return p;
}

inline ais::StaticVoyageData sample_static_voyage_data() {
  ais::StaticVoyageData s;
  s.mmsi = 257'000'002;
  s.ais_class = ais::AisClass::kB;
  s.sequence_number = 11;
  s.source_time_ns = 1'765'000'001'000'000'001;
  s.imo = 9'876'543;
  s.call_sign = "LA1234";
  s.name = "NORMAND, \"SUPPLY\"";
  s.ship_type = 90;
  s.to_bow_m = 60;
  s.to_stern_m = 20;
  s.to_port_m = 9;
  s.to_starboard_m = 10;
  s.epfd_type = 8;
  s.eta_month = 12;
  s.eta_day = 31;
  s.eta_hour = 23;
  s.eta_minute = 59;
  s.draught_m = 6.25;
  s.destination = "TRONDHEIM";
  return s;
}

inline ais::OwnShipState sample_own_ship_state(std::uint64_t seq = 5) {
  ais::OwnShipState o;
  o.position = sample_position_report(seq);
  o.position.mmsi = 257'000'002;
  o.linear_velocity_valid = true;
  o.surge_mps = 4.125;
  o.sway_mps = -0.3125;
  o.yaw_rate_valid = true;
  o.yaw_rate_radps = -0.0123;
  return o;
}

inline ais::ThrustCommand sample_thrust_command(std::uint64_t seq = 13) {
  ais::ThrustCommand t;
  t.vessel_mmsi = 257'000'002;
  t.follower_id = 4;
  t.sequence_number = seq;
  t.source_time_ns = 1'765'000'002'000'000'000 + static_cast<std::int64_t>(seq);
  t.valid_for_ns = 250'000'000;
  t.leader_report_time_ns = 1'765'000'001'900'000'000;
  t.own_state_time_ns = 1'765'000'001'950'000'000;
  t.setpoints_taken = 3;
  t.force_x_n = 12345.678;
  t.force_y_n = -2345.5;
  t.moment_z_nm = 98765.4321;
  return t;
}

inline ais::StationSetpoint sample_station_setpoint() {
  ais::StationSetpoint s;
  s.vessel_mmsi = 257'000'002;
  s.leader_mmsi = 257'000'001;
  s.sequence_number = 2;
  s.source_time_ns = 1'765'000'003'000'000'000;
  s.distance_m = 55.5;
  s.bearing_rad = 1.5707963267948966;
  s.heading_offset_rad = -0.1;
  s.scheme = ais::Scheme::kVirtualVehicle;
  s.feedback = ais::Feedback::kOutput;
  s.action = ais::StationAction::kBreakAway;
  return s;
}

inline ais::CoordinationStatus sample_coordination_status(std::uint64_t seq = 21) {
  ais::CoordinationStatus c;
  c.vessel_mmsi = 257'000'002;
  c.follower_id = 4;
  c.leader_mmsi = 257'000'001;
  c.sequence_number = seq;
  c.source_time_ns = 1'765'000'004'000'000'000 + static_cast<std::int64_t>(seq);
  c.mode = ais::CoordinationMode::kReentering;
  c.scheme = ais::Scheme::kObserverController;
  c.feedback = ais::Feedback::kState;
  c.along_error_m = 1.25;
  c.across_error_m = -0.75;
  c.heading_error_rad = 0.015;
  c.reference_distance_m = 60.0;
  c.reference_bearing_rad = 1.5;
  c.reference_heading_offset_rad = 0.05;
  c.leader_surge_mps = 5.1;
  c.leader_sway_mps = 0.02;
  c.leader_yaw_rate_radps = 0.001;
  c.report_age_s = 0.4;
  c.report_rate_hz = 2.5;
  c.reports_received = 1001;
  c.reports_rejected = 3;
  c.reports_lost = 17;
  c.reports_deadline_missed = 5;
  c.reports_dds_lost = 6;
  c.leader_alive = true;
  c.own_states_received = 2002;
  c.own_states_rejected = 7;
  c.own_states_lost = 8;
  c.own_states_deadline_missed = 9;
  c.setpoints_applied = 10;
  c.setpoints_refused = 11;
  c.setpoints_rejected = 12;
  c.commands_sent = 3003;
  c.commands_deadline_missed = 13;
  c.saturated_x = true;
  c.saturated_y = true;
  c.saturated_z = true;
  c.saturation_fraction = 0.125;
  c.leader_estimate_valid = true;
  c.leader_estimate_latitude_deg = 63.4;
  c.leader_estimate_longitude_deg = 10.4;
  c.leader_estimate_heading_rad = 6.0;
  c.broken_away = true;
  c.nearest_follower_mmsi = 257000003;
  c.nearest_follower_distance_m = 27.5;
  c.separation_alarm = true;
  c.pair_failed = true;
  return c;
}

}  // namespace alongside::record::test
