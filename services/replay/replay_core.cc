#include "services/replay/replay_core.h"

#include <algorithm>
#include <limits>
#include <tuple>

namespace alongside::replay {

std::uint32_t ship_of(const ais::PositionReport& s) { return s.mmsi; }
std::uint32_t ship_of(const ais::StaticVoyageData& s) { return s.mmsi; }
std::uint32_t ship_of(const ais::OwnShipState& s) { return s.position.mmsi; }
std::uint32_t ship_of(const ais::ThrustCommand& s) { return s.vessel_mmsi; }
std::uint32_t ship_of(const ais::StationSetpoint& s) { return s.vessel_mmsi; }
std::uint32_t ship_of(const ais::CoordinationStatus& s) { return s.vessel_mmsi; }

namespace {

template <typename T>
void min_time(const std::vector<record::Stamped<T>>& v, std::optional<std::int64_t>& out) {
  for (const auto& s : v) {
    if (!out || s.log_time_ns < *out) out = s.log_time_ns;
  }
}

template <typename T>
void add(const std::vector<record::Stamped<T>>& v, record::Topic topic, const Filter& f,
         std::int64_t first_ns, std::vector<Event>& out) {
  if (!f.topics.empty() && std::find(f.topics.begin(), f.topics.end(), topic) == f.topics.end()) {
    return;
  }
  const auto from_ns = f.from_s ? first_ns + static_cast<std::int64_t>(*f.from_s * 1e9)
                                : std::numeric_limits<std::int64_t>::min();
  const auto to_ns = f.to_s ? first_ns + static_cast<std::int64_t>(*f.to_s * 1e9)
                            : std::numeric_limits<std::int64_t>::max();
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].log_time_ns < from_ns || v[i].log_time_ns > to_ns) continue;
    if (!f.mmsi.empty() &&
        std::find(f.mmsi.begin(), f.mmsi.end(), ship_of(v[i].sample)) == f.mmsi.end()) {
      continue;
    }
    out.push_back({v[i].log_time_ns, topic, i});
  }
}

std::uint64_t sequence_of(const ais::OwnShipState& s) { return s.position.sequence_number; }
template <typename T>
std::uint64_t sequence_of(const T& s) {
  return s.sequence_number;
}

template <typename T>
void max_seq(const std::vector<record::Stamped<T>>& v, std::uint64_t& out) {
  for (const auto& s : v) out = std::max(out, sequence_of(s.sample) + 1);
}

template <typename T>
T shift_common(T s, const Shift& by) {
  s.source_time_ns += by.shift_ns;
  s.sequence_number += by.sequence_offset;
  return s;
}

}  // namespace

std::optional<std::int64_t> first_log_time_ns(const record::Voyage& v) {
  std::optional<std::int64_t> t;
  min_time(v.position_reports, t);
  min_time(v.static_voyage_data, t);
  min_time(v.own_ship_states, t);
  min_time(v.thrust_commands, t);
  min_time(v.station_setpoints, t);
  min_time(v.coordination_statuses, t);
  return t;
}

std::vector<Event> timeline(const record::Voyage& v, const Filter& f) {
  const std::int64_t first = first_log_time_ns(v).value_or(0);
  std::vector<Event> out;
  add(v.position_reports, record::Topic::kPositionReport, f, first, out);
  add(v.static_voyage_data, record::Topic::kStaticVoyageData, f, first, out);
  add(v.own_ship_states, record::Topic::kOwnShipState, f, first, out);
  add(v.thrust_commands, record::Topic::kThrustCommand, f, first, out);
  add(v.station_setpoints, record::Topic::kStationSetpoint, f, first, out);
  add(v.coordination_statuses, record::Topic::kCoordinationStatus, f, first, out);
  std::stable_sort(out.begin(), out.end(), [](const Event& a, const Event& b) {
    return std::tie(a.log_time_ns, a.topic) < std::tie(b.log_time_ns, b.topic);
  });
  return out;
}

std::uint64_t sequence_span(const record::Voyage& v) {
  std::uint64_t n = 0;
  max_seq(v.position_reports, n);
  max_seq(v.static_voyage_data, n);
  max_seq(v.own_ship_states, n);
  max_seq(v.thrust_commands, n);
  max_seq(v.station_setpoints, n);
  max_seq(v.coordination_statuses, n);
  return n;
}

ais::PositionReport shifted(ais::PositionReport s, const Shift& by) { return shift_common(s, by); }
ais::StaticVoyageData shifted(ais::StaticVoyageData s, const Shift& by) {
  return shift_common(s, by);
}
ais::OwnShipState shifted(ais::OwnShipState s, const Shift& by) {
  s.position = shift_common(s.position, by);
  return s;
}
ais::ThrustCommand shifted(ais::ThrustCommand s, const Shift& by) {
  s = shift_common(s, by);
  if (s.leader_report_time_ns != 0) s.leader_report_time_ns += by.shift_ns;
  if (s.own_state_time_ns != 0) s.own_state_time_ns += by.shift_ns;
  return s;
}
ais::StationSetpoint shifted(ais::StationSetpoint s, const Shift& by) {
  return shift_common(s, by);
}
ais::CoordinationStatus shifted(ais::CoordinationStatus s, const Shift& by) {
  return shift_common(s, by);
}

}  // namespace alongside::replay
