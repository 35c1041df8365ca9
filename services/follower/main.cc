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
//                      [--log-level L]
//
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
// Exit codes: 0 finished (--duration-s reached) or stopped by SIGINT/SIGTERM; 1 bad command
// line or scenario, or DDS failed at start (the message names what); 2 the scheme failed
// (non-finite input or output; never expected).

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
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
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
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/follower/follower_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::joined;
using service::kBadInput;
using service::kDefaultLeaderMmsi;
using service::kDefaultOriginLatDeg;
using service::kDefaultOriginLonDeg;
using service::kDefaultVesselMmsi;
using service::kNonFinite;
using service::kOk;
using service::positive_up_to;

constexpr int kSchemeFailed = 2;

/// --leader-link ais defaults (header comment): report age before COASTING and before SAFE,
/// scenario s, and the reports' position error, m.
constexpr double kAisCoastAfterS = 15.0;
constexpr double kAisSafeAfterS = 40.0;
constexpr double kAisPositionToleranceM = 10.0;

/// Where the leader's reports come from: the fleet's 10 Hz leader, or AIS.
enum class LeaderLink { kFleet, kAis };

/// Wall time a step due at a report's instant polls for it before it sleeps on the rest of
/// --report-grace-ms.
constexpr std::chrono::microseconds kGraceSpin{300};

/// Scenario time past the epoch at start beyond which the follower counts as joining a running
/// fleet (a restart), not as starting with it.
constexpr std::int64_t kJoinLateAfterNs = 1'000'000'000;

constexpr const char* kPositionTopic = service::topics::kPositionReport;
constexpr const char* kOwnStateTopic = service::topics::kOwnShipState;
constexpr const char* kSetpointTopic = service::topics::kStationSetpoint;
constexpr const char* kCommandTopic = service::topics::kThrustCommand;
constexpr const char* kStatusTopic = service::topics::kCoordinationStatus;

/// Defaults: the leader's (services/leader/main.cc) and the vessel's fictitious test MMSIs, and
/// the leader's NED origin off Trondheim.
/// Scenario seconds between status log lines.
constexpr std::int64_t kLogPeriodNs = 10'000'000'000;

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

/// What the DDS listener threads hand to the control loop, under one mutex.
struct Inbox {
  std::mutex mutex;
  follower::SampleGate gate;
  follower::SetpointGate setpoints;
  follower::LinkTracker link;
  std::optional<follower::LeaderFix> newest_leader;    ///< newest accepted
  std::optional<follower::LeaderFix> previous_leader;  ///< the accepted one before it
  std::optional<follower::LeaderFix> fresh_leader;     ///< accepted, not yet used by a step
  std::optional<follower::OwnFix> own;
  std::optional<follower::OwnFix> previous_own;
  std::vector<std::pair<ais::StationSetpoint, control::ReferenceOffset>> pending_setpoints;
  bool leader_burst = false, own_burst = false, setpoint_burst = false;
  /// Notified when a leader report is accepted (the control step may be waiting for it).
  std::condition_variable leader_arrived;
  /// newest_leader's source time, readable without the mutex (the step's short poll).
  std::atomic<std::int64_t> newest_leader_ns{0};
  /// Other follower instances seen publishing CoordinationStatus for the own vessel.
  std::vector<std::uint32_t> other_followers;
  /// The report reader's listener stats once it exists (the QoS events), and their counts when
  /// the newest leader report was accepted: an event counted since then happened after it.
  std::atomic<const dds::LinkStats*> report_stats{nullptr};
  std::uint64_t deadline_missed_at_report = 0;
  std::uint64_t liveliness_changes_at_report = 0;

  /// The control loop's clock once it exists (the future-stamp check), under `mutex`.
  const dds::ScaledClock* clock = nullptr;
  std::optional<std::int64_t> now_unix_ns() const {
    return clock ? std::optional<std::int64_t>(clock->now_unix_ns()) : std::nullopt;
  }

  Inbox(const ais::LocalNedFrame& frame, follower::Identity ids, follower::GateLimits limits)
      : gate(frame, ids, limits), setpoints(ids) {}
};

/// Logs a rejection once per burst (a run of rejections on one stream); unexpected MMSIs and
/// own-vessel reports are not bursts of bad data and are logged at their first sample only.
template <typename V>
void log_reject(const char* topic, const V& verdict, std::uint32_t mmsi, std::uint64_t seq,
                bool& burst, const follower::StreamCounts& counts) {
  const follower::Reject r = *verdict.reason;
  if (r == follower::Reject::kOwnVessel || r == follower::Reject::kOtherVessel ||
      r == follower::Reject::kTraffic) {
    return;
  }
  if (r == follower::Reject::kUnexpectedMmsi) {
    if (counts.of(r) == 1) {
      spdlog::warn("sample from unexpected mmsi topic={} mmsi={} (counted, dropped)", topic, mmsi);
    }
    return;
  }
  if (!burst) {
    spdlog::warn("sample dropped topic={} reason={} mmsi={} sequence_number={} detail=\"{}\"",
                 topic, follower::reject_name(r), mmsi, seq, verdict.detail);
  }
  burst = true;
}

}  // namespace

int run_follower(int argc, char** argv) {
  CLI::App app{
      "alongside-follower: runs the scenario's coordination scheme at a fixed control rate on "
      "the leader's PositionReports (alongside/position_report) and the own vessel's "
      "OwnShipState (alongside/own_ship_state), takes StationSetpoints "
      "(alongside/station_setpoint), and publishes ThrustCommand (alongside/thrust_command) and "
      "CoordinationStatus (alongside/coordination_status) over Fast DDS."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  std::optional<double> rate_opt;
  std::uint32_t leader_mmsi = kDefaultLeaderMmsi;
  std::uint32_t vessel_mmsi = kDefaultVesselMmsi;
  double status_rate_hz = 5.0;
  double command_valid_wall_ms = 100.0;
  double report_grace_ms = 5.0;
  follower::BetweenSamples between = follower::BetweenSamples::kExtrapolate;
  follower::GateLimits limits;
  follower::ModeConfig modes;
  follower::StationOptions station_options;

  app.add_option("--config", scenario_arg,
                 "Scenario: builtin id (" + joined(config::builtin_scenario_ids()) +
                     ") or a .pbtxt/.json file, as for alongside-sim; coordination, reference, "
                     "follower model and control rate are used")
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "Override one scenario field, e.g. --set reference.distance_m=2 (repeatable; "
                 "see alongside-sim --help-config)");
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  app.add_option("--rate-hz", rate_opt,
                 "Control rate, per scenario second (default: the scenario's control_rate_hz)")
      ->check(positive_up_to(1000.0, "RATE"));
  app.add_option("--leader-mmsi", leader_mmsi, "The leader's MMSI, 9 digits")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--vessel-mmsi", vessel_mmsi, "The own (supply) vessel's MMSI, 9 digits")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  LeaderLink leader_link = LeaderLink::kFleet;
  app.add_option("--leader-link", leader_link,
                 "fleet (the leader's 10 Hz reports: profile position_report_reader, 200 ms "
                 "deadline) or ais (AIS-rate reports, e.g. through alongside-ais: profile "
                 "ais_leader_position_report_reader, 12 s deadline; defaults --coast-after-s 15, "
                 "--safe-after-s 40, --position-tolerance-m 10 unless given)")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, LeaderLink>{{"fleet", LeaderLink::kFleet},
                                                                    {"ais", LeaderLink::kAis}},
                                  CLI::ignore_case))
      ->default_str("fleet");
  app.add_option("--status-rate-hz", status_rate_hz, "CoordinationStatus rate, per scenario second")
      ->check(positive_up_to(1000.0, "RATE"))
      ->capture_default_str();
  app.add_option("--command-valid-wall-ms", command_valid_wall_ms,
                 "Least validity of a ThrustCommand in wall-clock ms (the window is the larger of "
                 "3 control periods and this, in scenario time this times --time-scale)")
      ->check(positive_up_to(10'000.0, "MS"))
      ->capture_default_str();
  app.add_option("--report-grace-ms", report_grace_ms,
                 "Wall-clock ms a control step waits for a leader report that is due at its "
                 "time (reports and steps share the scenario clock), at most half a control "
                 "period; 0: never wait")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--between-samples", between,
                 "Control steps between samples: extrapolate (dead-reckon the leader's reports, "
                 "for at most 2 report intervals, and the own fix to the step's time) or hold "
                 "(the thesis's discrete form: a report is used once, the scheme predicts in "
                 "between; loses t3.3's formation with 10 Hz reports)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, follower::BetweenSamples>{
              {"extrapolate", follower::BetweenSamples::kExtrapolate},
              {"hold", follower::BetweenSamples::kHold}},
          CLI::ignore_case))
      ->default_str("extrapolate");
  app.add_option("--future-tolerance-s", limits.future_tolerance_s,
                 "Drop a sample stamped more than this (scenario s) ahead of this process's now")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--leader-max-speed-mps", limits.leader_max_speed_mps,
                 "Leader speed bound: a report implying more is an outlier (dropped, counted)")
      ->check(positive_up_to(1000.0, "MPS"))
      ->capture_default_str();
  app.add_option("--leader-max-accel-mps2", limits.leader_max_accel_mps2,
                 "Leader acceleration bound: a report further off its dead-reckoned track than "
                 "0.5 a dt^2 + --position-tolerance-m is an outlier")
      ->check(positive_up_to(100.0, "MPS2"))
      ->capture_default_str();
  app.add_option("--position-tolerance-m", limits.position_tolerance_m,
                 "Position error the leader's reports may have (GNSS, quantization), m")
      ->check(positive_up_to(1e4, "M"))
      ->capture_default_str();
  app.add_option("--reanchor-after", limits.reanchor_after,
                 "Consecutive mutually consistent outliers that re-anchor the leader's track")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--coast-after-s", modes.coast_after_s,
                 "Report age (scenario s) after which the follower is COASTING (predicting without "
                 "correction)")
      ->capture_default_str();
  app.add_option("--safe-after-s", modes.safe_after_s,
                 "Report age (scenario s) after which it declares SAFE and applies --safe-policy; "
                 "also how long the leader is dead-reckoned on its newest report")
      ->capture_default_str();
  app.add_option("--safe-policy", modes.safe_policy,
                 "In SAFE: break_away (the station glides out to --break-away-distance-m), hold "
                 "(keep the station; both from the leader on its last course and speed) or "
                 "slow_down (thrust to zero over --slow-down-s, then no commands: the vessel's "
                 "stale alarm; the vessel drifts while the leader manoeuvres)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, follower::SafePolicy>{
              {"hold", follower::SafePolicy::kHold},
              {"slow_down", follower::SafePolicy::kSlowDown},
              {"break_away", follower::SafePolicy::kBreakAway}},
          CLI::ignore_case))
      ->default_str("break_away");
  app.add_option("--slow-down-s", modes.slow_down_s,
                 "slow_down: scenario s over which the thrust ramps to zero")
      ->capture_default_str();
  app.add_option("--break-away-distance-m", modes.break_away_distance_m,
                 "break_away: station distance in SAFE, m (0: three times the station's)")
      ->capture_default_str();
  app.add_option("--rejoin-ramp-s", modes.rejoin_ramp_s,
                 "REJOINING: scenario s over which the thrust blends from the last command to the "
                 "scheme's (no spike when reports return)")
      ->capture_default_str();
  app.add_option("--rejoin-error-m", modes.rejoin_error_m,
                 "REJOINING ends (COORDINATING) once |e| stays under this, m ...")
      ->capture_default_str();
  app.add_option("--rejoin-hold-s", modes.rejoin_hold_s, "... for this many scenario s")
      ->capture_default_str();
  app.add_flag(
      "--start-standby", station_options.start_standby,
      "Start broken away: the station at the break-away distance (--break-away-distance-m, "
      "0: three times the scenario's), the scenario's station kept; the follower "
      "approaches it only on an operator's StationSetpoint with action APPROACH");
  app.add_option("--switch-ramp-s", station_options.switch_ramp_s,
                 "Operator scheme switch (action SWITCH_SCHEME): scenario s over which the thrust "
                 "cross-fades from the outgoing scheme (still stepped) to the incoming one, "
                 "restarted from the measurements; 0: at once")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  std::string switch_config;
  app.add_option("--switch-config", switch_config,
                 "Scenario (builtin id or file) naming the other scheme, same feedback: its "
                 "coordination gains, estimator and acceleration feedforward are used when an "
                 "operator switches to that scheme (default: the running scenario's gains; the "
                 "thesis tunes each scheme apart, e.g. t5.2's for t5.1)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-follower", fleet.log_level);
  const char* report_profile = "position_report_reader";
  if (leader_link == LeaderLink::kAis) {
    report_profile = "ais_leader_position_report_reader";
    if (app.count("--coast-after-s") == 0) modes.coast_after_s = kAisCoastAfterS;
    if (app.count("--safe-after-s") == 0) modes.safe_after_s = kAisSafeAfterS;
    if (app.count("--position-tolerance-m") == 0) {
      limits.position_tolerance_m = kAisPositionToleranceM;
    }
  }

  // ---- config ------------------------------------------------------------------------------
  const std::optional<sim::SimulationSetup> loaded =
      service::load_ship_scenario(scenario_arg, overrides, "no vessels");
  if (!loaded) return kBadInput;
  const sim::SimulationSetup& setup = *loaded;
  if (!switch_config.empty()) {
    station_options.switch_setup = service::load_ship_scenario(switch_config, {}, "no vessels");
    if (!station_options.switch_setup) return kBadInput;
  }
  if (leader_mmsi == vessel_mmsi) {
    spdlog::error("identity rejected: --leader-mmsi and --vessel-mmsi are both {}", leader_mmsi);
    return kBadInput;
  }
  const double rate_hz = rate_opt.value_or(setup.control_rate_hz);
  const double duration_s = fleet.duration_s.value_or(setup.duration_s);
  const follower::Identity ids{leader_mmsi, vessel_mmsi};
  const auto follower_id = static_cast<std::uint32_t>(::getpid());
  std::optional<ais::LocalNedFrame> frame;
  std::optional<follower::StationControl> station;
  try {
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
    follower::validate(modes);
    station.emplace(setup, modes, station_options);
  } catch (const std::invalid_argument& e) {
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  const dds::ParticipantOptions& participant_options = dds_start->options;
  const std::string& profiles_file = dds_start->profiles_file;

  const std::int64_t period_ns = std::llround(1e9 / rate_hz);
  const double dt_s = static_cast<double>(period_ns) * 1e-9;
  const std::int64_t status_period_ns = std::llround(1e9 / status_rate_hz);
  const std::int64_t valid_for_ns =
      follower::command_valid_for_ns(period_ns, command_valid_wall_ms * 1e-3, fleet.time_scale);
  // Wall-clock wait for a due report: the grace, but at most half a control period.
  const auto grace_wall = std::chrono::nanoseconds(std::min<std::int64_t>(
      std::llround(report_grace_ms * 1e6),
      std::llround(0.5 * static_cast<double>(period_ns) / fleet.time_scale)));
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} time_scale={} "
      "epoch_unix_ns={} rate_hz={} period_ns={} status_rate_hz={} duration_s={} scheme={} "
      "feedback={} leader_mmsi={} vessel_mmsi={} follower_id={} origin_lat_deg={} "
      "origin_lon_deg={} command_valid_ns={} report_grace_wall_ns={} between_samples={} "
      "start_standby={} switch_ramp_s={} switch_config={} leader_link={} report_profile={} "
      "coast_after_s={} safe_after_s={} position_tolerance_m={} log_level={}",
      scenario_arg, setup.scenario_id, joined(overrides), fleet.domain, profiles_file,
      fleet.time_scale, fleet.epoch_unix_ns ? std::to_string(*fleet.epoch_unix_ns) : "now", rate_hz,
      period_ns, status_rate_hz, duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled",
      station->law().scheme(), station->law().feedback(), leader_mmsi, vessel_mmsi, follower_id,
      fleet.origin_lat_deg, fleet.origin_lon_deg, valid_for_ns, grace_wall.count(),
      follower::between_samples_name(between), station_options.start_standby,
      station_options.switch_ramp_s, switch_config.empty() ? "none" : switch_config,
      leader_link == LeaderLink::kAis ? "ais" : "fleet", report_profile, modes.coast_after_s,
      modes.safe_after_s, limits.position_tolerance_m, fleet.log_level);
  if (station_options.start_standby) {
    spdlog::info("standby station={} kept_distance_m={} (approach on an operator's APPROACH)",
                 station->station().distance_m, station->kept_station()->distance_m);
  }

  service::install_signal_handlers();

  Inbox inbox(*frame, ids, limits);
  std::uint64_t commands_sent = 0, write_failed = 0, status_sent = 0, steps = 0;
  std::uint64_t setpoints_applied = 0, setpoints_refused = 0, report_waits = 0;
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
      command_out.emplace(*participant, kCommandTopic, "thrust_command_writer");
      status_out.emplace(*participant, kStatusTopic, "coordination_status_writer");
      position_in.emplace(*participant, kPositionTopic, report_profile,
                          PositionReader::Callback([&inbox](const dds::PositionReport& msg) {
                            const ais::PositionReport plain = dds::to_plain(msg);
                            std::lock_guard<std::mutex> lock(inbox.mutex);
                            const follower::Verdict<follower::LeaderFix> v =
                                inbox.gate.accept(plain, inbox.now_unix_ns());
                            if (v) {
                              if (inbox.leader_burst)
                                spdlog::info("{} samples valid again", kPositionTopic);
                              inbox.leader_burst = false;
                              inbox.previous_leader = inbox.newest_leader;
                              inbox.newest_leader = v.value;
                              inbox.newest_leader_ns.store(v.value->source_time_ns,
                                                           std::memory_order_release);
                              inbox.fresh_leader = v.value;
                              inbox.link.on_report(v.value->source_time_ns);
                              if (const dds::LinkStats* st = inbox.report_stats.load()) {
                                inbox.deadline_missed_at_report = st->deadline_missed.load();
                                inbox.liveliness_changes_at_report = st->liveliness_changes.load();
                              }
                              inbox.leader_arrived.notify_one();
                            } else {
                              log_reject(kPositionTopic, v, plain.mmsi, plain.sequence_number,
                                         inbox.leader_burst, inbox.gate.leader_counts());
                            }
                          }));
      own_in.emplace(*participant, kOwnStateTopic, "own_ship_state_reader",
                     OwnStateReader::Callback([&inbox](const dds::OwnShipState& msg) {
                       const ais::OwnShipState plain = dds::to_plain(msg);
                       std::lock_guard<std::mutex> lock(inbox.mutex);
                       const follower::Verdict<follower::OwnFix> v =
                           inbox.gate.accept(plain, inbox.now_unix_ns());
                       if (v) {
                         if (inbox.own_burst) {
                           spdlog::info("{} samples valid again", kOwnStateTopic);
                         }
                         inbox.own_burst = false;
                         inbox.previous_own = inbox.own;
                         inbox.own = v.value;
                       } else {
                         log_reject(kOwnStateTopic, v, plain.position.mmsi,
                                    plain.position.sequence_number, inbox.own_burst,
                                    inbox.gate.own_counts());
                       }
                     }));
      setpoint_in.emplace(
          *participant, kSetpointTopic, "station_setpoint_reader",
          SetpointReader::Callback([&inbox](const dds::StationSetpoint& msg) {
            const ais::StationSetpoint plain = dds::to_plain(msg);
            std::lock_guard<std::mutex> lock(inbox.mutex);
            const follower::Verdict<control::ReferenceOffset> v = inbox.setpoints.accept(plain);
            if (v) {
              inbox.setpoint_burst = false;
              inbox.pending_setpoints.emplace_back(plain, *v.value);
            } else {
              log_reject(kSetpointTopic, v, plain.vessel_mmsi, plain.sequence_number,
                         inbox.setpoint_burst, inbox.setpoints.counts());
            }
          }));
      // A second follower for the own vessel: two controllers would fight over one ship. Its
      // CoordinationStatus gives it away; reported once per instance (the vessel refuses its
      // commands while ours are fresh).
      status_in.emplace(
          *participant, kStatusTopic, "coordination_status_reader",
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

    std::optional<control::CoordinationCommand> last_command;
    follower::ModeMachine machine(modes);
    /// The last thrust sent (zero while not commanding): REJOINING blends from it.
    Eigen::Vector3d last_sent_tau = Eigen::Vector3d::Zero(),
                    rejoin_from_tau = Eigen::Vector3d::Zero();
    std::array<bool, 3> last_saturated{};
    ais::CoordinationMode mode = ais::CoordinationMode::kWaiting;
    follower::Waiting waiting = follower::Waiting::kNone;
    bool write_burst = false;
    std::uint64_t status_seq = 0;
    // A late start on a shared epoch joins the control grid where it is now.
    const std::int64_t now0 = clock.now_ns();
    const std::int64_t k0 = now0 > 0 ? (now0 + period_ns - 1) / period_ns : 0;
    if (now0 > kJoinLateAfterNs) {
      machine.join_running_fleet();
      station->join_running_fleet();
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
      follower::Assembly assembly;
      follower::LinkEvents link_events;
      std::optional<follower::LeaderFix> newest_leader, previous_leader;
      std::optional<follower::OwnFix> own_now;
      std::vector<std::pair<ais::StationSetpoint, control::ReferenceOffset>> setpoints;
      {
        std::unique_lock<std::mutex> lock(inbox.mutex);
        // A report due at this step's time (the leader publishes on the same scenario grid)
        // may be microseconds away: wait for it, briefly, rather than a whole control period.
        // "Due" is judged from the newest report, not from whether one is still unused: a
        // report that once arrived just after its step must not make every later step skip
        // its wait and run one report behind.
        const double report_rate_hz = inbox.link.report_rate_hz();
        if (grace_wall.count() > 0 && inbox.newest_leader && report_rate_hz > 0.0) {
          const std::int64_t due_unix_ns =
              inbox.newest_leader->source_time_ns + std::llround(1e9 / report_rate_hz);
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
        assembly = follower::assemble(t_s, inbox.fresh_leader, inbox.newest_leader.has_value(),
                                      inbox.own, station->feedback());
        if (assembly.measurements) {
          inbox.fresh_leader.reset();
          follower::between_samples(*assembly.measurements, between, now_unix_ns,
                                    inbox.newest_leader, inbox.previous_leader, *inbox.own,
                                    inbox.previous_own, modes.safe_after_s);
          follower::add_reported_rates(*assembly.measurements, inbox.newest_leader, *inbox.own);
          if (machine.mode() == ais::CoordinationMode::kSafe) {
            follower::hold_last_course(*assembly.measurements, now_unix_ns, inbox.newest_leader,
                                       inbox.previous_leader, modes.safe_after_s);
          }
        }
        newest_leader = inbox.newest_leader;
        previous_leader = inbox.previous_leader;
        own_now = inbox.own;
        // The report link's QoS events since the newest report (ModeMachine: at least
        // COASTING while they last). Deadline and liveliness lease are wall time.
        const dds::LinkStats& report_stats = position_in->stats();
        link_events.deadline_missed =
            report_stats.deadline_missed.load() > inbox.deadline_missed_at_report;
        link_events.liveliness_lost =
            report_stats.alive_writers.load() == 0 &&
            report_stats.liveliness_changes.load() > inbox.liveliness_changes_at_report;
        link_events.report_interval_s = report_rate_hz > 0.0 ? 1.0 / report_rate_hz : 0.0;
        setpoints.swap(inbox.pending_setpoints);
      }
      for (const auto& [msg, offset] : setpoints) {
        (void)offset;  // the gate's decoding; StationControl reads the message's fields
        const follower::CommandOutcome outcome = station->apply(msg, machine.mode());
        if (outcome.applied) {
          ++setpoints_applied;
          spdlog::info(
              "setpoint applied sequence_number={} action={} t_s={:.3f} mode={} broken_away={} "
              "detail=\"{}\"",
              msg.sequence_number, follower::action_name(msg.action), t_s,
              follower::mode_name(machine.mode()),
              follower::break_away_name(station->broken_away()), outcome.detail);
        } else {
          ++setpoints_refused;
          spdlog::warn(
              "setpoint refused sequence_number={} action={} t_s={:.3f} mode={} reason=\"{}\"",
              msg.sequence_number, follower::action_name(msg.action), t_s,
              follower::mode_name(machine.mode()), outcome.detail);
        }
      }

      // ---- step ------------------------------------------------------------------------------
      const double report_age_s =
          newest_leader ? static_cast<double>(now_unix_ns - newest_leader->source_time_ns) * 1e-9
                        : 0.0;
      if (!assembly.measurements) {
        if (assembly.waiting != waiting) {
          spdlog::info("waiting for={} t_s={:.3f} (no commands)",
                       follower::waiting_name(assembly.waiting), t_s);
        }
        waiting = assembly.waiting;
      } else {
        if (waiting != follower::Waiting::kNone) {
          spdlog::info("coordinating t_s={:.3f} (inputs complete)", t_s);
        }
        waiting = follower::Waiting::kNone;
        try {
          last_command = station->step(*assembly.measurements, dt_s);
          for (const std::string& note : station->take_notes()) spdlog::info("{}", note);
        } catch (const std::invalid_argument& e) {
          spdlog::error("scheme step failed t_s={} error=\"{}\"", t_s, e.what());
          code = kSchemeFailed;
          stop_reason = "scheme_failed";
          break;
        }
        if (!last_command->tau_b.allFinite()) {
          spdlog::error("scheme output non-finite t_s={}", t_s);
          code = kSchemeFailed;
          stop_reason = "non_finite";
          break;
        }
        ++steps;
        last_saturated = follower::saturation(last_command->tau_b, setup.follower_thrust_limits);
        {
          std::lock_guard<std::mutex> lock(inbox.mutex);
          inbox.link.on_step(last_saturated[0] || last_saturated[1] || last_saturated[2]);
        }
      }
      // ---- modes (follower::ModeMachine) -----------------------------------------------------
      const std::optional<follower::LeaderFrameError> error_now =
          follower::measured_error(newest_leader, previous_leader, own_now, station->station());
      const std::optional<double> error_m =
          error_now ? std::optional<double>(std::hypot(error_now->along_m, error_now->across_m))
                    : std::nullopt;
      if (const std::optional<follower::ModeChange> change =
              machine.step(t_s, assembly.measurements.has_value(),
                           newest_leader ? std::optional<double>(report_age_s) : std::nullopt,
                           error_m, link_events)) {
        const bool to_safe = change->to == ais::CoordinationMode::kSafe;
        const auto log_level = to_safe ? spdlog::level::warn : spdlog::level::info;
        spdlog::log(log_level, "mode from={} to={} t_s={:.3f} reason=\"{}\"{}",
                    follower::mode_name(change->from), follower::mode_name(change->to), t_s,
                    change->reason,
                    to_safe ? fmt::format(" alarm=leader_reports_stale policy={}",
                                          follower::safe_policy_name(modes.safe_policy))
                            : std::string());
        if (to_safe && modes.safe_policy == follower::SafePolicy::kBreakAway) {
          if (const std::optional<follower::CommandOutcome> out = station->break_away_for_safe()) {
            if (out->applied) {
              spdlog::warn("break away t_s={:.3f} distance_m={} detail=\"{}\"", t_s,
                           station->station().distance_m, out->detail);
            } else {
              spdlog::error("break away refused t_s={:.3f} reason=\"{}\"", t_s, out->detail);
            }
          } else {
            spdlog::warn("break away t_s={:.3f}: already broken away ({}) distance_m={}", t_s,
                         follower::break_away_name(station->broken_away()),
                         station->station().distance_m);
          }
        }
        if (change->to == ais::CoordinationMode::kReentering) {
          rejoin_from_tau = last_sent_tau;
          const follower::CommandOutcome out = station->rejoin();
          if (out.applied) {
            spdlog::info("rejoin t_s={:.3f} detail=\"{}\"", t_s, out.detail);
          } else {
            spdlog::error("rejoin t_s={:.3f} reason=\"{}\"", t_s, out.detail);
          }
        }
      }
      mode = machine.mode();
      if (assembly.measurements && machine.commanding(t_s)) {
        Eigen::Vector3d tau_b = last_command->tau_b * machine.thrust_scale(t_s);
        const double w = machine.rejoin_weight(t_s);
        if (w < 1.0) tau_b = w * tau_b + (1.0 - w) * rejoin_from_tau;
        const ais::ThrustCommand cmd = follower::make_command(
            ids, follower_id, static_cast<std::uint64_t>(k), now_unix_ns, valid_for_ns,
            newest_leader ? newest_leader->source_time_ns : 0, tau_b);
        last_sent_tau = tau_b;
        if (command_out->write(dds::to_dds(cmd))) {
          ++commands_sent;
          write_burst = false;
        } else {
          ++write_failed;
          if (!write_burst) {
            spdlog::warn("write failed topic={} t_s={} sequence_number={}", kCommandTopic, t_s, k);
          }
          write_burst = true;
        }
      } else {
        last_sent_tau.setZero();
      }

      // ---- status ----------------------------------------------------------------------------
      if (t_ns >= next_status_ns) {
        next_status_ns += status_period_ns;
        follower::StatusInput in;
        in.ids = ids;
        in.follower_id = follower_id;
        in.sequence_number = status_seq++;
        in.source_time_ns = now_unix_ns;
        in.mode = mode;
        in.scheme = station->scheme();
        in.feedback = station->feedback();
        in.command = last_command;
        in.newest_leader = newest_leader;
        in.previous_leader = previous_leader;
        in.offset = station->station();
        in.leader_estimate_n = station->leader_estimate_n();
        in.frame = &*frame;
        in.broken_away = station->broken_away() != follower::BreakAway::kNone;
        in.setpoints_applied = setpoints_applied;
        in.setpoints_refused = setpoints_refused;
        in.commands_sent = commands_sent;
        in.saturated = last_saturated;
        ais::CoordinationStatus status;
        {
          std::lock_guard<std::mutex> lock(inbox.mutex);
          in.own = inbox.own;
          in.leader_counts = &inbox.gate.leader_counts();
          in.own_counts = &inbox.gate.own_counts();
          in.setpoint_counts = &inbox.setpoints.counts();
          in.report_rate_hz = inbox.link.report_rate_hz();
          in.saturation_fraction = inbox.link.saturation_fraction();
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
              status.own_states_deadline_missed, status.commands_deadline_missed, setpoints_applied,
              setpoints_refused, follower::scheme_name(station->scheme()),
              follower::break_away_name(station->broken_away()), station->station().distance_m);
        }
      }
    }
  }
  // The readers are gone: nothing touches the inbox any more.
  spdlog::info(
      "stopped reason={} t_s={:.3f} steps={} commands_sent={} status_sent={} write_failed={} "
      "{} {} setpoints_accepted={} setpoints_invalid={} setpoints_other_vessel={} "
      "setpoints_applied={} setpoints_refused={} report_waits={} other_followers={} signals={}",
      stop_reason, last_t_s, steps, commands_sent, status_sent, write_failed,
      counts_kv("reports", inbox.gate.leader_counts()),
      counts_kv("own_states", inbox.gate.own_counts()), inbox.setpoints.counts().accepted,
      inbox.setpoints.counts().of(follower::Reject::kInvalid),
      inbox.setpoints.counts().of(follower::Reject::kOtherVessel), setpoints_applied,
      setpoints_refused, report_waits, inbox.other_followers.size(), service::signal_count());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_follower(argc, argv); }
