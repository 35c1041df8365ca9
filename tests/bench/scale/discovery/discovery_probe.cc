// alongside-discovery-probe: one DDS participant for the discovery benchmark
// (alongside_discovery_bench, discovery_bench.cc; issue 10 part 2). One process is one
// participant (alongside::dds::Participant, profiles from deploy/qos/alongside_profiles.xml) with
// one Writer and one Reader of StaticVoyageData on the probe topic (default
// "alongside/discovery_probe"; profiles static_voyage_data_writer / static_voyage_data_reader:
// RELIABLE, TRANSIENT_LOCAL, so discovery has to finish the reliable SEDP exchange of both
// endpoints). It writes nothing: it only waits until its writer and its reader have each matched
// the endpoints of --expect other probes, then prints ONE line on stdout and keeps running until
// SIGINT/SIGTERM (clean shutdown: the participant is deleted, so peers see it leave at once):
//
//   ready start_unix_ns=<main() entry> unix_ns=<participant, writer and reader created>
//   matched_all wall_s=<s since main() entry> start_unix_ns=<..> unix_ns=<now> writer_matched=<n>
//               reader_matched=<n> [discovery_sent=<datagrams> discovery_received=<datagrams>
//               user_sent=<datagrams> user_received=<datagrams>]
//
// (one line each; "ready" comes first). Own endpoints: Fast DDS matches a participant's own
// writer and reader with each other like any other pair (EDP pairs local endpoints too), so the
// target is --expect + 1 matches on each endpoint; --own-matches 0 sets it to --expect for a
// build where that is not so. The bracketed counters appear when a fault profile is active
// (--fault-profile or ALONGSIDE_FAULT_PROFILE; the benchmark's --count-datagrams gives a
// pass-through one): datagrams the probe's fault transport saw (UDPv4 only, no shared memory)
// up to the instant of the match, by class (docs/fault_injection.md, "Classification").
//
// Discovery mode comes from the environment as for every Fast DDS process: with
// ROS_DISCOVERY_SERVER set ("127.0.0.1:p0;127.0.0.1:p1", the list position is the server id)
// Fast DDS makes the participant a Discovery Server CLIENT of those servers; without it, simple
// discovery (SPDP multicast). The probe logs which it saw.
//
//   alongside-discovery-probe --expect N [--domain D] [--profiles FILE] [--topic T]
//                             [--participant-profile NAME] [--match-timeout-s S]
//                             [--own-matches 0|1] [--fault-profile F] [--stop-with-parent]
//                             [--security-dir DIR --identity ID | --insecure] [--log-level L]
//
// Exit codes: 0 stopped by SIGINT/SIGTERM (after the match or not); 1 bad command line or DDS
// failure at start; 2 --match-timeout-s passed before the match ("match_timeout ..." on stdout).

#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>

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
constexpr int kMatchTimeout = 2;

/// Longest single wait, so that a signal ends the probe within this.
constexpr std::chrono::milliseconds kSlice{50};
/// Period of the progress log line while waiting for the match.
constexpr std::chrono::seconds kProgressPeriod{5};

using ProbeWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using ProbeReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

struct Options {
  int expect = 0;
  int own_matches = 1;
  int domain = 0;
  std::string profiles;
  std::string participant_profile = "alongside_participant";
  std::string topic = "alongside/discovery_probe";
  double match_timeout_s = 0.0;
  std::string fault_profile;
  std::string security_dir;
  std::string identity;
  bool insecure = false;
  bool stop_with_parent = false;
  std::string log_level = "info";
};

std::int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Prints one result line on stdout at once (the benchmark reads it through a pipe).
void emit(const std::string& line) {
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

std::string counters_suffix(const dds::Participant& participant) {
  const std::optional<dds::FaultCounters> c = participant.fault_counters();
  if (!c) return "";
  return " discovery_sent=" + std::to_string(c->sent_discovery.seen) +
         " discovery_received=" + std::to_string(c->received_discovery.seen) +
         " user_sent=" + std::to_string(c->sent_user.seen) +
         " user_received=" + std::to_string(c->received_user.seen);
}

/// Waits for the match (or a signal, or the timeout), prints the line, then waits for a signal.
int run_probe(const Options& o, dds::Participant& participant, std::int64_t start_unix_ns) {
  const auto start = std::chrono::steady_clock::now();
  ProbeWriter writer(participant, o.topic, "static_voyage_data_writer");
  ProbeReader reader(participant, o.topic, "static_voyage_data_reader", 1);
  emit("ready start_unix_ns=" + std::to_string(start_unix_ns) +
       " unix_ns=" + std::to_string(unix_ns_now()));

  const int target = o.expect + o.own_matches;
  const auto done = [target](const dds::LinkStats& s) { return s.matched.load() >= target; };
  const std::optional<std::chrono::steady_clock::time_point> deadline =
      o.match_timeout_s > 0.0
          ? std::optional(start + std::chrono::milliseconds(
                                      static_cast<std::int64_t>(o.match_timeout_s * 1000.0)))
          : std::nullopt;
  auto next_progress = start + kProgressPeriod;
  bool matched = false;
  while (service::signal_count() == 0) {
    // Each wait returns as soon as its endpoint's count is reached (woken by the listener).
    const bool w = writer.wait_for(done, kSlice);
    const bool r = reader.wait_for(done, kSlice);
    if (w && r) {
      matched = true;
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (deadline && now >= *deadline) {
      emit("match_timeout after_s=" + std::to_string(o.match_timeout_s) +
           " writer_matched=" + std::to_string(writer.stats().matched.load()) + " reader_matched=" +
           std::to_string(reader.stats().matched.load()) + " target=" + std::to_string(target));
      spdlog::error("match timeout after_s={} writer_matched={} reader_matched={} target={}",
                    o.match_timeout_s, writer.stats().matched.load(), reader.stats().matched.load(),
                    target);
      return kMatchTimeout;
    }
    if (now >= next_progress) {
      spdlog::info("waiting writer_matched={} reader_matched={} target={}",
                   writer.stats().matched.load(), reader.stats().matched.load(), target);
      next_progress += kProgressPeriod;
    }
  }
  if (matched) {
    const std::int64_t now_ns = unix_ns_now();
    const double since_participant_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.6f", static_cast<double>(now_ns - start_unix_ns) * 1e-9);
    emit(std::string("matched_all wall_s=") + wall +
         " start_unix_ns=" + std::to_string(start_unix_ns) + " unix_ns=" + std::to_string(now_ns) +
         " writer_matched=" + std::to_string(writer.stats().matched.load()) + " reader_matched=" +
         std::to_string(reader.stats().matched.load()) + counters_suffix(participant));
    spdlog::info(
        "matched_all wall_s={} since_participant_s={:.6f} writer_matched={} "
        "reader_matched={} target={}",
        wall, since_participant_s, writer.stats().matched.load(), reader.stats().matched.load(),
        target);
  }
  while (service::signal_count() == 0) std::this_thread::sleep_for(kSlice);
  spdlog::info("stopped reason=signal matched={} writer_matched={} reader_matched={}{}", matched,
               writer.stats().matched.load(), reader.stats().matched.load(),
               counters_suffix(participant));
  return kOk;
}

int run(int argc, char** argv) {
  const std::int64_t start_unix_ns = unix_ns_now();
  const pid_t parent = ::getppid();
  CLI::App app{
      "alongside-discovery-probe: one DDS participant with a StaticVoyageData writer and reader "
      "on the probe topic; prints 'ready ...' and then 'matched_all wall_s=... unix_ns=...' on "
      "stdout once both have matched --expect other probes, and runs until SIGINT/SIGTERM. "
      "Discovery Server client when ROS_DISCOVERY_SERVER is set, else simple discovery."};
  Options o;
  app.add_option("--expect", o.expect, "Other probes whose endpoints must match (N - 1)")
      ->required()
      ->check(CLI::Range(0, 10'000));
  app.add_option("--own-matches", o.own_matches,
                 "Matches of the probe's own writer and reader with each other, added to "
                 "--expect (Fast DDS pairs a participant's own endpoints: 1)")
      ->check(CLI::Range(0, 1))
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--profiles", o.profiles,
                 std::string("QoS profiles file (else FASTDDS_DEFAULT_PROFILES_FILE, else ") +
                     ALONGSIDE_DEFAULT_PROFILES_FILE + ")");
  app.add_option("--participant-profile", o.participant_profile,
                 "Participant profile (in --profiles, or in FASTRTPS_DEFAULT_PROFILES_FILE, "
                 "which Fast DDS loads first)")
      ->capture_default_str();
  app.add_option("--topic", o.topic,
                 "Probe topic (secured runs: a topic the identity's permissions allow)")
      ->capture_default_str();
  app.add_option("--match-timeout-s", o.match_timeout_s,
                 "Exit 2 with a 'match_timeout' line if not matched within this (0: wait until "
                 "signalled)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--fault-profile", o.fault_profile,
                 "Fault profile (docs/fault_injection.md; else ALONGSIDE_FAULT_PROFILE): UDPv4 "
                 "through the fault transport, whose datagram counters the matched_all line "
                 "then reports");
  app.add_option("--security-dir", o.security_dir,
                 "DDS Security: the PKI directory (make-pki.sh); else ALONGSIDE_SECURITY_DIR");
  app.add_option("--identity", o.identity, "Secured: the identity in --security-dir");
  app.add_flag("--insecure", o.insecure, "No DDS Security (the default without --security-dir)");
  app.add_flag("--stop-with-parent", o.stop_with_parent,
               "Stop (as on SIGTERM) when the parent process dies (prctl PR_SET_PDEATHSIG), so a "
               "killed benchmark leaves no probe behind");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }
  service::start_logging("alongside-discovery-probe", o.log_level);
  if (o.security_dir.empty() && !o.insecure) {
    if (const char* d = std::getenv("ALONGSIDE_SECURITY_DIR"); d && *d) o.security_dir = d;
  }
  if (!o.security_dir.empty() && o.insecure) {
    spdlog::error("option rejected: --security-dir and --insecure together");
    return kBadInput;
  }
  if (!o.security_dir.empty() && o.identity.empty()) {
    spdlog::error("option rejected: --identity: required with --security-dir");
    return kBadInput;
  }
  // Insecure unless --security-dir is given (the task's probe: a benchmark participant).
  if (o.security_dir.empty()) o.insecure = true;
  service::install_signal_handlers();
  if (o.stop_with_parent) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::raise(SIGTERM);  // the parent died before prctl
  }

  const char* ds = std::getenv("ROS_DISCOVERY_SERVER");
  dds::ParticipantOptions po;
  po.domain_id = o.domain;
  po.profiles_file = o.profiles;
  po.profile = o.participant_profile;
  po.fallback_profiles_file = ALONGSIDE_DEFAULT_PROFILES_FILE;
  po.fault_profile = o.fault_profile;
  po.security_dir = o.security_dir;
  po.identity = o.identity;
  po.insecure = o.insecure;
  try {
    dds::Participant participant(po);
    spdlog::info(
        "start domain={} profiles={} participant_profile={} topic={} expect={} own_matches={} "
        "discovery={} "
        "discovery_servers={} fault_profile={} security={} identity={}",
        o.domain, participant.profiles_file(), o.participant_profile, o.topic, o.expect,
        o.own_matches, ds && *ds ? "server_client" : "simple", ds && *ds ? ds : "none",
        participant.fault_profile().empty() ? "none" : participant.fault_profile(),
        participant.secure() ? "on" : "off", participant.identity());
    return run_probe(o, participant, start_unix_ns);
  } catch (const dds::DdsError& e) {
    spdlog::error("dds start failed: {}", e.what());
    return kBadInput;
  }
}

}  // namespace
}  // namespace alongside::bench

int main(int argc, char** argv) { return alongside::bench::run(argc, argv); }
