// alongside-record: records the fleet's DDS topics into an MCAP log (issue 8,
// docs/recording.md). One reader per Alongside topic (profiles record_<topic>_reader: they match
// every writer and keep late samples), each sample serialized as its alongside.v1 Protobuf
// message with its receive time (log time, the fleet's clock) and its source time (publish
// time), plus Foxglove channels (foxglove.LocationFix per ship, foxglove.SceneUpdate) so that
// Foxglove shows the fleet on its map with no plug-in. services/record/recorder.h has the log
// layout.
//
//   alongside-record [--out FILE] [--topics LIST] [--rotate-mb MB] [--rotate-s S]
//                    [--chunk-kb KB] [--flush-s S] [--compression zstd|none] [--fsync]
//                    [--no-foxglove] [--scene-rate-hz HZ] [--max-location-channels N]
//                    [--queue-limit N] [--grace-s S] [--status-s S]
//                    [--participant-profile P]
//                    [fleet options: --domain, --profiles, --time-scale, --duration-s,
//                     --epoch-unix-ns, --origin-lat-deg, --origin-lon-deg, --log-level]
//
// Crash safety: the MCAP writer (common/mcap) writes every record whole, a chunk in one write;
// the open chunk is written at least every --flush-s wall seconds, so a SIGKILL loses at most
// that much and leaves a file whose complete records the reader recovers (it names the torn
// tail). A write error (disk full, ...) is logged naming the file and the offset and ends the
// recorder with exit code 4: never silent loss. Samples the writer thread could not take in
// time (queue beyond --queue-limit) are counted and logged as dropped.
//
// Exit codes: 0 finished (--duration-s + --grace-s reached) or stopped by SIGINT/SIGTERM; 1 bad
// option or DDS start; 4 the log could not be written.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/mcap/mcap.h"
#include "common/record/topic_codec.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/record/recorder.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::kBadInput;
using service::kOk;
using service::positive_up_to;

constexpr int kWriteFailed = 4;
/// How often the writer thread drains the queue, wall time.
constexpr std::chrono::milliseconds kDrainPeriod{10};

std::string reader_profile(const record::TopicInfo& t) {
  return "record_" + std::string(record::short_name(t)) + "_reader";
}

std::string command_line(int argc, char** argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) {
    if (i > 0) out += ' ';
    out += argv[i];
  }
  return out;
}

}  // namespace

int run_record(int argc, char** argv) {
  CLI::App app{
      "alongside-record: records the fleet's Alongside DDS topics into an MCAP log (Protobuf "
      "messages with receive and source times, plus Foxglove LocationFix and SceneUpdate "
      "channels), crash-safe, with rotation by size or time."};
  service::FleetOptions fleet;
  fleet.identity = "recorder";
  std::string out_path;
  std::vector<std::string> topic_names;
  double rotate_mb = 0.0;
  double rotate_s = 0.0;
  double chunk_kb = 1024.0;
  double flush_s = 1.0;
  std::string compression = "zstd";
  bool fsync = false;
  bool no_foxglove = false;
  double scene_rate_hz = 2.0;
  std::size_t queue_limit = 1'000'000;
  double grace_s = 1.0;
  std::size_t max_location_channels = 1000;
  double status_s = 10.0;
  std::string participant_profile = "alongside_participant_high_rate";

  std::vector<std::string> all_topics;
  for (const record::TopicInfo& t : record::topics())
    all_topics.push_back(std::string(record::short_name(t)));

  app.add_option("--out", out_path,
                 "The MCAP log to write (with rotation: FILE's stem + _000.mcap, _001, ...). "
                 "Default: $ALONGSIDE_LOG_DIR/voyage.mcap under alongside-fleet, else required");
  app.add_option("--topics", topic_names,
                 "Topics to record, comma-separated or repeated: " + service::joined(all_topics) +
                     " (default: all)")
      ->delimiter(',')
      ->check(CLI::IsMember(all_topics));
  app.add_option("--rotate-mb", rotate_mb, "Start a new file after this many MB (0: never)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--rotate-s", rotate_s,
                 "Start a new file after this many scenario seconds of log time (0: never)")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  app.add_option("--chunk-kb", chunk_kb, "Close an MCAP chunk at this many kB (uncompressed)")
      ->check(CLI::Range(1.0, 65536.0))
      ->capture_default_str();
  app.add_option("--flush-s", flush_s,
                 "Write the open chunk at least every this many wall seconds (what a crash can "
                 "lose at most)")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--compression", compression, "Chunk compression: zstd or none")
      ->check(CLI::IsMember({"zstd", "none"}))
      ->capture_default_str();
  app.add_flag("--fsync", fsync,
               "fdatasync after every chunk (survives power loss, not only a "
               "crash; slower)");
  app.add_flag("--no-foxglove", no_foxglove,
               "Do not write the Foxglove channels (LocationFix per ship, SceneUpdate)");
  app.add_option("--scene-rate-hz", scene_rate_hz,
                 "foxglove.SceneUpdate messages per scenario second of log time")
      ->check(positive_up_to(100.0, "HZ"))
      ->capture_default_str();
  app.add_option("--max-location-channels", max_location_channels,
                 "LocationFix channels at most (one per ship); ships beyond are in the scene only")
      ->check(CLI::Range(std::size_t{0}, std::size_t{60'000}))
      ->capture_default_str();
  app.add_option("--queue-limit", queue_limit,
                 "Samples waiting for the writer at most; beyond, samples are dropped and counted")
      ->check(CLI::Range(std::size_t{1000}, std::size_t{100'000'000}))
      ->capture_default_str();
  app.add_option("--grace-s", grace_s,
                 "With --duration-s: keep recording this many scenario seconds after the end, for "
                 "the fleet's last samples")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--status-s", status_s,
                 "Wall seconds between two status lines (counts, bytes, messages on disk)")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--participant-profile", participant_profile,
                 "DDS participant profile (alongside_participant_high_rate: shared memory with a "
                 "16384-message port queue, so a busy moment does not lose best-effort samples)")
      ->capture_default_str();
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  service::read_fleet_environment(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }
  service::start_logging("alongside-record", fleet.log_level);

  if (out_path.empty()) {
    const char* log_dir = std::getenv("ALONGSIDE_LOG_DIR");
    if (log_dir == nullptr || *log_dir == '\0') {
      spdlog::error("option rejected: --out is required (no $ALONGSIDE_LOG_DIR)");
      return kBadInput;
    }
    out_path = (std::filesystem::path(log_dir) / "voyage.mcap").string();
  }
  recorder::Options options;
  for (const std::string& name : topic_names)
    options.topics.push_back(*record::topic_by_short_name(name));
  options.foxglove = !no_foxglove;
  options.scene_period_s = 1.0 / scene_rate_hz;
  options.queue_limit = queue_limit;
  options.max_location_channels = max_location_channels;

  std::optional<ais::LocalNedFrame> frame;
  try {
    frame.emplace(ais::GeoPoint{fleet.origin_lat_deg, fleet.origin_lon_deg});
  } catch (const std::invalid_argument& e) {
    spdlog::error("option rejected: origin: {}", e.what());
    return kBadInput;
  }
  std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  dds_start->options.profile = participant_profile;

  const std::int64_t epoch_unix_ns = service::fleet_epoch_unix_ns(fleet);
  dds::ScaledClock clock(fleet.time_scale, service::unix_ns_time_point(epoch_unix_ns));
  const double duration_s = fleet.duration_s.value_or(0.0);
  const std::int64_t end_ns = duration_s > 0.0 ? std::llround((duration_s + grace_s) * 1e9)
                                               : std::numeric_limits<std::int64_t>::max();

  mcap::WriterOptions writer_options;
  writer_options.library = "alongside-record";
  writer_options.profile = "";
  writer_options.chunk_bytes = static_cast<std::uint64_t>(chunk_kb * 1024.0);
  writer_options.compression =
      compression == "zstd" ? mcap::Compression::kZstd : mcap::Compression::kNone;
  writer_options.fsync = fsync;

  std::unique_ptr<recorder::LogSink> writer;
  std::optional<recorder::Recorder> rec;
  try {
    if (rotate_mb > 0.0 || rotate_s > 0.0) {
      // FILE's stem: voyage.mcap -> voyage_000.mcap, voyage_001.mcap, ...
      std::string stem = out_path;
      if (stem.size() > 5 && stem.substr(stem.size() - 5) == ".mcap") stem.resize(stem.size() - 5);
      writer = std::make_unique<recorder::SinkOf<mcap::RotatingWriter>>(
          stem, writer_options, static_cast<std::uint64_t>(rotate_mb * 1024.0 * 1024.0),
          static_cast<std::int64_t>(std::llround(rotate_s * 1e9)));
    } else {
      writer = std::make_unique<recorder::SinkOf<mcap::Writer>>(out_path, writer_options);
    }
    rec.emplace(*writer, *frame, options,
                std::map<std::string, std::string>{
                    {"epoch_unix_ns", std::to_string(epoch_unix_ns)},
                    {"time_scale", fmt::format("{}", fleet.time_scale)},
                    {"origin_lat_deg", fmt::format("{}", fleet.origin_lat_deg)},
                    {"origin_lon_deg", fmt::format("{}", fleet.origin_lon_deg)},
                    {"domain", std::to_string(fleet.domain)},
                    {"recorder", "alongside-record"},
                    {"command_line", command_line(argc, argv)}});
  } catch (const mcap::IoError& e) {
    spdlog::error("log open failed file={} error=\"{}\"", e.path(), e.what());
    return kWriteFailed;
  } catch (const std::invalid_argument& e) {
    spdlog::error("option rejected: {}", e.what());
    return kBadInput;
  }

  std::vector<std::string> recorded;
  for (const record::TopicInfo& t : record::topics()) {
    if (rec->records(t.topic)) recorded.push_back(std::string(record::short_name(t)));
  }
  spdlog::info(
      "start out={} topics={} rotate_mb={} rotate_s={} chunk_kb={} flush_s={} compression={} "
      "fsync={} foxglove={} scene_rate_hz={} queue_limit={} domain={} profiles={} "
      "participant_profile={} time_scale={} "
      "duration_s={} grace_s={} epoch_unix_ns={} origin_lat_deg={} origin_lon_deg={}",
      out_path, service::joined(recorded), rotate_mb, rotate_s, chunk_kb, flush_s, compression,
      fsync, !no_foxglove, scene_rate_hz, queue_limit, fleet.domain, dds_start->profiles_file,
      participant_profile, fleet.time_scale,
      duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled", grace_s, epoch_unix_ns,
      fleet.origin_lat_deg, fleet.origin_lon_deg);

  service::install_signal_handlers();
  std::jthread watcher = service::stop_clock_on_signal(clock);

  int code = kOk;
  std::string stop_reason = "duration";
  std::map<std::string, const dds::LinkStats*> reader_stats;
  {
    std::optional<dds::Participant> participant;
    std::optional<dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>> position_in;
    std::optional<dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>> static_in;
    std::optional<dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>> own_in;
    std::optional<dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>> command_in;
    std::optional<dds::Reader<dds::StationSetpoint, dds::StationSetpointPubSubType>> setpoint_in;
    std::optional<dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>>
        status_in;
    try {
      participant.emplace(dds_start->options);
      const auto open = [&](auto& reader, record::Topic topic) {
        if (!rec->records(topic)) return;
        const record::TopicInfo& t = record::topic_info(topic);
        reader.emplace(
            *participant, std::string(t.dds_topic), reader_profile(t),
            participant->partition("*"),  // secure: every partition
            [&rec, &clock](const auto& msg) { rec->on_sample(msg, clock.now_unix_ns()); });
        reader_stats[std::string(record::short_name(t))] = &reader->stats();
      };
      open(position_in, record::Topic::kPositionReport);
      open(static_in, record::Topic::kStaticVoyageData);
      open(own_in, record::Topic::kOwnShipState);
      open(command_in, record::Topic::kThrustCommand);
      open(setpoint_in, record::Topic::kStationSetpoint);
      open(status_in, record::Topic::kCoordinationStatus);
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }

    auto next_flush = std::chrono::steady_clock::now() +
                      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(flush_s));
    const auto status_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(status_s));
    auto next_status = std::chrono::steady_clock::now() + status_period;
    std::uint64_t dropped_logged = 0;
    try {
      for (;;) {
        const bool stopping = service::signal_count() > 0 || clock.stopped();
        const bool ended = clock.now_ns() >= end_ns;
        rec->drain();
        const auto now = std::chrono::steady_clock::now();
        if (now >= next_flush) {
          writer->flush();
          next_flush = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(flush_s));
        }
        if (now >= next_status || stopping || ended) {
          next_status = now + status_period;
          const recorder::Counts c = rec->counts();
          std::uint64_t received = 0, written = 0, dropped = 0, bytes = 0;
          for (const auto& [topic, tc] : c.topics) {
            received += tc.received;
            written += tc.written;
            dropped += tc.dropped;
            bytes += tc.bytes;
          }
          std::uint64_t dds_lost = 0;
          for (const auto& [name, stats] : reader_stats) dds_lost += stats->samples_lost.load();
          spdlog::info(
              "status t_s={:.1f} received={} written={} dropped={} dds_lost={} payload_bytes={} "
              "file_bytes={} messages_on_disk={} files={} location_fixes={} scene_updates={}",
              static_cast<double>(clock.now_ns()) * 1e-9, received, written, dropped, dds_lost,
              bytes, writer->bytes_written(), writer->messages_written(), writer->files().size(),
              c.location_fixes, c.scene_updates);
          if (dropped > dropped_logged) {
            spdlog::warn("samples dropped count={} (the writer fell behind; --queue-limit)",
                         dropped - dropped_logged);
            dropped_logged = dropped;
          }
        }
        if (stopping) {
          stop_reason = "signal";
          break;
        }
        if (ended) break;
        std::this_thread::sleep_for(kDrainPeriod);
      }
      // The readers go first, so that nothing arrives after the last drain.
      position_in.reset();
      static_in.reset();
      own_in.reset();
      command_in.reset();
      setpoint_in.reset();
      status_in.reset();
      reader_stats.clear();
      rec->drain();
      writer->close();
    } catch (const mcap::IoError& e) {
      spdlog::error("log write failed file={} offset={} error=\"{}\" (recording stopped)", e.path(),
                    e.offset(), e.what());
      code = kWriteFailed;
      stop_reason = "write_failed";
    }
  }
  const recorder::Counts c = rec->counts();
  std::string per_topic;
  for (const auto& [topic, tc] : c.topics) {
    const std::string name(record::short_name(record::topic_info(topic)));
    per_topic += fmt::format(" {}_received={} {}_written={} {}_dropped={}", name, tc.received, name,
                             tc.written, name, tc.dropped);
  }
  spdlog::info("stopped reason={} files={} file_bytes={} messages_on_disk={}{} signals={}",
               stop_reason, service::joined(writer->files()), writer->bytes_written(),
               writer->messages_written(), per_topic, service::signal_count());
  return code;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_record(argc, argv); }
