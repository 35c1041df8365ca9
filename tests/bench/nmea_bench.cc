// AIVDM codec throughput (issue 7: decode >= 200,000 sentences per second on one core).
// BM_DecoderFeed feeds a realistic receiver mix through Decoder::feed: mostly single-part
// class A (types 1 and 3) and class B (18) positions, some type 5 pairs and 24 A / B, a few
// sentences with a tag block; items/s = sentences per second. BM_EncodePosition and
// BM_EncodeStatic measure the encoder (items/s = messages per second).
//
//   build/tests/bench/alongside_nmea_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "common/nmea/aivdm.h"
#include "tests/unit/nmea/random_ais.h"

namespace {

using alongside::ais::AisClass;
namespace nmea = alongside::nmea;

/// 10,000 sentences: 60 % type 1, 10 % type 3, 15 % type 18, 5 % type 5 (two sentences),
/// 5 % type 24 A + B, and a tag block on every 20th message.
std::vector<std::string> receiver_mix() {
  nmea::testing::Random g(42);
  std::vector<std::string> lines;
  int seq = 0;
  while (lines.size() < 10'000) {
    const int pick = g.integer(0, 99);
    nmea::EncodeOptions e;
    e.channel = pick % 2 ? 'A' : 'B';
    e.sequential_id = seq++ % 10;
    if (g.integer(0, 19) == 0) e.tag_time_ns = 1'700'000'000'000'000'000 + lines.size();
    alongside::ais::Result<std::vector<std::string>> r = std::vector<std::string>{};
    if (pick < 70) {
      e.class_a_type = pick < 60 ? 1 : 3;
      r = nmea::encode_position(nmea::testing::random_report(g, AisClass::kA), e);
    } else if (pick < 85) {
      r = nmea::encode_position(nmea::testing::random_report(g, AisClass::kB), e);
    } else if (pick < 90) {
      r = nmea::encode_static(nmea::testing::random_static(g, AisClass::kA), e);
    } else {
      r = nmea::encode_static(nmea::testing::random_static(g, AisClass::kB), e);
    }
    if (!r.ok()) continue;
    lines.insert(lines.end(), r.value().begin(), r.value().end());
  }
  return lines;
}

void BM_DecoderFeed(benchmark::State& state) {
  const std::vector<std::string> lines = receiver_mix();
  nmea::Decoder decoder;
  std::int64_t now_ns = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    auto outcome = decoder.feed(lines[i], now_ns);
    benchmark::DoNotOptimize(outcome);
    now_ns += 1'000'000;
    if (++i == lines.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  if (decoder.messages() == 0) state.SkipWithError("nothing decoded");
  std::uint64_t rejected = 0;
  for (const auto c : decoder.rejects()) rejected += c;
  state.counters["rejected"] = static_cast<double>(rejected);
}
BENCHMARK(BM_DecoderFeed);

void BM_EncodePosition(benchmark::State& state) {
  nmea::testing::Random g(43);
  std::vector<alongside::ais::PositionReport> reports;
  for (int i = 0; i < 1000; ++i) {
    reports.push_back(nmea::testing::random_report(g, i % 4 ? AisClass::kA : AisClass::kB));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    auto lines = nmea::encode_position(reports[i]);
    benchmark::DoNotOptimize(lines);
    if (++i == reports.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_EncodePosition);

void BM_EncodeStatic(benchmark::State& state) {
  nmea::testing::Random g(44);
  std::vector<alongside::ais::StaticVoyageData> data;
  for (int i = 0; i < 1000; ++i) {
    data.push_back(nmea::testing::random_static(g, i % 2 ? AisClass::kA : AisClass::kB));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    auto lines = nmea::encode_static(data[i]);
    benchmark::DoNotOptimize(lines);
    if (++i == data.size()) i = 0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_EncodeStatic);

}  // namespace

BENCHMARK_MAIN();
