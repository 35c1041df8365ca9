// parse_sentence() and Decoder: NMEA 0183 / IEC 61162-1 encapsulation sentences (!--VDM,
// !--VDO) with an optional NMEA 4.10 tag block, and multi-sentence assembly.
//
//   [\<key>:<value>[,<key>:<value>...]*hh\]!ccVDM,<count>,<number>,<seq id>,<channel>,
//                                           <payload>,<fill bits>*hh
//
// The hot path (one single-part sentence) allocates nothing: the Sentence's views point into
// the line and the payload is unarmored into a stack buffer (sixbit.h).

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string_view>

#include "common/nmea/aivdm.h"
#include "common/nmea/sixbit.h"

namespace alongside::nmea {
namespace {

using std::string_view;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/// "*hh" at the end of `text` checked against the XOR of everything before the '*'.
/// Returns the text before '*' through `body`.
Reject check_checksum(string_view text, string_view& body, Reject missing, Reject bad) {
  const std::size_t star = text.rfind('*');
  if (star == string_view::npos) return missing;
  if (star + 3 != text.size()) return bad;
  const int hi = detail::hex_value(text[star + 1]);
  const int lo = detail::hex_value(text[star + 2]);
  if (hi < 0 || lo < 0) return bad;
  body = text.substr(0, star);
  if (detail::xor_checksum(body) != static_cast<std::uint8_t>(hi * 16 + lo)) return bad;
  return Reject::kNone;
}

/// c: receiver time: 1-10 digits are UNIX seconds, 11-13 digits milliseconds (NMEA 4.10
/// writes 10 / 13); an optional ".fraction" on seconds is kept to the ns. A time past the
/// int64 ns range (year 2262) is refused.
bool parse_receiver_time(string_view v, std::int64_t& out_ns) {
  const std::size_t dot = v.find('.');
  const string_view whole = v.substr(0, dot);
  if (whole.empty() || whole.size() > 13) return false;
  std::int64_t n = 0;
  for (const char c : whole) {
    if (c < '0' || c > '9') return false;
    n = n * 10 + (c - '0');
  }
  // Past 2262-04-11 the time in ns no longer fits an int64: refused, never wrapped.
  constexpr std::int64_t kMaxSeconds = std::numeric_limits<std::int64_t>::max() / 1'000'000'000 - 1;
  constexpr std::int64_t kMaxMilliseconds = kMaxSeconds * 1'000;
  if (dot == string_view::npos) {
    if (whole.size() <= 10) {
      if (n > kMaxSeconds) return false;
      out_ns = n * 1'000'000'000;
    } else {
      if (n > kMaxMilliseconds) return false;
      out_ns = n * 1'000'000;
    }
    return true;
  }
  if (whole.size() > 10 || n > kMaxSeconds) return false;
  const string_view frac = v.substr(dot + 1);
  if (frac.empty() || frac.size() > 9) return false;
  std::int64_t f = 0;
  for (std::size_t i = 0; i < 9; ++i) {
    char c = i < frac.size() ? frac[i] : '0';
    if (c < '0' || c > '9') return false;
    f = f * 10 + (c - '0');
  }
  out_ns = n * 1'000'000'000 + f;
  return true;
}

/// The tag block's content between the backslashes: "<key>:<value>,...*hh".
Reject parse_tag_block(string_view content, TagBlock& tag) {
  string_view body;
  if (check_checksum(content, body, Reject::kBadTagBlock, Reject::kBadTagBlock) != Reject::kNone) {
    return Reject::kBadTagBlock;
  }
  while (!body.empty()) {
    const std::size_t comma = body.find(',');
    const string_view field = body.substr(0, comma);
    body = comma == string_view::npos ? string_view{} : body.substr(comma + 1);
    const std::size_t colon = field.find(':');
    if (colon == string_view::npos || colon == 0) return Reject::kBadTagBlock;
    const string_view key = field.substr(0, colon);
    const string_view value = field.substr(colon + 1);
    if (key == "c") {
      std::int64_t ns = 0;
      if (!parse_receiver_time(value, ns)) return Reject::kBadTagBlock;
      tag.receiver_time_ns = ns;
    } else if (key == "s") {
      tag.source.assign(value.data(), value.size());
    }
    // d: destination, g: group, n: line count, r: relative time, t: text, i: info: ignored.
  }
  return Reject::kNone;
}

}  // namespace

Reject parse_sentence(string_view line, Sentence& out) {
  out = Sentence{};
  while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
  while (!line.empty() && is_space(line.front())) line.remove_prefix(1);
  if (line.empty()) return Reject::kEmpty;
  if (line.size() > kMaxLineLength) return Reject::kTooLong;

  if (line.front() == '\\') {
    const std::size_t end = line.find('\\', 1);
    if (end == string_view::npos) return Reject::kBadTagBlock;
    if (const Reject r = parse_tag_block(line.substr(1, end - 1), out.tag); r != Reject::kNone) {
      return r;
    }
    line.remove_prefix(end + 1);
    if (line.empty()) return Reject::kNoSentence;
  }
  if (line.front() != '!' && line.front() != '$') return Reject::kNoSentence;

  string_view body;
  if (const Reject r =
          check_checksum(line.substr(1), body, Reject::kMissingChecksum, Reject::kBadChecksum);
      r != Reject::kNone) {
    return r;
  }

  // Address field: 2-character talker + VDM / VDO.
  const std::size_t comma = body.find(',');
  const string_view address = body.substr(0, comma);
  if (address.size() != 5 || address[2] != 'V' || address[3] != 'D' ||
      (address[4] != 'M' && address[4] != 'O')) {
    return Reject::kNotAis;
  }
  out.talker = address.substr(0, 2);
  out.own_ship = address[4] == 'O';

  // Exactly six more fields.
  string_view fields[6];
  string_view rest = comma == string_view::npos ? string_view{} : body.substr(comma + 1);
  if (comma == string_view::npos) return Reject::kBadFieldCount;
  for (int i = 0; i < 6; ++i) {
    const std::size_t c = rest.find(',');
    if (i < 5) {
      if (c == string_view::npos) return Reject::kBadFieldCount;
      fields[i] = rest.substr(0, c);
      rest = rest.substr(c + 1);
    } else {
      if (c != string_view::npos) return Reject::kBadFieldCount;
      fields[i] = rest;
    }
  }

  const string_view count = fields[0];
  if (count.size() != 1 || count[0] < '1' || count[0] > '9') return Reject::kBadFragmentCount;
  out.fragment_count = count[0] - '0';
  const string_view number = fields[1];
  if (number.size() != 1 || number[0] < '1' || number[0] - '0' > out.fragment_count) {
    return Reject::kBadFragmentNumber;
  }
  out.fragment_number = number[0] - '0';
  const string_view seq = fields[2];
  if (seq.empty()) {
    if (out.fragment_count > 1) return Reject::kBadSequenceId;
  } else {
    if (seq.size() != 1 || seq[0] < '0' || seq[0] > '9') return Reject::kBadSequenceId;
    out.sequential_id = seq[0] - '0';
  }
  const string_view channel = fields[3];
  if (!channel.empty()) {
    const char c = channel[0];
    if (channel.size() != 1 || (c != 'A' && c != 'B' && c != '1' && c != '2')) {
      return Reject::kBadChannel;
    }
    out.channel = c;
  }
  out.payload = fields[4];
  for (const char c : out.payload) {
    if (detail::unarmor(c) < 0) return Reject::kInvalidCharacter;
  }
  const string_view fill = fields[5];
  if (fill.size() != 1 || fill[0] < '0' || fill[0] > '5') return Reject::kBadFillBits;
  out.fill_bits = fill[0] - '0';
  if (out.fill_bits > 0) {
    if (out.fragment_number != out.fragment_count || out.payload.empty()) {
      return Reject::kBadFillBits;
    }
    if ((detail::unarmor(out.payload.back()) & ((1 << out.fill_bits) - 1)) != 0) {
      return Reject::kBadFillBits;
    }
  }
  return Reject::kNone;
}

Decoder::Decoder() : Decoder(Options{}) {}

Decoder::Decoder(Options options) : options_(options) {
  if (options_.max_pending == 0) options_.max_pending = 1;
  pending_.reserve(options_.max_pending + 1);
}

void Decoder::expire(std::int64_t now_ns) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    if (now_ns - pending_[i].last_part_ns > options_.fragment_timeout_ns) {
      count(Reject::kFragmentTimeout);
    } else {
      if (kept != i) pending_[kept] = pending_[i];
      ++kept;
    }
  }
  pending_.resize(kept);
}

Decoder::Outcome Decoder::finish(string_view payload, int fill_bits, const Sentence& first,
                                 std::optional<std::int64_t> receiver_time_ns) {
  Outcome outcome;
  AisMessage& m = outcome.message.emplace();
  const Reject r = decode_payload(payload, fill_bits, m);
  if (r != Reject::kNone) return reject(r);
  m.own_ship = first.own_ship;
  m.channel = first.channel;
  m.talker.assign(first.talker.data(), first.talker.size());
  m.receiver_time_ns = receiver_time_ns;
  const std::int64_t t = receiver_time_ns.value_or(0);
  if (m.position) m.position->source_time_ns = t;
  if (m.static_data) m.static_data->source_time_ns = t;
  ++messages_;
  return outcome;
}

Decoder::Outcome Decoder::feed(string_view line, std::int64_t now_ns) {
  ++lines_;
  if (!pending_.empty()) expire(now_ns);
  Sentence s;
  if (const Reject r = parse_sentence(line, s); r != Reject::kNone) return reject(r);
  if (s.fragment_count == 1) return finish(s.payload, s.fill_bits, s, s.tag.receiver_time_ns);

  const auto same_key = [&](const Pending& p) {
    return p.sequential_id == s.sequential_id && p.channel == s.channel &&
           p.talker[0] == s.talker[0] && p.talker[1] == s.talker[1];
  };
  std::size_t found = pending_.size();
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    if (same_key(pending_[i])) {
      found = i;
      break;
    }
  }
  const auto drop = [&](std::size_t i) {
    pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
  };

  if (s.fragment_number == 1) {
    if (found < pending_.size()) {
      // A new message under the same key: the old one lost its remaining parts.
      count(Reject::kFragmentOutOfOrder);
      drop(found);
    }
    if (s.payload.size() > kMaxPayloadBits / 6 + 1) return reject(Reject::kPayloadTooLong);
    if (pending_.size() >= options_.max_pending) {
      count(Reject::kFragmentTimeout);  // the oldest, pushed out
      drop(0);
    }
    Pending& p = pending_.emplace_back();
    p.sequential_id = s.sequential_id;
    p.channel = s.channel;
    p.talker = {s.talker[0], s.talker[1]};
    p.own_ship = s.own_ship;
    p.fragment_count = s.fragment_count;
    p.next_fragment = 2;
    p.last_part_ns = now_ns;
    p.receiver_time_ns = s.tag.receiver_time_ns;
    p.length = s.payload.size();
    s.payload.copy(p.payload.data(), s.payload.size());
    return Outcome{};
  }

  if (found == pending_.size()) return reject(Reject::kFragmentOutOfOrder);
  Pending& p = pending_[found];
  if (p.fragment_count != s.fragment_count || p.next_fragment != s.fragment_number ||
      p.own_ship != s.own_ship) {
    drop(found);
    return reject(Reject::kFragmentOutOfOrder);
  }
  if (p.length + s.payload.size() > p.payload.size() ||
      (p.length + s.payload.size()) * 6 - static_cast<std::size_t>(s.fill_bits) > kMaxPayloadBits) {
    drop(found);
    return reject(Reject::kPayloadTooLong);
  }
  s.payload.copy(p.payload.data() + p.length, s.payload.size());
  p.length += s.payload.size();
  p.last_part_ns = now_ns;
  ++p.next_fragment;
  if (s.fragment_number < s.fragment_count) return Outcome{};

  // Complete: decode from a copy on the stack, so the slot can go first.
  std::array<char, kMaxPayloadBits / 6 + 1> payload;
  const std::size_t length = p.length;
  std::copy(p.payload.begin(), p.payload.begin() + static_cast<std::ptrdiff_t>(length),
            payload.begin());
  const std::optional<std::int64_t> receiver_time = p.receiver_time_ns;
  Sentence first = s;
  first.own_ship = p.own_ship;
  drop(found);
  return finish(string_view(payload.data(), length), s.fill_bits, first, receiver_time);
}

}  // namespace alongside::nmea
