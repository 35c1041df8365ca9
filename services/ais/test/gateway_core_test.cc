// alongside::ais_gateway_core without sockets or DDS: option parsing (URLs, MMSI lists), the
// UTC-second refinement and replay re-timing, the log limiter, NMEA -> DDS (sequence numbers,
// times, filter, validation, static-data merging and republishing) and DDS -> NMEA (rate limit,
// the gateway's own echo, allow / deny, AIVDO for the own ship, type 5 vs 24 A/B, periodic static
// data), round trips through the real codec (common/nmea).
#include "services/ais/gateway_core.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/ais/validate.h"
#include "common/nmea/aivdm.h"
#include "services/ais/test/ais_samples.h"

namespace alongside::gateway {
namespace {

using alongside::testing::static_b;

constexpr std::int64_t kS = 1'000'000'000;

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::path(::testing::TempDir()) /
                 ("gateway_core_test_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

ais::PositionReport report(std::uint32_t mmsi, double lat = 63.45, double lon = 10.38) {
  ais::PositionReport r;
  r.mmsi = mmsi;
  r.navigation_status = 0;
  r.rate_of_turn_deg_per_min = 0.0;
  r.sog_kn = 12.3;
  r.latitude_deg = lat;
  r.longitude_deg = lon;
  r.cog_deg = 87.5;
  r.true_heading_deg = 88.0;
  r.utc_second = 30;
  r.manoeuvre_indicator = 1;
  return r;
}

/// Decodes sentences with the real decoder; every message they make.
std::vector<nmea::AisMessage> decode(const std::vector<std::string>& sentences) {
  nmea::Decoder dec;
  std::vector<nmea::AisMessage> out;
  for (const std::string& s : sentences) {
    nmea::Decoder::Outcome o = dec.feed(s, 0);
    EXPECT_EQ(o.reject, nmea::Reject::kNone) << s;
    if (o.message) out.push_back(*o.message);
  }
  return out;
}

nmea::AisMessage message_of(const ais::PositionReport& r) {
  const auto s = nmea::encode_position(r);
  EXPECT_TRUE(s.ok());
  const auto m = decode(s.value());
  EXPECT_EQ(m.size(), 1U);
  return m.front();
}

// ---- options -----------------------------------------------------------------------------------

TEST(GatewayEndpoint, AcceptsEveryForm) {
  const Endpoint u = parse_endpoint("--input", "udp://0.0.0.0:10110", false);
  EXPECT_EQ(u.scheme, Scheme::kUdp);
  EXPECT_EQ(u.host, "0.0.0.0");
  EXPECT_EQ(u.port, 10110);
  const Endpoint t = parse_endpoint("--input", "tcp://ais.example.org:5631", false);
  EXPECT_EQ(t.scheme, Scheme::kTcp);
  EXPECT_EQ(t.host, "ais.example.org");
  const Endpoint l = parse_endpoint("--output", "TCP-LISTEN://127.0.0.1:0", true);
  EXPECT_EQ(l.scheme, Scheme::kTcpListen);
  EXPECT_EQ(l.port, 0);
  const Endpoint v6 = parse_endpoint("--input", "udp://[::1]:2000", false);
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 2000);
  const auto f = temp_file("in.nmea", "!AIVDM\n");
  EXPECT_EQ(parse_endpoint("--input", "file://" + f.string(), false).path, f.string());
  EXPECT_EQ(parse_endpoint("--output", "file://out.nmea", true).path, "out.nmea");
}

TEST(GatewayEndpoint, RejectsBadValuesNamingOptionAndValue) {
  struct Case {
    const char* option;
    const char* value;
    bool output;
    const char* expect;
  };
  const Case cases[] = {
      {"--input", "udp:10110", false, "not a URL"},
      {"--input", "http://x:1", false, "unknown scheme 'http'"},
      {"--input", "udp://x:99999", false, "out of range"},
      {"--input", "udp://x:port", false, "not a number"},
      {"--input", "udp://x", false, "missing :PORT"},
      {"--input", "tcp://:10", false, "empty host"},
      {"--input", "tcp://h:0", false, "port 0 is only for listening"},
      {"--output", "udp://h:0", true, "port 0 is only for listening"},
      {"--output", "tcp://h:10", true, "not an output scheme"},
      {"--input", "file:///no/such/file.nmea", false, "no such file"},
      {"--output", "file:///no/such/dir/out.nmea", true, "does not exist"},
  };
  for (const Case& c : cases) {
    try {
      parse_endpoint(c.option, c.value, c.output);
      ADD_FAILURE() << c.value << " accepted";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.option), std::string::npos) << what;
      EXPECT_NE(what.find(c.value), std::string::npos) << what;
      EXPECT_NE(what.find(c.expect), std::string::npos) << what;
    }
  }
}

TEST(GatewayMmsiFilter, ListsFilesAndDenyWins) {
  const auto f = temp_file("allow.txt", "# fleet\n257000001, 257000002\n257000003 # the third\n");
  const MmsiFilter m =
      MmsiFilter::from_options({"@" + f.string(), "211000001,211000002"}, {"257000002"});
  EXPECT_TRUE(m.passes(257000001));
  EXPECT_FALSE(m.passes(257000002));  // in both: deny wins
  EXPECT_TRUE(m.passes(257000003));
  EXPECT_TRUE(m.passes(211000002));
  EXPECT_FALSE(m.passes(219000000));  // not allowed
  const MmsiFilter open = MmsiFilter::from_options({}, {"257000002"});
  EXPECT_TRUE(open.passes(219000000));
  EXPECT_FALSE(open.passes(257000002));
  const auto bad = temp_file("bad.txt", "257000001\n12345\n");
  try {
    (void)MmsiFilter::from_options({"@" + bad.string()}, {});
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--allow-mmsi"), std::string::npos) << what;
    EXPECT_NE(what.find("line 2"), std::string::npos) << what;
    EXPECT_NE(what.find("'12345'"), std::string::npos) << what;
  }
  EXPECT_THROW((void)MmsiFilter::from_options({}, {"25700000x"}), ConfigError);
  EXPECT_THROW((void)MmsiFilter::from_options({"@/no/such/list"}, {}), ConfigError);
}

// ---- times -------------------------------------------------------------------------------------

TEST(GatewayUtcSecond, Table) {
  // 1000 s since the epoch is second 40 of its minute.
  const std::int64_t t = 1000 * kS + 300'000'000;
  struct Case {
    std::int64_t ref;
    int utc;
    int max_s;
    std::int64_t expect;
  };
  const Case cases[] = {
      {t, 40, 10, 1000 * kS},                        // same second: its start
      {t, 38, 10, 998 * kS},                         // 2 s before: second 38
      {t, 30, 10, 990 * kS},                         // 10 s: the bound, still refined
      {t, 29, 10, t},                                // 11 s: ambiguous, kept
      {t, 41, 10, t},                                // "59 s before": a wrong clock, kept
      {t, 60, 10, t},                                // n/a
      {t, 63, 10, t},                                // inoperative
      {t, 38, 0, t},                                 // off
      {1205 * kS + 700'000'000, 58, 10, 1198 * kS},  // across the minute: 7 s
  };
  for (const Case& c : cases) {
    EXPECT_EQ(refine_with_utc_second(c.ref, static_cast<std::uint8_t>(c.utc), c.max_s), c.expect)
        << "utc " << c.utc << " max " << c.max_s;
  }
}

TEST(GatewayUtcSecond, ReplayedFileIsRefinedInRecordedTimeThenShifted) {
  // Recorded at 1000.3 s (second 40), UTC second 38: the fix was at 998 s recorded time; the
  // file re-timed by +5000.7 s puts it at 5998.7 s. Refining the re-timed instant instead would
  // match the UTC second against the wrong clock.
  Inbound in(InboundOptions{});
  InputCounters c;
  ais::PositionReport a = report(257000001);
  a.utc_second = 38;
  const std::int64_t recorded = 1000 * kS + 300'000'000;
  const std::int64_t shift = 5000 * kS + 700'000'000;
  const InboundResult r = in.handle(message_of(a), recorded, recorded + shift, c, shift);
  ASSERT_TRUE(r.position);
  EXPECT_EQ(r.position->source_time_ns, 998 * kS + shift);
  // No recorded time (refine false): the re-timed instant as it is.
  const InboundResult u = in.handle(message_of(a), recorded + shift, recorded + shift, c, 0, false);
  ASSERT_TRUE(u.position);
  EXPECT_EQ(u.position->source_time_ns, recorded + shift);
}

TEST(GatewayReplayTimeline, KeepsRecordedOffsetsFromTheFirstLineAndContinuesOnLoop) {
  ReplayTimeline tl(1 * kS);
  const std::int64_t now0 = 5'000 * kS;
  // Tagged lines 100 s, 102 s (a two-part message: both parts tagged alike), 105 s.
  EXPECT_EQ(tl.due(tl.recorded_time(100 * kS, true), now0), now0);
  EXPECT_EQ(tl.due(tl.recorded_time(102 * kS, true), now0 + 1), now0 + 2 * kS);
  EXPECT_EQ(tl.due(tl.recorded_time(std::nullopt, false), now0 + 2), now0 + 2 * kS);  // part 2
  EXPECT_EQ(tl.due(tl.recorded_time(105 * kS, true), now0 + 3), now0 + 5 * kS);
  ASSERT_TRUE(tl.offset_ns());
  EXPECT_EQ(*tl.offset_ns(), now0 - 100 * kS);
  // Loop: the first line again comes one interval after the last.
  tl.restart();
  EXPECT_EQ(tl.due(tl.recorded_time(100 * kS, true), 0), now0 + 6 * kS);
  EXPECT_EQ(tl.due(tl.recorded_time(102 * kS, true), 0), now0 + 8 * kS);

  // Untagged: one message per interval, continuation parts at the same time.
  ReplayTimeline plain(2 * kS);
  EXPECT_EQ(plain.due(plain.recorded_time(std::nullopt, true), now0), now0);
  EXPECT_EQ(plain.due(plain.recorded_time(std::nullopt, true), 0), now0 + 2 * kS);
  EXPECT_EQ(plain.due(plain.recorded_time(std::nullopt, false), 0), now0 + 2 * kS);
  EXPECT_EQ(plain.due(plain.recorded_time(std::nullopt, true), 0), now0 + 4 * kS);
}

TEST(GatewayLogLimiter, FirstAtOnceThenOncePerPeriodWithTheCount) {
  LogLimiter l(10 * kS);
  ASSERT_TRUE(l.should_log("0/bad_checksum", 0));
  EXPECT_EQ(*l.should_log("0/bad_fill_bits", 1), 0U);  // another key: its own first
  for (int i = 1; i <= 5; ++i) EXPECT_FALSE(l.should_log("0/bad_checksum", i * kS));
  const auto again = l.should_log("0/bad_checksum", 10 * kS);
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, 5U);
  EXPECT_FALSE(l.should_log("0/bad_checksum", 11 * kS));
}

// ---- NMEA -> DDS -------------------------------------------------------------------------------

TEST(GatewayInbound, SequenceNumbersPerMmsiRefinedTimesFilterAndValidation) {
  InboundOptions o;
  o.filter = MmsiFilter::from_options({}, {"257000009"});
  Inbound in(o);
  InputCounters c;
  const std::int64_t t = 1000 * kS + 300'000'000;  // second 40
  ais::PositionReport a = report(257000001);
  a.utc_second = 38;
  for (std::uint64_t k = 0; k < 3; ++k) {
    const InboundResult r = in.handle(message_of(a), t, t, c);
    ASSERT_TRUE(r.position);
    EXPECT_EQ(r.position->sequence_number, k);
    EXPECT_EQ(r.position->source_time_ns, 998 * kS);  // the fix's whole second
    EXPECT_EQ(r.position->mmsi, 257000001U);
    // The published values are what AIS carried: the report quantized.
    ais::PositionReport q = nmea::quantize(a);
    q.sequence_number = k;
    q.source_time_ns = r.position->source_time_ns;
    EXPECT_EQ(*r.position, q);
  }
  const InboundResult b = in.handle(message_of(report(257000002)), t, t, c);
  ASSERT_TRUE(b.position);
  EXPECT_EQ(b.position->sequence_number, 0U);  // its own count
  const InboundResult denied = in.handle(message_of(report(257000009)), t, t, c);
  EXPECT_FALSE(denied.position);
  EXPECT_EQ(denied.dropped, "filtered");
  // An absurd value the decoder let through (or a message built by hand) fails validate().
  nmea::AisMessage bad = message_of(report(257000003));
  bad.position->latitude_deg = 95.0;
  const InboundResult inv = in.handle(bad, t, t, c);
  EXPECT_FALSE(inv.position);
  EXPECT_NE(inv.dropped.find("latitude_deg"), std::string::npos) << inv.dropped;
  EXPECT_EQ(c.positions, 4U);
  EXPECT_EQ(c.filtered, 1U);
  EXPECT_EQ(c.invalid, 1U);
  // The failed one did not use up a sequence number.
  const InboundResult next = in.handle(message_of(report(257000003)), t, t, c);
  ASSERT_TRUE(next.position);
  EXPECT_EQ(next.position->sequence_number, 0U);
  EXPECT_TRUE(in.echo().is_echo(*next.position));
}

TEST(GatewayInbound, MergesType24PartsPublishesOnChangeAndRepublishes) {
  InboundOptions o;
  o.static_republish_ns = 60 * kS;
  Inbound in(o);
  InputCounters c;
  const auto sentences = nmea::encode_static(static_b(338000001));
  ASSERT_TRUE(sentences.ok());
  const std::vector<nmea::AisMessage> parts = decode(sentences.value());
  ASSERT_EQ(parts.size(), 2U);  // 24 A, 24 B
  const InboundResult ra = in.handle(parts[0], 10 * kS, 10 * kS, c);
  ASSERT_TRUE(ra.static_data);
  EXPECT_EQ(ra.static_data->name, "BRAVO");
  EXPECT_TRUE(ra.static_data->call_sign.empty());
  EXPECT_EQ(ra.static_data->sequence_number, 0U);
  const InboundResult rb = in.handle(parts[1], 11 * kS, 11 * kS, c);
  ASSERT_TRUE(rb.static_data);
  EXPECT_EQ(rb.static_data->sequence_number, 1U);
  ais::StaticVoyageData want = static_b(338000001);
  want.sequence_number = 1;
  want.source_time_ns = 11 * kS;
  EXPECT_EQ(*rb.static_data, want);
  EXPECT_TRUE(ais::validate(*rb.static_data).ok());
  // The same parts again: nothing new, nothing published.
  EXPECT_FALSE(in.handle(parts[0], 20 * kS, 20 * kS, c).static_data);
  EXPECT_FALSE(in.handle(parts[1], 21 * kS, 21 * kS, c).static_data);
  EXPECT_EQ(c.static_parts, 4U);
  EXPECT_EQ(c.statics, 2U);
  // Republished once the interval has passed since the last publication, stamped now.
  EXPECT_TRUE(in.due_statics(70 * kS).empty());
  const auto due = in.due_statics(71 * kS);
  ASSERT_EQ(due.size(), 1U);
  EXPECT_EQ(due[0].name, "BRAVO");
  EXPECT_EQ(due[0].call_sign, "LB1234");
  EXPECT_EQ(due[0].sequence_number, 2U);
  EXPECT_EQ(due[0].source_time_ns, 71 * kS);
  EXPECT_TRUE(in.due_statics(72 * kS).empty());
  EXPECT_TRUE(in.echo().is_echo(due[0]));
}

// ---- DDS -> NMEA -------------------------------------------------------------------------------

TEST(GatewayOutbound, RateLimitPerMmsiAllowDenyAndRoundTrip) {
  OutboundOptions o;
  o.rate_limit_ns = 2 * kS;
  o.filter = MmsiFilter::from_options({}, {"257000009"});
  Outbound out(o, nullptr);
  ais::PositionReport a = report(257000001);
  const auto s0 = out.on_position(a, 100 * kS);
  ASSERT_EQ(s0.size(), 1U);
  EXPECT_EQ(s0[0].rfind("!AIVDM,1,1,", 0), 0U) << s0[0];
  EXPECT_TRUE(out.on_position(a, 101 * kS).empty());                   // inside 2 s
  EXPECT_EQ(out.on_position(report(257000002), 101 * kS).size(), 1U);  // another MMSI
  EXPECT_EQ(out.on_position(a, 102 * kS).size(), 1U);
  EXPECT_TRUE(out.on_position(report(257000009), 103 * kS).empty());  // denied
  EXPECT_EQ(out.counters().rate_limited, 1U);
  EXPECT_EQ(out.counters().filtered, 1U);
  EXPECT_EQ(out.counters().messages_out, 3U);
  // What goes out decodes to the report at AIS resolution.
  const auto back = decode(s0);
  ASSERT_EQ(back.size(), 1U);
  ASSERT_TRUE(back[0].position);
  ais::PositionReport got = *back[0].position;
  ais::PositionReport q = nmea::quantize(a);
  got.sequence_number = q.sequence_number;
  got.source_time_ns = q.source_time_ns;
  EXPECT_EQ(got, q);
  // An invalid report is counted, not sent.
  ais::PositionReport bad = report(257000003);
  bad.sog_kn = std::nan("");
  EXPECT_TRUE(out.on_position(bad, 200 * kS).empty());
  EXPECT_EQ(out.counters().invalid, 1U);
  EXPECT_NE(out.last_error().find("sog_kn"), std::string::npos) << out.last_error();
}

TEST(GatewayOutbound, DoesNotEchoWhatTheGatewayPublished) {
  Inbound in(InboundOptions{});
  Outbound out(OutboundOptions{}, &in.echo());
  InputCounters c;
  const InboundResult r = in.handle(message_of(report(257000001)), 50 * kS, 50 * kS, c);
  ASSERT_TRUE(r.position);
  EXPECT_TRUE(out.on_position(*r.position, 50 * kS).empty());  // our own sample
  EXPECT_EQ(out.counters().echo_skipped, 1U);
  // The same ship from another publisher (another sequence number / time) does go out.
  ais::PositionReport other = *r.position;
  other.sequence_number = 77;
  EXPECT_EQ(out.on_position(other, 51 * kS).size(), 1U);
}

TEST(GatewayOutbound, OwnShipAsAivdoStaticTypesAndPeriodicStatic) {
  OutboundOptions o;
  o.own_mmsi = 257000002;
  o.static_interval_ns = 360 * kS;
  Outbound out(o, nullptr);
  ais::OwnShipState own;
  own.position = report(257000002);
  const auto s = out.on_own_ship(own, 0);
  ASSERT_EQ(s.size(), 1U);
  EXPECT_EQ(s[0].rfind("!AIVDO,", 0), 0U) << s[0];
  ais::OwnShipState stranger;
  stranger.position = report(257000005);
  EXPECT_TRUE(out.on_own_ship(stranger, 0).empty());  // only --own-mmsi
  EXPECT_EQ(out.counters().own_states_in, 1U);

  ais::StaticVoyageData a;
  a.mmsi = 257000001;
  a.name = "ALONGSIDE LEADER";
  a.call_sign = "LEADER1";
  a.ship_type = 90;
  a.to_bow_m = 34;
  a.to_stern_m = 34;
  a.to_port_m = 6;
  a.to_starboard_m = 6;
  a.epfd_type = 1;
  const auto five = out.on_static(a, 0);
  ASSERT_EQ(five.size(), 2U);  // type 5: two sentences
  EXPECT_EQ(five[0].rfind("!AIVDM,2,1,", 0), 0U) << five[0];
  const auto back = decode(five);
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].type, 5);
  ais::StaticVoyageData merged;
  nmea::merge_static(back[0], merged);
  EXPECT_EQ(merged.name, a.name);
  EXPECT_EQ(merged.call_sign, a.call_sign);
  EXPECT_EQ(merged.to_bow_m, a.to_bow_m);
  const auto b = out.on_static(static_b(338000001), 1 * kS);
  ASSERT_EQ(b.size(), 2U);  // 24 A and 24 B, one sentence each
  EXPECT_EQ(b[0].rfind("!AIVDM,1,1,", 0), 0U) << b[0];
  EXPECT_EQ(decode(b).size(), 2U);
  // Unchanged static data is not sent again on receipt, only on its period.
  EXPECT_TRUE(out.on_static(a, 2 * kS).empty());
  EXPECT_TRUE(out.due(359 * kS).empty());
  const auto due = out.due(361 * kS);
  EXPECT_EQ(due.size(), 4U);  // both ships
  EXPECT_TRUE(out.due(362 * kS).empty());
  // The own ship's static data goes out as AIVDO.
  ais::StaticVoyageData mine = a;
  mine.mmsi = 257000002;
  const auto mine_s = out.on_static(mine, 400 * kS);
  ASSERT_FALSE(mine_s.empty());
  EXPECT_EQ(mine_s[0].rfind("!AIVDO,", 0), 0U) << mine_s[0];
}

}  // namespace
}  // namespace alongside::gateway
