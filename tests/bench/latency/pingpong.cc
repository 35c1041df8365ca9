// alongside-pingpong: the bare Fast DDS round trip between two processes, the baseline of the
// latency benchmark (tests/bench/latency/latency_bench.cc). It uses the pipeline's own types
// and QoS profiles so that the only difference to the pipeline is the pipeline's own work:
//
//   ping  writes PositionReport   on alongside/bench/ping, profile position_report_writer
//   pong  reads  PositionReport   on alongside/bench/ping, profile position_report_reader, and
//         in the listener callback at once writes
//         ThrustCommand           on alongside/bench/pong, profile thrust_command_writer, with
//                                 the report's sequence_number
//   ping  reads  ThrustCommand    on alongside/bench/pong, profile thrust_command_reader
//
// Hops: the same two as the pipeline (leader -> follower: best-effort PositionReport;
// follower -> vessel: reliable ThrustCommand), without the control step between them.
//
// DDS Security (issue 9): with --security-dir the round trip runs as the secured pipeline does,
// on the pipeline's own topics (alongside/position_report, alongside/thrust_command: the
// governance's protection of each, signed reports, encrypted commands) in ship partitions of
// the bench's own MMSIs (--report-partition, --command-partition; default mmsi.257000101 and
// mmsi.257000102, apart from the fleet's), with identities whose roles allow exactly that: pong
// a follower (--identity, default bench_pong: role follower, MMSI 257000102, leader 257000101);
// ping writes as a leader (--identity, default bench_ping: role leader, MMSI 257000101) and,
// since no role both publishes reports and subscribes commands, reads with a second participant
// as that vessel (--reader-identity, default bench_ping_reader: role vessel, MMSI 257000102).
// alongside_latency_bench issues the three with make-pki.sh. --insecure (or
// ALONGSIDE_INSECURE=1) keeps the plain topics alongside/bench/ping|pong, one participant each.
// One of the two is required, as in every fleet process (ALONGSIDE_SECURITY_DIR as fallback).
//
//   alongside-pingpong --role ping|pong [--domain N] [--profiles FILE] [--samples N]
//                      [--rate-hz R] [--out CSV] [--match-timeout-s S] [--drain-s S]
//                      [--security-dir DIR [--identity NAME] [--reader-identity NAME]
//                      [--report-partition P] [--command-partition P] | --insecure]
//                      [--log-level L]
//
// ping: waits for both matches, then warms up (reports with sequence numbers from kWarmUpBase
// until one echo comes back, so both directions are matched end to end), then sends samples
// 0..N-1 on a fixed steady_clock grid at R Hz (sleep_until, like the leader's grid), stamping
// steady_clock just before write(); the reader callback stamps steady_clock on arrival. After
// the last sample it waits up to --drain-s for the last replies, then writes the CSV
// `sequence_number,rtt_ns` with one row per sample; a missing reply has an empty rtt_ns and is
// counted in the log's final line. pong echoes until signalled, or until it has echoed
// --samples measured samples (0: no limit) and then lingers 1 s for the reliable repairs.
//
// Exit codes: 0 done or stopped by SIGINT/SIGTERM (ping writes the rows it has); 1 bad command
// line, DDS failure at start, or no match / no echo before --match-timeout-s; 3 the CSV cannot
// be written.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/runtime.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/common/fleet.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside::bench {
namespace {

constexpr int kOk = 0;
constexpr int kBadInput = 1;
constexpr int kOutputFailed = 3;

constexpr const char* kPingTopic = "alongside/bench/ping";
constexpr const char* kPongTopic = "alongside/bench/pong";
/// Secured: the pipeline's topics (the permissions name them; the governance protects them).
constexpr const char* kSecurePingTopic = "alongside/position_report";
constexpr const char* kSecurePongTopic = "alongside/thrust_command";
/// Sequence numbers from here up are warm-up reports, echoed but not measured.
constexpr std::uint64_t kWarmUpBase = std::uint64_t{1} << 62;
/// A fictitious MMSI (as the services' test MMSIs) for the ping's PositionReports.
constexpr std::uint32_t kPingMmsi = 257'000'101;
/// Longest single sleep, so a signal ends a slow run within this.
constexpr std::chrono::milliseconds kMaxSleep{100};

using PingWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using PingReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using PongWriter = dds::Writer<dds::ThrustCommand, dds::ThrustCommandPubSubType>;
using PongReader = dds::Reader<dds::ThrustCommand, dds::ThrustCommandPubSubType>;

enum class Role { kPing, kPong };

struct Options {
  Role role = Role::kPing;
  int domain = 0;
  std::string profiles;
  std::uint64_t samples = 10'000;
  double rate_hz = 100.0;
  std::string out;
  double match_timeout_s = 15.0;
  double drain_s = 2.0;
  std::string log_level = "info";
  std::string security_dir;
  bool insecure = false;
  std::string identity;  ///< default per role: bench_ping / bench_pong
  std::string reader_identity = "bench_ping_reader";
  std::string report_partition = "mmsi.257000101";
  std::string command_partition = "mmsi.257000102";

  bool secure() const { return !security_dir.empty(); }
  const char* ping_topic() const { return secure() ? kSecurePingTopic : kPingTopic; }
  const char* pong_topic() const { return secure() ? kSecurePongTopic : kPongTopic; }
};

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::chrono::milliseconds to_ms(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000.0));
}

/// Sleeps until `until` (steady clock) in slices of at most kMaxSleep; false if a signal came.
bool sleep_until(std::chrono::steady_clock::time_point until) {
  while (service::signal_count() == 0) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= until) return true;
    std::this_thread::sleep_until(std::min(until, now + kMaxSleep));
  }
  return false;
}

/// A valid PositionReport (all fields 'not available' but mmsi and the sequence): the same
/// type and size as the leader's, with no AIS encoding cost.
dds::PositionReport make_report(std::uint64_t seq) {
  dds::PositionReport r;
  r.mmsi(kPingMmsi);
  r.ais_class(dds::AIS_CLASS_A);
  r.sequence_number(seq);
  r.navigation_status(dds::NAVIGATION_STATUS_NOT_AVAILABLE);
  r.rate_of_turn_deg_per_min(dds::ROT_NOT_AVAILABLE_DEG_PER_MIN);
  r.sog_kn(dds::SOG_NOT_AVAILABLE_KN);
  r.longitude_deg(dds::LONGITUDE_NOT_AVAILABLE_DEG);
  r.latitude_deg(dds::LATITUDE_NOT_AVAILABLE_DEG);
  r.cog_deg(dds::COG_NOT_AVAILABLE_DEG);
  r.true_heading_deg(dds::HEADING_NOT_AVAILABLE_DEG);
  r.utc_second(dds::UTC_SECOND_NOT_AVAILABLE);
  r.manoeuvre_indicator(dds::MANOEUVRE_NOT_AVAILABLE);
  return r;
}

int run_pong(const Options& o, dds::Participant& participant) {
  std::atomic<std::uint64_t> echoed{0}, measured{0}, write_failed{0};
  PongWriter out(participant, o.pong_topic(), "thrust_command_writer",
                 participant.partition(o.command_partition));
  PingReader in(participant, o.ping_topic(), "position_report_reader",
                participant.partition(o.report_partition),
                PingReader::Callback([&](const dds::PositionReport& r) {
                  dds::ThrustCommand c;
                  c.vessel_mmsi(r.mmsi());
                  c.sequence_number(r.sequence_number());
                  c.source_time_ns(r.source_time_ns());
                  c.leader_report_time_ns(r.source_time_ns());
                  if (!out.write(c)) {
                    write_failed.fetch_add(1);
                    return;
                  }
                  echoed.fetch_add(1);
                  if (r.sequence_number() < kWarmUpBase) measured.fetch_add(1);
                }));
  spdlog::info("pong ready ping_topic={} pong_topic={}", o.ping_topic(), o.pong_topic());
  std::string reason = "signal";
  while (service::signal_count() == 0) {
    if (o.samples > 0 && measured.load() >= o.samples) {
      reason = "samples";
      sleep_until(std::chrono::steady_clock::now() + std::chrono::seconds(1));
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  spdlog::info(
      "stopped reason={} echoed={} measured={} write_failed={} reports_lost={} "
      "listener_errors={} signals={}",
      reason, echoed.load(), measured.load(), write_failed.load(), in.stats().samples_lost.load(),
      in.stats().listener_errors.load(), service::signal_count());
  return kOk;
}

/// `participant` writes the reports, `reader` (the same one when insecure) reads the echoes.
int run_ping(const Options& o, dds::Participant& participant, dds::Participant& reader) {
  std::ofstream csv(o.out, std::ios::out | std::ios::trunc);
  if (!csv) {
    spdlog::error("--out {} cannot be written", o.out);
    return kOutputFailed;
  }
  const std::size_t n = o.samples;
  // Written by the listener thread, read by this one after the drain; -1: no reply yet.
  std::vector<std::atomic<std::int64_t>> recv_ns(n);
  for (auto& r : recv_ns) r.store(-1);
  std::vector<std::int64_t> send_ns(n, -1);
  std::atomic<std::uint64_t> replies{0}, warm_up_replies{0}, unexpected{0};

  PingWriter out(participant, o.ping_topic(), "position_report_writer",
                 participant.partition(o.report_partition));
  PongReader in(reader, o.pong_topic(), "thrust_command_reader",
                reader.partition(o.command_partition),
                PongReader::Callback([&](const dds::ThrustCommand& c) {
                  const std::int64_t now = steady_ns();
                  const std::uint64_t seq = c.sequence_number();
                  if (seq >= kWarmUpBase) {
                    warm_up_replies.fetch_add(1);
                  } else if (seq < n) {
                    std::int64_t none = -1;
                    if (recv_ns[seq].compare_exchange_strong(none, now)) replies.fetch_add(1);
                  } else {
                    unexpected.fetch_add(1);
                  }
                }));

  const auto match_timeout = to_ms(o.match_timeout_s);
  if (!out.wait_for_match(match_timeout) || !in.wait_for_match(match_timeout)) {
    spdlog::error("no pong matched within {} s (writer_matched={} reader_matched={})",
                  o.match_timeout_s, out.stats().matched.load(), in.stats().matched.load());
    return kBadInput;
  }
  // Warm-up: the pong's writer may not have matched our reader yet; send until one echo is back.
  const auto warm_up_end = std::chrono::steady_clock::now() + match_timeout;
  std::uint64_t warm_up_sent = 0;
  while (warm_up_replies.load() == 0) {
    if (service::signal_count() > 0) break;
    if (std::chrono::steady_clock::now() > warm_up_end) {
      spdlog::error("no echo within {} s of matching (warm_up_sent={})", o.match_timeout_s,
                    warm_up_sent);
      return kBadInput;
    }
    if (out.write(make_report(kWarmUpBase + warm_up_sent))) ++warm_up_sent;
    sleep_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(50));
  }
  spdlog::info("matched, warm-up echoed warm_up_sent={}; sending samples={} rate_hz={}",
               warm_up_sent, n, o.rate_hz);

  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate_hz));
  const auto start = std::chrono::steady_clock::now() + period;
  std::uint64_t sent = 0, write_failed = 0;
  std::string reason = "samples";
  for (std::size_t k = 0; k < n; ++k) {
    if (!sleep_until(start + period * static_cast<std::int64_t>(k))) {
      reason = "signal";
      break;
    }
    dds::PositionReport r = make_report(k);
    const std::int64_t t = steady_ns();
    r.source_time_ns(t);
    send_ns[k] = t;
    if (out.write(r)) {
      ++sent;
    } else {
      ++write_failed;
      send_ns[k] = -1;
    }
  }
  const auto drain_end = std::chrono::steady_clock::now() + to_ms(o.drain_s);
  while (replies.load() < sent && std::chrono::steady_clock::now() < drain_end &&
         service::signal_count() == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  csv << "sequence_number,rtt_ns\n";
  std::uint64_t missing = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (send_ns[k] < 0 && reason == "signal") break;  // not sent: the run was stopped
    const std::int64_t r = recv_ns[k].load();
    csv << k << ',';
    if (send_ns[k] >= 0 && r >= 0) {
      csv << (r - send_ns[k]);
    } else {
      ++missing;
    }
    csv << '\n';
  }
  csv.flush();
  if (!csv) {
    spdlog::error("--out {} write failed", o.out);
    return kOutputFailed;
  }
  spdlog::info(
      "stopped reason={} sent={} write_failed={} replies={} missing={} unexpected={} "
      "replies_lost={} out={} signals={}",
      reason, sent, write_failed, replies.load(), missing, unexpected.load(),
      in.stats().samples_lost.load(), o.out, service::signal_count());
  return kOk;
}

int run(int argc, char** argv) {
  CLI::App app{
      "alongside-pingpong: bare Fast DDS round trip (PositionReport out on alongside/bench/ping, "
      "ThrustCommand back on alongside/bench/pong) with the pipeline's types and QoS profiles; "
      "the baseline of alongside_latency_bench."};
  Options o;
  app.add_option("--role", o.role, "ping: sends and measures; pong: echoes")
      ->required()
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, Role>{{"ping", Role::kPing}, {"pong", Role::kPong}},
          CLI::ignore_case))
      ->option_text("ping|pong REQUIRED");
  app.add_option("--domain", o.domain, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--profiles", o.profiles,
                 std::string("QoS profiles file (else FASTDDS_DEFAULT_PROFILES_FILE, else ") +
                     ALONGSIDE_DEFAULT_PROFILES_FILE + ")");
  app.add_option("--samples", o.samples,
                 "ping: measured samples to send; pong: exit after echoing this many (0: run "
                 "until signalled)")
      ->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "ping: samples per second (a fixed steady_clock grid)")
      ->check(CLI::Range(0.1, 10'000.0))
      ->capture_default_str();
  app.add_option("--out", o.out,
                 "ping: CSV file, one row per sample: sequence_number,rtt_ns (rtt_ns empty: no "
                 "reply); required for ping");
  app.add_option("--match-timeout-s", o.match_timeout_s,
                 "ping: seconds to wait for the match, and again for the first warm-up echo")
      ->check(CLI::Range(0.1, 600.0))
      ->capture_default_str();
  app.add_option("--drain-s", o.drain_s, "ping: seconds to wait for replies after the last sample")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--security-dir", o.security_dir,
                 "DDS Security: the PKI directory (make-pki.sh); else ALONGSIDE_SECURITY_DIR");
  app.add_flag("--insecure", o.insecure,
               "No DDS Security (plain topics alongside/bench/ping|pong); else "
               "ALONGSIDE_INSECURE=1");
  app.add_option("--identity", o.identity,
                 "Secured: the identity (ping: its report writer's) (default: bench_ping for "
                 "ping, bench_pong for pong)");
  app.add_option("--reader-identity", o.reader_identity,
                 "Secured ping: the identity of the participant reading the echoes")
      ->capture_default_str();
  app.add_option("--report-partition", o.report_partition,
                 "Secured: the partition of the PositionReports")
      ->capture_default_str();
  app.add_option("--command-partition", o.command_partition,
                 "Secured: the partition of the ThrustCommand echoes")
      ->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }
  const bool ping = o.role == Role::kPing;
  service::start_logging(ping ? "alongside-pingpong-ping" : "alongside-pingpong-pong", o.log_level);
  if (ping && (o.out.empty() || o.samples == 0)) {
    spdlog::error("ping needs --out and --samples > 0");
    return kBadInput;
  }
  // Flags win over the environment, as in every fleet process.
  if (o.security_dir.empty() && !o.insecure) {
    if (const char* d = std::getenv("ALONGSIDE_SECURITY_DIR"); d && *d) {
      o.security_dir = d;
    } else if (const char* i = std::getenv("ALONGSIDE_INSECURE"); i && std::string(i) == "1") {
      o.insecure = true;
    }
  }
  if (!o.security_dir.empty() && o.insecure) {
    spdlog::error("option rejected: --security-dir and --insecure together");
    return kBadInput;
  }
  if (o.identity.empty()) o.identity = ping ? "bench_ping" : "bench_pong";
  service::install_signal_handlers();

  dds::ParticipantOptions po;
  po.domain_id = o.domain;
  po.profiles_file = o.profiles;
  po.fallback_profiles_file = ALONGSIDE_DEFAULT_PROFILES_FILE;
  po.security_dir = o.security_dir;
  po.insecure = o.insecure;
  po.identity = o.secure() ? o.identity : "";
  try {
    dds::Participant participant(po);
    spdlog::info(
        "start role={} domain={} profiles={} participant_profile={} samples={} rate_hz={} "
        "security={} identity={} ping_topic={} pong_topic={}",
        ping ? "ping" : "pong", o.domain, participant.profiles_file(), po.profile, o.samples,
        o.rate_hz, o.secure() ? "on" : "off", participant.identity(), o.ping_topic(),
        o.pong_topic());
    if (!ping) return run_pong(o, participant);
    if (!o.secure()) return run_ping(o, participant, participant);
    dds::ParticipantOptions ro = po;
    ro.identity = o.reader_identity;
    dds::Participant reader(ro);
    return run_ping(o, participant, reader);
  } catch (const dds::DdsError& e) {
    spdlog::error("dds start failed: {}", e.what());
    return kBadInput;
  }
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) { return alongside::bench::run(argc, argv); }
