// alongside-ais: the AIS gateway (issue 7, item 2). NMEA 0183 AIVDM/AIVDO in, from any number
// of UDP ports, TCP servers, TCP clients and files, published on the fleet's DDS topics; and
// the fleet on DDS out again as NMEA, for chart plotters (OpenCPN) and other AIS software.
//
//   in   --input udp://HOST:PORT         datagrams (one or more lines each) on a bound port
//        --input tcp://HOST:PORT         a TCP client, reconnecting with backoff (0.5 s doubling
//                                        to --reconnect-max-s)
//        --input tcp-listen://HOST:PORT  a TCP server: any number of clients
//        --input file://PATH             plain NMEA, or with NMEA 4.10 tag blocks (\c:...*hh\),
//                                        replayed (--replay recorded|fast, --loop)
//   out  alongside/position_report     PositionReport per MMSI, profile ais_traffic_writer
//                                      (deadline 10 s; the follower takes an AIS leader with
//                                      --leader-link ais, profile
//                                      ais_leader_position_report_reader)
//        alongside/static_voyage_data  StaticVoyageData per MMSI (types 5, 19, 24 A/B merged),
//                                      profile static_voyage_data_writer, on change and every
//                                      --static-republish-s
//
//   in   alongside/position_report     every ship (fleet_position_report_reader) ...
//        alongside/static_voyage_data  ... and its static data (static_voyage_data_reader) ...
//        alongside/own_ship_state      ... and the own ship --own-mmsi (own_ship_state_reader)
//   out  --output udp://HOST:PORT        one datagram per sentence
//        --output tcp-listen://HOST:PORT chart plotters connect as TCP clients; each has a queue
//                                        of --client-queue-bytes and is dropped when it is full
//        --output file://PATH            the sentences, one a line
//        as AIVDM (the own ship as AIVDO): types 1 / 18 for position, 5 / 24 A+B for static data
//        (when first heard or changed and every --static-interval-s); --output-rate-limit-s per
//        MMSI. What this gateway itself published from NMEA is not sent back out (SelfEcho).
//
// Times (services/ais/gateway_core.h): source_time_ns is the tag block's c: time if there is
// one, else the receive time on the shared scaled clock (--time-scale, --epoch-unix-ns; the wall
// clock by default), refined by the report's UTC second (--utc-refine-max-s). A file replayed at
// recorded pace is re-timed to now, offsets kept (--no-retime keeps the recorded stamps); with
// --epoch-unix-ns the file's first line is due at the epoch (scenario time 0) if the clock has
// not reached it yet, so a recorded leader starts with the fleet.
// Sequence numbers count per MMSI from 0.
//
// Bad input: every nmea::Reject reason, and ais::validate failures, counted per input and logged
// at most once per --log-period-s per input and reason (first at once, then with the count
// since); nothing stops the gateway. A status line every --status-period-s (and a JSON object
// per line in --stats-out) carries every counter of every input and output.
//
// Exit codes: 0 stopped by SIGINT/SIGTERM, --duration-s reached or (--exit-at-eof) every file
// input finished; 1 bad command line (the message names the option and value), a socket that
// cannot be bound, or DDS failed at start.

#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/nmea/aivdm.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/ais/gateway_core.h"
#include "services/ais/net.h"
#include "services/common/dds_setup.h"
#include "services/common/fleet.h"

#ifndef ALONGSIDE_DEFAULT_PROFILES_FILE
#define ALONGSIDE_DEFAULT_PROFILES_FILE ""
#endif

namespace alongside {
namespace {

namespace net = gateway::net;
using gateway::Endpoint;
using gateway::Scheme;
using service::kBadInput;
using service::kOk;
using service::positive_up_to;

using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;

constexpr std::int64_t kSecondNs = 1'000'000'000;
/// Longest a poll waits (wall): the signal check, decoder timeouts, periodic work.
constexpr std::int64_t kMaxPollWaitNs = 50'000'000;
/// Lines of a file taken per loop turn in fast replay (the sockets are served in between).
constexpr int kFastBatch = 2000;
/// DDS samples queued for the loop at most (beyond: dropped, counted).
constexpr std::size_t kMaxInbox = 100'000;
constexpr std::size_t kReadChunk = 65536;

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// ---- inputs ------------------------------------------------------------------------------------

/// One stream of lines with its own decoder (a UDP port, a TCP connection, a file).
struct Source {
  explicit Source(nmea::Decoder::Options o, std::string p)
      : decoder(o), lines(nmea::kMaxLineLength), peer(std::move(p)) {}
  int fd = -1;
  nmea::Decoder decoder;
  net::LineSplitter lines;
  std::string peer;
  std::array<std::uint64_t, nmea::kRejectCount> counted{};  ///< decoder rejects already counted
};

struct Input {
  std::size_t index = 0;
  Endpoint ep;
  gateway::InputCounters counters;
  std::uint16_t bound_port = 0;
  int fd = -1;  ///< udp socket, listening socket, or the tcp client's socket (main->fd)
  std::unique_ptr<Source> main;                  ///< udp, tcp client, file
  std::vector<std::unique_ptr<Source>> clients;  ///< tcp-listen
  // tcp client
  bool connecting = false;
  bool connected = false;
  std::int64_t next_attempt_ns = 0;  ///< steady
  double backoff_s = 0.5;
  // file
  std::ifstream file;
  std::optional<gateway::ReplayTimeline> timeline;
  std::optional<std::string> pending_line;
  std::int64_t pending_due_ns = 0;  ///< clock Unix ns
  bool finished = false;
};

// ---- outputs -----------------------------------------------------------------------------------

struct Client {
  int fd = -1;
  std::string queue;
  std::string peer;
};

struct Output {
  std::size_t index = 0;
  Endpoint ep;
  gateway::OutputCounters counters;
  std::uint16_t bound_port = 0;
  int fd = -1;
  net::Address dest;
  std::ofstream file;
  std::vector<Client> clients;
};

/// What the DDS listener threads hand to the loop.
struct Inbox {
  std::mutex mutex;
  std::vector<ais::PositionReport> positions;
  std::vector<ais::StaticVoyageData> statics;
  std::vector<ais::OwnShipState> own;
  std::uint64_t dropped = 0;
  int event_fd = -1;
  void wake() const {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(event_fd, &one, sizeof(one));
  }
};

/// The first 100 characters of a line for a log, non-printable bytes as '?'.
std::string printable(std::string_view line) {
  std::string out(line.substr(0, 100));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7E) c = '?';
  }
  return out;
}

nlohmann::json rejects_json(const std::array<std::uint64_t, nmea::kRejectCount>& r) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 1; i < nmea::kRejectCount; ++i) {
    j[std::string(nmea::reject_name(static_cast<nmea::Reject>(i)))] = r[i];
  }
  return j;
}

std::string rejects_kv(const std::array<std::uint64_t, nmea::kRejectCount>& r) {
  std::string out;
  for (std::size_t i = 1; i < nmea::kRejectCount; ++i) {
    if (r[i] == 0) continue;
    out += " " + std::string(nmea::reject_name(static_cast<nmea::Reject>(i))) + "=" +
           std::to_string(r[i]);
  }
  return out.empty() ? " rejects=0" : out;
}

}  // namespace

int run_gateway(int argc, char** argv) {
  CLI::App app{
      "alongside-ais: AIS gateway. NMEA 0183 AIVDM/AIVDO from UDP, TCP and files -> "
      "PositionReport (alongside/position_report) and StaticVoyageData "
      "(alongside/static_voyage_data) per MMSI over Fast DDS; and the fleet on DDS -> AIVDM "
      "(own ship AIVDO) over UDP, TCP (chart plotters such as OpenCPN connect as clients) or a "
      "file. docs/ais_gateway.md."};
  service::FleetOptions fleet;
  fleet.identity = "ais";
  std::vector<std::string> input_args, output_args, allow_args, deny_args;
  std::string replay = "recorded";
  double replay_interval_s = 1.0;
  bool loop = false, no_retime = false, exit_at_eof = false, tag_blocks = false;
  int utc_refine_max_s = 10;
  double fragment_timeout_s = 2.0;
  double static_republish_s = 360.0;
  double static_interval_s = 360.0;
  double output_rate_limit_s = 0.0;
  std::optional<std::uint32_t> own_mmsi;
  double status_period_s = 10.0;
  double log_period_s = 10.0;
  std::string stats_out;
  std::size_t client_queue_bytes = 256 * 1024;
  std::size_t max_clients = 64;
  double reconnect_max_s = 30.0;

  app.add_option("--input", input_args,
                 "An NMEA source (repeatable): udp://HOST:PORT (bind; port 0: any free one, "
                 "logged), tcp://HOST:PORT (client, reconnects), tcp-listen://HOST:PORT (server), "
                 "file://PATH");
  app.add_option("--output", output_args,
                 "An NMEA sink for the fleet on DDS (repeatable): udp://HOST:PORT, "
                 "tcp-listen://HOST:PORT (OpenCPN: a TCP network connection to it), file://PATH");
  app.add_option("--replay", replay,
                 "File inputs: recorded (at the pace of the tag-block times, else one message "
                 "every --replay-interval-s) or fast (as fast as possible, stamps as recorded)")
      ->check(CLI::IsMember({"recorded", "fast"}))
      ->capture_default_str();
  app.add_option("--replay-interval-s", replay_interval_s,
                 "Recorded pace without tag-block times: scenario s between two messages")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  app.add_flag("--loop", loop, "File inputs: start again at the end (times continue)");
  app.add_flag("--no-retime", no_retime,
               "Recorded pace: keep the recorded tag-block times as source_time_ns (default: "
               "re-time to now, offsets kept, so that receivers' staleness checks pass)");
  app.add_flag("--exit-at-eof", exit_at_eof,
               "Exit 0 once every file input has finished (none may be another scheme)");
  app.add_option("--utc-refine-max-s", utc_refine_max_s,
                 "Refine a position's source time by its AIS UTC second when it is at most this "
                 "many s before the reference time (0: off); docs/ais_gateway.md")
      ->check(CLI::Range(0, 59))
      ->capture_default_str();
  app.add_option("--fragment-timeout-s", fragment_timeout_s,
                 "A multi-sentence message whose next part does not come within this (wall s) is "
                 "dropped and counted (fragment_timeout)")
      ->check(positive_up_to(600.0, "S"))
      ->capture_default_str();
  app.add_option("--static-republish-s", static_republish_s,
                 "NMEA -> DDS: publish each ship's StaticVoyageData again after this many "
                 "scenario s without a change (also on every change)")
      ->check(positive_up_to(86'400.0, "S"))
      ->capture_default_str();
  app.add_option("--static-interval-s", static_interval_s,
                 "DDS -> NMEA: send each ship's static data (type 5 or 24 A/B) again every this "
                 "many scenario s (also when first heard and on every change)")
      ->check(positive_up_to(86'400.0, "S"))
      ->capture_default_str();
  app.add_option("--output-rate-limit-s", output_rate_limit_s,
                 "DDS -> NMEA: least scenario s between two position messages of one MMSI (0: "
                 "every report)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--allow-mmsi", allow_args,
                 "Only these MMSIs, both directions (repeatable; comma lists; @FILE: one or more "
                 "a line, '#' comments). Default: all");
  app.add_option("--deny-mmsi", deny_args,
                 "Never these MMSIs, both directions (as --allow-mmsi; deny wins)");
  app.add_option("--own-mmsi", own_mmsi,
                 "The own ship: its OwnShipState (alongside/own_ship_state) and static data go "
                 "out as AIVDO")
      ->check(CLI::Range(100'000'000U, 999'999'999U));
  app.add_flag("--output-tag-blocks", tag_blocks,
               "Put a tag block \\c:<unix s>*hh\\ with the source time before each output message");
  app.add_option("--status-period-s", status_period_s,
                 "Scenario s between status lines (and --stats-out records)")
      ->check(positive_up_to(86'400.0, "S"))
      ->capture_default_str();
  app.add_option("--log-period-s", log_period_s,
                 "Bad input is logged at once, then at most once per this many wall s per input "
                 "and reason, with the count since")
      ->check(positive_up_to(86'400.0, "S"))
      ->capture_default_str();
  app.add_option("--stats-out", stats_out,
                 "JSON Lines file: one object of every counter per status period, and a final one");
  app.add_option("--client-queue-bytes", client_queue_bytes,
                 "tcp-listen outputs: bytes queued for one client at most; a client that falls "
                 "further behind is dropped")
      ->check(CLI::Range(std::size_t{1024}, std::size_t{1} << 30))
      ->capture_default_str();
  app.add_option("--max-clients", max_clients,
                 "tcp-listen inputs and outputs: clients at once (more are refused)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1024}))
      ->capture_default_str();
  app.add_option("--reconnect-max-s", reconnect_max_s,
                 "tcp:// inputs: longest wait (wall s) between two connection attempts; the wait "
                 "starts at 0.5 s and doubles")
      ->check(positive_up_to(3600.0, "S"))
      ->capture_default_str();
  service::add_fleet_options(app, fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  service::read_fleet_environment(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kBadInput;
  }
  service::start_logging("alongside-ais", fleet.log_level);

  // ---- config ------------------------------------------------------------------------------
  std::vector<Input> inputs;
  std::vector<Output> outputs;
  gateway::MmsiFilter filter;
  try {
    for (const std::string& a : input_args) {
      Input in;
      in.index = inputs.size();
      in.ep = gateway::parse_endpoint("--input", a, false);
      inputs.push_back(std::move(in));
    }
    for (const std::string& a : output_args) {
      Output out;
      out.index = outputs.size();
      out.ep = gateway::parse_endpoint("--output", a, true);
      outputs.push_back(std::move(out));
    }
    filter = gateway::MmsiFilter::from_options(allow_args, deny_args);
  } catch (const gateway::ConfigError& e) {
    spdlog::error("option rejected: {}", e.what());
    return kBadInput;
  }
  if (inputs.empty() && outputs.empty()) {
    spdlog::error("option rejected: no --input and no --output (nothing to do)");
    return kBadInput;
  }
  if (exit_at_eof && std::any_of(inputs.begin(), inputs.end(),
                                 [](const Input& i) { return i.ep.scheme != Scheme::kFile; })) {
    spdlog::error("option rejected: --exit-at-eof needs every --input to be file://");
    return kBadInput;
  }
  if (exit_at_eof && loop) {
    spdlog::error("option rejected: --exit-at-eof with --loop never ends");
    return kBadInput;
  }
  std::ofstream stats_file;
  if (!stats_out.empty()) {
    stats_file.open(stats_out, std::ios::trunc);
    if (!stats_file) {
      spdlog::error("option rejected: --stats-out '{}': cannot write", stats_out);
      return kBadInput;
    }
  }
  const bool fast = replay == "fast";
  const bool retime = !fast && !no_retime;
  nmea::Decoder::Options decoder_options;
  decoder_options.fragment_timeout_ns = std::llround(fragment_timeout_s * 1e9);

  // ---- sockets and files (bound before DDS, so a port in use fails fast) ------------------
  std::string err;
  for (Input& in : inputs) {
    const std::string what = "--input '" + in.ep.text + "'";
    if (in.ep.scheme == Scheme::kFile) {
      in.file.open(in.ep.path);
      if (!in.file) {
        spdlog::error("option rejected: {}: cannot read {}", what, in.ep.path);
        return kBadInput;
      }
      in.main = std::make_unique<Source>(decoder_options, in.ep.path);
      in.timeline.emplace(std::llround(replay_interval_s * 1e9));
      continue;
    }
    net::Address addr;
    const int type = in.ep.scheme == Scheme::kUdp ? SOCK_DGRAM : SOCK_STREAM;
    if (in.ep.scheme == Scheme::kTcp) continue;  // resolved at each attempt
    if (!net::resolve(in.ep.host, in.ep.port, type, true, addr, err)) {
      spdlog::error("option rejected: {}: {}", what, err);
      return kBadInput;
    }
    in.fd = in.ep.scheme == Scheme::kUdp ? net::bind_udp(addr, in.bound_port, err)
                                         : net::listen_tcp(addr, in.bound_port, err);
    if (in.fd < 0) {
      spdlog::error("option rejected: {}: {}", what, err);
      return kBadInput;
    }
    if (in.ep.scheme == Scheme::kUdp) {
      in.main = std::make_unique<Source>(decoder_options, in.ep.text);
    }
  }
  for (Output& out : outputs) {
    const std::string what = "--output '" + out.ep.text + "'";
    if (out.ep.scheme == Scheme::kFile) {
      out.file.open(out.ep.path, std::ios::trunc);
      if (!out.file) {
        spdlog::error("option rejected: {}: cannot write {}", what, out.ep.path);
        return kBadInput;
      }
      continue;
    }
    const bool udp = out.ep.scheme == Scheme::kUdp;
    if (!net::resolve(out.ep.host, out.ep.port, udp ? SOCK_DGRAM : SOCK_STREAM, !udp, out.dest,
                      err)) {
      spdlog::error("option rejected: {}: {}", what, err);
      return kBadInput;
    }
    out.fd = udp ? net::udp_sender(out.dest, err) : net::listen_tcp(out.dest, out.bound_port, err);
    if (out.fd < 0) {
      spdlog::error("option rejected: {}: {}", what, err);
      return kBadInput;
    }
  }

  const std::optional<service::DdsSetup> dds_start =
      service::dds_setup(fleet, ALONGSIDE_DEFAULT_PROFILES_FILE);
  if (!dds_start) return kBadInput;
  const double duration_s = fleet.duration_s.value_or(0.0);

  gateway::InboundOptions in_opts;
  in_opts.filter = filter;
  in_opts.utc_refine_max_s = utc_refine_max_s;
  in_opts.static_republish_ns = std::llround(static_republish_s * 1e9);
  gateway::Inbound inbound(in_opts);
  gateway::OutboundOptions out_opts;
  out_opts.filter = filter;
  out_opts.rate_limit_ns = std::llround(output_rate_limit_s * 1e9);
  out_opts.static_interval_ns = std::llround(static_interval_s * 1e9);
  out_opts.own_mmsi = own_mmsi;
  out_opts.tag_blocks = tag_blocks;
  gateway::Outbound outbound(out_opts, &inbound.echo());
  gateway::LogLimiter log_limit(std::llround(log_period_s * 1e9));

  std::string input_list, output_list;
  for (const Input& in : inputs) input_list += (input_list.empty() ? "" : ",") + in.ep.text;
  for (const Output& out : outputs) output_list += (output_list.empty() ? "" : ",") + out.ep.text;
  spdlog::info(
      "start inputs={} outputs={} replay={} replay_interval_s={} loop={} retime={} "
      "utc_refine_max_s={} fragment_timeout_s={} static_republish_s={} static_interval_s={} "
      "output_rate_limit_s={} allow_mmsi={} deny_mmsi={} own_mmsi={} status_period_s={} "
      "stats_out={} domain={} profiles={} time_scale={} duration_s={} position_writer="
      "ais_traffic_writer log_level={}",
      input_list.empty() ? "none" : input_list, output_list.empty() ? "none" : output_list, replay,
      replay_interval_s, loop, retime, utc_refine_max_s, fragment_timeout_s, static_republish_s,
      static_interval_s, output_rate_limit_s, filter.allow().size(), filter.deny().size(),
      own_mmsi ? std::to_string(*own_mmsi) : "none", status_period_s,
      stats_out.empty() ? "none" : stats_out, fleet.domain, dds_start->profiles_file,
      fleet.time_scale, duration_s > 0.0 ? std::to_string(duration_s) : "until_signalled",
      fleet.log_level);
  for (const Input& in : inputs) {
    if (in.ep.scheme == Scheme::kUdp || in.ep.scheme == Scheme::kTcpListen) {
      spdlog::info("input index={} url={} listening port={}", in.index, in.ep.text, in.bound_port);
    }
  }
  for (const Output& out : outputs) {
    if (out.ep.scheme == Scheme::kTcpListen) {
      spdlog::info("output index={} url={} listening port={}", out.index, out.ep.text,
                   out.bound_port);
    }
  }

  service::install_signal_handlers();
  std::signal(SIGPIPE, SIG_IGN);

  Inbox inbox;
  inbox.event_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (inbox.event_fd < 0) {
    spdlog::error("eventfd failed");
    return kBadInput;
  }
  std::uint64_t positions_published = 0, statics_published = 0, write_failed = 0;
  std::string stop_reason = "duration";
  {
    std::optional<dds::Participant> participant;
    std::optional<PositionWriter> position_out;
    std::optional<StaticWriter> static_out;
    std::optional<PositionReader> position_in;
    std::optional<StaticReader> static_in;
    std::optional<OwnStateReader> own_in;
    try {
      participant.emplace(dds_start->options);
      if (!inputs.empty()) {
        // Secure: the "ais" partition (radio reports are unauthenticated; never a fleet
        // ship's partition).
        const dds::Partitions part = participant->partition("ais");
        position_out.emplace(*participant, service::topics::kPositionReport, "ais_traffic_writer",
                             part);
        static_out.emplace(*participant, service::topics::kStaticVoyageData,
                           "static_voyage_data_writer", part);
      }
      if (!outputs.empty()) {
        position_in.emplace(*participant, service::topics::kPositionReport,
                            "fleet_position_report_reader", participant->partition("*"),
                            PositionReader::Callback([&inbox](const dds::PositionReport& m) {
                              {
                                std::lock_guard<std::mutex> lock(inbox.mutex);
                                if (inbox.positions.size() >= kMaxInbox) {
                                  ++inbox.dropped;
                                  return;
                                }
                                inbox.positions.push_back(dds::to_plain(m));
                              }
                              inbox.wake();
                            }));
        static_in.emplace(*participant, service::topics::kStaticVoyageData,
                          "static_voyage_data_reader", participant->partition("*"),
                          StaticReader::Callback([&inbox](const dds::StaticVoyageData& m) {
                            {
                              std::lock_guard<std::mutex> lock(inbox.mutex);
                              if (inbox.statics.size() >= kMaxInbox) {
                                ++inbox.dropped;
                                return;
                              }
                              inbox.statics.push_back(dds::to_plain(m));
                            }
                            inbox.wake();
                          }));
        if (own_mmsi) {
          own_in.emplace(*participant, service::topics::kOwnShipState, "own_ship_state_reader",
                         participant->partition(dds::ship_partition(*own_mmsi)),
                         OwnStateReader::Callback([&inbox](const dds::OwnShipState& m) {
                           {
                             std::lock_guard<std::mutex> lock(inbox.mutex);
                             if (inbox.own.size() >= kMaxInbox) {
                               ++inbox.dropped;
                               return;
                             }
                             inbox.own.push_back(dds::to_plain(m));
                           }
                           inbox.wake();
                         }));
        }
      }
    } catch (const dds::DdsError& e) {
      spdlog::error("dds start failed: {}", e.what());
      return kBadInput;
    }

    dds::ScaledClock clock(fleet.time_scale,
                           service::unix_ns_time_point(service::fleet_epoch_unix_ns(fleet)));
    const double scale = fleet.time_scale;
    const std::int64_t replay_anchor_ns =
        fleet.epoch_unix_ns ? *fleet.epoch_unix_ns : std::numeric_limits<std::int64_t>::min();
    const std::int64_t end_ns = duration_s > 0.0 ? std::llround(duration_s * 1e9)
                                                 : std::numeric_limits<std::int64_t>::max();
    const std::int64_t status_period_ns = std::llround(status_period_s * 1e9);
    std::int64_t next_status_ns = clock.now_unix_ns() + status_period_ns;
    std::uint64_t inbox_dropped = 0;
    bool file_input_warned_eof = false;

    // ---- helpers -----------------------------------------------------------------------------
    const auto publish = [&](const gateway::InboundResult& r, Input& in) {
      if (r.position) {
        if (position_out->write(dds::to_dds(*r.position))) {
          ++positions_published;
        } else {
          ++write_failed;
          ++in.counters.write_failed;
        }
      }
      if (r.static_data) {
        if (static_out->write(dds::to_dds(*r.static_data))) {
          ++statics_published;
        } else {
          ++write_failed;
          ++in.counters.write_failed;
        }
      }
    };
    // Counts the decoder's new rejects for `in` and logs them rate-limited.
    const auto count_rejects = [&](Input& in, Source& src, std::string_view line) {
      const auto& now_rejects = src.decoder.rejects();
      for (std::size_t i = 1; i < nmea::kRejectCount; ++i) {
        const std::uint64_t d = now_rejects[i] - src.counted[i];
        if (d == 0) continue;
        src.counted[i] = now_rejects[i];
        in.counters.rejects[i] += d;
        if (static_cast<nmea::Reject>(i) == nmea::Reject::kEmpty) continue;
        const std::string_view name = nmea::reject_name(static_cast<nmea::Reject>(i));
        const std::string key = std::to_string(in.index) + "/" + std::string(name);
        if (const auto suppressed = log_limit.should_log(key, steady_ns())) {
          spdlog::warn(
              "bad input index={} url={} source={} reason={} count={} suppressed_since_last={} "
              "line=\"{}\"",
              in.index, in.ep.text, src.peer, name, in.counters.rejects[i], *suppressed,
              printable(line));
        }
      }
    };
    const auto on_line = [&](Input& in, Source& src, std::string_view line,
                             std::optional<std::int64_t> retimed_ns) {
      ++in.counters.lines;
      const nmea::Decoder::Outcome o = src.decoder.feed(line, steady_ns());
      count_rejects(in, src, line);
      if (!o.message) return;
      ++in.counters.messages;
      const std::int64_t now = clock.now_unix_ns();
      // A re-timed file: the UTC second agrees with the recorded tag-block time, so refine in
      // recorded time, then shift to the re-timed instant (offsets kept); with no recorded time
      // there is nothing the UTC second can be matched to.
      const std::optional<std::int64_t> recorded = o.message->receiver_time_ns;
      const std::int64_t reference =
          retimed_ns ? recorded.value_or(*retimed_ns) : recorded.value_or(now);
      const std::int64_t shift = retimed_ns && recorded ? *retimed_ns - *recorded : 0;
      const bool refine = !retimed_ns || recorded.has_value();
      const gateway::InboundResult r =
          inbound.handle(*o.message, reference, now, in.counters, shift, refine);
      if (!r.dropped.empty() && r.dropped != "filtered") {
        const std::string key = std::to_string(in.index) + "/invalid";
        if (const auto suppressed = log_limit.should_log(key, steady_ns())) {
          spdlog::warn(
              "bad input index={} url={} source={} reason=invalid_field count={} "
              "suppressed_since_last={} mmsi={} error=\"{}\"",
              in.index, in.ep.text, src.peer, in.counters.invalid, *suppressed, o.message->mmsi,
              r.dropped);
        }
      }
      publish(r, in);
    };
    const auto feed_bytes = [&](Input& in, Source& src, std::string_view bytes, bool datagram) {
      src.lines.feed(bytes, [&](std::string_view l) { on_line(in, src, l, std::nullopt); });
      if (datagram) src.lines.flush([&](std::string_view l) { on_line(in, src, l, std::nullopt); });
    };
    const auto close_input_client = [&](Input& in, std::size_t k, const std::string& why) {
      Source& src = *in.clients[k];
      src.lines.flush([&](std::string_view l) { on_line(in, src, l, std::nullopt); });
      src.decoder.expire(std::numeric_limits<std::int64_t>::max() / 2);
      count_rejects(in, src, "");
      spdlog::info("input index={} url={} client={} closed ({})", in.index, in.ep.text, src.peer,
                   why);
      net::close_fd(src.fd);
      in.clients.erase(in.clients.begin() + static_cast<std::ptrdiff_t>(k));
    };
    const auto tcp_client_down = [&](Input& in, const std::string& why) {
      if (in.main) {
        in.main->lines.flush([&](std::string_view l) { on_line(in, *in.main, l, std::nullopt); });
        in.main->decoder.expire(std::numeric_limits<std::int64_t>::max() / 2);
        count_rejects(in, *in.main, "");
      }
      net::close_fd(in.fd);
      const bool was = in.connected;
      in.connected = in.connecting = false;
      in.next_attempt_ns = steady_ns() + std::llround(in.backoff_s * 1e9);
      const std::string key = std::to_string(in.index) + "/connect";
      if (was || log_limit.should_log(key, steady_ns())) {
        spdlog::warn("input index={} url={} {}; next attempt in {:.1f} s", in.index, in.ep.text,
                     why, in.backoff_s);
      }
      in.backoff_s = std::min(reconnect_max_s, in.backoff_s * 2.0);
    };
    const auto tcp_client_attempt = [&](Input& in) {
      net::Address addr;
      std::string e;
      if (!net::resolve(in.ep.host, in.ep.port, SOCK_STREAM, false, addr, e)) {
        tcp_client_down(in, e);
        return;
      }
      bool in_progress = false;
      in.fd = net::connect_tcp(addr, in_progress, e);
      if (in.fd < 0) {
        tcp_client_down(in, e);
        return;
      }
      in.main = std::make_unique<Source>(decoder_options, addr.text());
      in.connecting = in_progress;
      in.connected = !in_progress;
      if (in.connected) {
        ++in.counters.connections;
        in.backoff_s = 0.5;
        spdlog::info("input index={} url={} connected", in.index, in.ep.text);
      }
    };
    // One sentence to every output.
    const auto emit = [&](const std::vector<std::string>& sentences) {
      for (const std::string& s : sentences) {
        const std::string line = s + "\r\n";
        for (Output& out : outputs) {
          ++out.counters.sentences;
          if (out.ep.scheme == Scheme::kFile) {
            out.file << s << '\n';
            out.counters.bytes += s.size() + 1;
          } else if (out.ep.scheme == Scheme::kUdp) {
            const ssize_t n =
                ::sendto(out.fd, line.data(), line.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                         reinterpret_cast<const sockaddr*>(&out.dest.storage), out.dest.length);
            if (n < 0) {
              ++out.counters.errors;
            } else {
              out.counters.bytes += static_cast<std::uint64_t>(n);
            }
          } else {
            for (std::size_t k = 0; k < out.clients.size();) {
              Client& c = out.clients[k];
              if (c.queue.size() + line.size() > client_queue_bytes && !c.queue.empty()) {
                // Full: hand the kernel what it takes now; drop the client only if it still
                // cannot take this line (it is not reading).
                std::string e;
                const long sent = net::send_some(c.fd, c.queue, e);
                if (sent > 0) {
                  out.counters.bytes += static_cast<std::uint64_t>(sent);
                  c.queue.erase(0, static_cast<std::size_t>(sent));
                }
              }
              if (c.queue.size() + line.size() > client_queue_bytes) {
                spdlog::warn(
                    "output index={} url={} client={} dropped: queue full ({} bytes), it cannot "
                    "keep up",
                    out.index, out.ep.text, c.peer, c.queue.size());
                net::close_fd(c.fd);
                ++out.counters.clients_dropped;
                out.clients.erase(out.clients.begin() + static_cast<std::ptrdiff_t>(k));
                continue;
              }
              c.queue += line;
              ++k;
            }
          }
        }
      }
    };
    const auto flush_clients = [&](Output& out) {
      for (std::size_t k = 0; k < out.clients.size();) {
        Client& c = out.clients[k];
        std::string e;
        const long n = c.queue.empty() ? 0 : net::send_some(c.fd, c.queue, e);
        if (n < 0) {
          spdlog::info("output index={} url={} client={} closed ({})", out.index, out.ep.text,
                       c.peer, e);
          net::close_fd(c.fd);
          ++out.counters.errors;
          out.clients.erase(out.clients.begin() + static_cast<std::ptrdiff_t>(k));
          continue;
        }
        out.counters.bytes += static_cast<std::uint64_t>(n);
        c.queue.erase(0, static_cast<std::size_t>(n));
        ++k;
      }
    };
    const auto stats_json = [&](bool final_record) {
      nlohmann::json j;
      j["t_unix_ns"] = clock.now_unix_ns();
      j["final"] = final_record;
      j["dds"] = {{"positions_published", positions_published},
                  {"statics_published", statics_published},
                  {"write_failed", write_failed},
                  {"inbox_dropped", inbox_dropped},
                  {"ships", inbound.ships()},
                  {"position_readers", position_out ? position_out->stats().matched.load() : 0},
                  {"static_readers", static_out ? static_out->stats().matched.load() : 0}};
      const gateway::OutboundCounters& oc = outbound.counters();
      j["outbound"] = {{"positions_in", oc.positions_in},
                       {"statics_in", oc.statics_in},
                       {"own_states_in", oc.own_states_in},
                       {"echo_skipped", oc.echo_skipped},
                       {"filtered", oc.filtered},
                       {"rate_limited", oc.rate_limited},
                       {"invalid", oc.invalid},
                       {"messages_out", oc.messages_out}};
      j["inputs"] = nlohmann::json::array();
      for (const Input& in : inputs) {
        const gateway::InputCounters& c = in.counters;
        j["inputs"].push_back({{"index", in.index},
                               {"url", in.ep.text},
                               {"port", in.bound_port},
                               {"lines", c.lines},
                               {"messages", c.messages},
                               {"positions", c.positions},
                               {"statics", c.statics},
                               {"static_parts", c.static_parts},
                               {"filtered", c.filtered},
                               {"invalid", c.invalid},
                               {"connections", c.connections},
                               {"clients", in.clients.size()},
                               {"write_failed", c.write_failed},
                               {"finished", in.finished},
                               {"rejects", rejects_json(c.rejects)}});
      }
      j["outputs"] = nlohmann::json::array();
      for (const Output& out : outputs) {
        const gateway::OutputCounters& c = out.counters;
        j["outputs"].push_back({{"index", out.index},
                                {"url", out.ep.text},
                                {"port", out.bound_port},
                                {"sentences", c.sentences},
                                {"bytes", c.bytes},
                                {"clients", out.clients.size()},
                                {"clients_total", c.clients_total},
                                {"clients_dropped", c.clients_dropped},
                                {"errors", c.errors}});
      }
      return j;
    };
    const auto status = [&](bool final_record) {
      for (const Input& in : inputs) {
        const gateway::InputCounters& c = in.counters;
        spdlog::info(
            "{} input index={} url={} lines={} messages={} positions={} statics={} "
            "static_parts={} filtered={} invalid={} connections={} clients={} write_failed={}{}",
            final_record ? "final" : "status", in.index, in.ep.text, c.lines, c.messages,
            c.positions, c.statics, c.static_parts, c.filtered, c.invalid, c.connections,
            in.clients.size(), c.write_failed, rejects_kv(c.rejects));
      }
      for (const Output& out : outputs) {
        const gateway::OutputCounters& c = out.counters;
        spdlog::info(
            "{} output index={} url={} sentences={} bytes={} clients={} clients_total={} "
            "clients_dropped={} errors={}",
            final_record ? "final" : "status", out.index, out.ep.text, c.sentences, c.bytes,
            out.clients.size(), c.clients_total, c.clients_dropped, c.errors);
      }
      const gateway::OutboundCounters& oc = outbound.counters();
      spdlog::info(
          "{} dds positions_published={} statics_published={} write_failed={} ships={} "
          "positions_in={} statics_in={} own_states_in={} echo_skipped={} filtered_out={} "
          "rate_limited={} invalid_out={} messages_out={} inbox_dropped={}",
          final_record ? "final" : "status", positions_published, statics_published, write_failed,
          inbound.ships(), oc.positions_in, oc.statics_in, oc.own_states_in, oc.echo_skipped,
          oc.filtered, oc.rate_limited, oc.invalid, oc.messages_out, inbox_dropped);
      if (stats_file.is_open()) {
        stats_file << stats_json(final_record).dump() << '\n';
        stats_file.flush();
      }
    };
    // Reads the next line of a file input into pending_line (its due time set); false at EOF.
    const auto next_file_line = [&](Input& in) -> bool {
      std::string line;
      while (true) {
        if (std::getline(in.file, line)) break;
        if (!loop) return false;
        in.file.clear();
        in.file.seekg(0);
        in.timeline->restart();
        if (!std::getline(in.file, line)) return false;  // empty file
        break;
      }
      if (!line.empty() && line.back() == '\r') line.pop_back();
      nmea::Sentence s;
      const nmea::Reject r = nmea::parse_sentence(line, s);
      const bool ok = r == nmea::Reject::kNone;
      const std::int64_t t = in.timeline->recorded_time(ok ? s.tag.receiver_time_ns : std::nullopt,
                                                        !ok || s.fragment_number == 1);
      // The first line is due now, or at the fleet's epoch (scenario time 0) if the clock has
      // not reached it: a recorded leader starts with the fleet, as alongside-leader does.
      in.pending_due_ns =
          fast ? 0 : in.timeline->due(t, std::max(clock.now_unix_ns(), replay_anchor_ns));
      in.pending_line = std::move(line);
      return true;
    };

    for (Input& in : inputs) {
      if (in.ep.scheme == Scheme::kTcp) tcp_client_attempt(in);
    }

    // ---- loop --------------------------------------------------------------------------------
    std::vector<pollfd> fds;
    enum class Kind { kEvent, kInput, kInputClient, kOutputListen, kOutputClient };
    struct Ref {
      Kind kind;
      std::size_t a = 0, b = 0;
    };
    std::vector<Ref> refs;
    std::int64_t last_expire_ns = steady_ns();
    std::vector<char> buf(kReadChunk);
    while (true) {
      if (service::signal_count() > 0) {
        stop_reason = "signal";
        break;
      }
      if (clock.now_ns() > end_ns) break;  // --duration-s: scenario time since the epoch

      // File inputs: every line now due (or a batch in fast mode).
      std::int64_t next_due_wall_ns = kMaxPollWaitNs;
      bool all_files_done = !inputs.empty();
      for (Input& in : inputs) {
        if (in.ep.scheme != Scheme::kFile) {
          all_files_done = false;
          continue;
        }
        if (in.finished) continue;
        int taken = 0;
        while (true) {
          if (!in.pending_line && !next_file_line(in)) {
            in.finished = true;
            in.main->decoder.expire(std::numeric_limits<std::int64_t>::max() / 2);
            count_rejects(in, *in.main, "");
            spdlog::info("input index={} url={} finished lines={} messages={}", in.index,
                         in.ep.text, in.counters.lines, in.counters.messages);
            break;
          }
          const std::int64_t now = clock.now_unix_ns();
          if (!fast && in.pending_due_ns > now) {
            next_due_wall_ns = std::min<std::int64_t>(
                next_due_wall_ns,
                static_cast<std::int64_t>(static_cast<double>(in.pending_due_ns - now) / scale) +
                    1);
            break;
          }
          if (fast && taken >= kFastBatch) {
            next_due_wall_ns = 0;
            break;
          }
          const std::string line = std::move(*in.pending_line);
          in.pending_line.reset();
          on_line(in, *in.main, line,
                  retime ? std::optional<std::int64_t>(in.pending_due_ns) : std::nullopt);
          ++taken;
        }
        if (!in.finished) all_files_done = false;
      }
      if (all_files_done && exit_at_eof) {
        stop_reason = "eof";
        break;
      }
      if (all_files_done && !file_input_warned_eof) {
        file_input_warned_eof = true;
        spdlog::info("every file input finished; running on until stopped");
      }

      // Decoder timeouts.
      if (steady_ns() - last_expire_ns > 100'000'000) {
        last_expire_ns = steady_ns();
        for (Input& in : inputs) {
          if (in.main && !(in.ep.scheme == Scheme::kFile && in.finished)) {
            in.main->decoder.expire(last_expire_ns);
            count_rejects(in, *in.main, "");
          }
          for (auto& c : in.clients) {
            c->decoder.expire(last_expire_ns);
            count_rejects(in, *c, "");
          }
        }
      }

      // DDS -> NMEA.
      {
        std::vector<ais::PositionReport> positions;
        std::vector<ais::StaticVoyageData> statics;
        std::vector<ais::OwnShipState> own;
        {
          std::lock_guard<std::mutex> lock(inbox.mutex);
          positions.swap(inbox.positions);
          statics.swap(inbox.statics);
          own.swap(inbox.own);
          inbox_dropped = inbox.dropped;
        }
        const std::int64_t now = clock.now_unix_ns();
        for (const auto& d : statics) emit(outbound.on_static(d, now));
        for (const auto& r : positions) emit(outbound.on_position(r, now));
        for (const auto& s : own) emit(outbound.on_own_ship(s, now));
        if (!outputs.empty()) emit(outbound.due(now));
        if (!inputs.empty()) {
          for (const ais::StaticVoyageData& d : inbound.due_statics(now)) {
            if (static_out->write(dds::to_dds(d))) {
              ++statics_published;
            } else {
              ++write_failed;
            }
          }
        }
        for (Output& out : outputs) {
          if (out.ep.scheme == Scheme::kTcpListen) flush_clients(out);
          if (out.ep.scheme == Scheme::kFile) out.file.flush();
        }
        if (now >= next_status_ns) {
          next_status_ns = now + status_period_ns;
          status(false);
        }
      }

      // TCP client inputs due for another attempt.
      for (Input& in : inputs) {
        if (in.ep.scheme == Scheme::kTcp && in.fd < 0) {
          const std::int64_t wait = in.next_attempt_ns - steady_ns();
          if (wait <= 0) {
            tcp_client_attempt(in);
          } else {
            next_due_wall_ns = std::min(next_due_wall_ns, wait);
          }
        }
      }

      // ---- poll ----
      fds.clear();
      refs.clear();
      fds.push_back({inbox.event_fd, POLLIN, 0});
      refs.push_back({Kind::kEvent});
      for (Input& in : inputs) {
        if (in.fd >= 0) {
          const short ev = in.connecting ? POLLOUT : POLLIN;
          fds.push_back({in.fd, ev, 0});
          refs.push_back({Kind::kInput, in.index});
        }
        for (std::size_t k = 0; k < in.clients.size(); ++k) {
          fds.push_back({in.clients[k]->fd, POLLIN, 0});
          refs.push_back({Kind::kInputClient, in.index, k});
        }
      }
      for (Output& out : outputs) {
        if (out.ep.scheme != Scheme::kTcpListen) continue;
        fds.push_back({out.fd, POLLIN, 0});
        refs.push_back({Kind::kOutputListen, out.index});
        for (std::size_t k = 0; k < out.clients.size(); ++k) {
          const short ev =
              static_cast<short>(POLLIN | (out.clients[k].queue.empty() ? 0 : POLLOUT));
          fds.push_back({out.clients[k].fd, ev, 0});
          refs.push_back({Kind::kOutputClient, out.index, k});
        }
      }
      const std::int64_t wait_ns =
          std::clamp<std::int64_t>(std::min(next_due_wall_ns, kMaxPollWaitNs), 0, kMaxPollWaitNs);
      const timespec ts{static_cast<time_t>(wait_ns / kSecondNs),
                        static_cast<long>(wait_ns % kSecondNs)};
      const int n = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
      if (n <= 0) continue;  // timeout or EINTR (a signal: checked at the top)

      // Handle in reverse so that erasing a client does not shift the refs still to come.
      for (std::size_t i = fds.size(); i-- > 0;) {
        const short re = fds[i].revents;
        if (re == 0) continue;
        const Ref ref = refs[i];
        if (ref.kind == Kind::kEvent) {
          std::uint64_t v = 0;
          [[maybe_unused]] const ssize_t r = ::read(inbox.event_fd, &v, sizeof(v));
          continue;
        }
        if (ref.kind == Kind::kInput) {
          Input& in = inputs[ref.a];
          if (in.ep.scheme == Scheme::kUdp) {
            for (int burst = 0; burst < 256; ++burst) {
              const ssize_t got = ::recv(in.fd, buf.data(), buf.size(), MSG_DONTWAIT);
              if (got <= 0) break;
              feed_bytes(in, *in.main, std::string_view(buf.data(), static_cast<std::size_t>(got)),
                         true);
            }
          } else if (in.ep.scheme == Scheme::kTcpListen) {
            std::string peer, e;
            for (int fd = net::accept_client(in.fd, peer, e); fd >= 0;
                 fd = net::accept_client(in.fd, peer, e)) {
              if (in.clients.size() >= max_clients) {
                spdlog::warn("input index={} url={} client={} refused: --max-clients {}", in.index,
                             in.ep.text, peer, max_clients);
                ::close(fd);
                continue;
              }
              auto src = std::make_unique<Source>(decoder_options, peer);
              src->fd = fd;
              in.clients.push_back(std::move(src));
              ++in.counters.connections;
              spdlog::info("input index={} url={} client={} connected", in.index, in.ep.text, peer);
            }
          } else if (in.ep.scheme == Scheme::kTcp) {
            if (in.connecting) {
              std::string e;
              if ((re & (POLLOUT | POLLERR | POLLHUP)) != 0) {
                if (net::connect_finished(in.fd, e)) {
                  in.connecting = false;
                  in.connected = true;
                  in.backoff_s = 0.5;
                  ++in.counters.connections;
                  spdlog::info("input index={} url={} connected", in.index, in.ep.text);
                } else {
                  tcp_client_down(in, "connect failed: " + e);
                }
              }
              continue;
            }
            const ssize_t got = ::recv(in.fd, buf.data(), buf.size(), MSG_DONTWAIT);
            if (got > 0) {
              feed_bytes(in, *in.main, std::string_view(buf.data(), static_cast<std::size_t>(got)),
                         false);
            } else if (got == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
              tcp_client_down(in, got == 0 ? "disconnected by the server" : "receive failed");
            }
          }
          continue;
        }
        if (ref.kind == Kind::kInputClient) {
          Input& in = inputs[ref.a];
          Source& src = *in.clients[ref.b];
          const ssize_t got = ::recv(src.fd, buf.data(), buf.size(), MSG_DONTWAIT);
          if (got > 0) {
            feed_bytes(in, src, std::string_view(buf.data(), static_cast<std::size_t>(got)), false);
          } else if (got == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
            close_input_client(in, ref.b, got == 0 ? "end of stream" : "receive failed");
          }
          continue;
        }
        if (ref.kind == Kind::kOutputListen) {
          Output& out = outputs[ref.a];
          std::string peer, e;
          for (int fd = net::accept_client(out.fd, peer, e); fd >= 0;
               fd = net::accept_client(out.fd, peer, e)) {
            if (out.clients.size() >= max_clients) {
              spdlog::warn("output index={} url={} client={} refused: --max-clients {}", out.index,
                           out.ep.text, peer, max_clients);
              ::close(fd);
              continue;
            }
            out.clients.push_back({fd, {}, peer});
            ++out.counters.clients_total;
            spdlog::info("output index={} url={} client={} connected", out.index, out.ep.text,
                         peer);
            // A new plotter gets every ship's static data at once.
            // (Outbound::due() resends it on its own schedule; nothing to do here.)
          }
          continue;
        }
        if (ref.kind == Kind::kOutputClient) {
          Output& out = outputs[ref.a];
          Client& c = out.clients[ref.b];
          bool closed = (re & (POLLERR | POLLHUP)) != 0;
          if ((re & POLLIN) != 0) {
            const ssize_t got = ::recv(c.fd, buf.data(), buf.size(), MSG_DONTWAIT);
            if (got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
              closed = true;
          }
          if (closed) {
            spdlog::info("output index={} url={} client={} closed", out.index, out.ep.text, c.peer);
            net::close_fd(c.fd);
            out.clients.erase(out.clients.begin() + static_cast<std::ptrdiff_t>(ref.b));
            continue;
          }
          if ((re & POLLOUT) != 0) {
            std::string e;
            const long sent = net::send_some(c.fd, c.queue, e);
            if (sent > 0) {
              out.counters.bytes += static_cast<std::uint64_t>(sent);
              c.queue.erase(0, static_cast<std::size_t>(sent));
            }
          }
        }
      }
    }

    // ---- shutdown ----------------------------------------------------------------------------
    for (Input& in : inputs) {
      if (in.main) {
        in.main->lines.flush([&](std::string_view l) { on_line(in, *in.main, l, std::nullopt); });
      }
      for (auto& c : in.clients) net::close_fd(c->fd);
      net::close_fd(in.fd);
    }
    for (Output& out : outputs) {
      flush_clients(out);
      for (Client& c : out.clients) net::close_fd(c.fd);
      net::close_fd(out.fd);
      if (out.file.is_open()) out.file.flush();
    }
    status(true);
  }
  ::close(inbox.event_fd);
  spdlog::info(
      "stopped reason={} positions_published={} statics_published={} write_failed={} "
      "signals={}",
      stop_reason, positions_published, statics_published, write_failed, service::signal_count());
  return kOk;
}

}  // namespace alongside

int main(int argc, char** argv) { return alongside::run_gateway(argc, argv); }
