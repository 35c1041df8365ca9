// alongside-monitor: watches the whole fleet. Subscribes to all six topics over Fast DDS and
// turns what it hears into a machine-readable JSON Lines status stream (--status-out) and a live
// terminal summary (--display):
//
//   in  alongside/position_report      PositionReport (leader; the vessel's own AIS),
//   position_report_reader in  alongside/static_voyage_data   StaticVoyageData (names),
//   static_voyage_data_reader in  alongside/own_ship_state       OwnShipState of the vessel,
//   own_ship_state_reader in  alongside/thrust_command       ThrustCommand for the vessel,
//   thrust_command_reader in  alongside/coordination_status  CoordinationStatus for the vessel,
//   coordination_status_reader in  alongside/station_setpoint     StationSetpoint for the vessel,
//   station_setpoint_reader
//
//   alongside-monitor [--config SCENARIO] [--set path=value ...] [--domain N] [--profiles FILE]
//                     [--time-scale X] [--epoch-unix-ns NS] [--duration-s S]
//                     [--origin-lat-deg D] [--origin-lon-deg D] [--log-level L]
//                     [--leader-mmsi N] [--vessel-mmsi N] [--status-out PATH|-]
//                     [--status-period-s S] [--steady-from-s S] [--display auto|on|off]
//                     [--stale-after-s S] [--min-separation-m M]
//
// A thin shell (style.md): every sample goes through monitor::MonitorCore
// (services/monitor/monitor_core.h: validate, expected MMSIs, sequence gaps, bursts, the
// monitor's own formation measurement, alarms); this file only wires DDS, the scaled clock,
// spdlog and the two outputs. The scenario (--config, --set) gives the station reference used
// until a CoordinationStatus says which one is in force; nothing else of it is used. The
// monitor runs until SIGINT/SIGTERM, or until scenario time --duration-s if given (> 0).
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
//                    periods), alive_writers (matched writers alive now)}
//   rejected_total   sum of rejected + unexpected_mmsi over the topics
//   leader           null | {mmsi, name (StaticVoyageData, or null), north_m, east_m,
//                    heading_rad, sog_mps (each null if n/a), at_t_s (report source time)}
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
//                    saturation_fraction, age_s (t - its source time)}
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
//   alarms           [{kind, detail}] active now: second_follower (two follower_ids for the
//                    vessel within 5 s), unexpected_mmsi (heard within 5 s), invalid_samples
//                    (in the last status period), report_gap (leader report age >
//                    --stale-after-s, or none yet that long after start), commands_stale
//                    (vessel not under command), follower_safe (follower mode safe),
//                    separation_low (newest separation < --min-separation-m)
// See docs/monitor.md for an example.
//
// Logs (spdlog, stderr): start line, each invalid burst (topic, MMSI, sequence number, field and
// value) and its end, each unexpected MMSI once, each new follower (error if a second one),
// alarms raised and cleared, and a final "stopped ..." line.
//
// Exit codes: 0 stopped by SIGINT/SIGTERM or --duration-s reached (after the final line); 1 bad
// command line or scenario, --status-out not writable, or DDS failed at start (the message
// names what).

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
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
#include "common/sim/simulation.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/monitor/monitor_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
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

  monitor::Snapshot snapshot() {
    std::lock_guard<std::mutex> lock(mutex_);
    return core_.snapshot(clock_.now_unix_ns());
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

}  // namespace

int run_monitor(int argc, char** argv) {
  CLI::App app{
      "alongside-monitor: subscribes to every Alongside topic (position_report, "
      "static_voyage_data, own_ship_state, thrust_command, coordination_status, "
      "station_setpoint), validates and counts every sample, measures the formation error "
      "itself, raises alarms, and writes a JSON Lines status stream (--status-out) and a live "
      "terminal summary (--display)."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  std::uint32_t leader_mmsi = kDefaultLeaderMmsi;
  std::uint32_t vessel_mmsi = kDefaultVesselMmsi;
  std::string status_out_path;
  double status_period_s = 1.0;
  double steady_from_s = 0.0;
  std::string display = "auto";
  double stale_after_s = 1.0;
  std::optional<double> min_separation_opt;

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
                 "The expected supply vessel's MMSI, 9 digits (any other MMSI is unexpected)")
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-monitor", fleet.log_level);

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

  const std::int64_t epoch_unix_ns =
      fleet.epoch_unix_ns.value_or(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count());
  dds::ScaledClock clock(fleet.time_scale,
                         std::chrono::system_clock::time_point(
                             std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                 std::chrono::nanoseconds(epoch_unix_ns))));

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
  std::optional<Shared> shared;
  try {
    shared.emplace(config, clock);
  } catch (const std::invalid_argument& e) {  // FrameOriginError too
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }

  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} time_scale={} "
      "epoch_unix_ns={} duration_s={} leader_mmsi={} vessel_mmsi={} origin_lat_deg={} "
      "origin_lon_deg={} reference_distance_m={} reference_bearing_rad={} "
      "reference_heading_offset_rad={} status_out={} status_period_s={} steady_from_s={} "
      "display={} stale_after_s={} min_separation_m={} log_level={}",
      scenario_arg, loaded->scenario_id, joined(overrides), fleet.domain, profiles_file,
      fleet.time_scale, epoch_unix_ns,
      duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled", leader_mmsi, vessel_mmsi,
      fleet.origin_lat_deg, fleet.origin_lon_deg, loaded->reference.distance_m,
      loaded->reference.bearing_rad, loaded->reference.heading_offset_rad,
      status_out_path.empty() ? "none" : status_out_path, status_period_s, steady_from_s,
      show ? (tty ? "on_tty" : "on_plain") : "off", stale_after_s, config.min_separation_m,
      fleet.log_level);

  service::install_signal_handlers();

  const std::int64_t period_ns = std::llround(status_period_s * 1e9);
  // One wall second in scenario time: the display's refresh period.
  const std::int64_t display_period_ns = std::llround(fleet.time_scale * 1e9);
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  monitor::AlarmLog alarm_log;
  std::uint64_t lines = 0;
  std::string stop_reason = "duration";
  const auto redraw = [&](const monitor::Snapshot& s) {
    const std::string text = monitor::render_display(s, tty);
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
    try {
      participant.emplace(participant_options);
      position_in.emplace(*participant, service::topics::kPositionReport, "position_report_reader",
                          shared->handler<dds::PositionReport>());
      static_in.emplace(*participant, service::topics::kStaticVoyageData,
                        "static_voyage_data_reader", shared->handler<dds::StaticVoyageData>());
      own_in.emplace(*participant, service::topics::kOwnShipState, "own_ship_state_reader",
                     shared->handler<dds::OwnShipState>());
      command_in.emplace(*participant, service::topics::kThrustCommand, "thrust_command_reader",
                         shared->handler<dds::ThrustCommand>());
      status_in.emplace(*participant, service::topics::kCoordinationStatus,
                        "coordination_status_reader", shared->handler<dds::CoordinationStatus>());
      setpoint_in.emplace(*participant, service::topics::kStationSetpoint,
                          "station_setpoint_reader", shared->handler<dds::StationSetpoint>());
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }
    // Wakes the clock's sleeps once a signal came (the handler only counts).
    std::jthread watcher = service::stop_clock_on_signal(clock);
    const std::array<const dds::LinkStats*, monitor::kTopicCount> link_stats = {
        &position_in->stats(), &static_in->stats(), &own_in->stats(),
        &command_in->stats(),  &status_in->stats(), &setpoint_in->stats()};

    // Status lines on the epoch's grid: t_k = k * period.
    const std::int64_t now0 = clock.now_ns();
    std::int64_t next_status_ns = now0 > 0 ? (now0 + period_ns - 1) / period_ns * period_ns : 0;
    std::int64_t next_display_ns = show ? now0 : kNever;
    for (;;) {
      const std::int64_t wake_ns = std::min({next_status_ns, next_display_ns, end_ns});
      if (service::signal_count() > 0 || !clock.sleep_until_scenario(wake_ns)) {
        stop_reason = "signal";
        break;
      }
      const std::int64_t now_ns = clock.now_ns();
      if (now_ns >= end_ns) break;
      shared->set_link_stats(link_stats);
      const monitor::Snapshot s = shared->snapshot();
      emit(alarm_log.update(s.alarms));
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
      "rms_position_error_m={} max_position_error_m={} alarms={}{} signals={}",
      stop_reason, last.t_s, lines, last.rejected_total, last.formation_stats.samples,
      last.formation_stats.skipped, last.formation_stats.rms_position_error_m.value_or(0.0),
      last.formation_stats.max_position_error_m.value_or(0.0), last.alarms.size(), totals,
      service::signal_count());
  return kOk;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_monitor(argc, argv); }
