#include "services/monitor/web_json.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>

#include "services/monitor/json_parts.h"

namespace alongside::monitor {

using json_parts::json;
using json_parts::or_null;

std::string_view ais_class_name(ais::AisClass c) { return c == ais::AisClass::kB ? "B" : "A"; }

namespace {

json security_object(const SecurityStatus& s) {
  const auto text_or_null = [](const std::string& v) {
    return v.empty() ? json(nullptr) : json(v);
  };
  json j = {{"mode", s.secure ? "secured" : "insecure"},
            {"identity", s.secure ? text_or_null(s.identity) : json(nullptr)},
            {"role", s.secure ? text_or_null(s.role) : json(nullptr)},
            {"subject", s.secure ? text_or_null(s.subject) : json(nullptr)},
            {"not_after", s.secure ? text_or_null(s.not_after_utc) : json(nullptr)}};
  if (!s.secure) j["warning"] = std::string(kInsecureWarning);
  return j;
}

}  // namespace

std::string to_security_json(const SecurityStatus& s) {
  return security_object(s).dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string security_line(const SecurityStatus& s, std::string_view read_only_reason, bool ansi) {
  std::string line;
  if (!s.secure) {
    line = fmt::format("security: {}", kInsecureWarning);
    if (ansi) line = "\x1b[1;41;97m" + line + "\x1b[0m";
  } else {
    line = fmt::format("security: secured identity={} role={}", s.identity,
                       s.role.empty() ? "(none)" : s.role);
    if (!s.not_after_utc.empty()) line += fmt::format(" valid_until={}", s.not_after_utc);
  }
  line += read_only_reason.empty() ? std::string(" | console: operator commands on")
                                   : fmt::format(" | console read-only: {}", read_only_reason);
  return line;
}

std::string to_hello_json(const MonitorConfig& config, const HelloInfo& info) {
  json hulls = json::object();
  for (const auto& [mmsi, hull] : config.hulls) {
    hulls[std::to_string(mmsi)] = {{"length_m", hull.length_m}, {"beam_m", hull.beam_m}};
  }
  json j = {{"type", "hello"},
            {"version", info.version},
            {"read_only", info.read_only},
            {"read_only_reason",
             info.read_only_reason.empty() ? json(nullptr) : json(info.read_only_reason)},
            {"security", security_object(info.security)},
            {"time_scale", info.time_scale},
            {"origin",
             {{"lat_deg", config.origin.latitude_deg}, {"lon_deg", config.origin.longitude_deg}}},
            {"leader_mmsi", config.leader_mmsi},
            {"vessel_mmsi", config.vessel_mmsi},
            {"scenario", info.scenario_id},
            {"min_separation_m", config.min_separation_m},
            {"thrust_limits", json_parts::limits(config.thrust_limits)},
            {"hulls", std::move(hulls)},
            {"cpa", {{"min_m", config.effective_cpa_min_m()}, {"tcpa_max_s", config.tcpa_max_s}}},
            {"saturation_alarm_s", config.saturation_alarm_s}};
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string to_alarms_json(const Snapshot& s) {
  json alarms = json::array();
  for (const Alarm& a : s.alarms) alarms.push_back(json_parts::alarm(a));
  json j;
  j["type"] = "alarms";
  j["t_s"] = s.t_s;
  j["alarms"] = std::move(alarms);
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string to_state_json(const Snapshot& s, bool with_alarms) {
  json j;
  j["type"] = "state";
  j["t_s"] = s.t_s;
  j["unix_ns"] = s.unix_ns;
  j["leader"] = json_parts::ship(s.leader, false, s.t_s);
  j["vessel"] = json_parts::ship(s.vessel, true, s.t_s);
  if (s.reference_point) {
    const ReferencePoint& r = *s.reference_point;
    j["reference_point"] = {
        {"north_m", r.north_m}, {"east_m", r.east_m}, {"heading_rad", r.heading_rad}};
  } else {
    j["reference_point"] = nullptr;
  }
  if (s.estimate) {
    const LeaderEstimate& e = *s.estimate;
    j["estimate"] = {{"north_m", e.north_m},
                     {"east_m", e.east_m},
                     {"heading_rad", e.heading_rad},
                     {"velocity_north_mps", e.velocity_north_mps},
                     {"velocity_east_mps", e.velocity_east_mps},
                     {"yaw_rate_radps", e.yaw_rate_radps},
                     {"at_t_s", e.at_t_s}};
  } else {
    j["estimate"] = nullptr;
  }
  j["follower"] = s.follower ? json_parts::follower(*s.follower) : json(nullptr);
  j["formation"] = json_parts::formation(s.formation);
  j["formation_stats"] = json_parts::formation_stats(s.formation_stats);
  if (s.thrust) {
    const ThrustStatus& t = *s.thrust;
    j["thrust"] = {{"force_x_n", t.force_x_n},
                   {"force_y_n", t.force_y_n},
                   {"moment_z_nm", t.moment_z_nm},
                   {"age_s", t.age_s},
                   {"limits", json_parts::limits(t.limits)}};
  } else {
    j["thrust"] = nullptr;
  }
  json links = json::array();
  for (const LinkRow& r : s.links) {
    links.push_back({{"topic", topic_key(r.topic)},
                     {"key", r.key},
                     {"role", link_role_name(r.role)},
                     {"received", r.received},
                     {"lost", r.lost},
                     {"loss_fraction", r.loss_fraction},
                     {"rate_hz", r.rate_hz},
                     {"deadline_missed", r.deadline_missed},
                     {"alive_writers", or_null(r.alive_writers)},
                     {"latency_s", or_null(r.latency_s)},
                     {"age_s", or_null(r.age_s)},
                     {"state", link_state_name(r.state)}});
  }
  j["links"] = std::move(links);
  if (with_alarms) {
    json alarms = json::array();
    for (const Alarm& a : s.alarms) alarms.push_back(json_parts::alarm(a));
    j["alarms"] = std::move(alarms);
  }
  j["fleet_count"] = s.fleet_count;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

namespace {

using Buffer = fmt::memory_buffer;

void put(Buffer& b, std::string_view text) { b.append(text.data(), text.data() + text.size()); }

/// A JSON string: quotes, backslashes and control characters escaped (AIS six-bit text has
/// '"' and '\\'); bytes >= 0x80 pass through (UTF-8).
void put_string(Buffer& b, std::string_view text) {
  b.push_back('"');
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      b.push_back('\\');
      b.push_back(ch);
    } else if (c < 0x20) {
      fmt::format_to(fmt::appender(b), "\\u{:04x}", c);
    } else {
      b.push_back(ch);
    }
  }
  b.push_back('"');
}

void put_number(Buffer& b, double v) {
  if (!std::isfinite(v)) {
    put(b, "null");
    return;
  }
  char text[32];  // the shortest form that reads back as v (std::to_chars: Ryu)
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  b.append(text, r.ptr);
}

void put_uint(Buffer& b, std::uint64_t v) {
  char text[24];
  const std::to_chars_result r = std::to_chars(text, text + sizeof text, v);
  b.append(text, r.ptr);
}

void put_opt(Buffer& b, const std::optional<double>& v) {
  if (v) {
    put_number(b, *v);
  } else {
    put(b, "null");
  }
}

template <typename Int>
void put_opt_int(Buffer& b, const std::optional<Int>& v) {
  if (v) {
    put_uint(b, static_cast<std::uint64_t>(*v));
  } else {
    put(b, "null");
  }
}

}  // namespace

std::string to_fleet_json(const Snapshot& s) {
  Buffer b;
  b.reserve(64 + s.fleet.size() * 200);
  put(b, "{\"type\":\"fleet\",\"t_s\":");
  put_number(b, s.t_s);
  put(b, ",\"columns\":[");
  for (std::size_t i = 0; i < kFleetColumns.size(); ++i) {
    if (i > 0) b.push_back(',');
    put_string(b, kFleetColumns[i]);
  }
  put(b, "],\"vessels\":[");
  bool first = true;
  for (const FleetVessel& v : s.fleet) {
    if (!first) b.push_back(',');
    first = false;
    // In kFleetColumns order.
    b.push_back('[');
    put_uint(b, v.mmsi);
    b.push_back(',');
    if (v.name) {
      put_string(b, *v.name);
    } else {
      put(b, "null");
    }
    b.push_back(',');
    put_opt_int(b, v.ship_type);
    b.push_back(',');
    put_string(b, fleet_role_name(v.role));
    for (const std::optional<double>* x :
         {&v.lat_deg, &v.lon_deg, &v.north_m, &v.east_m, &v.sog_mps, &v.cog_rad, &v.heading_rad,
          &v.age_s, &v.length_m, &v.beam_m}) {
      b.push_back(',');
      put_opt(b, *x);
    }
    b.push_back(',');
    put_opt_int(b, v.nav_status);
    b.push_back(',');
    put_string(b, ais_class_name(v.ais_class));
    b.push_back(']');
  }
  put(b, "]}");
  return fmt::to_string(b);
}

}  // namespace alongside::monitor
