#pragma once
// alongside::ais_gateway core: what alongside-ais does between its sockets and its DDS endpoints,
// with neither in sight (style.md: a service is a thin shell round a tested core).
//
//   NMEA in:  line -> nmea::Decoder (per connection) -> AisMessage -> Inbound::handle()
//             -> MMSI filter -> source time (tag block c:, else receive time; UTC-second
//             refinement; replay retiming) -> ais::validate -> PositionReport (sequence number
//             per MMSI from 0) / StaticVoyageData (one per MMSI, 19 / 24 A / 24 B merged by
//             nmea::merge_static, published when it changes and every static_republish_ns).
//   NMEA out: DDS sample -> Outbound::on_*() -> not this gateway's own echo (SelfEcho) -> MMSI
//             filter -> per-MMSI rate limit -> nmea::encode_position / encode_static (AIVDO for
//             the own ship) -> sentences; static data again every static_interval_ns.
//
// Times are ns since the Unix epoch (scenario time of the shared scaled clock when the gateway
// runs in a fleet; the wall clock at time scale 1). Single-threaded: the process calls
// everything from its poll loop.
//
// UTC-second refinement (refine_with_utc_second): a position report carries the UTC second
// (0-59) of the GNSS fix its position comes from. With reference time T (the tag block's
// receiver time or the receive time), the source time is the fix time of
// nmea::ais_fix_time_ns (common/nmea/ais_time.h, the same function the AIS-rate twin uses):
//   d = (floor_s(T) mod 60 - utc_second) mod 60,   t = floor_s(T) - d   (whole seconds)
// i.e. the latest whole UTC second <= T with that second of the minute (a 1 Hz GNSS receiver
// fixes on the second, so this is exact; docs/ais_rate.md shows what stamping at arrival
// costs instead). If d > max_s (10 s by default: AIS latency is seconds, so a larger d is a
// wrapped minute or a wrong clock) T is kept, as it is for UTC second 60-63 (n/a, manual,
// dead reckoning, inoperative).

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/ais/messages.h"
#include "common/nmea/aivdm.h"

namespace alongside::gateway {

/// A bad option value at start: what() names the option and the value.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// ---- endpoints ---------------------------------------------------------------------------------

enum class Scheme { kUdp, kTcp, kTcpListen, kFile };
std::string_view scheme_name(Scheme s);

/// One --input or --output: udp://HOST:PORT, tcp://HOST:PORT (input: a client reconnecting with
/// backoff), tcp-listen://HOST:PORT (a server for several clients), file://PATH.
struct Endpoint {
  Scheme scheme = Scheme::kUdp;
  std::string host;        ///< IPv4 address or name; "[::1]" forms keep the brackets off
  std::uint16_t port = 0;  ///< 0 only for listening / bound sockets (the kernel picks one)
  std::string path;        ///< file://
  std::string text;        ///< the option value as given
};

/// Parses one --input (is_output false) or --output value. Inputs: udp (bound, port 0 allowed),
/// tcp, tcp-listen (port 0 allowed), file (must exist and be readable). Outputs: udp (port
/// 1-65535 required), tcp-listen, file (its directory must exist).
/// @throws ConfigError "--input 'udp://x:99999': port 99999 out of range 0-65535"-style.
Endpoint parse_endpoint(std::string_view option, std::string_view value, bool is_output);

// ---- MMSI allow / deny -------------------------------------------------------------------------

/// Allow and deny lists, applied to NMEA -> DDS and DDS -> NMEA alike: a ship passes if the
/// allow list is empty or holds it, and the deny list does not (deny wins).
class MmsiFilter {
 public:
  MmsiFilter() = default;
  /// Each entry: one MMSI, a comma-separated list, or @FILE (MMSIs separated by commas,
  /// whitespace or new lines; '#' starts a comment). @throws ConfigError naming the option,
  /// the entry and (for files) the line.
  static MmsiFilter from_options(const std::vector<std::string>& allow,
                                 const std::vector<std::string>& deny);
  bool passes(std::uint32_t mmsi) const;
  const std::set<std::uint32_t>& allow() const { return allow_; }
  const std::set<std::uint32_t>& deny() const { return deny_; }

 private:
  std::set<std::uint32_t> allow_, deny_;
};

// ---- times -------------------------------------------------------------------------------------

/// The header's UTC-second refinement. max_s 0: off (returns reference_ns).
std::int64_t refine_with_utc_second(std::int64_t reference_ns, std::uint8_t utc_second, int max_s);

/// Recorded-pace replay of a file: recorded times (tag block c:, or synthesised) mapped onto the
/// clock. The first line's recorded time t0 lands at the clock's now T0 when it is read; a line
/// recorded at t is due at T0 + (t - t0), and its re-timed stamp is that instant (offsets kept).
class ReplayTimeline {
 public:
  /// @param interval_ns recorded-time step for a message without a tag-block time.
  explicit ReplayTimeline(std::int64_t interval_ns) : interval_ns_(interval_ns) {}
  /// The recorded time of the next line: its tag time, or the previous one + interval when it
  /// starts a message (first fragment or unparsable), the previous one when it continues one.
  std::int64_t recorded_time(std::optional<std::int64_t> tag_time_ns, bool starts_message);
  /// The clock instant (Unix ns) recorded time t is due at; the first call anchors t at now.
  std::int64_t due(std::int64_t recorded_ns, std::int64_t now_ns);
  /// Loop: the file starts again; its times continue after the last one (+ interval).
  void restart();
  std::optional<std::int64_t> offset_ns() const { return offset_; }

 private:
  std::int64_t interval_ns_;
  std::optional<std::int64_t> last_recorded_;
  std::optional<std::int64_t> first_recorded_;
  std::optional<std::int64_t> offset_;  ///< due = recorded + offset
  std::int64_t loop_shift_ns_ = 0;      ///< added to recorded times after a restart
  bool restarted_ = false;
};

// ---- rate-limited logging ----------------------------------------------------------------------

/// "First one, then at most once per period per key, with the count since": should_log(key, now)
/// says whether to log now and how many were suppressed since the last line.
class LogLimiter {
 public:
  explicit LogLimiter(std::int64_t period_ns) : period_ns_(period_ns) {}
  /// nullopt: do not log (counted as suppressed); a value: log, with that many suppressed since.
  std::optional<std::uint64_t> should_log(const std::string& key, std::int64_t now_ns);

 private:
  struct Entry {
    std::int64_t last_ns = 0;
    std::uint64_t suppressed = 0;
  };
  std::int64_t period_ns_;
  std::map<std::string, Entry> entries_;
};

// ---- counters ----------------------------------------------------------------------------------

/// Per input: lines read, decoder outcomes per Reject reason, and what became of messages.
struct InputCounters {
  std::uint64_t lines = 0;
  std::uint64_t messages = 0;      ///< decoded AisMessages
  std::uint64_t positions = 0;     ///< PositionReports published
  std::uint64_t statics = 0;       ///< StaticVoyageData published (changes and periodic)
  std::uint64_t filtered = 0;      ///< dropped by the MMSI allow / deny list
  std::uint64_t invalid = 0;       ///< rejected by ais::validate after decoding
  std::uint64_t static_parts = 0;  ///< 5 / 19 / 24 messages merged
  std::uint64_t connections = 0;   ///< TCP connections made / accepted so far
  std::uint64_t write_failed = 0;  ///< the DDS writer refused a sample
  std::array<std::uint64_t, nmea::kRejectCount> rejects{};
};

/// Per output.
struct OutputCounters {
  std::uint64_t sentences = 0;  ///< lines sent (to every client: counted once)
  std::uint64_t bytes = 0;
  std::uint64_t clients = 0;          ///< TCP clients now
  std::uint64_t clients_total = 0;    ///< accepted so far
  std::uint64_t clients_dropped = 0;  ///< dropped: queue full (could not keep up)
  std::uint64_t errors = 0;           ///< send / write errors
};

/// DDS -> NMEA, over all outputs.
struct OutboundCounters {
  std::uint64_t positions_in = 0;  ///< PositionReports heard
  std::uint64_t statics_in = 0;
  std::uint64_t own_states_in = 0;  ///< OwnShipState of --own-mmsi
  std::uint64_t echo_skipped = 0;   ///< this gateway's own samples (not re-emitted)
  std::uint64_t filtered = 0;       ///< MMSI allow / deny
  std::uint64_t rate_limited = 0;   ///< inside --output-rate-limit-s of the MMSI's last one
  std::uint64_t invalid = 0;        ///< failed ais::validate or the encoder
  std::uint64_t messages_out = 0;   ///< AIS messages encoded (type 5 / 24 A+B count once)
};

// ---- the gateway's own samples -----------------------------------------------------------------

/// What this gateway published from NMEA, so that its own DDS readers do not send it back out
/// as NMEA (a loop): the last few (sequence_number, source_time_ns) per MMSI and topic. Its own
/// readers hear its writers at once (intra-process), so a handful per MMSI suffices.
class SelfEcho {
 public:
  void published_position(const ais::PositionReport& r);
  void published_static(const ais::StaticVoyageData& d);
  bool is_echo(const ais::PositionReport& r) const;
  bool is_echo(const ais::StaticVoyageData& d) const;

 private:
  static constexpr std::size_t kKeep = 8;
  using Key = std::pair<std::uint64_t, std::int64_t>;
  std::map<std::uint32_t, std::deque<Key>> positions_, statics_;
};

// ---- NMEA -> DDS -------------------------------------------------------------------------------

struct InboundOptions {
  MmsiFilter filter;
  /// UTC-second refinement bound, s (0: off).
  int utc_refine_max_s = 10;
  /// Republish each ship's StaticVoyageData this often (scenario ns) even without a change.
  std::int64_t static_republish_ns = 360'000'000'000;
};

/// What to publish on DDS.
struct InboundResult {
  std::optional<ais::PositionReport> position;
  std::optional<ais::StaticVoyageData> static_data;
  /// Why nothing was published: "filtered", or the validation error's message.
  std::string dropped;
};

class Inbound {
 public:
  explicit Inbound(InboundOptions options) : options_(std::move(options)) {}

  /// One decoded message. @param reference_ns its time before refinement: the tag block's
  /// receiver time, else the receive time; for a file replayed at recorded pace, the recorded
  /// tag-block time (the clock the UTC second agrees with), or, with no tag block, the re-timed
  /// instant and no refinement.
  /// @param shift_ns added after the UTC-second refinement: re-timed minus recorded time for
  /// a replayed file (offsets kept), 0 otherwise.
  /// @param refine false: no UTC-second refinement (a replayed file without recorded times).
  /// @param now_ns the clock now (periodic static republish).
  InboundResult handle(const nmea::AisMessage& msg, std::int64_t reference_ns, std::int64_t now_ns,
                       InputCounters& counters, std::int64_t shift_ns = 0, bool refine = true);
  /// Static data due again (republished every static_republish_ns), stamped now.
  std::vector<ais::StaticVoyageData> due_statics(std::int64_t now_ns);

  SelfEcho& echo() { return echo_; }
  const SelfEcho& echo() const { return echo_; }
  std::size_t ships() const { return next_seq_.size(); }

 private:
  struct Static {
    ais::StaticVoyageData merged;
    std::optional<ais::StaticVoyageData> published;  ///< last published (seq, time ignored)
    std::int64_t published_ns = 0;
    std::uint64_t next_seq = 0;
  };
  InboundOptions options_;
  std::map<std::uint32_t, std::uint64_t> next_seq_;  ///< PositionReport sequence per MMSI
  std::map<std::uint32_t, Static> statics_;
  SelfEcho echo_;
};

// ---- DDS -> NMEA -------------------------------------------------------------------------------

struct OutboundOptions {
  MmsiFilter filter;
  /// Least interval between two position messages of one MMSI, scenario ns (0: none).
  std::int64_t rate_limit_ns = 0;
  /// Static data of each ship again this often, scenario ns (and when it first comes / changes).
  std::int64_t static_interval_ns = 360'000'000'000;
  /// The own ship: its OwnShipState (and static data) go out as AIVDO.
  std::optional<std::uint32_t> own_mmsi;
  /// Tag block "\c:...\" with the source time before each message.
  bool tag_blocks = false;
  std::string talker = "AI";
};

class Outbound {
 public:
  /// @param echo the inbound side's record of what this gateway published (may be null).
  Outbound(OutboundOptions options, const SelfEcho* echo)
      : options_(std::move(options)), echo_(echo) {}

  /// Sentences for a PositionReport heard on DDS (none if it is skipped).
  std::vector<std::string> on_position(const ais::PositionReport& r, std::int64_t now_ns);
  std::vector<std::string> on_static(const ais::StaticVoyageData& d, std::int64_t now_ns);
  /// The own ship (ignored unless its MMSI is own_mmsi): AIVDO.
  std::vector<std::string> on_own_ship(const ais::OwnShipState& s, std::int64_t now_ns);
  /// Static data due again (every static_interval_ns per ship).
  std::vector<std::string> due(std::int64_t now_ns);

  const OutboundCounters& counters() const { return counters_; }
  /// The last encode / validation error (for the rate-limited log).
  const std::string& last_error() const { return last_error_; }

 private:
  std::vector<std::string> position_sentences(const ais::PositionReport& r, bool own,
                                              std::int64_t now_ns);
  std::vector<std::string> static_sentences(const ais::StaticVoyageData& d);
  nmea::EncodeOptions encode_options(bool own, std::int64_t time_ns);

  OutboundOptions options_;
  const SelfEcho* echo_;
  std::map<std::uint32_t, std::int64_t> last_position_ns_;
  struct Static {
    ais::StaticVoyageData data;
    std::int64_t sent_ns = 0;
  };
  std::map<std::uint32_t, Static> statics_;
  int sequential_id_ = 0;
  OutboundCounters counters_;
  std::string last_error_;
};

}  // namespace alongside::gateway
