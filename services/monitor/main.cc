// alongside-monitor: watches the whole fleet. Subscribes to all six topics over Fast DDS and
// turns what it hears into a machine-readable JSON Lines status stream (--status-out), a live
// terminal summary (--display) and the fleet console in the browser (an HTTP server, --http;
// docs/console.md), whose operator commands it publishes as StationSetpoints:
//
//   in  alongside/position_report      PositionReport (leader, vessel, traffic),
//                                      fleet_position_report_reader
//   in  alongside/static_voyage_data   StaticVoyageData (names, dimensions),
//                                      static_voyage_data_reader
//   in  alongside/own_ship_state       OwnShipState of the vessel, own_ship_state_reader
//   in  alongside/thrust_command       ThrustCommand for the vessel, thrust_command_reader
//   in  alongside/coordination_status  CoordinationStatus for the vessel,
//                                      coordination_status_reader
//   in  alongside/station_setpoint     StationSetpoint for the vessel, station_setpoint_reader
//   out alongside/station_setpoint     the operator's StationSetpoints (only with a token and,
//                                      secured, the operator role), station_setpoint_writer
//
//   alongside-monitor [--config SCENARIO] [--set path=value ...] [--domain N] [--profiles FILE]
//                     [--time-scale X] [--epoch-unix-ns NS] [--duration-s S]
//                     [--origin-lat-deg D] [--origin-lon-deg D] [--log-level L]
//                     [--fault-profile FILE] [--leader-mmsi N] [--vessel-mmsi N]
//                     [--status-out PATH|-] [--status-period-s S] [--steady-from-s S]
//                     [--display auto|on|off] [--stale-after-s S] [--min-separation-m M]
//                     [--cpa-min-m M] [--tcpa-max-s S] [--saturation-alarm-s S]
//                     [--alarm-hold-s S] [--max-vessels N] [--vessel-timeout-s S]
//                     [--http on|off] [--http-bind HOST] [--http-port N] [--http-url-file PATH]
//                     [--web-root DIR] [--web-period-s S] [--max-consoles N]
//                     [--http-write-timeout-s S] [--operator-token-file PATH]
//                     [--security-dir DIR] [--identity NAME] [--insecure] [--audit-log PATH]
//
// Console server (services/monitor/web_server.h): static files from --web-root, GET /api/hello,
// /api/state, /api/fleet, the SSE stream /api/events (state every --web-period-s wall seconds,
// fleet every wall second), POST /api/command and /api/alarms/ack. Bound to --http-bind
// (default 127.0.0.1; anything else is logged as a warning at start). The main loop only hands
// JSON strings to the server; a console that stops reading never holds it up. Operator token:
// --operator-token-file, else the environment variable ALONGSIDE_OPERATOR_TOKEN (trimmed, at
// least 16 printable characters); without one the console is read-only (403 for commands and
// acknowledgements) and no StationSetpoint writer is created. An accepted command
// (services/monitor/operator_command.h) is written with --vessel-mmsi / --leader-mmsi, the next
// sequence number (1, 2, ... per run) and the scenario clock's time; 202 only once written (500
// if the write failed); every command is logged (info) with the client's address and action.
//
// Security (issue 9): hello carries `security` {mode "secured" | "insecure", identity, role,
// subject, not_after, warning (insecure)} and `read_only_reason`; the page shows an insecure
// participant as a red banner that cannot be dismissed, a secured one as "secured · identity
// (role)"; the terminal display's first line says the same. Secured, operator commands need
// the DDS role "operator" (only its permissions allow publishing StationSetpoint): with any
// other role (observer, recorder, ...) no StationSetpoint writer is made, the token is ignored
// and every login and command gets 403 "read-only console: this monitor's identity 'observer'
// has role observer, not operator" (logged at start). Insecure: the token alone decides.
// POST /api/login (the token) answers a login id, which the page sends as X-Alongside-Login.
// Audit (--audit-log, services/common/audit.h): operator_login, operator_login_refused,
// operator_command, operator_command_refused, operator_ack, operator_ack_refused, each with
// origin "console client=ADDR:PORT login=N|none", commands with the setpoint's topic, vessel
// MMSI, sequence number, source time and values in detail, refusals with a reason (no_token,
// wrong_token, read_only, not_json, body_too_large, bad_request, invalid_setpoint,
// write_failed, stopping, unknown_alarm).
//
// A thin shell (style.md): every sample goes through monitor::MonitorCore
// (services/monitor/monitor_core.h: validate, expected MMSIs, sequence gaps, bursts, the
// monitor's own formation measurement, alarms); this file only wires DDS, the scaled clock,
// spdlog, the HTTP server and the outputs. The scenario (--config, --set) gives the station
// reference used until a CoordinationStatus says which one is in force, the vessel's thrust
// limits and the two hulls' length and beam (the console draws them to scale). The monitor runs
// until SIGINT/SIGTERM, or until scenario time --duration-s if given (> 0).
//
// JSON Lines (--status-out; '-' = stdout): one object per line, flushed per line; "type":
// "status" every --status-period-s scenario seconds (on the epoch's grid), one "type": "final"
// at the end (signal or --duration-s). Times in scenario seconds since the epoch (t_s, at_t_s,
// since_t_s) or ns since the Unix epoch (unix_ns); lengths m, angles rad (headings from the
// local NED frame's north, [0, 2 pi); errors wrapped to [-pi, pi)), speeds m/s. null = not
// seen yet / not available.
//   type             "status" | "final"
//   t_s              the monitor's scenario time
//   unix_ns          the same, ns since the Unix epoch (the ScaledClock)
//   topics           object keyed by position_report, static_voyage_data, own_ship_state,
//                    thrust_command, coordination_status, station_setpoint, each
//                    {received, accepted, rejected (invalid: dropped), unexpected_mmsi
//                    (dropped), lost (sequence gaps, summed over streams), rate_hz (accepted per
//                    scenario s over the last status period), age_s (t - newest accepted source
//                    time, or null), dds_lost (Fast DDS on_sample_lost count of the monitor's
//                    reader), deadline_missed (its requested deadline misses; wall-time
//                    periods), alive_writers (matched writers alive now), traffic, traffic_lost
//                    (AIS traffic samples and their sequence gaps)}
//   rejected_total   sum of rejected + unexpected_mmsi over the topics
//   leader           null | {mmsi, name (StaticVoyageData, or null), north_m, east_m,
//                    heading_rad, sog_mps, lat_deg, lon_deg, cog_rad (each null if n/a),
//                    at_t_s (report source time)}
//   vessel           as leader, from OwnShipState, plus stale (navigation_status 2, the vessel's
//                    "commands stale" flag)
//   follower         null | the newest CoordinationStatus: {follower_id, mode (waiting,
//                    coordinating, predicting, safe, reentering, unspecified), scheme
//                    (observer_controller, virtual_vehicle, unspecified), feedback (state,
//                    output, unspecified), along_error_m, across_error_m, heading_error_rad,
//                    reference {distance_m, bearing_rad, heading_offset_rad}, report_age_s,
//                    report_rate_hz, reports_received, reports_rejected, reports_lost,
//                    reports_deadline_missed, reports_dds_lost, leader_alive,
//                    own_states_received, own_states_rejected, own_states_lost,
//                    own_states_deadline_missed, setpoints_applied, setpoints_refused,
//                    setpoints_rejected, commands_sent, commands_deadline_missed,
//                    saturation_fraction, age_s (t - its source time), broken_away}
//   formation        null | the monitor's own measurement at the newest own-ship state:
//                    {along_m, across_m (leader body frame, forward / starboard +),
//                    heading_rad, position_error_m, separation_m (centre-to-centre distance
//                    to the leader), at_t_s (the state's source time)}
//   formation_stats  {since_t_s (--steady-from-s), samples (states since since_t_s),
//                    skipped (states with no leader pose for their time, any time),
//                    rms_position_error_m, max_position_error_m, max_abs_heading_error_rad
//                    (null with no samples), min_separation_m, min_separation_at_t_s (over
//                    every measured state of the run; null before the first)}
//   reference        {distance_m, bearing_rad, heading_offset_rad}: the station the formation
//                    is measured against (newest CoordinationStatus's, else the scenario's)
//   commands         {received, accepted, followers (follower_ids of ThrustCommands in the
//                    last 5 s, ascending), last: null | {follower_id, force_x_n, force_y_n,
//                    moment_z_nm, age_s, leader_report_age_s (its source time -
//                    leader_report_time_ns, null if 0)}}
//   alarms           [{kind, detail, id, subject, severity, raised_t_s, active, acked,
//                    acked_at_t_s}] active now: second_follower (two follower_ids for the
//                    vessel within 5 s), unexpected_mmsi (heard within 5 s), invalid_samples
//                    (in the last status period), report_gap (leader report age >
//                    --stale-after-s, or none yet that long after start), commands_stale
//                    (vessel not under command), follower_safe (follower mode safe),
//                    separation_low (newest separation < --min-separation-m),
//                    thrust_saturated, cpa, outliers_rejected (docs/monitor.md "Alarms")
//   fleet_count, fleet_dropped, fleet_expired   the fleet table's rows now; rows dropped for
//                    --max-vessels and expired after --vessel-timeout-s, since start
// See docs/monitor.md for the schema in full and an example.
//
// Logs (spdlog, stderr): start line, each invalid burst (topic, MMSI, sequence number, field and
// value) and its end, each unexpected MMSI once, each new follower (error if a second one),
// alarms raised, cleared and acknowledged, "console listening url=...", each operator command
// and acknowledgement (info, with the client), each HTTP refusal (warn, rate-limited), console
// streams opened and closed, and a final "stopped ..." line.
//
// Exit codes: 0 stopped by SIGINT/SIGTERM or --duration-s reached (after the final line); 1 bad
// command line or scenario, --status-out, --http-url-file or --audit-log not writable, an
// unusable operator token, a web root without index.html, the HTTP port not free, or DDS failed at
// start (the message names what).

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/messages.h"
#include "common/config/scenario_loader.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/security/identity.h"
#include "common/sim/simulation.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/audit.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/monitor/monitor_core.h"
#include "services/monitor/operator_command.h"
#include "services/monitor/web_json.h"
#include "services/monitor/web_server.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif
// The console's site: the build tree's (alongside_console_assets), else the installed one.
#ifndef ALONGSIDE_BUILD_WEB_ROOT
#define ALONGSIDE_BUILD_WEB_ROOT ""
#endif
#ifndef ALONGSIDE_INSTALLED_WEB_ROOT
#define ALONGSIDE_INSTALLED_WEB_ROOT ""
#endif
#ifndef ALONGSIDE_VERSION
#define ALONGSIDE_VERSION "unknown"
#endif

namespace alongside {
namespace {

using service::joined;
using service::kBadInput;
using service::kDefaultLeaderMmsi;
using service::kDefaultVesselMmsi;
using service::kOk;
using service::positive_up_to;

using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using CommandReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;
using SetpointReader = dds::Reader<dds::StationSetpoint, dds::StationSetpointPubSubType>;
using SetpointWriter = dds::Writer<dds::StationSetpoint, dds::StationSetpointPubSubType>;
using json = nlohmann::json;

void emit(const std::vector<monitor::LogEvent>& events) {
  for (const monitor::LogEvent& e : events) {
    switch (e.severity) {
      case monitor::Severity::kInfo:
        spdlog::info("{}", e.message);
        break;
      case monitor::Severity::kWarn:
        spdlog::warn("{}", e.message);
        break;
      case monitor::Severity::kError:
        spdlog::error("{}", e.message);
        break;
    }
  }
}

/// True if the two alarm lists differ in more than the details: another alarm, or one raised,
/// cleared or acknowledged.
bool alarms_changed(const std::vector<monitor::Alarm>& a, const std::vector<monitor::Alarm>& b) {
  if (a.size() != b.size()) return true;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].active != b[i].active || a[i].acked != b[i].acked ||
        a[i].raised_t_s != b[i].raised_t_s) {
      return true;
    }
  }
  return false;
}

/// The core behind one mutex, fed from the Fast DDS listener threads.
class Shared {
 public:
  Shared(const monitor::MonitorConfig& config, const dds::ScaledClock& clock)
      : core_(config), clock_(clock) {}

  /// Callback for a Reader of Msg: to_plain, then the core at the monitor's now.
  template <typename Msg>
  std::function<void(const Msg&)> handler() {
    return [this](const Msg& msg) {
      const auto plain = dds::to_plain(msg);
      std::vector<monitor::LogEvent> events;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        events = core_.on_sample(plain, clock_.now_unix_ns());
      }
      emit(events);
    };
  }

  /// @param with_fleet fill Snapshot::fleet (the console's fleet event).
  monitor::Snapshot snapshot(bool with_fleet = false) {
    std::lock_guard<std::mutex> lock(mutex_);
    return core_.snapshot(clock_.now_unix_ns(), with_fleet);
  }

  /// An operator's acknowledgement of alarm `id`, now.
  monitor::AckResult ack(std::string_view id) {
    std::lock_guard<std::mutex> lock(mutex_);
    return core_.ack(id, clock_.now_unix_ns());
  }

  /// The station the formation is measured against now (the one in force).
  control::ReferenceOffset reference() {
    std::lock_guard<std::mutex> lock(mutex_);
    return core_.reference();
  }

  /// Copies the readers' listener counts (in topic order; null: not there) into the core.
  void set_link_stats(const std::array<const dds::LinkStats*, monitor::kTopicCount>& stats) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < stats.size(); ++i) {
      if (!stats[i]) continue;
      core_.set_link_stats(
          static_cast<monitor::Topic>(i),
          monitor::LinkCounts{stats[i]->samples_lost.load(), stats[i]->deadline_missed.load(),
                              stats[i]->alive_writers.load()});
    }
  }

 private:
  std::mutex mutex_;
  monitor::MonitorCore core_;
  const dds::ScaledClock& clock_;
};

/// The JSON Lines sink: a file or stdout, flushed per line; write errors logged once per burst.
class StatusOut {
 public:
  StatusOut() = default;
  StatusOut(const StatusOut&) = delete;
  StatusOut& operator=(const StatusOut&) = delete;
  ~StatusOut() {
    if (file_ && file_ != stdout) std::fclose(file_);
  }
  /// @return an error text, empty on success.
  std::string open(const std::string& path) {
    path_ = path;
    if (path == "-") {
      file_ = stdout;
      return {};
    }
    file_ = std::fopen(path.c_str(), "w");
    return file_ ? std::string() : std::strerror(errno);
  }
  bool enabled() const { return file_ != nullptr; }
  void write(const std::string& line) {
    if (!file_) return;
    const bool ok = std::fputs(line.c_str(), file_) >= 0 && std::fputc('\n', file_) != EOF &&
                    std::fflush(file_) == 0;
    if (!ok && !failing_) spdlog::error("status write failed path={}", path_);
    failing_ = !ok;
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  bool failing_ = false;
};

/// The console's POST handlers (on the HTTP server's worker threads): operator logins, operator
/// commands -> StationSetpoint on DDS, alarm acknowledgements -> the core; every one, accepted
/// or refused (the server's own refusals through refused()), goes to the audit log with its
/// origin (the console client's address and login id).
class Commander {
 public:
  Commander(Shared& shared, const dds::ScaledClock& clock, std::uint32_t vessel_mmsi,
            std::uint32_t leader_mmsi, const monitor::CommandLimits& limits,
            service::AuditLog& audit)
      : shared_(shared),
        clock_(clock),
        vessel_mmsi_(vessel_mmsi),
        leader_mmsi_(leader_mmsi),
        limits_(limits),
        audit_(audit) {}

  /// The writer commands go to (nullptr: none, or going away; waits for a write in progress).
  void attach(SetpointWriter* writer) {
    std::lock_guard<std::mutex> lock(mutex_);
    writer_ = writer;
  }

  /// POST /api/login (the token already checked by the server): a login id for the audit.
  monitor::Reply login(const monitor::PostRequest& request) {
    std::uint64_t id = 0;
    {
      std::lock_guard<std::mutex> lock(logins_mutex_);
      id = next_login_++;
      logins_.insert(id);
      if (logins_.size() > kMaxLogins) logins_.erase(logins_.begin());
    }
    const std::string origin = "console client=" + request.client + " login=" + std::to_string(id);
    spdlog::info("operator login client={} login={}", request.client, id);
    audit_.write(record("operator_login", "", origin, "token accepted"));
    return {200, json{{"ok", true}, {"login_id", std::to_string(id)}}.dump()};
  }

  /// A POST the server refused (token, content type, size): audited.
  void refused(const monitor::PostRefusal& r) {
    const std::string origin = origin_of(r.client, r.login_id);
    std::string event = "operator_command_refused";
    if (r.path == "/api/login") event = "operator_login_refused";
    if (r.path == "/api/alarms/ack") event = "operator_ack_refused";
    if (r.path == "/api/login") {
      spdlog::warn("operator login refused client={} status={} reason={}: {}", r.client, r.status,
                   r.reason, r.message);
    }
    service::AuditRecord rec =
        record(event, r.reason, origin, "status " + std::to_string(r.status) + ": " + r.message);
    if (r.path == "/api/command") {
      rec.topic = service::topics::kStationSetpoint;
      rec.mmsi = vessel_mmsi_;
    }
    audit_.write(rec);
  }

  /// POST /api/command (token and content type already checked by the server).
  monitor::Reply command(const monitor::PostRequest& request) {
    const std::string origin = origin_of(request.client, request.login_id);
    auto parsed = monitor::parse_command(request.body, limits_);
    if (const auto* refusal = std::get_if<monitor::Refusal>(&parsed)) {
      return refuse_command(origin, 0, "bad_request", *refusal);
    }
    const monitor::OperatorCommand& command = std::get<monitor::OperatorCommand>(parsed);
    const std::string_view name = monitor::command_name(command.action);
    std::lock_guard<std::mutex> lock(mutex_);  // one command at a time: sequence = write order
    if (!writer_) {
      audit_command(
          "operator_command_refused", origin, 0, 0, "stopping",
          std::string("command=") + std::string(name) + " status 503: no StationSetpoint writer");
      return {503, error("no StationSetpoint writer (the monitor is stopping)")};
    }
    monitor::SetpointContext context;
    context.vessel_mmsi = vessel_mmsi_;
    context.leader_mmsi = leader_mmsi_;
    context.sequence_number = next_sequence_;
    context.source_time_ns = clock_.now_unix_ns();
    context.station = shared_.reference();
    auto made = monitor::to_setpoint(command, context);
    if (const auto* refusal = std::get_if<monitor::Refusal>(&made)) {
      return refuse_command(origin, context.sequence_number, "invalid_setpoint", *refusal);
    }
    const ais::StationSetpoint& sp = std::get<ais::StationSetpoint>(made);
    const std::string values = fmt::format(
        "command={} action={} vessel_mmsi={} leader_mmsi={} distance_m={} bearing_rad={} "
        "heading_offset_rad={} scheme={}",
        name, monitor::action_idl_name(sp.action), sp.vessel_mmsi, sp.leader_mmsi, sp.distance_m,
        sp.bearing_rad, sp.heading_offset_rad, ais::scheme_name(sp.scheme));
    if (!writer_->write(dds::to_dds(sp))) {
      spdlog::error(
          "operator command not written client={} command={} sequence_number={} (the "
          "StationSetpoint writer refused it)",
          request.client, name, sp.sequence_number);
      audit_command("operator_command_refused", origin, sp.sequence_number, sp.source_time_ns,
                    "write_failed", values + " status 500: the StationSetpoint writer refused it");
      return {500, error("the StationSetpoint could not be written")};
    }
    ++next_sequence_;
    spdlog::info(
        "operator command client={} login={} command={} action={} sequence_number={} "
        "vessel_mmsi={} leader_mmsi={} distance_m={} bearing_rad={} heading_offset_rad={} "
        "scheme={} source_time_ns={}",
        request.client, request.login_id.empty() ? "none" : request.login_id, name,
        monitor::action_idl_name(sp.action), sp.sequence_number, sp.vessel_mmsi, sp.leader_mmsi,
        sp.distance_m, sp.bearing_rad, sp.heading_offset_rad, ais::scheme_name(sp.scheme),
        sp.source_time_ns);
    audit_command("operator_command", origin, sp.sequence_number, sp.source_time_ns, "", values);
    return {202, json{{"accepted", true},
                      {"sequence_number", sp.sequence_number},
                      {"command", name},
                      {"action", monitor::action_idl_name(sp.action)}}
                     .dump()};
  }

  /// POST /api/alarms/ack.
  monitor::Reply ack(const monitor::PostRequest& request) {
    const std::string origin = origin_of(request.client, request.login_id);
    auto parsed = monitor::parse_ack(request.body);
    if (const auto* refusal = std::get_if<monitor::Refusal>(&parsed)) {
      audit_.write(
          record("operator_ack_refused", "bad_request", origin, "status 400: " + refusal->message));
      return bad(*refusal);
    }
    const std::string& id = std::get<std::string>(parsed);
    switch (shared_.ack(id)) {
      case monitor::AckResult::kAcked:
        spdlog::info("operator ack client={} id={}", request.client, id);
        audit_.write(record("operator_ack", "", origin, "alarm " + id));
        return {200, json{{"acked", true}, {"id", id}, {"already", false}}.dump()};
      case monitor::AckResult::kAlreadyAcked:
        spdlog::info("operator ack client={} id={} (already acknowledged)", request.client, id);
        audit_.write(record("operator_ack", "", origin, "alarm " + id + " (already acknowledged)"));
        return {200, json{{"acked", true}, {"id", id}, {"already", true}}.dump()};
      case monitor::AckResult::kUnknown:
        break;
    }
    audit_.write(record("operator_ack_refused", "unknown_alarm", origin,
                        "status 404: alarm " + id + " not listed"));
    return {404,
            json{{"error", "unknown alarm id \"" + id + "\" (not listed)"}, {"field", "id"}}.dump(
                -1, ' ', false, json::error_handler_t::replace)};
  }

 private:
  static constexpr std::size_t kMaxLogins = 4096;

  /// "console client=ADDR:PORT login=N" (N as the page sent it; "(not issued)" when this
  /// monitor never answered a login with it; "none" without one).
  std::string origin_of(const std::string& client, const std::string& login_id) {
    std::string o = "console client=" + client + " login=";
    if (login_id.empty()) return o + "none";
    std::uint64_t id = 0;
    const auto [end, ec] = std::from_chars(login_id.data(), login_id.data() + login_id.size(), id);
    std::lock_guard<std::mutex> lock(logins_mutex_);
    const bool issued =
        ec == std::errc() && end == login_id.data() + login_id.size() && logins_.count(id) > 0;
    return o + login_id + (issued ? "" : "(not issued)");
  }
  void audit_command(const char* event, const std::string& origin, std::uint64_t sequence,
                     std::int64_t source_time_ns, const std::string& reason,
                     const std::string& detail) {
    service::AuditRecord rec = record(event, reason, origin, detail);
    rec.topic = service::topics::kStationSetpoint;
    rec.mmsi = vessel_mmsi_;
    rec.sequence_number = sequence;
    rec.source_time_ns = source_time_ns;
    audit_.write(rec);
  }
  static service::AuditRecord record(std::string event, std::string reason, std::string origin,
                                     std::string detail) {
    service::AuditRecord rec;
    rec.event = std::move(event);
    rec.reason = std::move(reason);
    rec.origin = std::move(origin);
    rec.detail = std::move(detail);
    return rec;
  }
  monitor::Reply refuse_command(const std::string& origin, std::uint64_t sequence,
                                const char* reason, const monitor::Refusal& r) {
    audit_command("operator_command_refused", origin, sequence, 0, reason,
                  "status 400: field " + r.field + ": " + r.message);
    return bad(r);
  }
  static std::string error(const std::string& message) {
    return json{{"error", message}}.dump(-1, ' ', false, json::error_handler_t::replace);
  }
  static monitor::Reply bad(const monitor::Refusal& r) {
    return {400, json{{"error", r.message}, {"field", r.field}}.dump(
                     -1, ' ', false, json::error_handler_t::replace)};
  }

  Shared& shared_;
  const dds::ScaledClock& clock_;
  const std::uint32_t vessel_mmsi_, leader_mmsi_;
  const monitor::CommandLimits limits_;
  service::AuditLog& audit_;
  std::mutex mutex_;
  SetpointWriter* writer_ = nullptr;
  std::uint64_t next_sequence_ = 1;
  std::mutex logins_mutex_;
  std::set<std::uint64_t> logins_;  ///< login ids answered (the newest kMaxLogins)
  std::uint64_t next_login_ = 1;
};

/// The default --web-root: the build tree's site if it is there, else the installed one.
std::string default_web_root() {
  const std::string build = ALONGSIDE_BUILD_WEB_ROOT;
  std::error_code ec;
  if (!build.empty() && std::filesystem::is_regular_file(build + "/index.html", ec)) return build;
  return ALONGSIDE_INSTALLED_WEB_ROOT;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

/// Writes `text` to `path` whole (a temporary file renamed over it). @return an error text.
std::string write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return std::strerror(errno);
    out << text;
    out.flush();
    if (!out) return "write failed";
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  return ec ? ec.message() : std::string();
}

}  // namespace

int run_monitor(int argc, char** argv) {
  CLI::App app{
      "alongside-monitor: subscribes to every Alongside topic (position_report, "
      "static_voyage_data, own_ship_state, thrust_command, coordination_status, "
      "station_setpoint), validates and counts every sample, measures the formation error "
      "itself, raises alarms, writes a JSON Lines status stream (--status-out) and a live "
      "terminal summary (--display), and serves the fleet console over HTTP (--http; "
      "docs/console.md), publishing the operator's commands as StationSetpoints."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  fleet.identity = "monitor";
  std::uint32_t leader_mmsi = kDefaultLeaderMmsi;
  std::uint32_t vessel_mmsi = kDefaultVesselMmsi;
  std::string status_out_path;
  double status_period_s = 1.0;
  double steady_from_s = 0.0;
  std::string display = "auto";
  double stale_after_s = 1.0;
  std::optional<double> min_separation_opt;
  // Console alarms (monitor_core.h MonitorConfig; defaults there).
  const monitor::MonitorConfig defaults;
  double cpa_min_m = defaults.cpa_min_m;
  double tcpa_max_s = defaults.tcpa_max_s;
  double saturation_alarm_s = defaults.saturation_alarm_s;
  double alarm_hold_s = defaults.alarm_hold_s;
  std::size_t max_vessels = defaults.max_vessels;
  double vessel_timeout_s = defaults.vessel_timeout_s;
  // Console server (web_server.h WebServerConfig; defaults there).
  const monitor::WebServerConfig web_defaults;
  std::string http = "on";
  std::string http_bind = web_defaults.bind_host;
  int http_port = web_defaults.port;
  std::string http_url_file;
  std::string web_root = default_web_root();
  double web_period_s = 0.1;
  std::size_t max_consoles = web_defaults.max_sse_clients;
  double http_write_timeout_s = web_defaults.write_timeout_s;
  std::string operator_token_file;
  std::string audit_path;

  app.add_option("--config", scenario_arg,
                 "Scenario: builtin id (" + joined(config::builtin_scenario_ids()) +
                     ") or a .pbtxt/.json file; its reference (station) is used until a "
                     "CoordinationStatus says which one is in force")
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "Override one scenario field, e.g. --set reference.distance_m=2 (repeatable; "
                 "see alongside-sim --help-config)");
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  app.get_option("--duration-s")
      ->description(
          "Scenario seconds (since the epoch) to run, then write the final line and exit 0 "
          "(default and 0: until SIGINT/SIGTERM)");
  app.add_option("--leader-mmsi", leader_mmsi, "The expected leader's MMSI, 9 digits")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--vessel-mmsi", vessel_mmsi,
                 "The expected supply vessel's MMSI, 9 digits (other MMSIs' position reports are "
                 "traffic; own-ship states and commands for them are unexpected)")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--status-out", status_out_path,
                 "Write the JSON Lines status stream to PATH ('-': stdout; default: none)");
  app.add_option("--status-period-s", status_period_s,
                 "Scenario seconds between status lines (also the window of rate_hz and of the "
                 "invalid_samples alarm)")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--steady-from-s", steady_from_s,
                 "Scenario time from which own-ship states enter the formation error statistics")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--display", display,
                 "Live terminal summary on stdout, redrawn about once per wall second: on, off, "
                 "or auto (on iff stdout is a terminal and --status-out is not '-')")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  app.add_option("--stale-after-s", stale_after_s,
                 "Leader report age, scenario s, that raises the report_gap alarm")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--min-separation-m", min_separation_opt,
                 "Centre-to-centre distance vessel - leader, m, under which the separation_low "
                 "alarm is raised (default: the scenario's reference.min_separation_m; 0: no "
                 "alarm)")
      ->check(CLI::Range(0.0, 1e4));
  app.add_option("--cpa-min-m", cpa_min_m,
                 "CPA, m, under which a pair of vessels (the formation pair excepted) raises the "
                 "cpa alarm within --tcpa-max-s (0: the minimum separation)")
      ->check(CLI::Range(0.0, 1e5))
      ->capture_default_str();
  app.add_option("--tcpa-max-s", tcpa_max_s,
                 "Only CPAs this many scenario seconds ahead or less raise the cpa alarm")
      ->check(positive_up_to(86400.0, "S"))
      ->capture_default_str();
  app.add_option("--saturation-alarm-s", saturation_alarm_s,
                 "Scenario seconds a thrust axis stays saturated before thrust_saturated is "
                 "raised")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--alarm-hold-s", alarm_hold_s,
                 "Scenario seconds within which a condition that cleared and returned is the same "
                 "alarm (no re-alarm; its acknowledgement stays); also the outliers_rejected "
                 "window")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--max-vessels", max_vessels,
                 "Fleet table bound: a new MMSI beyond it drops the least recently heard vessel")
      ->check(CLI::Range(std::size_t{2}, std::size_t{1'000'000}))
      ->capture_default_str();
  app.add_option(
         "--vessel-timeout-s", vessel_timeout_s,
         "Scenario seconds after which a vessel (or link row) not heard is dropped from the "
         "fleet table")
      ->check(positive_up_to(86400.0, "S"))
      ->capture_default_str();
  app.add_option("--http", http,
                 "Serve the fleet console (HTTP + Server-Sent Events, docs/console.md): on or off "
                 "(off: terminal and JSON Lines only)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option("--http-bind", http_bind,
                 "Address the console listens on (anything but loopback is logged as a warning: "
                 "the console then reaches beyond this host)")
      ->capture_default_str();
  app.add_option("--http-port", http_port, "TCP port of the console (0: an ephemeral port)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--http-url-file", http_url_file,
                 "Once listening, write \"http://HOST:PORT/\" and a newline to PATH (for scripts "
                 "and tests; with --http-port 0 the only way to learn the port)");
  app.add_option("--web-root", web_root,
                 "Directory of the console's static files (index.html, console.js, vendor/...); "
                 "default: the build tree's site, else the installed one")
      ->capture_default_str();
  app.add_option("--web-period-s", web_period_s,
                 "Wall seconds between the console's state events (the fleet event: every wall "
                 "second)")
      ->check(positive_up_to(60.0, "S"))
      ->capture_default_str();
  app.add_option("--max-consoles", max_consoles,
                 "Concurrent console event streams (/api/events); more are refused with 503")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}))
      ->capture_default_str();
  app.add_option("--http-write-timeout-s", http_write_timeout_s,
                 "Wall seconds a write to a console may block (a console that stops reading is "
                 "closed after it; meanwhile its oldest queued events are dropped)")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--operator-token-file", operator_token_file,
                 "File holding the operator token (trimmed, at least 16 printable characters) "
                 "that commands and acknowledgements must carry (Authorization: Bearer); "
                 "default: the environment variable ALONGSIDE_OPERATOR_TOKEN; neither: the "
                 "console is read-only; in a secured fleet the monitor's DDS identity must have "
                 "the operator role too (only it may publish StationSetpoint), else read-only");
  service::add_audit_option(app, audit_path);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-monitor", fleet.log_level);

  // The audit log of every operator login, command and acknowledgement (and their refusals).
  std::unique_ptr<service::AuditLog> audit;
  try {
    audit = service::AuditLog::open(audit_path, "monitor", fleet.insecure ? "" : fleet.identity);
  } catch (const std::runtime_error& e) {
    spdlog::error("option rejected: --audit-log: {}", e.what());
    return kBadInput;
  }

  // ---- config ------------------------------------------------------------------------------
  const std::optional<sim::SimulationSetup> loaded =
      service::load_ship_scenario(scenario_arg, overrides, "no ships to monitor");
  if (!loaded) return kBadInput;
  if (leader_mmsi == vessel_mmsi) {
    spdlog::error("identity rejected: --leader-mmsi and --vessel-mmsi are both {}", leader_mmsi);
    return kBadInput;
  }
  const bool tty = ::isatty(STDOUT_FILENO) == 1;
  if (display == "on" && status_out_path == "-") {
    spdlog::error(
        "option rejected: --display on and --status-out - both write to stdout (choose one, or "
        "give --status-out a file)");
    return kBadInput;
  }
  const bool show = display == "on" || (display == "auto" && tty && status_out_path != "-");
  StatusOut status_out;
  if (!status_out_path.empty()) {
    if (const std::string err = status_out.open(status_out_path); !err.empty()) {
      spdlog::error("option rejected: --status-out {}: cannot open for writing: {}",
                    status_out_path, err);
      return kBadInput;
    }
  }
  const double duration_s = fleet.duration_s.value_or(0.0);

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  const dds::ParticipantOptions& participant_options = dds_start->options;
  const std::string& profiles_file = dds_start->profiles_file;

  const std::int64_t epoch_unix_ns = service::fleet_epoch_unix_ns(fleet);
  dds::ScaledClock clock(fleet.time_scale, service::unix_ns_time_point(epoch_unix_ns));

  monitor::MonitorConfig config;
  config.leader_mmsi = leader_mmsi;
  config.vessel_mmsi = vessel_mmsi;
  config.origin = ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg};
  config.reference = loaded->reference;
  config.epoch_unix_ns = epoch_unix_ns;
  config.start_unix_ns = clock.now_unix_ns();
  config.steady_from_s = steady_from_s;
  config.stale_after_s = stale_after_s;
  config.period_s = status_period_s;
  config.min_separation_m = min_separation_opt.value_or(loaded->min_separation_m);
  config.thrust_limits =
      loaded->follower_thrust_limits.value_or(loaded->follower_params.thrust_limits);
  for (const auto& [mmsi, params] :
       {std::pair{leader_mmsi, &loaded->leader_params}, {vessel_mmsi, &loaded->follower_params}}) {
    if (params->length_m > 0.0 && params->beam_m > 0.0) {
      config.hulls[mmsi] = monitor::HullSize{params->length_m, params->beam_m};
    }
  }
  config.cpa_min_m = cpa_min_m;
  config.tcpa_max_s = tcpa_max_s;
  config.saturation_alarm_s = saturation_alarm_s;
  config.alarm_hold_s = alarm_hold_s;
  config.max_vessels = max_vessels;
  config.vessel_timeout_s = vessel_timeout_s;
  std::optional<Shared> shared;
  try {
    shared.emplace(config, clock);
  } catch (const std::invalid_argument& e) {  // FrameOriginError too
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }

  // ---- console server: token, web root and port checked before DDS starts -------------------
  const bool serve = http == "on";
  std::optional<monitor::OperatorToken> token;
  try {
    token = monitor::load_operator_token(operator_token_file,
                                         std::getenv(monitor::kTokenEnvironmentVariable));
  } catch (const monitor::TokenError& e) {
    spdlog::error("option rejected: {}", e.what());
    return kBadInput;
  }
  if (!serve && (token || !http_url_file.empty())) {
    spdlog::warn(
        "--http off: the console is not served (operator token and --http-url-file ignored)");
  }
  Commander commander(*shared, clock, vessel_mmsi, leader_mmsi,
                      monitor::CommandLimits{.min_distance_m = config.min_separation_m}, *audit);
  std::optional<monitor::WebServer> web;
  if (serve) {
    monitor::WebServerConfig wc;
    wc.bind_host = http_bind;
    wc.port = http_port;
    wc.web_root = web_root;
    if (token) wc.operator_token = token->value;
    wc.max_sse_clients = max_consoles;
    wc.write_timeout_s = http_write_timeout_s;
    try {
      web.emplace(
          wc, [&commander](const monitor::PostRequest& r) { return commander.command(r); },
          [&commander](const monitor::PostRequest& r) { return commander.ack(r); },
          [&commander](const monitor::PostRequest& r) { return commander.login(r); });
      web->set_refusal_hook([&commander](const monitor::PostRefusal& r) { commander.refused(r); });
      web->bind();
    } catch (const std::exception& e) {  // invalid_argument (config), runtime_error (bind)
      spdlog::error("option rejected: {}", e.what());
      return kBadInput;
    }
  }

  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} time_scale={} "
      "epoch_unix_ns={} duration_s={} leader_mmsi={} vessel_mmsi={} origin_lat_deg={} "
      "origin_lon_deg={} reference_distance_m={} reference_bearing_rad={} "
      "reference_heading_offset_rad={} status_out={} status_period_s={} steady_from_s={} "
      "display={} stale_after_s={} min_separation_m={} cpa_min_m={} tcpa_max_s={} "
      "saturation_alarm_s={} alarm_hold_s={} max_vessels={} vessel_timeout_s={} http={} "
      "web_root={} web_period_s={} max_consoles={} operator_token={} audit_log={} log_level={}",
      scenario_arg, loaded->scenario_id, joined(overrides), fleet.domain, profiles_file,
      fleet.time_scale, epoch_unix_ns,
      duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled", leader_mmsi, vessel_mmsi,
      fleet.origin_lat_deg, fleet.origin_lon_deg, loaded->reference.distance_m,
      loaded->reference.bearing_rad, loaded->reference.heading_offset_rad,
      status_out_path.empty() ? "none" : status_out_path, status_period_s, steady_from_s,
      show ? (tty ? "on_tty" : "on_plain") : "off", stale_after_s, config.min_separation_m,
      config.effective_cpa_min_m(), tcpa_max_s, saturation_alarm_s, alarm_hold_s, max_vessels,
      vessel_timeout_s, web ? web->url() : std::string("off"), serve ? web_root : "none",
      web_period_s, max_consoles, token ? token->source : std::string("none (read-only)"),
      audit_path.empty() ? "none" : audit_path, fleet.log_level);
  if (web && !is_loopback(http_bind)) {
    spdlog::warn(
        "console bound to {} (--http-bind): reachable beyond this host; commands still need "
        "the operator token{}",
        http_bind, token ? "" : " (none: read-only)");
  }

  service::install_signal_handlers();

  const std::int64_t period_ns = std::llround(status_period_s * 1e9);
  // One wall second in scenario time: the display's refresh period, and the fleet event's.
  const std::int64_t display_period_ns = std::llround(fleet.time_scale * 1e9);
  const std::int64_t web_period_ns =
      std::max<std::int64_t>(1, std::llround(web_period_s * fleet.time_scale * 1e9));
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  monitor::AlarmLog alarm_log;
  std::uint64_t lines = 0;
  std::string stop_reason = "duration";
  std::string security_text;  // the display's security line, once the participant is up
  const auto redraw = [&](const monitor::Snapshot& s) {
    std::string text = monitor::render_display(s, tty);
    if (!security_text.empty()) text = security_text + "\n" + text;
    if (tty) std::fputs("\x1b[H\x1b[2J", stdout);
    std::fputs(text.c_str(), stdout);
    if (!tty) std::fputc('\n', stdout);
    std::fflush(stdout);
  };
  {
    // ---- endpoints (torn down by RAII at the end of this block, before the final line) -------
    std::optional<dds::Participant> participant;
    std::optional<PositionReader> position_in;
    std::optional<StaticReader> static_in;
    std::optional<OwnStateReader> own_in;
    std::optional<CommandReader> command_in;
    std::optional<StatusReader> status_in;
    std::optional<SetpointReader> setpoint_in;
    std::optional<SetpointWriter> setpoint_out;  // operator commands; token and role only
    monitor::ConsoleAccess access;
    try {
      participant.emplace(participant_options);
      // Operator commands only from a participant whose permissions allow StationSetpoint.
      access = monitor::console_access(participant->secure(), participant->identity(),
                                       participant->role(), token.has_value());
      // Secure: every partition ("*"); setpoints into the vessel's partition.
      const dds::Partitions all = participant->partition("*");
      position_in.emplace(*participant, service::topics::kPositionReport,
                          "fleet_position_report_reader", all,
                          shared->handler<dds::PositionReport>());
      static_in.emplace(*participant, service::topics::kStaticVoyageData,
                        "static_voyage_data_reader", all, shared->handler<dds::StaticVoyageData>());
      own_in.emplace(*participant, service::topics::kOwnShipState, "own_ship_state_reader", all,
                     shared->handler<dds::OwnShipState>());
      command_in.emplace(*participant, service::topics::kThrustCommand, "thrust_command_reader",
                         all, shared->handler<dds::ThrustCommand>());
      status_in.emplace(*participant, service::topics::kCoordinationStatus,
                        "coordination_status_reader", all,
                        shared->handler<dds::CoordinationStatus>());
      setpoint_in.emplace(*participant, service::topics::kStationSetpoint,
                          "station_setpoint_reader", all, shared->handler<dds::StationSetpoint>());
      if (web && access.operator_allowed) {
        setpoint_out.emplace(*participant, service::topics::kStationSetpoint,
                             "station_setpoint_writer",
                             participant->partition(dds::ship_partition(vessel_mmsi)));
      }
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }
    monitor::SecurityStatus sec;
    sec.secure = participant->secure();
    sec.identity = participant->identity();
    sec.role = participant->role();
    if (sec.secure) {
      try {  // checked already by the participant: subject and end of validity for the console
        const security::IdentityFiles files =
            security::check_identity(fleet.security_dir, sec.identity);
        sec.subject = files.subject;
        sec.not_after_utc = files.not_after_utc;
      } catch (const std::exception& e) {
        spdlog::warn("security: identity details not read: {}", e.what());
      }
    }
    security_text = monitor::security_line(sec, access.read_only_reason, tty);
    if (sec.secure) {
      spdlog::info("console security: secured identity={} role={} subject=\"{}\" not_after={}",
                   sec.identity, sec.role, sec.subject, sec.not_after_utc);
    } else {
      spdlog::warn("console security: INSECURE (shown in red on the console): {}",
                   monitor::kInsecureWarning);
    }
    if (web) {
      if (access.role_refused) {
        spdlog::warn(
            "console read-only: {} (only the {} role may publish StationSetpoint); no "
            "StationSetpoint writer, every login and command refused{}",
            access.read_only_reason, monitor::kOperatorRole,
            token ? " (the operator token is ignored)" : "");
      } else if (!access.operator_allowed) {
        spdlog::info("console read-only: {}", access.read_only_reason);
      }
      if (!access.operator_allowed) web->set_read_only(access.read_only_reason);
      monitor::HelloInfo hello;
      hello.version = ALONGSIDE_VERSION;
      hello.read_only = !access.operator_allowed;
      hello.time_scale = fleet.time_scale;
      hello.scenario_id = loaded->scenario_id;
      hello.read_only_reason = access.read_only_reason;
      hello.security = sec;
      web->set_hello(monitor::to_hello_json(config, hello));
    }
    // The commander writes through setpoint_out until this guard goes (before the writer does,
    // waiting for a write in progress), whichever way the block is left.
    commander.attach(setpoint_out ? &*setpoint_out : nullptr);
    struct Detach {
      Commander& c;
      ~Detach() { c.attach(nullptr); }
    } detach{commander};
    // Wakes the clock's sleeps once a signal came (the handler only counts).
    std::jthread watcher = service::stop_clock_on_signal(clock);
    const std::array<const dds::LinkStats*, monitor::kTopicCount> link_stats = {
        &position_in->stats(), &static_in->stats(), &own_in->stats(),
        &command_in->stats(),  &status_in->stats(), &setpoint_in->stats()};

    // The console: the first state and fleet in place, then serving.
    std::vector<monitor::Alarm> published_alarms;
    std::int64_t next_alarm_detail_ns = 0;
    if (web) {
      shared->set_link_stats(link_stats);
      const monitor::Snapshot first = shared->snapshot(true);
      web->publish_state(monitor::to_state_json(first, false));
      web->publish_fleet(monitor::to_fleet_json(first));
      web->publish_alarms(monitor::to_alarms_json(first));
      published_alarms = first.alarms;
      try {
        web->start();
      } catch (const std::runtime_error& e) {
        spdlog::error("console start failed: {}", e.what());
        return kBadInput;
      }
      spdlog::info("console listening url={} web_root={} read_only={}", web->url(), web_root,
                   !access.operator_allowed);
      if (!http_url_file.empty()) {
        if (const std::string err = write_file_atomically(http_url_file, web->url() + "\n");
            !err.empty()) {
          spdlog::error("option rejected: --http-url-file {}: cannot write: {}", http_url_file,
                        err);
          return kBadInput;
        }
      }
    }

    // Status lines on the epoch's grid: t_k = k * period.
    const std::int64_t now0 = clock.now_ns();
    std::int64_t next_status_ns = now0 > 0 ? (now0 + period_ns - 1) / period_ns * period_ns : 0;
    std::int64_t next_display_ns = show ? now0 : kNever;
    std::int64_t next_web_ns = web ? now0 + web_period_ns : kNever;
    std::int64_t next_fleet_ns = web ? now0 + display_period_ns : kNever;
    for (;;) {
      const std::int64_t wake_ns =
          std::min({next_status_ns, next_display_ns, next_web_ns, next_fleet_ns, end_ns});
      if (service::signal_count() > 0 || !clock.sleep_until_scenario(wake_ns)) {
        stop_reason = "signal";
        break;
      }
      const std::int64_t now_ns = clock.now_ns();
      if (now_ns >= end_ns) break;
      shared->set_link_stats(link_stats);
      const bool fleet_due = now_ns >= next_fleet_ns;
      const monitor::Snapshot s = shared->snapshot(fleet_due);
      emit(alarm_log.update(s.alarms));
      if (now_ns >= next_web_ns || fleet_due) {
        // Publishing only queues strings: a console that stops reading never holds this up.
        web->publish_state(monitor::to_state_json(s, false));
        // The alarms event when the list changed (an alarm raised, cleared, acknowledged), and
        // at most once per wall second when only the details (ages, distances) moved.
        if (alarms_changed(s.alarms, published_alarms) ||
            (s.alarms != published_alarms && now_ns >= next_alarm_detail_ns)) {
          web->publish_alarms(monitor::to_alarms_json(s));
          published_alarms = s.alarms;
          next_alarm_detail_ns = now_ns + display_period_ns;
        }
        while (next_web_ns <= now_ns) next_web_ns += web_period_ns;
      }
      if (fleet_due) {
        web->publish_fleet(monitor::to_fleet_json(s));
        while (next_fleet_ns <= now_ns) next_fleet_ns += display_period_ns;
      }
      if (now_ns >= next_status_ns) {
        status_out.write(monitor::to_json_line(s, monitor::LineType::kStatus));
        ++lines;
        while (next_status_ns <= now_ns) next_status_ns += period_ns;
      }
      if (now_ns >= next_display_ns) {
        redraw(s);
        next_display_ns = now_ns + display_period_ns;
      }
    }
    shared->set_link_stats(link_stats);  // the final line's counts, while the readers exist
    // The console goes first: its streams end, its threads are joined, no command is in flight.
    if (web) web->stop();
  }
  std::string web_totals;
  if (web) {
    const monitor::WebServerStats w = web->stats();
    web_totals = " http_requests=" + std::to_string(w.requests) +
                 " http_refusals=" + std::to_string(w.refusals) +
                 " consoles_opened=" + std::to_string(w.sse_opened) +
                 " consoles_write_timeouts=" + std::to_string(w.sse_write_timeouts) +
                 " console_events_dropped=" + std::to_string(w.sse_dropped);
  }
  // The readers are gone: the counts are final.
  const monitor::Snapshot last = shared->snapshot();
  emit(alarm_log.update(last.alarms));
  status_out.write(monitor::to_json_line(last, monitor::LineType::kFinal));
  ++lines;
  if (show) redraw(last);
  std::string totals;
  for (std::size_t i = 0; i < monitor::kTopicCount; ++i) {
    const monitor::TopicStatus& t = last.topics[i];
    const std::string key(monitor::topic_key(static_cast<monitor::Topic>(i)));
    totals += " " + key + "_received=" + std::to_string(t.received) + " " + key +
              "_rejected=" + std::to_string(t.rejected) + " " + key +
              "_unexpected_mmsi=" + std::to_string(t.unexpected_mmsi) + " " + key +
              "_lost=" + std::to_string(t.lost);
  }
  spdlog::info(
      "stopped reason={} t_s={:.3f} lines={} rejected_total={} formation_samples={} "
      "formation_skipped={} "
      "rms_position_error_m={} max_position_error_m={} alarms={}{}{} signals={}",
      stop_reason, last.t_s, lines, last.rejected_total, last.formation_stats.samples,
      last.formation_stats.skipped, last.formation_stats.rms_position_error_m.value_or(0.0),
      last.formation_stats.max_position_error_m.value_or(0.0), last.alarms.size(), totals,
      web_totals, service::signal_count());
  return kOk;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_monitor(argc, argv); }
