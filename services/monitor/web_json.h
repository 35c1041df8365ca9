#pragma once
// The console's JSON (docs/console.md, "HTTP API"): the `hello`, `state` and `fleet` objects
// the HTTP server sends on /api/hello, /api/state, /api/fleet and as SSE events. SI units and
// radians; AIS 'not available' is null. No HTTP here: the shell (main.cc) serves the strings.
//
//   hello  {type, version, read_only, read_only_reason (string | null), security {mode
//           "secured" | "insecure", identity, role, subject, not_after (string | null), warning
//           (insecure only)}, time_scale, origin {lat_deg, lon_deg}, leader_mmsi,
//           vessel_mmsi, scenario, min_separation_m, thrust_limits {surge_n, sway_n, yaw_nm},
//           hulls {"MMSI": {length_m, beam_m}}, cpa {min_m (the effective one), tcpa_max_s},
//           saturation_alarm_s}
//   state  {type, t_s, unix_ns, leader, vessel (Ship | null), reference_point, estimate,
//           follower (the JSON Lines object plus broken_away), formation, formation_stats,
//           thrust, links [Link], alarms [Alarm] (every listed one), fleet_count}
//   fleet  {type, t_s, columns [...], vessels [[...], ...]}: one array per row, in `columns`
//           order (kFleetColumns); written straight into one buffer with fmt and std::to_chars
//           (10,000 rows, 1.8 MB: 4.6 ms; nlohmann::json, which builds a tree of 160,000
//           values first: 13 ms; tests/bench/monitor_core_bench.cc).

#include <array>
#include <string>
#include <string_view>

#include "services/monitor/monitor_core.h"

namespace alongside::monitor {

/// The monitor's DDS participant's security (dds::Participant::secure(), identity(), role();
/// subject and not_after from security::check_identity when known).
struct SecurityStatus {
  bool secure = false;
  std::string identity;       ///< "" when insecure
  std::string role;           ///< "" when insecure
  std::string subject;        ///< the certificate's subject (RFC 2253); "" if not known
  std::string not_after_utc;  ///< ISO 8601 UTC; "" if not known
};

/// What the console and the terminal say about an insecure participant.
inline constexpr std::string_view kInsecureWarning =
    "INSECURE \u2014 DDS Security is off: anyone on the network can read, pose as a ship or "
    "command one";

/// The `security` object: {mode "secured" | "insecure", identity, role, subject, not_after
/// (null when not known or insecure), warning (kInsecureWarning; insecure only)}.
std::string to_security_json(const SecurityStatus& s);
/// One line for the terminal: "security: secured identity=monitor role=operator ..." or
/// "security: INSECURE -- ..." (in red with `ansi`), with the console's read-only reason.
std::string security_line(const SecurityStatus& s, std::string_view read_only_reason, bool ansi);

/// What the shell knows and the core does not.
struct HelloInfo {
  std::string version;
  bool read_only = true;  ///< no operator commands (no token, or not the operator role)
  double time_scale = 1.0;
  std::string scenario_id;
  std::string read_only_reason;  ///< why read-only (ConsoleAccess); "" -> null
  SecurityStatus security;
};

std::string to_hello_json(const MonitorConfig& config, const HelloInfo& info);
/// @param with_alarms include `alarms` (GET /api/state); the event stream sends the alarms as
///   their own `alarms` event, only when they change, so a busy alarm list does not ride on
///   every state at 10 Hz.
std::string to_state_json(const Snapshot& s, bool with_alarms = true);
/// The `alarms` object: {type "alarms", t_s, alarms [Alarm]} (every listed one).
std::string to_alarms_json(const Snapshot& s);
/// The `fleet` object from Snapshot::fleet (take the snapshot with with_fleet = true).
std::string to_fleet_json(const Snapshot& s);

/// "mmsi", "name", "ship_type", "role", "lat_deg", "lon_deg", "north_m", "east_m", "sog_mps",
/// "cog_rad", "heading_rad", "age_s", "length_m", "beam_m", "nav_status", "ais_class".
inline constexpr std::array<std::string_view, 16> kFleetColumns = {
    "mmsi",    "name",    "ship_type",   "role",  "lat_deg",  "lon_deg", "north_m",    "east_m",
    "sog_mps", "cog_rad", "heading_rad", "age_s", "length_m", "beam_m",  "nav_status", "ais_class"};

/// "A" or "B".
std::string_view ais_class_name(ais::AisClass c);

}  // namespace alongside::monitor
