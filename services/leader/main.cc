// alongside-leader: simulates the main ship (the leader) under its own autopilot on the
// scenario's manoeuvre plan and publishes what its AIS transponder would, over Fast DDS:
//
//   alongside/position_report     PositionReport (AIS class A, message 1) at --rate-hz,
//                                 profile position_report_writer (best effort, deadline)
//   alongside/static_voyage_data  StaticVoyageData (message 5) once at start (nothing in it
//                                 changes while the process runs), profile
//                                 static_voyage_data_writer (transient local: late joiners
//                                 get it)
//
//   alongside-leader [--config SCENARIO] [--set path=value ...] [--domain N] [--profiles FILE]
//                    [--time-scale X] [--rate-hz HZ] [--duration-s S] [--mmsi N] [--name S]
//                    [--call-sign S] [--origin-lat-deg D] [--origin-lon-deg D] [--log-level L]
//                    [--epoch-unix-ns NS]
//
// A thin shell (style.md): config -> LeaderTwin (services/leader/leader_core.h, the same plant
// and autopilot as sim::run) -> position_fix() -> ais::encode / validate -> DDS. Report k is
// the state at scenario time t_k = k / rate_hz, stamped source_time_ns = epoch + t_k on the
// ScaledClock, with sequence_number k (so a gap is a sample not sent).
//
// Exit codes: 0 finished (--duration-s reached) or stopped by SIGINT/SIGTERM; 1 bad command
// line, scenario or identity, or DDS failed at start (the message names what); 2 the leader's
// state became non-finite (never expected).

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <limits>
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
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/leader/leader_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

/// Wall time before a report's instant at which the leader stops sleeping and polls the clock.
constexpr std::chrono::microseconds kPublishSpin{200};

using service::joined;
using service::kBadInput;
using service::kDefaultOriginLatDeg;
using service::kDefaultOriginLonDeg;
using service::kNonFinite;
using service::kOk;
using service::positive_up_to;

constexpr const char* kPositionTopic = service::topics::kPositionReport;
constexpr const char* kStaticTopic = service::topics::kStaticVoyageData;

/// Defaults. The MMSI is fictitious (Norwegian MID 257), for simulation and tests only.
constexpr std::uint32_t kDefaultMmsi = service::kDefaultLeaderMmsi;
/// The WGS84 origin of the local NED plane: Trondheimsfjorden, off Trondheim.
/// Scenario seconds between status lines.
constexpr std::int64_t kStatusPeriodNs = 10'000'000'000;

using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

/// What the loop did, for the status and final lines.
struct Counts {
  std::uint64_t reports_sent = 0;
  std::uint64_t reports_rejected = 0;  ///< failed encode/validate (never expected)
  std::uint64_t write_failed = 0;      ///< Fast DDS refused the sample
  std::uint64_t static_sent = 0;
};

}  // namespace

int run_leader(int argc, char** argv) {
  CLI::App app{
      "alongside-leader: simulates the main ship under its autopilot on a scenario's leader plan "
      "and publishes its AIS PositionReport (topic alongside/position_report) and "
      "StaticVoyageData (alongside/static_voyage_data) over Fast DDS."};
  std::string scenario_arg = "t5.1";
  std::vector<std::string> overrides;
  service::FleetOptions fleet;
  fleet.identity = "leader";
  double rate_hz = 10.0;
  std::uint32_t mmsi = kDefaultMmsi;
  std::string name = "ALONGSIDE LEADER";
  std::string call_sign = "LEADER1";

  app.add_option("--config", scenario_arg,
                 "Scenario: builtin id (" + joined(config::builtin_scenario_ids()) +
                     ") or a .pbtxt/.json file, as for alongside-sim; the leader part is used")
      ->capture_default_str();
  app.add_option("--set", overrides,
                 "Override one scenario field, e.g. --set leader.plan[0].sine.speed_m_s=0.2 "
                 "(repeatable; see alongside-sim --help-config)");
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  app.add_option("--rate-hz", rate_hz, "PositionReport rate, per scenario second")
      ->check(positive_up_to(1000.0, "RATE"))
      ->capture_default_str();
  app.add_option("--mmsi", mmsi, "The leader's MMSI, 9 digits (default: a fictitious test MMSI)")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--name", name,
                 "Ship name in StaticVoyageData: <= 20 characters of the AIS six-bit set "
                 "(upper case, digits, space, punctuation)")
      ->capture_default_str();
  app.add_option("--call-sign", call_sign,
                 "Call sign in StaticVoyageData: <= 7 characters of the AIS six-bit set")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-leader", fleet.log_level);

  // ---- config ------------------------------------------------------------------------------
  const std::optional<sim::SimulationSetup> loaded =
      service::load_ship_scenario(scenario_arg, overrides, "no leader ship");
  if (!loaded) return kBadInput;
  const sim::SimulationSetup& setup = *loaded;
  const double duration_s = fleet.duration_s.value_or(setup.duration_s);
  const leader::ShipIdentity ship{mmsi, name, call_sign};
  if (const ais::Validation v = ais::validate(leader::static_voyage_data(ship, 0, 0)); !v) {
    spdlog::error("ship identity rejected: {}", v.error().message());
    return kBadInput;
  }
  std::optional<ais::LocalNedFrame> frame;
  std::optional<leader::LeaderTwin> twin;
  try {
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
    twin.emplace(setup);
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
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  spdlog::info(
      "start config={} scenario={} overrides={} domain={} profiles={} participant_profile={} "
      "time_scale={} rate_hz={} period_ns={} duration_s={} plant_rate_hz={} mmsi={} name=\"{}\" "
      "call_sign=\"{}\" origin_lat_deg={} origin_lon_deg={} position_topic={} static_topic={} "
      "log_level={}",
      scenario_arg, setup.scenario_id, joined(overrides), fleet.domain, profiles_file,
      participant_options.profile, fleet.time_scale, rate_hz, period_ns,
      duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled", setup.plant_rate_hz, mmsi,
      name, call_sign, fleet.origin_lat_deg, fleet.origin_lon_deg, kPositionTopic, kStaticTopic,
      fleet.log_level);

  service::install_signal_handlers();

  Counts counts;
  std::string stop_reason = "duration";
  double last_t_s = 0.0;
  int code = kOk;
  {
    // ---- outputs (torn down by RAII at the end of this block) -------------------------------
    std::optional<dds::Participant> participant;
    std::optional<PositionWriter> position_out;
    std::optional<StaticWriter> static_out;
    try {
      participant.emplace(participant_options);
      // Secure: in the leader's own partition, the only one its permissions let it publish in.
      const dds::Partitions own = participant->partition(dds::ship_partition(mmsi));
      position_out.emplace(*participant, kPositionTopic, "position_report_writer", own);
      static_out.emplace(*participant, kStaticTopic, "static_voyage_data_writer", own);
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }

    dds::ScaledClock clock(fleet.time_scale,
                           service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
    const std::int64_t epoch_unix_ns = clock.now_unix_ns() - clock.now_ns();
    // Wakes the clock's sleeps once a signal came (stop() is not async-signal-safe, so the
    // handler only counts and this thread acts). Stops and joins when the block ends.
    std::jthread watcher = service::stop_clock_on_signal(clock);

    const ais::StaticVoyageData voyage = leader::static_voyage_data(ship, 0, epoch_unix_ns);
    if (static_out->write(dds::to_dds(voyage))) {
      ++counts.static_sent;
    } else {
      ++counts.write_failed;
      spdlog::warn("write failed topic={} sequence_number=0", kStaticTopic);
    }

    bool in_reject_burst = false, in_write_burst = false;
    // Joining a fleet whose epoch has passed (a restart, say): the ship has sailed on since t = 0
    // on its plan; the first report is the next one due from now, not a burst of stale ones.
    const std::int64_t now0_ns = clock.now_ns();
    const std::int64_t k0 = now0_ns > 0 ? (now0_ns + period_ns - 1) / period_ns : 0;
    if (k0 > 0) {
      spdlog::warn("joined late t_s={:.3f}: reports before it are not sent, first_t_s={:.3f}",
                   static_cast<double>(now0_ns) * 1e-9, static_cast<double>(k0 * period_ns) * 1e-9);
    }
    std::int64_t next_status_ns = (k0 * period_ns / kStatusPeriodNs + 1) * kStatusPeriodNs;
    for (std::int64_t k = k0;; ++k) {
      const std::int64_t t_ns = k * period_ns;
      if (t_ns > end_ns) break;
      const double t_s = static_cast<double>(t_ns) * 1e-9;
      // Integrate first, then wait for the report time, so the sample leaves on time.
      const model::VesselState x = twin->state_at(t_s);
      if (!x.eta_n.allFinite() || !x.nu_b.allFinite()) {
        spdlog::error("leader state became non-finite t_s={} sequence_number={}", t_s, k);
        code = kNonFinite;
        stop_reason = "non_finite";
        break;
      }
      // Stamped with the instant it is due, so it should leave then, not a timer wake-up late.
      if (service::signal_count() > 0 || !clock.sleep_until_scenario_precise(t_ns, kPublishSpin)) {
        stop_reason = "signal";
        break;
      }
      last_t_s = t_s;
      const auto seq = static_cast<std::uint64_t>(k);
      const ais::Result<ais::PositionReport> report =
          ais::encode(leader::position_fix(x, *frame, mmsi, seq, epoch_unix_ns + t_ns));
      const ais::Validation valid =
          report ? ais::validate(report.value()) : ais::Validation(report.error());
      if (!valid) {
        ++counts.reports_rejected;
        if (!in_reject_burst) {
          spdlog::error("report rejected t_s={} sequence_number={} error=\"{}\" (not sent)", t_s, k,
                        valid.error().message());
        }
        in_reject_burst = true;
      } else {
        if (in_reject_burst) spdlog::info("reports valid again t_s={}", t_s);
        in_reject_burst = false;
        if (position_out->write(dds::to_dds(report.value()))) {
          ++counts.reports_sent;
          in_write_burst = false;
        } else {
          ++counts.write_failed;
          if (!in_write_burst) {
            spdlog::warn("write failed topic={} t_s={} sequence_number={}", kPositionTopic, t_s, k);
          }
          in_write_burst = true;
        }
      }
      if (t_ns >= next_status_ns) {
        next_status_ns += kStatusPeriodNs;
        const Eigen::Vector3d eta_dot_n = x.eta_dot_n();
        spdlog::info(
            "status t_s={:.1f} reports_sent={} reports_rejected={} write_failed={} "
            "readers_matched={} north_m={:.3f} east_m={:.3f} heading_deg={:.2f} "
            "speed_mps={:.4f}",
            t_s, counts.reports_sent, counts.reports_rejected, counts.write_failed,
            position_out->stats().matched.load(), x.eta_n.x(), x.eta_n.y(),
            ais::ned_rad_to_compass_deg(x.eta_n.z()), eta_dot_n.head<2>().norm());
      }
    }
  }
  spdlog::info(
      "stopped reason={} t_s={:.3f} reports_sent={} reports_rejected={} write_failed={} "
      "static_sent={} signals={}",
      stop_reason, last_t_s, counts.reports_sent, counts.reports_rejected, counts.write_failed,
      counts.static_sent, service::signal_count());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_leader(argc, argv); }
