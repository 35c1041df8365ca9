// alongside-traffic: simulated AIS traffic around the fleet, for the console's load tests and
// for demonstrations. N vessels (services/traffic/traffic_core.h: constant course and speed
// with occasional turns, inside a square box of the fleet's local NED plane; class A and B;
// names, ship types, hull sizes; a fraction with heading, SOG and COG 'not available') publish
// what their transponders would, over Fast DDS, on the fleet's topics:
//
//   alongside/position_report     PositionReport of every vessel at --rate-hz (scenario Hz),
//                                 profile ais_traffic_writer. The N reports of a period
//                                 are spread evenly over it: report j (of all vessels) is
//                                 vessel j mod N at t_j = j / (N rate_hz), its sequence_number
//                                 the vessel's report count, source_time_ns = epoch + t_j.
//   alongside/static_voyage_data  StaticVoyageData of every vessel at start, then each vessel
//                                 every --static-period-s (spread over the period the same
//                                 way), profile static_voyage_data_writer.
//
//   alongside-traffic [--vessels N] [--rate-hz HZ] [--static-period-s S] [--seed N]
//                     [--area-m M] [--centre-north-m M] [--centre-east-m M] [--first-mmsi N]
//                     [--avoid-mmsi N ...] [--not-available-fraction F] [--class-b-fraction F]
//                     [--domain N] [--profiles FILE] [--time-scale X] [--duration-s S]
//                     [--epoch-unix-ns NS] [--origin-lat-deg D] [--origin-lon-deg D]
//                     [--log-level L] [--fault-profile FILE]
//
// Under alongside-fleet (kind OTHER, which gets only its `args`): --domain, --profiles,
// --time-scale, --duration-s and --epoch-unix-ns default to the launcher's ALONGSIDE_DOMAIN,
// ALONGSIDE_PROFILES, ALONGSIDE_TIME_SCALE, ALONGSIDE_DURATION_S and ALONGSIDE_EPOCH_UNIX_NS
// when they are not given, so the traffic runs on the fleet's domain and clock.
//
// Reports are sent in batches: the loop wakes at the next report's instant, but at most every
// kBatchWall of wall time, and sends every report then due (each stamped with the instant it
// was due), so 10,000 reports per wall second cost 200 wake-ups, not 10,000.
//
// Exit codes: 0 finished (--duration-s reached) or stopped by SIGINT/SIGTERM; 1 bad command
// line or DDS failure at start (the message names what).

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/traffic/traffic_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::kBadInput;
using service::kOk;
using service::positive_up_to;

constexpr const char* kPositionTopic = service::topics::kPositionReport;
constexpr const char* kStaticTopic = service::topics::kStaticVoyageData;

/// Shortest wall time between two wake-ups of the send loop.
constexpr std::chrono::milliseconds kBatchWall{5};
/// Scenario seconds between status lines.
constexpr std::int64_t kStatusPeriodNs = 10'000'000'000;

using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

/// What the loop did, for the status and final lines.
struct Counts {
  std::uint64_t reports_sent = 0;
  std::uint64_t reports_rejected = 0;  ///< failed encode/validate (never expected)
  std::uint64_t static_sent = 0;
  std::uint64_t static_rejected = 0;
  std::uint64_t write_failed = 0;  ///< Fast DDS refused a sample
  std::uint64_t batches = 0;
};

/// Instant (scenario ns) of item j of a stream of n items per period: (j / n) periods plus
/// (j mod n) / n of one, without overflow.
std::int64_t spread_ns(std::int64_t j, std::int64_t n, std::int64_t period_ns) {
  return (j / n) * period_ns + (j % n) * period_ns / n;
}

}  // namespace

int run_traffic(int argc, char** argv) {
  CLI::App app{
      "alongside-traffic: simulated AIS traffic (N vessels in a box of the fleet's local NED "
      "plane) publishing PositionReport (topic alongside/position_report) and StaticVoyageData "
      "(alongside/static_voyage_data) over Fast DDS, for the console's load tests and demos."};
  traffic::TrafficOptions o;
  o.avoid_mmsi = {service::kDefaultLeaderMmsi, service::kDefaultVesselMmsi};
  service::FleetOptions fleet;
  fleet.identity = "traffic";
  double rate_hz = 1.0;
  double static_period_s = 360.0;
  std::size_t vessels = o.vessels;

  app.add_option("--vessels", vessels, "Number of simulated vessels")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100'000}))
      ->capture_default_str();
  app.add_option("--rate-hz", rate_hz,
                 "PositionReports per vessel per scenario second (the N reports of a period are "
                 "spread evenly over it)")
      ->check(positive_up_to(100.0, "RATE"))
      ->capture_default_str();
  app.add_option("--static-period-s", static_period_s,
                 "Scenario seconds between two StaticVoyageData of a vessel (also sent at start)")
      ->check(positive_up_to(86'400.0, "PERIOD"))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed: the same seed gives the same vessels and tracks")
      ->capture_default_str();
  app.add_option("--area-m", o.area_m, "Side of the square box the vessels stay in, m")
      ->check(positive_up_to(1e6, "AREA"))
      ->capture_default_str();
  app.add_option("--centre-north-m", o.centre_north_m,
                 "Box centre, north in the fleet's local NED plane, m")
      ->check(CLI::Range(-1e6, 1e6))
      ->capture_default_str();
  app.add_option("--centre-east-m", o.centre_east_m,
                 "Box centre, east in the fleet's local NED plane, m")
      ->check(CLI::Range(-1e6, 1e6))
      ->capture_default_str();
  app.add_option("--first-mmsi", o.first_mmsi,
                 "MMSI of vessel 0; vessel i has first + i (9 digits, none of --avoid-mmsi)")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--avoid-mmsi", o.avoid_mmsi,
                 "MMSIs the traffic must not use: the fleet's own ships (repeatable; default "
                 "the leader's and the vessel's defaults)")
      ->check(CLI::Range(100'000'000U, 999'999'999U))
      ->capture_default_str();
  app.add_option("--not-available-fraction", o.not_available_fraction,
                 "Fraction of vessels sending heading, SOG and COG as 'not available' (511, "
                 "102.3, 360), spread evenly over the MMSIs")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--class-b-fraction", o.class_b_fraction,
                 "Fraction of vessels that are AIS class B (no navigation status or ROT, no "
                 "voyage data)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  service::read_fleet_environment(app);  // under alongside-fleet (kind OTHER)
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }

  service::start_logging("alongside-traffic", fleet.log_level);
  o.vessels = vessels;

  // ---- config ------------------------------------------------------------------------------
  std::optional<traffic::TrafficSim> sim;
  std::optional<ais::LocalNedFrame> frame;
  try {
    sim.emplace(o);
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
  } catch (const std::invalid_argument& e) {
    spdlog::error("set-up rejected: {}", e.what());
    return kBadInput;
  }
  std::size_t class_b = 0, not_available = 0;
  for (std::size_t i = 0; i < sim->size(); ++i) {
    // Every vessel's static data must pass the validator the receivers apply.
    if (const ais::Validation v = ais::validate(sim->static_voyage_data(i, 0, 0)); !v) {
      spdlog::error("set-up rejected: vessel mmsi={} static data: {}", sim->identity(i).mmsi,
                    v.error().message());
      return kBadInput;
    }
    class_b += sim->identity(i).ais_class == ais::AisClass::kB ? 1 : 0;
    not_available += sim->identity(i).motion_not_available ? 1 : 0;
  }

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;

  const double duration_s = fleet.duration_s.value_or(0.0);
  const auto n = static_cast<std::int64_t>(sim->size());
  const std::int64_t period_ns = std::llround(1e9 / rate_hz);
  const std::int64_t static_period_ns = std::llround(static_period_s * 1e9);
  const std::int64_t end_ns =
      duration_s > 0.0 ? std::llround(duration_s * 1e9) : std::numeric_limits<std::int64_t>::max();
  spdlog::info(
      "start vessels={} first_mmsi={} last_mmsi={} class_b={} not_available={} rate_hz={} "
      "reports_per_scenario_s={} static_period_s={} seed={} area_m={} centre_north_m={} "
      "centre_east_m={} avoid_mmsi={} domain={} profiles={} time_scale={} duration_s={} "
      "origin_lat_deg={} origin_lon_deg={} position_topic={} static_topic={} log_level={}",
      n, o.first_mmsi, o.first_mmsi + n - 1, class_b, not_available, rate_hz,
      static_cast<double>(n) * rate_hz, static_period_s, o.seed, o.area_m, o.centre_north_m,
      o.centre_east_m, fmt::join(o.avoid_mmsi, ","), fleet.domain, dds_start->profiles_file,
      fleet.time_scale, duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled",
      fleet.origin_lat_deg, fleet.origin_lon_deg, kPositionTopic, kStaticTopic, fleet.log_level);

  service::install_signal_handlers();

  Counts counts;
  std::string stop_reason = "duration";
  double last_t_s = 0.0;
  {
    std::optional<dds::Participant> participant;
    std::optional<PositionWriter> position_out;
    std::optional<StaticWriter> static_out;
    try {
      participant.emplace(dds_start->options);
      // Secure: the "traffic" partition; traffic never publishes in a fleet ship's partition.
      const dds::Partitions part = participant->partition("traffic");
      position_out.emplace(*participant, kPositionTopic, "ais_traffic_writer", part);
      static_out.emplace(*participant, kStaticTopic, "static_voyage_data_writer", part);
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }

    dds::ScaledClock clock(fleet.time_scale,
                           service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
    const std::int64_t epoch_unix_ns = clock.now_unix_ns() - clock.now_ns();
    std::jthread watcher = service::stop_clock_on_signal(clock);
    const auto batch_scenario_ns = static_cast<std::int64_t>(
        std::chrono::duration<double, std::nano>(kBatchWall).count() * fleet.time_scale);

    // One warning per status period at most; the status lines carry the count.
    bool write_warned = false;
    const auto write_failed = [&](const char* topic, std::uint32_t mmsi) {
      ++counts.write_failed;
      if (!write_warned) {
        spdlog::warn("write failed topic={} mmsi={} (more in this status period only counted)",
                     topic, mmsi);
      }
      write_warned = true;
    };
    const auto send_static = [&](std::size_t i, std::uint64_t seq, std::int64_t t_ns) {
      const ais::StaticVoyageData d = sim->static_voyage_data(i, seq, epoch_unix_ns + t_ns);
      if (const ais::Validation v = ais::validate(d); !v) {
        ++counts.static_rejected;
        spdlog::error("static data rejected mmsi={} error=\"{}\" (not sent)", d.mmsi,
                      v.error().message());
      } else if (static_out->write(dds::to_dds(d))) {
        ++counts.static_sent;
      } else {
        write_failed(kStaticTopic, d.mmsi);
      }
    };

    // Joining after the epoch: the traffic has sailed on since t = 0; send from now on.
    const std::int64_t now0_ns = std::max<std::int64_t>(clock.now_ns(), 0);
    for (std::size_t i = 0; i < sim->size(); ++i) send_static(i, 0, now0_ns);
    std::int64_t jp = now0_ns / period_ns * n;  // next position report (all vessels)
    while (spread_ns(jp, n, period_ns) < now0_ns) ++jp;
    // Next static data: round 1 onwards (round 0 was sent above).
    std::int64_t js = std::max<std::int64_t>(1, now0_ns / static_period_ns) * n;
    while (spread_ns(js, n, static_period_ns) < now0_ns) ++js;
    if (fleet.epoch_unix_ns && now0_ns > 0) {
      spdlog::warn("joined late t_s={:.3f}: reports before it are not sent",
                   static_cast<double>(now0_ns) * 1e-9);
    }

    std::int64_t next_status_ns = (now0_ns / kStatusPeriodNs + 1) * kStatusPeriodNs;
    std::int64_t last_wake_ns = std::numeric_limits<std::int64_t>::min() / 2;
    while (true) {
      const std::int64_t next_ns =
          std::min(spread_ns(jp, n, period_ns), spread_ns(js, n, static_period_ns));
      if (next_ns > end_ns) break;
      if (service::signal_count() > 0 ||
          !clock.sleep_until_scenario(std::max(next_ns, last_wake_ns + batch_scenario_ns))) {
        stop_reason = "signal";
        break;
      }
      const std::int64_t now_ns = std::min(clock.now_ns(), end_ns);
      last_wake_ns = now_ns;
      ++counts.batches;
      for (std::int64_t t_ns = spread_ns(jp, n, period_ns); t_ns <= now_ns;
           t_ns = spread_ns(++jp, n, period_ns)) {
        const auto i = static_cast<std::size_t>(jp % n);
        const auto seq = static_cast<std::uint64_t>(jp / n);
        const double t_s = static_cast<double>(t_ns) * 1e-9;
        const ais::Result<ais::PositionReport> report =
            ais::encode(sim->position_fix(i, t_s, *frame, seq, epoch_unix_ns + t_ns));
        const ais::Validation valid =
            report ? ais::validate(report.value()) : ais::Validation(report.error());
        if (!valid) {
          ++counts.reports_rejected;
          spdlog::error("report rejected mmsi={} t_s={} error=\"{}\" (not sent)",
                        sim->identity(i).mmsi, t_s, valid.error().message());
        } else if (position_out->write(dds::to_dds(report.value()))) {
          ++counts.reports_sent;
        } else {
          write_failed(kPositionTopic, sim->identity(i).mmsi);
        }
        last_t_s = t_s;
      }
      for (std::int64_t t_ns = spread_ns(js, n, static_period_ns); t_ns <= now_ns;
           t_ns = spread_ns(++js, n, static_period_ns)) {
        send_static(static_cast<std::size_t>(js % n), static_cast<std::uint64_t>(js / n), t_ns);
      }
      if (now_ns >= next_status_ns) {
        next_status_ns = (now_ns / kStatusPeriodNs + 1) * kStatusPeriodNs;
        write_warned = false;
        spdlog::info(
            "status t_s={:.1f} reports_sent={} static_sent={} reports_rejected={} "
            "write_failed={} batches={} position_readers_matched={} static_readers_matched={}",
            static_cast<double>(now_ns) * 1e-9, counts.reports_sent, counts.static_sent,
            counts.reports_rejected, counts.write_failed, counts.batches,
            position_out->stats().matched.load(), static_out->stats().matched.load());
      }
    }
  }
  spdlog::info(
      "stopped reason={} t_s={:.3f} reports_sent={} reports_rejected={} static_sent={} "
      "static_rejected={} write_failed={} batches={} signals={}",
      stop_reason, last_t_s, counts.reports_sent, counts.reports_rejected, counts.static_sent,
      counts.static_rejected, counts.write_failed, counts.batches, service::signal_count());
  return kOk;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_traffic(argc, argv); }
