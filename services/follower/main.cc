// alongside-follower: the supply vessel's coordination computer. Runs the scenario's scheme
// (sim::make_coordination_law, the one the simulator tests) at a fixed control rate on the
// leader's AIS reports and its own ship's sensors, over Fast DDS:
//
//   in   alongside/position_report     PositionReport of the leader, position_report_reader
//                                      (--leader-link ais: ais_leader_position_report_reader)
//   in   alongside/own_ship_state      OwnShipState of the own vessel, own_ship_state_reader
//   in   alongside/station_setpoint    StationSetpoint for the own vessel, station_setpoint_reader
//   out  alongside/thrust_command      ThrustCommand at the control rate, thrust_command_writer
//   out  alongside/coordination_status CoordinationStatus at --status-rate-hz,
//                                      coordination_status_writer
//
//   alongside-follower [--config SCENARIO] [--set path=value ...] [--domain N] [--profiles FILE]
//                      [--time-scale X] [--epoch-unix-ns NS] [--rate-hz HZ] [--leader-mmsi N]
//                      [--vessel-mmsi N] [--origin-lat-deg D] [--origin-lon-deg D]
//                      [--status-rate-hz HZ] [--duration-s S] [--start-standby]
//                      [--switch-ramp-s S] [--switch-config SCENARIO] [--leader-link L]
//                      [--max-sample-age-s S] [--audit-log FILE] [--log-level L]
//   alongside-follower --pairs FILE [the options above but --leader-mmsi, --vessel-mmsi]
//   alongside-follower --rerun LOG [--rerun-tolerance-n X] [--rerun-json FILE|-] [the options
//                      of the recorded run]
//
// --pairs FILE (issue 10; services/follower/pairs.proto, docs/scale.md): K independent pairs in
// one process, one DDS participant and one control thread that steps every pair on its own
// period grid (pairs due at one instant share one --report-grace-ms wait). Each pair has its
// own Coordinator, gates, modes, Inbox (mutex), status (CoordinationStatus for its vessel),
// counts and log prefix (pair=<name>; audit records carry "pair"). Endpoints: one writer per
// vessel partition and one reader per partition a pair reads (secured: mmsi.<leader> and
// mmsi.<vessel> of each pair, keeping the per-MMSI binding; insecure: one of each per topic),
// samples routed to the pairs by MMSI (a sample naming no pair goes to every pair of that
// reader, whose gates count it as before). A pair with leader_source vessel is led by another
// vessel's OwnShipState (its position report part): a convoy. Isolation: an exception in one
// pair's sample handling or step, or its scheme's failure, stops that pair only (logged
// "pair failed", audited, pair_failed in its status, no more commands: the vessel times out to
// zero thrust); the others go on; the exit code is then 2. A reader shared by several leaders
// (insecure) counts every leader's deadline and liveliness events, so those pairs' modes go by
// the report age alone. Pairs of one leader keep min_separation_m: at start between their
// stations (closer: exit 1 naming both), at every instant between their vessels' own fixes
// (closer: separation_alarm and nearest_follower_* in both statuses, a warning
// alarm=separation_low and an audit record as it starts and ends) and for every setpoint (a
// station closer to another pair's station in force or kept is refused).
//
// --rerun LOG (issue 8): no DDS; reads the MCAP log of alongside-record (record::read_voyage),
// re-runs the control step (follower::Coordinator, the one the live loop runs) on the recorded
// leader reports, own-ship states and setpoints of --vessel-mmsi's follower as its recorded
// ThrustCommands say it had them (leader_report_time_ns, own_state_time_ns, setpoints_taken;
// services/follower/rerun.h says how, and what cannot be reproduced: the QoS link events),
// and compares the thrust: a table on stdout (--rerun-json: also JSON), exit 0 when every
// command agrees within --rerun-tolerance-n (|diff| <= X max(1, |recorded|)), 3 when not, 1
// when the log or the options are bad. The origin and time scale come from the log's
// alongside.fleet metadata unless given.
//
// The loop's logic is follower::Coordinator (services/follower/coordinator.h, DDS-free); this
// file keeps the DDS endpoints, the mutex that guards the Coordinator's input side, the
// report grace wait, the QoS link events, the logging and the status publishing. The options
// are services/follower/follower_options.h's (shared with --rerun).
// --leader-link ais (issue 7): the leader is known only through AIS, e.g. a real ship's feed
// through alongside-ais, reporting every 2-10 s. The report reader requests a 12 s deadline
// (profile ais_leader_position_report_reader, which matches the gateway's 10 s writer) instead
// of 200 ms, and the defaults of --coast-after-s, --safe-after-s and --position-tolerance-m
// become kAisCoastAfterS (15 s: a 10 s AIS interval, plus up to 1 s from the GNSS fix to the
// transmission and the link's latency, with margin; docs/ais_rate.md), kAisSafeAfterS (40 s)
// and kAisPositionToleranceM (10 m: AIS's "low" position accuracy), unless given.
//
// A thin shell (style.md): every sample goes through follower::SampleGate
// (services/follower/follower_core.h: validate, decode to SI / NED in the LocalNedFrame, MMSI,
// duplicates and order); a rejected one is counted by reason and logged once per burst, and
// never reaches the scheme. Control step k runs at scenario time t_k = k / rate_hz on the
// ScaledClock: the newest own-ship fix and, if one came since the last step, the newest leader
// report, go to CoordinationLaw::step(); the body-frame thrust goes out as ThrustCommand k
// (source_time_ns = epoch + t_k, valid for the larger of 3 control periods and
// --command-valid-wall-ms of wall time, leader_report_time_ns = the newest report's source
// time). A step due at the time of the next leader report (the leader publishes on the same
// scenario grid) waits up to --report-grace-ms (at most half a period) for it, so the report
// is used at once rather than one control period later. No
// command before both a leader report and an own-ship state (state feedback: with body
// velocity) arrived. Modes (follower::ModeMachine, every change logged and in
// CoordinationStatus): COORDINATING; COASTING once the newest report is older than
// --coast-after-s (1 s); SAFE beyond --safe-after-s (10 s), with --safe-policy (break_away,
// the default: the station glides out; hold; slow_down: thrust to zero over --slow-down-s,
// then no commands, so the vessel's stale alarm and ramp take over), the leader held on its
// last course and speed; REJOINING when reports return (estimator restarted on the measured
// state, the reference gliding from the actual offset to the restored station by dynamic
// synchronization, thrust blended from the last command over --rejoin-ramp-s),
// COORDINATING once |e| < --rejoin-error-m for
// --rejoin-hold-s. The report reader's QoS events also feed the modes: a requested deadline
// missed since the newest report (while that report is overdue by 1.5 report intervals), or
// the leader's writer not alive any more (liveliness lost since the newest report), make the
// follower COASTING at once (reason deadline_missed / liveliness_lost), until the next fresh
// report; the deadline (200 ms) and lease (1 s) are wall time, so at --time-scale 10 the
// deadline comes after 2 scenario s, later than --coast-after-s, and only at time scales near 1
// does it come first. CoordinationStatus carries the counts (reports_deadline_missed,
// reports_dds_lost, leader_alive, own_states_deadline_missed, commands_deadline_missed).
// Reports stamped beyond now + --future-tolerance-s, or off the track the
// leader's speed and acceleration bounds allow (--leader-max-speed-mps, --leader-max-accel-mps2,
// --position-tolerance-m), are dropped and counted.
//
// Operator commands (issue 6: StationSetpoint.action, follower::StationControl), applied at the
// control step after they arrive, each logged ("setpoint applied ... action=..." or "setpoint
// refused ... reason=...") and counted in CoordinationStatus (setpoints_applied /
// setpoints_refused; setpoints_rejected counts what the SetpointGate dropped):
//   SET_STATION    the reference glides to (d, gamma, alpha) by dynamic synchronization
//                  (thesis (4.80); continuous from the reference in force, or from the actual
//                  offset before the first report), for either scheme: never a step; while
//                  broken away the new station is kept for the approach or rejoin instead.
//   SWITCH_SCHEME  the other scheme (same gains, or --switch-config's; same model, station in
//                  force) restarted from the measurements takes over at the next step with a
//                  leader pose; the thrust cross-fades from the outgoing scheme over
//                  --switch-ramp-s (5 s). The running scheme: a no-op (applied). Another
//                  feedback: refused.
//   BREAK_AWAY     as --safe-policy break_away, in any mode (in SAFE on the leader's last
//                  course; after the SAFE policy's own break-away it makes that one the
//                  operator's): the station is kept and the reference glides out to
//                  --break-away-distance-m (0: 3 d); broken_away in the status. Held across SAFE
//                  and a rejoin until an APPROACH (the SAFE policy's own break-away is undone by
//                  the rejoin, as before).
//   APPROACH       glide in to the kept station (not broken away: to the setpoint's station if
//                  d > 0, else refused). Refused in SAFE (the leader is not seen): approach once
//                  it is back.
// A scheme or feedback field naming another scheme (other than SWITCH_SCHEME) or feedback is
// refused, as is a distance under the scenario's minimum separation. --start-standby starts
// broken away (the reference glides from wherever the vessel is to the break-away station, the
// scenario's station kept) and the follower approaches only on an operator's APPROACH.
// CoordinationStatus also carries the scheme's estimate of the leader's pose
// (leader_estimate_*: WGS84 through the fleet's LocalNedFrame, follower::leader_pose_estimate)
// and broken_away.
//
// Application checks (issue 9, docs/security.md), on top of DDS Security: every sample's source
// time against this process's clock from the first sample on (before the loop's clock exists,
// a provisional one: the fleet's epoch if given, else the wall clock): older than
// --max-sample-age-s (5 s, at least 1 wall s; --leader-link ais 15 s) is too_old, so a replay of
// recorded reports is dropped even when nothing newer came yet; the leader's reports from the
// leader's partition only, and secured any other MMSI there is unexpected_mmsi (the per-MMSI
// binding); the order and outlier checks above. A leader outlier is also warned as a possible
// spoof (alarm=possible_spoof, with the writer's GUID; at once, then at most once a wall
// second with the count). The audit log (--audit-log FILE, JSON lines, services/common/audit.h;
// default under alongside-fleet $ALONGSIDE_LOG_DIR/$ALONGSIDE_PROCESS_NAME.audit.jsonl) gets
// every rejected sample but another ship's data on a shared topic (event "rejected": topic,
// mmsi, sequence_number, source_time_ns, reason = the gate's reason name, origin = the DDS
// writer GUID, detail), every setpoint applied or refused ("setpoint_applied" /
// "setpoint_refused", with its origin; detail: action, mode, outcome) and every ThrustCommand
// written ("command_sent": vessel mmsi, sequence_number, source_time_ns, detail tau_x_n,
// tau_y_n, tau_n_nm, ...). Its path is in the start line, the lines written / failed in the
// last; one that cannot be opened is a start error.
//
// Exit codes: 0 finished (--duration-s reached) or stopped by SIGINT/SIGTERM; 1 bad command
// line or scenario, the audit log cannot be opened, or DDS failed at start (the message names
// what); 2 the scheme failed
// (non-finite input or output; never expected); --rerun: 0 within tolerance, 3 not.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/sim/simulation.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/audit.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/follower/coordinator.h"
#include "services/follower/follower_core.h"
#include "services/follower/follower_options.h"
#include "services/follower/pairs.h"
#include "services/follower/rerun.h"

#ifdef ALONGSIDE_HAVE_READ_VOYAGE
#include "common/record/voyage.h"
#endif

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::joined;
using service::kBadInput;
using service::kOk;

constexpr int kSchemeFailed = 2;
/// --rerun: the re-run's thrust is not within --rerun-tolerance-n of the recorded one.
constexpr int kRerunDiverged = 3;

/// Wall time a step due at a report's instant polls for it before it sleeps on the rest of
/// --report-grace-ms.
constexpr std::chrono::microseconds kGraceSpin{300};

constexpr const char* kPositionTopic = service::topics::kPositionReport;
constexpr const char* kOwnStateTopic = service::topics::kOwnShipState;
constexpr const char* kSetpointTopic = service::topics::kStationSetpoint;
constexpr const char* kCommandTopic = service::topics::kThrustCommand;
constexpr const char* kStatusTopic = service::topics::kCoordinationStatus;

/// Scenario seconds between status log lines.
constexpr std::int64_t kLogPeriodNs = 10'000'000'000;
/// --pairs: an own fix older than this (scenario ns) takes its vessel out of the separation
/// check between pairs of one leader (it may be anywhere now; the pair coasts or waits anyway).
constexpr std::int64_t kSeparationFixAgeNs = 2'000'000'000;
/// Wall time between two "possible spoof" warnings (the outliers between are counted in the next).
constexpr std::chrono::seconds kSpoofWarnPeriod{1};

using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using SetpointReader = dds::Reader<dds::StationSetpoint, dds::StationSetpointPubSubType>;
using CommandWriter = dds::Writer<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StatusWriter = dds::Writer<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;

std::string counts_kv(const std::string& prefix, const follower::StreamCounts& c) {
  std::string out = prefix + "_accepted=" + std::to_string(c.accepted) + " " + prefix +
                    "_lost=" + std::to_string(c.lost);
  for (std::size_t i = 0; i < follower::kRejectCount; ++i) {
    out += " " + prefix + "_" +
           std::string(follower::reject_name(static_cast<follower::Reject>(i))) + "=" +
           std::to_string(c.rejected[i]);
  }
  return out;
}

/// What the DDS listener threads share with the control loop for one pair, under one mutex:
/// the Coordinator's input side (coordinator.h) and the shell's own state. Each pair has its
/// own (issue 10: a listener handing one pair a sample locks that pair only).
struct Inbox {
  std::mutex mutex;
  follower::Coordinator& coordinator;
  /// The log lines' prefix: "" for a single-pair follower, "pair=<name> " with --pairs.
  const std::string tag;
  /// The audit records' pair (AuditRecord::pair): "" for a single-pair follower.
  const std::string pair;
  bool leader_burst = false, own_burst = false, setpoint_burst = false;
  /// Notified when a leader report is accepted (the control step may be waiting for it).
  std::condition_variable leader_arrived;
  /// The newest accepted leader report's source time, readable without the mutex (the step's
  /// short poll).
  std::atomic<std::int64_t> newest_leader_ns{0};
  /// Other follower instances seen publishing CoordinationStatus for the own vessel.
  std::vector<std::uint32_t> other_followers;
  /// The leader reader's listener stats once it exists (the QoS events), and their counts when
  /// the newest leader report was accepted: an event counted since then happened after it.
  std::atomic<const dds::LinkStats*> report_stats{nullptr};
  std::uint64_t deadline_missed_at_report = 0;
  std::uint64_t liveliness_changes_at_report = 0;
  /// An exception escaped this pair's handling of a sample (issue 10 isolation): the control
  /// loop stops the pair at its next step; the listener goes on serving the other pairs.
  std::optional<std::string> listener_failure;

  /// The clock the samples' stamps are checked against (too old, future), under `mutex`: a
  /// provisional one while DDS starts (the fleet's epoch if given, else the wall clock), then
  /// the control loop's; none while the endpoints are torn down.
  const dds::ScaledClock* clock = nullptr;
  std::optional<std::int64_t> now_unix_ns() const {
    return clock ? std::optional<std::int64_t>(clock->now_unix_ns()) : std::nullopt;
  }

  /// The audit log (thread-safe itself; written outside `mutex`).
  service::AuditLog& audit;
  /// Leader outliers (possible spoofs) not named by a warning yet, and the last warning.
  std::uint64_t spoofs_unwarned = 0;
  std::optional<std::chrono::steady_clock::time_point> last_spoof_warn;

  Inbox(follower::Coordinator& c, service::AuditLog& a, std::string tag_prefix,
        std::string pair_name)
      : coordinator(c), tag(std::move(tag_prefix)), pair(std::move(pair_name)), audit(a) {}
};

/// Whether a rejection goes to the audit log: all but another ship's data on a shared topic
/// (kOwnVessel, kOtherVessel, kTraffic: counted, not errors; they are kUnexpectedMmsi where the
/// partition binds the MMSI).
bool audited(follower::Reject r) {
  return r != follower::Reject::kOwnVessel && r != follower::Reject::kOtherVessel &&
         r != follower::Reject::kTraffic;
}

/// The audit record of a rejected sample.
template <typename V>
service::AuditRecord rejected_record(const char* topic, const V& verdict, std::uint32_t mmsi,
                                     std::uint64_t seq, std::int64_t source_time_ns,
                                     const dds::SampleOrigin& origin, const std::string& pair) {
  return service::AuditRecord{.event = "rejected",
                              .topic = topic,
                              .mmsi = mmsi,
                              .sequence_number = seq,
                              .source_time_ns = source_time_ns,
                              .reason = std::string(follower::reject_name(*verdict.reason)),
                              .origin = origin.writer_guid,
                              .detail = verdict.detail,
                              .pair = pair};
}

/// A leader report off the track the leader's bounds allow: a spoofed position is the likely
/// cause (issue 9). Warned at once, then at most once per kSpoofWarnPeriod with the count since;
/// under the inbox mutex.
void warn_possible_spoof(Inbox& inbox, const char* topic, const ais::PositionReport& report,
                         const std::string& detail, const dds::SampleOrigin& origin) {
  ++inbox.spoofs_unwarned;
  const auto now = std::chrono::steady_clock::now();
  if (inbox.last_spoof_warn && now - *inbox.last_spoof_warn < kSpoofWarnPeriod) return;
  spdlog::warn(
      "{}possible spoof: leader report rejected as outlier alarm=possible_spoof topic={} mmsi={} "
      "sequence_number={} source_time_ns={} origin={} outliers={} detail=\"{}\" (the follower "
      "does not steer by it)",
      inbox.tag, topic, report.mmsi, report.sequence_number, report.source_time_ns,
      origin.writer_guid, inbox.spoofs_unwarned, detail);
  inbox.last_spoof_warn = now;
  inbox.spoofs_unwarned = 0;
}

/// Logs a rejection once per burst (a run of rejections on one stream); unexpected MMSIs and
/// own-vessel reports are not bursts of bad data and are logged at their first sample only.
template <typename V>
void log_reject(const std::string& tag, const char* topic, const V& verdict, std::uint32_t mmsi,
                std::uint64_t seq, bool& burst, const follower::StreamCounts& counts,
                const std::string& origin) {
  const follower::Reject r = *verdict.reason;
  if (r == follower::Reject::kOwnVessel || r == follower::Reject::kOtherVessel ||
      r == follower::Reject::kTraffic) {
    return;
  }
  if (r == follower::Reject::kUnexpectedMmsi) {
    if (counts.of(r) == 1) {
      spdlog::warn(
          "{}sample from unexpected mmsi topic={} mmsi={} origin={} detail=\"{}\" (counted, "
          "dropped)",
          tag, topic, mmsi, origin, verdict.detail);
    }
    return;
  }
  if (!burst) {
    spdlog::warn(
        "{}sample dropped topic={} reason={} mmsi={} sequence_number={} origin={} detail=\"{}\"",
        tag, topic, follower::reject_name(r), mmsi, seq, origin, verdict.detail);
  }
  burst = true;
}

/// Runs one pair's handling of a sample on a listener thread; an exception marks that pair
/// failed (Inbox::listener_failure) instead of reaching Fast DDS or the other pairs.
template <typename F>
void isolated(Inbox& inbox, const char* topic, F&& handle) {
  try {
    handle();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(inbox.mutex);
    if (!inbox.listener_failure) {
      inbox.listener_failure = std::string(topic) + ": " + e.what();
      spdlog::error("{}sample handling failed topic={} error=\"{}\" (this pair stops)", inbox.tag,
                    topic, e.what());
    }
  }
}

/// A leader sample (the leader's PositionReport, or a convoy leader's OwnShipState position)
/// through the pair's gate, as the listener took it.
void take_leader(Inbox& inbox, const char* topic, const ais::PositionReport& plain,
                 const dds::SampleOrigin& origin) {
  isolated(inbox, topic, [&] {
    std::optional<service::AuditRecord> record;
    {
      std::lock_guard<std::mutex> lock(inbox.mutex);
      const follower::Verdict<follower::LeaderFix> v =
          inbox.coordinator.on_report(plain, inbox.now_unix_ns());
      if (v) {
        if (inbox.leader_burst) spdlog::info("{}{} samples valid again", inbox.tag, topic);
        inbox.leader_burst = false;
        inbox.newest_leader_ns.store(v.value->source_time_ns, std::memory_order_release);
        if (const dds::LinkStats* st = inbox.report_stats.load()) {
          inbox.deadline_missed_at_report = st->deadline_missed.load();
          inbox.liveliness_changes_at_report = st->liveliness_changes.load();
        }
        inbox.leader_arrived.notify_one();
      } else {
        log_reject(inbox.tag, topic, v, plain.mmsi, plain.sequence_number, inbox.leader_burst,
                   inbox.coordinator.gate().leader_counts(), origin.writer_guid);
        if (*v.reason == follower::Reject::kOutlier) {
          warn_possible_spoof(inbox, topic, plain, v.detail, origin);
        }
        if (audited(*v.reason)) {
          record = rejected_record(topic, v, plain.mmsi, plain.sequence_number,
                                   plain.source_time_ns, origin, inbox.pair);
        }
      }
    }
    if (record) inbox.audit.write(*record);
  });
}

/// The own vessel's OwnShipState through the pair's gate.
void take_own_state(Inbox& inbox, const ais::OwnShipState& plain, const dds::SampleOrigin& origin) {
  isolated(inbox, kOwnStateTopic, [&] {
    std::optional<service::AuditRecord> record;
    {
      std::lock_guard<std::mutex> lock(inbox.mutex);
      const follower::Verdict<follower::OwnFix> v =
          inbox.coordinator.on_own_state(plain, inbox.now_unix_ns());
      if (v) {
        if (inbox.own_burst) spdlog::info("{}{} samples valid again", inbox.tag, kOwnStateTopic);
        inbox.own_burst = false;
      } else {
        log_reject(inbox.tag, kOwnStateTopic, v, plain.position.mmsi,
                   plain.position.sequence_number, inbox.own_burst,
                   inbox.coordinator.gate().own_counts(), origin.writer_guid);
        if (audited(*v.reason)) {
          record = rejected_record(kOwnStateTopic, v, plain.position.mmsi,
                                   plain.position.sequence_number, plain.position.source_time_ns,
                                   origin, inbox.pair);
        }
      }
    }
    if (record) inbox.audit.write(*record);
  });
}

/// A StationSetpoint through the pair's gate (applied at its next step).
void take_setpoint(Inbox& inbox, const ais::StationSetpoint& plain,
                   const dds::SampleOrigin& origin) {
  isolated(inbox, kSetpointTopic, [&] {
    std::optional<service::AuditRecord> record;
    {
      std::lock_guard<std::mutex> lock(inbox.mutex);
      const follower::Verdict<control::ReferenceOffset> v =
          inbox.coordinator.on_setpoint(plain, inbox.now_unix_ns(), origin.writer_guid);
      if (v) {
        inbox.setpoint_burst = false;
      } else {
        log_reject(inbox.tag, kSetpointTopic, v, plain.vessel_mmsi, plain.sequence_number,
                   inbox.setpoint_burst, inbox.coordinator.setpoint_gate().counts(),
                   origin.writer_guid);
        if (audited(*v.reason)) {
          record = rejected_record(kSetpointTopic, v, plain.vessel_mmsi, plain.sequence_number,
                                   plain.source_time_ns, origin, inbox.pair);
        }
      }
    }
    if (record) inbox.audit.write(*record);
  });
}

/// Logs what a control step did (setpoints, waiting, notes, modes, break-away, rejoin), in the
/// order the loop did it; every line starts with `tag` (the pair, with --pairs).
void log_step(const std::string& tag, const follower::StepOutput& out,
              const follower::ModeConfig& modes) {
  const double t_s = out.t_s;
  for (const follower::SetpointOutcome& s : out.setpoints) {
    if (s.outcome.applied) {
      spdlog::info(
          "{}setpoint applied sequence_number={} action={} t_s={:.3f} mode={} broken_away={} "
          "detail=\"{}\"",
          tag, s.setpoint.sequence_number, follower::action_name(s.setpoint.action), t_s,
          follower::mode_name(s.mode), follower::break_away_name(s.broken_away), s.outcome.detail);
    } else {
      spdlog::warn(
          "{}setpoint refused sequence_number={} action={} t_s={:.3f} mode={} reason=\"{}\"", tag,
          s.setpoint.sequence_number, follower::action_name(s.setpoint.action), t_s,
          follower::mode_name(s.mode), s.outcome.detail);
    }
  }
  if (out.waiting_change) {
    if (*out.waiting_change == follower::Waiting::kNone) {
      spdlog::info("{}coordinating t_s={:.3f} (inputs complete)", tag, t_s);
    } else {
      spdlog::info("{}waiting for={} t_s={:.3f} (no commands)", tag,
                   follower::waiting_name(*out.waiting_change), t_s);
    }
  }
  for (const std::string& note : out.notes) spdlog::info("{}{}", tag, note);
  if (out.failure) {
    if (out.failure->reason == "non_finite") {
      spdlog::error("{}scheme output non-finite t_s={}", tag, t_s);
    } else {
      spdlog::error("{}scheme step failed t_s={} error=\"{}\"", tag, t_s, out.failure->detail);
    }
    return;
  }
  if (const std::optional<follower::ModeChange>& change = out.mode_change) {
    const bool to_safe = change->to == ais::CoordinationMode::kSafe;
    const auto log_level = to_safe ? spdlog::level::warn : spdlog::level::info;
    spdlog::log(log_level, "{}mode from={} to={} t_s={:.3f} reason=\"{}\"{}", tag,
                follower::mode_name(change->from), follower::mode_name(change->to), t_s,
                change->reason,
                to_safe ? fmt::format(" alarm=leader_reports_stale policy={}",
                                      follower::safe_policy_name(modes.safe_policy))
                        : std::string());
    if (const std::optional<follower::SafeBreakAway>& b = out.safe_break_away) {
      if (b->outcome) {
        if (b->outcome->applied) {
          spdlog::warn("{}break away t_s={:.3f} distance_m={} detail=\"{}\"", tag, t_s,
                       b->distance_m, b->outcome->detail);
        } else {
          spdlog::error("{}break away refused t_s={:.3f} reason=\"{}\"", tag, t_s,
                        b->outcome->detail);
        }
      } else {
        spdlog::warn("{}break away t_s={:.3f}: already broken away ({}) distance_m={}", tag, t_s,
                     follower::break_away_name(b->broken_away), b->distance_m);
      }
    }
    if (const std::optional<follower::CommandOutcome>& rejoin = out.rejoin) {
      if (rejoin->applied) {
        spdlog::info("{}rejoin t_s={:.3f} detail=\"{}\"", tag, t_s, rejoin->detail);
      } else {
        spdlog::error("{}rejoin t_s={:.3f} reason=\"{}\"", tag, t_s, rejoin->detail);
      }
    }
  }
}

/// The audit records of a control step: every setpoint applied or refused, with its origin.
void audit_step(service::AuditLog& audit, const follower::StepOutput& out,
                const std::string& pair) {
  for (const follower::SetpointOutcome& s : out.setpoints) {
    audit.write(service::AuditRecord{
        .event = s.outcome.applied ? "setpoint_applied" : "setpoint_refused",
        .topic = kSetpointTopic,
        .mmsi = s.setpoint.vessel_mmsi,
        .sequence_number = s.setpoint.sequence_number,
        .source_time_ns = s.setpoint.source_time_ns,
        .reason = {},
        .origin = s.origin,
        .detail = fmt::format("action={} mode={} broken_away={} t_s={:.3f}: {}",
                              follower::action_name(s.setpoint.action), follower::mode_name(s.mode),
                              follower::break_away_name(s.broken_away), out.t_s, s.outcome.detail),
        .pair = pair});
  }
}

/// The audit record of a ThrustCommand written to the vessel.
service::AuditRecord command_record(const ais::ThrustCommand& c, const std::string& pair) {
  return service::AuditRecord{
      .event = "command_sent",
      .topic = kCommandTopic,
      .mmsi = c.vessel_mmsi,
      .sequence_number = c.sequence_number,
      .source_time_ns = c.source_time_ns,
      .reason = {},
      .origin = {},
      .detail = fmt::format(
          "tau_x_n={:.6g} tau_y_n={:.6g} tau_n_nm={:.6g} follower_id={} valid_for_ns={} "
          "leader_report_time_ns={} own_state_time_ns={}",
          c.force_x_n, c.force_y_n, c.moment_z_nm, c.follower_id, c.valid_for_ns,
          c.leader_report_time_ns, c.own_state_time_ns),
      .pair = pair};
}

/// The recorder's "alongside.fleet" metadata value `key` as a double, if there and numeric.
std::optional<double> fleet_number(const std::map<std::string, std::string>& fleet,
                                   const std::string& key) {
  const auto it = fleet.find(key);
  if (it == fleet.end()) return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !std::isfinite(v)) return std::nullopt;
    return v;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// alongside-follower --rerun LOG (rerun.h): exit 0 within tolerance, 3 not, 1 bad input.
int run_rerun(const CLI::App& app, follower::FollowerOptions options,
              const follower::RerunOptions& rerun_options) {
#ifndef ALONGSIDE_HAVE_READ_VOYAGE
  (void)app;
  (void)options;
  spdlog::error("--rerun {}: this build has no MCAP log reader (common/record read_voyage)",
                rerun_options.log);
  return kBadInput;
#else
  record::Voyage voyage;
  try {
    voyage = record::read_voyage(rerun_options.log);
  } catch (const std::exception& e) {
    spdlog::error("--rerun: log rejected: {}", e.what());
    return kBadInput;
  }
  // The recorded fleet's origin and time scale unless given: the frame must be the live one's.
  for (const auto& [option, key, field] :
       {std::tuple{"--origin-lat-deg", "origin_lat_deg", &options.fleet.origin_lat_deg},
        std::tuple{"--origin-lon-deg", "origin_lon_deg", &options.fleet.origin_lon_deg},
        std::tuple{"--time-scale", "time_scale", &options.fleet.time_scale}}) {
    if (app.count(option) > 0) continue;
    if (const std::optional<double> v = fleet_number(voyage.fleet, key)) {
      *field = *v;
      spdlog::info("--rerun: {}={} from the log's alongside.fleet metadata", key, *v);
    }
  }
  const std::optional<follower::FollowerConfig> config =
      follower::make_follower_config(app, options, 0);
  if (!config) return kBadInput;
  spdlog::info(
      "rerun log={} scenario={} leader_mmsi={} vessel_mmsi={} period_ns={} position_reports={} "
      "own_ship_states={} thrust_commands={} station_setpoints={} coordination_statuses={} "
      "notes={} tolerance_n={}",
      rerun_options.log, config->setup.scenario_id, config->ids.leader_mmsi,
      config->ids.vessel_mmsi, config->period_ns, voyage.position_reports.size(),
      voyage.own_ship_states.size(), voyage.thrust_commands.size(), voyage.station_setpoints.size(),
      voyage.coordination_statuses.size(), voyage.notes.size(), rerun_options.tolerance_n);
  for (const std::string& note : voyage.notes) spdlog::warn("log: {}", note);
  follower::RerunResult result;
  try {
    result = follower::rerun(voyage, *config, rerun_options.tolerance_n);
  } catch (const std::invalid_argument& e) {
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }
  // The table on stdout, or on stderr when the JSON goes to stdout (so that it parses).
  (rerun_options.json == "-" ? std::cerr : std::cout)
      << follower::rerun_table(result) << std::flush;
  if (!rerun_options.json.empty()) {
    const std::string json = follower::rerun_json(result);
    if (rerun_options.json == "-") {
      std::cout << json << std::flush;
    } else {
      std::ofstream out(rerun_options.json, std::ios::binary | std::ios::trunc);
      out << json;
      out.close();
      if (!out) {
        spdlog::error("--rerun-json {}: write failed", rerun_options.json);
        return kBadInput;
      }
    }
  }
  return result.within_tolerance() ? kOk : kRerunDiverged;
#endif
}

/// Routes the samples of one reader to the pairs they are for, by MMSI (issue 10): a sample
/// naming a pair's MMSI goes to that pair (or those pairs: two pairs may share a leader); one
/// naming none goes to every pair of the route, whose gates count it (another ship's traffic,
/// the own vessel's AIS, or, where a partition binds the MMSI, a binding violation), as a
/// single-pair follower always did.
struct Route {
  std::unordered_map<std::uint32_t, std::vector<Inbox*>> by_mmsi;
  std::vector<Inbox*> all;
  void add(std::uint32_t mmsi, Inbox* inbox) {
    by_mmsi[mmsi].push_back(inbox);
    all.push_back(inbox);
  }
  /// The pairs for `mmsi`, none if no pair names it.
  const std::vector<Inbox*>* named(std::uint32_t mmsi) const {
    const auto it = by_mmsi.find(mmsi);
    return it == by_mmsi.end() ? nullptr : &it->second;
  }
  const std::vector<Inbox*>& to(std::uint32_t mmsi) const {
    const std::vector<Inbox*>* n = named(mmsi);
    return n ? *n : all;
  }
};

/// One coordination pair of the follower (issue 10): its Coordinator, its Inbox, its writers'
/// and readers' stats and the shell's counts. A single-pair follower (no --pairs) has one, with
/// no name and no log prefix.
struct PairRun {
  follower::PairSpec spec;  ///< name "" for a single-pair follower
  follower::FollowerConfig config;
  std::unique_ptr<follower::Coordinator> coordinator;
  std::unique_ptr<Inbox> inbox;
  CommandWriter* command_out = nullptr;
  StatusWriter* status_out = nullptr;
  /// The reader of the leader's samples (its PositionReport, or a convoy leader's OwnShipState)
  /// and whether its QoS events (deadline, liveliness) are this leader's alone: a reader shared
  /// by several leaders (an insecure follower of many pairs) counts every leader's events, and
  /// one leader's late sample must not make another pair coast; such pairs go by the reports'
  /// age only.
  const dds::LinkStats* leader_stats = nullptr;
  bool leader_events_own = true;
  const dds::LinkStats* own_stats = nullptr;
  std::int64_t k = 0;  ///< the next control step
  std::int64_t status_period_ns = 0, next_status_ns = 0, next_log_ns = 0;
  std::uint64_t commands_sent = 0, write_failed = 0, status_sent = 0, report_waits = 0;
  std::uint64_t status_seq = 0;
  bool write_burst = false;
  /// Set: the pair stopped on an error of its own (--pairs: it publishes status, no commands).
  std::optional<follower::StepFailure> failed;
  /// The own fix the last step took (the separation check between pairs of one leader).
  std::optional<follower::OwnFix> last_own;
  follower::Nearest nearest;
  bool separation_alarm = false;
  /// The other pairs with the same leader (indexes into the follower's pairs).
  std::vector<std::size_t> same_leader;
  const std::string& tag() const { return inbox->tag; }
};

}  // namespace

int run_follower(int argc, char** argv) {
  CLI::App app{
      "alongside-follower: runs the scenario's coordination scheme at a fixed control rate on "
      "the leader's PositionReports (alongside/position_report) and the own vessel's "
      "OwnShipState (alongside/own_ship_state), takes StationSetpoints "
      "(alongside/station_setpoint), and publishes ThrustCommand (alongside/thrust_command) and "
      "CoordinationStatus (alongside/coordination_status) over Fast DDS; with --pairs FILE, for "
      "several pairs at once; or, with --rerun LOG, re-runs a recorded voyage offline and "
      "compares the thrust."};
  follower::FollowerOptions options;
  follower::RerunOptions rerun_options;
  follower::add_follower_options(app, options, ALONGSIDE_DEFAULT_PROFILES_FILE);
  follower::add_rerun_options(app, rerun_options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-follower", options.fleet.log_level);
  if (!options.pairs_file.empty()) {
    for (const char* excluded : {"--leader-mmsi", "--vessel-mmsi", "--rerun"}) {
      if (app.count(excluded) > 0) {
        spdlog::error(
            "options rejected: --pairs {} and {} exclude each other (the pairs file names every "
            "pair's leader and vessel; --rerun re-runs one pair: give its --leader-mmsi, "
            "--vessel-mmsi and --config instead)",
            options.pairs_file, excluded);
        return kBadInput;
      }
    }
  }
  if (!rerun_options.log.empty()) return run_rerun(app, options, rerun_options);
  const service::FleetOptions& fleet = options.fleet;
  const char* report_profile = follower::report_profile(options.leader_link);
  const bool multi = !options.pairs_file.empty();
  // Secure: every pair's leader data only from its leader's partition, where only the leader's
  // identity may publish; any other MMSI there is a binding violation (SampleGate).
  const bool secured = !fleet.insecure && !fleet.security_dir.empty();

  // ---- config ------------------------------------------------------------------------------
  const auto follower_id = static_cast<std::uint32_t>(::getpid());
  follower::PairsSpec pairs_spec;
  if (multi) {
    try {
      pairs_spec = follower::load_pairs(options.pairs_file);
    } catch (const std::invalid_argument& e) {
      spdlog::error("--pairs rejected: {}", e.what());
      return kBadInput;
    }
  } else {
    follower::PairSpec single;
    single.leader_mmsi = options.leader_mmsi;
    single.vessel_mmsi = options.vessel_mmsi;
    pairs_spec.pairs.push_back(single);
  }
  std::optional<ais::LocalNedFrame> frame;
  try {
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
  } catch (const std::invalid_argument& e) {
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }
  std::unique_ptr<service::AuditLog> audit;
  try {
    audit = service::AuditLog::open(options.audit_log, "follower", fleet.identity);
  } catch (const std::exception& e) {
    spdlog::error("start failed: --audit-log: {}", e.what());
    return kBadInput;
  }
  std::vector<PairRun> pairs(pairs_spec.pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    PairRun& p = pairs[i];
    p.spec = pairs_spec.pairs[i];
    follower::FollowerOptions po = options;
    if (multi) {
      po.leader_mmsi = p.spec.leader_mmsi;
      po.vessel_mmsi = p.spec.vessel_mmsi;
      if (!p.spec.config.empty()) po.scenario_arg = p.spec.config;
      po.overrides.insert(po.overrides.end(), p.spec.sets.begin(), p.spec.sets.end());
    }
    const std::string tag = multi ? "pair=" + p.spec.name + " " : "";
    std::optional<follower::FollowerConfig> config =
        follower::make_follower_config(app, po, follower_id);
    if (!config) {
      if (multi) {
        spdlog::error("--pairs {}:{}: pair '{}' rejected (the error above)", options.pairs_file,
                      p.spec.line, p.spec.name);
      }
      return kBadInput;
    }
    config->limits.leader_partition_bound = secured;
    p.config = std::move(*config);
    try {
      p.coordinator = std::make_unique<follower::Coordinator>(p.config, *frame);
    } catch (const std::invalid_argument& e) {
      spdlog::error("{}set-up rejected: {}", tag, e.what());
      return kBadInput;
    }
    p.inbox = std::make_unique<Inbox>(*p.coordinator, *audit, tag, p.spec.name);
    p.status_period_ns = std::llround(1e9 / options.status_rate_hz);
  }
  // Pairs of one leader: their stations at least min_separation_m apart, and every setpoint
  // checked against the others' stations (in force and kept).
  {
    std::vector<std::uint32_t> leaders;
    std::vector<control::ReferenceOffset> stations;
    for (PairRun& p : pairs) {
      const follower::StationControl& sc = p.coordinator->station();
      leaders.push_back(p.spec.leader_mmsi);
      stations.push_back(sc.kept_station().value_or(sc.station()));
    }
    const std::vector<follower::StationConflict> conflicts =
        follower::station_conflicts(leaders, stations, pairs_spec.min_separation_m);
    for (const follower::StationConflict& c : conflicts) {
      spdlog::error(
          "--pairs {}: pairs '{}' and '{}' follow leader_mmsi={} at stations {:.3f} m apart, "
          "under min_separation_m {} m (move a station: --set / the pair's set, or lower "
          "min_separation_m)",
          options.pairs_file, pairs[c.a].spec.name, pairs[c.b].spec.name,
          pairs[c.a].spec.leader_mmsi, c.distance_m, pairs_spec.min_separation_m);
    }
    if (!conflicts.empty()) return kBadInput;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      for (std::size_t j = 0; j < pairs.size(); ++j) {
        if (i != j && pairs[i].spec.leader_mmsi == pairs[j].spec.leader_mmsi) {
          pairs[i].same_leader.push_back(j);
        }
      }
      if (pairs[i].same_leader.empty()) continue;
      pairs[i].coordinator->station().set_station_guard(
          [&pairs, i, min_m = pairs_spec.min_separation_m](const control::ReferenceOffset& s) {
            std::vector<follower::NamedStation> others;
            for (const std::size_t j : pairs[i].same_leader) {
              const follower::StationControl& sc = pairs[j].coordinator->station();
              others.push_back({pairs[j].spec.name, sc.station()});
              if (sc.kept_station()) others.push_back({pairs[j].spec.name, *sc.kept_station()});
            }
            return follower::check_station_against(s, others, min_m);
          });
    }
  }

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  const dds::ParticipantOptions& participant_options = dds_start->options;
  const std::string& profiles_file = dds_start->profiles_file;

  const double duration_s = fleet.duration_s.value_or(pairs.front().config.setup.duration_s);
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  for (PairRun& p : pairs) {
    const follower::FollowerConfig& config = p.config;
    const sim::SimulationSetup& setup = config.setup;
    const follower::StationControl& station = p.coordinator->station();
    // Wall-clock wait for a due report: the grace, but at most half a control period.
    const std::int64_t grace_wall_ns = std::min<std::int64_t>(
        std::llround(options.report_grace_ms * 1e6),
        std::llround(0.5 * static_cast<double>(config.period_ns) / fleet.time_scale));
    spdlog::info(
        "{}start config={} scenario={} overrides={} domain={} profiles={} time_scale={} "
        "epoch_unix_ns={} rate_hz={} period_ns={} status_rate_hz={} duration_s={} scheme={} "
        "feedback={} leader_mmsi={} vessel_mmsi={} follower_id={} origin_lat_deg={} "
        "origin_lon_deg={} command_valid_ns={} report_grace_wall_ns={} between_samples={} "
        "start_standby={} switch_ramp_s={} switch_config={} leader_link={} report_profile={} "
        "coast_after_s={} safe_after_s={} position_tolerance_m={} max_sample_age_s={} "
        "future_tolerance_s={} leader_partition_bound={} audit_log={} log_level={}{}",
        p.tag(), p.spec.config.empty() ? options.scenario_arg : p.spec.config, setup.scenario_id,
        joined(options.overrides) + (p.spec.sets.empty() ? "" : "," + joined(p.spec.sets)),
        fleet.domain, profiles_file, fleet.time_scale,
        fleet.epoch_unix_ns ? std::to_string(*fleet.epoch_unix_ns) : "now",
        1e9 / static_cast<double>(config.period_ns), config.period_ns, options.status_rate_hz,
        duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled",
        p.coordinator->station().law().scheme(), p.coordinator->station().law().feedback(),
        config.ids.leader_mmsi, config.ids.vessel_mmsi, follower_id, fleet.origin_lat_deg,
        fleet.origin_lon_deg, config.valid_for_ns, grace_wall_ns,
        follower::between_samples_name(config.between), config.station_options.start_standby,
        config.station_options.switch_ramp_s,
        options.switch_config.empty() ? "none" : options.switch_config,
        options.leader_link == follower::LeaderLink::kAis ? "ais" : "fleet",
        p.spec.leader_source == follower::LeaderSource::kVessel ? "own_ship_state_reader"
                                                                : report_profile,
        config.modes.coast_after_s, config.modes.safe_after_s, config.limits.position_tolerance_m,
        config.limits.max_age_s, config.limits.future_tolerance_s,
        config.limits.leader_partition_bound,
        options.audit_log.empty() ? "none" : options.audit_log, fleet.log_level,
        multi ? fmt::format(" leader_source={} min_separation_m={} pairs_file={}",
                            follower::leader_source_name(p.spec.leader_source),
                            pairs_spec.min_separation_m, options.pairs_file)
              : std::string());
    if (config.station_options.start_standby) {
      spdlog::info("{}standby station={} kept_distance_m={} (approach on an operator's APPROACH)",
                   p.tag(), station.station().distance_m, station.kept_station()->distance_m);
    }
  }
  if (multi) spdlog::info("pairs count={} file={}", pairs.size(), options.pairs_file);

  service::install_signal_handlers();

  // The samples' stamps are checked from the first one on (a replay of old reports must not
  // pass just because nothing newer came yet): against this clock until the loop's exists.
  // Given an epoch it is the loop's clock; without one the loop's epoch is "now once DDS is
  // up", which the wall clock now approaches from below.
  const dds::ScaledClock provisional_clock(
      fleet.epoch_unix_ns ? fleet.time_scale : 1.0,
      service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
  for (PairRun& p : pairs) p.inbox->clock = &provisional_clock;
  std::string stop_reason = "duration";
  double last_t_s = 0.0;
  int code = kOk;
  std::uint64_t late_instants = 0;  ///< control instants started later than a command's validity
  std::int64_t max_lag_ns = 0;
  {
    // ---- endpoints (torn down by RAII at the end of this block) ------------------------------
    // One writer per vessel partition and one reader per partition that some pair reads;
    // insecure, every partition is the default one, so one of each per topic. The routes are
    // built before the readers (which deliver at once) and outlive them.
    std::optional<dds::Participant> participant;
    std::map<std::string, std::unique_ptr<CommandWriter>> command_out;
    std::map<std::string, std::unique_ptr<StatusWriter>> status_out;
    std::map<std::string, std::unique_ptr<Route>> position_routes, own_routes, leader_state_routes,
        setpoint_routes;
    std::vector<std::unique_ptr<PositionReader>> position_in;
    std::map<std::string, std::unique_ptr<OwnStateReader>> own_in;
    std::vector<std::unique_ptr<SetpointReader>> setpoint_in;
    std::vector<std::unique_ptr<StatusReader>> status_in;
    const auto key = [secured](std::uint32_t mmsi) {
      return secured ? dds::ship_partition(mmsi) : std::string();
    };
    const auto route_in = [](std::map<std::string, std::unique_ptr<Route>>& routes,
                             const std::string& k) -> Route& {
      std::unique_ptr<Route>& r = routes[k];
      if (!r) r = std::make_unique<Route>();
      return *r;
    };
    for (PairRun& p : pairs) {
      const std::string vessel_key = key(p.spec.vessel_mmsi);
      route_in(own_routes, vessel_key).add(p.spec.vessel_mmsi, p.inbox.get());
      route_in(setpoint_routes, vessel_key).add(p.spec.vessel_mmsi, p.inbox.get());
      if (p.spec.leader_source == follower::LeaderSource::kVessel) {
        route_in(leader_state_routes, key(p.spec.leader_mmsi))
            .add(p.spec.leader_mmsi, p.inbox.get());
        route_in(own_routes, key(p.spec.leader_mmsi));  // the reader must exist
      } else {
        route_in(position_routes, key(p.spec.leader_mmsi)).add(p.spec.leader_mmsi, p.inbox.get());
      }
    }
    try {
      participant.emplace(participant_options);
      const auto partition_of = [&](const std::string& k) {
        return k.empty() ? dds::Partitions{} : participant->partition(k);
      };
      for (const auto& [k, route] : setpoint_routes) {
        command_out[k] = std::make_unique<CommandWriter>(*participant, kCommandTopic,
                                                         "thrust_command_writer", partition_of(k));
        status_out[k] = std::make_unique<StatusWriter>(
            *participant, kStatusTopic, "coordination_status_writer", partition_of(k));
      }
      for (PairRun& p : pairs) {
        p.command_out = command_out.at(key(p.spec.vessel_mmsi)).get();
        p.status_out = status_out.at(key(p.spec.vessel_mmsi)).get();
      }
      for (const auto& [k, route] : position_routes) {
        const Route* r = route.get();
        position_in.push_back(std::make_unique<PositionReader>(
            *participant, kPositionTopic, report_profile, partition_of(k),
            PositionReader::OriginCallback(
                [r](const dds::PositionReport& msg, const dds::SampleOrigin& origin) {
                  const ais::PositionReport plain = dds::to_plain(msg);
                  for (Inbox* inbox : r->to(plain.mmsi)) {
                    take_leader(*inbox, kPositionTopic, plain, origin);
                  }
                })));
        for (Inbox* inbox : r->all) inbox->report_stats.store(&position_in.back()->stats());
        for (PairRun& p : pairs) {
          if (p.spec.leader_source == follower::LeaderSource::kReport &&
              key(p.spec.leader_mmsi) == k) {
            p.leader_stats = &position_in.back()->stats();
            p.leader_events_own = r->by_mmsi.size() == 1;
          }
        }
      }
      for (const auto& [k, route] : own_routes) {
        const Route* own = route.get();
        const Route* lead =
            leader_state_routes.count(k) ? leader_state_routes.at(k).get() : nullptr;
        own_in[k] = std::make_unique<OwnStateReader>(
            *participant, kOwnStateTopic, "own_ship_state_reader", partition_of(k),
            OwnStateReader::OriginCallback(
                [own, lead](const dds::OwnShipState& msg, const dds::SampleOrigin& origin) {
                  const ais::OwnShipState plain = dds::to_plain(msg);
                  const std::uint32_t mmsi = plain.position.mmsi;
                  const std::vector<Inbox*>* as_own = own->named(mmsi);
                  const std::vector<Inbox*>* as_leader = lead ? lead->named(mmsi) : nullptr;
                  if (as_own == nullptr && as_leader == nullptr) {
                    // Nobody's: every pair reading here counts it (unexpected MMSI / traffic).
                    as_own = &own->all;
                    as_leader = lead ? &lead->all : nullptr;
                  }
                  if (as_own) {
                    for (Inbox* inbox : *as_own) take_own_state(*inbox, plain, origin);
                  }
                  if (as_leader) {
                    for (Inbox* inbox : *as_leader) {
                      take_leader(*inbox, kOwnStateTopic, plain.position, origin);
                    }
                  }
                }));
        if (lead) {
          for (Inbox* inbox : lead->all) inbox->report_stats.store(&own_in[k]->stats());
        }
      }
      for (PairRun& p : pairs) {
        p.own_stats = &own_in.at(key(p.spec.vessel_mmsi))->stats();
        if (p.spec.leader_source == follower::LeaderSource::kVessel) {
          const std::string k = key(p.spec.leader_mmsi);
          p.leader_stats = &own_in.at(k)->stats();
          // The reader's events are this leader's alone when it carries that one ship only
          // (secured: its partition; the leader may also be another pair's own vessel there).
          const Route& lead = *leader_state_routes.at(k);
          const Route& own = *own_routes.at(k);
          p.leader_events_own =
              lead.by_mmsi.size() == 1 &&
              (own.by_mmsi.empty() ||
               (own.by_mmsi.size() == 1 && own.by_mmsi.begin()->first == p.spec.leader_mmsi));
        }
      }
      for (const auto& [k, route] : setpoint_routes) {
        const Route* r = route.get();
        setpoint_in.push_back(std::make_unique<SetpointReader>(
            *participant, kSetpointTopic, "station_setpoint_reader", partition_of(k),
            SetpointReader::OriginCallback(
                [r](const dds::StationSetpoint& msg, const dds::SampleOrigin& origin) {
                  const ais::StationSetpoint plain = dds::to_plain(msg);
                  for (Inbox* inbox : r->to(plain.vessel_mmsi))
                    take_setpoint(*inbox, plain, origin);
                })));
        // A second follower for an own vessel: two controllers would fight over one ship. Its
        // CoordinationStatus gives it away; reported once per instance (the vessel refuses its
        // commands while ours are fresh).
        status_in.push_back(std::make_unique<StatusReader>(
            *participant, kStatusTopic, "coordination_status_reader", partition_of(k),
            StatusReader::Callback([r, follower_id](const dds::CoordinationStatus& msg) {
              if (msg.follower_id() == follower_id) return;
              const std::vector<Inbox*>* for_vessel = r->named(msg.vessel_mmsi());
              if (for_vessel == nullptr) return;
              for (Inbox* inbox : *for_vessel) {
                std::lock_guard<std::mutex> lock(inbox->mutex);
                auto& seen = inbox->other_followers;
                if (std::find(seen.begin(), seen.end(), msg.follower_id()) != seen.end()) continue;
                seen.push_back(msg.follower_id());
                spdlog::error(
                    "{}second follower for vessel_mmsi={} other_follower_id={} "
                    "own_follower_id={} (two controllers for one ship; stop one)",
                    inbox->tag, msg.vessel_mmsi(), msg.follower_id(), follower_id);
              }
            })));
      }
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }
    if (multi) {
      std::size_t shared = 0;
      for (const PairRun& p : pairs) shared += p.leader_events_own ? 0 : 1;
      spdlog::info(
          "endpoints pairs={} command_writers={} position_readers={} own_state_readers={} "
          "setpoint_readers={} pairs_on_shared_leader_readers={}{}",
          pairs.size(), command_out.size(), position_in.size(), own_in.size(), setpoint_in.size(),
          shared,
          shared > 0 ? " (their modes go by the report age only: a shared reader's deadline and "
                       "liveliness events are every leader's)"
                     : "");
    }

    // Default epoch: now, once DDS is up, so step 0 is not already late.
    const std::int64_t epoch_unix_ns = service::fleet_epoch_unix_ns(fleet);
    spdlog::info("clock epoch_unix_ns={} time_scale={}", epoch_unix_ns, fleet.time_scale);
    dds::ScaledClock clock(fleet.time_scale, service::unix_ns_time_point(epoch_unix_ns));
    // The listeners check stamps against it from now on, and stop before it goes.
    struct ClockInInboxes {
      std::vector<PairRun>& pairs;
      ClockInInboxes(std::vector<PairRun>& p, const dds::ScaledClock& c) : pairs(p) {
        for (PairRun& pr : pairs) {
          std::lock_guard<std::mutex> lock(pr.inbox->mutex);
          pr.inbox->clock = &c;
        }
      }
      ~ClockInInboxes() {
        for (PairRun& pr : pairs) {
          std::lock_guard<std::mutex> lock(pr.inbox->mutex);
          pr.inbox->clock = nullptr;
        }
      }
      ClockInInboxes(const ClockInInboxes&) = delete;
      ClockInInboxes& operator=(const ClockInInboxes&) = delete;
    } clock_in_inboxes(pairs, clock);
    // Wakes the clock's sleeps once a signal came (stop() is not async-signal-safe, so the
    // handler only counts and this thread acts). Stops and joins when the block ends.
    std::jthread watcher = service::stop_clock_on_signal(clock);

    // A late start on a shared epoch joins each pair's control grid where it is now.
    const std::int64_t now0 = clock.now_ns();
    for (PairRun& p : pairs) {
      const std::int64_t period_ns = p.config.period_ns;
      p.k = now0 > 0 ? (now0 + period_ns - 1) / period_ns : 0;
      p.next_status_ns = p.k * period_ns;
      p.next_log_ns = p.k * period_ns + kLogPeriodNs;
      if (now0 > follower::kJoinLateAfterNs) {
        p.coordinator->join_running_fleet();
        spdlog::warn(
            "{}joined a running fleet t_s={:.3f}: rejoining from the measured state (estimator "
            "started on it, station approached by dynamic synchronization), thrust blended in "
            "over rejoin_ramp_s={}",
            p.tag(), static_cast<double>(now0) * 1e-9, p.config.modes.rejoin_ramp_s);
      }
    }

    // A pair stops on an error of its own: a single-pair follower exits (code 2, as always);
    // with --pairs the pair goes quiet (its vessel times out to zero thrust) and the others go
    // on. Returns whether the whole loop stops.
    const auto fail_pair = [&](PairRun& p, std::string reason, std::string detail) {
      if (!multi) {
        code = kSchemeFailed;
        stop_reason = std::move(reason);
        return true;
      }
      spdlog::error(
          "{}pair failed reason={} vessel_mmsi={} detail=\"{}\" (no more commands from this pair: "
          "its vessel times out to zero thrust; the other pairs go on)",
          p.tag(), reason, p.spec.vessel_mmsi, detail);
      audit->write(service::AuditRecord{.event = "pair_failed",
                                        .topic = {},
                                        .mmsi = p.spec.vessel_mmsi,
                                        .sequence_number = 0,
                                        .source_time_ns = 0,
                                        .reason = reason,
                                        .origin = {},
                                        .detail = detail,
                                        .pair = p.spec.name});
      p.failed = follower::StepFailure{std::move(reason), std::move(detail)};
      return false;
    };

    // One control step of one pair at t_ns; `tick_start` bounds the wait for due reports of
    // every pair stepping at this instant to one grace in all.
    const auto step_pair = [&](PairRun& p, std::int64_t t_ns,
                               std::chrono::steady_clock::time_point tick_start) -> bool {
      follower::Coordinator& coordinator = *p.coordinator;
      Inbox& inbox = *p.inbox;
      const std::int64_t period_ns = p.config.period_ns;
      const double t_s = static_cast<double>(t_ns) * 1e-9;
      const std::int64_t now_unix_ns = epoch_unix_ns + t_ns;
      const auto grace_wall = std::chrono::nanoseconds(std::min<std::int64_t>(
          std::llround(options.report_grace_ms * 1e6),
          std::llround(0.5 * static_cast<double>(period_ns) / fleet.time_scale)));
      if (!p.failed) {
        // ---- take what arrived ---------------------------------------------------------------
        follower::StepInputs inputs;
        {
          std::unique_lock<std::mutex> lock(inbox.mutex);
          if (inbox.listener_failure) {
            const std::string detail = *inbox.listener_failure;
            lock.unlock();
            if (fail_pair(p, "listener_exception", detail)) return true;
          }
        }
        if (!p.failed) {
          std::unique_lock<std::mutex> lock(inbox.mutex);
          // A report due at this step's time (the leader publishes on the same scenario grid)
          // may be microseconds away: wait for it, briefly, rather than a whole control period.
          // "Due" is judged from the newest report, not from whether one is still unused: a
          // report that once arrived just after its step must not make every later step skip
          // its wait and run one report behind.
          const double report_rate_hz = coordinator.report_rate_hz();
          if (grace_wall.count() > 0 && coordinator.newest_leader() && report_rate_hz > 0.0) {
            const std::int64_t due_unix_ns =
                coordinator.newest_leader()->source_time_ns + std::llround(1e9 / report_rate_hz);
            if (due_unix_ns <= now_unix_ns + period_ns / 2 &&
                due_unix_ns > now_unix_ns - period_ns / 2) {
              ++p.report_waits;
              const std::int64_t arrived_from_ns = due_unix_ns - period_ns / 2;
              const auto arrived = [&inbox, arrived_from_ns] {
                return inbox.newest_leader_ns.load(std::memory_order_acquire) >= arrived_from_ns;
              };
              // Poll first (the report is normally tens of microseconds away and a condition
              // variable hand-off costs as much again), then sleep on the rest of the grace.
              const auto spin_for = std::min<std::chrono::nanoseconds>(grace_wall, kGraceSpin);
              lock.unlock();
              while (!arrived() && std::chrono::steady_clock::now() - tick_start < spin_for) {
                std::this_thread::yield();
              }
              lock.lock();
              inbox.leader_arrived.wait_until(lock, tick_start + grace_wall, arrived);
            }
          }
          // The leader link's QoS events since the newest report (ModeMachine: at least
          // COASTING while they last). Deadline and liveliness lease are wall time.
          follower::LinkEvents link_events;
          if (p.leader_events_own) {
            const dds::LinkStats& report_stats = *p.leader_stats;
            link_events.deadline_missed =
                report_stats.deadline_missed.load() > inbox.deadline_missed_at_report;
            link_events.liveliness_lost =
                report_stats.alive_writers.load() == 0 &&
                report_stats.liveliness_changes.load() > inbox.liveliness_changes_at_report;
          }
          link_events.report_interval_s = report_rate_hz > 0.0 ? 1.0 / report_rate_hz : 0.0;
          inputs = coordinator.take_inputs(p.k, now_unix_ns, link_events);
        }
        if (!p.failed) {
          if (inputs.own) p.last_own = inputs.own;
          // ---- step, modes, command (follower::Coordinator) ----------------------------------
          std::optional<follower::StepOutput> out;
          try {
            out = coordinator.step(std::move(inputs));
          } catch (const std::exception& e) {
            if (fail_pair(p, "step_exception", e.what())) return true;
          }
          if (out) {
            log_step(p.tag(), *out, p.config.modes);
            if (audit->enabled()) audit_step(*audit, *out, p.spec.name);
            if (out->failure) {
              if (fail_pair(p, out->failure->reason, out->failure->detail)) return true;
            } else if (out->command) {
              if (p.command_out->write(dds::to_dds(*out->command))) {
                ++p.commands_sent;
                p.write_burst = false;
                if (audit->enabled()) audit->write(command_record(*out->command, p.spec.name));
              } else {
                ++p.write_failed;
                if (!p.write_burst) {
                  spdlog::warn("{}write failed topic={} t_s={} sequence_number={}", p.tag(),
                               kCommandTopic, t_s, p.k);
                }
                p.write_burst = true;
              }
            }
          }
        }
      }

      // ---- status ------------------------------------------------------------------------------
      if (t_ns >= p.next_status_ns) {
        p.next_status_ns += p.status_period_ns;
        ais::CoordinationStatus status;
        {
          std::lock_guard<std::mutex> lock(inbox.mutex);
          follower::StatusInput in = coordinator.status_input();
          in.sequence_number = p.status_seq++;
          in.source_time_ns = now_unix_ns;
          in.commands_sent = p.commands_sent;
          status = follower::make_status(in);
        }
        // The QoS events of the endpoints (Fast DDS listener counts, wall-time periods).
        status.reports_deadline_missed = p.leader_stats->deadline_missed.load();
        status.reports_dds_lost = p.leader_stats->samples_lost.load();
        status.leader_alive = p.leader_stats->alive_writers.load() > 0;
        status.own_states_deadline_missed = p.own_stats->deadline_missed.load();
        status.commands_deadline_missed = p.command_out->stats().deadline_missed.load();
        status.nearest_follower_mmsi = p.nearest.vessel_mmsi;
        status.nearest_follower_distance_m = p.nearest.distance_m;
        status.separation_alarm = p.separation_alarm;
        status.pair_failed = p.failed.has_value();
        if (p.status_out->write(dds::to_dds(status))) {
          ++p.status_sent;
        } else {
          ++p.write_failed;
        }
        if (t_ns >= p.next_log_ns) {
          p.next_log_ns += kLogPeriodNs;
          const follower::StationControl& station = coordinator.station();
          spdlog::info(
              "{}status t_s={:.1f} mode={} commands_sent={} write_failed={} readers_matched={} "
              "along_error_m={:.4f} across_error_m={:.4f} heading_error_rad={:.4f} "
              "report_age_s={:.3f} report_rate_hz={:.2f} reports_received={} "
              "reports_rejected={} reports_lost={} reports_deadline_missed={} "
              "reports_dds_lost={} leader_alive={} own_states_deadline_missed={} "
              "commands_deadline_missed={} setpoints_applied={} setpoints_refused={} scheme={} "
              "broken_away={} reference_distance_m={}{}",
              p.tag(), t_s, static_cast<int>(status.mode), p.commands_sent, p.write_failed,
              p.command_out->stats().matched.load(), status.along_error_m, status.across_error_m,
              status.heading_error_rad, status.report_age_s, status.report_rate_hz,
              status.reports_received, status.reports_rejected, status.reports_lost,
              status.reports_deadline_missed, status.reports_dds_lost, status.leader_alive,
              status.own_states_deadline_missed, status.commands_deadline_missed,
              coordinator.setpoints_applied(), coordinator.setpoints_refused(),
              follower::scheme_name(station.scheme()),
              follower::break_away_name(station.broken_away()), station.station().distance_m,
              multi ? fmt::format(" nearest_follower_mmsi={} nearest_follower_distance_m={:.2f} "
                                  "separation_alarm={} pair_failed={}",
                                  p.nearest.vessel_mmsi, p.nearest.distance_m, p.separation_alarm,
                                  p.failed.has_value())
                    : std::string());
        }
      }
      return false;
    };

    // The vessels of pairs that share a leader, against min_separation_m, after each instant's
    // steps (their own fixes as the steps took them; a fix older than kSeparationFixAgeNs of
    // scenario time counts as none). Alarms are warned and audited as they start and end.
    std::vector<std::size_t> grouped;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      if (!pairs[i].same_leader.empty()) grouped.push_back(i);
    }
    const auto check_separation = [&](std::int64_t t_ns) {
      std::vector<follower::VesselFix> fixes;
      fixes.reserve(grouped.size());
      for (const std::size_t i : grouped) {
        const PairRun& p = pairs[i];
        follower::VesselFix f;
        f.leader_mmsi = p.spec.leader_mmsi;
        f.vessel_mmsi = p.spec.vessel_mmsi;
        if (p.last_own) {
          f.position_n = p.last_own->eta_n.head<2>();
          f.source_time_ns = p.last_own->source_time_ns;
        }
        fixes.push_back(f);
      }
      const std::vector<follower::Nearest> nearest =
          follower::nearest_of_same_leader(fixes, epoch_unix_ns + t_ns, kSeparationFixAgeNs);
      for (std::size_t g = 0; g < grouped.size(); ++g) {
        PairRun& p = pairs[grouped[g]];
        p.nearest = nearest[g];
        const bool alarm =
            p.nearest.vessel_mmsi != 0 && p.nearest.distance_m < pairs_spec.min_separation_m;
        if (alarm == p.separation_alarm) continue;
        p.separation_alarm = alarm;
        const std::string detail = fmt::format(
            "vessel_mmsi={} nearest_follower_mmsi={} distance_m={:.3f} min_separation_m={} "
            "leader_mmsi={} t_s={:.3f}",
            p.spec.vessel_mmsi, p.nearest.vessel_mmsi, p.nearest.distance_m,
            pairs_spec.min_separation_m, p.spec.leader_mmsi, static_cast<double>(t_ns) * 1e-9);
        if (alarm) {
          spdlog::warn("{}separation alarm alarm=separation_low {}", p.tag(), detail);
        } else {
          spdlog::info("{}separation restored {}", p.tag(), detail);
        }
        audit->write(
            service::AuditRecord{.event = alarm ? "separation_alarm" : "separation_restored",
                                 .topic = {},
                                 .mmsi = p.spec.vessel_mmsi,
                                 .sequence_number = 0,
                                 .source_time_ns = epoch_unix_ns + t_ns,
                                 .reason = {},
                                 .origin = {},
                                 .detail = detail,
                                 .pair = p.spec.name});
      }
    };

    // ---- the control loop: every pair on its own grid, one thread --------------------------
    std::int64_t behind_after_ns = std::numeric_limits<std::int64_t>::max();
    for (const PairRun& p : pairs)
      behind_after_ns = std::min(behind_after_ns, p.config.valid_for_ns);
    std::optional<std::chrono::steady_clock::time_point> last_behind_warn;
    while (true) {
      std::int64_t t_ns = std::numeric_limits<std::int64_t>::max();
      for (const PairRun& p : pairs) t_ns = std::min(t_ns, p.k * p.config.period_ns);
      if (t_ns > end_ns) break;
      if (service::signal_count() > 0 || !clock.sleep_until_scenario(t_ns)) {
        stop_reason = "signal";
        break;
      }
      last_t_s = static_cast<double>(t_ns) * 1e-9;
      const auto tick_start = std::chrono::steady_clock::now();
      // Behind: this instant's commands are expired before they are written (the steps of
      // every pair take longer than the period, or the machine stalled). The loop still runs
      // every step (the schemes integrate on the fixed period) and says so, at most every 10 s.
      if (const std::int64_t lag_ns = clock.now_ns() - t_ns; lag_ns > behind_after_ns) {
        ++late_instants;
        max_lag_ns = std::max(max_lag_ns, lag_ns);
        if (!last_behind_warn || tick_start - *last_behind_warn > std::chrono::seconds(10)) {
          spdlog::warn(
              "control loop behind t_s={:.3f} lag_s={:.3f} late_instants={} pairs={} (the "
              "commands expire before they are sent: too many pairs for this machine, or a "
              "stall; docs/scale.md)",
              last_t_s, static_cast<double>(lag_ns) * 1e-9, late_instants, pairs.size());
          last_behind_warn = tick_start;
        }
      }
      bool stop = false;
      for (PairRun& p : pairs) {
        if (p.k * p.config.period_ns != t_ns) continue;
        stop = step_pair(p, t_ns, tick_start);
        ++p.k;
        if (stop) break;
      }
      if (stop) break;
      if (!grouped.empty()) check_separation(t_ns);
    }
  }
  // The readers are gone: nothing touches the inboxes any more.
  std::size_t failed = 0;
  for (const PairRun& p : pairs) {
    const follower::Coordinator& c = *p.coordinator;
    if (p.failed) ++failed;
    spdlog::info(
        "{}stopped reason={} t_s={:.3f} steps={} commands_sent={} status_sent={} write_failed={} "
        "{} {} setpoints_accepted={} setpoints_invalid={} setpoints_other_vessel={} "
        "setpoints_applied={} setpoints_refused={} report_waits={} other_followers={} "
        "signals={}{}",
        p.tag(), p.failed ? p.failed->reason : stop_reason, last_t_s, c.steps(), p.commands_sent,
        p.status_sent, p.write_failed, counts_kv("reports", c.gate().leader_counts()),
        counts_kv("own_states", c.gate().own_counts()), c.setpoint_gate().counts().accepted,
        c.setpoint_gate().counts().of(follower::Reject::kInvalid),
        c.setpoint_gate().counts().of(follower::Reject::kOtherVessel), c.setpoints_applied(),
        c.setpoints_refused(), p.report_waits, p.inbox->other_followers.size(),
        service::signal_count(), multi ? fmt::format(" pair_failed={}", p.failed.has_value()) : "");
  }
  if (late_instants > 0) {
    spdlog::warn("control loop was behind late_instants={} max_lag_s={:.3f}", late_instants,
                 static_cast<double>(max_lag_ns) * 1e-9);
  }
  if (multi) {
    spdlog::info("stopped pairs={} failed={} reason={} late_instants={}", pairs.size(), failed,
                 stop_reason, late_instants);
    if (failed > 0 && code == kOk) code = kSchemeFailed;
  }
  spdlog::info("audit log={} lines_written={} lines_failed={}",
               audit->path().empty() ? "none" : audit->path(), audit->written(),
               audit->write_failed());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_follower(argc, argv); }
