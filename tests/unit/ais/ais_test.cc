// AIS <-> SI adapter: sentinels, ranges, unit conversions, WGS84 <-> local NED
// (common/ais). Table-driven where the cases are a list.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/model/angles.h"

namespace alongside::ais {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A class A report with every field available.
PositionReport good_report() {
  PositionReport r;
  r.mmsi = 257'123'456;
  r.ais_class = AisClass::kA;
  r.sequence_number = 42;
  r.source_time_ns = 1'700'000'000'123'456'789;
  r.navigation_status = 0;
  r.rate_of_turn_deg_per_min = 12.5;
  r.sog_kn = 11.3;
  r.position_accuracy_high = true;
  r.longitude_deg = 10.3951;
  r.latitude_deg = 63.4305;
  r.cog_deg = 87.25;
  r.true_heading_deg = 85.5;
  r.utc_second = 9;
  r.manoeuvre_indicator = 1;
  r.raim = true;
  return r;
}

using Mutation = std::function<void(PositionReport&)>;

// ---- Sentinels -------------------------------------------------------------------------------

struct SentinelCase {
  const char* name;
  Mutation set;
  std::function<bool(const PositionFix&)> is_missing;
};

TEST(AisSentinelTest, EverySentinelDecodesToNullopt) {
  const auto nav = [](const PositionFix& f) { return !f.navigation_status.has_value(); };
  const auto rot = [](const PositionFix& f) { return !f.rate_of_turn_radps.has_value(); };
  const auto sog = [](const PositionFix& f) { return !f.sog_mps.has_value(); };
  const auto pos = [](const PositionFix& f) { return !f.position.has_value(); };
  const auto cog = [](const PositionFix& f) { return !f.cog_rad.has_value(); };
  const auto hdg = [](const PositionFix& f) { return !f.heading_rad.has_value(); };
  const auto utc = [](const PositionFix& f) { return !f.utc_second.has_value(); };
  const auto man = [](const PositionFix& f) { return !f.special_manoeuvre.has_value(); };
  const std::vector<SentinelCase> cases = {
      {"navigation_status 15", [](auto& r) { r.navigation_status = 15; }, nav},
      {"rot -731.386", [](auto& r) { r.rate_of_turn_deg_per_min = -731.386; }, rot},
      {"rot -(128/4.733)^2",
       [](auto& r) { r.rate_of_turn_deg_per_min = -(128.0 / 4.733) * (128.0 / 4.733); }, rot},
      {"sog 102.3", [](auto& r) { r.sog_kn = 102.3; }, sog},
      {"sog 1023 * 0.1", [](auto& r) { r.sog_kn = 1023 * 0.1; }, sog},
      {"lon 181", [](auto& r) { r.longitude_deg = 181.0; }, pos},
      {"lon 0x6791AC0 / 600000", [](auto& r) { r.longitude_deg = 0x6791AC0 / 600000.0; }, pos},
      {"lat 91", [](auto& r) { r.latitude_deg = 91.0; }, pos},
      {"lat 0x3412140 / 600000", [](auto& r) { r.latitude_deg = 0x3412140 / 600000.0; }, pos},
      {"lat and lon n/a",
       [](auto& r) {
         r.latitude_deg = 91.0;
         r.longitude_deg = 181.0;
       },
       pos},
      {"cog 360", [](auto& r) { r.cog_deg = 360.0; }, cog},
      {"cog 3600 * 0.1", [](auto& r) { r.cog_deg = 3600 * 0.1; }, cog},
      {"heading 511", [](auto& r) { r.true_heading_deg = 511.0; }, hdg},
      {"utc_second 60", [](auto& r) { r.utc_second = 60; }, utc},
      {"utc_second 61 (manual)", [](auto& r) { r.utc_second = 61; }, utc},
      {"utc_second 62 (dead reckoning)", [](auto& r) { r.utc_second = 62; }, utc},
      {"utc_second 63 (inoperative)", [](auto& r) { r.utc_second = 63; }, utc},
      {"manoeuvre 0", [](auto& r) { r.manoeuvre_indicator = 0; }, man},
  };
  const auto baseline = decode(good_report());
  ASSERT_TRUE(baseline.ok());
  for (const auto& c : cases) {
    PositionReport r = good_report();
    c.set(r);
    const auto fix = decode(r);
    ASSERT_TRUE(fix.ok()) << c.name << ": " << fix.error().message();
    EXPECT_TRUE(c.is_missing(fix.value())) << c.name;
    EXPECT_FALSE(c.is_missing(baseline.value())) << c.name << " (baseline)";
  }
}

TEST(AisSentinelTest, DefaultReportIsAllNotAvailable) {
  PositionReport r;
  r.mmsi = 257'000'001;
  const auto fix = decode(r);
  ASSERT_TRUE(fix.ok()) << fix.error().message();
  const PositionFix& f = fix.value();
  EXPECT_FALSE(f.navigation_status);
  EXPECT_FALSE(f.rate_of_turn_radps);
  EXPECT_FALSE(f.sog_mps);
  EXPECT_FALSE(f.position);
  EXPECT_FALSE(f.cog_rad);
  EXPECT_FALSE(f.heading_rad);
  EXPECT_FALSE(f.utc_second);
  EXPECT_FALSE(f.special_manoeuvre);
}

TEST(AisSentinelTest, ZeroIsAValueNotAMissingOne) {
  PositionReport r = good_report();
  r.rate_of_turn_deg_per_min = 0.0;
  r.sog_kn = 0.0;
  r.cog_deg = 0.0;
  r.true_heading_deg = 0.0;
  r.latitude_deg = 0.0;
  r.longitude_deg = 0.0;
  const auto fix = decode(r);
  ASSERT_TRUE(fix.ok());
  EXPECT_EQ(fix.value().rate_of_turn_radps, 0.0);
  EXPECT_EQ(fix.value().sog_mps, 0.0);
  EXPECT_EQ(fix.value().cog_rad, 0.0);
  EXPECT_EQ(fix.value().heading_rad, 0.0);
  EXPECT_EQ(fix.value().position, (GeoPoint{0.0, 0.0}));
}

// ---- Boundaries accepted ----------------------------------------------------------------------

struct FieldCase {
  const char* name;
  Mutation set;
};

TEST(AisValidateTest, BoundaryValuesAccepted) {
  const std::vector<FieldCase> cases = {
      {"mmsi 100000000", [](auto& r) { r.mmsi = 100'000'000; }},
      {"mmsi 999999999", [](auto& r) { r.mmsi = 999'999'999; }},
      {"class B", [](auto& r) { r.ais_class = AisClass::kB; }},
      {"source time 0", [](auto& r) { r.source_time_ns = 0; }},
      {"navigation_status 14", [](auto& r) { r.navigation_status = 14; }},
      {"rot +max", [](auto& r) { r.rate_of_turn_deg_per_min = kRotMaxDegPerMin; }},
      {"rot -max", [](auto& r) { r.rate_of_turn_deg_per_min = -kRotMaxDegPerMin; }},
      {"rot 720.0032", [](auto& r) { r.rate_of_turn_deg_per_min = 720.0032; }},
      {"rot -128 deg/min is a turn, not n/a", [](auto& r) { r.rate_of_turn_deg_per_min = -128; }},
      {"sog 0", [](auto& r) { r.sog_kn = 0.0; }},
      {"sog 102.2", [](auto& r) { r.sog_kn = 102.2; }},
      {"lon -180", [](auto& r) { r.longitude_deg = -180.0; }},
      {"lon 180", [](auto& r) { r.longitude_deg = 180.0; }},
      {"lat -90", [](auto& r) { r.latitude_deg = -90.0; }},
      {"lat 90", [](auto& r) { r.latitude_deg = 90.0; }},
      {"cog 0", [](auto& r) { r.cog_deg = 0.0; }},
      {"cog just below 360", [](auto& r) { r.cog_deg = std::nextafter(360.0, 0.0); }},
      {"cog 359.9", [](auto& r) { r.cog_deg = 359.9; }},
      {"heading 0", [](auto& r) { r.true_heading_deg = 0.0; }},
      {"heading 359", [](auto& r) { r.true_heading_deg = 359.0; }},
      {"heading 359.6 (full precision)", [](auto& r) { r.true_heading_deg = 359.6; }},
      {"heading just below 360", [](auto& r) { r.true_heading_deg = std::nextafter(360.0, 0.0); }},
      {"utc_second 0", [](auto& r) { r.utc_second = 0; }},
      {"utc_second 59", [](auto& r) { r.utc_second = 59; }},
      {"manoeuvre 2", [](auto& r) { r.manoeuvre_indicator = 2; }},
  };
  for (const auto& c : cases) {
    PositionReport r = good_report();
    c.set(r);
    const auto v = validate(r);
    EXPECT_TRUE(v.ok()) << c.name << ": " << (v.ok() ? "" : v.error().message());
    EXPECT_TRUE(decode(r).ok()) << c.name;
  }
}

// ---- Out of range rejected, naming the field -------------------------------------------------

struct RejectCase {
  const char* name;
  Mutation set;
  const char* field;
  double value;
};

TEST(AisValidateTest, OutOfRangeRejectedNamingFieldAndValue) {
  const std::vector<RejectCase> cases = {
      {"mmsi 8 digits", [](auto& r) { r.mmsi = 99'999'999; }, "PositionReport.mmsi", 99'999'999},
      {"mmsi 10 digits", [](auto& r) { r.mmsi = 1'000'000'000; }, "PositionReport.mmsi", 1e9},
      {"mmsi 0", [](auto& r) { r.mmsi = 0; }, "PositionReport.mmsi", 0},
      {"class 7", [](auto& r) { r.ais_class = static_cast<AisClass>(7); },
       "PositionReport.ais_class", 7},
      {"negative time", [](auto& r) { r.source_time_ns = -5; }, "PositionReport.source_time_ns",
       -5},
      {"navigation_status 16", [](auto& r) { r.navigation_status = 16; },
       "PositionReport.navigation_status", 16},
      {"rot 720.1", [](auto& r) { r.rate_of_turn_deg_per_min = 720.1; },
       "PositionReport.rate_of_turn_deg_per_min", 720.1},
      {"rot -720.1", [](auto& r) { r.rate_of_turn_deg_per_min = -720.1; },
       "PositionReport.rate_of_turn_deg_per_min", -720.1},
      {"rot -800", [](auto& r) { r.rate_of_turn_deg_per_min = -800; },
       "PositionReport.rate_of_turn_deg_per_min", -800},
      {"rot -731.5 (beyond the sentinel's tolerance)",
       [](auto& r) { r.rate_of_turn_deg_per_min = -731.5; },
       "PositionReport.rate_of_turn_deg_per_min", -731.5},
      {"rot nan", [](auto& r) { r.rate_of_turn_deg_per_min = kNan; },
       "PositionReport.rate_of_turn_deg_per_min", kNan},
      {"sog -0.1", [](auto& r) { r.sog_kn = -0.1; }, "PositionReport.sog_kn", -0.1},
      {"sog 102.25", [](auto& r) { r.sog_kn = 102.25; }, "PositionReport.sog_kn", 102.25},
      {"sog 102.4", [](auto& r) { r.sog_kn = 102.4; }, "PositionReport.sog_kn", 102.4},
      {"sog inf", [](auto& r) { r.sog_kn = kInf; }, "PositionReport.sog_kn", kInf},
      {"lon 180.5", [](auto& r) { r.longitude_deg = 180.5; }, "PositionReport.longitude_deg",
       180.5},
      {"lon -181", [](auto& r) { r.longitude_deg = -181.0; }, "PositionReport.longitude_deg",
       -181.0},
      {"lon 182", [](auto& r) { r.longitude_deg = 182.0; }, "PositionReport.longitude_deg", 182.0},
      {"lon nan", [](auto& r) { r.longitude_deg = kNan; }, "PositionReport.longitude_deg", kNan},
      {"lat 90.5", [](auto& r) { r.latitude_deg = 90.5; }, "PositionReport.latitude_deg", 90.5},
      {"lat -90.0001", [](auto& r) { r.latitude_deg = -90.0001; }, "PositionReport.latitude_deg",
       -90.0001},
      {"lat -91", [](auto& r) { r.latitude_deg = -91.0; }, "PositionReport.latitude_deg", -91.0},
      {"lat 95.5", [](auto& r) { r.latitude_deg = 95.5; }, "PositionReport.latitude_deg", 95.5},
      {"lat -inf", [](auto& r) { r.latitude_deg = -kInf; }, "PositionReport.latitude_deg", -kInf},
      {"cog -0.1", [](auto& r) { r.cog_deg = -0.1; }, "PositionReport.cog_deg", -0.1},
      {"cog 360.1", [](auto& r) { r.cog_deg = 360.1; }, "PositionReport.cog_deg", 360.1},
      {"cog 400", [](auto& r) { r.cog_deg = 400; }, "PositionReport.cog_deg", 400},
      {"cog nan", [](auto& r) { r.cog_deg = kNan; }, "PositionReport.cog_deg", kNan},
      {"heading 360", [](auto& r) { r.true_heading_deg = 360.0; },
       "PositionReport.true_heading_deg", 360.0},
      {"heading 510", [](auto& r) { r.true_heading_deg = 510.0; },
       "PositionReport.true_heading_deg", 510.0},
      {"heading -1", [](auto& r) { r.true_heading_deg = -1.0; }, "PositionReport.true_heading_deg",
       -1.0},
      {"heading nan", [](auto& r) { r.true_heading_deg = kNan; }, "PositionReport.true_heading_deg",
       kNan},
      {"utc_second 64", [](auto& r) { r.utc_second = 64; }, "PositionReport.utc_second", 64},
      {"manoeuvre 3", [](auto& r) { r.manoeuvre_indicator = 3; },
       "PositionReport.manoeuvre_indicator", 3},
  };
  for (const auto& c : cases) {
    PositionReport r = good_report();
    c.set(r);
    const auto v = validate(r);
    ASSERT_FALSE(v.ok()) << c.name;
    EXPECT_EQ(v.error().field, c.field) << c.name;
    if (std::isnan(c.value)) {
      EXPECT_TRUE(std::isnan(v.error().value)) << c.name;
    } else {
      EXPECT_EQ(v.error().value, c.value) << c.name;
    }
    const std::string message = v.error().message();
    EXPECT_NE(message.find(c.field), std::string::npos) << message;
    const auto fix = decode(r);
    ASSERT_FALSE(fix.ok()) << c.name;
    EXPECT_EQ(fix.error().field, v.error().field) << c.name;
  }
}

TEST(AisValidateTest, MessageNamesFieldValueAndRange) {
  PositionReport r = good_report();
  r.latitude_deg = 95.5;
  EXPECT_EQ(validate(r).error().message(),
            "PositionReport.latitude_deg = 95.5: expected [-90, 90] deg, or 91 (n/a)");
  r = good_report();
  r.sog_kn = kNan;
  EXPECT_EQ(validate(r).error().message(),
            "PositionReport.sog_kn = nan: expected [0, 102.2] kn, or 102.3 (n/a)");
  r = good_report();
  r.mmsi = 12345;
  EXPECT_EQ(validate(r).error().message(),
            "PositionReport.mmsi = 12345: expected 9 digits, [100000000, 999999999]");
}

TEST(AisValidateTest, OwnShipStateNamesItsOwnFields) {
  OwnShipState s;
  s.position = good_report();
  s.linear_velocity_valid = true;
  s.surge_mps = 2.0;
  EXPECT_TRUE(validate(s).ok());
  s.position.latitude_deg = -95.0;
  EXPECT_EQ(validate(s).error().field, "OwnShipState.latitude_deg");
  s.position = good_report();
  s.sway_mps = kNan;
  EXPECT_EQ(validate(s).error().field, "OwnShipState.sway_mps");
}

// ---- Static and voyage data -------------------------------------------------------------------

StaticVoyageData good_static() {
  StaticVoyageData d;
  d.mmsi = 257'123'456;
  d.imo = 9'074'729;
  d.call_sign = "LAXY7";
  d.name = "KNM MAUD";
  d.ship_type = 35;
  d.to_bow_m = 120;
  d.to_stern_m = 61;
  d.to_port_m = 12;
  d.to_starboard_m = 14;
  d.epfd_type = 1;
  d.eta_month = 6;
  d.eta_day = 30;
  d.eta_hour = 23;
  d.eta_minute = 59;
  d.draught_m = 8.4;
  d.destination = "BERGEN";
  return d;
}

TEST(AisStaticTest, ValidAndNotAvailable) {
  EXPECT_TRUE(validate(good_static()).ok());
  StaticVoyageData d;  // every field n/a
  d.mmsi = 257'123'456;
  EXPECT_TRUE(validate(d).ok()) << validate(d).error().message();
  EXPECT_FALSE(hull_geometry(d));
  EXPECT_FALSE(draught_m(d));
}

TEST(AisStaticTest, OutOfRangeRejected) {
  struct Case {
    std::function<void(StaticVoyageData&)> set;
    const char* field;
    double value;
  };
  const std::vector<Case> cases = {
      {[](auto& d) { d.mmsi = 5; }, "StaticVoyageData.mmsi", 5},
      {[](auto& d) { d.imo = 123; }, "StaticVoyageData.imo", 123},
      {[](auto& d) { d.call_sign = "LAXY7890"; }, "StaticVoyageData.call_sign", 8},
      {[](auto& d) { d.name = "KNM Maud"; }, "StaticVoyageData.name", 'a'},
      {[](auto& d) { d.name = std::string(21, 'A'); }, "StaticVoyageData.name", 21},
      {[](auto& d) { d.to_bow_m = 512; }, "StaticVoyageData.to_bow_m", 512},
      {[](auto& d) { d.to_stern_m = 600; }, "StaticVoyageData.to_stern_m", 600},
      {[](auto& d) { d.to_port_m = 64; }, "StaticVoyageData.to_port_m", 64},
      {[](auto& d) { d.to_starboard_m = 64; }, "StaticVoyageData.to_starboard_m", 64},
      {[](auto& d) { d.epfd_type = 16; }, "StaticVoyageData.epfd_type", 16},
      {[](auto& d) { d.eta_month = 13; }, "StaticVoyageData.eta_month", 13},
      {[](auto& d) { d.eta_day = 32; }, "StaticVoyageData.eta_day", 32},
      {[](auto& d) { d.eta_hour = 25; }, "StaticVoyageData.eta_hour", 25},
      {[](auto& d) { d.eta_minute = 61; }, "StaticVoyageData.eta_minute", 61},
      {[](auto& d) { d.draught_m = 25.6; }, "StaticVoyageData.draught_m", 25.6},
      {[](auto& d) { d.draught_m = -0.1; }, "StaticVoyageData.draught_m", -0.1},
      {[](auto& d) { d.destination = "bergen"; }, "StaticVoyageData.destination", 'b'},
  };
  for (const auto& c : cases) {
    StaticVoyageData d = good_static();
    c.set(d);
    const auto v = validate(d);
    ASSERT_FALSE(v.ok()) << c.field;
    EXPECT_EQ(v.error().field, c.field);
    EXPECT_EQ(v.error().value, c.value) << c.field;
  }
  StaticVoyageData d = good_static();
  d.draught_m = kNan;
  EXPECT_EQ(validate(d).error().field, "StaticVoyageData.draught_m");
}

TEST(AisStaticTest, HullGeometryFromAntennaOffsets) {
  const auto hull = hull_geometry(good_static());
  ASSERT_TRUE(hull);
  EXPECT_DOUBLE_EQ(hull->length_m, 181.0);
  EXPECT_DOUBLE_EQ(hull->beam_m, 26.0);
  // Antenna 120 m aft of the bow, 61 m forward of the stern: the centre is 29.5 m ahead of it;
  // 12 m from port, 14 m from starboard: the centre is 1 m to starboard of it.
  EXPECT_DOUBLE_EQ(hull->antenna_to_centre_b_m.x(), 29.5);
  EXPECT_DOUBLE_EQ(hull->antenna_to_centre_b_m.y(), 1.0);
  EXPECT_EQ(draught_m(good_static()), 8.4);
}

// ---- Link messages (SI) -----------------------------------------------------------------------

TEST(AisLinkValidateTest, ThrustSetpointStatus) {
  ThrustCommand c{257'000'002, 1, 7, 1'000, 200'000'000, 900, 0, 0, 10.0, -2.0, 0.5};
  EXPECT_TRUE(validate(c).ok());
  c.leader_report_time_ns = -1;
  EXPECT_EQ(validate(c).error().field, "ThrustCommand.leader_report_time_ns");
  c.leader_report_time_ns = 900;
  c.valid_for_ns = 0;
  EXPECT_EQ(validate(c).error().field, "ThrustCommand.valid_for_ns");
  c.valid_for_ns = 1;
  c.moment_z_nm = kNan;
  EXPECT_EQ(validate(c).error().field, "ThrustCommand.moment_z_nm");

  StationSetpoint s{
      257'000'002,      257'000'001, 1, 0, 40.0, kPi / 2, 0.0, Scheme::kVirtualVehicle,
      Feedback::kOutput};
  EXPECT_TRUE(validate(s).ok());
  s.distance_m = -1.0;
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.distance_m");
  s.distance_m = 40.0;
  s.bearing_rad = 4.0;
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.bearing_rad");
  s.bearing_rad = 0.0;
  s.feedback = static_cast<Feedback>(3);
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.feedback");
  s.feedback = Feedback::kState;
  s.action = static_cast<StationAction>(4);
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.action");
  s.action = StationAction::kSwitchScheme;
  EXPECT_TRUE(validate(s).ok());
  s.scheme = Scheme::kUnspecified;  // a scheme switch must name the scheme
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.scheme");
  s.action = StationAction::kApproach;
  EXPECT_TRUE(validate(s).ok());
  s.leader_mmsi = 1;
  EXPECT_EQ(validate(s).error().field, "StationSetpoint.leader_mmsi");

  CoordinationStatus st;
  st.vessel_mmsi = 257'000'002;
  st.leader_mmsi = 257'000'001;
  st.mode = CoordinationMode::kCoordinating;
  EXPECT_TRUE(validate(st).ok());
  st.saturation_fraction = 1.5;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.saturation_fraction");
  st.saturation_fraction = 0.0;
  st.leader_estimate_latitude_deg = 91.0;  // n/a is fine while not valid
  EXPECT_TRUE(validate(st).ok());
  st.leader_estimate_valid = true;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.leader_estimate_latitude_deg");
  st.leader_estimate_latitude_deg = 63.0;
  st.leader_estimate_longitude_deg = 10.0;
  st.leader_estimate_heading_rad = kNan;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.leader_estimate_heading_rad");
  st.leader_estimate_heading_rad = 1.0;
  EXPECT_TRUE(validate(st).ok());
  st.mode = static_cast<CoordinationMode>(9);
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.mode");
  st.mode = CoordinationMode::kSafe;
  st.report_age_s = kInf;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.report_age_s");
  st.report_age_s = 0.0;
  st.reference_bearing_rad = kNan;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.reference_bearing_rad");
  st.reference_bearing_rad = 0.0;
  st.reference_distance_m = -0.5;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.reference_distance_m");
  st.reference_distance_m = 0.0;
  st.nearest_follower_distance_m = kNan;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.nearest_follower_distance_m");
  st.nearest_follower_distance_m = -1.0;
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.nearest_follower_distance_m");
  st.nearest_follower_distance_m = 12.0;
  st.nearest_follower_mmsi = 12;  // 0 is "none"; anything else must be an MMSI
  EXPECT_EQ(validate(st).error().field, "CoordinationStatus.nearest_follower_mmsi");
  st.nearest_follower_mmsi = 257'000'003;
  EXPECT_TRUE(validate(st).ok());
  // The QoS event counts and leader_alive: every value is valid.
  st.reports_deadline_missed = UINT64_MAX;
  st.reports_dds_lost = UINT64_MAX;
  st.own_states_deadline_missed = UINT64_MAX;
  st.commands_deadline_missed = UINT64_MAX;
  st.leader_alive = true;
  EXPECT_TRUE(validate(st).ok());
}

// ---- Unit conversions -------------------------------------------------------------------------

TEST(AisUnitsTest, KnownValues) {
  EXPECT_DOUBLE_EQ(knots_to_mps(1.0), 1852.0 / 3600.0);
  EXPECT_NEAR(knots_to_mps(10.0), 5.144444, 1e-6);
  EXPECT_NEAR(mps_to_knots(1.0), 1.943844, 1e-6);
  EXPECT_DOUBLE_EQ(deg_to_rad(180.0), kPi);
  EXPECT_DOUBLE_EQ(rad_to_deg(kPi / 2), 90.0);
  EXPECT_DOUBLE_EQ(deg_per_min_to_radps(60.0), kPi / 180.0);  // 1 deg/s
  EXPECT_DOUBLE_EQ(radps_to_deg_per_min(kPi / 180.0), 60.0);
}

TEST(AisUnitsTest, RoundTrips) {
  for (const double v : {0.0, 0.1, 1.0, 11.3, 52.6, 102.2, -3.5, 1e-9, 1e6}) {
    EXPECT_NEAR(mps_to_knots(knots_to_mps(v)), v, 1e-12 * std::max(1.0, std::abs(v))) << v;
    EXPECT_NEAR(rad_to_deg(deg_to_rad(v)), v, 1e-12 * std::max(1.0, std::abs(v))) << v;
    EXPECT_NEAR(radps_to_deg_per_min(deg_per_min_to_radps(v)), v,
                1e-12 * std::max(1.0, std::abs(v)))
        << v;
  }
}

TEST(AisUnitsTest, CompassToNedTable) {
  struct Case {
    double compass_deg, ned_rad;
  };
  const std::vector<Case> cases = {
      {0.0, 0.0},
      {90.0, kPi / 2},
      {180.0, kPi},
      {270.0, 1.5 * kPi},
      {359.0, 359.0 * kPi / 180},
      {360.0, 0.0},
      {-1.0, 359.0 * kPi / 180},
      {450.0, kPi / 2},
  };
  for (const auto& c : cases) {
    EXPECT_NEAR(compass_deg_to_ned_rad(c.compass_deg), c.ned_rad, 1e-12) << c.compass_deg;
  }
}

TEST(AisUnitsTest, NedToCompassWrapsIntoZeroTo360) {
  struct Case {
    double ned_rad, compass_deg;
  };
  const std::vector<Case> cases = {
      {0.0, 0.0},
      {kPi / 2, 90.0},
      {-kPi / 2, 270.0},
      {kPi, 180.0},
      {-0.01, 359.0 + (1.0 - 0.01 * 180.0 / kPi)},
      {2 * kPi, 0.0},
      {3.5 * kPi, 270.0},
      {-4 * kPi, 0.0},
      {359.0 * kPi / 180, 359.0},
  };
  for (const auto& c : cases) {
    const double deg = ned_rad_to_compass_deg(c.ned_rad);
    EXPECT_NEAR(deg, c.compass_deg, 1e-9) << c.ned_rad;
    EXPECT_GE(deg, 0.0);
    EXPECT_LT(deg, 360.0);
  }
  // A hair below zero or 2 pi never comes out as 360 (COG's n/a sentinel).
  for (const double rad : {-1e-17, -1e-300, std::nextafter(2 * kPi, 0.0), 2 * kPi - 1e-15}) {
    const double deg = ned_rad_to_compass_deg(rad);
    EXPECT_GE(deg, 0.0) << rad;
    EXPECT_LT(deg, 360.0) << rad;
  }
}

TEST(AisUnitsTest, HeadingThroughNorthWrapsSensibly) {
  // 359 deg decodes just below 2 pi, 1 deg just above 0: the unwrapper sees a +2 deg step.
  PositionReport a = good_report();
  a.true_heading_deg = 359.0;
  PositionReport b = good_report();
  b.true_heading_deg = 1.0;
  const double psi_a = decode(a).value().heading_rad.value();
  const double psi_b = decode(b).value().heading_rad.value();
  EXPECT_NEAR(psi_a, 2 * kPi - kPi / 180, 1e-12);
  EXPECT_NEAR(psi_b, kPi / 180, 1e-12);
  model::AngleUnwrapper unwrap;
  unwrap.unwrap(psi_a);
  EXPECT_NEAR(unwrap.unwrap(psi_b) - psi_a, 2 * kPi / 180, 1e-12);

  // And back: psi = 2 pi - 1e-12 publishes as 359.99... deg, a valid heading, not n/a.
  PositionFix fix = decode(good_report()).value();
  fix.heading_rad = 2 * kPi - 1e-12;
  fix.cog_rad = -1e-12;
  const auto r = encode(fix);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r.value().true_heading_deg, 359.99);
  EXPECT_LT(r.value().true_heading_deg, 360.0);
  EXPECT_GT(r.value().cog_deg, 359.99);
  EXPECT_LT(r.value().cog_deg, 360.0);
  EXPECT_TRUE(validate(r.value()).ok());
  EXPECT_TRUE(decode(r.value()).value().cog_rad.has_value());
  // Unwrapped headings of several turns encode the same as their wrapped value.
  fix.heading_rad = 6 * kPi + kPi / 2;
  EXPECT_NEAR(encode(fix).value().true_heading_deg, 90.0, 1e-9);
}

TEST(AisUnitsTest, CourseVelocityNed) {
  const Eigen::Vector2d v = course_velocity_n(2.0, kPi / 2);  // due east
  EXPECT_NEAR(v.x(), 0.0, 1e-12);
  EXPECT_NEAR(v.y(), 2.0, 1e-12);
}

// ---- decode / encode --------------------------------------------------------------------------

TEST(AisDecodeTest, ConvertsToSi) {
  const auto fix = decode(good_report());
  ASSERT_TRUE(fix.ok());
  const PositionFix& f = fix.value();
  EXPECT_EQ(f.mmsi, 257'123'456U);
  EXPECT_EQ(f.navigation_status, NavigationStatus::kUnderWayUsingEngine);
  EXPECT_NEAR(*f.rate_of_turn_radps, 12.5 * kPi / 180 / 60, 1e-15);
  EXPECT_NEAR(*f.sog_mps, 11.3 * 1852 / 3600, 1e-12);
  EXPECT_EQ(f.position, (GeoPoint{63.4305, 10.3951}));
  EXPECT_NEAR(*f.cog_rad, 87.25 * kPi / 180, 1e-12);
  EXPECT_NEAR(*f.heading_rad, 85.5 * kPi / 180, 1e-12);
  EXPECT_EQ(f.utc_second, 9);
  EXPECT_EQ(f.special_manoeuvre, false);
  EXPECT_TRUE(f.raim);
  EXPECT_TRUE(f.position_accuracy_high);
}

TEST(AisEncodeTest, RoundTripFullAndEmpty) {
  const PositionFix full = decode(good_report()).value();
  const auto encoded = encode(full);
  ASSERT_TRUE(encoded.ok()) << encoded.error().message();
  const PositionReport& r = encoded.value();
  const PositionReport g = good_report();
  EXPECT_NEAR(r.rate_of_turn_deg_per_min, g.rate_of_turn_deg_per_min, 1e-12);
  EXPECT_NEAR(r.sog_kn, g.sog_kn, 1e-12);
  EXPECT_NEAR(r.cog_deg, g.cog_deg, 1e-12);
  EXPECT_NEAR(r.true_heading_deg, g.true_heading_deg, 1e-12);
  EXPECT_EQ(r.latitude_deg, g.latitude_deg);
  EXPECT_EQ(r.longitude_deg, g.longitude_deg);
  EXPECT_EQ(r.mmsi, g.mmsi);
  EXPECT_EQ(r.sequence_number, g.sequence_number);
  EXPECT_EQ(r.source_time_ns, g.source_time_ns);
  EXPECT_EQ(r.navigation_status, g.navigation_status);
  EXPECT_EQ(r.utc_second, g.utc_second);
  EXPECT_EQ(r.manoeuvre_indicator, g.manoeuvre_indicator);
  EXPECT_EQ(r.raim, g.raim);

  PositionFix empty;
  empty.mmsi = 257'000'009;
  empty.ais_class = AisClass::kB;
  const auto sentinels = encode(empty);
  ASSERT_TRUE(sentinels.ok());
  PositionReport expected;
  expected.mmsi = 257'000'009;
  expected.ais_class = AisClass::kB;
  EXPECT_EQ(sentinels.value(), expected);  // every field at its sentinel
  EXPECT_EQ(decode(sentinels.value()).value(), empty);
}

TEST(AisEncodeTest, ClampsAndRejects) {
  PositionFix fix = decode(good_report()).value();
  fix.sog_mps = 60.0;  // 116.6 kn
  fix.rate_of_turn_radps = 1.0;
  auto r = encode(fix);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value().sog_kn, kSogMaxKn);
  EXPECT_EQ(r.value().rate_of_turn_deg_per_min, kRotMaxDegPerMin);
  fix.rate_of_turn_radps = -1.0;
  EXPECT_EQ(encode(fix).value().rate_of_turn_deg_per_min, -kRotMaxDegPerMin);
  EXPECT_TRUE(validate(encode(fix).value()).ok());
  fix.position = GeoPoint{10.0, 190.0};
  EXPECT_NEAR(encode(fix).value().longitude_deg, -170.0, 1e-12);

  struct Case {
    std::function<void(PositionFix&)> set;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](auto& f) { f.mmsi = 1; }, "PositionFix.mmsi"},
      {[](auto& f) { f.source_time_ns = -1; }, "PositionFix.source_time_ns"},
      {[](auto& f) { f.sog_mps = -0.5; }, "PositionFix.sog_mps"},
      {[](auto& f) { f.sog_mps = kNan; }, "PositionFix.sog_mps"},
      {[](auto& f) { f.heading_rad = kNan; }, "PositionFix.heading_rad"},
      {[](auto& f) { f.cog_rad = kInf; }, "PositionFix.cog_rad"},
      {[](auto& f) { f.rate_of_turn_radps = kNan; }, "PositionFix.rate_of_turn_radps"},
      {[](auto& f) {
         f.position = GeoPoint{91.0, 0.0};
       },
       "PositionFix.position.latitude_deg"},
      {[](auto& f) {
         f.position = GeoPoint{0.0, kNan};
       },
       "PositionFix.position.longitude_deg"},
      {[](auto& f) { f.utc_second = 60; }, "PositionFix.utc_second"},
      {[](auto& f) { f.navigation_status = static_cast<NavigationStatus>(15); },
       "PositionFix.navigation_status"},
  };
  for (const auto& c : cases) {
    PositionFix f = decode(good_report()).value();
    c.set(f);
    const auto e = encode(f);
    ASSERT_FALSE(e.ok()) << c.field;
    EXPECT_EQ(e.error().field, c.field);
  }
}

TEST(AisEncodeTest, OwnShipVelocityFlags) {
  OwnShipFix fix;
  fix.position = decode(good_report()).value();
  fix.velocity_uv_b_mps = Eigen::Vector2d(3.0, -0.25);
  auto s = encode(fix);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s.value().linear_velocity_valid);
  EXPECT_FALSE(s.value().yaw_rate_valid);
  EXPECT_EQ(s.value().surge_mps, 3.0);
  EXPECT_EQ(s.value().sway_mps, -0.25);
  const auto back = decode(s.value());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value().velocity_uv_b_mps, fix.velocity_uv_b_mps);
  EXPECT_FALSE(back.value().yaw_rate_radps);
  fix.yaw_rate_radps = kNan;
  EXPECT_EQ(encode(fix).error().field, "OwnShipFix.yaw_rate_radps");
}

TEST(AisEncodeTest, UtcSecondOf) {
  struct Case {
    std::int64_t ns;
    int second;
  };
  const std::vector<Case> cases = {
      {0, 0},
      {59'999'999'999, 59},
      {60'000'000'000, 0},
      {1'699'999'989'500'000'000, 9},  // 1699999980 s is a whole minute
      {-1, 59},
      {-60'000'000'000, 0}};
  for (const auto& c : cases) EXPECT_EQ(utc_second_of(c.ns), c.second) << c.ns;
}

// ---- WGS84 <-> local NED ----------------------------------------------------------------------

const std::vector<GeoPoint> kOrigins = {
    {0.0, 0.0},          // equator
    {45.0, -63.6},       // Halifax
    {63.4305, 10.3951},  // Trondheim
    {-33.86, 151.21},    // Sydney
    {78.22, 15.65},      // Svalbard
    {-60.0, 179.99},     // next to the antimeridian
};
const std::vector<Eigen::Vector2d> kOffsets_n_m = {
    {0.0, 0.0}, {100.0, -50.0}, {1000.0, 2000.0}, {-5000.0, 8000.0}, {20000.0, -15000.0}};

TEST(LocalNedFrameTest, SeaSurfaceRoundTripWithinMicrometre) {
  for (const GeoPoint& origin : kOrigins) {
    const LocalNedFrame frame(origin);
    for (const Eigen::Vector2d& p_n : kOffsets_n_m) {
      const GeoPoint geo = frame.to_geodetic_2d(p_n);
      EXPECT_LE(std::abs(frame.to_geodetic(frame.to_ned(geo)).height_m), 1e-6);
      const Eigen::Vector2d back = frame.to_ned_2d(geo);
      EXPECT_LT((back - p_n).norm(), 1e-6) << "origin " << origin.latitude_deg << ", "
                                           << origin.longitude_deg << " offset " << p_n.transpose();
    }
  }
}

TEST(LocalNedFrameTest, ThreeDimensionalRoundTripsWithinMicrometre) {
  for (const GeoPoint& origin : kOrigins) {
    const LocalNedFrame frame(origin);
    for (const Eigen::Vector2d& p : kOffsets_n_m) {
      for (const double d : {-30.0, 0.0, 12.0}) {
        const Eigen::Vector3d p_n(p.x(), p.y(), d);
        const GeoPosition geo = frame.to_geodetic(p_n);
        EXPECT_LT((frame.to_ned(geo.point, geo.height_m) - p_n).norm(), 1e-6)
            << origin.latitude_deg << " " << p_n.transpose();
        // geodetic -> NED -> geodetic, compared as NED positions.
        const GeoPosition again = frame.to_geodetic(frame.to_ned(geo.point, geo.height_m));
        EXPECT_LT((frame.to_ned(again.point, again.height_m) - p_n).norm(), 1e-6);
      }
    }
  }
}

TEST(LocalNedFrameTest, AxesAreNorthEastDown) {
  const LocalNedFrame frame({45.0, 10.0});
  // One arc minute of latitude at 45 deg is 1852.2 m on WGS84; of longitude 1314.4 m.
  const Eigen::Vector3d north = frame.to_ned({45.0 + 1.0 / 60.0, 10.0});
  EXPECT_NEAR(north.x(), 1852.2, 0.5);
  EXPECT_NEAR(north.y(), 0.0, 1e-6);
  const Eigen::Vector3d east = frame.to_ned({45.0, 10.0 + 1.0 / 60.0});
  EXPECT_NEAR(east.y(), 1314.4, 0.5);
  EXPECT_GT(east.x(), 0.0);  // the parallel curves north of the tangent plane's east axis
  EXPECT_LT(east.x(), 0.2);
  EXPECT_GT(east.z(), 0.0);  // the sea surface lies below the tangent plane: D > 0
  EXPECT_NEAR(east.z(), 1314.4 * 1314.4 / (2 * 6.37e6), 0.02);
  const Eigen::Vector3d up = frame.to_ned({45.0, 10.0}, 10.0);
  EXPECT_NEAR(up.z(), -10.0, 1e-9);
}

TEST(LocalNedFrameTest, CrossesTheAntimeridian) {
  const LocalNedFrame frame({-60.0, 179.99});
  const GeoPoint p = frame.to_geodetic_2d({0.0, 2000.0});
  EXPECT_LT(p.longitude_deg, -179.9);
  EXPECT_GT(p.longitude_deg, -180.0);
  EXPECT_LT((frame.to_ned_2d(p) - Eigen::Vector2d(0.0, 2000.0)).norm(), 1e-6);
}

TEST(LocalNedFrameTest, HeadingRotatesByMeridianConvergence) {
  const GeoPoint origin{60.0, 5.0};
  const LocalNedFrame frame(origin);
  EXPECT_TRUE(frame.rotation_to_frame(origin).isIdentity(1e-12));
  EXPECT_NEAR(frame.heading_in_frame(origin, 1.0), 1.0, 1e-12);
  // 10 km east at 60 N: true north there points west of the frame's N by ~ dlon sin(lat).
  const GeoPoint east = frame.to_geodetic_2d({0.0, 10000.0});
  const double convergence =
      (east.longitude_deg - origin.longitude_deg) * kPi / 180 * std::sin(60.0 * kPi / 180);
  EXPECT_NEAR(frame.heading_in_frame(east, 0.0), -convergence, 0.02 * convergence);
  for (const double psi : {0.0, 1.0, 3.0, -2.5}) {
    EXPECT_NEAR(frame.heading_at(east, frame.heading_in_frame(east, psi)), psi, 1e-12);
  }
  EXPECT_TRUE((frame.rotation_to_frame(east) * frame.rotation_to_frame(east).transpose())
                  .isIdentity(1e-12));
}

TEST(LocalNedFrameTest, BadOriginThrowsNamingField) {
  try {
    LocalNedFrame frame({91.0, 0.0});
    FAIL() << "no throw";
  } catch (const FrameOriginError& e) {
    EXPECT_NE(std::string(e.what()).find("LocalNedFrame.origin.latitude_deg = 91"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LocalNedFrame({0.0, kNan}), FrameOriginError);
}

}  // namespace
}  // namespace alongside::ais
