#pragma once
// The monitor's alarms as a bridge alarm panel keeps them (IEC 62923-1's alert states, in
// brief): each alarm has a stable id, is raised when its condition appears, is listed while
// active and, once its condition clears, until it is acknowledged. The states a listed alarm
// can be in: active-unacknowledged, active-acknowledged, cleared-unacknowledged (a cleared and
// acknowledged alarm leaves the list).
//
// No re-alarm storm: a condition that returns within hold_s of clearing is the same alarm, not
// a new one: it keeps its raised time and its acknowledgement (whether that was given while it
// was active or after it cleared), and comes back on the list as active. A condition that
// returns later is a new occurrence: raised now, unacknowledged. A chattering condition (one
// that clears and returns every few seconds) is thus one alarm, acknowledged once.
//
// Latching: an alarm is latching unless its condition says otherwise. A non-latching alarm
// (a CPA between two traffic vessels: advisory, hundreds may come and go in a busy area) leaves
// the list as soon as it clears, acknowledged or not; within the hold it is still the same
// alarm if it returns.
//
// Ids: the kind's name ("report_gap"), or kind:subject for alarms with several instances
// ("cpa:257000003-257000004"). No DDS, no logging, no clock: times are the caller's.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace alongside::monitor {

enum class AlarmKind : std::uint8_t {
  kSecondFollower = 0,  ///< two follower_ids for the vessel within kPresenceWindowS
  kUnexpectedMmsi,      ///< samples from / for an unexpected MMSI within kPresenceWindowS
  kInvalidSamples,      ///< invalid samples in the last period
  kReportGap,           ///< leader report age > stale_after_s (or none yet)
  kCommandsStale,       ///< the vessel reports navigation status 2 (not under command)
  kFollowerSafe,        ///< the newest CoordinationStatus is in safe mode
  kSeparationLow,       ///< the newest separation is under MonitorConfig::min_separation_m
  kThrustSaturated,     ///< an axis saturated for longer than saturation_alarm_s
  kCpa,                 ///< a pair closer than cpa_min_m at its CPA within tcpa_max_s
  kOutliersRejected,    ///< the follower's reports_rejected rose within alarm_hold_s
};
inline constexpr std::size_t kAlarmKindCount = 10;
/// "second_follower", "unexpected_mmsi", "invalid_samples", "report_gap", "commands_stale",
/// "follower_safe", "separation_low", "thrust_saturated", "cpa", "outliers_rejected".
std::string_view alarm_name(AlarmKind kind);

enum class AlarmSeverity : std::uint8_t { kWarning, kAlarm };
/// "alarm" for follower_safe, separation_low, cpa, report_gap, commands_stale (the ship may be
/// in danger); "warning" for the rest (something to look at).
AlarmSeverity alarm_severity(AlarmKind kind);
std::string_view severity_name(AlarmSeverity severity);  ///< "warning", "alarm"

/// "kind" or "kind:subject".
std::string alarm_id(AlarmKind kind, std::string_view subject);

/// One listed alarm. kind and detail come first so that {kind, detail} still builds one.
struct Alarm {
  AlarmKind kind = AlarmKind::kSecondFollower;
  std::string detail;   ///< the newest condition's text (what, how much)
  std::string subject;  ///< "" or the instance (cpa: "MMSI1-MMSI2", smaller first)
  std::string id;       ///< alarm_id(kind, subject)
  AlarmSeverity severity = AlarmSeverity::kWarning;
  double raised_t_s = 0.0;  ///< scenario s when this occurrence was raised
  bool active = true;       ///< the condition holds now
  bool acked = false;
  std::optional<double> acked_at_t_s;    ///< scenario s of the acknowledgement
  std::optional<double> cleared_at_t_s;  ///< scenario s the condition last cleared (if !active)
  bool latching = true;  ///< listed after it clears until acknowledged (see the header)
  bool operator==(const Alarm&) const = default;
};

/// A condition that holds now.
struct AlarmCondition {
  AlarmKind kind = AlarmKind::kSecondFollower;
  std::string subject;
  std::string detail;
  bool latching = true;
};

enum class AckResult : std::uint8_t {
  kAcked,         ///< it was unacknowledged; it is acknowledged now
  kAlreadyAcked,  ///< nothing changed (also for a cleared, acknowledged one still held)
  kUnknown,       ///< no alarm with that id
};

class AlarmBook {
 public:
  /// @param hold_s the hold above, s, >= 0. @param epoch_unix_ns scenario t = 0.
  /// @param max_records bound on the alarms kept (listed and held): beyond it the records
  ///   cleared longest ago are dropped (acknowledged ones first).
  AlarmBook(double hold_s, std::int64_t epoch_unix_ns, std::size_t max_records = 1000);

  /// The conditions that hold at now_ns (each (kind, subject) at most once; later duplicates
  /// are ignored). Raises, returns and clears records; forgets held ones past the hold.
  void update(const std::vector<AlarmCondition>& active, std::int64_t now_ns);

  AckResult ack(std::string_view id, std::int64_t now_ns);

  /// The listed alarms (active, or cleared and unacknowledged), in AlarmKind order, then by
  /// subject.
  std::vector<Alarm> listed() const;

  /// Records dropped because of max_records.
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Record {
    Alarm alarm;
    std::int64_t cleared_ns = 0;  ///< when the condition last cleared (if !alarm.active)
  };
  struct Key {
    AlarmKind kind;
    std::string subject;
    auto operator<=>(const Key&) const = default;
  };
  double seconds_since_epoch(std::int64_t ns) const;
  void bound();

  std::int64_t hold_ns_;
  std::int64_t epoch_ns_;
  std::size_t max_records_;
  std::map<Key, Record> records_;
  std::map<std::string, Key, std::less<>> by_id_;
  std::uint64_t dropped_ = 0;
};

}  // namespace alongside::monitor
