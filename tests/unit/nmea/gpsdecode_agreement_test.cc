// Agreement with gpsd (issue 7): a few hundred random reports of every supported type (fixed
// seed) are encoded by common/nmea, piped through gpsd's decoder
//
//   gpsdecode -j -u -s < sentences.nmea
//
// (-j JSON, -u unscaled: the raw integers, -s: type 24 parts A and B reported separately) and
// every field gpsd reports is compared with what the encoder was given, after quantize():
// gpsd's raw integers are turned into AIS units with the scalings of ITU-R M.1371 (lon / lat
// 1/10000 min, SOG and COG 0.1, draught 0.1 m, ROT sign (raw / 4.733)^2), n/a included
// (raw 181 deg, 91 deg, 1023, 3600, 511, -128, ETA "00-00T24:60Z"). The path to gpsdecode
// comes from CMake (ALONGSIDE_GPSDECODE).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/nmea/aivdm.h"
#include "tests/unit/nmea/random_ais.h"

namespace alongside::nmea {
namespace {

using ais::AisClass;
using ais::PositionReport;
using ais::StaticVoyageData;
using nlohmann::json;

constexpr int kPerType = 300;

/// One message sent: what gpsd should report.
struct Sent {
  int type = 0;
  char part = 0;  ///< 'A' / 'B' for type 24
  int repeat = 0;
  PositionReport position;
  StaticVoyageData data;
};

double rot_from_gpsd(int raw) {
  if (raw == -128) return ais::kRotNotAvailableDegPerMin;
  const double mag = (std::abs(raw) / 4.733) * (std::abs(raw) / 4.733);
  return raw < 0 ? -mag : mag;
}

/// Runs gpsdecode on `lines`; its stdout lines.
std::vector<std::string> run_gpsdecode(const std::vector<std::string>& lines) {
  char path[] = "/tmp/alongside_gpsdecode_XXXXXX";
  const int fd = mkstemp(path);
  EXPECT_GE(fd, 0);
  close(fd);
  {
    std::ofstream out(path);
    for (const std::string& l : lines) out << l << "\r\n";
  }
  const std::string command = std::string(ALONGSIDE_GPSDECODE) + " -j -u -s < " + path;
  FILE* pipe = popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << command;
  std::vector<std::string> result;
  if (pipe != nullptr) {
    std::string line;
    char buf[4096];
    while (fgets(buf, sizeof buf, pipe) != nullptr) {
      line += buf;
      if (!line.empty() && line.back() == '\n') {
        line.pop_back();
        result.push_back(line);
        line.clear();
      }
    }
    EXPECT_EQ(pclose(pipe), 0) << command;
  }
  std::remove(path);
  return result;
}

void compare_kinematics(const json& j, const PositionReport& q) {
  EXPECT_EQ(j.at("speed").get<int>() / 10.0, q.sog_kn);
  EXPECT_EQ(j.at("accuracy").get<bool>(), q.position_accuracy_high);
  EXPECT_EQ(j.at("lon").get<int>() / 600000.0, q.longitude_deg);
  EXPECT_EQ(j.at("lat").get<int>() / 600000.0, q.latitude_deg);
  EXPECT_EQ(j.at("course").get<int>() / 10.0, q.cog_deg);
  EXPECT_EQ(static_cast<double>(j.at("heading").get<int>()), q.true_heading_deg);
  EXPECT_EQ(j.at("second").get<int>(), q.utc_second);
  EXPECT_EQ(j.at("raim").get<bool>(), q.raim);
}

void compare_dimensions(const json& j, const StaticVoyageData& q) {
  EXPECT_EQ(j.at("to_bow").get<int>(), q.to_bow_m);
  EXPECT_EQ(j.at("to_stern").get<int>(), q.to_stern_m);
  EXPECT_EQ(j.at("to_port").get<int>(), q.to_port_m);
  EXPECT_EQ(j.at("to_starboard").get<int>(), q.to_starboard_m);
}

TEST(GpsdecodeAgreement, EveryFieldOfEveryType) {
  testing::Random g(7);
  std::vector<Sent> sent;
  std::vector<std::string> lines;
  const auto add = [&](const ais::Result<std::vector<std::string>>& r) {
    ASSERT_TRUE(r.ok()) << r.error().message();
    lines.insert(lines.end(), r.value().begin(), r.value().end());
  };
  int seq = 0;
  for (const int type : {1, 2, 3, 18, 19, 5, 24}) {
    for (int i = 0; i < kPerType; ++i) {
      EncodeOptions e;
      e.class_a_type = static_cast<std::uint8_t>(type <= 3 ? type : 1);
      e.channel = i % 2 ? 'A' : 'B';
      e.sequential_id = seq++ % 10;
      e.repeat = static_cast<std::uint8_t>(i % 4);
      Sent s;
      s.type = type;
      s.repeat = e.repeat;
      if (type <= 3 || type == 18) {
        s.position = testing::random_report(g, type == 18 ? AisClass::kB : AisClass::kA);
        add(encode_position(s.position, e));
        sent.push_back(s);
      } else if (type == 19) {
        s.position = testing::random_report(g, AisClass::kB);
        s.data = testing::random_static(g, AisClass::kB);
        s.data.mmsi = s.position.mmsi;
        add(encode_extended_class_b(s.position, s.data, e));
        sent.push_back(s);
      } else {
        s.data = testing::random_static(g, type == 5 ? AisClass::kA : AisClass::kB);
        if (type == 24 && i % 10 == 0) s.data.mmsi = 980000000 + static_cast<std::uint32_t>(i);
        add(encode_static(s.data, e));
        if (type == 5) {
          sent.push_back(s);
        } else {
          s.part = 'A';
          sent.push_back(s);
          s.part = 'B';
          sent.push_back(s);
        }
      }
    }
  }
  const std::vector<std::string> out = run_gpsdecode(lines);
  ASSERT_EQ(out.size(), sent.size()) << "gpsdecode reported a different number of messages";

  for (std::size_t k = 0; k < sent.size(); ++k) {
    const Sent& s = sent[k];
    SCOPED_TRACE(out[k]);
    json j;
    ASSERT_NO_THROW(j = json::parse(out[k]));
    ASSERT_EQ(j.at("class"), "AIS");
    ASSERT_EQ(j.at("type").get<int>(), s.type);
    ASSERT_EQ(j.at("scaled").get<bool>(), false);
    EXPECT_EQ(j.at("repeat").get<int>(), s.repeat);
    if (s.type <= 3 || s.type == 18) {
      const PositionReport q = quantize(s.position);
      EXPECT_EQ(j.at("mmsi").get<std::uint32_t>(), q.mmsi);
      compare_kinematics(j, q);
      if (s.type <= 3) {
        EXPECT_EQ(j.at("status").get<int>(), q.navigation_status);
        EXPECT_NEAR(rot_from_gpsd(j.at("turn").get<int>()), q.rate_of_turn_deg_per_min, 1e-9);
        EXPECT_EQ(j.at("maneuver").get<int>(), q.manoeuvre_indicator);
      } else {
        EXPECT_FALSE(j.contains("turn"));
        EXPECT_FALSE(j.contains("status"));
        // The class B flags the encoder writes (encode.cc): a carrier-sense unit with DSC,
        // the whole band and message 22, autonomous.
        EXPECT_EQ(j.at("cs").get<bool>(), true);
        EXPECT_EQ(j.at("display").get<bool>(), false);
        EXPECT_EQ(j.at("dsc").get<bool>(), true);
        EXPECT_EQ(j.at("band").get<bool>(), true);
        EXPECT_EQ(j.at("msg22").get<bool>(), true);  // gpsd 3.22 prints no "assigned" for 18
      }
    } else if (s.type == 19) {
      const PositionReport q = quantize(s.position);
      const StaticVoyageData d = quantize(s.data);
      EXPECT_EQ(j.at("mmsi").get<std::uint32_t>(), q.mmsi);
      compare_kinematics(j, q);
      EXPECT_EQ(j.at("shipname").get<std::string>(), d.name);
      EXPECT_EQ(j.at("shiptype").get<int>(), d.ship_type);
      compare_dimensions(j, d);
      EXPECT_EQ(j.at("epfd").get<int>(), d.epfd_type);
      EXPECT_EQ(j.at("dte").get<int>(), 0);
      EXPECT_EQ(j.at("assigned").get<bool>(), false);
    } else if (s.type == 5) {
      const StaticVoyageData d = quantize(s.data);
      EXPECT_EQ(j.at("mmsi").get<std::uint32_t>(), d.mmsi);
      EXPECT_EQ(j.at("imo").get<std::uint32_t>(), d.imo);
      EXPECT_EQ(j.at("callsign").get<std::string>(), d.call_sign);
      EXPECT_EQ(j.at("shipname").get<std::string>(), d.name);
      EXPECT_EQ(j.at("shiptype").get<int>(), d.ship_type);
      compare_dimensions(j, d);
      EXPECT_EQ(j.at("epfd").get<int>(), d.epfd_type);
      unsigned month = 99, day = 99, hour = 99, minute = 99;
      ASSERT_EQ(std::sscanf(j.at("eta").get<std::string>().c_str(), "%u-%uT%u:%uZ", &month, &day,
                            &hour, &minute),
                4);
      EXPECT_EQ(month, d.eta_month);
      EXPECT_EQ(day, d.eta_day);
      EXPECT_EQ(hour, d.eta_hour);
      EXPECT_EQ(minute, d.eta_minute);
      EXPECT_EQ(j.at("draught").get<int>() / 10.0, d.draught_m);
      EXPECT_EQ(j.at("destination").get<std::string>(), d.destination);
      EXPECT_EQ(j.at("ais_version").get<int>(), 0);
      EXPECT_EQ(j.at("dte").get<int>(), 0);
    } else {
      const StaticVoyageData d = quantize(s.data);
      EXPECT_EQ(j.at("mmsi").get<std::uint32_t>(), d.mmsi);
      if (s.part == 'A') {
        EXPECT_EQ(j.at("part").get<std::string>(), "A");
        EXPECT_EQ(j.at("shipname").get<std::string>(), d.name);
      } else {
        EXPECT_EQ(j.at("shiptype").get<int>(), d.ship_type);
        EXPECT_EQ(j.at("callsign").get<std::string>(), d.call_sign);
        EXPECT_EQ(j.at("vendorid").get<std::string>(), "");
        EXPECT_EQ(j.at("model").get<int>(), 0);
        EXPECT_EQ(j.at("serial").get<int>(), 0);
        if (d.mmsi / 10000000 == 98) {
          EXPECT_EQ(j.at("mothership_mmsi").get<std::uint32_t>(), 0U);
        } else {
          compare_dimensions(j, d);
        }
      }
    }
  }
}

}  // namespace
}  // namespace alongside::nmea
