// The generated DDS types (idl/alongside.idl): CDR round trip of each through its
// PubSubType (no network, no participant), keys, and the adapter common/dds mapping every
// field both ways.
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "common/ais/messages.h"
#include "common/ais/position_fix.h"
#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"

namespace alongside::dds {
namespace {

using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

/// Serializes with PubSub, deserializes into a fresh sample, checks the sizes.
template <typename PubSub, typename Msg>
Msg cdr_round_trip(Msg msg) {
  PubSub type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&msg)());
  EXPECT_TRUE(type.serialize(&msg, &payload)) << type.getName();
  EXPECT_GT(payload.length, 0U);
  EXPECT_LE(payload.length, type.m_typeSize) << type.getName();
  Msg out;
  EXPECT_TRUE(type.deserialize(&payload, &out)) << type.getName();
  return out;
}

template <typename PubSub, typename Msg>
InstanceHandle_t key_of(Msg msg) {
  PubSub type;
  EXPECT_TRUE(type.m_isGetKeyDefined) << type.getName();
  InstanceHandle_t handle;
  EXPECT_TRUE(type.getKey(&msg, &handle)) << type.getName();
  return handle;
}

// Plain samples with a distinct value in every field, so a swapped or dropped field shows.
ais::PositionReport plain_report() {
  ais::PositionReport r;
  r.mmsi = 257'123'456;
  r.ais_class = ais::AisClass::kB;
  r.sequence_number = 0x1'0000'0007ULL;  // above 32 bits
  r.source_time_ns = 1'700'000'000'123'456'789;
  r.navigation_status = 3;
  r.rate_of_turn_deg_per_min = -17.125;
  r.sog_kn = 11.3;
  r.position_accuracy_high = true;
  r.longitude_deg = 10.395123456789;
  r.latitude_deg = 63.430512345678;
  r.cog_deg = 87.25;
  r.true_heading_deg = 359.6;
  r.utc_second = 61;
  r.manoeuvre_indicator = 2;
  r.raim = true;
  return r;
}

ais::StaticVoyageData plain_static() {
  ais::StaticVoyageData d;
  d.mmsi = 257'123'456;
  d.ais_class = ais::AisClass::kB;
  d.sequence_number = 3;
  d.source_time_ns = 1'700'000'000'000'000'001;
  d.imo = 9'074'729;
  d.call_sign = "LAXY7";
  d.name = "KNM MAUD";
  d.ship_type = 35;
  d.to_bow_m = 120;
  d.to_stern_m = 61;
  d.to_port_m = 12;
  d.to_starboard_m = 14;
  d.epfd_type = 8;
  d.eta_month = 6;
  d.eta_day = 30;
  d.eta_hour = 23;
  d.eta_minute = 59;
  d.draught_m = 8.4;
  d.destination = "BERGEN";
  return d;
}

ais::OwnShipState plain_own_ship() {
  ais::OwnShipState s;
  s.position = plain_report();
  s.position.mmsi = 257'000'002;
  s.linear_velocity_valid = true;
  s.surge_mps = 4.25;
  s.sway_mps = -0.375;
  s.yaw_rate_valid = true;
  s.yaw_rate_radps = 0.0125;
  return s;
}

ais::ThrustCommand plain_thrust() {
  return {257'000'002,
          7,
          123'456'789'012ULL,
          1'700'000'000'000'000'002,
          250'000'000,
          1'699'999'999'900'000'001,
          1'699'999'999'980'000'004,
          42,
          12.5,
          -3.75,
          0.625};
}

ais::StationSetpoint plain_setpoint() {
  return {257'000'002,
          257'000'001,
          11,
          1'700'000'000'000'000'003,
          40.0,
          1.5707963267948966,
          -0.125,
          ais::Scheme::kVirtualVehicle,
          ais::Feedback::kOutput,
          ais::StationAction::kBreakAway};
}

ais::CoordinationStatus plain_status() {
  ais::CoordinationStatus s;
  s.vessel_mmsi = 257'000'002;
  s.follower_id = 9;
  s.leader_mmsi = 257'000'001;
  s.sequence_number = 12;
  s.source_time_ns = 1'700'000'000'000'000'004;
  s.mode = ais::CoordinationMode::kPredicting;
  s.scheme = ais::Scheme::kObserverController;
  s.feedback = ais::Feedback::kState;
  s.along_error_m = 0.5;
  s.across_error_m = -0.25;
  s.heading_error_rad = 0.0625;
  s.reference_distance_m = 40.0;
  s.reference_bearing_rad = -1.5707963267948966;
  s.reference_heading_offset_rad = 0.03125;
  s.leader_surge_mps = 5.5;
  s.leader_sway_mps = 0.125;
  s.leader_yaw_rate_radps = -0.01;
  s.report_age_s = 0.35;
  s.report_rate_hz = 9.5;
  s.reports_received = 1000;
  s.reports_rejected = 3;
  s.reports_lost = 17;
  s.reports_deadline_missed = 21;
  s.reports_dds_lost = 22;
  s.leader_alive = true;
  s.own_states_received = 2000;
  s.own_states_rejected = 4;
  s.own_states_lost = 5;
  s.own_states_deadline_missed = 23;
  s.setpoints_applied = 6;
  s.setpoints_refused = 7;
  s.setpoints_rejected = 8;
  s.commands_sent = 30'000;
  s.commands_deadline_missed = 24;
  s.saturated_x = true;
  s.saturated_y = false;
  s.saturated_z = true;
  s.saturation_fraction = 0.2;
  s.leader_estimate_valid = true;
  s.leader_estimate_latitude_deg = 63.4305;
  s.leader_estimate_longitude_deg = 10.3951;
  s.leader_estimate_heading_rad = 1.25;
  s.broken_away = true;
  s.nearest_follower_mmsi = 257000003;
  s.nearest_follower_distance_m = 12.25;
  s.separation_alarm = true;
  s.pair_failed = true;
  return s;
}

TEST(DdsTypesTest, TypeNamesAreInTheIdlModule) {
  EXPECT_STREQ(PositionReportPubSubType().getName(), "alongside::dds::PositionReport");
  EXPECT_STREQ(StaticVoyageDataPubSubType().getName(), "alongside::dds::StaticVoyageData");
  EXPECT_STREQ(OwnShipStatePubSubType().getName(), "alongside::dds::OwnShipState");
  EXPECT_STREQ(ThrustCommandPubSubType().getName(), "alongside::dds::ThrustCommand");
  EXPECT_STREQ(StationSetpointPubSubType().getName(), "alongside::dds::StationSetpoint");
  EXPECT_STREQ(CoordinationStatusPubSubType().getName(), "alongside::dds::CoordinationStatus");
}

TEST(DdsTypesTest, SentinelConstantsMatchThePlainMirror) {
  EXPECT_EQ(SOG_NOT_AVAILABLE_KN, ais::kSogNotAvailableKn);
  EXPECT_EQ(LONGITUDE_NOT_AVAILABLE_DEG, ais::kLongitudeNotAvailableDeg);
  EXPECT_EQ(LATITUDE_NOT_AVAILABLE_DEG, ais::kLatitudeNotAvailableDeg);
  EXPECT_EQ(COG_NOT_AVAILABLE_DEG, ais::kCogNotAvailableDeg);
  EXPECT_EQ(HEADING_NOT_AVAILABLE_DEG, ais::kHeadingNotAvailableDeg);
  EXPECT_EQ(ROT_NOT_AVAILABLE_DEG_PER_MIN, ais::kRotNotAvailableDegPerMin);
  EXPECT_EQ(NAVIGATION_STATUS_NOT_AVAILABLE, ais::kNavigationStatusNotAvailable);
  EXPECT_EQ(UTC_SECOND_NOT_AVAILABLE, ais::kUtcSecondNotAvailable);
  EXPECT_EQ(MANOEUVRE_NOT_AVAILABLE, ais::kManoeuvreNotAvailable);
}

// Each type: plain -> DDS -> CDR -> DDS -> plain is the identity, and the adapter's DDS
// sample equals the deserialized one.
TEST(DdsRoundTripTest, PositionReport) {
  const ais::PositionReport plain = plain_report();
  const PositionReport msg = to_dds(plain);
  EXPECT_EQ(msg.mmsi(), plain.mmsi);
  EXPECT_EQ(msg.ais_class(), AIS_CLASS_B);
  EXPECT_EQ(msg.true_heading_deg(), 359.6);
  const PositionReport out = cdr_round_trip<PositionReportPubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsRoundTripTest, PositionReportSentinelsSurvive) {
  ais::PositionReport plain;  // every field at its sentinel
  plain.mmsi = 257'000'001;
  const ais::PositionReport back =
      to_plain(cdr_round_trip<PositionReportPubSubType>(to_dds(plain)));
  EXPECT_EQ(back, plain);
  const auto fix = ais::decode(back);
  ASSERT_TRUE(fix.ok());
  EXPECT_FALSE(fix.value().position);
  EXPECT_FALSE(fix.value().heading_rad);
  EXPECT_FALSE(fix.value().rate_of_turn_radps);
}

TEST(DdsRoundTripTest, StaticVoyageData) {
  const ais::StaticVoyageData plain = plain_static();
  const StaticVoyageData msg = to_dds(plain);
  EXPECT_EQ(msg.name().to_string(), "KNM MAUD");
  const StaticVoyageData out = cdr_round_trip<StaticVoyageDataPubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsRoundTripTest, StaticStringsAtAndBeyondTheirBounds) {
  ais::StaticVoyageData plain = plain_static();
  plain.call_sign = "ABCDEFG";                 // 7: the bound
  plain.name = "ABCDEFGHIJKLMNOPQRST";         // 20
  plain.destination = "ABCDEFGHIJKLMNOPQRST";  // 20
  EXPECT_EQ(to_plain(cdr_round_trip<StaticVoyageDataPubSubType>(to_dds(plain))), plain);
  // Beyond the bound: validate() rejects it, and to_dds() would truncate (documented).
  plain.call_sign = "ABCDEFGH";
  EXPECT_EQ(ais::validate(plain).error().field, "StaticVoyageData.call_sign");
  EXPECT_EQ(to_dds(plain).call_sign().to_string(), "ABCDEFG");
}

TEST(DdsRoundTripTest, OwnShipState) {
  const ais::OwnShipState plain = plain_own_ship();
  const OwnShipState msg = to_dds(plain);
  EXPECT_EQ(msg.mmsi(), 257'000'002U);
  EXPECT_EQ(msg.surge_mps(), 4.25);
  EXPECT_EQ(msg.latitude_deg(), plain.position.latitude_deg);
  const OwnShipState out = cdr_round_trip<OwnShipStatePubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsRoundTripTest, ThrustCommand) {
  const ais::ThrustCommand plain = plain_thrust();
  const ThrustCommand msg = to_dds(plain);
  EXPECT_EQ(msg.force_y_n(), -3.75);
  EXPECT_EQ(msg.valid_for_ns(), 250'000'000);
  EXPECT_EQ(msg.own_state_time_ns(), 1'699'999'999'980'000'004);
  EXPECT_EQ(msg.setpoints_taken(), 42U);
  const ThrustCommand out = cdr_round_trip<ThrustCommandPubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsRoundTripTest, StationSetpoint) {
  const ais::StationSetpoint plain = plain_setpoint();
  const StationSetpoint msg = to_dds(plain);
  EXPECT_EQ(msg.scheme(), SCHEME_VIRTUAL_VEHICLE);
  EXPECT_EQ(msg.feedback(), FEEDBACK_OUTPUT);
  const StationSetpoint out = cdr_round_trip<StationSetpointPubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsRoundTripTest, CoordinationStatus) {
  const ais::CoordinationStatus plain = plain_status();
  const CoordinationStatus msg = to_dds(plain);
  EXPECT_EQ(msg.mode(), MODE_PREDICTING);
  EXPECT_EQ(msg.reports_lost(), 17U);
  EXPECT_EQ(msg.reports_deadline_missed(), 21U);
  EXPECT_EQ(msg.reports_dds_lost(), 22U);
  EXPECT_TRUE(msg.leader_alive());
  EXPECT_EQ(msg.own_states_deadline_missed(), 23U);
  EXPECT_EQ(msg.commands_deadline_missed(), 24U);
  const CoordinationStatus out = cdr_round_trip<CoordinationStatusPubSubType>(msg);
  EXPECT_EQ(out, msg);
  EXPECT_EQ(to_plain(out), plain);
}

TEST(DdsKeyTest, KeyIsTheMmsiAlone) {
  ais::PositionReport a = plain_report();
  ais::PositionReport b = plain_report();
  b.sog_kn = 3.0;
  b.sequence_number = 99;
  ais::PositionReport c = plain_report();
  c.mmsi = 257'999'999;
  EXPECT_EQ(key_of<PositionReportPubSubType>(to_dds(a)),
            key_of<PositionReportPubSubType>(to_dds(b)));
  EXPECT_NE(key_of<PositionReportPubSubType>(to_dds(a)),
            key_of<PositionReportPubSubType>(to_dds(c)));

  ais::ThrustCommand t1 = plain_thrust();
  ais::ThrustCommand t2 = plain_thrust();
  t2.follower_id = 8;  // a second follower for the same vessel: same instance
  EXPECT_EQ(key_of<ThrustCommandPubSubType>(to_dds(t1)),
            key_of<ThrustCommandPubSubType>(to_dds(t2)));
  // Every type has a key.
  key_of<StaticVoyageDataPubSubType>(to_dds(plain_static()));
  key_of<OwnShipStatePubSubType>(to_dds(plain_own_ship()));
  key_of<StationSetpointPubSubType>(to_dds(plain_setpoint()));
  key_of<CoordinationStatusPubSubType>(to_dds(plain_status()));
}

TEST(DdsAdapterTest, OutOfRangeWireValuesReachValidation) {
  // An enum or sentinel-like value that is out of range on the wire is copied as it is, so
  // validate() sees it and names it.
  PositionReport msg = to_dds(plain_report());
  msg.ais_class(static_cast<AisClass>(5));
  EXPECT_EQ(ais::validate(to_plain(cdr_round_trip<PositionReportPubSubType>(msg))).error().field,
            "PositionReport.ais_class");
  msg = to_dds(plain_report());
  msg.latitude_deg(90.5);
  const auto fix = ais::decode(to_plain(msg));
  ASSERT_FALSE(fix.ok());
  EXPECT_EQ(fix.error().message(),
            "PositionReport.latitude_deg = 90.5: expected [-90, 90] deg, or 91 (n/a)");
  CoordinationStatus status = to_dds(plain_status());
  status.mode(static_cast<CoordinationMode>(42));
  EXPECT_EQ(ais::validate(to_plain(status)).error().field, "CoordinationStatus.mode");
}

TEST(DdsAdapterTest, DecodeEncodeThroughTheWire) {
  // The publisher's path (fix -> encode -> to_dds -> CDR) and the subscriber's (CDR ->
  // to_plain -> decode) meet.
  const ais::PositionFix fix = ais::decode(plain_report()).value();
  const PositionReport wire =
      cdr_round_trip<PositionReportPubSubType>(to_dds(ais::encode(fix).value()));
  const auto back = ais::decode(to_plain(wire));
  ASSERT_TRUE(back.ok()) << back.error().message();
  EXPECT_EQ(back.value().mmsi, fix.mmsi);
  EXPECT_EQ(back.value().position, fix.position);
  EXPECT_NEAR(*back.value().heading_rad, *fix.heading_rad, 1e-12);
  EXPECT_NEAR(*back.value().sog_mps, *fix.sog_mps, 1e-12);
}

}  // namespace
}  // namespace alongside::dds
