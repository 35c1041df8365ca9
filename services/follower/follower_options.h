#pragma once
// alongside-follower's command line (issue 8: shared by the live follower and its offline
// re-run, --rerun, so that a re-run takes the very same options): add_follower_options
// declares every option (CLI11, as the other services), make_follower_config turns the parsed
// values into the Coordinator's FollowerConfig. The options' meanings are in main.cc's header
// comment and in --help.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "services/common/fleet.h"
#include "services/follower/coordinator.h"
#include "services/follower/follower_core.h"

namespace alongside::follower {

/// --leader-link ais defaults (main.cc's header comment): report age before COASTING and before
/// SAFE, scenario s, and the reports' position error, m.
inline constexpr double kAisCoastAfterS = 15.0;
inline constexpr double kAisSafeAfterS = 40.0;
inline constexpr double kAisPositionToleranceM = 10.0;
/// --leader-link ais default of --max-sample-age-s: an AIS report's source time is its tag
/// block's (whole-second) receive time or the gateway's, and a shore feed may hold it up for
/// seconds; older than the coasting age it is of no use anyway.
inline constexpr double kAisMaxSampleAgeS = 15.0;
/// --max-sample-age-s is at least this much wall time (times --time-scale in scenario time), so
/// that on a scaled clock a loaded machine's scheduling does not age samples out (as
/// --command-valid-wall-ms for the commands).
inline constexpr double kMinSampleAgeWallS = 1.0;

/// Where the leader's reports come from: the fleet's 10 Hz leader, or AIS.
enum class LeaderLink { kFleet, kAis };

/// The parsed command line, as given.
struct FollowerOptions {
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  std::optional<double> rate_opt;  ///< --rate-hz; none: the scenario's control_rate_hz
  std::uint32_t leader_mmsi = service::kDefaultLeaderMmsi;
  std::uint32_t vessel_mmsi = service::kDefaultVesselMmsi;
  double status_rate_hz = 5.0;
  double command_valid_wall_ms = 100.0;
  double report_grace_ms = 5.0;
  BetweenSamples between = BetweenSamples::kExtrapolate;
  GateLimits limits;
  ModeConfig modes;
  StationOptions station_options;  ///< switch_setup: loaded from switch_config
  std::string switch_config;
  LeaderLink leader_link = LeaderLink::kFleet;
  /// --audit-log (service::add_audit_option): "" none, "-" stderr.
  std::string audit_log;
  /// --pairs FILE (issue 10, pairs.proto): several pairs in one follower; "": one pair from
  /// --leader-mmsi / --vessel-mmsi.
  std::string pairs_file;
};

/// The re-run's own options (--rerun LOG and what goes with it).
struct RerunOptions {
  std::string log;            ///< --rerun: empty: the live follower
  double tolerance_n = 1e-6;  ///< --rerun-tolerance-n (rerun.h: relative + absolute)
  std::string json;           ///< --rerun-json FILE, "-": stdout; empty: none
};

/// Declares every option of alongside-follower on `app`, bound to `o`.
/// @param default_profiles_file shown in --profiles' help.
void add_follower_options(CLI::App& app, FollowerOptions& o,
                          const std::string& default_profiles_file);
/// Declares --rerun, --rerun-tolerance-n and --rerun-json.
void add_rerun_options(CLI::App& app, RerunOptions& o);

/// The report reader's QoS profile for the leader link.
const char* report_profile(LeaderLink link);

/// The FollowerConfig of parsed options, after app.parse(): --leader-link ais defaults for the
/// options not given on `app`, --max-sample-age-s raised to kMinSampleAgeWallS of wall time, the
/// scenario (and --switch-config) loaded, identities checked, the control period and command
/// validity computed. Errors are logged (spdlog, naming the option or scenario field) and give
/// none: exit kBadInput.
/// @param follower_id the instance's id (the live follower: its pid).
std::optional<FollowerConfig> make_follower_config(const CLI::App& app, const FollowerOptions& o,
                                                   std::uint32_t follower_id);

}  // namespace alongside::follower
