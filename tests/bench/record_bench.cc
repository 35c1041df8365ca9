// The recorder under load (issue 8: alongside-record keeps up with 20,000 samples per second on
// one core with no loss; docs/recording.md "Throughput"). Prints a table.
//
// The real alongside-record process, pinned to one core (sched_setaffinity on the child), on a
// claimed DDS domain; this process publishes PositionReports of `ships` ships round-robin at
// `rate` samples per wall second for `seconds` s (the AIS traffic case: every sample its own
// instance, best effort, shared memory; participant profile alongside_participant_high_rate,
// and once on the default one, not judged) from another core, then stops the recorder with
// SIGTERM and reads its log back. Per configuration: samples published, recorded and lost, the
// recorder's CPU time (user + system, from wait4's rusage) as a share of one core over the
// run (start-up included), and the log's bytes per sample. Before the run it publishes warm-up
// samples of another ship until the recorder's status line counts one (DDS discovery is per
// side: the writer matching the reader does not mean the reader has matched the writer). Exit 2
// when a configuration at the target rate loses samples or needs more than one core.
//
//   alongside_record_bench [--rate N] [--seconds S] [--ships N] [--record-bin PATH]
//                          [--smoke]

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/record/voyage.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"

extern char** environ;

namespace alongside {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// The warm-up samples' ship (not counted).
constexpr std::uint32_t kWarmUpMmsi = 200'000'000;

struct Config {
  std::string name;
  std::vector<std::string> extra;
  /// This process's participant profile (the publisher's).
  std::string publisher_profile = "alongside_participant_high_rate";
  /// Whether the row is judged against the target (no loss, one core).
  bool judged = true;
};

struct Row {
  std::string name;
  std::uint64_t published = 0, recorded = 0;
  std::uint64_t dds_lost = 0, queue_dropped = 0;  // as the recorder counted them
  double cpu_share = 0.0;                         // of one core
  double bytes_per_sample = 0.0;
  double rate = 0.0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// N of the last " key=N" in text, 0 if none.
std::uint64_t last_count(const std::string& text, const std::string& key) {
  const std::string k = " " + key + "=";
  const std::size_t at = text.rfind(k);
  if (at == std::string::npos) return 0;
  return std::strtoull(text.c_str() + at + k.size(), nullptr, 10);
}

bool set_cpu(pid_t pid, int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return sched_setaffinity(pid, sizeof set, &set) == 0;
}

Row run(const Config& c, const std::string& record_bin, double rate, double seconds,
        std::uint32_t ships, const fs::path& dir) {
  Row row;
  row.name = c.name;
  const fs::path log = dir / (c.name + ".mcap");
  const fs::path err = dir / (c.name + ".stderr");
  std::vector<std::string> argv = {record_bin,
                                   "--out",
                                   log.string(),
                                   "--domain",
                                   std::to_string(testing::test_domain()),
                                   "--profiles",
                                   ALONGSIDE_PROFILES_FILE,
                                   "--status-s",
                                   "0.1"};
  argv.insert(argv.end(), c.extra.begin(), c.extra.end());
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  if (posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ) != 0) {
    std::fprintf(stderr, "cannot start %s\n", record_bin.c_str());
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&fa);
  set_cpu(pid, 1);

  {
    dds::ParticipantOptions po;
    po.domain_id = testing::test_domain();
    po.profiles_file = ALONGSIDE_PROFILES_FILE;
    po.profile = c.publisher_profile;
    dds::Participant participant(po);
    dds::Writer<dds::PositionReport, dds::PositionReportPubSubType> out(
        participant, "alongside/position_report", "ais_traffic_writer");
    if (!out.wait_for_match(std::chrono::seconds(20))) {
      std::fprintf(stderr, "the recorder never matched\n");
      kill(pid, SIGKILL);
      std::exit(1);
    }
    ais::PositionReport r;
    r.latitude_deg = 63.45;
    r.longitude_deg = 10.38;
    r.true_heading_deg = 90.0;
    r.cog_deg = 90.0;
    r.sog_kn = 10.0;
    // The writer has matched the recorder's reader; the reader may not have matched the writer
    // yet (discovery is per side): warm up with another MMSI until the recorder counts one.
    r.mmsi = kWarmUpMmsi;
    const auto warm_deadline = Clock::now() + std::chrono::seconds(20);
    while (last_count(slurp(err), "received") == 0) {
      if (Clock::now() > warm_deadline) {
        std::fprintf(stderr, "the recorder never received a sample\n");
        kill(pid, SIGKILL);
        std::exit(1);
      }
      (void)out.write(dds::to_dds(r));
      ++r.sequence_number;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const auto start = Clock::now();
    const auto total = static_cast<std::uint64_t>(rate * seconds);
    std::vector<std::uint64_t> seq(ships, 0);
    const std::int64_t t0 = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count();
    for (std::uint64_t i = 0; i < total; ++i) {
      const auto due = start + std::chrono::nanoseconds(
                                   static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / rate));
      if (Clock::now() < due) std::this_thread::sleep_until(due);
      const std::uint32_t ship = static_cast<std::uint32_t>(i % ships);
      r.mmsi = 201'000'000 + ship;
      r.sequence_number = seq[ship]++;
      r.source_time_ns = t0 + static_cast<std::int64_t>(static_cast<double>(i) * 1e9 / rate);
      r.latitude_deg = 63.45 + 1e-4 * static_cast<double>(ship % 100);
      if (out.write(dds::to_dds(r))) ++row.published;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    row.rate = static_cast<double>(row.published) / elapsed;
    // In flight: until the recorder's status line counts them all (or 10 s).
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (Clock::now() < deadline && last_count(slurp(err), "received") < row.published) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  kill(pid, SIGTERM);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  const std::string text = slurp(err);
  row.dds_lost = last_count(text, "dds_lost");
  row.queue_dropped = last_count(text, "dropped");
  const double cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  row.cpu_share = cpu_s / seconds;
  const record::Voyage v = record::read_voyage(log.string());
  for (const auto& p : v.position_reports) row.recorded += p.sample.mmsi != kWarmUpMmsi ? 1 : 0;
  row.bytes_per_sample =
      row.recorded > 0 ? static_cast<double>(fs::file_size(log)) / static_cast<double>(row.recorded)
                       : 0.0;
  return row;
}

}  // namespace
}  // namespace alongside

int main(int argc, char** argv) {
  using namespace alongside;
  double rate = 20'000.0, seconds = 10.0;
  std::uint32_t ships = 2000;
  std::string record_bin = ALONGSIDE_RECORD_BIN;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--rate") {
      rate = std::stod(next());
    } else if (a == "--seconds") {
      seconds = std::stod(next());
    } else if (a == "--ships") {
      ships = static_cast<std::uint32_t>(std::stoul(next()));
    } else if (a == "--record-bin") {
      record_bin = next();
    } else if (a == "--smoke") {
      rate = 2'000.0;
      seconds = 2.0;
      ships = 200;
    } else if (a == "--help") {
      std::printf(
          "alongside_record_bench [--rate N] [--seconds S] [--ships N] [--record-bin PATH] "
          "[--smoke]\n");
      return 0;
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 1;
    }
  }
  set_cpu(0, 0);
  const fs::path dir =
      fs::temp_directory_path() / ("alongside_record_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::vector<Config> configs = {
      {"zstd+foxglove", {}},
      {"zstd", {"--no-foxglove"}},
      {"none+foxglove", {"--compression", "none"}},
      // The publisher on Fast DDS's default shared memory (512 KiB segment): its samples in
      // flight overflow when the recorder is descheduled; shown, not judged.
      {"zstd+foxglove, default publisher", {}, "alongside_participant", false},
  };
  std::printf("alongside-record on one core: %.0f PositionReports/s of %u ships for %.0f s\n\n",
              rate, ships, seconds);
  std::printf(
      "| configuration | published | rate (/s) | recorded | lost | of which DDS-detected | "
      "queue drops | CPU (one core) | bytes/sample |\n|---|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  for (const Config& c : configs) {
    const Row r = run(c, record_bin, rate, seconds, ships, dir);
    const std::uint64_t lost = r.published > r.recorded ? r.published - r.recorded : 0;
    std::printf("| %s | %llu | %.0f | %llu | %llu | %llu | %llu | %.1f %% | %.1f |\n",
                r.name.c_str(), static_cast<unsigned long long>(r.published), r.rate,
                static_cast<unsigned long long>(r.recorded), static_cast<unsigned long long>(lost),
                static_cast<unsigned long long>(r.dds_lost),
                static_cast<unsigned long long>(r.queue_dropped), 100.0 * r.cpu_share,
                r.bytes_per_sample);
    std::fflush(stdout);
    if (c.judged && (lost > 0 || r.cpu_share > 1.0)) ok = false;
  }
  fs::remove_all(dir);
  return ok ? 0 : 2;
}
