// web_json: the console's hello, state and fleet objects parsed back (docs/console.md), with AIS
// 'not available' as null, names escaped; and the JSON Lines stream's added fields.
#include "services/monitor/web_json.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tests/unit/monitor/samples.h"

namespace alongside::monitor {
namespace {

using namespace samples;  // NOLINT(build/namespaces): the test samples
using nlohmann::json;

constexpr std::uint32_t kShip = 231'000'001;
constexpr std::uint32_t kDark = 231'000'002;

std::set<std::string> keys(const json& j) {
  std::set<std::string> out;
  for (const auto& [k, v] : j.items()) out.insert(k);
  return out;
}

/// A core with the formation, a follower with its estimate, a command and two traffic ships
/// (one with heading, SOG and COG n/a), and an alarm.
MonitorCore busy_core() {
  MonitorConfig c = config();
  c.min_separation_m = 0.8;
  c.hulls[kLeader] = {2.27, 0.4};
  c.hulls[kVessel] = {1.255, 0.29};
  c.thrust_limits = {2.0, 1.5, 1.5};
  MonitorCore core(c);
  ais::StaticVoyageData sv;
  sv.mmsi = kShip;
  sv.name = "QUOTE\"BACK\\SLASH";
  sv.ship_type = 70;
  sv.to_bow_m = 10;
  sv.to_stern_m = 5;
  sv.to_port_m = 2;
  sv.to_starboard_m = 2;
  core.on_sample(sv, at(0.0));
  core.on_sample(report(kLeader, 0, 0.0, 0.0, 0.0, 0.0, 0.1), at(0.0));
  core.on_sample(report(kLeader, 1, 0.1, 0.01, 0.0, 0.0, 0.1), at(0.1));
  core.on_sample(own(0, 0.1, 0.0, -1.0, 0.0), at(0.1));
  ais::CoordinationStatus st = status(7, 0, 0.1);
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(0.01, 0.0));
  st.leader_estimate_valid = true;
  st.leader_estimate_latitude_deg = p.latitude_deg;
  st.leader_estimate_longitude_deg = p.longitude_deg;
  st.leader_estimate_heading_rad = 0.0;
  st.leader_surge_mps = 0.1;
  core.on_sample(st, at(0.1));
  core.on_sample(command(7, 0, 0.1), at(0.1));
  core.on_sample(report(kShip, 0, 0.1, 200.0, 100.0, kPi / 2, 5.0), at(0.1));
  ais::PositionReport dark = report(kDark, 0, 0.1, -300.0, 0.0, 0.0);
  dark.true_heading_deg = ais::kHeadingNotAvailableDeg;  // 511
  dark.sog_kn = ais::kSogNotAvailableKn;                 // 102.3
  dark.cog_deg = ais::kCogNotAvailableDeg;               // 360
  dark.navigation_status = ais::kNavigationStatusNotAvailable;
  dark.ais_class = ais::AisClass::kB;
  core.on_sample(dark, at(0.1));
  return core;
}

TEST(WebJson, Hello) {
  MonitorConfig c = config();
  c.min_separation_m = 0.8;
  c.hulls[kLeader] = {2.27, 0.4};
  c.hulls[kVessel] = {1.255, 0.29};
  c.tcpa_max_s = 60.0;
  HelloInfo info;
  info.version = "1.2.3";
  info.read_only = false;
  info.time_scale = 10.0;
  info.scenario_id = "t5.1";
  const json j = json::parse(to_hello_json(c, info));
  EXPECT_EQ(keys(j),
            (std::set<std::string>{"type", "version", "read_only", "read_only_reason", "security",
                                   "time_scale", "origin", "leader_mmsi", "vessel_mmsi", "scenario",
                                   "min_separation_m", "thrust_limits", "hulls", "cpa",
                                   "saturation_alarm_s"}));
  EXPECT_EQ(j["type"], "hello");
  EXPECT_EQ(j["version"], "1.2.3");
  EXPECT_EQ(j["read_only"], false);
  EXPECT_EQ(j["time_scale"], 10.0);
  EXPECT_EQ(j["origin"]["lat_deg"], kOrigin.latitude_deg);
  EXPECT_EQ(j["origin"]["lon_deg"], kOrigin.longitude_deg);
  EXPECT_EQ(j["leader_mmsi"], kLeader);
  EXPECT_EQ(j["vessel_mmsi"], kVessel);
  EXPECT_EQ(j["scenario"], "t5.1");
  EXPECT_EQ(j["min_separation_m"], 0.8);
  EXPECT_EQ(j["thrust_limits"], json::parse(R"({"surge_n": 2, "sway_n": 1.5, "yaw_nm": 1.5})"));
  EXPECT_EQ(j["hulls"]["257000001"]["length_m"], 2.27);
  EXPECT_EQ(j["hulls"]["257000002"]["beam_m"], 0.29);
  EXPECT_EQ(j["cpa"]["min_m"], 0.8);  // cpa_min_m 0: min_separation_m
  EXPECT_EQ(j["cpa"]["tcpa_max_s"], 60.0);
  EXPECT_EQ(j["saturation_alarm_s"], 5.0);
  EXPECT_TRUE(j["read_only_reason"].is_null());
  EXPECT_EQ(j["security"]["mode"], "insecure");  // the default: not secured
}

// Issue 9: the console's security object, in both modes.
TEST(WebJson, SecurityObjectInsecure) {
  const json s = json::parse(to_security_json(SecurityStatus{}));
  EXPECT_EQ(keys(s),
            (std::set<std::string>{"mode", "identity", "role", "subject", "not_after", "warning"}));
  EXPECT_EQ(s["mode"], "insecure");
  EXPECT_TRUE(s["identity"].is_null());
  EXPECT_TRUE(s["role"].is_null());
  EXPECT_EQ(s["warning"],
            "INSECURE \u2014 DDS Security is off: anyone on the network can read, pose as a ship "
            "or command one");
  // Insecure: an identity name given on the command line is not an authenticated one.
  SecurityStatus named;
  named.identity = "monitor";
  named.role = "operator";
  const json n = json::parse(to_security_json(named));
  EXPECT_TRUE(n["identity"].is_null());
  EXPECT_TRUE(n["role"].is_null());
}

TEST(WebJson, SecurityObjectSecured) {
  SecurityStatus sec;
  sec.secure = true;
  sec.identity = "observer";
  sec.role = "observer";
  sec.subject = "CN=observer,OU=observer,O=Alongside";
  sec.not_after_utc = "2027-12-17T17:40:06Z";
  const json s = json::parse(to_security_json(sec));
  EXPECT_EQ(keys(s), (std::set<std::string>{"mode", "identity", "role", "subject", "not_after"}));
  EXPECT_EQ(s["mode"], "secured");
  EXPECT_EQ(s["identity"], "observer");
  EXPECT_EQ(s["role"], "observer");
  EXPECT_EQ(s["subject"], "CN=observer,OU=observer,O=Alongside");
  EXPECT_EQ(s["not_after"], "2027-12-17T17:40:06Z");
  sec.subject.clear();  // unknown: null
  sec.not_after_utc.clear();
  const json u = json::parse(to_security_json(sec));
  EXPECT_TRUE(u["subject"].is_null());
  EXPECT_TRUE(u["not_after"].is_null());

  // In hello, with the read-only reason.
  HelloInfo info;
  info.read_only = true;
  info.read_only_reason = "this monitor's identity 'observer' has role observer, not operator";
  info.security = sec;
  const json h = json::parse(to_hello_json(config(), info));
  EXPECT_EQ(h["read_only"], true);
  EXPECT_EQ(h["read_only_reason"], info.read_only_reason);
  EXPECT_EQ(h["security"], u);
}

TEST(WebJson, SecurityLineForTheTerminal) {
  SecurityStatus sec;
  const std::string insecure = security_line(sec, "", false);
  EXPECT_EQ(insecure.find('\n'), std::string::npos);
  EXPECT_EQ(insecure.rfind("security: INSECURE", 0), 0U) << insecure;
  EXPECT_NE(insecure.find("operator commands on"), std::string::npos) << insecure;
  const std::string red = security_line(sec, "", true);
  EXPECT_EQ(red.rfind("\x1b[", 0), 0U) << red;  // highlighted
  sec.secure = true;
  sec.identity = "observer";
  sec.role = "observer";
  sec.not_after_utc = "2027-12-17T17:40:06Z";
  const std::string line = security_line(
      sec, "this monitor's identity 'observer' has role observer, not operator", true);
  EXPECT_EQ(line,
            "security: secured identity=observer role=observer valid_until=2027-12-17T17:40:06Z | "
            "console read-only: this monitor's identity 'observer' has role observer, not "
            "operator");
}

TEST(WebJson, State) {
  MonitorCore core = busy_core();
  Snapshot s = core.snapshot(at(1.5));  // leader report 1.4 s old: report_gap
  const json j = json::parse(to_state_json(s));
  EXPECT_EQ(keys(j),
            (std::set<std::string>{"type", "t_s", "unix_ns", "leader", "vessel", "reference_point",
                                   "estimate", "follower", "formation", "formation_stats", "thrust",
                                   "links", "alarms", "fleet_count"}));
  EXPECT_EQ(j["type"], "state");
  EXPECT_NEAR(j["t_s"].get<double>(), 1.5, 1e-9);
  EXPECT_EQ(j["unix_ns"].get<std::int64_t>(), at(1.5));
  const json& leader = j["leader"];
  EXPECT_EQ(keys(leader),
            (std::set<std::string>{"mmsi", "name", "north_m", "east_m", "lat_deg", "lon_deg",
                                   "heading_rad", "cog_rad", "sog_mps", "at_t_s", "age_s"}));
  EXPECT_NEAR(leader["age_s"].get<double>(), 1.4, 1e-9);
  EXPECT_NEAR(leader["north_m"].get<double>(), 0.01, 1e-6);
  EXPECT_EQ(j["vessel"]["stale"], false);
  EXPECT_EQ(keys(j["reference_point"]),
            (std::set<std::string>{"north_m", "east_m", "heading_rad"}));
  EXPECT_NEAR(j["reference_point"]["east_m"].get<double>(), -1.0, 1e-6);
  EXPECT_EQ(keys(j["estimate"]),
            (std::set<std::string>{"north_m", "east_m", "heading_rad", "velocity_north_mps",
                                   "velocity_east_mps", "yaw_rate_radps", "at_t_s"}));
  EXPECT_NEAR(j["estimate"]["velocity_north_mps"].get<double>(), 0.1, 1e-9);
  EXPECT_EQ(j["follower"]["follower_id"], 7);
  EXPECT_EQ(j["follower"]["mode"], "coordinating");
  EXPECT_EQ(j["follower"]["broken_away"], false);
  EXPECT_TRUE(j["follower"].contains("reports_rejected"));
  EXPECT_NEAR(j["formation"]["separation_m"].get<double>(), std::hypot(0.01, 1.0), 1e-3);
  EXPECT_TRUE(j["formation_stats"].contains("min_separation_m"));
  EXPECT_EQ(keys(j["thrust"]),
            (std::set<std::string>{"force_x_n", "force_y_n", "moment_z_nm", "age_s", "limits"}));
  EXPECT_EQ(j["thrust"]["force_y_n"], 2.5);
  EXPECT_EQ(j["thrust"]["limits"]["sway_n"], 1.5);
  EXPECT_EQ(j["fleet_count"], 4);

  ASSERT_TRUE(j["links"].is_array());
  bool leader_row = false, traffic_row = false;
  for (const json& l : j["links"]) {
    EXPECT_EQ(keys(l), (std::set<std::string>{"topic", "key", "role", "received", "lost",
                                              "loss_fraction", "rate_hz", "deadline_missed",
                                              "alive_writers", "latency_s", "age_s", "state"}))
        << l.dump();
    if (l["topic"] == "position_report" && l["key"] == kLeader) {
      leader_row = true;
      EXPECT_EQ(l["role"], "leader");
      EXPECT_EQ(l["state"], "stale");  // 1.4 s > stale_after_s
      EXPECT_EQ(l["alive_writers"], 0);
    }
    if (l["topic"] == "position_report" && l["key"] == 0) {
      traffic_row = true;
      EXPECT_EQ(l["role"], "traffic");
      EXPECT_EQ(l["received"], 2);
    }
    if (l["topic"] == "coordination_status") {
      EXPECT_TRUE(l["alive_writers"].is_null());
    }
  }
  EXPECT_TRUE(leader_row);
  EXPECT_TRUE(traffic_row);

  ASSERT_TRUE(j["alarms"].is_array());
  bool gap = false;
  for (const json& a : j["alarms"]) {
    EXPECT_EQ(keys(a), (std::set<std::string>{"id", "kind", "subject", "detail", "severity",
                                              "raised_t_s", "active", "acked", "acked_at_t_s"}));
    if (a["id"] == "report_gap") {
      gap = true;
      EXPECT_EQ(a["kind"], "report_gap");
      EXPECT_EQ(a["subject"], "");
      EXPECT_EQ(a["severity"], "alarm");
      EXPECT_EQ(a["active"], true);
      EXPECT_EQ(a["acked"], false);
      EXPECT_TRUE(a["acked_at_t_s"].is_null());
    }
  }
  EXPECT_TRUE(gap);
  // Acknowledged, then cleared: listed no more; cleared unacknowledged: listed, active false.
  EXPECT_EQ(core.ack("report_gap", at(1.6)), AckResult::kAcked);
  const json acked = json::parse(to_state_json(core.snapshot(at(1.6))));
  for (const json& a : acked["alarms"]) {
    if (a["id"] == "report_gap") {
      EXPECT_NEAR(a["acked_at_t_s"].get<double>(), 1.6, 1e-9);
    }
  }

  // Before anything: the nulls.
  MonitorCore empty(config());
  const json e = json::parse(to_state_json(empty.snapshot(at(0.0))));
  for (const char* key :
       {"leader", "vessel", "reference_point", "estimate", "follower", "formation", "thrust"}) {
    EXPECT_TRUE(e[key].is_null()) << key;
  }
  EXPECT_EQ(e["links"].size(), 3U);
  EXPECT_EQ(e["links"][0]["state"], "none");
  EXPECT_TRUE(e["links"][0]["age_s"].is_null());
  EXPECT_TRUE(e["links"][0]["latency_s"].is_null());
}

TEST(WebJson, FleetColumnsRowsAndNulls) {
  MonitorCore core = busy_core();
  EXPECT_EQ(json::parse(to_fleet_json(core.snapshot(at(0.5))))["vessels"].size(), 0U);
  const Snapshot s = core.snapshot(at(0.5), true);
  const json j = json::parse(to_fleet_json(s));
  EXPECT_EQ(keys(j), (std::set<std::string>{"type", "t_s", "columns", "vessels"}));
  EXPECT_EQ(j["type"], "fleet");
  EXPECT_NEAR(j["t_s"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(j["columns"],
            json::parse(R"(["mmsi", "name", "ship_type", "role", "lat_deg", "lon_deg", "north_m",
                            "east_m", "sog_mps", "cog_rad", "heading_rad", "age_s", "length_m",
                            "beam_m", "nav_status", "ais_class"])"));
  ASSERT_EQ(j["vessels"].size(), 4U);
  const auto col = [&j](const std::string& name) {
    for (std::size_t i = 0; i < j["columns"].size(); ++i) {
      if (j["columns"][i] == name) return i;
    }
    ADD_FAILURE() << name;
    return std::size_t{0};
  };
  std::map<std::uint32_t, json> rows;
  for (const json& r : j["vessels"]) {
    ASSERT_EQ(r.size(), 16U);
    rows[r[col("mmsi")].get<std::uint32_t>()] = r;
  }
  const json& ship = rows.at(kShip);
  EXPECT_EQ(ship[col("name")], "QUOTE\"BACK\\SLASH");  // escaped and back
  EXPECT_EQ(ship[col("ship_type")], 70);
  EXPECT_EQ(ship[col("role")], "traffic");
  EXPECT_NEAR(ship[col("north_m")].get<double>(), 200.0, 1e-6);
  EXPECT_NEAR(ship[col("east_m")].get<double>(), 100.0, 1e-6);
  EXPECT_NEAR(ship[col("sog_mps")].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(ship[col("cog_rad")].get<double>(), kPi / 2, 1e-6);
  EXPECT_NEAR(ship[col("heading_rad")].get<double>(), kPi / 2, 1e-6);
  EXPECT_NEAR(ship[col("age_s")].get<double>(), 0.4, 1e-9);
  EXPECT_EQ(ship[col("length_m")], 15.0);
  EXPECT_EQ(ship[col("beam_m")], 4.0);
  EXPECT_EQ(ship[col("nav_status")], 0);
  EXPECT_EQ(ship[col("ais_class")], "A");
  const ais::GeoPoint p = frame().to_geodetic_2d(Eigen::Vector2d(200.0, 100.0));
  EXPECT_NEAR(ship[col("lat_deg")].get<double>(), p.latitude_deg, 1e-9);
  EXPECT_NEAR(ship[col("lon_deg")].get<double>(), p.longitude_deg, 1e-9);
  // Not available: null, never 511 deg, 102.3 kn or 360 deg.
  const json& dark = rows.at(kDark);
  for (const char* c : {"name", "ship_type", "sog_mps", "cog_rad", "heading_rad", "length_m",
                        "beam_m", "nav_status"}) {
    EXPECT_TRUE(dark[col(c)].is_null()) << c << " = " << dark[col(c)];
  }
  EXPECT_EQ(dark[col("ais_class")], "B");
  EXPECT_FALSE(dark[col("north_m")].is_null());
  EXPECT_EQ(rows.at(kLeader)[col("role")], "leader");
  EXPECT_EQ(rows.at(kLeader)[col("length_m")], 2.27);
  EXPECT_EQ(rows.at(kVessel)[col("role")], "vessel");
  EXPECT_EQ(rows.at(kVessel)[col("beam_m")], 0.29);
}

TEST(WebJson, JsonLinesKeepsItsFieldsAndAddsTheNewOnes) {
  MonitorCore core = busy_core();
  const json j = json::parse(to_json_line(core.snapshot(at(1.5)), LineType::kStatus));
  EXPECT_EQ(j["topics"]["position_report"]["traffic"], 2);
  EXPECT_EQ(j["topics"]["position_report"]["traffic_lost"], 0);
  EXPECT_EQ(j["topics"]["position_report"]["unexpected_mmsi"], 0);
  EXPECT_EQ(j["rejected_total"], 0);
  EXPECT_EQ(j["fleet_count"], 4);
  EXPECT_EQ(j["fleet_dropped"], 0);
  EXPECT_EQ(j["fleet_expired"], 0);
  EXPECT_EQ(j["follower"]["broken_away"], false);
  EXPECT_TRUE(j["leader"].contains("lat_deg"));
  EXPECT_TRUE(j["leader"].contains("cog_rad"));
  ASSERT_EQ(j["alarms"].size(), 1U);  // active only
  EXPECT_EQ(j["alarms"][0]["kind"], "report_gap");
  EXPECT_TRUE(j["alarms"][0]["detail"].is_string());
  EXPECT_EQ(j["alarms"][0]["id"], "report_gap");
  EXPECT_EQ(j["alarms"][0]["severity"], "alarm");
}

}  // namespace
}  // namespace alongside::monitor
