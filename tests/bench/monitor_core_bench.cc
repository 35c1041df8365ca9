// Benchmarks of the monitor core under AIS traffic (issue 6: 1,000 vessels at 1 Hz under 25 % of
// a core for the whole monitor; issue 10 wants 10,000 in one core):
//   alongside_monitor_bench [--benchmark_filter=...] [--benchmark_repetitions=5]
//     --benchmark_report_aggregates_only=true
// Traffic: N ships spread uniformly over a square of B km (20 unless an argument says: 2.5 ships
// per km2 at 1,000, a busy port approach; 10,000 over 20 km is 25 per km2, a worst case, over
// 63 km the same density as 1,000) around the origin (63.45 N), 1 in 7 at rest, the others at
// 0-12 m/s on random courses; CPA minimum 100 m within 60 s (the core's default TCPA).
//   BM_OnSampleTraffic/N             one PositionReport of N ships, round robin (each ship once
//                                    a scenario second); cpu_s_per_s_at_1Hz = CPU seconds per
//                                    scenario second that N ships at 1 Hz cost (x 100 = % core)
//   BM_SnapshotWithFleetAndCpa/N/B   snapshot(now, true) with the CPA search each time (the
//                                    fleet event, once per second)
//   BM_SnapshotState/N               snapshot(now), the CPA cached (the state event, 10 Hz)
//   BM_StateJson/N, BM_FleetJson/N   to_state_json, to_fleet_json (fmt + std::to_chars)
//   BM_FleetJsonNlohmann/N           the same fleet object built with nlohmann::json
//   BM_CpaSearch/N/B/T, BM_CpaBruteForce/N/B/T  dangerous_pairs with and without the
//                                    prefilter, TCPA limit T s (60; 720 with 926 m: ARPA's
//                                    12 min / 0.5 nm)
#include <benchmark/benchmark.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <vector>

#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "services/monitor/cpa.h"
#include "services/monitor/monitor_core.h"
#include "services/monitor/web_json.h"

namespace alongside {
namespace {

using monitor::MonitorConfig;
using monitor::MonitorCore;

constexpr std::uint32_t kLeader = 257'000'001;
constexpr std::uint32_t kVessel = 257'000'002;
constexpr std::int64_t kEpochNs = 1'700'000'000'000'000'000;
constexpr std::int64_t kSecondNs = 1'000'000'000;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};
constexpr double kBoxKm = 20.0;

MonitorConfig bench_config() {
  MonitorConfig c;
  c.leader_mmsi = kLeader;
  c.vessel_mmsi = kVessel;
  c.origin = kOrigin;
  c.reference = {1.0, -std::numbers::pi / 2, 0.0};
  c.epoch_unix_ns = kEpochNs;
  c.start_unix_ns = kEpochNs;
  c.min_separation_m = 0.8;
  c.cpa_min_m = 100.0;
  c.hulls[kLeader] = {2.27, 0.4};
  c.hulls[kVessel] = {1.255, 0.29};
  return c;
}

struct Ship {
  Eigen::Vector2d p_n_m;
  double sog_mps, cog_rad;
};

std::vector<Ship> ships(std::size_t n, double box_km = kBoxKm, unsigned seed = 42) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-box_km * 500.0, box_km * 500.0);
  std::uniform_real_distribution<double> speed(0.0, 12.0);
  std::uniform_real_distribution<double> course(0.0, 2 * std::numbers::pi);
  std::vector<Ship> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double sog = i % 7 == 0 ? 0.0 : speed(rng);
    out.push_back({Eigen::Vector2d(pos(rng), pos(rng)), sog, course(rng)});
  }
  return out;
}

std::uint32_t mmsi_of(std::size_t i) { return 231'000'000U + static_cast<std::uint32_t>(i); }

/// One report per ship (source time 0), AIS units.
std::vector<ais::PositionReport> reports(const std::vector<Ship>& fleet) {
  const ais::LocalNedFrame frame(kOrigin);
  std::vector<ais::PositionReport> out;
  out.reserve(fleet.size());
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    ais::PositionFix fix;
    fix.mmsi = mmsi_of(i);
    fix.source_time_ns = kEpochNs;
    fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
    fix.sog_mps = fleet[i].sog_mps;
    const ais::GeoPoint p = frame.to_geodetic_2d(fleet[i].p_n_m);
    fix.position = p;
    fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(p, fleet[i].cog_rad));
    fix.heading_rad = fix.cog_rad;
    out.push_back(ais::encode(fix).value());
  }
  return out;
}

/// A core that has heard every ship once at t = 0 and static data for each.
MonitorCore filled_core(std::size_t n, const MonitorConfig& c, double box_km = kBoxKm) {
  MonitorCore core(c);
  const std::vector<ais::PositionReport> rs = reports(ships(n, box_km));
  for (std::size_t i = 0; i < rs.size(); ++i) {
    core.on_sample(rs[i], kEpochNs);
    ais::StaticVoyageData sv;
    sv.mmsi = rs[i].mmsi;
    sv.source_time_ns = kEpochNs;
    sv.name = "TRAFFIC " + std::to_string(i);
    sv.ship_type = 70;
    sv.to_bow_m = 80;
    sv.to_stern_m = 20;
    sv.to_port_m = 8;
    sv.to_starboard_m = 8;
    core.on_sample(sv, kEpochNs);
  }
  return core;
}

void BM_OnSampleTraffic(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  MonitorCore core(bench_config());
  std::vector<ais::PositionReport> rs = reports(ships(n));
  std::size_t i = 0;
  std::int64_t round = 0;
  for (auto _ : state) {
    ais::PositionReport& r = rs[i];
    r.source_time_ns = kEpochNs + round * kSecondNs;
    r.sequence_number = static_cast<std::uint64_t>(round);
    benchmark::DoNotOptimize(core.on_sample(r, r.source_time_ns + 50'000'000));
    if (++i == n) {
      i = 0;
      ++round;
    }
  }
  state.SetItemsProcessed(state.iterations());
  // CPU time per N samples: one scenario second of N ships at 1 Hz.
  state.counters["cpu_s_per_s_at_1Hz"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / static_cast<double>(n),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_OnSampleTraffic)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_SnapshotWithFleetAndCpa(benchmark::State& state) {
  MonitorConfig c = bench_config();
  c.cpa_period_s = 1e-9;  // search at every snapshot
  c.vessel_timeout_s = 1e6;
  MonitorCore core =
      filled_core(static_cast<std::size_t>(state.range(0)), c, static_cast<double>(state.range(1)));
  std::int64_t now = kEpochNs + kSecondNs;
  core.snapshot(now, true);  // warm: the alarm book holds its records
  std::size_t pairs = 0, tests = 0;
  for (auto _ : state) {
    const monitor::Snapshot s = core.snapshot(now += 1, true);
    pairs = s.alarms.size();
    tests = s.cpa_stats.pair_tests;
    benchmark::DoNotOptimize(s.fleet.data());
  }
  state.counters["alarms"] = static_cast<double>(pairs);
  state.counters["pair_tests"] = static_cast<double>(tests);
}
BENCHMARK(BM_SnapshotWithFleetAndCpa)
    ->Args({1000, 20})
    ->Args({10000, 20})
    ->Args({10000, 63})
    ->Unit(benchmark::kMillisecond);

void BM_SnapshotState(benchmark::State& state) {
  MonitorConfig c = bench_config();
  c.cpa_period_s = 1e6;  // searched once, then cached
  c.vessel_timeout_s = 1e6;
  MonitorCore core = filled_core(static_cast<std::size_t>(state.range(0)), c);
  std::int64_t now = kEpochNs + kSecondNs;
  core.snapshot(now, false);  // the one CPA search, outside the timing
  for (auto _ : state) benchmark::DoNotOptimize(core.snapshot(now += 1, false));
}
BENCHMARK(BM_SnapshotState)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

/// Serialising one snapshot of state.range(0) vessels with `to_json` (with the fleet list
/// when `with_fleet`); counter "bytes" is the event's size.
template <typename ToJson>
void bench_json(benchmark::State& state, bool with_fleet, ToJson to_json) {
  MonitorConfig c = bench_config();
  c.vessel_timeout_s = 1e6;
  MonitorCore core = filled_core(static_cast<std::size_t>(state.range(0)), c);
  const monitor::Snapshot s = core.snapshot(kEpochNs + kSecondNs, with_fleet);
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = to_json(s);
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

void BM_StateJson(benchmark::State& state) {
  bench_json(state, false, [](const monitor::Snapshot& s) { return monitor::to_state_json(s); });
}
BENCHMARK(BM_StateJson)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_FleetJson(benchmark::State& state) {
  bench_json(state, true, [](const monitor::Snapshot& s) { return monitor::to_fleet_json(s); });
  state.SetBytesProcessed(static_cast<std::int64_t>(state.counters["bytes"]) * state.iterations());
}
BENCHMARK(BM_FleetJson)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

template <typename T>
nlohmann::json nullable(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// The same object through nlohmann::json: what fmt is measured against.
void BM_FleetJsonNlohmann(benchmark::State& state) {
  MonitorConfig c = bench_config();
  c.vessel_timeout_s = 1e6;
  MonitorCore core = filled_core(static_cast<std::size_t>(state.range(0)), c);
  const monitor::Snapshot s = core.snapshot(kEpochNs + kSecondNs, true);
  std::size_t bytes = 0;
  for (auto _ : state) {
    nlohmann::json rows = nlohmann::json::array();
    for (const monitor::FleetVessel& v : s.fleet) {
      rows.push_back({v.mmsi, nullable(v.name), nullable(v.ship_type),
                      monitor::fleet_role_name(v.role), nullable(v.lat_deg), nullable(v.lon_deg),
                      nullable(v.north_m), nullable(v.east_m), nullable(v.sog_mps),
                      nullable(v.cog_rad), nullable(v.heading_rad), nullable(v.age_s),
                      nullable(v.length_m), nullable(v.beam_m), nullable(v.nav_status),
                      monitor::ais_class_name(v.ais_class)});
    }
    nlohmann::json columns = nlohmann::json::array();
    for (const std::string_view name : monitor::kFleetColumns) columns.push_back(name);
    const nlohmann::json j = {{"type", "fleet"},
                              {"t_s", s.t_s},
                              {"columns", std::move(columns)},
                              {"vessels", std::move(rows)}};
    const std::string text = j.dump();
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_FleetJsonNlohmann)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

std::vector<monitor::CpaTrack> tracks(std::size_t n, double box_km) {
  std::vector<monitor::CpaTrack> out;
  const std::vector<Ship> fleet = ships(n, box_km);
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    out.push_back(
        {mmsi_of(i), fleet[i].p_n_m, ais::course_velocity_n(fleet[i].sog_mps, fleet[i].cog_rad)});
  }
  return out;
}

monitor::CpaSearch search_for(std::int64_t tcpa_s) {
  return {tcpa_s > 60 ? 926.0 : 100.0, static_cast<double>(tcpa_s), std::nullopt};
}

void BM_CpaSearch(benchmark::State& state) {
  const auto ts =
      tracks(static_cast<std::size_t>(state.range(0)), static_cast<double>(state.range(1)));
  const monitor::CpaSearch search = search_for(state.range(2));
  monitor::CpaSearchStats stats;
  std::size_t found = 0;
  for (auto _ : state) {
    const auto pairs = monitor::dangerous_pairs(ts, search, &stats);
    found = pairs.size();
    benchmark::DoNotOptimize(pairs.data());
  }
  state.counters["pairs"] = static_cast<double>(found);
  state.counters["pair_tests"] = static_cast<double>(stats.pair_tests);
}
BENCHMARK(BM_CpaSearch)
    ->Args({1000, 20, 60})
    ->Args({10000, 20, 60})
    ->Args({10000, 63, 60})
    ->Args({1000, 20, 720})
    ->Args({10000, 63, 720})
    ->Unit(benchmark::kMillisecond);

void BM_CpaBruteForce(benchmark::State& state) {
  const auto ts =
      tracks(static_cast<std::size_t>(state.range(0)), static_cast<double>(state.range(1)));
  const monitor::CpaSearch search = search_for(state.range(2));
  for (auto _ : state) {
    benchmark::DoNotOptimize(monitor::dangerous_pairs_brute_force(ts, search).data());
  }
}
BENCHMARK(BM_CpaBruteForce)
    ->Args({1000, 20, 60})
    ->Args({10000, 20, 60})
    ->Args({1000, 20, 720})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace alongside

BENCHMARK_MAIN();
