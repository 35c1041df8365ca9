#pragma once
// Internal to alongside_monitor_core: the JSON pieces the JSON Lines stream (monitor_core.cc)
// and the console (web_json.cc) share, so that the two say the same thing the same way.

#include <nlohmann/json.hpp>
#include <optional>

#include "services/monitor/monitor_core.h"

namespace alongside::monitor::json_parts {

using json = nlohmann::ordered_json;

template <typename T>
json or_null(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

/// null, or {mmsi, name, north_m, east_m, heading_rad, sog_mps, at_t_s, lat_deg, lon_deg,
/// cog_rad} (the JSON Lines order, new fields last); `stale` for the vessel; with now_t_s also
/// age_s = now_t_s - at_t_s (the console's Ship).
json ship(const std::optional<ShipStatus>& ship, bool vessel, std::optional<double> now_t_s);
json offset(const control::ReferenceOffset& o);
/// The JSON Lines `follower` object (plus broken_away, nearest_follower_mmsi,
/// nearest_follower_distance_m, separation_alarm, pair_failed).
json follower(const FollowerStatus& f);
json formation(const std::optional<FormationSample>& f);
json formation_stats(const FormationStats& st);
/// {id, kind, subject, detail, severity, raised_t_s, active, acked, acked_at_t_s}.
json alarm(const Alarm& a);
json limits(const model::ThrustLimits& l);  ///< {surge_n, sway_n, yaw_nm}

}  // namespace alongside::monitor::json_parts
