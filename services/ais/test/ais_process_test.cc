// alongside-ais as a real process on a test-unique DDS domain, real sockets on the loopback,
// real Fast DDS readers and writers in this test; every wait has a deadline.
//   - NMEA in over UDP and TCP (a tcp-listen input), good sentences mixed with bad ones: the
//     good ones come out on DDS as PositionReport / StaticVoyageData with the sent values (at AIS
//     resolution), per-MMSI sequence numbers, tag-block or receive times, 24 A + 24 B merged;
//     every bad one is counted under its reason for its input (--stats-out).
//   - The fleet on DDS out as NMEA over UDP and TCP (a tcp-listen output), decoded again by
//     gpsd's gpsdecode: every field agrees with what was published; the own ship as AIVDO; the
//     denied MMSI never appears; the rate limit counts.
//   - Bad options: exit 1 with a message naming the option and the value.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/nmea/aivdm.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/ais/test/ais_samples.h"
#include "services/ais/test/ais_test_util.h"
#include "tests/common/test_domain.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using testing::Process;
using testing::static_b;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticWriter = dds::Writer<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;
using OwnStateWriter = dds::Writer<dds::OwnShipState, dds::OwnShipStatePubSubType>;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "ais_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

dds::ParticipantOptions participant_options() {
  dds::ParticipantOptions po;
  po.domain_id = testing::test_domain();
  po.profiles_file = ALONGSIDE_PROFILES_FILE;
  return po;
}

ais::PositionReport class_a(std::uint32_t mmsi, double sog_kn) {
  ais::PositionReport r;
  r.mmsi = mmsi;
  r.navigation_status = 0;
  r.rate_of_turn_deg_per_min = 10.0;
  r.sog_kn = sog_kn;
  r.latitude_deg = 63.4512345;
  r.longitude_deg = 10.3812345;
  r.cog_deg = 28.6;
  r.true_heading_deg = 29.0;
  r.utc_second = 60;  // n/a: no UTC-second refinement, the stamp is the tag / receive time
  r.manoeuvre_indicator = 1;
  return r;
}

ais::PositionReport class_b(std::uint32_t mmsi) {
  ais::PositionReport r;
  r.mmsi = mmsi;
  r.ais_class = ais::AisClass::kB;
  r.sog_kn = 5.4;
  r.latitude_deg = 63.4401;
  r.longitude_deg = 10.3502;
  r.cog_deg = 181.3;
  r.true_heading_deg = 180.0;
  r.utc_second = 42;
  return r;
}

ais::StaticVoyageData static_a(std::uint32_t mmsi) {
  ais::StaticVoyageData d;
  d.mmsi = mmsi;
  d.imo = 9074729;
  d.call_sign = "LEADER1";
  d.name = "ALONGSIDE LEADER";
  d.ship_type = 90;
  d.to_bow_m = 80;
  d.to_stern_m = 79;
  d.to_port_m = 14;
  d.to_starboard_m = 14;
  d.epfd_type = 1;
  d.eta_month = 12;
  d.eta_day = 24;
  d.eta_hour = 18;
  d.eta_minute = 30;
  d.draught_m = 8.4;
  d.destination = "TRONDHEIM";
  return d;
}

std::string one(const ais::Result<std::vector<std::string>>& s) {
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.value().size(), 1U);
  return s.value().front();
}

/// The sentence with one character replaced (at `pos` from the '!'), checksum recomputed.
std::string altered(const std::string& sentence, std::size_t pos, char c) {
  std::string body = sentence.substr(1, sentence.find('*') - 1);
  body[pos - 1] = c;
  return testing::with_checksum(body);
}

/// What the DDS readers heard.
struct Heard {
  std::mutex mutex;
  std::map<std::uint32_t, std::vector<ais::PositionReport>> positions;
  std::map<std::uint32_t, std::vector<ais::StaticVoyageData>> statics;
  std::uint64_t invalid = 0;
  std::size_t count(std::uint32_t mmsi) {
    std::lock_guard<std::mutex> lock(mutex);
    return positions.count(mmsi) ? positions[mmsi].size() : 0;
  }
  std::size_t static_count(std::uint32_t mmsi) {
    std::lock_guard<std::mutex> lock(mutex);
    return statics.count(mmsi) ? statics[mmsi].size() : 0;
  }
  /// A reader callback that files every PositionReport by MMSI (and counts invalid ones).
  PositionReader::Callback on_position() {
    return PositionReader::Callback([this](const dds::PositionReport& m) {
      const ais::PositionReport p = dds::to_plain(m);
      std::lock_guard<std::mutex> lock(mutex);
      if (!ais::validate(p)) ++invalid;
      positions[p.mmsi].push_back(p);
    });
  }
};

/// Waits until the gateway's writers have matched this test's readers (its --stats-out says so):
/// a best-effort writer sends only to readers it has matched, whatever the reader side sees.
bool gateway_matched(const fs::path& stats, bool statics) {
  return testing::wait_until(
      [&] {
        const std::optional<nlohmann::json> st = testing::last_stats(stats);
        return st && st->at("dds").at("position_readers").get<int>() >= 1 &&
               (!statics || st->at("dds").at("static_readers").get<int>() >= 1);
      },
      20s);
}

std::uint64_t reject(const nlohmann::json& input, const char* reason) {
  return input.at("rejects").at(reason).get<std::uint64_t>();
}

TEST(AisGatewayProcess, UdpAndTcpInputsPublishOnDdsAndCountEveryBadSentenceByReason) {
  const fs::path dir = scratch("inputs");
  dds::Participant participant(participant_options());
  Heard heard;
  PositionReader reports(participant, "alongside/position_report", "fleet_position_report_reader",
                         heard.on_position());
  StaticReader statics(participant, "alongside/static_voyage_data", "static_voyage_data_reader",
                       StaticReader::Callback([&heard](const dds::StaticVoyageData& m) {
                         const ais::StaticVoyageData d = dds::to_plain(m);
                         std::lock_guard<std::mutex> lock(heard.mutex);
                         if (!ais::validate(d)) ++heard.invalid;
                         heard.statics[d.mmsi].push_back(d);
                       }));
  const fs::path stats = dir / "stats.jsonl";
  Process gw(
      {ALONGSIDE_AIS_BIN, "--input", "udp://127.0.0.1:0", "--input", "tcp-listen://127.0.0.1:0",
       "--domain", std::to_string(testing::test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE,
       "--stats-out", stats.string(), "--status-period-s", "0.2", "--fragment-timeout-s", "0.5"},
      dir / "gw");
  const std::optional<int> udp_port = testing::logged_port(gw, "udp://127.0.0.1:0", 20s);
  const std::optional<int> tcp_port = testing::logged_port(gw, "tcp-listen://127.0.0.1:0", 20s);
  ASSERT_TRUE(udp_port && tcp_port) << gw.stderr_text();
  ASSERT_TRUE(reports.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(statics.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(gateway_matched(stats, true)) << gw.stderr_text();
  // QoS: the gateway's reports (ais_traffic_writer, 10 s deadline) reach a follower only on its
  // AIS leader link (ais_leader_position_report_reader, 12 s), never on the 200 ms fleet link.
  PositionReader ais_leader(participant, "alongside/position_report",
                            "ais_leader_position_report_reader");
  PositionReader fleet_leader(participant, "alongside/position_report", "position_report_reader");
  EXPECT_TRUE(ais_leader.wait_for_match(20s));
  EXPECT_TRUE(fleet_leader.wait_for(
      [](const dds::LinkStats& l) { return l.incompatible_qos.load() >= 1; }, 20s));
  EXPECT_EQ(fleet_leader.stats().matched.load(), 0);

  // ---- UDP: one datagram of good and bad lines, then half a type 5 ----
  const ais::PositionReport a1 = class_a(257100001, 12.3);
  const std::string good_a1 = one(nmea::encode_position(a1));
  std::string bad_checksum = good_a1;
  bad_checksum.back() = bad_checksum.back() == '0' ? '1' : '0';
  const std::string bad_char = altered(good_a1, 20, 'x');  // 'x' is outside the armoring
  const auto b24 = nmea::encode_static(static_b(338100001));
  ASSERT_TRUE(b24.ok());
  ASSERT_EQ(b24.value().size(), 2U);
  const auto five = nmea::encode_static(static_a(257100003));
  ASSERT_TRUE(five.ok());
  ASSERT_EQ(five.value().size(), 2U);
  const int udp = ::socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in to = testing::loopback(*udp_port);
  const auto send_udp = [&](const std::string& d) {
    ASSERT_EQ(
        ::sendto(udp, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)),
        static_cast<ssize_t>(d.size()));
  };
  const std::int64_t before_udp_ns = wall_ns();
  send_udp(bad_checksum + "\r\n" + good_a1 + "\r\n" + bad_char + "\r\n" + b24.value()[0] + "\r\n" +
           b24.value()[1] + "\r\n");
  send_udp(five.value()[0] + "\r\n");  // part 2 never comes: fragment_timeout
  ASSERT_TRUE(testing::wait_until([&] { return heard.count(257100001) >= 1; }, 10s))
      << gw.stderr_text();
  const std::int64_t after_udp_ns = wall_ns();

  // ---- TCP: a client of the tcp-listen input ----
  const int tcp = testing::tcp_connect(*tcp_port);
  ASSERT_GE(tcp, 0);
  const ais::PositionReport a2 = class_a(257100002, 7.0);
  const ais::PositionReport a2b = class_a(257100002, 7.5);
  const std::string good_a2 = one(nmea::encode_position(a2));
  const std::string fill7 =
      testing::with_checksum(good_a2.substr(1, good_a2.rfind(',') - 1) + ",7");
  const std::string gga =
      "$" + std::string("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,") + "*" +
      testing::nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
  const std::string heading400 = testing::type1_raw(257100004, 400);
  constexpr std::int64_t kTagS = 1'700'000'000;
  ASSERT_TRUE(testing::send_all(tcp, testing::tagged(kTagS, good_a2) + "\r\n" + fill7 + "\r\n" +
                                         gga + "\r\n" + heading400 + "\r\n" +
                                         one(nmea::encode_position(a2b)) + "\n"));
  ASSERT_TRUE(testing::wait_until([&] { return heard.count(257100002) >= 2; }, 10s))
      << gw.stderr_text();
  ASSERT_TRUE(testing::wait_until([&] { return heard.static_count(338100001) >= 2; }, 10s))
      << gw.stderr_text();

  // ---- the counters, per input and reason ----
  std::optional<nlohmann::json> st;
  const bool counted = testing::wait_until(
      [&] {
        st = testing::last_stats(stats);
        return st && reject(st->at("inputs")[0], "fragment_timeout") == 1 &&
               st->at("inputs")[1].at("positions") == 2;
      },
      10s);
  ASSERT_TRUE(counted) << (st ? st->dump(2) : "no stats") << gw.stderr_text();
  const nlohmann::json& in_udp = st->at("inputs")[0];
  const nlohmann::json& in_tcp = st->at("inputs")[1];
  EXPECT_EQ(in_udp.at("lines"), 6);
  EXPECT_EQ(in_udp.at("positions"), 1);
  EXPECT_EQ(in_udp.at("statics"), 2);  // 24 A (name), then 24 B (the rest): two changes
  EXPECT_EQ(in_udp.at("static_parts"), 2);
  EXPECT_EQ(reject(in_udp, "bad_checksum"), 1U);
  EXPECT_EQ(reject(in_udp, "invalid_character"), 1U);
  EXPECT_EQ(reject(in_udp, "fragment_timeout"), 1U);
  EXPECT_EQ(in_tcp.at("lines"), 5);
  EXPECT_EQ(in_tcp.at("connections"), 1);
  EXPECT_EQ(reject(in_tcp, "bad_fill_bits"), 1U);
  EXPECT_EQ(reject(in_tcp, "not_ais"), 1U);
  EXPECT_EQ(reject(in_tcp, "bad_field_value"), 1U);
  EXPECT_EQ(reject(in_tcp, "bad_checksum"), 0U);
  std::uint64_t total_udp = 0, total_tcp = 0;
  for (const auto& [k, v] : in_udp.at("rejects").items()) total_udp += v.get<std::uint64_t>();
  for (const auto& [k, v] : in_tcp.at("rejects").items()) total_tcp += v.get<std::uint64_t>();
  EXPECT_EQ(total_udp, 3U) << in_udp.dump(2);
  EXPECT_EQ(total_tcp, 3U) << in_tcp.dump(2);
  // Logged at a limited rate: one line per reason so far.
  EXPECT_NE(gw.stderr_text().find("reason=bad_checksum count=1"), std::string::npos);
  EXPECT_NE(gw.stderr_text().find("reason=fragment_timeout"), std::string::npos);

  // ---- the values ----
  {
    std::lock_guard<std::mutex> lock(heard.mutex);
    EXPECT_EQ(heard.invalid, 0U);
    EXPECT_EQ(heard.positions.count(257100004), 0U);  // heading 400: dropped
    EXPECT_EQ(heard.statics.count(257100003), 0U);    // half a type 5: dropped
    ASSERT_EQ(heard.positions[257100001].size(), 1U);
    ais::PositionReport got = heard.positions[257100001][0];
    ais::PositionReport want = nmea::quantize(a1);
    EXPECT_EQ(got.sequence_number, 0U);
    // Stamped at receipt (no tag block, UTC second n/a), on the wall clock.
    EXPECT_GE(got.source_time_ns, before_udp_ns - 50'000'000);
    EXPECT_LE(got.source_time_ns, after_udp_ns + 50'000'000);
    want.source_time_ns = got.source_time_ns;
    EXPECT_EQ(got, want);
    ASSERT_EQ(heard.positions[257100002].size(), 2U);
    const ais::PositionReport& t0 = heard.positions[257100002][0];
    const ais::PositionReport& t1 = heard.positions[257100002][1];
    EXPECT_EQ(t0.source_time_ns, kTagS * 1'000'000'000);  // the tag block's c:
    EXPECT_EQ(t0.sequence_number, 0U);
    EXPECT_EQ(t1.sequence_number, 1U);  // got through after three bad lines
    EXPECT_NEAR(t0.sog_kn, 7.0, 1e-9);
    EXPECT_NEAR(t1.sog_kn, 7.5, 1e-9);
    // 24 A then 24 B: the second publication has both parts.
    const ais::StaticVoyageData& d = heard.statics[338100001].back();
    ais::StaticVoyageData want_d = static_b(338100001);
    want_d.sequence_number = d.sequence_number;
    want_d.source_time_ns = d.source_time_ns;
    EXPECT_EQ(d, want_d);
    EXPECT_EQ(d.sequence_number, 1U);
    EXPECT_EQ(heard.statics[338100001].front().name, "BRAVO");
  }

  ::close(tcp);
  ::close(udp);
  gw.signal(SIGTERM);
  const std::optional<int> code = gw.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM";
  EXPECT_EQ(*code, 0) << gw.stderr_text();
  EXPECT_NE(gw.stderr_text().find("stopped reason=signal"), std::string::npos);
  const std::optional<nlohmann::json> fin = testing::last_stats(stats);
  ASSERT_TRUE(fin);
  EXPECT_TRUE(fin->at("final").get<bool>());
}

// ---- DDS -> NMEA -> gpsdecode -------------------------------------------------------------------

/// Lines read from a UDP socket and a TCP connection on threads.
struct Collected {
  std::mutex mutex;
  std::string udp, tcp;
};

std::vector<nlohmann::json> gpsdecode(const fs::path& nmea_file) {
  std::vector<nlohmann::json> out;
  const std::string cmd = "gpsdecode -j < '" + nmea_file.string() + "' 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  std::string text;
  while (std::fgets(buf, sizeof(buf), p) != nullptr) text += buf;
  ::pclose(p);
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line.front() != '{') continue;
    out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

/// The decoded messages of `mmsi` and `type`.
std::vector<nlohmann::json> of(const std::vector<nlohmann::json>& all, std::uint32_t mmsi,
                               int type) {
  std::vector<nlohmann::json> out;
  for (const auto& j : all) {
    if (j.value("mmsi", 0U) == mmsi && j.value("type", 0) == type) out.push_back(j);
  }
  return out;
}

/// gpsd's scaled fields against a quantized report.
void expect_position(const nlohmann::json& j, const ais::PositionReport& q, const char* where) {
  SCOPED_TRACE(std::string(where) + ": " + j.dump());
  EXPECT_NEAR(j.at("lat").get<double>(), q.latitude_deg, 1.1e-6);
  EXPECT_NEAR(j.at("lon").get<double>(), q.longitude_deg, 1.1e-6);
  EXPECT_NEAR(j.at("speed").get<double>(), q.sog_kn, 1e-6);
  EXPECT_NEAR(j.at("course").get<double>(), q.cog_deg, 1e-6);
  EXPECT_EQ(j.at("heading").get<int>(), static_cast<int>(q.true_heading_deg));
  EXPECT_EQ(j.at("second").get<int>(), q.utc_second);
}

TEST(AisGatewayProcess, FleetOnDdsGoesOutAsNmeaOverUdpAndTcpAndGpsdecodeAgrees) {
  ASSERT_EQ(std::system("command -v gpsdecode > /dev/null"), 0)
      << "gpsdecode not found (Debian package gpsd-clients)";
  const fs::path dir = scratch("outputs");
  // The UDP receiver first: its port goes on the gateway's command line.
  const int udp = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in at = testing::loopback(0);
  ASSERT_EQ(::bind(udp, reinterpret_cast<const sockaddr*>(&at), sizeof(at)), 0);
  socklen_t len = sizeof(at);
  ::getsockname(udp, reinterpret_cast<sockaddr*>(&at), &len);
  const int udp_port = ntohs(at.sin_port);
  timeval tv{0, 100'000};
  ::setsockopt(udp, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));

  dds::Participant participant(participant_options());
  PositionWriter leader_out(participant, "alongside/position_report", "position_report_writer");
  PositionWriter traffic_out(participant, "alongside/position_report", "ais_traffic_writer");
  StaticWriter static_out(participant, "alongside/static_voyage_data", "static_voyage_data_writer");
  OwnStateWriter own_out(participant, "alongside/own_ship_state", "own_ship_state_writer");

  const fs::path stats = dir / "stats.jsonl";
  const std::string udp_url = "udp://127.0.0.1:" + std::to_string(udp_port);
  Process gw({ALONGSIDE_AIS_BIN,
              "--output",
              udp_url,
              "--output",
              "tcp-listen://127.0.0.1:0",
              "--own-mmsi",
              "257000002",
              "--deny-mmsi",
              "257000099",
              "--output-rate-limit-s",
              "0.5",
              "--domain",
              std::to_string(testing::test_domain()),
              "--profiles",
              ALONGSIDE_PROFILES_FILE,
              "--stats-out",
              stats.string(),
              "--status-period-s",
              "0.2",
              "--output",
              "file://" + (dir / "out.nmea").string()},
             dir / "gw");
  const std::optional<int> tcp_port = testing::logged_port(gw, "tcp-listen://127.0.0.1:0", 20s);
  ASSERT_TRUE(tcp_port) << gw.stderr_text();
  const int tcp = testing::tcp_connect(*tcp_port);
  ASSERT_GE(tcp, 0);
  ::setsockopt(tcp, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  ASSERT_TRUE(leader_out.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(traffic_out.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(static_out.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(own_out.wait_for_match(20s)) << gw.stderr_text();

  Collected got;
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    char buf[65536];
    while (!stop) {
      const ssize_t u = ::recv(udp, buf, sizeof(buf), 0);
      if (u > 0) {
        std::lock_guard<std::mutex> lock(got.mutex);
        got.udp.append(buf, static_cast<std::size_t>(u));
      }
      const ssize_t t = ::recv(tcp, buf, sizeof(buf), MSG_DONTWAIT);
      if (t > 0) {
        std::lock_guard<std::mutex> lock(got.mutex);
        got.tcp.append(buf, static_cast<std::size_t>(t));
      }
    }
  });

  const ais::PositionReport leader = class_a(257000001, 12.3);
  ais::PositionReport leader_stamped = leader;
  leader_stamped.utc_second = 15;
  const ais::PositionReport bravo = class_b(338000003);
  ais::OwnShipState own;
  own.position = class_a(257000002, 11.9);
  own.position.latitude_deg = 63.4509;
  own.position.utc_second = 16;
  own.linear_velocity_valid = true;
  own.surge_mps = 6.1;
  ais::PositionReport denied = class_a(257000099, 3.0);
  ASSERT_TRUE(static_out.write(dds::to_dds(static_a(257000001))));
  ASSERT_TRUE(static_out.write(dds::to_dds(static_b(338000003))));
  // 10 Hz for up to 10 s, until both streams hold every kind of message.
  const auto has_all = [&](const std::string& text) {
    return text.find("!AIVDO") != std::string::npos && text.find("!AIVDM,2,2") != std::string::npos;
  };
  std::uint64_t k = 0;
  const auto end = std::chrono::steady_clock::now() + 10s;
  bool complete = false;
  while (std::chrono::steady_clock::now() < end) {
    ais::PositionReport l = leader_stamped, b = bravo, d = denied;
    l.sequence_number = b.sequence_number = d.sequence_number = k;
    l.source_time_ns = b.source_time_ns = d.source_time_ns = own.position.source_time_ns =
        wall_ns();
    own.position.sequence_number = k;
    ASSERT_TRUE(leader_out.write(dds::to_dds(l)));
    ASSERT_TRUE(traffic_out.write(dds::to_dds(b)));
    ASSERT_TRUE(leader_out.write(dds::to_dds(d)));
    ASSERT_TRUE(own_out.write(dds::to_dds(own)));
    ++k;
    std::this_thread::sleep_for(100ms);  // the publisher's 10 Hz period, not a wait
    std::lock_guard<std::mutex> lock(got.mutex);
    if (k >= 15 && has_all(got.udp) && has_all(got.tcp)) {
      complete = true;
      break;
    }
  }
  stop = true;
  reader.join();
  ASSERT_TRUE(complete) << "udp:\n" << got.udp << "\ntcp:\n" << got.tcp << gw.stderr_text();

  // The file output: the same sentences, one a line (LF), flushed as they go.
  std::string file_text;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        std::ifstream in(dir / "out.nmea");
        std::stringstream ss;
        ss << in.rdbuf();
        file_text = ss.str();
        return has_all(file_text);
      },
      5s))
      << file_text;
  EXPECT_EQ(file_text.find('\r'), std::string::npos);
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"udp", got.udp},
                                   std::pair<std::string, std::string>{"tcp", got.tcp},
                                   std::pair<std::string, std::string>{"file", file_text}}) {
    SCOPED_TRACE(name);
    const fs::path file = dir / (name + ".nmea");
    std::ofstream(file) << text;
    const std::vector<nlohmann::json> all = gpsdecode(file);
    ASSERT_FALSE(all.empty()) << text;
    const auto l1 = of(all, 257000001, 1);
    ASSERT_FALSE(l1.empty()) << text;
    const ais::PositionReport ql = nmea::quantize(leader_stamped);
    for (const auto& j : l1) {
      expect_position(j, ql, "leader type 1");
      EXPECT_EQ(j.at("status").get<int>(), 0);
      EXPECT_NEAR(j.at("turn").get<double>(), ql.rate_of_turn_deg_per_min, 0.6);
    }
    // 10 Hz in, at most one per 0.5 s out (plus the first).
    EXPECT_LE(l1.size(), static_cast<std::size_t>(k) / 5 + 2) << name;
    const auto b18 = of(all, 338000003, 18);
    ASSERT_FALSE(b18.empty());
    for (const auto& j : b18) expect_position(j, nmea::quantize(bravo), "bravo type 18");
    const auto own1 = of(all, 257000002, 1);
    ASSERT_FALSE(own1.empty());
    for (const auto& j : own1) expect_position(j, nmea::quantize(own.position), "own AIVDO");
    EXPECT_TRUE(of(all, 257000099, 1).empty()) << "the denied MMSI went out";
    const auto five = of(all, 257000001, 5);
    ASSERT_EQ(five.size(), 1U) << "static data once (changes and every 6 min only)";
    const ais::StaticVoyageData sa = static_a(257000001);
    EXPECT_EQ(five[0].at("shipname").get<std::string>(), sa.name);
    EXPECT_EQ(five[0].at("callsign").get<std::string>(), sa.call_sign);
    EXPECT_EQ(five[0].at("imo").get<std::uint32_t>(), sa.imo);
    EXPECT_EQ(five[0].at("shiptype").get<int>(), sa.ship_type);
    EXPECT_EQ(five[0].at("to_bow").get<int>(), sa.to_bow_m);
    EXPECT_EQ(five[0].at("to_stern").get<int>(), sa.to_stern_m);
    EXPECT_EQ(five[0].at("to_port").get<int>(), sa.to_port_m);
    EXPECT_EQ(five[0].at("to_starboard").get<int>(), sa.to_starboard_m);
    EXPECT_EQ(five[0].at("epfd").get<int>(), sa.epfd_type);
    EXPECT_EQ(five[0].at("eta").get<std::string>(), "12-24T18:30Z");
    EXPECT_NEAR(five[0].at("draught").get<double>(), sa.draught_m, 1e-6);
    EXPECT_EQ(five[0].at("destination").get<std::string>(), sa.destination);
    // gpsd joins 24 A and 24 B of one MMSI into one record (without --split24).
    const auto b24 = of(all, 338000003, 24);
    ASSERT_EQ(b24.size(), 1U);
    const ais::StaticVoyageData sb = static_b(338000003);
    EXPECT_EQ(b24[0].at("shipname").get<std::string>(), sb.name);
    EXPECT_EQ(b24[0].at("callsign").get<std::string>(), sb.call_sign);
    EXPECT_EQ(b24[0].at("shiptype").get<int>(), sb.ship_type);
    EXPECT_EQ(b24[0].at("to_bow").get<int>(), sb.to_bow_m);
    EXPECT_EQ(b24[0].at("to_stern").get<int>(), sb.to_stern_m);
    EXPECT_EQ(b24[0].at("to_port").get<int>(), sb.to_port_m);
    EXPECT_EQ(b24[0].at("to_starboard").get<int>(), sb.to_starboard_m);
    // The own ship as AIVDO, every other ship as AIVDM.
    std::istringstream lines(text);
    std::string line;
    nmea::Decoder dec;
    while (std::getline(lines, line)) {
      const nmea::Decoder::Outcome o = dec.feed(line, 0);
      EXPECT_EQ(o.reject, nmea::Reject::kNone) << line;
      if (o.message) {
        EXPECT_EQ(o.message->own_ship, o.message->mmsi == 257000002U) << line;
      }
    }
  }

  std::optional<nlohmann::json> st;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        st = testing::last_stats(stats);
        return st && st->at("outbound").at("rate_limited").get<std::uint64_t>() > 0;
      },
      5s));
  EXPECT_GE(st->at("outbound").at("filtered").get<std::uint64_t>(), 1U);
  EXPECT_EQ(st->at("outbound").at("invalid").get<std::uint64_t>(), 0U);
  EXPECT_EQ(st->at("outputs")[1].at("clients").get<int>(), 1);
  EXPECT_GT(st->at("outputs")[0].at("sentences").get<std::uint64_t>(), 5U);

  ::close(tcp);
  ::close(udp);
  gw.signal(SIGINT);
  const std::optional<int> code = gw.wait(10s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << gw.stderr_text();
}

/// Accepts one connection on `listen_fd` within the deadline; -1 if none came.
int accept_within(int listen_fd, std::chrono::milliseconds deadline) {
  pollfd p{listen_fd, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(deadline.count())) != 1) return -1;
  return ::accept(listen_fd, nullptr, nullptr);
}

TEST(AisGatewayProcess, TcpClientInputReconnectsAfterTheServerCloses) {
  const fs::path dir = scratch("tcp_client");
  const int server = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in at = testing::loopback(0);
  ASSERT_EQ(::bind(server, reinterpret_cast<const sockaddr*>(&at), sizeof(at)), 0);
  ASSERT_EQ(::listen(server, 4), 0);
  socklen_t len = sizeof(at);
  ::getsockname(server, reinterpret_cast<sockaddr*>(&at), &len);
  const int port = ntohs(at.sin_port);

  dds::Participant participant(participant_options());
  Heard heard;
  PositionReader reports(participant, "alongside/position_report", "fleet_position_report_reader",
                         heard.on_position());
  const fs::path stats = dir / "stats.jsonl";
  Process gw(
      {ALONGSIDE_AIS_BIN, "--input", "tcp://127.0.0.1:" + std::to_string(port), "--reconnect-max-s",
       "1", "--domain", std::to_string(testing::test_domain()), "--profiles",
       ALONGSIDE_PROFILES_FILE, "--stats-out", stats.string(), "--status-period-s", "0.2"},
      dir / "gw");
  ASSERT_TRUE(reports.wait_for_match(20s)) << gw.stderr_text();
  ASSERT_TRUE(gateway_matched(stats, false)) << gw.stderr_text();
  // First connection: one report, then the server closes it.
  int conn = accept_within(server, 10s);
  ASSERT_GE(conn, 0) << gw.stderr_text();
  ASSERT_TRUE(
      testing::send_all(conn, one(nmea::encode_position(class_a(257100011, 1.0))) + "\r\n"));
  ASSERT_TRUE(testing::wait_until([&] { return heard.count(257100011) == 1; }, 10s));
  ::close(conn);
  // The gateway comes back (0.5 s later) and the next report goes through too.
  conn = accept_within(server, 10s);
  ASSERT_GE(conn, 0) << gw.stderr_text();
  ASSERT_TRUE(
      testing::send_all(conn, one(nmea::encode_position(class_a(257100011, 2.0))) + "\r\n"));
  ASSERT_TRUE(testing::wait_until([&] { return heard.count(257100011) == 2; }, 10s))
      << gw.stderr_text();
  std::optional<nlohmann::json> st;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        st = testing::last_stats(stats);
        return st && st->at("inputs")[0].at("connections") == 2;
      },
      10s));
  EXPECT_EQ(st->at("inputs")[0].at("positions"), 2);
  EXPECT_NE(gw.stderr_text().find("disconnected by the server"), std::string::npos);
  {
    std::lock_guard<std::mutex> lock(heard.mutex);
    EXPECT_EQ(heard.positions[257100011][1].sequence_number, 1U);
    EXPECT_NEAR(heard.positions[257100011][1].sog_kn, 2.0, 1e-9);
  }
  ::close(conn);
  ::close(server);
  gw.signal(SIGTERM);
  ASSERT_EQ(gw.wait(10s), std::optional<int>(0)) << gw.stderr_text();
}

TEST(AisGatewayProcess, ATcpClientThatDoesNotReadIsDroppedAndTheOthersKeepGetting) {
  const fs::path dir = scratch("slow_client");
  dds::Participant participant(participant_options());
  PositionWriter traffic_out(participant, "alongside/position_report", "ais_traffic_writer");
  const fs::path stats = dir / "stats.jsonl";
  Process gw({ALONGSIDE_AIS_BIN, "--output", "tcp-listen://127.0.0.1:0", "--client-queue-bytes",
              "4096", "--domain", std::to_string(testing::test_domain()), "--profiles",
              ALONGSIDE_PROFILES_FILE, "--stats-out", stats.string(), "--status-period-s", "0.2"},
             dir / "gw");
  const std::optional<int> port = testing::logged_port(gw, "tcp-listen://127.0.0.1:0", 20s);
  ASSERT_TRUE(port) << gw.stderr_text();
  // The slow one: a small receive window, and it never reads.
  const int slow = ::socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  ::setsockopt(slow, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  const sockaddr_in to = testing::loopback(*port);
  ASSERT_EQ(::connect(slow, reinterpret_cast<const sockaddr*>(&to), sizeof(to)), 0);
  const int fast = testing::tcp_connect(*port);
  ASSERT_GE(fast, 0);
  timeval tv{0, 20'000};
  ::setsockopt(fast, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  ASSERT_TRUE(traffic_out.wait_for_match(20s)) << gw.stderr_text();
  std::uint64_t fast_bytes = 0;
  char buf[65536];
  std::optional<nlohmann::json> st;
  const auto end = std::chrono::steady_clock::now() + 30s;
  bool dropped = false;
  for (std::uint32_t k = 0; std::chrono::steady_clock::now() < end; ++k) {
    for (std::uint32_t i = 0; i < 500; ++i) {
      ais::PositionReport r = class_b(338200000 + i);
      r.sequence_number = k;
      ASSERT_TRUE(traffic_out.write(dds::to_dds(r)));
    }
    for (ssize_t n = ::recv(fast, buf, sizeof(buf), 0); n > 0;
         n = ::recv(fast, buf, sizeof(buf), 0)) {
      fast_bytes += static_cast<std::uint64_t>(n);
    }
    st = testing::last_stats(stats);
    if (st && st->at("outputs")[0].at("clients_dropped") == 1) {
      dropped = true;
      break;
    }
  }
  ASSERT_TRUE(dropped) << (st ? st->dump(2) : "no stats") << gw.stderr_text();
  EXPECT_NE(gw.stderr_text().find("dropped: queue full"), std::string::npos);
  // The reader that keeps up is still connected and still served.
  EXPECT_EQ(st->at("outputs")[0].at("clients"), 1);
  const std::uint64_t before = fast_bytes;
  for (std::uint32_t i = 0; i < 100; ++i) {
    ASSERT_TRUE(traffic_out.write(dds::to_dds(class_b(338300000 + i))));
  }
  ASSERT_TRUE(testing::wait_until(
      [&] {
        for (ssize_t n = ::recv(fast, buf, sizeof(buf), 0); n > 0;
             n = ::recv(fast, buf, sizeof(buf), 0)) {
          fast_bytes += static_cast<std::uint64_t>(n);
        }
        return fast_bytes > before;
      },
      10s));
  std::cout << "[ ais out  ] slow client dropped; the other got " << fast_bytes << " bytes\n";
  ::close(slow);
  ::close(fast);
  gw.signal(SIGTERM);
  ASSERT_EQ(gw.wait(10s), std::optional<int>(0)) << gw.stderr_text();
}

TEST(AisGatewayProcess, GarbageOnEveryInputNeitherStopsNorBlocksTheGoodSentences) {
  const fs::path dir = scratch("garbage");
  dds::Participant participant(participant_options());
  Heard heard;
  PositionReader reports(participant, "alongside/position_report", "fleet_position_report_reader",
                         heard.on_position());
  const fs::path stats = dir / "stats.jsonl";
  Process gw(
      {ALONGSIDE_AIS_BIN, "--input", "udp://127.0.0.1:0", "--input", "tcp-listen://127.0.0.1:0",
       "--domain", std::to_string(testing::test_domain()), "--profiles", ALONGSIDE_PROFILES_FILE,
       "--stats-out", stats.string(), "--status-period-s", "0.2"},
      dir / "gw");
  const std::optional<int> udp_port = testing::logged_port(gw, "udp://127.0.0.1:0", 20s);
  const std::optional<int> tcp_port = testing::logged_port(gw, "tcp-listen://127.0.0.1:0", 20s);
  ASSERT_TRUE(udp_port && tcp_port) << gw.stderr_text();
  ASSERT_TRUE(reports.wait_for_match(20s));
  ASSERT_TRUE(gateway_matched(stats, false)) << gw.stderr_text();
  // Random bytes (binary, NULs, over-long lines), random near-sentences (mutated good ones).
  std::uint64_t x = 88172645463325252ULL;  // xorshift64: the same garbage every run
  const auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  const std::string good = one(nmea::encode_position(class_a(257100021, 3.3)));
  const int udp = ::socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in to = testing::loopback(*udp_port);
  const int tcp = testing::tcp_connect(*tcp_port);
  ASSERT_GE(tcp, 0);
  for (int k = 0; k < 2000; ++k) {
    std::string g;
    if (k % 2 == 0) {
      g.resize(next() % 1500);
      for (char& c : g) c = static_cast<char>(next() & 0xFF);
    } else {
      g = good;
      for (int m = 0; m < 3; ++m) g[next() % g.size()] = static_cast<char>(32 + next() % 95);
      g += "\r\n";
    }
    ::sendto(udp, g.data(), g.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
    ASSERT_TRUE(testing::send_all(tcp, g));
  }
  // The good ones after it: another MMSI, so that a mutation that happens to pass the
  // checksum cannot stand in for them.
  const std::string after = one(nmea::encode_position(class_a(257100022, 4.4)));
  ASSERT_TRUE(testing::send_all(tcp, "\r\n" + after + "\r\n"));
  ASSERT_TRUE(testing::wait_until([&] { return heard.count(257100022) == 1; }, 20s))
      << gw.stderr_text();
  // UDP may lose a datagram while the socket's buffer is still full of garbage: sent again
  // until heard (a real feed's datagrams are lost the same way).
  const std::string d = one(nmea::encode_position(class_a(257100023, 4.4))) + "\r\n";
  ASSERT_TRUE(testing::wait_until(
      [&] {
        ::sendto(udp, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
        return heard.count(257100023) >= 1;
      },
      20s))
      << gw.stderr_text();
  std::optional<nlohmann::json> st;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        st = testing::last_stats(stats);
        return st && st->at("inputs")[1].at("lines").get<std::uint64_t>() >= 1000;
      },
      10s));
  std::uint64_t rejected = 0;
  for (const auto& in : st->at("inputs")) {
    for (const auto& [k, v] : in.at("rejects").items()) rejected += v.get<std::uint64_t>();
  }
  EXPECT_GT(rejected, 1000U);
  // The log is limited: at most one line per input and reason per 10 s.
  const std::string log = gw.stderr_text();
  std::size_t bad_lines = 0;
  for (std::size_t at = log.find("bad input"); at != std::string::npos;
       at = log.find("bad input", at + 1)) {
    ++bad_lines;
  }
  EXPECT_LE(bad_lines, 2U * nmea::kRejectCount + 2U) << log;
  ::close(tcp);
  ::close(udp);
  gw.signal(SIGTERM);
  ASSERT_EQ(gw.wait(10s), std::optional<int>(0)) << gw.stderr_text();
}

TEST(AisGatewayProcess, BadOptionsExitOneNamingTheOptionAndValue) {
  const fs::path dir = scratch("bad");
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  const Case cases[] = {
      {{"--input", "udp:10110"}, "--input 'udp:10110': not a URL"},
      {{"--input", "serial:///dev/ttyUSB0"}, "unknown scheme 'serial'"},
      {{"--input", "udp://0.0.0.0:70000"}, "port 70000 out of range"},
      {{"--input", "file:///no/such/feed.nmea"}, "no such file /no/such/feed.nmea"},
      {{"--output", "tcp://127.0.0.1:10110"}, "--output 'tcp://127.0.0.1:10110'"},
      {{"--output", "udp://127.0.0.1:0"}, "port 0 is only for listening"},
      {{"--deny-mmsi", "12345"}, "--deny-mmsi '12345'"},
      {{"--allow-mmsi", "@/no/such/list.txt"}, "cannot read file"},
      {{"--replay", "slow", "--output", "udp://127.0.0.1:9"}, "--replay"},
      {{}, "no --input and no --output"},
      {{"--bogus"}, "--bogus"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::vector<std::string> argv{ALONGSIDE_AIS_BIN, "--domain",
                                  std::to_string(testing::test_domain())};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    Process p(argv, dir / std::to_string(k++));
    const std::optional<int> code = p.wait(10s);
    ASSERT_TRUE(code.has_value()) << c.expect;
    EXPECT_EQ(*code, 1) << c.expect;
    const std::string out = p.stderr_text() + p.stdout_text();
    EXPECT_NE(out.find(c.expect), std::string::npos) << c.expect << ": " << out;
  }
  // --help lists every option.
  Process help({ALONGSIDE_AIS_BIN, "--help"}, dir / "help");
  ASSERT_EQ(help.wait(10s), std::optional<int>(0));
  for (const char* opt :
       {"--input", "--output", "--replay", "--replay-interval-s", "--loop", "--no-retime",
        "--utc-refine-max-s", "--static-interval-s", "--static-republish-s",
        "--output-rate-limit-s", "--allow-mmsi", "--deny-mmsi", "--own-mmsi", "--stats-out",
        "--client-queue-bytes", "--time-scale", "--epoch-unix-ns", "--domain"}) {
    EXPECT_NE(help.stdout_text().find(opt), std::string::npos) << opt;
  }
}

}  // namespace
}  // namespace alongside
