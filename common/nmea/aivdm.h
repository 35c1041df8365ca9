#pragma once
// AIS over NMEA 0183 (issue 7, item 1): !--VDM / !--VDO sentences in and out.
//
//   sentence:  [\tag-block*hh\]!AIVDM,<count>,<number>,[<seq id>],[<channel>],<payload>,<fill>*hh
//   payload:   the message's bits, six per character ("armoring": value v in 0-39 -> v + 48,
//              40-63 -> v + 56), the last character padded with <fill> (0-5) zero bits
//   checksum:  XOR of every character between '!' (or '\' for a tag block) and '*', as two hex
//              digits (upper or lower case accepted, upper case written)
//
// Messages: 1, 2, 3 (class A position), 5 (class A static and voyage data, two sentences),
// 18 (class B position), 19 (class B extended position: position and static parts), 24 part
// A (name) and part B (ship type, call sign, dimensions). Any other type is counted as
// Reject::kUnsupportedType. Field layouts, scaling and 'not available' (n/a) values follow
// ITU-R M.1371 as gpsd's AIVDM guide documents them (/work/shared/spec/ais.md); n/a maps to
// and from the sentinels of common/ais/messages.h exactly (heading 511, SOG 102.3 kn, lon 181,
// lat 91, COG 360, ROT -731.386 deg/min <-> raw -128, ETA month/day 0, hour 24, minute 60),
// never to 0.
//
// ROT: ROT_AIS = round(4.733 sqrt(|ROT deg/min|)) with ROT's sign, magnitude capped at 127, so
// |ROT| >= (126.5 / 4.733)^2 = 714.3 deg/min is sent as +-127; +-127 decodes as
// +-kRotMaxDegPerMin = (127 / 4.733)^2 = 720.003 deg/min, the value the same formula gives.
// Every decoded value is a fixed point of quantize(). Text: six-bit characters up to the first
// '@', trailing spaces stripped. Contract, n/a table and reject reasons: docs/nmea.md.
//
// Units: the decoded structs are in AIS units (degrees, knots, deg/min) like the DDS types;
// SI happens later, in common/ais/position_fix.h. Times are ns since the Unix epoch (UTC).
//
// Every hot-path failure is a Reject value, never an exception: the gateway counts it per
// reason and goes on (style.md "Two kinds of check").

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/ais/messages.h"
#include "common/ais/result.h"

namespace alongside::nmea {

/// Why a line or a message was not turned into an AisMessage: one counter per reason.
enum class Reject : std::uint8_t {
  kNone = 0,
  kEmpty,               ///< blank line (not an error; counted, never logged)
  kTooLong,             ///< over kMaxLineLength characters
  kNoSentence,          ///< no '!' / '$' start, or nothing after the tag block
  kNotAis,              ///< a well-formed sentence that is not --VDM / --VDO (e.g. $GPGGA)
  kMissingChecksum,     ///< no "*hh" at the end
  kBadChecksum,         ///< "*hh" present but wrong, or not two hex digits
  kBadTagBlock,         ///< malformed tag block, or its checksum wrong
  kBadFieldCount,       ///< not the 7 comma-separated fields of VDM
  kBadFragmentCount,    ///< count not 1-9
  kBadFragmentNumber,   ///< number not 1..count
  kBadSequenceId,       ///< sequential id not empty or 0-9 (required when count > 1)
  kBadChannel,          ///< channel not empty, A, B, 1 or 2
  kInvalidCharacter,    ///< a payload character outside the armoring alphabet
  kBadFillBits,         ///< fill not 0-5, nonzero fill bits, or fill on a non-final part
  kFragmentOutOfOrder,  ///< a part that does not continue the message in assembly (also
                        ///< counted for a partial message a new part 1 replaces)
  kFragmentTimeout,     ///< a partial message whose next part did not come in time, or
                        ///< the oldest one pushed out beyond Options::max_pending
  kPayloadTooLong,      ///< assembled payload over kMaxPayloadBits
  kUnsupportedType,     ///< a message type other than 1, 2, 3, 5, 18, 19, 24
  kBadLength,           ///< too few bits for its type (or, for 24, a part other than A/B)
  kBadFieldValue,       ///< a field outside its range and not its n/a value (MMSI 0,
                        ///< latitude 95, heading 400, SOG 1023 is fine, ...)
  kCount,
};
inline constexpr std::size_t kRejectCount = static_cast<std::size_t>(Reject::kCount);

/// "bad_checksum", "fragment_timeout", ...: the reason's name in logs and counters.
std::string_view reject_name(Reject reason);

inline constexpr std::size_t kMaxLineLength = 512;    ///< tag block + sentence
inline constexpr std::size_t kMaxPayloadBits = 1008;  ///< 5 slots

/// An NMEA 4.10 tag block ("\s:rcvr1,c:1700000000*5A\"): only the parts Alongside uses.
struct TagBlock {
  /// c: receiver time, UNIX seconds (10 digits) or milliseconds (13 digits), as ns.
  std::optional<std::int64_t> receiver_time_ns;
  std::string source;  ///< s: source / station id, empty if absent
};

/// One parsed sentence, its views pointing into the line given to parse_sentence().
struct Sentence {
  std::string_view talker;  ///< "AI", "BS", "AB", ...
  bool own_ship = false;    ///< VDO (own ship) rather than VDM
  int fragment_count = 1;   ///< 1-9
  int fragment_number = 1;  ///< 1..fragment_count
  int sequential_id = -1;   ///< 0-9, -1 empty
  char channel = 0;         ///< 'A', 'B', '1', '2', or 0 empty
  std::string_view payload;
  int fill_bits = 0;  ///< 0-5
  TagBlock tag;
};

/// Parses one line (a trailing CR / LF is ignored): checksum, tag block, fields, payload
/// alphabet and fill bits. Reject::kNone and `out` filled, or the first reason it failed.
Reject parse_sentence(std::string_view line, Sentence& out);

/// One decoded AIS message.
struct AisMessage {
  std::uint8_t type = 0;    ///< 1, 2, 3, 5, 18, 19, 24
  std::uint8_t repeat = 0;  ///< repeat indicator 0-3
  std::uint32_t mmsi = 0;
  bool own_ship = false;  ///< came as VDO
  char channel = 0;
  std::string talker;  ///< of the (first) sentence
  /// Types 1, 2, 3, 18, 19. sequence_number 0; source_time_ns = the tag block's receiver time
  /// when there is one, else 0 (the gateway stamps it).
  std::optional<ais::PositionReport> position;
  /// Types 5, 19, 24: only the fields the message carries are meaningful, see `static_part`.
  std::optional<ais::StaticVoyageData> static_data;
  /// Which fields of static_data the message carries.
  enum class StaticPart : std::uint8_t {
    kNone,
    kFull,       ///< type 5: every field
    kExtendedB,  ///< type 19: name, ship type, dimensions, EPFD
    kPartA,      ///< type 24 A: name
    kPartB,      ///< type 24 B: ship type, call sign, dimensions (and EPFD)
  } static_part = StaticPart::kNone;
  std::optional<std::int64_t> receiver_time_ns;  ///< tag block c:, of the first part
  /// Type 24 B from an auxiliary craft (MMSI 98MIDXXXX): the mothership's MMSI, sent in
  /// place of the dimensions (which then stay 0, n/a). 0 otherwise.
  std::uint32_t mothership_mmsi = 0;
};

/// Copies the fields `msg` carries (per msg.static_part) into `into`, leaving the others: the
/// gateway keeps one StaticVoyageData per MMSI and merges 24 A, 24 B and 19 into it.
void merge_static(const AisMessage& msg, ais::StaticVoyageData& into);

/// Decodes an assembled payload (armored characters, fill bits) into `out`. Stateless.
Reject decode_payload(std::string_view payload, int fill_bits, AisMessage& out);

/// Stateful decoder: parses lines, assembles multi-part messages by (sequential id, channel,
/// talker) with a timeout, decodes, and counts every outcome per reason.
class Decoder {
 public:
  struct Options {
    /// A partial message whose next part has not come within this is dropped and counted
    /// (kFragmentTimeout). Measured on the `now_ns` the caller passes to feed().
    std::int64_t fragment_timeout_ns = 2'000'000'000;
    /// At most this many partial messages in assembly; the oldest is dropped (timeout) beyond.
    std::size_t max_pending = 64;
  };
  struct Outcome {
    Reject reject = Reject::kNone;  ///< kNone: `message` holds a message, or a part is pending
    std::optional<AisMessage> message;
  };

  Decoder();
  explicit Decoder(Options options);

  /// Feeds one line received at `now_ns` (any monotonic clock, for timeouts only).
  Outcome feed(std::string_view line, std::int64_t now_ns);
  /// Drops (and counts) partial messages older than the timeout; feed() calls it too.
  void expire(std::int64_t now_ns);

  /// Per reason: rejected lines, plus partial messages dropped (timeout, overflow, replaced).
  const std::array<std::uint64_t, kRejectCount>& rejects() const { return rejects_; }
  std::uint64_t lines() const { return lines_; }
  std::uint64_t messages() const { return messages_; }  ///< decoded AisMessages
  std::size_t pending() const { return pending_.size(); }

 private:
  /// One partial message: the parts so far, concatenated (at most kMaxPayloadBits).
  struct Pending {
    int sequential_id = -1;
    char channel = 0;
    std::array<char, 2> talker{};
    bool own_ship = false;
    int fragment_count = 0;
    int next_fragment = 0;
    std::int64_t last_part_ns = 0;
    std::optional<std::int64_t> receiver_time_ns;
    std::size_t length = 0;
    std::array<char, kMaxPayloadBits / 6 + 1> payload{};
  };
  void count(Reject reason) { ++rejects_[static_cast<std::size_t>(reason)]; }
  Outcome reject(Reject reason) {
    count(reason);
    return Outcome{reason, std::nullopt};
  }
  Outcome finish(std::string_view payload, int fill_bits, const Sentence& first,
                 std::optional<std::int64_t> receiver_time_ns);

  Options options_;
  std::vector<Pending> pending_;  // oldest first; capacity reserved at construction
  std::array<std::uint64_t, kRejectCount> rejects_{};
  std::uint64_t lines_ = 0;
  std::uint64_t messages_ = 0;
};

/// How to write sentences.
struct EncodeOptions {
  std::string talker = "AI";
  bool own_ship = false;  ///< VDO instead of VDM
  char channel = 'A';     ///< 'A', 'B', or 0 for an empty field
  int sequential_id = 0;  ///< 0-9, used on multi-sentence messages
  std::uint8_t repeat = 0;
  /// Class A position message type: 1, 2 or 3. Class B reports are always type 18.
  std::uint8_t class_a_type = 1;
  /// Present: a tag block "\c:<unix s>*hh\" before the first sentence.
  std::optional<std::int64_t> tag_time_ns;
};

/// Encodes a position report: type 1/2/3 for class A, 18 for class B, one sentence (no CR LF).
/// Values are rounded to AIS resolution; a value outside its range (and not its n/a) is a
/// FieldError (run ais::validate first to get the same error as the rest of Alongside).
ais::Result<std::vector<std::string>> encode_position(const ais::PositionReport& report,
                                                      const EncodeOptions& options = {});
/// Encodes static data: type 5 (two sentences) for class A, 24 A and 24 B (one sentence
/// each) for class B.
ais::Result<std::vector<std::string>> encode_static(const ais::StaticVoyageData& data,
                                                    const EncodeOptions& options = {});

/// What a report says after a trip through AIS: every field rounded to its AIS resolution
/// (lon/lat 1/10000 min, SOG 0.1 kn, COG 0.1 deg, heading 1 deg, ROT through
/// 4.733 sqrt(|ROT|)), n/a kept n/a; mmsi, class, sequence_number and source_time_ns kept.
/// Precondition: ais::validate(report) passed (an invalid field is clamped to its range).
ais::PositionReport quantize(const ais::PositionReport& report);

/// What static data says after a trip through type 5: strings cut at the first '@' and
/// stripped of trailing spaces, draught rounded to 0.1 m; everything else kept. (Types 19
/// and 24 carry fewer fields: see AisMessage::StaticPart and merge_static.)
ais::StaticVoyageData quantize(const ais::StaticVoyageData& data);

/// Encodes type 19 (class B extended position report: position and static parts), one
/// 312-bit message in two sentences. Position fields as encode_position (class B: no
/// navigation status, ROT or manoeuvre); from `data`: name, ship type, dimensions, EPFD.
/// `data.mmsi` must equal `report.mmsi`.
ais::Result<std::vector<std::string>> encode_extended_class_b(const ais::PositionReport& report,
                                                              const ais::StaticVoyageData& data,
                                                              const EncodeOptions& options = {});

}  // namespace alongside::nmea
