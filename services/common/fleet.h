#pragma once
// What every fleet process (alongside-leader, -vessel, -follower, -monitor) shares at its
// edge: exit codes, topic names, the default identities and WGS84 origin, CLI validators,
// logging set-up, and the SIGINT/SIGTERM path (the handler only counts; a watcher thread
// wakes the scaled clock so the main loop ends cleanly).

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/scaled_clock.h"
#include "common/sim/simulation.h"

namespace alongside::service {

/// Exit codes: 0 done or signalled; 1 bad option, config or DDS start; 2 a non-finite state.
inline constexpr int kOk = 0;
inline constexpr int kBadInput = 1;
inline constexpr int kNonFinite = 2;

/// DDS topic names, one per IDL type.
namespace topics {
inline constexpr const char* kPositionReport = "alongside/position_report";
inline constexpr const char* kStaticVoyageData = "alongside/static_voyage_data";
inline constexpr const char* kOwnShipState = "alongside/own_ship_state";
inline constexpr const char* kThrustCommand = "alongside/thrust_command";
inline constexpr const char* kCoordinationStatus = "alongside/coordination_status";
inline constexpr const char* kStationSetpoint = "alongside/station_setpoint";
}  // namespace topics

/// Fictitious MMSIs (Norwegian MID 257), for simulation and tests only.
inline constexpr std::uint32_t kDefaultLeaderMmsi = 257'000'001;
inline constexpr std::uint32_t kDefaultVesselMmsi = 257'000'002;
/// The WGS84 origin of the local NED plane: Trondheimsfjorden, off Trondheim.
inline constexpr double kDefaultOriginLatDeg = 63.45;
inline constexpr double kDefaultOriginLonDeg = 10.38;

/// The options every fleet process takes (besides --config and --set).
struct FleetOptions {
  int domain = 0;
  std::string profiles;
  double time_scale = 1.0;
  std::optional<double> duration_s;
  std::optional<std::int64_t> epoch_unix_ns;
  double origin_lat_deg = kDefaultOriginLatDeg;
  double origin_lon_deg = kDefaultOriginLonDeg;
  std::string log_level = "info";
  /// Fault profile (.pbtxt, docs/fault_injection.md); empty: $ALONGSIDE_FAULT_PROFILE, else none.
  std::string fault_profile;
  /// DDS Security (issue 9, docs/security.md): the fleet's PKI directory (make-pki.sh) and
  /// this process's identity in it (identities/<identity>/); or insecure, explicitly. Set
  /// `identity` to the process's default identity before add_fleet_options().
  std::string security_dir;
  std::string identity;
  bool insecure = false;
};

/// Registers --domain, --profiles, --time-scale, --duration-s, --epoch-unix-ns,
/// --origin-lat-deg, --origin-lon-deg, --log-level, --fault-profile and the security options
/// (add_security_options) on `app`, bound to `o`.
/// @param default_profiles_file shown as the fallback of --profiles.
void add_fleet_options(CLI::App& app, FleetOptions& o, const std::string& default_profiles_file);

/// Registers --security-dir (env ALONGSIDE_SECURITY_DIR), --identity (ALONGSIDE_IDENTITY,
/// default o.identity) and --insecure (ALONGSIDE_INSECURE=1) on `app`, bound to `o`. One of
/// --security-dir and --insecure is needed; the DDS start refuses neither and both.
void add_security_options(CLI::App& app, FleetOptions& o);

/// Logs the security mode at start: "dds security: on identity=..." at info, or
/// "dds security OFF (--insecure)..." at warn, so an insecure process is never quiet about it.
void log_security_mode(const FleetOptions& o);

/// For processes alongside-fleet starts as kind OTHER (traffic, the AIS gateway), which get the
/// shared clock and domain in the environment: --domain, --profiles, --time-scale, --duration-s
/// and --epoch-unix-ns also read $ALONGSIDE_DOMAIN, $ALONGSIDE_PROFILES, $ALONGSIDE_TIME_SCALE,
/// $ALONGSIDE_DURATION_S and $ALONGSIDE_EPOCH_UNIX_NS. Call after add_fleet_options().
void read_fleet_environment(CLI::App& app);

/// The fleet's epoch (scenario time 0), ns since the Unix epoch: --epoch-unix-ns, else now.
std::int64_t fleet_epoch_unix_ns(const FleetOptions& o);
/// unix_ns as a system_clock time point (dds::ScaledClock's epoch).
std::chrono::system_clock::time_point unix_ns_time_point(std::int64_t unix_ns);

/// A CLI11 check: a finite number in (0, max].
CLI::Validator positive_up_to(double max, const std::string& name);

/// "a,b,c", or "none" for an empty list (for key=value log lines).
std::string joined(const std::vector<std::string>& items);

/// Sets this process's timer slack to 1 ns (prctl PR_SET_TIMERSLACK) so timed waits end on
/// time rather than up to 50 us late; start_logging() calls it, as every fleet process does.
void tune_wakeups();

/// spdlog to stderr as "<ISO time> <level> <name>: <message>" at `level`; calls tune_wakeups().
void start_logging(const std::string& name, const std::string& level);

/// Loads the scenario (builtin id or file, with --set overrides) for a ship process. Errors are
/// logged with file, line and field ("scenario rejected: ..."), and so is a manipulator
/// scenario, which has no ships (`no_ships_reason` says what is missing, e.g. "no leader
/// ship"). @return the setup, or nullopt after logging (exit kBadInput).
std::optional<sim::SimulationSetup> load_ship_scenario(const std::string& scenario_arg,
                                                       const std::vector<std::string>& overrides,
                                                       const std::string& no_ships_reason);

/// Installs the SIGINT/SIGTERM handler (it only increments a lock-free counter).
void install_signal_handlers();
/// Signals received so far.
int signal_count();
/// A thread that calls clock.stop() once a signal has come (stop() is not async-signal-safe,
/// so the handler cannot); it ends with the returned jthread (stop request + join).
std::jthread stop_clock_on_signal(dds::ScaledClock& clock);

}  // namespace alongside::service
