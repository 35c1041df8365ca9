// alarm_book: ids, severities, raise / clear / return within and after the hold, the three
// listed states, acknowledgement (also shared: a second ack is kAlreadyAcked), the bound; and
// AlarmLog's lines for each change.
#include "services/monitor/alarm_book.h"

#include <gtest/gtest.h>

#include <cmath>

#include "services/monitor/monitor_core.h"

namespace alongside::monitor {
namespace {

constexpr std::int64_t kEpochNs = 1'000'000'000'000'000'000;
std::int64_t at(double t_s) { return kEpochNs + std::llround(t_s * 1e9); }

const Alarm* find(const std::vector<Alarm>& alarms, const std::string& id) {
  for (const Alarm& a : alarms) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

TEST(AlarmBook, NamesIdsAndSeverities) {
  EXPECT_EQ(alarm_id(AlarmKind::kReportGap, ""), "report_gap");
  EXPECT_EQ(alarm_id(AlarmKind::kCpa, "257000003-257000004"), "cpa:257000003-257000004");
  for (const AlarmKind k : {AlarmKind::kFollowerSafe, AlarmKind::kSeparationLow, AlarmKind::kCpa,
                            AlarmKind::kReportGap, AlarmKind::kCommandsStale}) {
    EXPECT_EQ(alarm_severity(k), AlarmSeverity::kAlarm) << alarm_name(k);
  }
  for (const AlarmKind k :
       {AlarmKind::kSecondFollower, AlarmKind::kUnexpectedMmsi, AlarmKind::kInvalidSamples,
        AlarmKind::kThrustSaturated, AlarmKind::kOutliersRejected}) {
    EXPECT_EQ(alarm_severity(k), AlarmSeverity::kWarning) << alarm_name(k);
  }
  EXPECT_EQ(alarm_name(AlarmKind::kThrustSaturated), "thrust_saturated");
  EXPECT_EQ(alarm_name(AlarmKind::kOutliersRejected), "outliers_rejected");
  EXPECT_EQ(severity_name(AlarmSeverity::kAlarm), "alarm");
}

TEST(AlarmBook, ClearedUnacknowledgedStaysListedUntilAcknowledged) {
  AlarmBook book(10.0, kEpochNs);
  book.update({{AlarmKind::kReportGap, "", "age 2 s"}}, at(1.0));
  auto l = book.listed();
  ASSERT_EQ(l.size(), 1U);
  EXPECT_EQ(l[0].id, "report_gap");
  EXPECT_TRUE(l[0].active);
  EXPECT_FALSE(l[0].acked);
  EXPECT_EQ(l[0].raised_t_s, 1.0);
  EXPECT_EQ(l[0].detail, "age 2 s");
  EXPECT_EQ(l[0].severity, AlarmSeverity::kAlarm);
  book.update({{AlarmKind::kReportGap, "", "age 3 s"}}, at(2.0));
  EXPECT_EQ(book.listed()[0].detail, "age 3 s");  // the newest text, the same alarm
  EXPECT_EQ(book.listed()[0].raised_t_s, 1.0);
  // Cleared: still listed, cleared-unacknowledged, long after the hold.
  book.update({}, at(3.0));
  book.update({}, at(100.0));
  l = book.listed();
  ASSERT_EQ(l.size(), 1U);
  EXPECT_FALSE(l[0].active);
  EXPECT_EQ(l[0].cleared_at_t_s, 3.0);
  // Acknowledged: gone from the list.
  EXPECT_EQ(book.ack("report_gap", at(101.0)), AckResult::kAcked);
  EXPECT_TRUE(book.listed().empty());
  EXPECT_EQ(book.ack("nothing", at(101.0)), AckResult::kUnknown);
}

TEST(AlarmBook, ANonLatchingAlarmLeavesTheListWhenItClearsAndIsTheSameWithinTheHold) {
  AlarmBook book(10.0, kEpochNs);
  const AlarmCondition traffic_cpa{AlarmKind::kCpa, "257000003-257000004", "cpa_m=0.1", false};
  book.update({traffic_cpa}, at(1.0));
  ASSERT_EQ(book.listed().size(), 1U);
  EXPECT_FALSE(book.listed()[0].latching);
  book.update({}, at(2.0));  // cleared, unacknowledged: not listed
  EXPECT_TRUE(book.listed().empty());
  book.update({traffic_cpa}, at(5.0));  // back within the hold: the same occurrence
  ASSERT_EQ(book.listed().size(), 1U);
  EXPECT_EQ(book.listed()[0].raised_t_s, 1.0);
  book.update({}, at(6.0));
  book.update({}, at(17.0));  // past the hold: forgotten
  EXPECT_EQ(book.ack("cpa:257000003-257000004", at(17.0)), AckResult::kUnknown);
}

TEST(AlarmBook, AckIsSharedAndStaysWhileActive) {
  AlarmBook book(10.0, kEpochNs);
  book.update({{AlarmKind::kFollowerSafe, "", "safe"}}, at(0.0));
  EXPECT_EQ(book.ack("follower_safe", at(0.5)), AckResult::kAcked);
  EXPECT_EQ(book.ack("follower_safe", at(0.6)), AckResult::kAlreadyAcked);  // a second console
  book.update({{AlarmKind::kFollowerSafe, "", "safe"}}, at(1.0));
  auto l = book.listed();
  ASSERT_EQ(l.size(), 1U);  // active-acknowledged: listed
  EXPECT_TRUE(l[0].active);
  EXPECT_TRUE(l[0].acked);
  EXPECT_EQ(l[0].acked_at_t_s, 0.5);
  // Clears while acknowledged: off the list at once.
  book.update({}, at(2.0));
  EXPECT_TRUE(book.listed().empty());
  // Acking it again within the hold (held, not listed): nothing changes.
  EXPECT_EQ(book.ack("follower_safe", at(3.0)), AckResult::kAlreadyAcked);
  // After the hold it is forgotten.
  book.update({}, at(12.5));
  EXPECT_EQ(book.ack("follower_safe", at(13.0)), AckResult::kUnknown);
}

TEST(AlarmBook, AConditionBackWithinTheHoldIsTheSameAlarm) {
  AlarmBook book(10.0, kEpochNs);
  const std::vector<AlarmCondition> gap = {{AlarmKind::kReportGap, "", "gap"}};
  // A chattering condition: on 1 s, off 1 s, for 20 s; acknowledged once, while cleared.
  book.update(gap, at(0.0));
  book.update({}, at(1.0));
  EXPECT_EQ(book.ack("report_gap", at(1.5)), AckResult::kAcked);
  for (int k = 1; k < 10; ++k) {
    book.update(gap, at(2.0 * k));
    const auto l = book.listed();
    ASSERT_EQ(l.size(), 1U) << k;
    EXPECT_TRUE(l[0].active) << k;
    EXPECT_TRUE(l[0].acked) << k;          // the acknowledgement stays
    EXPECT_EQ(l[0].raised_t_s, 0.0) << k;  // not raised anew
    book.update({}, at(2.0 * k + 1.0));
    EXPECT_TRUE(book.listed().empty()) << k;
  }
  // Back after more than the hold: a new occurrence, unacknowledged.
  book.update(gap, at(19.0 + 10.5));
  auto l = book.listed();
  ASSERT_EQ(l.size(), 1U);
  EXPECT_FALSE(l[0].acked);
  EXPECT_FALSE(l[0].acked_at_t_s);
  EXPECT_NEAR(l[0].raised_t_s, 29.5, 1e-9);
  // A cleared-unacknowledged one back within the hold: active again, the same occurrence.
  book.update({}, at(30.0));
  book.update(gap, at(35.0));
  l = book.listed();
  ASSERT_EQ(l.size(), 1U);
  EXPECT_NEAR(l[0].raised_t_s, 29.5, 1e-9);
  EXPECT_TRUE(l[0].active);
  EXPECT_FALSE(l[0].cleared_at_t_s);
}

TEST(AlarmBook, InstancesByIdInKindOrderAndTheBound) {
  AlarmBook book(0.0, kEpochNs, 3);
  book.update({{AlarmKind::kCpa, "257000005-257000006", "b"},
               {AlarmKind::kCpa, "257000003-257000004", "a"},
               {AlarmKind::kReportGap, "", "gap"},
               {AlarmKind::kReportGap, "", "duplicate: ignored"}},
              at(0.0));
  auto l = book.listed();
  ASSERT_EQ(l.size(), 3U);
  EXPECT_EQ(l[0].id, "report_gap");
  EXPECT_EQ(l[0].detail, "gap");
  EXPECT_EQ(l[1].id, "cpa:257000003-257000004");
  EXPECT_EQ(l[1].subject, "257000003-257000004");
  EXPECT_EQ(l[2].id, "cpa:257000005-257000006");
  // A fourth alarm: the record cleared longest ago goes (acknowledged ones first).
  book.update({{AlarmKind::kCpa, "257000005-257000006", "b"}, {AlarmKind::kReportGap, "", "gap"}},
              at(1.0));  // 3-4 cleared, unacknowledged
  book.update({{AlarmKind::kCpa, "257000005-257000006", "b"},
               {AlarmKind::kReportGap, "", "gap"},
               {AlarmKind::kCpa, "257000007-257000008", "c"}},
              at(2.0));
  l = book.listed();
  ASSERT_EQ(l.size(), 3U);
  EXPECT_FALSE(find(l, "cpa:257000003-257000004"));
  EXPECT_TRUE(find(l, "cpa:257000007-257000008"));
  EXPECT_EQ(book.dropped(), 1U);
  // Active ones are never dropped, even over the bound.
  book.update({{AlarmKind::kCpa, "257000005-257000006", "b"},
               {AlarmKind::kReportGap, "", "gap"},
               {AlarmKind::kCpa, "257000007-257000008", "c"},
               {AlarmKind::kCpa, "257000009-257000010", "d"}},
              at(3.0));
  EXPECT_EQ(book.listed().size(), 4U);
}

TEST(AlarmLog, LogsRaiseClearReturnAndAcknowledgement) {
  AlarmBook book(10.0, kEpochNs);
  AlarmLog log;
  const auto has = [](const std::vector<LogEvent>& events, const std::string& text) {
    for (const LogEvent& e : events) {
      if (e.message.find(text) != std::string::npos) return true;
    }
    return false;
  };
  const std::vector<AlarmCondition> gap = {{AlarmKind::kReportGap, "", "leader report_age_s=2"}};
  book.update(gap, at(0.0));
  auto events = log.update(book.listed());
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].severity, Severity::kWarn);
  EXPECT_NE(events[0].message.find("alarm raised kind=report_gap id=report_gap severity=alarm"),
            std::string::npos)
      << events[0].message;
  EXPECT_TRUE(log.update(book.listed()).empty());
  // Acknowledged while active.
  book.ack("report_gap", at(0.5));
  events = log.update(book.listed());
  ASSERT_EQ(events.size(), 1U);
  EXPECT_TRUE(has(events, "alarm acknowledged kind=report_gap id=report_gap at_t_s=0.500"));
  // Cleared (and so off the list, being acknowledged): "cleared" once.
  book.update({}, at(1.0));
  events = log.update(book.listed());
  ASSERT_EQ(events.size(), 1U);
  EXPECT_TRUE(has(events, "alarm cleared kind=report_gap"));
  // Back within the hold: "active again", not "raised".
  book.update(gap, at(2.0));
  events = log.update(book.listed());
  ASSERT_EQ(events.size(), 1U);
  EXPECT_TRUE(has(events, "alarm active again kind=report_gap")) << events[0].message;
  // Cleared, unacknowledged, then acknowledged between two updates: both logged.
  book.update({{AlarmKind::kOutliersRejected, "", "rose"}}, at(3.0));
  events = log.update(book.listed());
  EXPECT_TRUE(has(events, "alarm raised kind=outliers_rejected"));
  EXPECT_TRUE(has(events, "alarm cleared kind=report_gap"));  // acknowledged: left the list
  EXPECT_EQ(events.size(), 2U);
  book.update({}, at(4.0));
  book.ack("outliers_rejected", at(4.5));
  events = log.update(book.listed());
  EXPECT_TRUE(has(events, "alarm cleared kind=outliers_rejected"));
  EXPECT_TRUE(has(events, "alarm acknowledged kind=outliers_rejected"));
  EXPECT_EQ(events.size(), 2U);
  // Raised and cleared between two updates: both logged.
  book.update({{AlarmKind::kInvalidSamples, "", "position_report=1"}}, at(20.0));
  book.update({}, at(20.5));
  events = log.update(book.listed());
  EXPECT_TRUE(has(events, "alarm raised kind=invalid_samples"));
  EXPECT_TRUE(has(events, "alarm cleared kind=invalid_samples"));
}

}  // namespace
}  // namespace alongside::monitor
