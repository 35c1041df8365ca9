// alongside-replay: republishes a recorded MCAP log (alongside-record's) on DDS (issue 8,
// docs/recording.md): at the recorded pace, k times faster, as fast as possible, or stepping
// on Enter; filtered by topic, ship and time window; once, N times or until stopped.
//
//   alongside-replay LOG [--speed K] [--step] [--step-s S] [--topics LIST] [--mmsi N ...]
//                    [--from-s S] [--to-s S] [--loops N | --loop] [--retime]
//                    [--wait-readers N] [--wait-readers-s S] [--position-profile P]
//                    [fleet options: --domain, --profiles, --time-scale, --epoch-unix-ns,
//                     --log-level, ...]
//
// Pace: sample i is published at scenario time start + (log_time_i - log_time_0) / K on this
// process's clock (--time-scale: at time scale 10, a log recorded at time scale 10 replays in
// the wall time it took). Samples keep every field as recorded (sequence numbers, source
// times), so a replay recorded again gives the same samples; --retime shifts source times
// (and ThrustCommand's input times) by (now - first log time) so that a live fleet takes them
// as current, and each further loop adds the loop's length to the times and the log's
// sequence span to the sequence numbers (receivers never see a sample twice).
// Writers: the fleet's writer profiles (position_report_writer, or --position-profile, ...),
// except for ThrustCommand and CoordinationStatus: replay_*_writer, as the fleet's but KEEP_ALL
// (a fast replay blocks rather than overwrite a sample a reader has not acknowledged).
// Before the first sample it waits for --wait-readers readers on every writer (0: no wait); at
// the end (not when stopped by a signal) it waits up to 5 s for the reliable readers'
// acknowledgements.
//
// Exit codes: 0 done or stopped by SIGINT/SIGTERM (or end of input when stepping); 1 bad option,
// a log that cannot be read, or DDS start.

#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/record/topic_codec.h"
#include "common/record/voyage.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"
#include "services/replay/replay_core.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

using service::kBadInput;
using service::kOk;
using service::positive_up_to;

/// Waits for a line on stdin, waking every 100 ms to check for a signal. False on EOF or signal.
bool wait_for_enter() {
  for (;;) {
    if (service::signal_count() > 0) return false;
    pollfd p{STDIN_FILENO, POLLIN, 0};
    const int r = ::poll(&p, 1, 100);
    if (r < 0 && errno != EINTR) return false;
    if (r > 0) {
      std::string line;
      return static_cast<bool>(std::getline(std::cin, line));
    }
  }
}

}  // namespace

int run_replay(int argc, char** argv) {
  CLI::App app{
      "alongside-replay: republishes a recorded MCAP log (alongside-record's) on the fleet's "
      "DDS topics, at the recorded pace, k times faster or stepping, with topic, ship and time "
      "filters."};
  std::string log_path;
  service::FleetOptions fleet;
  double speed = 1.0;
  bool step = false;
  double step_s = 0.0;
  std::vector<std::string> topic_names;
  std::vector<std::uint32_t> mmsi;
  std::optional<double> from_s, to_s;
  std::size_t loops = 1;
  bool loop_forever = false;
  bool retime = false;
  int wait_readers = 0;
  double wait_readers_s = 10.0;
  std::string position_profile = "position_report_writer";

  std::vector<std::string> all_topics;
  for (const record::TopicInfo& t : record::topics())
    all_topics.push_back(std::string(record::short_name(t)));

  app.add_option("log", log_path, "The MCAP log (a file, or the first of a rotated set)")
      ->required();
  app.add_option("--speed", speed,
                 "Replay this many times faster than recorded (1: the recorded pace; 0: as fast "
                 "as possible)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_flag("--step", step, "Publish one sample per line read on stdin (Enter)");
  app.add_option("--step-s", step_s,
                 "With --step: each Enter publishes this many seconds of log time instead")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--topics", topic_names,
                 "Topics to replay, comma-separated or repeated: " + service::joined(all_topics) +
                     " (default: all)")
      ->delimiter(',')
      ->check(CLI::IsMember(all_topics));
  app.add_option("--mmsi", mmsi,
                 "Replay only these ships (repeatable or comma-separated): PositionReport, "
                 "StaticVoyageData, OwnShipState by mmsi; ThrustCommand, StationSetpoint, "
                 "CoordinationStatus by vessel_mmsi")
      ->delimiter(',')
      ->check(CLI::Range(100'000'000U, 999'999'999U));
  app.add_option("--from-s", from_s, "Start this many seconds of log time after its first sample")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--to-s", to_s, "End this many seconds of log time after its first sample")
      ->check(CLI::Range(0.0, 1e9));
  app.add_option("--loops", loops, "Replay the log this many times")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1'000'000}))
      ->capture_default_str();
  app.add_flag("--loop", loop_forever, "Replay the log over and over until stopped");
  app.add_flag("--retime", retime,
               "Shift source times to now (and each loop by the log's length), sequence numbers "
               "by the log's span per loop, so that a live fleet takes the samples as current");
  app.add_option("--wait-readers", wait_readers,
                 "Before the first sample, wait for this many matched readers on every writer")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--wait-readers-s", wait_readers_s,
                 "Wall seconds to wait for them; then the replay starts anyway (logged)")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_option("--position-profile", position_profile,
                 "Writer profile of PositionReport: position_report_writer (the fleet's, matches "
                 "a follower) or ais_traffic_writer (AIS traffic)")
      ->check(CLI::IsMember({"position_report_writer", "ais_traffic_writer"}))
      ->capture_default_str();
  std::string partition;
  app.add_option("--partition", partition,
                 "DDS Security: the partition every writer publishes in (e.g. mmsi.257000001, "
                 "which only an identity authorised for that ship may use; docs/security.md). "
                 "Insecure: ignored (the default partition)");
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  service::read_fleet_environment(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }
  service::start_logging("alongside-replay", fleet.log_level);
  if (from_s && to_s && *to_s < *from_s) {
    spdlog::error("option rejected: --to-s {} is before --from-s {}", *to_s, *from_s);
    return kBadInput;
  }
  if (step_s > 0.0 && !step) {
    spdlog::error("option rejected: --step-s needs --step");
    return kBadInput;
  }

  record::Voyage voyage;
  try {
    voyage = record::read_voyage(log_path);
  } catch (const std::exception& e) {
    spdlog::error("log rejected: {}", e.what());
    return kBadInput;
  }
  for (const std::string& note : voyage.notes) spdlog::warn("log note: {}", note);

  replay::Filter filter;
  for (const std::string& name : topic_names)
    filter.topics.push_back(*record::topic_by_short_name(name));
  filter.mmsi = mmsi;
  filter.from_s = from_s;
  filter.to_s = to_s;
  const std::vector<replay::Event> events = replay::timeline(voyage, filter);
  if (events.empty()) {
    spdlog::error("nothing to replay file={} (no sample passes the filters)", log_path);
    return kBadInput;
  }
  const std::int64_t first_ns = events.front().log_time_ns;
  const std::int64_t span_ns = events.back().log_time_ns - first_ns;
  const std::uint64_t sequence_span = replay::sequence_span(voyage);

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  dds::ScaledClock clock(fleet.time_scale,
                         service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
  service::install_signal_handlers();
  std::jthread watcher = service::stop_clock_on_signal(clock);

  spdlog::info(
      "start log={} samples={} span_s={:.3f} speed={} step={} step_s={} topics={} mmsi={} "
      "from_s={} to_s={} loops={} retime={} wait_readers={} position_profile={} domain={} "
      "profiles={} time_scale={}",
      log_path, events.size(), static_cast<double>(span_ns) * 1e-9, speed, step, step_s,
      topic_names.empty() ? "all" : service::joined(topic_names),
      mmsi.empty() ? "all" : fmt::format("{}", fmt::join(mmsi, ",")),
      from_s ? fmt::format("{}", *from_s) : "start", to_s ? fmt::format("{}", *to_s) : "end",
      loop_forever ? "forever" : std::to_string(loops), retime, wait_readers, position_profile,
      fleet.domain, dds_start->profiles_file, fleet.time_scale);

  std::uint64_t published = 0, write_failed = 0;
  std::string stop_reason = "done";
  {
    std::optional<dds::Participant> participant;
    std::optional<dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>> position_out;
    std::optional<dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>> static_out;
    std::optional<dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>> own_out;
    std::optional<dds::Writer<dds::ThrustCommand, dds::ThrustCommandPubSubType>> command_out;
    std::optional<dds::Writer<dds::StationSetpoint, dds::StationSetpointPubSubType>> setpoint_out;
    std::optional<dds::Writer<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>>
        status_out;
    std::vector<std::function<bool(std::chrono::milliseconds)>> wait_match, wait_acks;
    try {
      participant.emplace(dds_start->options);
      std::vector<bool> used(record::topics().size(), false);
      for (const replay::Event& e : events) used[static_cast<std::size_t>(e.topic)] = true;
      const auto open = [&](auto& writer, record::Topic topic, const std::string& profile) {
        if (!used[static_cast<std::size_t>(topic)]) return;
        writer.emplace(*participant, std::string(record::topic_info(topic).dds_topic), profile,
                       partition.empty() ? dds::Partitions{} : participant->partition(partition));
        auto* w = &*writer;
        wait_match.push_back(
            [w, n = wait_readers](std::chrono::milliseconds t) { return w->wait_for_match(t, n); });
        wait_acks.push_back(
            [w](std::chrono::milliseconds t) { return w->wait_for_acknowledgments(t); });
      };
      open(position_out, record::Topic::kPositionReport, position_profile);
      open(static_out, record::Topic::kStaticVoyageData, "static_voyage_data_writer");
      open(own_out, record::Topic::kOwnShipState, "own_ship_state_writer");
      open(command_out, record::Topic::kThrustCommand, "replay_thrust_command_writer");
      open(setpoint_out, record::Topic::kStationSetpoint, "station_setpoint_writer");
      open(status_out, record::Topic::kCoordinationStatus, "replay_coordination_status_writer");
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }
    if (wait_readers > 0) {
      const auto deadline = std::chrono::steady_clock::now() +
                            std::chrono::milliseconds(std::llround(wait_readers_s * 1000.0));
      bool all = true;
      for (const auto& w : wait_match) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        all = w(std::max(left, std::chrono::milliseconds(0))) && all;
      }
      if (!all) {
        spdlog::warn("readers not matched wait_readers={} after_s={} (replaying anyway)",
                     wait_readers, wait_readers_s);
      }
    }

    const auto publish = [&](const replay::Event& e, const replay::Shift& shift) {
      bool ok = true;
      switch (e.topic) {
        case record::Topic::kPositionReport:
          ok = position_out->write(
              dds::to_dds(replay::shifted(voyage.position_reports[e.index].sample, shift)));
          break;
        case record::Topic::kStaticVoyageData:
          ok = static_out->write(
              dds::to_dds(replay::shifted(voyage.static_voyage_data[e.index].sample, shift)));
          break;
        case record::Topic::kOwnShipState:
          ok = own_out->write(
              dds::to_dds(replay::shifted(voyage.own_ship_states[e.index].sample, shift)));
          break;
        case record::Topic::kThrustCommand:
          ok = command_out->write(
              dds::to_dds(replay::shifted(voyage.thrust_commands[e.index].sample, shift)));
          break;
        case record::Topic::kStationSetpoint:
          ok = setpoint_out->write(
              dds::to_dds(replay::shifted(voyage.station_setpoints[e.index].sample, shift)));
          break;
        case record::Topic::kCoordinationStatus:
          ok = status_out->write(
              dds::to_dds(replay::shifted(voyage.coordination_statuses[e.index].sample, shift)));
          break;
      }
      if (ok) {
        ++published;
      } else if (write_failed++ == 0) {
        spdlog::warn("write failed topic={} (more only counted)",
                     record::topic_info(e.topic).dds_topic);
      }
    };

    // One loop's length on the log's time axis: its span plus one median-ish gap, so that the
    // first sample of a loop does not share the last one's time.
    const std::int64_t loop_ns =
        span_ns + std::max<std::int64_t>(1, events.size() > 1
                                                ? span_ns / static_cast<std::int64_t>(events.size())
                                                : 1'000'000'000);
    const std::int64_t start_ns = clock.now_ns();
    const std::int64_t retime_ns = retime ? clock.now_unix_ns() - first_ns : 0;
    bool stop = false;
    std::int64_t step_until_ns = std::numeric_limits<std::int64_t>::min();
    for (std::size_t loop = 0; !stop && (loop_forever || loop < loops); ++loop) {
      replay::Shift shift;
      if (retime) {
        shift.shift_ns = retime_ns + static_cast<std::int64_t>(loop) * loop_ns;
        shift.sequence_offset = static_cast<std::uint64_t>(loop) * sequence_span;
      }
      for (const replay::Event& e : events) {
        if (service::signal_count() > 0) {
          stop = true;
          stop_reason = "signal";
          break;
        }
        const std::int64_t offset_ns =
            e.log_time_ns - first_ns + static_cast<std::int64_t>(loop) * loop_ns;
        if (step) {
          if (step_s <= 0.0 || offset_ns > step_until_ns) {
            if (!wait_for_enter()) {
              stop = true;
              stop_reason = service::signal_count() > 0 ? "signal" : "end_of_input";
              break;
            }
            step_until_ns = offset_ns + std::llround(step_s * 1e9);
          }
        } else if (speed > 0.0) {
          const auto due = start_ns + static_cast<std::int64_t>(
                                          std::llround(static_cast<double>(offset_ns) / speed));
          if (!clock.sleep_until_scenario(due)) {
            stop = true;
            stop_reason = "signal";
            break;
          }
        }
        publish(e, shift);
      }
    }
    // The reliable readers' acknowledgements, 5 s in all (none when stopped by a signal: the
    // operator wants out, and a reader that died would hold every writer for the whole wait).
    if (stop_reason != "signal") {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      bool acked = true;
      for (const auto& w : wait_acks) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        acked = w(std::max(left, std::chrono::milliseconds(0))) && acked;
      }
      if (!acked) spdlog::warn("not every reliable reader acknowledged within 5 s");
    }
  }
  spdlog::info("stopped reason={} published={} write_failed={} signals={}", stop_reason, published,
               write_failed, service::signal_count());
  return kOk;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_replay(argc, argv); }
