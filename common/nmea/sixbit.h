#pragma once
// Internal to alongside_nmea: the bit-level pieces of AIVDM (ITU-R M.1371 annex 8, IEC
// 61162-1 / NMEA 0183 "encapsulation"), shared by the decoder, the encoder and quantize().
//
//   armoring:   six-bit value v in 0-39 -> ASCII v + 48 ('0'-'W'), 40-63 -> v + 56 ('`'-'w')
//   text:       six-bit value c in 0-31 -> ASCII c + 64 ('@'-'_'), 32-63 -> c ('  '-'?');
//               '@' (0) is "no character" (padding)
//   bit order:  message bits big-endian, most significant bit of each field first
//   checksum:   XOR of the characters between the start delimiter and '*'
//   ROT:        ROT_AIS = round(4.733 sqrt(|ROT deg/min|)) with ROT's sign; |ROT_AIS| <= 127;
//               back: ROT = sign (ROT_AIS / 4.733)^2; -128 = n/a
//   lon / lat:  raw = round(deg * 600000) (1/10000 min), n/a 181 / 91 deg

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "common/ais/messages.h"

namespace alongside::nmea::detail {

// ---- Armoring ------------------------------------------------------------------------------

/// ASCII -> six-bit value, or -1 for a character outside the armoring alphabet.
struct ArmorTable {
  std::array<std::int8_t, 256> value{};
  constexpr ArmorTable() {
    for (auto& v : value) v = -1;
    for (int c = '0'; c <= 'W'; ++c)
      value[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 48);
    for (int c = '`'; c <= 'w'; ++c)
      value[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 56);
  }
};
inline constexpr ArmorTable kArmor{};

inline int unarmor(char c) { return kArmor.value[static_cast<unsigned char>(c)]; }
inline char armor(unsigned v) { return static_cast<char>(v < 40 ? v + 48 : v + 56); }

/// Six-bit text code -> ASCII (0x20-0x5F).
inline char sixbit_to_ascii(unsigned code) {
  return static_cast<char>(code < 32 ? code + 64 : code);
}
/// ASCII 0x20-0x5F -> six-bit text code. Precondition: in that range (validate checked it).
inline unsigned ascii_to_sixbit(char c) {
  const auto code = static_cast<unsigned char>(c);
  return code >= 64 ? code - 64U : code;
}

inline int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

inline std::uint8_t xor_checksum(std::string_view text) {
  unsigned sum = 0;
  for (const char c : text) sum ^= static_cast<unsigned char>(c);
  return static_cast<std::uint8_t>(sum);
}

// ---- Bits ----------------------------------------------------------------------------------

inline constexpr std::size_t kMaxBits = 1008 + 6;  // kMaxPayloadBits, plus a padded character
inline constexpr std::size_t kBufferBytes = kMaxBits / 8 + 16;  // + room for 8-byte reads

/// A message's bits, read by field. Bits past the end read as 0 (so a 420-bit type 5 reads
/// its missing DTE and spare as 0, like gpsd).
class BitReader {
 public:
  /// Unarmors `payload`; false on a character outside the alphabet or a payload longer than
  /// the buffer (callers check the length first).
  bool load(std::string_view payload) {
    if (payload.size() * 6 > kMaxBits) return false;
    std::size_t out = 0;
    std::uint32_t acc = 0;
    int held = 0;
    bool ok = true;
    for (const char c : payload) {
      const int v = unarmor(c);
      ok &= v >= 0;
      acc = (acc << 6) | static_cast<std::uint32_t>(v & 0x3F);
      held += 6;
      if (held >= 8) {
        held -= 8;
        bytes_[out++] = static_cast<std::uint8_t>(acc >> held);
      }
    }
    if (held > 0) bytes_[out++] = static_cast<std::uint8_t>(acc << (8 - held));
    // Zero the tail so reads past the end (and 8-byte windows) see 0.
    for (std::size_t i = out; i < out + 9 && i < kBufferBytes; ++i) bytes_[i] = 0;
    used_bytes_ = out;
    return ok;
  }

  /// Unsigned field of `width` (1-32) bits at bit `pos` (0 = first bit of the message).
  std::uint32_t u(std::size_t pos, unsigned width) const {
    const std::size_t byte = pos / 8;
    if (byte >= used_bytes_) return 0;
    std::uint64_t window = 0;
    for (std::size_t i = 0; i < 8; ++i) window = (window << 8) | bytes_[byte + i];
    const unsigned shift = 64U - static_cast<unsigned>(pos % 8) - width;
    return static_cast<std::uint32_t>((window >> shift) & ((std::uint64_t{1} << width) - 1));
  }
  /// Two's complement signed field.
  std::int32_t s(std::size_t pos, unsigned width) const {
    const std::uint32_t raw = u(pos, width);
    const std::uint32_t sign = std::uint32_t{1} << (width - 1);
    return static_cast<std::int32_t>(raw ^ sign) - static_cast<std::int32_t>(sign);
  }
  /// `chars` six-bit characters at `pos`: up to the first '@', trailing spaces stripped.
  void text(std::size_t pos, unsigned chars, std::string& out) const {
    char buf[32];
    unsigned n = 0;
    for (; n < chars && n < sizeof buf; ++n) {
      const unsigned code = u(pos + 6 * n, 6);
      if (code == 0) break;  // '@': no character
      buf[n] = sixbit_to_ascii(code);
    }
    while (n > 0 && buf[n - 1] == ' ') --n;
    out.assign(buf, n);
  }

 private:
  std::array<std::uint8_t, kBufferBytes> bytes_;
  std::size_t used_bytes_ = 0;
};

/// Builds a message bit by bit, then armors it.
class BitWriter {
 public:
  void put(std::uint64_t value, unsigned width) {
    for (unsigned i = width; i-- > 0;) {
      const unsigned bit = static_cast<unsigned>((value >> i) & 1U);
      if (bit) bytes_[bits_ / 8] |= static_cast<std::uint8_t>(0x80U >> (bits_ % 8));
      ++bits_;
    }
  }
  void put_signed(std::int64_t value, unsigned width) {
    put(static_cast<std::uint64_t>(value) & ((std::uint64_t{1} << width) - 1), width);
  }
  /// `text` (ASCII 0x20-0x5F, <= chars long) padded with '@' to `chars` characters.
  void put_text(std::string_view text, unsigned chars) {
    for (unsigned i = 0; i < chars; ++i) put(i < text.size() ? ascii_to_sixbit(text[i]) : 0U, 6);
  }
  std::size_t bits() const { return bits_; }

  /// The armored payload and its fill bits (0-5).
  std::string armored(int& fill_bits) const {
    const std::size_t chars = (bits_ + 5) / 6;
    fill_bits = static_cast<int>(chars * 6 - bits_);
    std::string out(chars, '0');
    for (std::size_t i = 0; i < chars; ++i) {
      unsigned v = 0;
      for (std::size_t b = 0; b < 6; ++b) {
        const std::size_t pos = i * 6 + b;
        v = (v << 1) | ((bytes_[pos / 8] >> (7 - pos % 8)) & 1U);
      }
      out[i] = armor(v);
    }
    return out;
  }

 private:
  std::array<std::uint8_t, kBufferBytes> bytes_{};
  std::size_t bits_ = 0;
};

// ---- Field scaling, shared by decode, encode and quantize ----------------------------------

inline constexpr double kRotScale = 4.733;
inline constexpr std::int32_t kRotRawNotAvailable = -128;
inline constexpr std::int32_t kLonRawNotAvailable = 181 * 600000;  // 0x6791AC0
inline constexpr std::int32_t kLatRawNotAvailable = 91 * 600000;   // 0x3412140
inline constexpr std::int32_t kLonRawMax = 180 * 600000;
inline constexpr std::int32_t kLatRawMax = 90 * 600000;
inline constexpr std::uint32_t kSogRawNotAvailable = 1023;
inline constexpr std::uint32_t kCogRawNotAvailable = 3600;
inline constexpr std::uint32_t kHeadingRawNotAvailable = 511;

/// ROT deg/min -> ROT_AIS: round(4.733 sqrt|rot|) with the sign, magnitude capped at 127
/// (|rot| >= (126.5 / 4.733)^2 = 714.3 deg/min sends 127, "turning faster than ..."). n/a and
/// NaN -> -128.
inline std::int32_t rot_to_raw(double rot_deg_per_min) {
  if (!std::isfinite(rot_deg_per_min) ||
      std::abs(rot_deg_per_min - ais::kRotNotAvailableDegPerMin) <= ais::kRotSentinelTolDegPerMin) {
    return kRotRawNotAvailable;
  }
  double mag = std::round(kRotScale * std::sqrt(std::abs(rot_deg_per_min)));
  if (mag > 127.0) mag = 127.0;
  const auto raw = static_cast<std::int32_t>(mag);
  return rot_deg_per_min < 0.0 ? -raw : raw;
}
/// ROT_AIS -> deg/min: sign (raw / 4.733)^2; -128 -> the n/a sentinel; +-127 ->
/// +-kRotMaxDegPerMin (the formula gives exactly that).
inline double rot_from_raw(std::int32_t raw) {
  if (raw == kRotRawNotAvailable) return ais::kRotNotAvailableDegPerMin;
  const double mag = (static_cast<double>(raw < 0 ? -raw : raw) / kRotScale);
  const double rot = mag * mag;
  return raw < 0 ? -rot : rot;
}

/// Degrees -> 1/10000 min, clamped to +-max_raw; n/a (or NaN) -> na_raw.
inline std::int32_t angle_to_raw(double deg, double na_deg, std::int32_t max_raw,
                                 std::int32_t na_raw) {
  if (!std::isfinite(deg) || std::abs(deg - na_deg) <= ais::kSentinelTol) return na_raw;
  double raw = std::round(deg * 600000.0);
  if (raw > max_raw) raw = max_raw;
  if (raw < -max_raw) raw = -max_raw;
  return static_cast<std::int32_t>(raw);
}
inline double angle_from_raw(std::int32_t raw, std::int32_t na_raw, double na_deg) {
  return raw == na_raw ? na_deg : static_cast<double>(raw) / 600000.0;
}

inline std::uint32_t sog_to_raw(double sog_kn) {
  if (!std::isfinite(sog_kn) || std::abs(sog_kn - ais::kSogNotAvailableKn) <= ais::kSentinelTol) {
    return kSogRawNotAvailable;
  }
  double raw = std::round(sog_kn * 10.0);
  if (raw > 1022.0) raw = 1022.0;
  if (raw < 0.0) raw = 0.0;
  return static_cast<std::uint32_t>(raw);
}
inline double sog_from_raw(std::uint32_t raw) {
  return raw == kSogRawNotAvailable ? ais::kSogNotAvailableKn : static_cast<double>(raw) / 10.0;
}

/// COG 0.1 deg; 359.96 rounds to 3600, which is n/a, so it wraps to 0.
inline std::uint32_t cog_to_raw(double cog_deg) {
  if (!std::isfinite(cog_deg) || (cog_deg >= ais::kCogNotAvailableDeg &&
                                  cog_deg <= ais::kCogNotAvailableDeg + ais::kSentinelTol)) {
    return kCogRawNotAvailable;
  }
  double raw = std::round(cog_deg * 10.0);
  if (raw >= 3600.0 || raw < 0.0) raw = 0.0;
  return static_cast<std::uint32_t>(raw);
}
inline double cog_from_raw(std::uint32_t raw) {
  return raw == kCogRawNotAvailable ? ais::kCogNotAvailableDeg : static_cast<double>(raw) / 10.0;
}

/// Heading 1 deg; 359.6 rounds to 360 and wraps to 0.
inline std::uint32_t heading_to_raw(double heading_deg) {
  if (!std::isfinite(heading_deg) ||
      std::abs(heading_deg - ais::kHeadingNotAvailableDeg) <= ais::kSentinelTol) {
    return kHeadingRawNotAvailable;
  }
  double raw = std::round(heading_deg);
  if (raw >= 360.0 || raw < 0.0) raw = 0.0;
  return static_cast<std::uint32_t>(raw);
}
inline double heading_from_raw(std::uint32_t raw) {
  return raw == kHeadingRawNotAvailable ? ais::kHeadingNotAvailableDeg : static_cast<double>(raw);
}

/// Draught 0.1 m, 8 bits: [0, 25.5] m.
inline std::uint32_t draught_to_raw(double draught_m) {
  if (!std::isfinite(draught_m)) return 0;
  double raw = std::round(draught_m * 10.0);
  if (raw > 255.0) raw = 255.0;
  if (raw < 0.0) raw = 0.0;
  return static_cast<std::uint32_t>(raw);
}
inline double draught_from_raw(std::uint32_t raw) { return static_cast<double>(raw) / 10.0; }

/// An auxiliary craft's MMSI (98MIDXXXX): its type 24 B carries the mothership's MMSI in
/// place of the dimensions.
inline bool is_auxiliary_mmsi(std::uint32_t mmsi) { return mmsi / 10'000'000U == 98U; }

}  // namespace alongside::nmea::detail
