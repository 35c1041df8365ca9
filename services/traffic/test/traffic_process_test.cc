// alongside-traffic as a load test or a demo runs it: the real process on a test-unique DDS
// domain, heard by real DDS readers in this test (the fleet's reader profiles). Every wait has
// a deadline; nothing sleeps and hopes.
//   - every one of the N vessels is heard, on PositionReport and on StaticVoyageData, with
//     MMSIs first..first + N - 1 and none of the fleet's;
//   - the reports come at about --rate-hz per vessel on the scaled clock, spread over the period
//     (no second of wall time without reports);
//   - exactly floor(N f) vessels send heading, SOG and COG 'not available', the others send
//     them; class B vessels as configured;
//   - positions decode inside the box, and tracks move at the speed they report;
//   - SIGTERM: exit 0 with a final line.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/validate.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/test_domain.h"
#include "tests/common/wait_until.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StaticReader = dds::Reader<dds::StaticVoyageData, dds::StaticVoyageDataPubSubType>;

constexpr std::size_t kVessels = 300;
constexpr std::uint32_t kFirstMmsi = 257'100'000;
constexpr double kTimeScale = 10.0;
constexpr double kRateHz = 1.0;
constexpr double kNotAvailableFraction = 0.1;
constexpr double kClassBFraction = 0.3;
constexpr double kAreaM = 3000.0;
constexpr double kCentreNorthM = 500.0;
constexpr double kCentreEastM = -200.0;
constexpr ais::GeoPoint kOrigin{63.45, 10.38};

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "traffic_process_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// What the readers heard, per MMSI (filled on Fast DDS listener threads).
struct Heard {
  struct Vessel {
    std::uint64_t reports = 0;
    bool heading_na = false, sog_na = false, cog_na = false;
    bool heading_ok = false, sog_ok = false, cog_ok = false;
    ais::AisClass ais_class = ais::AisClass::kA;
    std::optional<ais::PositionFix> first, last;
  };
  std::mutex mutex;
  std::map<std::uint32_t, Vessel> vessels;
  std::map<std::uint32_t, ais::StaticVoyageData> statics;
  std::uint64_t invalid = 0;
  std::uint64_t reports = 0;
  /// Reports per wall second since the first one.
  std::map<long, std::uint64_t> per_wall_s;
  std::optional<std::chrono::steady_clock::time_point> first_at;

  std::size_t distinct() {
    std::lock_guard<std::mutex> lock(mutex);
    return vessels.size();
  }
  std::size_t distinct_static() {
    std::lock_guard<std::mutex> lock(mutex);
    return statics.size();
  }
  std::uint64_t total() {
    std::lock_guard<std::mutex> lock(mutex);
    return reports;
  }
};

using testing::wait_until;

TEST(TrafficProcess, EveryVesselHeardAtTheRateWithTheNotAvailableFractionAndStopsOnSigterm) {
  const int domain = testing::test_domain();
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.profiles_file = ALONGSIDE_PROFILES_FILE;
  dds::Participant participant(po);
  Heard heard;
  // The monitor's profile: every ship on the topic (deploy/qos: ais_traffic_writer offers a
  // 10 s deadline, which this reader's 10 s request matches).
  PositionReader reports(
      participant, "alongside/position_report", "fleet_position_report_reader",
      PositionReader::Callback([&heard](const dds::PositionReport& msg) {
        const ais::PositionReport plain = dds::to_plain(msg);
        const ais::Result<ais::PositionFix> fix = ais::decode(plain);
        const auto now = std::chrono::steady_clock::now();
        std::lock_guard<std::mutex> lock(heard.mutex);
        if (!fix) {
          ++heard.invalid;
          return;
        }
        ++heard.reports;
        if (!heard.first_at) heard.first_at = now;
        ++heard.per_wall_s[static_cast<long>(
            std::chrono::duration_cast<std::chrono::seconds>(now - *heard.first_at).count())];
        Heard::Vessel& v = heard.vessels[plain.mmsi];
        ++v.reports;
        v.ais_class = plain.ais_class;
        (fix.value().heading_rad ? v.heading_ok : v.heading_na) = true;
        (fix.value().sog_mps ? v.sog_ok : v.sog_na) = true;
        (fix.value().cog_rad ? v.cog_ok : v.cog_na) = true;
        if (!v.first) v.first = fix.value();
        v.last = fix.value();
      }));
  std::atomic<std::uint64_t> follower_heard{0};
  PositionReader follower_reports(
      participant, "alongside/position_report", "position_report_reader",
      PositionReader::Callback(
          [&follower_heard](const dds::PositionReport&) { ++follower_heard; }));
  StaticReader voyage(participant, "alongside/static_voyage_data", "static_voyage_data_reader",
                      StaticReader::Callback([&heard](const dds::StaticVoyageData& msg) {
                        const ais::StaticVoyageData plain = dds::to_plain(msg);
                        std::lock_guard<std::mutex> lock(heard.mutex);
                        if (!ais::validate(plain)) {
                          ++heard.invalid;
                          return;
                        }
                        heard.statics[plain.mmsi] = plain;
                      }));

  testing::Process traffic({ALONGSIDE_TRAFFIC_BIN,
                            "--vessels",
                            std::to_string(kVessels),
                            "--rate-hz",
                            std::to_string(kRateHz),
                            "--time-scale",
                            std::to_string(kTimeScale),
                            "--domain",
                            std::to_string(domain),
                            "--profiles",
                            ALONGSIDE_PROFILES_FILE,
                            "--seed",
                            "7",
                            "--area-m",
                            std::to_string(kAreaM),
                            "--centre-north-m",
                            std::to_string(kCentreNorthM),
                            "--centre-east-m",
                            std::to_string(kCentreEastM),
                            "--not-available-fraction",
                            std::to_string(kNotAvailableFraction),
                            "--class-b-fraction",
                            std::to_string(kClassBFraction),
                            "--static-period-s",
                            "30"},
                           scratch("run"));
  ASSERT_TRUE(reports.wait_for_match(20s)) << traffic.stderr_text();
  // The follower's profile (a 200 ms deadline requested) never matches the traffic: Fast DDS
  // reports the writer as QoS-incompatible, and no traffic sample reaches a follower.
  ASSERT_TRUE(follower_reports.wait_for(
      [](const dds::LinkStats& st) { return st.incompatible_qos.load() >= 1; }, 20s))
      << traffic.stderr_text();
  EXPECT_EQ(follower_reports.stats().matched.load(), 0);

  // Every vessel is heard within a few periods (1 scenario s = 0.1 wall s per period).
  ASSERT_TRUE(wait_until([&] { return heard.distinct() == kVessels; }, 20s))
      << "heard " << heard.distinct() << " of " << kVessels << " MMSIs\n"
      << traffic.stderr_text();
  // Static data: the start burst, then every 30 scenario s (3 wall s), spread over it.
  ASSERT_TRUE(wait_until([&] { return heard.distinct_static() == kVessels; }, 20s))
      << "static data of " << heard.distinct_static() << " of " << kVessels << " MMSIs\n"
      << traffic.stderr_text();

  // The rate over a measured window: N rate_hz time_scale reports per wall second.
  const std::uint64_t before = heard.total();
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_until(t0 + 3s);  // the window itself, not a wait for a condition
  const std::uint64_t after = heard.total();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_vessel_scenario_hz =
      static_cast<double>(after - before) / (wall_s * kTimeScale * static_cast<double>(kVessels));
  std::cout << "[ traffic  ] " << (after - before) << " reports in " << wall_s
            << " wall s: " << per_vessel_scenario_hz << " Hz per vessel on the scenario clock\n";
  EXPECT_NEAR(per_vessel_scenario_hz, kRateHz, 0.15 * kRateHz);

  EXPECT_EQ(follower_heard.load(), 0U) << "a reader on the follower's profile heard traffic";
  traffic.signal(SIGTERM);
  const std::optional<int> code = traffic.wait(10s);
  ASSERT_TRUE(code.has_value()) << "no exit within 10 s of SIGTERM";
  EXPECT_EQ(*code, 0) << traffic.stderr_text();
  EXPECT_NE(traffic.stderr_text().find("stopped reason=signal"), std::string::npos)
      << traffic.stderr_text();
  EXPECT_EQ(traffic.stderr_text().find("write failed"), std::string::npos) << traffic.stderr_text();

  std::lock_guard<std::mutex> lock(heard.mutex);
  EXPECT_EQ(heard.invalid, 0U);
  // MMSIs: exactly the configured range, none of the fleet's.
  EXPECT_EQ(heard.vessels.begin()->first, kFirstMmsi);
  EXPECT_EQ(heard.vessels.rbegin()->first, kFirstMmsi + kVessels - 1);
  EXPECT_EQ(heard.vessels.count(257'000'001), 0U);
  EXPECT_EQ(heard.vessels.count(257'000'002), 0U);

  // Spread over the period: every whole wall second since the first report had reports, none
  // more than 2x the mean (a burst of all N at once would leave gaps and spikes at 10 per s).
  std::uint64_t full_seconds = 0, max_per_s = 0, min_per_s = UINT64_MAX, sum = 0;
  for (auto it = heard.per_wall_s.begin(); it != heard.per_wall_s.end(); ++it) {
    if (std::next(it) == heard.per_wall_s.end()) break;  // the last second is partial
    ++full_seconds;
    sum += it->second;
    max_per_s = std::max(max_per_s, it->second);
    min_per_s = std::min(min_per_s, it->second);
  }
  ASSERT_GE(full_seconds, 3U);
  const double mean_per_s = static_cast<double>(sum) / static_cast<double>(full_seconds);
  EXPECT_GT(static_cast<double>(min_per_s), 0.5 * mean_per_s);
  EXPECT_LT(static_cast<double>(max_per_s), 1.5 * mean_per_s);

  // 'Not available': exactly floor(N f) vessels, each with all three n/a in every report; every
  // other vessel sends all three (moored ones: heading and SOG 0, course n/a below the floor).
  std::size_t na = 0, class_b = 0;
  for (const auto& [mmsi, v] : heard.vessels) {
    if (v.heading_na) {
      ++na;
      EXPECT_FALSE(v.heading_ok) << mmsi;
      EXPECT_TRUE(v.sog_na && !v.sog_ok) << mmsi;
      EXPECT_TRUE(v.cog_na && !v.cog_ok) << mmsi;
    } else {
      EXPECT_TRUE(v.heading_ok && v.sog_ok) << mmsi;
    }
    class_b += v.ais_class == ais::AisClass::kB ? 1 : 0;
    // Inside the box (to the metre: positions go through WGS84 and back).
    const ais::LocalNedFrame frame(kOrigin);
    for (const auto& fix : {v.first, v.last}) {
      ASSERT_TRUE(fix && fix->position) << mmsi;
      const Eigen::Vector2d p = frame.to_ned_2d(*fix->position);
      EXPECT_LE(std::abs(p.x() - kCentreNorthM), 0.5 * kAreaM + 1.0) << mmsi;
      EXPECT_LE(std::abs(p.y() - kCentreEastM), 0.5 * kAreaM + 1.0) << mmsi;
    }
    // A track that makes sense: the distance covered is no more than speed x time.
    if (v.first->sog_mps && v.last->sog_mps) {
      const double dt_s =
          static_cast<double>(v.last->source_time_ns - v.first->source_time_ns) * 1e-9;
      const double moved_m =
          (frame.to_ned_2d(*v.last->position) - frame.to_ned_2d(*v.first->position)).norm();
      EXPECT_LE(moved_m, std::max(*v.first->sog_mps, *v.last->sog_mps) * dt_s * 1.01 + 0.01)
          << mmsi;
    }
  }
  EXPECT_EQ(na, static_cast<std::size_t>(std::floor(kVessels * kNotAvailableFraction)));
  EXPECT_EQ(class_b, static_cast<std::size_t>(std::floor(kVessels * kClassBFraction)));
  std::cout << "[ traffic  ] " << heard.vessels.size() << " vessels, " << na
            << " with heading/SOG/COG n/a, " << class_b << " class B\n";

  // Static data: names, types and sizes for every vessel; class B without voyage data.
  for (const auto& [mmsi, d] : heard.statics) {
    EXPECT_FALSE(d.name.empty()) << mmsi;
    EXPECT_NE(d.ship_type, 0) << mmsi;
    EXPECT_GT(d.to_bow_m + d.to_stern_m, 0) << mmsi;
    EXPECT_GT(d.to_port_m + d.to_starboard_m, 0) << mmsi;
    EXPECT_EQ(d.ais_class, heard.vessels[mmsi].ais_class) << mmsi;
    if (d.ais_class == ais::AisClass::kB) {
      EXPECT_EQ(d.imo, 0U) << mmsi;
      EXPECT_TRUE(d.destination.empty()) << mmsi;
    } else {
      EXPECT_GE(d.imo, 1'000'000U) << mmsi;
    }
  }
}

TEST(TrafficProcess, BadOptionsAreRefusedNamingTheOption) {
  const fs::path dir = scratch("bad");
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  const Case cases[] = {
      {{"--vessels", "0"}, "--vessels"},
      {{"--rate-hz", "nan"}, "--rate-hz"},
      {{"--not-available-fraction", "1.5"}, "--not-available-fraction"},
      {{"--first-mmsi", "256999999", "--vessels", "10"}, "257000001"},
      {{"--first-mmsi", "999999990", "--vessels", "20"}, "first_mmsi"},
      {{"--bogus"}, "--bogus"},
  };
  int k = 0;
  for (const Case& c : cases) {
    std::vector<std::string> argv{ALONGSIDE_TRAFFIC_BIN};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    testing::Process p(argv, dir / std::to_string(k++));
    const std::optional<int> code = p.wait(10s);
    ASSERT_TRUE(code.has_value()) << c.args.front();
    EXPECT_EQ(*code, 1) << c.args.front();
    const std::string out = p.stderr_text() + p.stdout_text();
    EXPECT_NE(out.find(c.expect), std::string::npos) << c.args.front() << ": " << out;
  }
}

}  // namespace
}  // namespace alongside
