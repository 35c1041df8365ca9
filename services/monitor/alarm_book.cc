#include "services/monitor/alarm_book.h"

#include <cmath>
#include <set>

namespace alongside::monitor {

std::string_view alarm_name(AlarmKind kind) {
  switch (kind) {
    case AlarmKind::kSecondFollower:
      return "second_follower";
    case AlarmKind::kUnexpectedMmsi:
      return "unexpected_mmsi";
    case AlarmKind::kInvalidSamples:
      return "invalid_samples";
    case AlarmKind::kReportGap:
      return "report_gap";
    case AlarmKind::kCommandsStale:
      return "commands_stale";
    case AlarmKind::kFollowerSafe:
      return "follower_safe";
    case AlarmKind::kSeparationLow:
      return "separation_low";
    case AlarmKind::kThrustSaturated:
      return "thrust_saturated";
    case AlarmKind::kCpa:
      return "cpa";
    case AlarmKind::kOutliersRejected:
      return "outliers_rejected";
  }
  return "unknown";
}

AlarmSeverity alarm_severity(AlarmKind kind) {
  switch (kind) {
    case AlarmKind::kFollowerSafe:
    case AlarmKind::kSeparationLow:
    case AlarmKind::kCpa:
    case AlarmKind::kReportGap:
    case AlarmKind::kCommandsStale:
      return AlarmSeverity::kAlarm;
    default:
      return AlarmSeverity::kWarning;
  }
}

std::string_view severity_name(AlarmSeverity severity) {
  return severity == AlarmSeverity::kAlarm ? "alarm" : "warning";
}

std::string alarm_id(AlarmKind kind, std::string_view subject) {
  std::string id(alarm_name(kind));
  if (!subject.empty()) {
    id += ':';
    id += subject;
  }
  return id;
}

AlarmBook::AlarmBook(double hold_s, std::int64_t epoch_unix_ns, std::size_t max_records)
    : hold_ns_(std::llround(hold_s * 1e9)), epoch_ns_(epoch_unix_ns), max_records_(max_records) {}

double AlarmBook::seconds_since_epoch(std::int64_t ns) const {
  return static_cast<double>(ns - epoch_ns_) * 1e-9;
}

void AlarmBook::update(const std::vector<AlarmCondition>& active, std::int64_t now_ns) {
  const double now_s = seconds_since_epoch(now_ns);
  std::set<const Key*> present;
  for (const AlarmCondition& c : active) {
    Key key{c.kind, c.subject};
    auto it = records_.find(key);
    if (it == records_.end()) {
      Record r;
      r.alarm.kind = c.kind;
      r.alarm.subject = c.subject;
      r.alarm.id = alarm_id(c.kind, c.subject);
      r.alarm.severity = alarm_severity(c.kind);
      r.alarm.raised_t_s = now_s;
      it = records_.emplace(key, std::move(r)).first;
      by_id_.emplace(it->second.alarm.id, key);
    } else if (present.contains(&it->first)) {
      continue;  // a duplicate condition: the first one counts
    } else if (!it->second.alarm.active) {
      Alarm& a = it->second.alarm;
      if (now_ns - it->second.cleared_ns > hold_ns_) {  // a new occurrence
        a.raised_t_s = now_s;
        a.acked = false;
        a.acked_at_t_s.reset();
      }
      a.active = true;
      a.cleared_at_t_s.reset();
    }
    it->second.alarm.detail = c.detail;
    it->second.alarm.latching = c.latching;
    present.insert(&it->first);
  }
  for (auto it = records_.begin(); it != records_.end();) {
    Record& r = it->second;
    if (!present.contains(&it->first)) {
      if (r.alarm.active) {
        r.alarm.active = false;
        r.cleared_ns = now_ns;
        r.alarm.cleared_at_t_s = now_s;
      } else if ((r.alarm.acked || !r.alarm.latching) && now_ns - r.cleared_ns > hold_ns_) {
        by_id_.erase(r.alarm.id);
        it = records_.erase(it);
        continue;
      }
    }
    ++it;
  }
  bound();
}

void AlarmBook::bound() {
  while (records_.size() > max_records_) {
    // The record cleared longest ago, acknowledged ones first; active ones are never dropped.
    auto victim = records_.end();
    for (auto it = records_.begin(); it != records_.end(); ++it) {
      const Record& r = it->second;
      if (r.alarm.active) continue;
      if (victim == records_.end()) {
        victim = it;
        continue;
      }
      const Record& v = victim->second;
      if (r.alarm.acked != v.alarm.acked ? r.alarm.acked : r.cleared_ns < v.cleared_ns) {
        victim = it;
      }
    }
    if (victim == records_.end()) return;
    by_id_.erase(victim->second.alarm.id);
    records_.erase(victim);
    ++dropped_;
  }
}

AckResult AlarmBook::ack(std::string_view id, std::int64_t now_ns) {
  const auto found = by_id_.find(id);
  if (found == by_id_.end()) return AckResult::kUnknown;
  Alarm& a = records_.at(found->second).alarm;
  if (a.acked) return AckResult::kAlreadyAcked;
  a.acked = true;
  a.acked_at_t_s = seconds_since_epoch(now_ns);
  return AckResult::kAcked;
}

std::vector<Alarm> AlarmBook::listed() const {
  std::vector<Alarm> out;
  for (const auto& [key, r] : records_) {
    if (r.alarm.active || (!r.alarm.acked && r.alarm.latching)) out.push_back(r.alarm);
  }
  return out;
}

}  // namespace alongside::monitor
