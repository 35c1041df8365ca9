// alongside-vessel: simulates the supply vessel (the follower's ship) under the ThrustCommands
// it receives and publishes what its own sensors measure, over Fast DDS:
//
//   alongside/thrust_command      ThrustCommand in, profile thrust_command_reader (reliable,
//                                 keep last, deadline). Only commands for --mmsi, finite,
//                                 newer than the newest applied and inside their validity
//                                 window are applied (services/vessel/vessel_core.h); the
//                                 others are counted and logged once per burst.
//   alongside/own_ship_state      OwnShipState at --rate-hz, profile own_ship_state_writer
//   alongside/static_voyage_data  StaticVoyageData (message 5) once at start, profile
//                                 static_voyage_data_writer (transient local)
//
//   alongside-vessel [--config SCENARIO] [--set path=value ...] [--domain N] [--profiles FILE]
//                    [--time-scale X] [--rate-hz HZ] [--duration-s S] [--mmsi N] [--name S]
//                    [--call-sign S] [--origin-lat-deg D] [--origin-lon-deg D]
//                    [--command-timeout-s S] [--epoch-unix-ns NS] [--audit-log FILE]
//                    [--log-level L]
//
// A thin shell (style.md): config -> VesselTwin (the follower part of the scenario: model,
// initial state, thrust limits, current and force bias, integrated as sim::run integrates its
// follower) -> own_ship_fix() -> ais::encode / validate -> DDS. State k is the plant at
// scenario time t_k = k / rate_hz, stamped source_time_ns = epoch + t_k, sequence_number k.
// The loop waits for t_k first and integrates up to it afterwards, so every command that
// arrived by then acts on the plant steps up to t_k (up to one state period of latency).
//
// Stale commands: no fresh command for --command-timeout-s scenario seconds (or the command's
// validity window over, or none yet): the last thrust ramps to zero over --thrust-ramp-down-s
// (zero before any command); a warn "alarm commands stale" once per
// burst; and every OwnShipState carries navigation_status 2 (not under command) instead of 0
// (under way using engine) while it lasts. OwnShipState has no alarm field; the IDL is
// unchanged.
//
// Audit (issue 9, docs/security.md): --audit-log FILE (JSON lines, services/common/audit.h;
// default under alongside-fleet $ALONGSIDE_LOG_DIR/$ALONGSIDE_PROCESS_NAME.audit.jsonl) gets every
// command offered, with its origin (the DDS writer's GUID): "command_applied" (detail: tau,
// follower_id, valid_for_ns) or "command_rejected" (reason: vessel::verdict_name, e.g. old,
// expired, other_follower, other_mmsi); and "command_origin_changed" (origin: the new writer,
// detail: the old one) when the applied commands' writer changes -- a new follower took command
// -- which is also warned. Its path is in the start line, the lines written / failed in the last;
// one that cannot be opened is a start error.
//
// Exit codes: 0 finished (--duration-s reached) or stopped by SIGINT/SIGTERM; 1 bad command
// line, scenario or identity, the audit log cannot be opened, or DDS failed at start (the
// message names what); 2 the vessel's state became non-finite.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/ais/validate.h"
#include "common/config/scenario_loader.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/sim/scenario_setup.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/audit.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/vessel/vessel_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::joined;
using service::kBadInput;
using service::kDefaultOriginLatDeg;
using service::kDefaultOriginLonDeg;
using service::kNonFinite;
using service::kOk;
using service::positive_up_to;

constexpr const char* kCommandTopic = service::topics::kThrustCommand;
constexpr const char* kStateTopic = service::topics::kOwnShipState;
constexpr const char* kStaticTopic = service::topics::kStaticVoyageData;

/// Defaults. The MMSI is fictitious (Norwegian MID 257), for simulation and tests only; the
/// leader's default is 257000001.
constexpr std::uint32_t kDefaultMmsi = service::kDefaultVesselMmsi;
/// The WGS84 origin of the local NED plane: Trondheimsfjorden, off Trondheim (as the leader).
/// Scenario seconds between status lines.
constexpr std::int64_t kStatusPeriodNs = 10'000'000'000;

using CommandReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using StateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

/// What the loop did, for the status and final lines.
struct Counts {
  std::uint64_t states_sent = 0;
  std::uint64_t states_rejected = 0;  ///< failed encode/validate (never expected)
  std::uint64_t write_failed = 0;     ///< Fast DDS refused the sample
  std::uint64_t static_sent = 0;
  std::uint64_t stale_alarms = 0;  ///< fresh -> stale transitions (bursts)
};

/// The twin and what the command callback shares with the loop, under one mutex.
struct Shared {
  std::mutex mutex;
  std::optional<vessel::VesselTwin> twin;
  /// Per drop reason: inside a burst (logged once until a command is accepted again).
  bool in_burst[7] = {false, false, false, false, false, false, false};
  /// Follower instances refused as a second controller, each reported once.
  std::vector<std::uint32_t> other_followers;
  /// --latency-log: one row per leader report that reached the plant through a command.
  std::ofstream latency_log;
  std::int64_t last_logged_report_ns = 0;
  std::uint64_t latency_rows = 0;
  /// The writer of the applied commands (a change: a new follower took command).
  vessel::CommandOrigin origin;
};

/// Logs what offer() did with command c (latency row, second follower, drop bursts); under
/// shared.mutex.
void judge_command(Shared& shared, const ais::ThrustCommand& c, vessel::CommandVerdict v,
                   std::chrono::system_clock::time_point arrival, std::int64_t now_ns,
                   const dds::ScaledClock& clock, std::int64_t epoch_unix_ns) {
  if (v == vessel::CommandVerdict::kAccepted) {
    for (bool& b : shared.in_burst) b = false;
    // The first command computed with a new leader report: report source time (scenario
    // time, Unix ns) -> the wall instant it happened -> arrival here.
    if (shared.latency_log.is_open() && c.leader_report_time_ns > 0 &&
        c.leader_report_time_ns != shared.last_logged_report_ns) {
      shared.last_logged_report_ns = c.leader_report_time_ns;
      const auto report_wall = clock.wall_time_of(c.leader_report_time_ns - epoch_unix_ns);
      const std::int64_t latency_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(arrival - report_wall).count();
      shared.latency_log << c.sequence_number << ',' << c.leader_report_time_ns << ','
                         << c.source_time_ns << ','
                         << std::chrono::duration_cast<std::chrono::nanoseconds>(
                                arrival.time_since_epoch())
                                .count()
                         << ',' << latency_ns << '\n';
      ++shared.latency_rows;
    }
    return;
  }
  if (v == vessel::CommandVerdict::kOtherFollower) {
    auto& seen = shared.other_followers;
    if (std::find(seen.begin(), seen.end(), c.follower_id) == seen.end()) {
      seen.push_back(c.follower_id);
      spdlog::error(
          "second follower commanding vessel_mmsi={} follower_id={} in_command_follower_id={} "
          "(its commands are refused while the one in command is fresh)",
          c.vessel_mmsi, c.follower_id, shared.twin->command()->follower_id);
    }
    return;
  }
  bool& in_burst = shared.in_burst[static_cast<int>(v)];
  if (in_burst) return;
  in_burst = true;
  const vessel::CommandCounts& n = shared.twin->counts();
  spdlog::warn(
      "command dropped reason={} vessel_mmsi={} follower_id={} sequence_number={} "
      "source_time_ns={} valid_for_ns={} now_t_s={:.3f} dropped_total={} (logged once per "
      "burst)",
      vessel::verdict_name(v), c.vessel_mmsi, c.follower_id, c.sequence_number, c.source_time_ns,
      c.valid_for_ns, static_cast<double>(now_ns) * 1e-9, n.dropped());
}

/// The audit record of a command offered to the twin.
service::AuditRecord command_record(const ais::ThrustCommand& c, vessel::CommandVerdict v,
                                    const dds::SampleOrigin& origin, std::int64_t now_ns) {
  const bool applied = v == vessel::CommandVerdict::kAccepted;
  return service::AuditRecord{
      .event = applied ? "command_applied" : "command_rejected",
      .topic = kCommandTopic,
      .mmsi = c.vessel_mmsi,
      .sequence_number = c.sequence_number,
      .source_time_ns = c.source_time_ns,
      .reason = applied ? std::string() : std::string(vessel::verdict_name(v)),
      .origin = origin.writer_guid,
      .detail = fmt::format(
          "tau_x_n={:.6g} tau_y_n={:.6g} tau_n_nm={:.6g} follower_id={} valid_for_ns={} "
          "now_t_s={:.3f}",
          c.force_x_n, c.force_y_n, c.moment_z_nm, c.follower_id, c.valid_for_ns,
          static_cast<double>(now_ns) * 1e-9)};
}

}  // namespace

int run_vessel(int argc, char** argv) {
  CLI::App app{
      "alongside-vessel: simulates the supply vessel of a scenario under the ThrustCommands it "
      "receives (topic alongside/thrust_command) and publishes its OwnShipState "
      "(alongside/own_ship_state) and StaticVoyageData (alongside/static_voyage_data) over "
      "Fast DDS."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  fleet.identity = "vessel";
  double rate_hz = 50.0;
  std::uint32_t mmsi = kDefaultMmsi;
  std::string name = "ALONGSIDE SUPPLY";
  std::string call_sign = "SUPPLY1";
  double command_timeout_s = 0.5;
  std::string latency_log_path;
  double ramp_down_s = 1.0;
  double commit_lag_ms = 50.0;
  std::string audit_log_path;

  app.add_option("--config", scenario_arg,
                 "Scenario: builtin id (" + joined(config::builtin_scenario_ids()) +
                     ") or a .pbtxt/.json file, as for alongside-sim; the follower part is used "
                     "(model, initial state, thrust limits, current, force bias)")
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "Override one scenario field, e.g. --set follower.initial_velocity.surge_m_s=0.1 "
                 "(repeatable; see alongside-sim --help-config)");
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  app.add_option("--rate-hz", rate_hz, "OwnShipState rate, per scenario second")
      ->check(positive_up_to(1000.0, "RATE"))
      ->capture_default_str();
  app.add_option("--mmsi", mmsi,
                 "The vessel's MMSI, 9 digits; only ThrustCommands for it are applied (default: "
                 "a fictitious test MMSI)")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--name", name,
                 "Ship name in StaticVoyageData: <= 20 characters of the AIS six-bit set "
                 "(upper case, digits, space, punctuation)")
      ->capture_default_str();
  app.add_option("--call-sign", call_sign,
                 "Call sign in StaticVoyageData: <= 7 characters of the AIS six-bit set")
      ->capture_default_str();
  app.add_option("--command-timeout-s", command_timeout_s,
                 "Scenario seconds without a fresh ThrustCommand before zero thrust and the "
                 "stale alarm")
      ->check(positive_up_to(3600.0, "TIMEOUT"))
      ->capture_default_str();
  app.add_option("--latency-log", latency_log_path,
                 "Write a CSV row per leader report whose command reached this process: "
                 "leader report source time -> command arrival, in wall-clock ns (the latency "
                 "benchmark's pipeline figure; tests/bench/latency/alongside_latency_bench)");
  app.add_option("--thrust-ramp-down-s", ramp_down_s,
                 "When commands go stale, the last thrust ramps linearly to zero over this many "
                 "scenario seconds (0: zero at once)")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--commit-lag-ms", commit_lag_ms,
                 "The plant is committed this many scenario ms behind the clock, so commands up to "
                 "that late still act from their source time (the published state is carried on "
                 "to the tick)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  service::add_audit_option(app, audit_log_path);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-vessel", fleet.log_level);

  // ---- config ------------------------------------------------------------------------------
  const std::optional<sim::SimulationSetup> loaded =
      service::load_ship_scenario(scenario_arg, overrides, "no supply vessel");
  if (!loaded) return kBadInput;
  const sim::SimulationSetup& setup = *loaded;
  const double duration_s = fleet.duration_s.value_or(setup.duration_s);
  const vessel::ShipIdentity ship{mmsi, name, call_sign};
  if (const ais::Validation v = ais::validate(vessel::static_voyage_data(ship, 0, 0)); !v) {
    spdlog::error("ship identity rejected: {}", v.error().message());
    return kBadInput;
  }
  const std::int64_t epoch_unix_ns = service::fleet_epoch_unix_ns(fleet);
  const std::int64_t command_timeout_ns = std::llround(command_timeout_s * 1e9);
  Shared shared;
  if (!latency_log_path.empty()) {
    shared.latency_log.open(latency_log_path, std::ios::out | std::ios::trunc);
    if (!shared.latency_log) {
      spdlog::error("--latency-log {} cannot be written", latency_log_path);
      return kBadInput;
    }
    shared.latency_log << "sequence_number,leader_report_time_ns,command_source_time_ns,"
                          "arrival_unix_ns,report_to_arrival_wall_ns\n";
  }
  std::unique_ptr<service::AuditLog> audit;
  try {
    audit = service::AuditLog::open(audit_log_path, "vessel", fleet.identity);
  } catch (const std::exception& e) {
    spdlog::error("start failed: --audit-log: {}", e.what());
    return kBadInput;
  }
  std::optional<ais::LocalNedFrame> frame;
  try {
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
    shared.twin.emplace(setup, mmsi, epoch_unix_ns, command_timeout_ns,
                        std::llround(ramp_down_s * 1e9));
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
  const double commit_lag_s = commit_lag_ms * 1e-3;
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} participant_profile={} "
      "time_scale={} rate_hz={} period_ns={} duration_s={} plant_rate_hz={} mmsi={} name=\"{}\" "
      "call_sign=\"{}\" origin_lat_deg={} origin_lon_deg={} command_timeout_s={} "
      "epoch_unix_ns={} thrust_limits={} command_topic={} state_topic={} static_topic={} "
      "audit_log={} log_level={}",
      scenario_arg, setup.scenario_id, joined(overrides), fleet.domain, profiles_file,
      participant_options.profile, fleet.time_scale, rate_hz, period_ns,
      duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled", setup.plant_rate_hz, mmsi,
      name, call_sign, fleet.origin_lat_deg, fleet.origin_lon_deg, command_timeout_s, epoch_unix_ns,
      setup.follower_thrust_limits ? "enabled" : "disabled", kCommandTopic, kStateTopic,
      kStaticTopic, audit_log_path.empty() ? "none" : audit_log_path, fleet.log_level);

  service::install_signal_handlers();

  Counts counts;
  std::string stop_reason = "duration";
  double last_t_s = 0.0;
  int code = kOk;
  std::optional<dds::ScaledClock> clock;
  try {
    clock.emplace(fleet.time_scale, service::unix_ns_time_point(epoch_unix_ns));
  } catch (const std::invalid_argument& e) {
    spdlog::error("clock rejected: {}", e.what());
    return kBadInput;
  }
  {
    // Judges every command on the Fast DDS listener thread, under the shared mutex.
    // The audit lines are written after the mutex is released.
    auto on_command = [&shared, &clock, &audit, epoch_unix_ns](const dds::ThrustCommand& msg,
                                                               const dds::SampleOrigin& origin) {
      const ais::ThrustCommand c = dds::to_plain(msg);
      const auto arrival = std::chrono::system_clock::now();
      const std::int64_t now_ns = clock->now_ns();
      std::optional<std::string> previous_origin;
      vessel::CommandVerdict v = vessel::CommandVerdict::kAccepted;
      {
        std::lock_guard<std::mutex> lock(shared.mutex);
        v = shared.twin->offer(c, now_ns);
        if (v == vessel::CommandVerdict::kAccepted) {
          previous_origin = shared.origin.on_applied(origin.writer_guid);
          if (previous_origin) {
            spdlog::warn(
                "command origin changed vessel_mmsi={} follower_id={} sequence_number={} "
                "from={} to={} (a new writer is in command)",
                c.vessel_mmsi, c.follower_id, c.sequence_number, *previous_origin,
                origin.writer_guid);
          }
        }
        judge_command(shared, c, v, arrival, now_ns, *clock, epoch_unix_ns);
      }
      if (previous_origin) {
        audit->write(service::AuditRecord{.event = "command_origin_changed",
                                          .topic = kCommandTopic,
                                          .mmsi = c.vessel_mmsi,
                                          .sequence_number = c.sequence_number,
                                          .source_time_ns = c.source_time_ns,
                                          .reason = {},
                                          .origin = origin.writer_guid,
                                          .detail = "from " + *previous_origin + " to " +
                                                    origin.writer_guid + " follower_id " +
                                                    std::to_string(c.follower_id)});
      }
      if (audit->enabled()) audit->write(command_record(c, v, origin, now_ns));
    };

    // ---- DDS (torn down by RAII at the end of this block, before the clock) ----------------
    std::optional<dds::Participant> participant;
    std::optional<StateWriter> state_out;
    std::optional<StaticWriter> static_out;
    std::optional<CommandReader> command_in;
    try {
      participant.emplace(participant_options);
      // Secure: the vessel's own partition; only its follower may publish commands there.
      const dds::Partitions own = participant->partition(dds::ship_partition(mmsi));
      state_out.emplace(*participant, kStateTopic, "own_ship_state_writer", own);
      static_out.emplace(*participant, kStaticTopic, "static_voyage_data_writer", own);
      command_in.emplace(*participant, kCommandTopic, "thrust_command_reader", own,
                         CommandReader::OriginCallback(on_command));
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }

    // Wakes the clock's sleeps once a signal came (stop() is not async-signal-safe, so the
    // handler only counts and this thread acts). Stops and joins when the block ends.
    std::jthread watcher = service::stop_clock_on_signal(*clock);

    const ais::StaticVoyageData voyage =
        vessel::static_voyage_data(ship, 0, clock->now_unix_ns() < 0 ? 0 : clock->now_unix_ns());
    if (static_out->write(dds::to_dds(voyage))) {
      ++counts.static_sent;
    } else {
      ++counts.write_failed;
      spdlog::warn("write failed topic={} sequence_number=0", kStaticTopic);
    }

    // Joining a fleet whose epoch has passed: the plant still starts at t = 0 (it catches up
    // at the first tick, with zero thrust), the first state is the next tick from now.
    const std::int64_t now0_ns = clock->now_ns();
    const std::int64_t k0 = now0_ns > 0 ? (now0_ns + period_ns - 1) / period_ns : 0;
    spdlog::info("waiting for the first thrust command (stale until then) first_t_s={:.3f}",
                 static_cast<double>(k0 * period_ns) * 1e-9);
    bool stale = true, in_reject_burst = false, in_write_burst = false;
    std::int64_t next_status_ns = kStatusPeriodNs;
    for (std::int64_t k = k0;; ++k) {
      const std::int64_t t_ns = k * period_ns;
      if (t_ns > end_ns) break;
      const double t_s = static_cast<double>(t_ns) * 1e-9;
      if (service::signal_count() > 0 || !clock->sleep_until_scenario(t_ns)) {
        stop_reason = "signal";
        break;
      }
      model::VesselState x;
      vessel::AppliedThrust thrust;
      vessel::CommandCounts commands;
      {
        std::lock_guard<std::mutex> lock(shared.mutex);
        // Commit the plant only up to a lag behind the tick: a command that arrives up to the
        // lag late (a busy host; at time scale 10 one control period is 1 ms of wall time)
        // still acts from its source time, as in the simulator. The state published for the
        // tick is the plant carried on to it with what is known now.
        shared.twin->advance_to(std::max(shared.twin->time_s(), t_s - commit_lag_s));
        x = shared.twin->predict_state_at(t_s);
        thrust = shared.twin->thrust_at(t_ns);
        commands = shared.twin->counts();
      }
      if (!x.eta_n.allFinite() || !x.nu_b.allFinite()) {
        spdlog::error("vessel state became non-finite t_s={} sequence_number={}", t_s, k);
        code = kNonFinite;
        stop_reason = "non_finite";
        break;
      }
      if (thrust.stale && !stale) {
        ++counts.stale_alarms;
        spdlog::warn(
            "alarm commands stale t_s={:.3f} command_timeout_s={} commands_accepted={}: thrust "
            "ramps to zero over thrust_ramp_down_s={}, navigation_status=2 (not under command) "
            "until a fresh command",
            t_s, command_timeout_s, commands.accepted, ramp_down_s);
      } else if (!thrust.stale && stale) {
        spdlog::info("commands fresh t_s={:.3f} commands_accepted={}", t_s, commands.accepted);
      }
      stale = thrust.stale;
      last_t_s = t_s;
      const auto seq = static_cast<std::uint64_t>(k);
      const ais::Result<ais::OwnShipState> state = ais::encode(
          vessel::own_ship_fix(x, *frame, mmsi, seq, epoch_unix_ns + t_ns, thrust.stale));
      const ais::Validation valid =
          state ? ais::validate(state.value()) : ais::Validation(state.error());
      if (!valid) {
        ++counts.states_rejected;
        if (!in_reject_burst) {
          spdlog::error("state rejected t_s={} sequence_number={} error=\"{}\" (not sent)", t_s, k,
                        valid.error().message());
        }
        in_reject_burst = true;
      } else {
        if (in_reject_burst) spdlog::info("states valid again t_s={}", t_s);
        in_reject_burst = false;
        if (state_out->write(dds::to_dds(state.value()))) {
          ++counts.states_sent;
          in_write_burst = false;
        } else {
          ++counts.write_failed;
          if (!in_write_burst) {
            spdlog::warn("write failed topic={} t_s={} sequence_number={}", kStateTopic, t_s, k);
          }
          in_write_burst = true;
        }
      }
      if (t_ns >= next_status_ns) {
        while (next_status_ns <= t_ns) next_status_ns += kStatusPeriodNs;
        spdlog::info(
            "status t_s={:.1f} states_sent={} commands_accepted={} commands_dropped={} "
            "stale={} saturated={} tau_x_n={:.3f} tau_y_n={:.3f} tau_n_nm={:.3f} "
            "north_m={:.3f} east_m={:.3f} heading_deg={:.2f} surge_mps={:.4f} "
            "writers_matched={} readers_matched={}",
            t_s, counts.states_sent, commands.accepted, commands.dropped(), thrust.stale,
            thrust.saturated, thrust.tau_b.x(), thrust.tau_b.y(), thrust.tau_b.z(), x.eta_n.x(),
            x.eta_n.y(), ais::ned_rad_to_compass_deg(x.eta_n.z()), x.nu_b.x(),
            command_in->stats().matched.load(), state_out->stats().matched.load());
      }
    }
  }
  vessel::CommandCounts commands;
  {
    std::lock_guard<std::mutex> lock(shared.mutex);
    commands = shared.twin->counts();
  }
  spdlog::info(
      "stopped reason={} t_s={:.3f} states_sent={} states_rejected={} write_failed={} "
      "static_sent={} commands_accepted={} commands_other_mmsi={} commands_non_finite={} "
      "commands_invalid={} commands_old={} commands_expired={} commands_other_follower={} "
      "stale_alarms={} latency_rows={} signals={}",
      stop_reason, last_t_s, counts.states_sent, counts.states_rejected, counts.write_failed,
      counts.static_sent, commands.accepted, commands.other_mmsi, commands.non_finite,
      commands.invalid, commands.old, commands.expired, commands.other_follower,
      counts.stale_alarms, shared.latency_rows, service::signal_count());
  spdlog::info("audit log={} lines_written={} lines_failed={} command_origin_changes={}",
               audit->path().empty() ? "none" : audit->path(), audit->written(),
               audit->write_failed(), shared.origin.changes());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_vessel(argc, argv); }
