// alongside-follower's options (follower_options.h), shared by the live follower and --rerun.
#include "services/follower/follower_options.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "services/common/audit.h"

namespace alongside::follower {

using service::joined;
using service::positive_up_to;

void add_follower_options(CLI::App& app, FollowerOptions& o,
                          const std::string& default_profiles_file) {
  app.add_option("--config", o.scenario_arg,
                 "Scenario: builtin id (" + joined(config::builtin_scenario_ids()) +
                     ") or a .pbtxt/.json file, as for alongside-sim; coordination, reference, "
                     "follower model and control rate are used")
      ->capture_default_str();
  app.add_option("--set", o.overrides,
                 "Override one scenario field, e.g. --set reference.distance_m=2 (repeatable; "
                 "see alongside-sim --help-config)");
  o.fleet.identity = "follower";
  service::add_fleet_options(app, o.fleet, default_profiles_file);
  app.add_option("--rate-hz", o.rate_opt,
                 "Control rate, per scenario second (default: the scenario's control_rate_hz)")
      ->check(positive_up_to(1000.0, "RATE"));
  app.add_option("--leader-mmsi", o.leader_mmsi, "The leader's MMSI, 9 digits")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--vessel-mmsi", o.vessel_mmsi, "The own (supply) vessel's MMSI, 9 digits")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--leader-link", o.leader_link,
                 "fleet (the leader's 10 Hz reports: profile position_report_reader, 200 ms "
                 "deadline) or ais (AIS-rate reports, e.g. through alongside-ais: profile "
                 "ais_leader_position_report_reader, 12 s deadline; defaults --coast-after-s 15, "
                 "--safe-after-s 40, --position-tolerance-m 10 unless given)")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, LeaderLink>{{"fleet", LeaderLink::kFleet},
                                                                    {"ais", LeaderLink::kAis}},
                                  CLI::ignore_case))
      ->default_str("fleet");
  app.add_option("--status-rate-hz", o.status_rate_hz,
                 "CoordinationStatus rate, per scenario second")
      ->check(positive_up_to(1000.0, "RATE"))
      ->capture_default_str();
  app.add_option("--command-valid-wall-ms", o.command_valid_wall_ms,
                 "Least validity of a ThrustCommand in wall-clock ms (the window is the larger of "
                 "3 control periods and this, in scenario time this times --time-scale)")
      ->check(positive_up_to(10'000.0, "MS"))
      ->capture_default_str();
  app.add_option("--report-grace-ms", o.report_grace_ms,
                 "Wall-clock ms a control step waits for a leader report that is due at its "
                 "time (reports and steps share the scenario clock), at most half a control "
                 "period; 0: never wait")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--between-samples", o.between,
                 "Control steps between samples: extrapolate (dead-reckon the leader's reports, "
                 "for at most 2 report intervals, and the own fix to the step's time) or hold "
                 "(the thesis's discrete form: a report is used once, the scheme predicts in "
                 "between; loses t3.3's formation with 10 Hz reports)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, BetweenSamples>{{"extrapolate", BetweenSamples::kExtrapolate},
                                                {"hold", BetweenSamples::kHold}},
          CLI::ignore_case))
      ->default_str("extrapolate");
  app.add_option("--future-tolerance-s", o.limits.future_tolerance_s,
                 "Drop a sample stamped more than this (scenario s) ahead of this process's now")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--max-sample-age-s", o.limits.max_age_s,
                 "Drop a leader report, own-ship state or setpoint stamped more than this "
                 "(scenario s) before this process's now (too_old: a replay of recorded "
                 "samples), also when nothing newer came yet; at least 1 s of wall time "
                 "(times --time-scale); --leader-link ais: 15 unless given")
      ->check(positive_up_to(86400.0, "S"))
      ->capture_default_str();
  app.add_option("--leader-max-speed-mps", o.limits.leader_max_speed_mps,
                 "Leader speed bound: a report implying more is an outlier (dropped, counted)")
      ->check(positive_up_to(1000.0, "MPS"))
      ->capture_default_str();
  app.add_option("--leader-max-accel-mps2", o.limits.leader_max_accel_mps2,
                 "Leader acceleration bound: a report further off its dead-reckoned track than "
                 "0.5 a dt^2 + --position-tolerance-m is an outlier")
      ->check(positive_up_to(100.0, "MPS2"))
      ->capture_default_str();
  app.add_option("--position-tolerance-m", o.limits.position_tolerance_m,
                 "Position error the leader's reports may have (GNSS, quantization), m")
      ->check(positive_up_to(1e4, "M"))
      ->capture_default_str();
  app.add_option("--reanchor-after", o.limits.reanchor_after,
                 "Consecutive mutually consistent outliers that re-anchor the leader's track")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--coast-after-s", o.modes.coast_after_s,
                 "Report age (scenario s) after which the follower is COASTING (predicting without "
                 "correction)")
      ->capture_default_str();
  app.add_option("--safe-after-s", o.modes.safe_after_s,
                 "Report age (scenario s) after which it declares SAFE and applies --safe-policy; "
                 "also how long the leader is dead-reckoned on its newest report")
      ->capture_default_str();
  app.add_option("--safe-policy", o.modes.safe_policy,
                 "In SAFE: break_away (the station glides out to --break-away-distance-m), hold "
                 "(keep the station; both from the leader on its last course and speed) or "
                 "slow_down (thrust to zero over --slow-down-s, then no commands: the vessel's "
                 "stale alarm; the vessel drifts while the leader manoeuvres)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, SafePolicy>{{"hold", SafePolicy::kHold},
                                            {"slow_down", SafePolicy::kSlowDown},
                                            {"break_away", SafePolicy::kBreakAway}},
          CLI::ignore_case))
      ->default_str("break_away");
  app.add_option("--slow-down-s", o.modes.slow_down_s,
                 "slow_down: scenario s over which the thrust ramps to zero")
      ->capture_default_str();
  app.add_option("--break-away-distance-m", o.modes.break_away_distance_m,
                 "break_away: station distance in SAFE, m (0: three times the station's)")
      ->capture_default_str();
  app.add_option("--rejoin-ramp-s", o.modes.rejoin_ramp_s,
                 "REJOINING: scenario s over which the thrust blends from the last command to the "
                 "scheme's (no spike when reports return)")
      ->capture_default_str();
  app.add_option("--rejoin-error-m", o.modes.rejoin_error_m,
                 "REJOINING ends (COORDINATING) once |e| stays under this, m ...")
      ->capture_default_str();
  app.add_option("--rejoin-hold-s", o.modes.rejoin_hold_s, "... for this many scenario s")
      ->capture_default_str();
  app.add_flag(
      "--start-standby", o.station_options.start_standby,
      "Start broken away: the station at the break-away distance (--break-away-distance-m, "
      "0: three times the scenario's), the scenario's station kept; the follower "
      "approaches it only on an operator's StationSetpoint with action APPROACH");
  app.add_option("--switch-ramp-s", o.station_options.switch_ramp_s,
                 "Operator scheme switch (action SWITCH_SCHEME): scenario s over which the thrust "
                 "cross-fades from the outgoing scheme (still stepped) to the incoming one, "
                 "restarted from the measurements; 0: at once")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--switch-config", o.switch_config,
                 "Scenario (builtin id or file) naming the other scheme, same feedback: its "
                 "coordination gains, estimator and acceleration feedforward are used when an "
                 "operator switches to that scheme (default: the running scenario's gains; the "
                 "thesis tunes each scheme apart, e.g. t5.2's for t5.1)");
  service::add_audit_option(app, o.audit_log);
  app.add_option("--pairs", o.pairs_file,
                 "Run several coordination pairs in this one follower (issue 10): FILE lists "
                 "them in protobuf text format (services/follower/pairs.proto: per pair a name, "
                 "leader_mmsi, vessel_mmsi, leader_source report or vessel (a convoy: another "
                 "vessel's OwnShipState leads), config and set on top of --config / --set; "
                 "min_separation_m between the vessels of pairs with one leader). Excludes "
                 "--leader-mmsi, --vessel-mmsi and --rerun; every other option applies to "
                 "every pair")
      ->check(CLI::ExistingFile)
      ->type_name("FILE");
}

void add_rerun_options(CLI::App& app, RerunOptions& o) {
  app.add_option("--rerun", o.log,
                 "Offline re-run instead of the live follower: read the MCAP log LOG "
                 "(alongside-record; a rotated set: its directory or stem), feed the recorded "
                 "leader reports, own-ship states and setpoints to the control step as the "
                 "recorded ThrustCommands of --vessel-mmsi say it had them, and compare the "
                 "thrust; prints a table, exit 0 when within --rerun-tolerance-n, 3 when not. "
                 "Every other option as for the live follower (the recorded run's)")
      ->type_name("LOG");
  app.add_option("--rerun-tolerance-n", o.tolerance_n,
                 "--rerun: an axis agrees when |rerun - recorded| <= X max(1, |recorded|) "
                 "(N, N m for the moment: absolute below 1, relative above)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  app.add_option(
         "--rerun-json", o.json,
         "--rerun: also write the comparison as JSON to FILE ('-': stdout, the table then goes "
         "to stderr)")
      ->type_name("FILE");
}

const char* report_profile(LeaderLink link) {
  return link == LeaderLink::kAis ? "ais_leader_position_report_reader" : "position_report_reader";
}

std::optional<FollowerConfig> make_follower_config(const CLI::App& app, const FollowerOptions& o,
                                                   std::uint32_t follower_id) {
  FollowerConfig c;
  c.modes = o.modes;
  c.limits = o.limits;
  if (o.leader_link == LeaderLink::kAis) {
    if (app.count("--coast-after-s") == 0) c.modes.coast_after_s = kAisCoastAfterS;
    if (app.count("--safe-after-s") == 0) c.modes.safe_after_s = kAisSafeAfterS;
    if (app.count("--position-tolerance-m") == 0) {
      c.limits.position_tolerance_m = kAisPositionToleranceM;
    }
    if (app.count("--max-sample-age-s") == 0) c.limits.max_age_s = kAisMaxSampleAgeS;
  }
  c.limits.max_age_s = std::max(c.limits.max_age_s, kMinSampleAgeWallS * o.fleet.time_scale);
  std::optional<sim::SimulationSetup> loaded =
      service::load_ship_scenario(o.scenario_arg, o.overrides, "no vessels");
  if (!loaded) return std::nullopt;
  c.setup = std::move(*loaded);
  c.station_options = o.station_options;
  if (!o.switch_config.empty()) {
    c.station_options.switch_setup = service::load_ship_scenario(o.switch_config, {}, "no vessels");
    if (!c.station_options.switch_setup) return std::nullopt;
  }
  if (o.leader_mmsi == o.vessel_mmsi) {
    spdlog::error("identity rejected: --leader-mmsi and --vessel-mmsi are both {}", o.leader_mmsi);
    return std::nullopt;
  }
  c.ids = Identity{o.leader_mmsi, o.vessel_mmsi};
  c.follower_id = follower_id;
  c.between = o.between;
  const double rate_hz = o.rate_opt.value_or(c.setup.control_rate_hz);
  c.period_ns = std::llround(1e9 / rate_hz);
  c.valid_for_ns =
      command_valid_for_ns(c.period_ns, o.command_valid_wall_ms * 1e-3, o.fleet.time_scale);
  c.origin = ais::GeoPoint{o.fleet.origin_lat_deg, o.fleet.origin_lon_deg};
  return c;
}

}  // namespace alongside::follower
