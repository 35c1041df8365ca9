// The AIVDM / AIVDO codec (common/nmea/aivdm.h, docs/nmea.md): real-world style sentences with
// known decodes (checked with gpsd's gpsdecode -j -u, gpsd 3.22), every Reject reason with a
// good sentence after it, multi-part assembly, the n/a sentinels, the ROT rule, and round
// trips (fixed and random fields, fixed seed) for every supported type.

#include "common/nmea/aivdm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "common/ais/validate.h"
#include "common/nmea/sixbit.h"
#include "tests/unit/nmea/random_ais.h"

// Counts heap allocations while `g_count_allocations` is set (the no-allocation test below).
namespace {
bool g_count_allocations = false;
std::size_t g_allocations = 0;
}  // namespace

// noinline: GCC 12 otherwise sees malloc through the inlined operator and warns
// (-Wmismatched-new-delete) at every delete.
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (g_count_allocations) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace alongside::nmea {
namespace {

using ais::AisClass;
using ais::PositionReport;
using ais::StaticVoyageData;

// gpsd's AIVDM guide's type 1 sample (gpsdecode: MMSI 366053209, status 3, turn 0, speed 0,
// lon -73404971, lat 22681271 (1/10000 min), course 2193, heading 1, second 59).
constexpr const char* kType1 = "!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5C";
// The guide's type 5 pair (MMSI 351759000, EVER DIADEM).
constexpr const char* kType5a =
    "!AIVDM,2,1,1,A,55?MbV02;H;s<HtKR20EHE:0@T4@Dn2222222216L961O5Gf0NSQEp6ClRp8,0*1C";
constexpr const char* kType5b = "!AIVDM,2,2,1,A,88888888880,2*25";

constexpr std::int64_t kSecond = 1'000'000'000;

Decoder::Outcome feed1(const std::string& line) {
  Decoder d;
  return d.feed(line, 0);
}

void expect_type1_sample(const AisMessage& m) {
  EXPECT_EQ(m.type, 1);
  EXPECT_EQ(m.mmsi, 366053209U);
  ASSERT_TRUE(m.position);
  const PositionReport& p = *m.position;
  EXPECT_EQ(p.mmsi, 366053209U);
  EXPECT_EQ(p.ais_class, AisClass::kA);
  EXPECT_EQ(p.navigation_status, 3);
  EXPECT_EQ(p.rate_of_turn_deg_per_min, 0.0);
  EXPECT_EQ(p.sog_kn, 0.0);
  EXPECT_FALSE(p.position_accuracy_high);
  EXPECT_DOUBLE_EQ(p.longitude_deg, -73404971 / 600000.0);
  EXPECT_DOUBLE_EQ(p.latitude_deg, 22681271 / 600000.0);
  EXPECT_DOUBLE_EQ(p.cog_deg, 219.3);
  EXPECT_EQ(p.true_heading_deg, 1.0);
  EXPECT_EQ(p.utc_second, 59);
  EXPECT_EQ(p.manoeuvre_indicator, 0);
  EXPECT_FALSE(p.raim);
  EXPECT_FALSE(m.static_data);
}

TEST(NmeaDecode, Type1SampleAsGpsdDecodesIt) {
  const auto out = feed1(kType1);
  ASSERT_EQ(out.reject, Reject::kNone);
  ASSERT_TRUE(out.message);
  expect_type1_sample(*out.message);
  EXPECT_EQ(out.message->talker, "AI");
  EXPECT_EQ(out.message->channel, 'B');
  EXPECT_FALSE(out.message->own_ship);
  EXPECT_FALSE(out.message->receiver_time_ns);
  EXPECT_EQ(out.message->position->source_time_ns, 0);
}

TEST(NmeaDecode, OtherTalkersOwnShipLowerCaseChecksumAndLineEndings) {
  struct Case {
    std::string line;
    std::string talker;
    bool own_ship;
    char channel;
  };
  const std::vector<Case> cases = {
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5c", "AI", false, 'B'},  // lower-case hex
      {"!BSVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*45", "BS", false, 'B'},
      {"!ABVDM,1,1,,1,15M67FC000G?ufbE`FepT@3n00Sa,0*24", "AB", false, '1'},
      {"!AIVDM,1,1,,2,15M67FC000G?ufbE`FepT@3n00Sa,0*2C", "AI", false, '2'},
      {"!AIVDO,1,1,,,15M67FC000G?ufbE`FepT@3n00Sa,0*1C", "AI", true, 0},  // empty channel
      {std::string(kType1) + "\r\n", "AI", false, 'B'},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const auto out = feed1(c.line);
    ASSERT_EQ(out.reject, Reject::kNone) << reject_name(out.reject);
    ASSERT_TRUE(out.message);
    expect_type1_sample(*out.message);
    EXPECT_EQ(out.message->talker, c.talker);
    EXPECT_EQ(out.message->own_ship, c.own_ship);
    EXPECT_EQ(out.message->channel, c.channel);
  }
}

TEST(NmeaDecode, NotAvailableFieldsMapToTheSentinelsExactly) {
  // Every n/a raw value: status 15, ROT -128, SOG 1023, lon 181, lat 91, COG 3600,
  // heading 511, second 60 (gpsdecode -u prints exactly these raws).
  const auto out = feed1("!AIVDM,1,1,,B,15M67FOP?w<tSF0l4Q@>4?wp00Sa,0*58");
  ASSERT_EQ(out.reject, Reject::kNone) << reject_name(out.reject);
  const PositionReport& p = *out.message->position;
  EXPECT_EQ(p.navigation_status, ais::kNavigationStatusNotAvailable);
  EXPECT_EQ(p.rate_of_turn_deg_per_min, ais::kRotNotAvailableDegPerMin);
  EXPECT_EQ(p.sog_kn, ais::kSogNotAvailableKn);
  EXPECT_EQ(p.longitude_deg, ais::kLongitudeNotAvailableDeg);
  EXPECT_EQ(p.latitude_deg, ais::kLatitudeNotAvailableDeg);
  EXPECT_EQ(p.cog_deg, ais::kCogNotAvailableDeg);
  EXPECT_EQ(p.true_heading_deg, ais::kHeadingNotAvailableDeg);
  EXPECT_EQ(p.utc_second, ais::kUtcSecondNotAvailable);
  EXPECT_TRUE(ais::validate(p).ok());
}

TEST(NmeaDecode, RateOfTurnRule) {
  // raw -> deg/min: sign (raw / 4.733)^2; +-127 ("faster than 5 deg / 30 s, no indicator")
  // decodes as +-kRotMaxDegPerMin.
  struct Case {
    std::string line;
    double rot;
  };
  const std::vector<Case> cases = {
      {"!AIVDM,1,1,,B,15M67FCOh0G?ufbE`FepT@3n00Sa,0*7B", ais::kRotMaxDegPerMin},   // 127
      {"!AIVDM,1,1,,B,15M67FCP@0G?ufbE`FepT@3n00Sa,0*4C", -ais::kRotMaxDegPerMin},  // -127
      {"!AIVDM,1,1,,B,15M67FCOP0G?ufbE`FepT@3n00Sa,0*43", (126 / 4.733) * (126 / 4.733)},
      {"!AIVDM,1,1,,B,15M67FC@00G?ufbE`FepT@3n00Sa,0*2C", (64 / 4.733) * (64 / 4.733)},
      {"!AIVDM,1,1,,B,15M67FCvh0G?ufbE`FepT@3n00Sa,0*42", -(5 / 4.733) * (5 / 4.733)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const auto out = feed1(c.line);
    ASSERT_EQ(out.reject, Reject::kNone);
    EXPECT_NEAR(out.message->position->rate_of_turn_deg_per_min, c.rot, 1e-9);
  }
  // Encoding: round(4.733 sqrt|rot|), magnitude capped at 127.
  struct EncodeCase {
    double rot;
    double expected;
  };
  const auto rot_of = [](int raw) { return std::copysign((raw / 4.733) * (raw / 4.733), raw); };
  const std::vector<EncodeCase> enc = {
      {0.0, 0.0},
      {10.0, rot_of(15)},  // 4.733 * sqrt(10) = 14.97
      {-10.0, rot_of(-15)},
      {708.0, rot_of(126)},
      {715.0, rot_of(127)},  // beyond (126.5 / 4.733)^2 = 714.3: 127
      {ais::kRotMaxDegPerMin, ais::kRotMaxDegPerMin},
      {-ais::kRotMaxDegPerMin, -ais::kRotMaxDegPerMin},
      {ais::kRotNotAvailableDegPerMin, ais::kRotNotAvailableDegPerMin},
  };
  for (const EncodeCase& c : enc) {
    PositionReport r;
    r.mmsi = 257000001;
    r.rate_of_turn_deg_per_min = c.rot;
    EXPECT_NEAR(quantize(r).rate_of_turn_deg_per_min, c.expected, 1e-9) << c.rot;
  }
}

TEST(NmeaDecode, SinglePartHotPathDoesNotAllocate) {
  // Types 1, 18 and a tag block: the AisMessage's only string is the 2-character talker
  // (inside std::string's small buffer), so feed() allocates nothing.
  Decoder d;
  const std::string lines[] = {kType1, "!AIVDM,1,1,,A,B52K>;h00Fc>jpUlNV@ikwpUoP06,0*4C",
                               "\\s:2573345,c:1700000000*0B\\" + std::string(kType1)};
  std::size_t decoded = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int i = 0; i < 100; ++i) {
    for (const std::string& l : lines) decoded += d.feed(l, i).message.has_value() ? 1 : 0;
  }
  g_count_allocations = false;
  EXPECT_EQ(decoded, 300U);
  EXPECT_EQ(g_allocations, 0U);
}

TEST(NmeaDecode, Type5PairAndShortType5) {
  for (const std::string& tail :
       {std::string(kType5b), std::string("!AIVDM,2,2,1,A,88888888880,4*23"),
        std::string("!AIVDM,2,2,1,A,8888888888,0*17")}) {
    SCOPED_TRACE(tail);  // 424, 422 and 420 bits
    Decoder d;
    const auto first = d.feed(kType5a, 0);
    EXPECT_EQ(first.reject, Reject::kNone);
    EXPECT_FALSE(first.message);
    EXPECT_EQ(d.pending(), 1U);
    const auto out = d.feed(tail, 1);
    ASSERT_EQ(out.reject, Reject::kNone) << reject_name(out.reject);
    ASSERT_TRUE(out.message);
    EXPECT_EQ(d.pending(), 0U);
    const AisMessage& m = *out.message;
    EXPECT_EQ(m.type, 5);
    EXPECT_EQ(m.channel, 'A');
    EXPECT_EQ(m.static_part, AisMessage::StaticPart::kFull);
    ASSERT_TRUE(m.static_data);
    const StaticVoyageData& s = *m.static_data;
    EXPECT_EQ(s.mmsi, 351759000U);
    EXPECT_EQ(s.ais_class, AisClass::kA);
    EXPECT_EQ(s.imo, 9134270U);
    EXPECT_EQ(s.call_sign, "3FOF8");
    EXPECT_EQ(s.name, "EVER DIADEM");
    EXPECT_EQ(s.ship_type, 70);
    EXPECT_EQ(s.to_bow_m, 225);
    EXPECT_EQ(s.to_stern_m, 70);
    EXPECT_EQ(s.to_port_m, 1);
    EXPECT_EQ(s.to_starboard_m, 31);
    EXPECT_EQ(s.epfd_type, 1);
    EXPECT_EQ(s.eta_month, 5);
    EXPECT_EQ(s.eta_day, 15);
    EXPECT_EQ(s.eta_hour, 14);
    EXPECT_EQ(s.eta_minute, 0);
    EXPECT_DOUBLE_EQ(s.draught_m, 12.2);
    EXPECT_EQ(s.destination, "NEW YORK");
    EXPECT_FALSE(m.position);
    EXPECT_EQ(d.messages(), 1U);
  }
}

TEST(NmeaDecode, Type18Type19AndType24AB) {
  {
    const auto out = feed1("!AIVDM,1,1,,A,B52K>;h00Fc>jpUlNV@ikwpUoP06,0*4C");
    ASSERT_EQ(out.reject, Reject::kNone);
    const PositionReport& p = *out.message->position;
    EXPECT_EQ(out.message->type, 18);
    EXPECT_EQ(p.mmsi, 338087471U);
    EXPECT_EQ(p.ais_class, AisClass::kB);
    EXPECT_DOUBLE_EQ(p.sog_kn, 0.1);
    EXPECT_DOUBLE_EQ(p.longitude_deg, -44443279 / 600000.0);
    EXPECT_DOUBLE_EQ(p.latitude_deg, 24410724 / 600000.0);
    EXPECT_DOUBLE_EQ(p.cog_deg, 79.6);
    EXPECT_EQ(p.true_heading_deg, ais::kHeadingNotAvailableDeg);
    EXPECT_EQ(p.utc_second, 49);
    EXPECT_TRUE(p.raim);
    // Type 18 has none of these: n/a, not 0.
    EXPECT_EQ(p.navigation_status, ais::kNavigationStatusNotAvailable);
    EXPECT_EQ(p.rate_of_turn_deg_per_min, ais::kRotNotAvailableDegPerMin);
  }
  {
    const auto out =
        feed1("!AIVDM,1,1,,B,C5N3SRgPEnJGEBT>NhWAwwo862PaLELTBJ:V00000000S0D:R220,0*0B");
    ASSERT_EQ(out.reject, Reject::kNone) << reject_name(out.reject);
    const AisMessage& m = *out.message;
    EXPECT_EQ(m.type, 19);
    ASSERT_TRUE(m.position && m.static_data);
    EXPECT_EQ(m.position->mmsi, 367059850U);
    EXPECT_DOUBLE_EQ(m.position->sog_kn, 8.7);
    EXPECT_DOUBLE_EQ(m.position->longitude_deg, -53286235 / 600000.0);
    EXPECT_DOUBLE_EQ(m.position->latitude_deg, 17726217 / 600000.0);
    EXPECT_DOUBLE_EQ(m.position->cog_deg, 335.9);
    EXPECT_EQ(m.position->utc_second, 46);
    EXPECT_EQ(m.static_part, AisMessage::StaticPart::kExtendedB);
    EXPECT_EQ(m.static_data->name, "CAPT.J.RIMES");
    EXPECT_EQ(m.static_data->ship_type, 70);
    EXPECT_EQ(m.static_data->to_bow_m, 5);
    EXPECT_EQ(m.static_data->to_stern_m, 21);
    EXPECT_EQ(m.static_data->to_port_m, 4);
    EXPECT_EQ(m.static_data->to_starboard_m, 4);
    EXPECT_EQ(m.static_data->epfd_type, 1);
  }
  // 24 A (fill 2) and B, merged.
  Decoder d;
  const auto a = d.feed("!AIVDM,1,1,,A,H42O55i18tMET00000000000000,2*6D", 0);
  const auto b = d.feed("!AIVDM,1,1,,A,H42O55lti4hhhilD3nink000?050,0*40", 0);
  ASSERT_EQ(a.reject, Reject::kNone);
  ASSERT_EQ(b.reject, Reject::kNone);
  EXPECT_EQ(a.message->static_part, AisMessage::StaticPart::kPartA);
  EXPECT_EQ(b.message->static_part, AisMessage::StaticPart::kPartB);
  StaticVoyageData merged;
  merged.eta_month = 7;  // not carried by 24: left alone
  merge_static(*a.message, merged);
  merge_static(*b.message, merged);
  EXPECT_EQ(merged.mmsi, 271041815U);
  EXPECT_EQ(merged.ais_class, AisClass::kB);
  EXPECT_EQ(merged.name, "PROGUY");
  EXPECT_EQ(merged.ship_type, 60);
  EXPECT_EQ(merged.call_sign, "TC6163");
  EXPECT_EQ(merged.to_bow_m, 0);
  EXPECT_EQ(merged.to_stern_m, 15);
  EXPECT_EQ(merged.to_port_m, 0);
  EXPECT_EQ(merged.to_starboard_m, 5);
  EXPECT_EQ(merged.eta_month, 7);
}

TEST(NmeaDecode, Type24BFromAnAuxiliaryCraftCarriesTheMothership) {
  StaticVoyageData s;
  s.mmsi = 981234567;  // 98MIDXXXX
  s.ais_class = AisClass::kB;
  s.name = "TENDER";
  s.call_sign = "AUX1";
  s.ship_type = 37;
  s.to_bow_m = 3;  // not sent: the field holds the mothership's MMSI
  const auto lines = encode_static(s);
  ASSERT_TRUE(lines.ok()) << lines.error().message();
  ASSERT_EQ(lines.value().size(), 2U);
  Decoder d;
  d.feed(lines.value()[0], 0);
  const auto b = d.feed(lines.value()[1], 0);
  ASSERT_EQ(b.reject, Reject::kNone);
  EXPECT_EQ(b.message->mothership_mmsi, 0U);
  EXPECT_EQ(b.message->static_data->to_bow_m, 0);
  EXPECT_EQ(b.message->static_data->call_sign, "AUX1");
  StaticVoyageData merged;
  merged.to_bow_m = 9;
  merge_static(*b.message, merged);
  EXPECT_EQ(merged.to_bow_m, 9);  // the variant carries no dimensions
}

TEST(NmeaDecode, TagBlocks) {
  const std::string body = kType1;
  struct Case {
    std::string line;
    std::optional<std::int64_t> time_ns;
    std::string source;
  };
  const std::vector<Case> cases = {
      {"\\s:2573345,c:1700000000*0B\\" + body, 1700000000 * kSecond, "2573345"},
      {"\\s:2573345,c:1700000000*0b\\" + body, 1700000000 * kSecond, "2573345"},
      {"\\c:1700000000123,s:rcvr*1F\\" + body, 1700000000123 * 1'000'000, "rcvr"},
      {"\\g:2-2-42*5B\\" + body, std::nullopt, ""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    Sentence s;
    ASSERT_EQ(parse_sentence(c.line, s), Reject::kNone);
    EXPECT_EQ(s.tag.receiver_time_ns, c.time_ns);
    EXPECT_EQ(s.tag.source, c.source);
    const auto out = feed1(c.line);
    ASSERT_EQ(out.reject, Reject::kNone);
    expect_type1_sample(*out.message);
    EXPECT_EQ(out.message->receiver_time_ns, c.time_ns);
    EXPECT_EQ(out.message->position->source_time_ns, c.time_ns.value_or(0));
  }
  // Multi-part with a group tag on each part; the first part's c: stamps the message.
  Decoder d;
  EXPECT_EQ(d.feed("\\g:1-2-42,c:1700000001*2A\\" + std::string(kType5a), 0).reject, Reject::kNone);
  const auto out = d.feed("\\g:2-2-42*5B\\" + std::string(kType5b), 0);
  ASSERT_EQ(out.reject, Reject::kNone);
  EXPECT_EQ(out.message->receiver_time_ns, 1700000001 * kSecond);
  EXPECT_EQ(out.message->static_data->source_time_ns, 1700000001 * kSecond);
}

// A receiver time past the int64 ns range (year 2262) is a bad tag block, never a wrapped time
// (the fuzzer's find: "c:9999999999" multiplied to ns overflowed). The last times that fit stay.
TEST(NmeaDecode, ReceiverTimesPastTheNanosecondRangeAreRefused) {
  const auto tagged = [](const std::string& content) {
    static const char* kHex = "0123456789ABCDEF";
    const std::uint8_t sum = detail::xor_checksum(content);
    return "\\" + content + "*" + kHex[sum >> 4] + kHex[sum & 15] + "\\" + std::string(kType1);
  };
  for (const char* time : {"c:9999999999", "c:9223372037", "c:9999999999999", "c:9223372036855",
                           "c:9999999999.5", "c:9223372036.000000001"}) {
    SCOPED_TRACE(time);
    Sentence s;
    EXPECT_EQ(parse_sentence(tagged(time), s), Reject::kBadTagBlock);
    EXPECT_EQ(feed1(tagged(time)).reject, Reject::kBadTagBlock);
  }
  const struct {
    const char* time;
    std::int64_t ns;
  } kept[] = {{"c:9223372035", 9223372035 * kSecond},
              {"c:9223372035000", 9223372035000 * 1'000'000},
              {"c:9223372035.999999999", 9223372035 * kSecond + 999'999'999}};
  for (const auto& k : kept) {
    SCOPED_TRACE(k.time);
    Sentence s;
    ASSERT_EQ(parse_sentence(tagged(k.time), s), Reject::kNone);
    EXPECT_EQ(s.tag.receiver_time_ns, k.ns);
  }
}

// ---- Bad input -------------------------------------------------------------------------------

TEST(NmeaBadInput, EveryReasonThenAGoodLine) {
  struct Case {
    std::string line;
    Reject reason;
  };
  const std::vector<Case> cases = {
      {"", Reject::kEmpty},
      {"  \r\n", Reject::kEmpty},
      {std::string(600, '!'), Reject::kTooLong},
      {"hello", Reject::kNoSentence},
      {"\\c:1700000000*5F\\", Reject::kNoSentence},
      {"\\s:2573345,c:1700000000*0B\\garbage", Reject::kNoSentence},
      {"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47", Reject::kNotAis},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0", Reject::kMissingChecksum},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5D", Reject::kBadChecksum},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5G", Reject::kBadChecksum},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5", Reject::kBadChecksum},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,1*5C", Reject::kBadChecksum},  // bit flip
      {"\\c:17x*27\\" + std::string(kType1), Reject::kBadTagBlock},
      {"\\c:1700000000*00\\" + std::string(kType1), Reject::kBadTagBlock},
      {"\\c:1700000000" + std::string(kType1), Reject::kBadTagBlock},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa*40", Reject::kBadFieldCount},
      {"!AIVDM,0,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5D", Reject::kBadFragmentCount},
      {"!AIVDM,1,2,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5F", Reject::kBadFragmentNumber},
      {"!AIVDM,2,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*5F", Reject::kBadSequenceId},
      {"!AIVDM,1,1,X,B,15M67FC000G?ufbE`FepT@3n00Sa,0*04", Reject::kBadSequenceId},
      {"!AIVDM,1,1,,C,15M67FC000G?ufbE`FepT@3n00Sa,0*5D", Reject::kBadChannel},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbEXFepT@3n00Sa,0*64", Reject::kInvalidCharacter},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,6*5A", Reject::kBadFillBits},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,2*5E", Reject::kBadFillBits},  // nonzero
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,*6C", Reject::kBadFillBits},
      {"!AIVDM,2,1,3,B,15M67FC000G?ufbE`FepT@3n00Sa,2*6E", Reject::kBadFillBits},  // not last
      {"!AIVDM,2,2,3,B,15M67FC000G?ufbE`FepT@3n00Sa,0*6F", Reject::kFragmentOutOfOrder},
      {"!AIVDM,1,1,,B," + std::string(170, '1') + ",0*25", Reject::kPayloadTooLong},
      {"!AIVDM,1,1,,A,403OviQuMGCqWrRO9>E6fE700@GO,0*4D", Reject::kUnsupportedType},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE,0*14", Reject::kBadLength},
      {"!AIVDM,1,1,,B,,0*25", Reject::kBadLength},
      {"!AIVDM,1,1,,B,15M67FC000G?ufbnG0@8T@3n00Sa,0*4B", Reject::kBadFieldValue},  // lat 95
      {"!AIVDM,1,1,,B,15M67FC000<vmm0E`FepT@3n00Sa,0*2F", Reject::kBadFieldValue},  // lon 181.5
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepTLQn00Sa,0*32", Reject::kBadFieldValue},  // hdg 400
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`Fev4@3n00Sa,0*3A", Reject::kBadFieldValue},  // COG 360.1
      {"!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3oP0Sa,0*3D", Reject::kBadFieldValue},  // manoeuvre 3
      {"!AIVDM,1,1,,B,1000003000G?ufbE`FepT@3n00Sa,0*23", Reject::kBadFieldValue},  // MMSI 0
  };
  Decoder d;
  std::array<std::uint64_t, kRejectCount> expected{};
  std::int64_t now = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const auto bad = d.feed(c.line, now);
    EXPECT_EQ(bad.reject, c.reason) << reject_name(bad.reject) << " vs " << reject_name(c.reason);
    EXPECT_FALSE(bad.message);
    ++expected[static_cast<std::size_t>(c.reason)];
    const auto good = d.feed(kType1, now);
    ASSERT_EQ(good.reject, Reject::kNone);
    ASSERT_TRUE(good.message);
    expect_type1_sample(*good.message);
    now += 1'000'000;
  }
  EXPECT_EQ(d.rejects(), expected);
  EXPECT_EQ(d.messages(), cases.size());
  EXPECT_EQ(d.lines(), 2 * cases.size());
  // Every reason but kNone, kFragmentTimeout (its own test) has a line here.
  for (std::size_t i = 1; i < kRejectCount; ++i) {
    if (static_cast<Reject>(i) == Reject::kFragmentTimeout) continue;
    EXPECT_GT(expected[i], 0U) << reject_name(static_cast<Reject>(i));
    EXPECT_NE(reject_name(static_cast<Reject>(i)), "unknown");
  }
}

TEST(NmeaBadInput, BinaryGarbageNeverCrashes) {
  std::mt19937 rng(11);
  Decoder d;
  for (int i = 0; i < 20000; ++i) {
    std::string line(static_cast<std::size_t>(rng() % 120), '\0');
    for (char& c : line) c = static_cast<char>(rng() % 256);
    if (i % 3 == 0) line.insert(0, "!AIVDM,");
    (void)d.feed(line, i);
  }
  EXPECT_EQ(d.lines(), 20000U);
  const auto good = d.feed(kType1, 30000);
  ASSERT_EQ(good.reject, Reject::kNone);
}

TEST(NmeaAssembly, TimeoutOutOfOrderAndInterleaving) {
  Decoder::Options o;
  o.fragment_timeout_ns = 2 * kSecond;
  {
    // Part 2 after the timeout: the first part is dropped (timeout), the second is out of order.
    Decoder d(o);
    EXPECT_EQ(d.feed(kType5a, 0).reject, Reject::kNone);
    EXPECT_EQ(d.feed(kType5b, 3 * kSecond).reject, Reject::kFragmentOutOfOrder);
    EXPECT_EQ(d.rejects()[static_cast<std::size_t>(Reject::kFragmentTimeout)], 1U);
    EXPECT_EQ(d.pending(), 0U);
    // Within the timeout it completes.
    EXPECT_EQ(d.feed(kType5a, 10 * kSecond).reject, Reject::kNone);
    const auto out = d.feed(kType5b, 11 * kSecond);
    ASSERT_TRUE(out.message);
    EXPECT_EQ(out.message->static_data->name, "EVER DIADEM");
  }
  {
    // expire() alone drops it too.
    Decoder d(o);
    d.feed(kType5a, 0);
    d.expire(kSecond);
    EXPECT_EQ(d.pending(), 1U);
    d.expire(2 * kSecond + 1);
    EXPECT_EQ(d.pending(), 0U);
    EXPECT_EQ(d.rejects()[static_cast<std::size_t>(Reject::kFragmentTimeout)], 1U);
  }
  {
    // A repeated part 1 restarts the message (the old one counted out of order); single-part
    // sentences in between do not disturb assembly.
    Decoder d(o);
    d.feed(kType5a, 0);
    EXPECT_TRUE(d.feed(kType1, 0).message);
    d.feed(kType5a, 0);
    EXPECT_EQ(d.rejects()[static_cast<std::size_t>(Reject::kFragmentOutOfOrder)], 1U);
    EXPECT_TRUE(d.feed(kType5b, 0).message);
  }
  {
    // Two messages interleaved on the two channels (same sequential id) both complete.
    const auto lines_b = encode_static(
        [] {
          StaticVoyageData s;
          s.mmsi = 257000002;
          s.name = "OTHER";
          return s;
        }(),
        [] {
          EncodeOptions e;
          e.channel = 'B';
          e.sequential_id = 1;
          return e;
        }());
    ASSERT_TRUE(lines_b.ok());
    Decoder d(o);
    d.feed(kType5a, 0);
    d.feed(lines_b.value()[0], 0);
    EXPECT_EQ(d.pending(), 2U);
    const auto first = d.feed(kType5b, 0);
    const auto second = d.feed(lines_b.value()[1], 0);
    ASSERT_TRUE(first.message && second.message);
    EXPECT_EQ(first.message->mmsi, 351759000U);
    EXPECT_EQ(second.message->mmsi, 257000002U);
  }
  {
    // Part 2 of a different count: out of order.
    Decoder d(o);
    d.feed(kType5a, 0);
    EXPECT_EQ(d.feed("!AIVDM,3,2,1,A,88888888880,0*26", 0).reject, Reject::kFragmentOutOfOrder);
    EXPECT_EQ(d.pending(), 0U);
  }
}

TEST(NmeaAssembly, MaxPendingOverflowDropsTheOldest) {
  Decoder::Options o;
  o.max_pending = 3;
  Decoder d(o);
  std::vector<std::vector<std::string>> messages;
  for (int i = 0; i < 4; ++i) {
    StaticVoyageData s;
    s.mmsi = 257000010 + static_cast<std::uint32_t>(i);
    EncodeOptions e;
    e.sequential_id = i;
    const auto lines = encode_static(s, e);
    ASSERT_TRUE(lines.ok());
    messages.push_back(lines.value());
    EXPECT_EQ(d.feed(lines.value()[0], i).reject, Reject::kNone);
  }
  EXPECT_EQ(d.pending(), 3U);
  EXPECT_EQ(d.rejects()[static_cast<std::size_t>(Reject::kFragmentTimeout)], 1U);
  EXPECT_EQ(d.feed(messages[0][1], 5).reject, Reject::kFragmentOutOfOrder);  // pushed out
  for (int i = 1; i < 4; ++i) {
    const auto out = d.feed(messages[static_cast<std::size_t>(i)][1], 5);
    ASSERT_TRUE(out.message) << i;
    EXPECT_EQ(out.message->mmsi, 257000010U + static_cast<std::uint32_t>(i));
  }
}

// ---- Encoding --------------------------------------------------------------------------------

PositionReport sample_report(AisClass cls) {
  PositionReport r;
  r.mmsi = 257123456;
  r.ais_class = cls;
  r.navigation_status = 0;
  r.rate_of_turn_deg_per_min = 12.3;
  r.sog_kn = 12.04;
  r.position_accuracy_high = true;
  r.longitude_deg = 5.3210004;
  r.latitude_deg = 60.3913;
  r.cog_deg = 359.97;          // rounds to 360.0: wraps to 0, never n/a
  r.true_heading_deg = 359.6;  // rounds to 360: wraps to 0
  r.utc_second = 17;
  r.manoeuvre_indicator = 1;
  r.raim = true;
  return r;
}

TEST(NmeaEncode, SampleSentenceMatchesTheReferenceSentence) {
  // Re-encoding the decoded guide sample gives the guide's sentence back, except the radio
  // status (not kept: sent as 0).
  const auto out = feed1(kType1);
  const auto lines = encode_position(*out.message->position, [] {
    EncodeOptions e;
    e.channel = 'B';
    return e;
  }());
  ASSERT_TRUE(lines.ok());
  ASSERT_EQ(lines.value().size(), 1U);
  EXPECT_EQ(lines.value()[0].substr(0, 38), std::string(kType1).substr(0, 38));
}

TEST(NmeaEncode, PositionRoundTripsToTheQuantizedValue) {
  for (const AisClass cls : {AisClass::kA, AisClass::kB}) {
    for (const int type : {1, 2, 3}) {
      const PositionReport r = sample_report(cls);
      EncodeOptions e;
      e.class_a_type = static_cast<std::uint8_t>(type);
      e.tag_time_ns = 1'700'000'000'123'000'000;
      const auto lines = encode_position(r, e);
      ASSERT_TRUE(lines.ok()) << lines.error().message();
      ASSERT_EQ(lines.value().size(), 1U);
      const auto out = feed1(lines.value()[0]);
      ASSERT_EQ(out.reject, Reject::kNone) << lines.value()[0];
      EXPECT_EQ(out.message->type, cls == AisClass::kA ? type : 18);
      PositionReport expected = quantize(r);
      expected.source_time_ns = e.tag_time_ns.value();
      EXPECT_EQ(*out.message->position, expected);
      EXPECT_EQ(expected.cog_deg, 0.0);
      EXPECT_EQ(expected.true_heading_deg, 0.0);
      EXPECT_DOUBLE_EQ(expected.sog_kn, 12.0);
      EXPECT_EQ(out.message->receiver_time_ns, e.tag_time_ns);
    }
  }
}

TEST(NmeaEncode, NotAvailableStaysNotAvailable) {
  for (const AisClass cls : {AisClass::kA, AisClass::kB}) {
    PositionReport r;  // every field n/a by default
    r.mmsi = 257000001;
    r.ais_class = cls;
    const auto lines = encode_position(r);
    ASSERT_TRUE(lines.ok());
    const auto out = feed1(lines.value()[0]);
    ASSERT_EQ(out.reject, Reject::kNone);
    EXPECT_EQ(*out.message->position, r);
    EXPECT_EQ(quantize(r), r);
  }
  StaticVoyageData s;
  s.mmsi = 257000001;
  for (const AisClass cls : {AisClass::kA, AisClass::kB}) {
    s.ais_class = cls;
    const auto lines = encode_static(s);
    ASSERT_TRUE(lines.ok());
    Decoder d;
    StaticVoyageData merged;
    merged.sequence_number = s.sequence_number;
    for (const std::string& l : lines.value()) {
      const auto out = d.feed(l, 0);
      ASSERT_EQ(out.reject, Reject::kNone) << l;
      if (out.message) merge_static(*out.message, merged);
    }
    EXPECT_EQ(merged, s);
    EXPECT_EQ(merged.eta_hour, 24);
    EXPECT_EQ(merged.eta_minute, 60);
  }
}

TEST(NmeaEncode, AbsurdValuesAreFieldErrorsNamingTheField) {
  struct Case {
    PositionReport r;
    std::string_view field;
  };
  std::vector<Case> cases;
  auto add = [&](auto mutate, std::string_view field) {
    PositionReport r = sample_report(AisClass::kA);
    mutate(r);
    cases.push_back({r, field});
  };
  add([](PositionReport& r) { r.latitude_deg = 95.0; }, "PositionReport.latitude_deg");
  add([](PositionReport& r) { r.longitude_deg = NAN; }, "PositionReport.longitude_deg");
  add([](PositionReport& r) { r.sog_kn = 102.25; }, "PositionReport.sog_kn");
  add([](PositionReport& r) { r.cog_deg = -1.0; }, "PositionReport.cog_deg");
  add([](PositionReport& r) { r.true_heading_deg = 400.0; }, "PositionReport.true_heading_deg");
  add([](PositionReport& r) { r.rate_of_turn_deg_per_min = 725.0; },
      "PositionReport.rate_of_turn_deg_per_min");
  add([](PositionReport& r) { r.mmsi = 12; }, "PositionReport.mmsi");
  for (const Case& c : cases) {
    const auto lines = encode_position(c.r);
    ASSERT_FALSE(lines.ok()) << c.field;
    EXPECT_EQ(lines.error().field, c.field);
  }
  EncodeOptions bad;
  bad.talker = "ai";
  ASSERT_FALSE(encode_position(sample_report(AisClass::kA), bad).ok());
  EXPECT_EQ(encode_position(sample_report(AisClass::kA), bad).error().field,
            "EncodeOptions.talker");
  StaticVoyageData s;
  s.mmsi = 257000001;
  s.name = "lower case";
  ASSERT_FALSE(encode_static(s).ok());
  EXPECT_EQ(encode_static(s).error().field, "StaticVoyageData.name");
}

TEST(NmeaEncode, SentenceShapeTalkerVdoAndTagBlock) {
  EncodeOptions e;
  e.talker = "BS";
  e.own_ship = true;
  e.channel = 0;
  e.tag_time_ns = 1'700'000'000 * kSecond;
  const auto lines = encode_position(sample_report(AisClass::kA), e);
  ASSERT_TRUE(lines.ok());
  const std::string& l = lines.value()[0];
  EXPECT_EQ(l.substr(0, 31), "\\c:1700000000*5F\\!BSVDO,1,1,,,1");
  Sentence s;
  ASSERT_EQ(parse_sentence(l, s), Reject::kNone);
  EXPECT_EQ(s.talker, "BS");
  EXPECT_TRUE(s.own_ship);
  EXPECT_EQ(s.channel, 0);
  EXPECT_EQ(s.fill_bits, 0);
  EXPECT_EQ(s.payload.size(), 28U);
  // Type 5: two sentences, 60 + 11 characters, fill 2 on the last.
  StaticVoyageData st;
  st.mmsi = 257000001;
  const auto t5 = encode_static(st);
  ASSERT_TRUE(t5.ok());
  ASSERT_EQ(t5.value().size(), 2U);
  Sentence p1, p2;
  ASSERT_EQ(parse_sentence(t5.value()[0], p1), Reject::kNone);
  ASSERT_EQ(parse_sentence(t5.value()[1], p2), Reject::kNone);
  EXPECT_EQ(p1.payload.size(), 60U);
  EXPECT_EQ(p2.payload.size(), 11U);
  EXPECT_EQ(p1.fill_bits, 0);
  EXPECT_EQ(p2.fill_bits, 2);
  EXPECT_EQ(p1.sequential_id, 0);
  EXPECT_LE(t5.value()[0].size(), 82U);
}

// ---- Random round trips (fixed seed) ---------------------------------------------------------

using testing::Random;
using testing::random_report;
using testing::random_static;

TEST(NmeaRoundTrip, RandomPositionsEveryType) {
  Random g;
  Decoder d;
  for (int i = 0; i < 3000; ++i) {
    const AisClass cls = i % 4 == 3 ? AisClass::kB : AisClass::kA;
    const PositionReport r = random_report(g, cls);
    ASSERT_TRUE(ais::validate(r).ok());
    EncodeOptions e;
    e.class_a_type = static_cast<std::uint8_t>(1 + i % 3);
    e.channel = i % 2 ? 'A' : 'B';
    const auto lines = encode_position(r, e);
    ASSERT_TRUE(lines.ok()) << lines.error().message();
    const auto out = d.feed(lines.value()[0], i);
    ASSERT_EQ(out.reject, Reject::kNone) << lines.value()[0];
    const PositionReport q = quantize(r);
    EXPECT_EQ(*out.message->position, q) << lines.value()[0];
    EXPECT_EQ(quantize(q), q);  // idempotent
    EXPECT_TRUE(ais::validate(q).ok());
    // Resolution: within half a step of the input.
    if (!ais::is_latitude_not_available(r.latitude_deg)) {
      EXPECT_LE(std::abs(q.latitude_deg - r.latitude_deg), 0.5 / 600000.0 + 1e-12);
    } else {
      EXPECT_EQ(q.latitude_deg, ais::kLatitudeNotAvailableDeg);
    }
    if (!ais::is_sog_not_available(r.sog_kn)) {
      EXPECT_LE(std::abs(q.sog_kn - r.sog_kn), 0.05 + 1e-9);
    }
  }
  EXPECT_EQ(d.messages(), 3000U);
}

TEST(NmeaRoundTrip, RandomStaticType5And24And19) {
  Random g;
  Decoder d;
  std::int64_t now = 0;
  for (int i = 0; i < 1500; ++i) {
    const AisClass cls = i % 2 ? AisClass::kB : AisClass::kA;
    const StaticVoyageData s = random_static(g, cls);
    ASSERT_TRUE(ais::validate(s).ok());
    EncodeOptions e;
    e.sequential_id = i % 10;
    const auto lines = encode_static(s, e);
    ASSERT_TRUE(lines.ok()) << lines.error().message();
    ASSERT_EQ(lines.value().size(), 2U);
    StaticVoyageData merged;
    if (cls == AisClass::kB) {  // 24 carries no IMO, ETA, draught or destination
      merged = quantize(s);
      merged.name.clear();
      merged.call_sign.clear();
    }
    int decoded = 0;
    for (const std::string& l : lines.value()) {
      const auto out = d.feed(l, now++);
      ASSERT_EQ(out.reject, Reject::kNone) << l;
      if (out.message) {
        ++decoded;
        merge_static(*out.message, merged);
      }
    }
    EXPECT_EQ(decoded, cls == AisClass::kA ? 1 : 2);
    EXPECT_EQ(merged, quantize(s)) << lines.value()[0];
  }
  // Type 19: position and static parts in one message.
  for (int i = 0; i < 500; ++i) {
    const PositionReport r = random_report(g, AisClass::kB);
    StaticVoyageData s = random_static(g, AisClass::kB);
    s.mmsi = r.mmsi;
    const auto lines = encode_extended_class_b(r, s);
    ASSERT_TRUE(lines.ok()) << lines.error().message();
    ASSERT_EQ(lines.value().size(), 1U);  // 312 bits = 52 characters
    AisMessage m;
    for (const std::string& l : lines.value()) {
      const auto out = d.feed(l, now++);
      ASSERT_EQ(out.reject, Reject::kNone) << l;
      if (out.message) m = *out.message;
    }
    ASSERT_EQ(m.type, 19);
    EXPECT_EQ(*m.position, quantize(r));
    StaticVoyageData merged;
    merge_static(m, merged);
    const StaticVoyageData q = quantize(s);
    EXPECT_EQ(merged.name, q.name);
    EXPECT_EQ(merged.ship_type, q.ship_type);
    EXPECT_EQ(merged.to_bow_m, q.to_bow_m);
    EXPECT_EQ(merged.to_stern_m, q.to_stern_m);
    EXPECT_EQ(merged.to_port_m, q.to_port_m);
    EXPECT_EQ(merged.to_starboard_m, q.to_starboard_m);
    EXPECT_EQ(merged.epfd_type, q.epfd_type);
  }
  const StaticVoyageData mismatch = random_static(g, AisClass::kB);
  const auto bad = encode_extended_class_b(random_report(g, AisClass::kB), mismatch);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().field, "StaticVoyageData.mmsi");
}

TEST(NmeaRoundTrip, TextIsCutAtAtAndTrailingSpacesStripped) {
  StaticVoyageData s;
  s.mmsi = 257000001;
  s.name = "AB@CD";
  s.call_sign = "X  ";
  s.destination = " LEADING";
  const StaticVoyageData q = quantize(s);
  EXPECT_EQ(q.name, "AB");
  EXPECT_EQ(q.call_sign, "X");
  EXPECT_EQ(q.destination, " LEADING");
  const auto lines = encode_static(s);
  ASSERT_TRUE(lines.ok());
  Decoder d;
  d.feed(lines.value()[0], 0);
  const auto out = d.feed(lines.value()[1], 0);
  ASSERT_TRUE(out.message);
  EXPECT_EQ(*out.message->static_data, q);
}

}  // namespace
}  // namespace alongside::nmea
