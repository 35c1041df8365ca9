// The reverse of decode.cc: AIS structs -> AIVDM / AIVDO sentences, and quantize() (what a
// value reads as after the trip). Bit layouts: ITU-R M.1371-5 annex 8 as gpsd's AIVDM guide
// documents them (see decode.cc for the tables); scaling in sixbit.h.

#include <charconv>
#include <string>
#include <string_view>
#include <vector>

#include "common/ais/validate.h"
#include "common/nmea/aivdm.h"
#include "common/nmea/sixbit.h"

namespace alongside::nmea {
namespace {

using ais::FieldError;
using detail::BitWriter;

/// Payload characters per sentence: 60 keeps a two-part sentence within NMEA's 82
/// characters (what gpsd, AIS-catcher and transponders do).
constexpr std::size_t kCharsPerSentence = 60;

std::optional<FieldError> check_options(const EncodeOptions& o) {
  const bool talker_ok = o.talker.size() == 2 && o.talker[0] >= 'A' && o.talker[0] <= 'Z' &&
                         o.talker[1] >= 'A' && o.talker[1] <= 'Z';
  if (!talker_ok) {
    return FieldError{"EncodeOptions.talker", static_cast<double>(o.talker.size()),
                      "two upper-case letters (\"AI\", \"BS\", ...)"};
  }
  if (o.channel != 0 && o.channel != 'A' && o.channel != 'B' && o.channel != '1' &&
      o.channel != '2') {
    return FieldError{"EncodeOptions.channel", static_cast<double>(o.channel),
                      "'A', 'B', '1', '2' or 0 (empty)"};
  }
  if (o.sequential_id < 0 || o.sequential_id > 9) {
    return FieldError{"EncodeOptions.sequential_id", static_cast<double>(o.sequential_id), "0-9"};
  }
  if (o.repeat > 3) {
    return FieldError{"EncodeOptions.repeat", static_cast<double>(o.repeat), "0-3"};
  }
  if (o.class_a_type < 1 || o.class_a_type > 3) {
    return FieldError{"EncodeOptions.class_a_type", static_cast<double>(o.class_a_type),
                      "1, 2 or 3"};
  }
  if (o.tag_time_ns && *o.tag_time_ns < 0) {
    return FieldError{"EncodeOptions.tag_time_ns", static_cast<double>(*o.tag_time_ns),
                      "ns since the Unix epoch, >= 0"};
  }
  return std::nullopt;
}

void append_hex(std::string& out, std::uint8_t sum) {
  constexpr char kHex[] = "0123456789ABCDEF";
  out.push_back(kHex[sum >> 4]);
  out.push_back(kHex[sum & 0xF]);
}

void append_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

/// "\c:<s or ms>*hh\": whole seconds as 10 digits, otherwise milliseconds (13 digits).
std::string tag_block(std::int64_t time_ns) {
  std::string body = "c:";
  if (time_ns % 1'000'000'000 == 0) {
    append_int(body, time_ns / 1'000'000'000);
  } else {
    append_int(body, time_ns / 1'000'000);
  }
  std::string out = "\\" + body + "*";
  append_hex(out, detail::xor_checksum(body));
  out.push_back('\\');
  return out;
}

std::vector<std::string> sentences(const BitWriter& w, const EncodeOptions& o) {
  int fill = 0;
  const std::string payload = w.armored(fill);
  const std::size_t count = (payload.size() + kCharsPerSentence - 1) / kCharsPerSentence;
  std::vector<std::string> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::string s;
    s.reserve(100);
    s.push_back('!');
    s += o.talker;
    s += o.own_ship ? "VDO," : "VDM,";
    s.push_back(static_cast<char>('0' + count));
    s.push_back(',');
    s.push_back(static_cast<char>('0' + i + 1));
    s.push_back(',');
    if (count > 1) s.push_back(static_cast<char>('0' + o.sequential_id));
    s.push_back(',');
    if (o.channel != 0) s.push_back(o.channel);
    s.push_back(',');
    s.append(payload, i * kCharsPerSentence, kCharsPerSentence);
    s.push_back(',');
    s.push_back(static_cast<char>('0' + (i + 1 == count ? fill : 0)));
    const std::uint8_t sum = detail::xor_checksum(std::string_view(s).substr(1));
    s.push_back('*');
    append_hex(s, sum);
    if (i == 0 && o.tag_time_ns) s.insert(0, tag_block(*o.tag_time_ns));
    out.push_back(std::move(s));
  }
  return out;
}

void put_header(BitWriter& w, unsigned type, const EncodeOptions& o, std::uint32_t mmsi) {
  w.put(type, 6);
  w.put(o.repeat, 2);
  w.put(mmsi, 30);
}

/// SOG .. heading of types 18 and 19 (bits 46-132).
void put_class_b_kinematics(BitWriter& w, const ais::PositionReport& r) {
  w.put(detail::sog_to_raw(r.sog_kn), 10);
  w.put(r.position_accuracy_high ? 1 : 0, 1);
  w.put_signed(detail::angle_to_raw(r.longitude_deg, ais::kLongitudeNotAvailableDeg,
                                    detail::kLonRawMax, detail::kLonRawNotAvailable),
               28);
  w.put_signed(detail::angle_to_raw(r.latitude_deg, ais::kLatitudeNotAvailableDeg,
                                    detail::kLatRawMax, detail::kLatRawNotAvailable),
               27);
  w.put(detail::cog_to_raw(r.cog_deg), 12);
  w.put(detail::heading_to_raw(r.true_heading_deg), 9);
  w.put(r.utc_second, 6);
}

void put_dimensions(BitWriter& w, const ais::StaticVoyageData& d) {
  w.put(d.to_bow_m, 9);
  w.put(d.to_stern_m, 9);
  w.put(d.to_port_m, 6);
  w.put(d.to_starboard_m, 6);
}

/// Strings are checked by ais::validate; one with characters the six-bit set lacks would be
/// rejected there, so put_text's precondition holds.
std::string_view quantized_text(std::string_view text) {
  const std::size_t at = text.find('@');
  if (at != std::string_view::npos) text = text.substr(0, at);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  return text;
}

}  // namespace

ais::PositionReport quantize(const ais::PositionReport& report) {
  ais::PositionReport q = report;
  if (q.ais_class == ais::AisClass::kB) {
    // Type 18 carries none of these.
    q.navigation_status = ais::kNavigationStatusNotAvailable;
    q.rate_of_turn_deg_per_min = ais::kRotNotAvailableDegPerMin;
    q.manoeuvre_indicator = ais::kManoeuvreNotAvailable;
  } else {
    if (q.navigation_status > 15) q.navigation_status = ais::kNavigationStatusNotAvailable;
    q.rate_of_turn_deg_per_min =
        detail::rot_from_raw(detail::rot_to_raw(q.rate_of_turn_deg_per_min));
    if (q.manoeuvre_indicator > 2) q.manoeuvre_indicator = ais::kManoeuvreNotAvailable;
  }
  q.sog_kn = detail::sog_from_raw(detail::sog_to_raw(q.sog_kn));
  q.longitude_deg =
      detail::angle_from_raw(detail::angle_to_raw(q.longitude_deg, ais::kLongitudeNotAvailableDeg,
                                                  detail::kLonRawMax, detail::kLonRawNotAvailable),
                             detail::kLonRawNotAvailable, ais::kLongitudeNotAvailableDeg);
  q.latitude_deg =
      detail::angle_from_raw(detail::angle_to_raw(q.latitude_deg, ais::kLatitudeNotAvailableDeg,
                                                  detail::kLatRawMax, detail::kLatRawNotAvailable),
                             detail::kLatRawNotAvailable, ais::kLatitudeNotAvailableDeg);
  q.cog_deg = detail::cog_from_raw(detail::cog_to_raw(q.cog_deg));
  q.true_heading_deg = detail::heading_from_raw(detail::heading_to_raw(q.true_heading_deg));
  if (q.utc_second > 63) q.utc_second = ais::kUtcSecondNotAvailable;
  return q;
}

ais::StaticVoyageData quantize(const ais::StaticVoyageData& data) {
  ais::StaticVoyageData q = data;
  q.call_sign = std::string(quantized_text(q.call_sign));
  q.name = std::string(quantized_text(q.name));
  q.destination = std::string(quantized_text(q.destination));
  q.draught_m = detail::draught_from_raw(detail::draught_to_raw(q.draught_m));
  return q;
}

ais::Result<std::vector<std::string>> encode_position(const ais::PositionReport& r,
                                                      const EncodeOptions& o) {
  if (auto e = check_options(o)) return *e;
  if (auto v = ais::validate(r); !v) return v.error();
  BitWriter w;
  if (r.ais_class == ais::AisClass::kA) {
    // Types 1, 2, 3 (168 bits).
    put_header(w, o.class_a_type, o, r.mmsi);
    w.put(r.navigation_status, 4);
    w.put_signed(detail::rot_to_raw(r.rate_of_turn_deg_per_min), 8);
    w.put(detail::sog_to_raw(r.sog_kn), 10);
    w.put(r.position_accuracy_high ? 1 : 0, 1);
    w.put_signed(detail::angle_to_raw(r.longitude_deg, ais::kLongitudeNotAvailableDeg,
                                      detail::kLonRawMax, detail::kLonRawNotAvailable),
                 28);
    w.put_signed(detail::angle_to_raw(r.latitude_deg, ais::kLatitudeNotAvailableDeg,
                                      detail::kLatRawMax, detail::kLatRawNotAvailable),
                 27);
    w.put(detail::cog_to_raw(r.cog_deg), 12);
    w.put(detail::heading_to_raw(r.true_heading_deg), 9);
    w.put(r.utc_second, 6);
    w.put(r.manoeuvre_indicator, 2);
    w.put(0, 3);  // spare
    w.put(r.raim ? 1 : 0, 1);
    w.put(0, 19);  // radio status
  } else {
    // Type 18 (168 bits).
    put_header(w, 18, o, r.mmsi);
    w.put(0, 8);  // regional reserved
    put_class_b_kinematics(w, r);
    w.put(0, 2);  // regional reserved
    w.put(1, 1);  // CS unit (carrier sense)
    w.put(0, 1);  // display
    w.put(1, 1);  // DSC
    w.put(1, 1);  // band: whole marine band
    w.put(1, 1);  // message 22
    w.put(0, 1);  // assigned: autonomous
    w.put(r.raim ? 1 : 0, 1);
    w.put(0, 20);  // radio status
  }
  return sentences(w, o);
}

ais::Result<std::vector<std::string>> encode_static(const ais::StaticVoyageData& d,
                                                    const EncodeOptions& o) {
  if (auto e = check_options(o)) return *e;
  if (auto v = ais::validate(d); !v) return v.error();
  if (d.ais_class == ais::AisClass::kA) {
    // Type 5 (424 bits).
    BitWriter w;
    put_header(w, 5, o, d.mmsi);
    w.put(0, 2);  // AIS version: ITU-R M.1371-1
    w.put(d.imo, 30);
    w.put_text(d.call_sign, 7);
    w.put_text(d.name, 20);
    w.put(d.ship_type, 8);
    put_dimensions(w, d);
    w.put(d.epfd_type, 4);
    w.put(d.eta_month, 4);
    w.put(d.eta_day, 5);
    w.put(d.eta_hour, 5);
    w.put(d.eta_minute, 6);
    w.put(detail::draught_to_raw(d.draught_m), 8);
    w.put_text(d.destination, 20);
    w.put(0, 1);  // DTE: ready
    w.put(0, 1);  // spare
    return sentences(w, o);
  }
  // Type 24 part A (160 bits) and part B (168 bits), one sentence each.
  BitWriter a;
  put_header(a, 24, o, d.mmsi);
  a.put(0, 2);
  a.put_text(d.name, 20);
  BitWriter b;
  put_header(b, 24, o, d.mmsi);
  b.put(1, 2);
  b.put(d.ship_type, 8);
  b.put(0, 18);  // vendor id: 3 x '@'
  b.put(0, 4);   // unit model
  b.put(0, 20);  // serial number
  b.put_text(d.call_sign, 7);
  if (detail::is_auxiliary_mmsi(d.mmsi)) {
    b.put(0, 30);  // mothership MMSI: not in StaticVoyageData, sent as 0 (n/a)
  } else {
    put_dimensions(b, d);
  }
  b.put(d.epfd_type, 4);  // M.1371-5; spare in earlier editions
  b.put(0, 2);
  std::vector<std::string> out = sentences(a, o);
  EncodeOptions ob = o;
  ob.tag_time_ns.reset();  // one tag block, before part A
  std::vector<std::string> part_b = sentences(b, ob);
  out.insert(out.end(), part_b.begin(), part_b.end());
  return out;
}

ais::Result<std::vector<std::string>> encode_extended_class_b(const ais::PositionReport& r,
                                                              const ais::StaticVoyageData& d,
                                                              const EncodeOptions& o) {
  if (auto e = check_options(o)) return *e;
  if (auto v = ais::validate(r); !v) return v.error();
  if (auto v = ais::validate(d); !v) return v.error();
  if (d.mmsi != r.mmsi) {
    return FieldError{"StaticVoyageData.mmsi", static_cast<double>(d.mmsi),
                      "the PositionReport's MMSI"};
  }
  // Type 19 (312 bits).
  BitWriter w;
  put_header(w, 19, o, r.mmsi);
  w.put(0, 8);  // regional reserved
  put_class_b_kinematics(w, r);
  w.put(0, 4);  // regional reserved
  w.put_text(d.name, 20);
  w.put(d.ship_type, 8);
  put_dimensions(w, d);
  w.put(d.epfd_type, 4);
  w.put(r.raim ? 1 : 0, 1);
  w.put(0, 1);  // DTE: ready
  w.put(0, 1);  // assigned: autonomous
  w.put(0, 4);  // spare
  return sentences(w, o);
}

}  // namespace alongside::nmea
