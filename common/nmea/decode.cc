// decode_payload() and merge_static(): AIS message bits -> AisMessage (ITU-R M.1371-5 annex 8,
// as gpsd's AIVDM guide documents it; /work/shared/spec/ais.md). Bit offsets (first bit 0):
//
//   all     0 type (6), 6 repeat (2), 8 MMSI (30)
//   1/2/3   38 status (4), 42 ROT (8 signed), 50 SOG (10), 60 accuracy (1), 61 lon (28 s),
//           89 lat (27 s), 116 COG (12), 128 heading (9), 137 second (6), 143 manoeuvre (2),
//           145 spare (3), 148 RAIM (1), 149 radio (19)                          = 168 bits
//   5       38 AIS version (2), 40 IMO (30), 70 call sign (7 ch), 112 name (20 ch), 232 ship
//           type (8), 240 bow (9), 249 stern (9), 258 port (6), 264 starboard (6), 270 EPFD
//           (4), 274 month (4), 278 day (5), 283 hour (5), 288 minute (6), 294 draught (8),
//           302 destination (20 ch), 422 DTE (1), 423 spare (1)                  = 424 bits
//           (420 and 422 are seen in the wild: the missing bits read as 0)
//   18      38 reserved (8), 46 SOG, 56 accuracy, 57 lon (28 s), 85 lat (27 s), 112 COG,
//           124 heading, 133 second, 139 reserved (2), 141 CS, 142 display, 143 DSC,
//           144 band, 145 msg 22, 146 assigned, 147 RAIM, 148 radio (20)         = 168 bits
//   19      38..138 as 18, 139 reserved (4), 143 name (20 ch), 263 ship type, 271 bow, 280
//           stern, 289 port, 295 starboard, 301 EPFD, 305 RAIM, 306 DTE, 307 assigned,
//           308 spare (4)                                                         = 312 bits
//   24      38 part (2): A (0): 40 name (20 ch)                                   = 160 bits
//           B (1): 40 ship type, 48 vendor (3 ch), 66 model (4), 70 serial (20), 90 call
//           sign (7 ch), 132 bow / stern / port / starboard (30) or, for an auxiliary craft
//           (MMSI 98MIDXXXX), the mothership's MMSI (30), 162 EPFD (4, M.1371-5),
//           166 spare (2)                                                         = 168 bits
// Longer messages are accepted (extra bits ignored), as gpsd does; shorter ones are
// Reject::kBadLength.

#include <string_view>

#include "common/ais/validate.h"
#include "common/nmea/aivdm.h"
#include "common/nmea/sixbit.h"

namespace alongside::nmea {
namespace {

using detail::BitReader;

/// Longitude / latitude raw in range or n/a.
bool position_raw_ok(std::int32_t lon, std::int32_t lat) {
  const bool lon_ok = (lon >= -detail::kLonRawMax && lon <= detail::kLonRawMax) ||
                      lon == detail::kLonRawNotAvailable;
  const bool lat_ok = (lat >= -detail::kLatRawMax && lat <= detail::kLatRawMax) ||
                      lat == detail::kLatRawNotAvailable;
  return lon_ok && lat_ok;
}

bool cog_heading_raw_ok(std::uint32_t cog, std::uint32_t heading) {
  return cog <= detail::kCogRawNotAvailable &&
         (heading < 360 || heading == detail::kHeadingRawNotAvailable);
}

/// SOG .. second of types 18 and 19 (bits 46-138).
Reject class_b_kinematics(const BitReader& b, ais::PositionReport& p) {
  const std::int32_t lon = b.s(57, 28);
  const std::int32_t lat = b.s(85, 27);
  const std::uint32_t cog = b.u(112, 12);
  const std::uint32_t heading = b.u(124, 9);
  if (!position_raw_ok(lon, lat) || !cog_heading_raw_ok(cog, heading)) {
    return Reject::kBadFieldValue;
  }
  p.ais_class = ais::AisClass::kB;
  p.navigation_status = ais::kNavigationStatusNotAvailable;
  p.rate_of_turn_deg_per_min = ais::kRotNotAvailableDegPerMin;
  p.manoeuvre_indicator = ais::kManoeuvreNotAvailable;
  p.sog_kn = detail::sog_from_raw(b.u(46, 10));
  p.position_accuracy_high = b.u(56, 1) != 0;
  p.longitude_deg =
      detail::angle_from_raw(lon, detail::kLonRawNotAvailable, ais::kLongitudeNotAvailableDeg);
  p.latitude_deg =
      detail::angle_from_raw(lat, detail::kLatRawNotAvailable, ais::kLatitudeNotAvailableDeg);
  p.cog_deg = detail::cog_from_raw(cog);
  p.true_heading_deg = detail::heading_from_raw(heading);
  p.utc_second = static_cast<std::uint8_t>(b.u(133, 6));
  return Reject::kNone;
}

void dimensions(const BitReader& b, std::size_t pos, ais::StaticVoyageData& d) {
  d.to_bow_m = static_cast<std::uint16_t>(b.u(pos, 9));
  d.to_stern_m = static_cast<std::uint16_t>(b.u(pos + 9, 9));
  d.to_port_m = static_cast<std::uint8_t>(b.u(pos + 18, 6));
  d.to_starboard_m = static_cast<std::uint8_t>(b.u(pos + 24, 6));
}

Reject decode_class_a(const BitReader& b, AisMessage& m) {
  const std::int32_t lon = b.s(61, 28);
  const std::int32_t lat = b.s(89, 27);
  const std::uint32_t cog = b.u(116, 12);
  const std::uint32_t heading = b.u(128, 9);
  const std::uint32_t manoeuvre = b.u(143, 2);
  if (!position_raw_ok(lon, lat) || !cog_heading_raw_ok(cog, heading) || manoeuvre > 2) {
    return Reject::kBadFieldValue;
  }
  ais::PositionReport& p = m.position.emplace();
  p.mmsi = m.mmsi;
  p.ais_class = ais::AisClass::kA;
  p.navigation_status = static_cast<std::uint8_t>(b.u(38, 4));
  p.rate_of_turn_deg_per_min = detail::rot_from_raw(b.s(42, 8));
  p.sog_kn = detail::sog_from_raw(b.u(50, 10));
  p.position_accuracy_high = b.u(60, 1) != 0;
  p.longitude_deg =
      detail::angle_from_raw(lon, detail::kLonRawNotAvailable, ais::kLongitudeNotAvailableDeg);
  p.latitude_deg =
      detail::angle_from_raw(lat, detail::kLatRawNotAvailable, ais::kLatitudeNotAvailableDeg);
  p.cog_deg = detail::cog_from_raw(cog);
  p.true_heading_deg = detail::heading_from_raw(heading);
  p.utc_second = static_cast<std::uint8_t>(b.u(137, 6));
  p.manoeuvre_indicator = static_cast<std::uint8_t>(manoeuvre);
  p.raim = b.u(148, 1) != 0;
  return Reject::kNone;
}

Reject decode_type5(const BitReader& b, AisMessage& m) {
  const std::uint32_t imo = b.u(40, 30);
  const std::uint32_t month = b.u(274, 4);
  const std::uint32_t hour = b.u(283, 5);
  const std::uint32_t minute = b.u(288, 6);
  if ((imo != 0 && (imo < 1'000'000U || imo > 9'999'999U)) || month > 12 || hour > 24 ||
      minute > 60) {
    return Reject::kBadFieldValue;
  }
  ais::StaticVoyageData& d = m.static_data.emplace();
  m.static_part = AisMessage::StaticPart::kFull;
  d.mmsi = m.mmsi;
  d.ais_class = ais::AisClass::kA;
  d.imo = imo;
  b.text(70, 7, d.call_sign);
  b.text(112, 20, d.name);
  d.ship_type = static_cast<std::uint8_t>(b.u(232, 8));
  dimensions(b, 240, d);
  d.epfd_type = static_cast<std::uint8_t>(b.u(270, 4));
  d.eta_month = static_cast<std::uint8_t>(month);
  d.eta_day = static_cast<std::uint8_t>(b.u(278, 5));
  d.eta_hour = static_cast<std::uint8_t>(hour);
  d.eta_minute = static_cast<std::uint8_t>(minute);
  d.draught_m = detail::draught_from_raw(b.u(294, 8));
  b.text(302, 20, d.destination);
  return Reject::kNone;
}

Reject decode_type18(const BitReader& b, AisMessage& m) {
  ais::PositionReport p;
  p.mmsi = m.mmsi;
  if (const Reject r = class_b_kinematics(b, p); r != Reject::kNone) return r;
  p.raim = b.u(147, 1) != 0;
  m.position = p;
  return Reject::kNone;
}

Reject decode_type19(const BitReader& b, AisMessage& m) {
  ais::PositionReport p;
  p.mmsi = m.mmsi;
  if (const Reject r = class_b_kinematics(b, p); r != Reject::kNone) return r;
  p.raim = b.u(305, 1) != 0;
  m.position = p;
  ais::StaticVoyageData& d = m.static_data.emplace();
  m.static_part = AisMessage::StaticPart::kExtendedB;
  d.mmsi = m.mmsi;
  d.ais_class = ais::AisClass::kB;
  b.text(143, 20, d.name);
  d.ship_type = static_cast<std::uint8_t>(b.u(263, 8));
  dimensions(b, 271, d);
  d.epfd_type = static_cast<std::uint8_t>(b.u(301, 4));
  return Reject::kNone;
}

Reject decode_type24(const BitReader& b, std::size_t bits, AisMessage& m) {
  const std::uint32_t part = b.u(38, 2);
  if (part == 0) {
    if (bits < 160) return Reject::kBadLength;
    ais::StaticVoyageData& d = m.static_data.emplace();
    m.static_part = AisMessage::StaticPart::kPartA;
    d.mmsi = m.mmsi;
    d.ais_class = ais::AisClass::kB;
    b.text(40, 20, d.name);
    return Reject::kNone;
  }
  if (part != 1 || bits < 168) return Reject::kBadLength;
  ais::StaticVoyageData& d = m.static_data.emplace();
  m.static_part = AisMessage::StaticPart::kPartB;
  d.mmsi = m.mmsi;
  d.ais_class = ais::AisClass::kB;
  d.ship_type = static_cast<std::uint8_t>(b.u(40, 8));
  b.text(90, 7, d.call_sign);
  if (detail::is_auxiliary_mmsi(m.mmsi)) {
    m.mothership_mmsi = b.u(132, 30);
  } else {
    dimensions(b, 132, d);
  }
  d.epfd_type = static_cast<std::uint8_t>(b.u(162, 4));
  return Reject::kNone;
}

}  // namespace

std::string_view reject_name(Reject reason) {
  switch (reason) {
    case Reject::kNone:
      return "none";
    case Reject::kEmpty:
      return "empty";
    case Reject::kTooLong:
      return "too_long";
    case Reject::kNoSentence:
      return "no_sentence";
    case Reject::kNotAis:
      return "not_ais";
    case Reject::kMissingChecksum:
      return "missing_checksum";
    case Reject::kBadChecksum:
      return "bad_checksum";
    case Reject::kBadTagBlock:
      return "bad_tag_block";
    case Reject::kBadFieldCount:
      return "bad_field_count";
    case Reject::kBadFragmentCount:
      return "bad_fragment_count";
    case Reject::kBadFragmentNumber:
      return "bad_fragment_number";
    case Reject::kBadSequenceId:
      return "bad_sequence_id";
    case Reject::kBadChannel:
      return "bad_channel";
    case Reject::kInvalidCharacter:
      return "invalid_character";
    case Reject::kBadFillBits:
      return "bad_fill_bits";
    case Reject::kFragmentOutOfOrder:
      return "fragment_out_of_order";
    case Reject::kFragmentTimeout:
      return "fragment_timeout";
    case Reject::kPayloadTooLong:
      return "payload_too_long";
    case Reject::kUnsupportedType:
      return "unsupported_type";
    case Reject::kBadLength:
      return "bad_length";
    case Reject::kBadFieldValue:
      return "bad_field_value";
    case Reject::kCount:
      break;
  }
  return "unknown";
}

Reject decode_payload(std::string_view payload, int fill_bits, AisMessage& out) {
  out = AisMessage{};
  if (fill_bits < 0 || fill_bits > 5) return Reject::kBadFillBits;
  if (payload.size() * 6 > kMaxPayloadBits + static_cast<std::size_t>(fill_bits)) {
    return Reject::kPayloadTooLong;
  }
  if (payload.empty()) return fill_bits == 0 ? Reject::kBadLength : Reject::kBadFillBits;
  BitReader b;
  if (!b.load(payload)) return Reject::kInvalidCharacter;
  const std::size_t bits = payload.size() * 6 - static_cast<std::size_t>(fill_bits);
  // Fill bits must be zero: the last character's low `fill_bits` bits.
  if (fill_bits > 0 && (detail::unarmor(payload.back()) & ((1 << fill_bits) - 1)) != 0) {
    return Reject::kBadFillBits;
  }
  if (bits < 6) return Reject::kBadLength;
  const auto type = static_cast<std::uint8_t>(b.u(0, 6));
  std::size_t min_bits = 0;
  switch (type) {
    case 1:
    case 2:
    case 3:
    case 18:
      min_bits = 168;
      break;
    case 5:
      min_bits = 420;
      break;
    case 19:
      min_bits = 312;
      break;
    case 24:
      min_bits = 160;
      break;
    default:
      out.type = type;
      return Reject::kUnsupportedType;
  }
  if (bits < min_bits) return Reject::kBadLength;
  out.type = type;
  out.repeat = static_cast<std::uint8_t>(b.u(6, 2));
  out.mmsi = b.u(8, 30);
  if (!ais::is_valid_mmsi(out.mmsi)) return Reject::kBadFieldValue;
  Reject r = Reject::kNone;
  switch (type) {
    case 1:
    case 2:
    case 3:
      r = decode_class_a(b, out);
      break;
    case 5:
      r = decode_type5(b, out);
      break;
    case 18:
      r = decode_type18(b, out);
      break;
    case 19:
      r = decode_type19(b, out);
      break;
    case 24:
      r = decode_type24(b, bits, out);
      break;
    default:
      break;
  }
  if (r != Reject::kNone) {
    out.position.reset();
    out.static_data.reset();
    out.static_part = AisMessage::StaticPart::kNone;
  }
  return r;
}

void merge_static(const AisMessage& msg, ais::StaticVoyageData& into) {
  if (!msg.static_data) return;
  const ais::StaticVoyageData& s = *msg.static_data;
  const auto carry_identity = [&] {
    into.mmsi = s.mmsi;
    into.ais_class = s.ais_class;
    into.source_time_ns = s.source_time_ns;
  };
  const auto carry_dimensions = [&] {
    into.to_bow_m = s.to_bow_m;
    into.to_stern_m = s.to_stern_m;
    into.to_port_m = s.to_port_m;
    into.to_starboard_m = s.to_starboard_m;
  };
  switch (msg.static_part) {
    case AisMessage::StaticPart::kNone:
      return;
    case AisMessage::StaticPart::kFull: {
      const std::uint64_t sequence = into.sequence_number;
      into = s;
      into.sequence_number = sequence;
      return;
    }
    case AisMessage::StaticPart::kExtendedB:
      carry_identity();
      into.name = s.name;
      into.ship_type = s.ship_type;
      carry_dimensions();
      into.epfd_type = s.epfd_type;
      return;
    case AisMessage::StaticPart::kPartA:
      carry_identity();
      into.name = s.name;
      return;
    case AisMessage::StaticPart::kPartB:
      carry_identity();
      into.ship_type = s.ship_type;
      into.call_sign = s.call_sign;
      if (!detail::is_auxiliary_mmsi(s.mmsi)) carry_dimensions();
      into.epfd_type = s.epfd_type;
      return;
  }
}

}  // namespace alongside::nmea
