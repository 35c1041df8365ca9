#include "services/common/fleet.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <sys/prctl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <stdexcept>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"

namespace alongside::service {
namespace {

std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free int");
extern "C" void on_signal(int /*sig*/) { g_signals.fetch_add(1); }

/// How often the watcher looks at the counter (bounds the shutdown latency; no busy loop).
constexpr std::chrono::milliseconds kWatchPeriod{20};

}  // namespace

CLI::Validator positive_up_to(double max, const std::string& name) {
  return CLI::Validator(
      [max](std::string& in) -> std::string {
        double v = 0.0;
        try {
          std::size_t used = 0;
          v = std::stod(in, &used);
          if (used != in.size()) return "not a number: " + in;
        } catch (const std::exception&) {
          return "not a number: " + in;
        }
        if (!std::isfinite(v) || !(v > 0.0) || v > max) {
          return "must be in (0, " + std::to_string(max) + "], got " + in;
        }
        return {};
      },
      "(0, " + std::to_string(max) + "]", name);
}

void add_fleet_options(CLI::App& app, FleetOptions& o, const std::string& default_profiles_file) {
  app.add_option("--domain", o.domain, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--profiles", o.profiles,
                 "Fast DDS XML profiles file (default: $FASTDDS_DEFAULT_PROFILES_FILE, else " +
                     default_profiles_file + ")");
  app.add_option("--time-scale", o.time_scale,
                 "Scenario seconds per wall second on the shared scaled clock (10: ten times "
                 "faster than real time)")
      ->check(positive_up_to(dds::ScaledClock::kMaxTimeScale, "TIME_SCALE"))
      ->capture_default_str();
  app.add_option("--duration-s", o.duration_s,
                 "Scenario seconds to run, then exit 0 (default: the scenario's duration_s; 0: "
                 "until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--epoch-unix-ns", o.epoch_unix_ns,
                 "Wall-clock instant of scenario time 0, ns since the Unix epoch, shared by the "
                 "fleet so all processes agree on scenario time (default: now at start)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--origin-lat-deg", o.origin_lat_deg,
                 "WGS84 latitude of the local NED origin (the scenario's N = E = 0), deg "
                 "(default: off Trondheim)")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  app.add_option("--origin-lon-deg", o.origin_lon_deg,
                 "WGS84 longitude of the local NED origin, deg (default: off Trondheim)")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_option("--fault-profile", o.fault_profile,
                 "Fault-injection profile (.pbtxt, docs/fault_injection.md) for this process's "
                 "DDS participant (default: $ALONGSIDE_FAULT_PROFILE, else none)")
      ->check(CLI::ExistingFile);
  add_security_options(app, o);
}

void add_security_options(CLI::App& app, FleetOptions& o) {
  app.add_option("--security-dir", o.security_dir,
                 "DDS Security: the fleet's PKI directory (deploy/security/make-pki.sh; "
                 "docs/security.md) with identity_ca.pem, permissions_ca.pem, governance.p7s "
                 "and identities/<identity>/ (default: $ALONGSIDE_SECURITY_DIR)")
      ->envname("ALONGSIDE_SECURITY_DIR");
  app.add_option("--identity", o.identity,
                 "DDS Security: this process's identity, identities/<identity>/ in the "
                 "security directory ($ALONGSIDE_IDENTITY)")
      ->envname("ALONGSIDE_IDENTITY")
      ->capture_default_str();
  app.add_flag("--insecure", o.insecure,
               "Run WITHOUT DDS Security (no authentication, access control or encryption: "
               "anyone on the network can read, pose as a ship or command one); only for labs "
               "and tests, shown in red on the console ($ALONGSIDE_INSECURE=1)")
      ->envname("ALONGSIDE_INSECURE");
}

void log_security_mode(const FleetOptions& o) {
  if (o.insecure && o.security_dir.empty()) {  // both: the DDS start refuses it
    spdlog::warn(
        "dds security OFF (--insecure or ALONGSIDE_INSECURE=1): no authentication, access "
        "control or encryption on this participant");
  }
}

std::int64_t fleet_epoch_unix_ns(const FleetOptions& o) {
  return o.epoch_unix_ns.value_or(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                      std::chrono::system_clock::now().time_since_epoch())
                                      .count());
}

std::chrono::system_clock::time_point unix_ns_time_point(std::int64_t unix_ns) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::nanoseconds(unix_ns)));
}

void read_fleet_environment(CLI::App& app) {
  app.get_option("--domain")->envname("ALONGSIDE_DOMAIN");
  app.get_option("--profiles")->envname("ALONGSIDE_PROFILES");
  app.get_option("--time-scale")->envname("ALONGSIDE_TIME_SCALE");
  app.get_option("--duration-s")
      ->envname("ALONGSIDE_DURATION_S")
      ->description(
          "Scenario seconds to run, then exit 0 (default: 0, until SIGINT/SIGTERM; "
          "$ALONGSIDE_DURATION_S under alongside-fleet)");
  app.get_option("--epoch-unix-ns")->envname("ALONGSIDE_EPOCH_UNIX_NS");
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ",") + s;
  return out.empty() ? "none" : out;
}

void tune_wakeups() {
  // The default 50 us timer slack lets every timed wait (the scaled clock's sleeps) end up to
  // 50 us late; the fleet's processes wake on shared instants and hand samples on at once.
  (void)::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
}

void start_logging(const std::string& name, const std::string& level) {
  tune_wakeups();
  auto logger = spdlog::stderr_color_mt(name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %n: %v");
  spdlog::set_level(spdlog::level::from_str(level));
}

std::optional<sim::SimulationSetup> load_ship_scenario(const std::string& scenario_arg,
                                                       const std::vector<std::string>& overrides,
                                                       const std::string& no_ships_reason) {
  sim::SimulationSetup setup;
  try {
    setup = sim::setup_from_config(config::load_scenario(scenario_arg, overrides));
  } catch (const config::ConfigError& e) {
    spdlog::error("scenario rejected: {}", e.what());
    return std::nullopt;
  } catch (const std::invalid_argument& e) {
    spdlog::error("scenario {} rejected: {}", scenario_arg, e.what());
    return std::nullopt;
  }
  if (setup.scenario_id.empty()) setup.scenario_id = scenario_arg;
  if (setup.manipulator) {
    spdlog::error("scenario {} rejected: a manipulator scenario has {}", setup.scenario_id,
                  no_ships_reason);
    return std::nullopt;
  }
  return setup;
}

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

int signal_count() { return g_signals.load(); }

std::jthread stop_clock_on_signal(dds::ScaledClock& clock) {
  return std::jthread([&clock](std::stop_token stop) {
    while (!stop.stop_requested()) {
      if (g_signals.load() > 0) {
        clock.stop();
        return;
      }
      std::this_thread::sleep_for(kWatchPeriod);
    }
  });
}

}  // namespace alongside::service
