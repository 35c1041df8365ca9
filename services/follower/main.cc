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
//   alongside-follower --rerun LOG [--rerun-tolerance-n X] [--rerun-json FILE|-] [the options
//                      of the recorded run]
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

/// What the DDS listener threads share with the control loop, under one mutex: the
/// Coordinator's input side (coordinator.h) and the shell's own state.
struct Inbox {
  std::mutex mutex;
  follower::Coordinator& coordinator;
  bool leader_burst = false, own_burst = false, setpoint_burst = false;
  /// Notified when a leader report is accepted (the control step may be waiting for it).
  std::condition_variable leader_arrived;
  /// The newest accepted leader report's source time, readable without the mutex (the step's
  /// short poll).
  std::atomic<std::int64_t> newest_leader_ns{0};
  /// Other follower instances seen publishing CoordinationStatus for the own vessel.
  std::vector<std::uint32_t> other_followers;
  /// The report reader's listener stats once it exists (the QoS events), and their counts when
  /// the newest leader report was accepted: an event counted since then happened after it.
  std::atomic<const dds::LinkStats*> report_stats{nullptr};
  std::uint64_t deadline_missed_at_report = 0;
  std::uint64_t liveliness_changes_at_report = 0;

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

  Inbox(follower::Coordinator& c, service::AuditLog& a) : coordinator(c), audit(a) {}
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
                                     const dds::SampleOrigin& origin) {
  return service::AuditRecord{.event = "rejected",
                              .topic = topic,
                              .mmsi = mmsi,
                              .sequence_number = seq,
                              .source_time_ns = source_time_ns,
                              .reason = std::string(follower::reject_name(*verdict.reason)),
                              .origin = origin.writer_guid,
                              .detail = verdict.detail};
}

/// A leader report off the track the leader's bounds allow: a spoofed position is the likely
/// cause (issue 9). Warned at once, then at most once per kSpoofWarnPeriod with the count since;
/// under the inbox mutex.
void warn_possible_spoof(Inbox& inbox, const ais::PositionReport& report, const std::string& detail,
                         const dds::SampleOrigin& origin) {
  ++inbox.spoofs_unwarned;
  const auto now = std::chrono::steady_clock::now();
  if (inbox.last_spoof_warn && now - *inbox.last_spoof_warn < kSpoofWarnPeriod) return;
  spdlog::warn(
      "possible spoof: leader report rejected as outlier alarm=possible_spoof topic={} mmsi={} "
      "sequence_number={} source_time_ns={} origin={} outliers={} detail=\"{}\" (the follower "
      "does not steer by it)",
      kPositionTopic, report.mmsi, report.sequence_number, report.source_time_ns,
      origin.writer_guid, inbox.spoofs_unwarned, detail);
  inbox.last_spoof_warn = now;
  inbox.spoofs_unwarned = 0;
}

/// Logs a rejection once per burst (a run of rejections on one stream); unexpected MMSIs and
/// own-vessel reports are not bursts of bad data and are logged at their first sample only.
template <typename V>
void log_reject(const char* topic, const V& verdict, std::uint32_t mmsi, std::uint64_t seq,
                bool& burst, const follower::StreamCounts& counts, const std::string& origin) {
  const follower::Reject r = *verdict.reason;
  if (r == follower::Reject::kOwnVessel || r == follower::Reject::kOtherVessel ||
      r == follower::Reject::kTraffic) {
    return;
  }
  if (r == follower::Reject::kUnexpectedMmsi) {
    if (counts.of(r) == 1) {
      spdlog::warn(
          "sample from unexpected mmsi topic={} mmsi={} origin={} detail=\"{}\" (counted, "
          "dropped)",
          topic, mmsi, origin, verdict.detail);
    }
    return;
  }
  if (!burst) {
    spdlog::warn(
        "sample dropped topic={} reason={} mmsi={} sequence_number={} origin={} detail=\"{}\"",
        topic, follower::reject_name(r), mmsi, seq, origin, verdict.detail);
  }
  burst = true;
}

/// Logs what a control step did (setpoints, waiting, notes, modes, break-away, rejoin), in the
/// order the loop did it.
void log_step(const follower::StepOutput& out, const follower::Coordinator& coordinator,
              const follower::ModeConfig& modes) {
  const double t_s = out.t_s;
  for (const follower::SetpointOutcome& s : out.setpoints) {
    if (s.outcome.applied) {
      spdlog::info(
          "setpoint applied sequence_number={} action={} t_s={:.3f} mode={} broken_away={} "
          "detail=\"{}\"",
          s.setpoint.sequence_number, follower::action_name(s.setpoint.action), t_s,
          follower::mode_name(s.mode), follower::break_away_name(s.broken_away), s.outcome.detail);
    } else {
      spdlog::warn("setpoint refused sequence_number={} action={} t_s={:.3f} mode={} reason=\"{}\"",
                   s.setpoint.sequence_number, follower::action_name(s.setpoint.action), t_s,
                   follower::mode_name(s.mode), s.outcome.detail);
    }
  }
  if (out.waiting_change) {
    if (*out.waiting_change == follower::Waiting::kNone) {
      spdlog::info("coordinating t_s={:.3f} (inputs complete)", t_s);
    } else {
      spdlog::info("waiting for={} t_s={:.3f} (no commands)",
                   follower::waiting_name(*out.waiting_change), t_s);
    }
  }
  for (const std::string& note : out.notes) spdlog::info("{}", note);
  if (out.failure) {
    if (out.failure->reason == "non_finite") {
      spdlog::error("scheme output non-finite t_s={}", t_s);
    } else {
      spdlog::error("scheme step failed t_s={} error=\"{}\"", t_s, out.failure->detail);
    }
    return;
  }
  if (const std::optional<follower::ModeChange>& change = out.mode_change) {
    const bool to_safe = change->to == ais::CoordinationMode::kSafe;
    const auto log_level = to_safe ? spdlog::level::warn : spdlog::level::info;
    spdlog::log(log_level, "mode from={} to={} t_s={:.3f} reason=\"{}\"{}",
                follower::mode_name(change->from), follower::mode_name(change->to), t_s,
                change->reason,
                to_safe ? fmt::format(" alarm=leader_reports_stale policy={}",
                                      follower::safe_policy_name(modes.safe_policy))
                        : std::string());
    if (const std::optional<follower::SafeBreakAway>& b = out.safe_break_away) {
      if (b->outcome) {
        if (b->outcome->applied) {
          spdlog::warn("break away t_s={:.3f} distance_m={} detail=\"{}\"", t_s, b->distance_m,
                       b->outcome->detail);
        } else {
          spdlog::error("break away refused t_s={:.3f} reason=\"{}\"", t_s, b->outcome->detail);
        }
      } else {
        spdlog::warn("break away t_s={:.3f}: already broken away ({}) distance_m={}", t_s,
                     follower::break_away_name(b->broken_away), b->distance_m);
      }
    }
    if (const std::optional<follower::CommandOutcome>& rejoin = out.rejoin) {
      if (rejoin->applied) {
        spdlog::info("rejoin t_s={:.3f} detail=\"{}\"", t_s, rejoin->detail);
      } else {
        spdlog::error("rejoin t_s={:.3f} reason=\"{}\"", t_s, rejoin->detail);
      }
    }
  }
  (void)coordinator;
}

/// The audit records of a control step: every setpoint applied or refused, with its origin.
void audit_step(service::AuditLog& audit, const follower::StepOutput& out) {
  for (const follower::SetpointOutcome& s : out.setpoints) {
    audit.write(service::AuditRecord{
        .event = s.outcome.applied ? "setpoint_applied" : "setpoint_refused",
        .topic = kSetpointTopic,
        .mmsi = s.setpoint.vessel_mmsi,
        .sequence_number = s.setpoint.sequence_number,
        .source_time_ns = s.setpoint.source_time_ns,
        .reason = {},
        .origin = s.origin,
        .detail =
            fmt::format("action={} mode={} broken_away={} t_s={:.3f}: {}",
                        follower::action_name(s.setpoint.action), follower::mode_name(s.mode),
                        follower::break_away_name(s.broken_away), out.t_s, s.outcome.detail)});
  }
}

/// The audit record of a ThrustCommand written to the vessel.
service::AuditRecord command_record(const ais::ThrustCommand& c) {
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
          c.leader_report_time_ns, c.own_state_time_ns)};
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

}  // namespace

int run_follower(int argc, char** argv) {
  CLI::App app{
      "alongside-follower: runs the scenario's coordination scheme at a fixed control rate on "
      "the leader's PositionReports (alongside/position_report) and the own vessel's "
      "OwnShipState (alongside/own_ship_state), takes StationSetpoints "
      "(alongside/station_setpoint), and publishes ThrustCommand (alongside/thrust_command) and "
      "CoordinationStatus (alongside/coordination_status) over Fast DDS; or, with --rerun LOG, "
      "re-runs a recorded voyage offline and compares the thrust."};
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
  if (!rerun_options.log.empty()) return run_rerun(app, options, rerun_options);
  const service::FleetOptions& fleet = options.fleet;
  const char* report_profile = follower::report_profile(options.leader_link);

  // ---- config ------------------------------------------------------------------------------
  const auto follower_id = static_cast<std::uint32_t>(::getpid());
  std::optional<follower::FollowerConfig> config =
      follower::make_follower_config(app, options, follower_id);
  if (!config) return kBadInput;
  // Secure: the leader reader sees only the leader's partition, where only the leader's
  // identity may publish; any other MMSI there is a binding violation (SampleGate).
  config->limits.leader_partition_bound = !fleet.insecure && !fleet.security_dir.empty();
  const sim::SimulationSetup& setup = config->setup;
  const follower::ModeConfig& modes = config->modes;
  const follower::Identity ids = config->ids;
  const double rate_hz = options.rate_opt.value_or(setup.control_rate_hz);
  const double duration_s = fleet.duration_s.value_or(setup.duration_s);
  std::optional<ais::LocalNedFrame> frame;
  std::optional<follower::Coordinator> coordinator;
  try {
    frame.emplace(config->origin);
    coordinator.emplace(*config, *frame);
  } catch (const std::invalid_argument& e) {
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }
  follower::StationControl& station = coordinator->station();

  std::unique_ptr<service::AuditLog> audit;
  try {
    audit = service::AuditLog::open(options.audit_log, "follower", fleet.identity);
  } catch (const std::exception& e) {
    spdlog::error("start failed: --audit-log: {}", e.what());
    return kBadInput;
  }

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  const dds::ParticipantOptions& participant_options = dds_start->options;
  const std::string& profiles_file = dds_start->profiles_file;

  const std::int64_t period_ns = config->period_ns;
  const std::int64_t status_period_ns = std::llround(1e9 / options.status_rate_hz);
  const std::int64_t valid_for_ns = config->valid_for_ns;
  // Wall-clock wait for a due report: the grace, but at most half a control period.
  const auto grace_wall = std::chrono::nanoseconds(std::min<std::int64_t>(
      std::llround(options.report_grace_ms * 1e6),
      std::llround(0.5 * static_cast<double>(period_ns) / fleet.time_scale)));
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} time_scale={} "
      "epoch_unix_ns={} rate_hz={} period_ns={} status_rate_hz={} duration_s={} scheme={} "
      "feedback={} leader_mmsi={} vessel_mmsi={} follower_id={} origin_lat_deg={} "
      "origin_lon_deg={} command_valid_ns={} report_grace_wall_ns={} between_samples={} "
      "start_standby={} switch_ramp_s={} switch_config={} leader_link={} report_profile={} "
      "coast_after_s={} safe_after_s={} position_tolerance_m={} max_sample_age_s={} "
      "future_tolerance_s={} leader_partition_bound={} audit_log={} log_level={}",
      options.scenario_arg, setup.scenario_id, joined(options.overrides), fleet.domain,
      profiles_file, fleet.time_scale,
      fleet.epoch_unix_ns ? std::to_string(*fleet.epoch_unix_ns) : "now", rate_hz, period_ns,
      options.status_rate_hz, duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled",
      station.law().scheme(), station.law().feedback(), ids.leader_mmsi, ids.vessel_mmsi,
      follower_id, fleet.origin_lat_deg, fleet.origin_lon_deg, valid_for_ns, grace_wall.count(),
      follower::between_samples_name(config->between), config->station_options.start_standby,
      config->station_options.switch_ramp_s,
      options.switch_config.empty() ? "none" : options.switch_config,
      options.leader_link == follower::LeaderLink::kAis ? "ais" : "fleet", report_profile,
      modes.coast_after_s, modes.safe_after_s, config->limits.position_tolerance_m,
      config->limits.max_age_s, config->limits.future_tolerance_s,
      config->limits.leader_partition_bound, options.audit_log.empty() ? "none" : options.audit_log,
      fleet.log_level);
  if (config->station_options.start_standby) {
    spdlog::info("standby station={} kept_distance_m={} (approach on an operator's APPROACH)",
                 station.station().distance_m, station.kept_station()->distance_m);
  }

  service::install_signal_handlers();

  Inbox inbox(*coordinator, *audit);
  // The samples' stamps are checked from the first one on (a replay of old reports must not
  // pass just because nothing newer came yet): against this clock until the loop's exists.
  // Given an epoch it is the loop's clock; without one the loop's epoch is "now once DDS is
  // up", which the wall clock now approaches from below.
  const dds::ScaledClock provisional_clock(
      fleet.epoch_unix_ns ? fleet.time_scale : 1.0,
      service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
  inbox.clock = &provisional_clock;
  std::uint64_t commands_sent = 0, write_failed = 0, status_sent = 0;
  std::uint64_t report_waits = 0;
  std::string stop_reason = "duration";
  double last_t_s = 0.0;
  int code = kOk;
  {
    // ---- endpoints (torn down by RAII at the end of this block) ------------------------------
    std::optional<dds::Participant> participant;
    std::optional<CommandWriter> command_out;
    std::optional<StatusWriter> status_out;
    std::optional<PositionReader> position_in;
    std::optional<OwnStateReader> own_in;
    std::optional<SetpointReader> setpoint_in;
    std::optional<StatusReader> status_in;
    try {
      participant.emplace(participant_options);
      // Secure: the leader's reports only from the leader's partition (the per-MMSI binding:
      // only an identity authorised for the leader's MMSI may publish there), own state,
      // setpoints and statuses from the vessel's, commands and status into the vessel's.
      const dds::Partitions leader_part =
          participant->partition(dds::ship_partition(ids.leader_mmsi));
      const dds::Partitions vessel_part =
          participant->partition(dds::ship_partition(ids.vessel_mmsi));
      command_out.emplace(*participant, kCommandTopic, "thrust_command_writer", vessel_part);
      status_out.emplace(*participant, kStatusTopic, "coordination_status_writer", vessel_part);
      position_in.emplace(
          *participant, kPositionTopic, report_profile, leader_part,
          PositionReader::OriginCallback([&inbox](const dds::PositionReport& msg,
                                                  const dds::SampleOrigin& origin) {
            const ais::PositionReport plain = dds::to_plain(msg);
            std::optional<service::AuditRecord> record;
            {
              std::lock_guard<std::mutex> lock(inbox.mutex);
              const follower::Verdict<follower::LeaderFix> v =
                  inbox.coordinator.on_report(plain, inbox.now_unix_ns());
              if (v) {
                if (inbox.leader_burst) spdlog::info("{} samples valid again", kPositionTopic);
                inbox.leader_burst = false;
                inbox.newest_leader_ns.store(v.value->source_time_ns, std::memory_order_release);
                if (const dds::LinkStats* st = inbox.report_stats.load()) {
                  inbox.deadline_missed_at_report = st->deadline_missed.load();
                  inbox.liveliness_changes_at_report = st->liveliness_changes.load();
                }
                inbox.leader_arrived.notify_one();
              } else {
                log_reject(kPositionTopic, v, plain.mmsi, plain.sequence_number, inbox.leader_burst,
                           inbox.coordinator.gate().leader_counts(), origin.writer_guid);
                if (*v.reason == follower::Reject::kOutlier) {
                  warn_possible_spoof(inbox, plain, v.detail, origin);
                }
                if (audited(*v.reason)) {
                  record = rejected_record(kPositionTopic, v, plain.mmsi, plain.sequence_number,
                                           plain.source_time_ns, origin);
                }
              }
            }
            if (record) inbox.audit.write(*record);
          }));
      own_in.emplace(*participant, kOwnStateTopic, "own_ship_state_reader", vessel_part,
                     OwnStateReader::OriginCallback([&inbox](const dds::OwnShipState& msg,
                                                             const dds::SampleOrigin& origin) {
                       const ais::OwnShipState plain = dds::to_plain(msg);
                       std::optional<service::AuditRecord> record;
                       {
                         std::lock_guard<std::mutex> lock(inbox.mutex);
                         const follower::Verdict<follower::OwnFix> v =
                             inbox.coordinator.on_own_state(plain, inbox.now_unix_ns());
                         if (v) {
                           if (inbox.own_burst)
                             spdlog::info("{} samples valid again", kOwnStateTopic);
                           inbox.own_burst = false;
                         } else {
                           log_reject(kOwnStateTopic, v, plain.position.mmsi,
                                      plain.position.sequence_number, inbox.own_burst,
                                      inbox.coordinator.gate().own_counts(), origin.writer_guid);
                           if (audited(*v.reason)) {
                             record = rejected_record(kOwnStateTopic, v, plain.position.mmsi,
                                                      plain.position.sequence_number,
                                                      plain.position.source_time_ns, origin);
                           }
                         }
                       }
                       if (record) inbox.audit.write(*record);
                     }));
      setpoint_in.emplace(
          *participant, kSetpointTopic, "station_setpoint_reader", vessel_part,
          SetpointReader::OriginCallback(
              [&inbox](const dds::StationSetpoint& msg, const dds::SampleOrigin& origin) {
                const ais::StationSetpoint plain = dds::to_plain(msg);
                std::optional<service::AuditRecord> record;
                {
                  std::lock_guard<std::mutex> lock(inbox.mutex);
                  const follower::Verdict<control::ReferenceOffset> v =
                      inbox.coordinator.on_setpoint(plain, inbox.now_unix_ns(), origin.writer_guid);
                  if (v) {
                    inbox.setpoint_burst = false;
                  } else {
                    log_reject(kSetpointTopic, v, plain.vessel_mmsi, plain.sequence_number,
                               inbox.setpoint_burst, inbox.coordinator.setpoint_gate().counts(),
                               origin.writer_guid);
                    if (audited(*v.reason)) {
                      record = rejected_record(kSetpointTopic, v, plain.vessel_mmsi,
                                               plain.sequence_number, plain.source_time_ns, origin);
                    }
                  }
                }
                if (record) inbox.audit.write(*record);
              }));
      // A second follower for the own vessel: two controllers would fight over one ship. Its
      // CoordinationStatus gives it away; reported once per instance (the vessel refuses its
      // commands while ours are fresh).
      status_in.emplace(
          *participant, kStatusTopic, "coordination_status_reader", vessel_part,
          StatusReader::Callback([&inbox, &ids, follower_id](const dds::CoordinationStatus& msg) {
            if (msg.vessel_mmsi() != ids.vessel_mmsi || msg.follower_id() == follower_id) return;
            std::lock_guard<std::mutex> lock(inbox.mutex);
            auto& seen = inbox.other_followers;
            if (std::find(seen.begin(), seen.end(), msg.follower_id()) != seen.end()) return;
            seen.push_back(msg.follower_id());
            spdlog::error(
                "second follower for vessel_mmsi={} other_follower_id={} own_follower_id={} "
                "(two controllers for one ship; stop one)",
                ids.vessel_mmsi, msg.follower_id(), follower_id);
          }));
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }
    inbox.report_stats.store(&position_in->stats());

    // Default epoch: now, once DDS is up, so step 0 is not already late.
    const std::int64_t epoch_unix_ns = service::fleet_epoch_unix_ns(fleet);
    spdlog::info("clock epoch_unix_ns={} time_scale={}", epoch_unix_ns, fleet.time_scale);
    dds::ScaledClock clock(fleet.time_scale, service::unix_ns_time_point(epoch_unix_ns));
    // The listeners check stamps against it from now on, and stop before it goes.
    struct ClockInInbox {
      Inbox& inbox;
      ClockInInbox(Inbox& i, const dds::ScaledClock& c) : inbox(i) {
        std::lock_guard<std::mutex> lock(inbox.mutex);
        inbox.clock = &c;
      }
      ~ClockInInbox() {
        std::lock_guard<std::mutex> lock(inbox.mutex);
        inbox.clock = nullptr;
      }
      ClockInInbox(const ClockInInbox&) = delete;
      ClockInInbox& operator=(const ClockInInbox&) = delete;
    } clock_in_inbox(inbox, clock);
    // Wakes the clock's sleeps once a signal came (stop() is not async-signal-safe, so the
    // handler only counts and this thread acts). Stops and joins when the block ends.
    std::jthread watcher = service::stop_clock_on_signal(clock);

    bool write_burst = false;
    std::uint64_t status_seq = 0;
    // A late start on a shared epoch joins the control grid where it is now.
    const std::int64_t now0 = clock.now_ns();
    const std::int64_t k0 = now0 > 0 ? (now0 + period_ns - 1) / period_ns : 0;
    if (now0 > follower::kJoinLateAfterNs) {
      coordinator->join_running_fleet();
      spdlog::warn(
          "joined a running fleet t_s={:.3f}: rejoining from the measured state (estimator "
          "started on it, station approached by dynamic synchronization), thrust blended in "
          "over rejoin_ramp_s={}",
          static_cast<double>(now0) * 1e-9, modes.rejoin_ramp_s);
    }
    std::int64_t next_status_ns = k0 * period_ns;
    std::int64_t next_log_ns = k0 * period_ns + kLogPeriodNs;
    for (std::int64_t k = k0;; ++k) {
      const std::int64_t t_ns = k * period_ns;
      if (t_ns > end_ns) break;
      if (service::signal_count() > 0 || !clock.sleep_until_scenario(t_ns)) {
        stop_reason = "signal";
        break;
      }
      const double t_s = static_cast<double>(t_ns) * 1e-9;
      last_t_s = t_s;
      const std::int64_t now_unix_ns = epoch_unix_ns + t_ns;

      // ---- take what arrived -----------------------------------------------------------------
      follower::StepInputs inputs;
      {
        std::unique_lock<std::mutex> lock(inbox.mutex);
        // A report due at this step's time (the leader publishes on the same scenario grid)
        // may be microseconds away: wait for it, briefly, rather than a whole control period.
        // "Due" is judged from the newest report, not from whether one is still unused: a
        // report that once arrived just after its step must not make every later step skip
        // its wait and run one report behind.
        const double report_rate_hz = coordinator->report_rate_hz();
        if (grace_wall.count() > 0 && coordinator->newest_leader() && report_rate_hz > 0.0) {
          const std::int64_t due_unix_ns =
              coordinator->newest_leader()->source_time_ns + std::llround(1e9 / report_rate_hz);
          if (due_unix_ns <= now_unix_ns + period_ns / 2 &&
              due_unix_ns > now_unix_ns - period_ns / 2) {
            ++report_waits;
            const std::int64_t arrived_from_ns = due_unix_ns - period_ns / 2;
            const auto arrived = [&inbox, arrived_from_ns] {
              return inbox.newest_leader_ns.load(std::memory_order_acquire) >= arrived_from_ns;
            };
            // Poll first (the report is normally tens of microseconds away and a condition
            // variable hand-off costs as much again), then sleep on the rest of the grace.
            const auto start = std::chrono::steady_clock::now();
            const auto spin_for = std::min<std::chrono::nanoseconds>(grace_wall, kGraceSpin);
            lock.unlock();
            while (!arrived() && std::chrono::steady_clock::now() - start < spin_for) {
              std::this_thread::yield();
            }
            lock.lock();
            inbox.leader_arrived.wait_until(lock, start + grace_wall, arrived);
          }
        }
        // The report link's QoS events since the newest report (ModeMachine: at least
        // COASTING while they last). Deadline and liveliness lease are wall time.
        follower::LinkEvents link_events;
        const dds::LinkStats& report_stats = position_in->stats();
        link_events.deadline_missed =
            report_stats.deadline_missed.load() > inbox.deadline_missed_at_report;
        link_events.liveliness_lost =
            report_stats.alive_writers.load() == 0 &&
            report_stats.liveliness_changes.load() > inbox.liveliness_changes_at_report;
        link_events.report_interval_s = report_rate_hz > 0.0 ? 1.0 / report_rate_hz : 0.0;
        inputs = coordinator->take_inputs(k, now_unix_ns, link_events);
      }

      // ---- step, modes, command (follower::Coordinator) --------------------------------------
      const follower::StepOutput out = coordinator->step(std::move(inputs));
      log_step(out, *coordinator, modes);
      if (audit->enabled()) audit_step(*audit, out);
      if (out.failure) {
        code = kSchemeFailed;
        stop_reason = out.failure->reason;
        break;
      }
      if (out.command) {
        if (command_out->write(dds::to_dds(*out.command))) {
          ++commands_sent;
          write_burst = false;
          if (audit->enabled()) audit->write(command_record(*out.command));
        } else {
          ++write_failed;
          if (!write_burst) {
            spdlog::warn("write failed topic={} t_s={} sequence_number={}", kCommandTopic, t_s, k);
          }
          write_burst = true;
        }
      }
      const ais::CoordinationMode mode = coordinator->mode();

      // ---- status ----------------------------------------------------------------------------
      if (t_ns >= next_status_ns) {
        next_status_ns += status_period_ns;
        ais::CoordinationStatus status;
        {
          std::lock_guard<std::mutex> lock(inbox.mutex);
          follower::StatusInput in = coordinator->status_input();
          in.sequence_number = status_seq++;
          in.source_time_ns = now_unix_ns;
          in.commands_sent = commands_sent;
          status = follower::make_status(in);
        }
        // The QoS events of the endpoints (Fast DDS listener counts, wall-time periods).
        status.reports_deadline_missed = position_in->stats().deadline_missed.load();
        status.reports_dds_lost = position_in->stats().samples_lost.load();
        status.leader_alive = position_in->stats().alive_writers.load() > 0;
        status.own_states_deadline_missed = own_in->stats().deadline_missed.load();
        status.commands_deadline_missed = command_out->stats().deadline_missed.load();
        if (status_out->write(dds::to_dds(status))) {
          ++status_sent;
        } else {
          ++write_failed;
        }
        if (t_ns >= next_log_ns) {
          next_log_ns += kLogPeriodNs;
          spdlog::info(
              "status t_s={:.1f} mode={} commands_sent={} write_failed={} readers_matched={} "
              "along_error_m={:.4f} across_error_m={:.4f} heading_error_rad={:.4f} "
              "report_age_s={:.3f} report_rate_hz={:.2f} reports_received={} "
              "reports_rejected={} reports_lost={} reports_deadline_missed={} "
              "reports_dds_lost={} leader_alive={} own_states_deadline_missed={} "
              "commands_deadline_missed={} setpoints_applied={} setpoints_refused={} scheme={} "
              "broken_away={} reference_distance_m={}",
              t_s, static_cast<int>(mode), commands_sent, write_failed,
              command_out->stats().matched.load(), status.along_error_m, status.across_error_m,
              status.heading_error_rad, status.report_age_s, status.report_rate_hz,
              status.reports_received, status.reports_rejected, status.reports_lost,
              status.reports_deadline_missed, status.reports_dds_lost, status.leader_alive,
              status.own_states_deadline_missed, status.commands_deadline_missed,
              coordinator->setpoints_applied(), coordinator->setpoints_refused(),
              follower::scheme_name(station.scheme()),
              follower::break_away_name(station.broken_away()), station.station().distance_m);
        }
      }
    }
  }
  // The readers are gone: nothing touches the inbox any more.
  const follower::Coordinator& c = *coordinator;
  spdlog::info(
      "stopped reason={} t_s={:.3f} steps={} commands_sent={} status_sent={} write_failed={} "
      "{} {} setpoints_accepted={} setpoints_invalid={} setpoints_other_vessel={} "
      "setpoints_applied={} setpoints_refused={} report_waits={} other_followers={} signals={}",
      stop_reason, last_t_s, c.steps(), commands_sent, status_sent, write_failed,
      counts_kv("reports", c.gate().leader_counts()),
      counts_kv("own_states", c.gate().own_counts()), c.setpoint_gate().counts().accepted,
      c.setpoint_gate().counts().of(follower::Reject::kInvalid),
      c.setpoint_gate().counts().of(follower::Reject::kOtherVessel), c.setpoints_applied(),
      c.setpoints_refused(), report_waits, inbox.other_followers.size(), service::signal_count());
  spdlog::info("audit log={} lines_written={} lines_failed={}",
               audit->path().empty() ? "none" : audit->path(), audit->written(),
               audit->write_failed());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_follower(argc, argv); }
