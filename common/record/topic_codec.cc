#include "common/record/topic_codec.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/message.h>
#include <google/protobuf/unknown_field_set.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>

#include "services/common/fleet.h"

namespace alongside::record {
namespace {

namespace pb = google::protobuf;

// The proto enums carry the IDL's numbers (idl/alongside.proto); the casts below rely on it.
template <typename A, typename B>
constexpr bool same_number(A a, B b) {
  return static_cast<long long>(a) == static_cast<long long>(b);
}
static_assert(same_number(v1::AIS_CLASS_A, dds::AIS_CLASS_A));
static_assert(same_number(v1::AIS_CLASS_B, dds::AIS_CLASS_B));
static_assert(same_number(v1::SCHEME_UNSPECIFIED, dds::SCHEME_UNSPECIFIED));
static_assert(same_number(v1::SCHEME_OBSERVER_CONTROLLER, dds::SCHEME_OBSERVER_CONTROLLER));
static_assert(same_number(v1::SCHEME_VIRTUAL_VEHICLE, dds::SCHEME_VIRTUAL_VEHICLE));
static_assert(same_number(v1::FEEDBACK_UNSPECIFIED, dds::FEEDBACK_UNSPECIFIED));
static_assert(same_number(v1::FEEDBACK_STATE, dds::FEEDBACK_STATE));
static_assert(same_number(v1::FEEDBACK_OUTPUT, dds::FEEDBACK_OUTPUT));
static_assert(same_number(v1::MODE_UNSPECIFIED, dds::MODE_UNSPECIFIED));
static_assert(same_number(v1::MODE_WAITING, dds::MODE_WAITING));
static_assert(same_number(v1::MODE_COORDINATING, dds::MODE_COORDINATING));
static_assert(same_number(v1::MODE_PREDICTING, dds::MODE_PREDICTING));
static_assert(same_number(v1::MODE_SAFE, dds::MODE_SAFE));
static_assert(same_number(v1::MODE_REENTERING, dds::MODE_REENTERING));
static_assert(same_number(v1::ACTION_SET_STATION, dds::ACTION_SET_STATION));
static_assert(same_number(v1::ACTION_SWITCH_SCHEME, dds::ACTION_SWITCH_SCHEME));
static_assert(same_number(v1::ACTION_APPROACH, dds::ACTION_APPROACH));
static_assert(same_number(v1::ACTION_BREAK_AWAY, dds::ACTION_BREAK_AWAY));

/// DDS enum (uint32_t underlying) -> proto enum (int underlying, open): same bits.
template <typename Proto, typename Dds>
Proto to_proto_enum(Dds value) {
  return static_cast<Proto>(static_cast<int>(static_cast<std::uint32_t>(value)));
}
/// Proto enum -> DDS enum: same bits back.
template <typename Dds, typename Proto>
Dds to_dds_enum(Proto value) {
  return static_cast<Dds>(static_cast<std::uint32_t>(static_cast<int>(value)));
}

/// uint32 (Protobuf) -> octet / unsigned short (IDL), saturating: an out-of-range value stays
/// out of range for alongside::ais::validate() instead of wrapping to a valid one.
template <typename Small>
Small saturate(std::uint32_t v) {
  return static_cast<Small>(std::min<std::uint32_t>(v, std::numeric_limits<Small>::max()));
}

// The position fields PositionReport and OwnShipState share (same names and numbers).
template <typename Proto, typename Dds>
void position_to_proto(const Dds& m, Proto& p) {
  p.set_mmsi(m.mmsi());
  p.set_ais_class(to_proto_enum<v1::AisClass>(m.ais_class()));
  p.set_sequence_number(m.sequence_number());
  p.set_source_time_ns(m.source_time_ns());
  p.set_navigation_status(m.navigation_status());
  p.set_rate_of_turn_deg_per_min(m.rate_of_turn_deg_per_min());
  p.set_sog_kn(m.sog_kn());
  p.set_position_accuracy_high(m.position_accuracy_high());
  p.set_longitude_deg(m.longitude_deg());
  p.set_latitude_deg(m.latitude_deg());
  p.set_cog_deg(m.cog_deg());
  p.set_true_heading_deg(m.true_heading_deg());
  p.set_utc_second(m.utc_second());
  p.set_manoeuvre_indicator(m.manoeuvre_indicator());
  p.set_raim(m.raim());
}

template <typename Dds, typename Proto>
void position_from_proto(const Proto& p, Dds& m) {
  m.mmsi(p.mmsi());
  m.ais_class(to_dds_enum<dds::AisClass>(p.ais_class()));
  m.sequence_number(p.sequence_number());
  m.source_time_ns(p.source_time_ns());
  m.navigation_status(saturate<std::uint8_t>(p.navigation_status()));
  m.rate_of_turn_deg_per_min(p.rate_of_turn_deg_per_min());
  m.sog_kn(p.sog_kn());
  m.position_accuracy_high(p.position_accuracy_high());
  m.longitude_deg(p.longitude_deg());
  m.latitude_deg(p.latitude_deg());
  m.cog_deg(p.cog_deg());
  m.true_heading_deg(p.true_heading_deg());
  m.utc_second(saturate<std::uint8_t>(p.utc_second()));
  m.manoeuvre_indicator(saturate<std::uint8_t>(p.manoeuvre_indicator()));
  m.raim(p.raim());
}

const char* wire_type_name(pb::UnknownField::Type t) {
  switch (t) {
    case pb::UnknownField::TYPE_VARINT:
      return "varint";
    case pb::UnknownField::TYPE_FIXED32:
      return "fixed32";
    case pb::UnknownField::TYPE_FIXED64:
      return "fixed64";
    case pb::UnknownField::TYPE_LENGTH_DELIMITED:
      return "length-delimited";
    case pb::UnknownField::TYPE_GROUP:
      return "group";
  }
  return "unknown";
}

void collect_skipped(const pb::Message& m, std::vector<SkippedField>& out) {
  const pb::Reflection* r = m.GetReflection();
  const pb::UnknownFieldSet& unknown = r->GetUnknownFields(m);
  for (int i = 0; i < unknown.field_count(); ++i) {
    const pb::UnknownField& f = unknown.field(i);
    out.push_back({m.GetDescriptor()->full_name(), f.number(), wire_type_name(f.type())});
  }
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const pb::FieldDescriptor* fd : fields) {
    if (fd->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    if (fd->is_repeated()) {
      for (int k = 0; k < r->FieldSize(m, fd); ++k) {
        collect_skipped(r->GetRepeatedMessage(m, fd, k), out);
      }
    } else {
      collect_skipped(r->GetMessage(m, fd), out);
    }
  }
}

void add_file(const pb::FileDescriptor* file, std::set<std::string>& seen,
              pb::FileDescriptorSet& set) {
  if (!seen.insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) add_file(file->dependency(i), seen, set);
  file->CopyTo(set.add_file());  // after its dependencies: dependencies first
}

}  // namespace

const std::vector<TopicInfo>& topics() {
  static const std::vector<TopicInfo> kTopics = {
      {Topic::kPositionReport, service::topics::kPositionReport, "alongside.v1.PositionReport"},
      {Topic::kStaticVoyageData, service::topics::kStaticVoyageData,
       "alongside.v1.StaticVoyageData"},
      {Topic::kOwnShipState, service::topics::kOwnShipState, "alongside.v1.OwnShipState"},
      {Topic::kThrustCommand, service::topics::kThrustCommand, "alongside.v1.ThrustCommand"},
      {Topic::kStationSetpoint, service::topics::kStationSetpoint, "alongside.v1.StationSetpoint"},
      {Topic::kCoordinationStatus, service::topics::kCoordinationStatus,
       "alongside.v1.CoordinationStatus"},
  };
  return kTopics;
}

const TopicInfo& topic_info(Topic t) { return topics().at(static_cast<std::size_t>(t)); }

std::optional<Topic> topic_by_dds_name(std::string_view dds_topic) {
  for (const TopicInfo& i : topics()) {
    if (i.dds_topic == dds_topic) return i.topic;
  }
  return std::nullopt;
}

std::string_view short_name(const TopicInfo& t) {
  constexpr std::string_view kPrefix = "alongside/";
  std::string_view s = t.dds_topic;
  if (s.substr(0, kPrefix.size()) == kPrefix) s.remove_prefix(kPrefix.size());
  return s;
}

std::optional<Topic> topic_by_short_name(std::string_view name) {
  for (const TopicInfo& t : topics()) {
    if (short_name(t) == name) return t.topic;
  }
  return std::nullopt;
}

std::optional<Topic> topic_by_proto_name(std::string_view proto_name) {
  for (const TopicInfo& i : topics()) {
    if (i.proto_name == proto_name) return i.topic;
  }
  return std::nullopt;
}

const pb::Descriptor* descriptor(Topic t) {
  switch (t) {
    case Topic::kPositionReport:
      return v1::PositionReport::descriptor();
    case Topic::kStaticVoyageData:
      return v1::StaticVoyageData::descriptor();
    case Topic::kOwnShipState:
      return v1::OwnShipState::descriptor();
    case Topic::kThrustCommand:
      return v1::ThrustCommand::descriptor();
    case Topic::kStationSetpoint:
      return v1::StationSetpoint::descriptor();
    case Topic::kCoordinationStatus:
      return v1::CoordinationStatus::descriptor();
  }
  throw std::invalid_argument("record::descriptor: unknown Topic value " +
                              std::to_string(static_cast<int>(t)));
}

std::string descriptor_set(const pb::Descriptor* d) {
  if (d == nullptr) throw std::invalid_argument("record::descriptor_set: null descriptor");
  pb::FileDescriptorSet set;
  std::set<std::string> seen;
  add_file(d->file(), seen, set);
  return set.SerializeAsString();
}

std::string descriptor_set(Topic t) { return descriptor_set(descriptor(t)); }

// ---- PositionReport -------------------------------------------------------------------------
v1::PositionReport to_proto(const dds::PositionReport& msg) {
  v1::PositionReport p;
  position_to_proto(msg, p);
  return p;
}

dds::PositionReport from_proto(const v1::PositionReport& msg) {
  dds::PositionReport m;
  position_from_proto(msg, m);
  return m;
}

// ---- StaticVoyageData -----------------------------------------------------------------------
v1::StaticVoyageData to_proto(const dds::StaticVoyageData& msg) {
  v1::StaticVoyageData p;
  p.set_mmsi(msg.mmsi());
  p.set_ais_class(to_proto_enum<v1::AisClass>(msg.ais_class()));
  p.set_sequence_number(msg.sequence_number());
  p.set_source_time_ns(msg.source_time_ns());
  p.set_imo(msg.imo());
  p.set_call_sign(msg.call_sign().to_string());
  p.set_name(msg.name().to_string());
  p.set_ship_type(msg.ship_type());
  p.set_to_bow_m(msg.to_bow_m());
  p.set_to_stern_m(msg.to_stern_m());
  p.set_to_port_m(msg.to_port_m());
  p.set_to_starboard_m(msg.to_starboard_m());
  p.set_epfd_type(msg.epfd_type());
  p.set_eta_month(msg.eta_month());
  p.set_eta_day(msg.eta_day());
  p.set_eta_hour(msg.eta_hour());
  p.set_eta_minute(msg.eta_minute());
  p.set_draught_m(msg.draught_m());
  p.set_destination(msg.destination().to_string());
  return p;
}

dds::StaticVoyageData from_proto(const v1::StaticVoyageData& msg) {
  dds::StaticVoyageData m;
  m.mmsi(msg.mmsi());
  m.ais_class(to_dds_enum<dds::AisClass>(msg.ais_class()));
  m.sequence_number(msg.sequence_number());
  m.source_time_ns(msg.source_time_ns());
  m.imo(msg.imo());
  m.call_sign(msg.call_sign());  // fixed_string<7>: truncates
  m.name(msg.name());            // fixed_string<20>: truncates
  m.ship_type(saturate<std::uint8_t>(msg.ship_type()));
  m.to_bow_m(saturate<std::uint16_t>(msg.to_bow_m()));
  m.to_stern_m(saturate<std::uint16_t>(msg.to_stern_m()));
  m.to_port_m(saturate<std::uint8_t>(msg.to_port_m()));
  m.to_starboard_m(saturate<std::uint8_t>(msg.to_starboard_m()));
  m.epfd_type(saturate<std::uint8_t>(msg.epfd_type()));
  m.eta_month(saturate<std::uint8_t>(msg.eta_month()));
  m.eta_day(saturate<std::uint8_t>(msg.eta_day()));
  m.eta_hour(saturate<std::uint8_t>(msg.eta_hour()));
  m.eta_minute(saturate<std::uint8_t>(msg.eta_minute()));
  m.draught_m(msg.draught_m());
  m.destination(msg.destination());  // fixed_string<20>: truncates
  return m;
}

// ---- OwnShipState ---------------------------------------------------------------------------
v1::OwnShipState to_proto(const dds::OwnShipState& msg) {
  v1::OwnShipState p;
  position_to_proto(msg, p);
  p.set_linear_velocity_valid(msg.linear_velocity_valid());
  p.set_surge_mps(msg.surge_mps());
  p.set_sway_mps(msg.sway_mps());
  p.set_yaw_rate_valid(msg.yaw_rate_valid());
  p.set_yaw_rate_radps(msg.yaw_rate_radps());
  return p;
}

dds::OwnShipState from_proto(const v1::OwnShipState& msg) {
  dds::OwnShipState m;
  position_from_proto(msg, m);
  m.linear_velocity_valid(msg.linear_velocity_valid());
  m.surge_mps(msg.surge_mps());
  m.sway_mps(msg.sway_mps());
  m.yaw_rate_valid(msg.yaw_rate_valid());
  m.yaw_rate_radps(msg.yaw_rate_radps());
  return m;
}

// ---- ThrustCommand --------------------------------------------------------------------------
v1::ThrustCommand to_proto(const dds::ThrustCommand& msg) {
  v1::ThrustCommand p;
  p.set_vessel_mmsi(msg.vessel_mmsi());
  p.set_follower_id(msg.follower_id());
  p.set_sequence_number(msg.sequence_number());
  p.set_source_time_ns(msg.source_time_ns());
  p.set_valid_for_ns(msg.valid_for_ns());
  p.set_leader_report_time_ns(msg.leader_report_time_ns());
  p.set_own_state_time_ns(msg.own_state_time_ns());
  p.set_setpoints_taken(msg.setpoints_taken());
  p.set_force_x_n(msg.force_x_n());
  p.set_force_y_n(msg.force_y_n());
  p.set_moment_z_nm(msg.moment_z_nm());
  return p;
}

dds::ThrustCommand from_proto(const v1::ThrustCommand& msg) {
  dds::ThrustCommand m;
  m.vessel_mmsi(msg.vessel_mmsi());
  m.follower_id(msg.follower_id());
  m.sequence_number(msg.sequence_number());
  m.source_time_ns(msg.source_time_ns());
  m.valid_for_ns(msg.valid_for_ns());
  m.leader_report_time_ns(msg.leader_report_time_ns());
  m.own_state_time_ns(msg.own_state_time_ns());
  m.setpoints_taken(msg.setpoints_taken());
  m.force_x_n(msg.force_x_n());
  m.force_y_n(msg.force_y_n());
  m.moment_z_nm(msg.moment_z_nm());
  return m;
}

// ---- StationSetpoint ------------------------------------------------------------------------
v1::StationSetpoint to_proto(const dds::StationSetpoint& msg) {
  v1::StationSetpoint p;
  p.set_vessel_mmsi(msg.vessel_mmsi());
  p.set_leader_mmsi(msg.leader_mmsi());
  p.set_sequence_number(msg.sequence_number());
  p.set_source_time_ns(msg.source_time_ns());
  p.set_distance_m(msg.distance_m());
  p.set_bearing_rad(msg.bearing_rad());
  p.set_heading_offset_rad(msg.heading_offset_rad());
  p.set_scheme(to_proto_enum<v1::Scheme>(msg.scheme()));
  p.set_feedback(to_proto_enum<v1::Feedback>(msg.feedback()));
  p.set_action(to_proto_enum<v1::StationAction>(msg.action()));
  return p;
}

dds::StationSetpoint from_proto(const v1::StationSetpoint& msg) {
  dds::StationSetpoint m;
  m.vessel_mmsi(msg.vessel_mmsi());
  m.leader_mmsi(msg.leader_mmsi());
  m.sequence_number(msg.sequence_number());
  m.source_time_ns(msg.source_time_ns());
  m.distance_m(msg.distance_m());
  m.bearing_rad(msg.bearing_rad());
  m.heading_offset_rad(msg.heading_offset_rad());
  m.scheme(to_dds_enum<dds::Scheme>(msg.scheme()));
  m.feedback(to_dds_enum<dds::Feedback>(msg.feedback()));
  m.action(to_dds_enum<dds::StationAction>(msg.action()));
  return m;
}

// ---- CoordinationStatus ---------------------------------------------------------------------
v1::CoordinationStatus to_proto(const dds::CoordinationStatus& msg) {
  v1::CoordinationStatus p;
  p.set_vessel_mmsi(msg.vessel_mmsi());
  p.set_follower_id(msg.follower_id());
  p.set_leader_mmsi(msg.leader_mmsi());
  p.set_sequence_number(msg.sequence_number());
  p.set_source_time_ns(msg.source_time_ns());
  p.set_mode(to_proto_enum<v1::CoordinationMode>(msg.mode()));
  p.set_scheme(to_proto_enum<v1::Scheme>(msg.scheme()));
  p.set_feedback(to_proto_enum<v1::Feedback>(msg.feedback()));
  p.set_along_error_m(msg.along_error_m());
  p.set_across_error_m(msg.across_error_m());
  p.set_heading_error_rad(msg.heading_error_rad());
  p.set_reference_distance_m(msg.reference_distance_m());
  p.set_reference_bearing_rad(msg.reference_bearing_rad());
  p.set_reference_heading_offset_rad(msg.reference_heading_offset_rad());
  p.set_leader_surge_mps(msg.leader_surge_mps());
  p.set_leader_sway_mps(msg.leader_sway_mps());
  p.set_leader_yaw_rate_radps(msg.leader_yaw_rate_radps());
  p.set_report_age_s(msg.report_age_s());
  p.set_report_rate_hz(msg.report_rate_hz());
  p.set_reports_received(msg.reports_received());
  p.set_reports_rejected(msg.reports_rejected());
  p.set_reports_lost(msg.reports_lost());
  p.set_reports_deadline_missed(msg.reports_deadline_missed());
  p.set_reports_dds_lost(msg.reports_dds_lost());
  p.set_leader_alive(msg.leader_alive());
  p.set_own_states_received(msg.own_states_received());
  p.set_own_states_rejected(msg.own_states_rejected());
  p.set_own_states_lost(msg.own_states_lost());
  p.set_own_states_deadline_missed(msg.own_states_deadline_missed());
  p.set_setpoints_applied(msg.setpoints_applied());
  p.set_setpoints_refused(msg.setpoints_refused());
  p.set_setpoints_rejected(msg.setpoints_rejected());
  p.set_commands_sent(msg.commands_sent());
  p.set_commands_deadline_missed(msg.commands_deadline_missed());
  p.set_saturated_x(msg.saturated_x());
  p.set_saturated_y(msg.saturated_y());
  p.set_saturated_z(msg.saturated_z());
  p.set_saturation_fraction(msg.saturation_fraction());
  p.set_leader_estimate_valid(msg.leader_estimate_valid());
  p.set_leader_estimate_latitude_deg(msg.leader_estimate_latitude_deg());
  p.set_leader_estimate_longitude_deg(msg.leader_estimate_longitude_deg());
  p.set_leader_estimate_heading_rad(msg.leader_estimate_heading_rad());
  p.set_broken_away(msg.broken_away());
  p.set_nearest_follower_mmsi(msg.nearest_follower_mmsi());
  p.set_nearest_follower_distance_m(msg.nearest_follower_distance_m());
  p.set_separation_alarm(msg.separation_alarm());
  p.set_pair_failed(msg.pair_failed());
  return p;
}

dds::CoordinationStatus from_proto(const v1::CoordinationStatus& msg) {
  dds::CoordinationStatus m;
  m.vessel_mmsi(msg.vessel_mmsi());
  m.follower_id(msg.follower_id());
  m.leader_mmsi(msg.leader_mmsi());
  m.sequence_number(msg.sequence_number());
  m.source_time_ns(msg.source_time_ns());
  m.mode(to_dds_enum<dds::CoordinationMode>(msg.mode()));
  m.scheme(to_dds_enum<dds::Scheme>(msg.scheme()));
  m.feedback(to_dds_enum<dds::Feedback>(msg.feedback()));
  m.along_error_m(msg.along_error_m());
  m.across_error_m(msg.across_error_m());
  m.heading_error_rad(msg.heading_error_rad());
  m.reference_distance_m(msg.reference_distance_m());
  m.reference_bearing_rad(msg.reference_bearing_rad());
  m.reference_heading_offset_rad(msg.reference_heading_offset_rad());
  m.leader_surge_mps(msg.leader_surge_mps());
  m.leader_sway_mps(msg.leader_sway_mps());
  m.leader_yaw_rate_radps(msg.leader_yaw_rate_radps());
  m.report_age_s(msg.report_age_s());
  m.report_rate_hz(msg.report_rate_hz());
  m.reports_received(msg.reports_received());
  m.reports_rejected(msg.reports_rejected());
  m.reports_lost(msg.reports_lost());
  m.reports_deadline_missed(msg.reports_deadline_missed());
  m.reports_dds_lost(msg.reports_dds_lost());
  m.leader_alive(msg.leader_alive());
  m.own_states_received(msg.own_states_received());
  m.own_states_rejected(msg.own_states_rejected());
  m.own_states_lost(msg.own_states_lost());
  m.own_states_deadline_missed(msg.own_states_deadline_missed());
  m.setpoints_applied(msg.setpoints_applied());
  m.setpoints_refused(msg.setpoints_refused());
  m.setpoints_rejected(msg.setpoints_rejected());
  m.commands_sent(msg.commands_sent());
  m.commands_deadline_missed(msg.commands_deadline_missed());
  m.saturated_x(msg.saturated_x());
  m.saturated_y(msg.saturated_y());
  m.saturated_z(msg.saturated_z());
  m.saturation_fraction(msg.saturation_fraction());
  m.leader_estimate_valid(msg.leader_estimate_valid());
  m.leader_estimate_latitude_deg(msg.leader_estimate_latitude_deg());
  m.leader_estimate_longitude_deg(msg.leader_estimate_longitude_deg());
  m.leader_estimate_heading_rad(msg.leader_estimate_heading_rad());
  m.broken_away(msg.broken_away());
  m.nearest_follower_mmsi(msg.nearest_follower_mmsi());
  m.nearest_follower_distance_m(msg.nearest_follower_distance_m());
  m.separation_alarm(msg.separation_alarm());
  m.pair_failed(msg.pair_failed());
  return m;
}

// ---- Unknown fields -------------------------------------------------------------------------
std::vector<SkippedField> skipped_field_list(const pb::Message& m) {
  std::vector<SkippedField> out;
  collect_skipped(m, out);
  return out;
}

std::vector<std::string> skipped_fields(const pb::Message& m) {
  std::vector<std::string> out;
  for (const SkippedField& f : skipped_field_list(m)) {
    out.push_back(f.message + " field " + std::to_string(f.number) + " (" + f.wire_type + ")");
  }
  return out;
}

}  // namespace alongside::record
