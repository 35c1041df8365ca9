// Issue 7's end-to-end test: NMEA from a file -> alongside-ais -> DDS -> alongside-follower
// coordinating with it, the supply vessel simulated by alongside-vessel. Real processes on one
// test-unique DDS domain and one scaled clock (time scale 5), the full-scale AIS scenario
// ais.oc (common/config/scenarios/ais_oc.pbtxt: observer-controller, state feedback, 50 m abeam
// at 12 kn) for the vessel and the follower (--leader-link ais).
//
// The file: the leader of ais.oc on its first, straight leg (from N = E = 0, heading 0.5 rad,
// 12 kn), one class A report every 3 s with tag-block times (the UTC second agreeing), and a
// type 5 at the start, written with the codec (nmea::encode_position / encode_static). The
// gateway replays it at recorded pace, re-timed to the fleet's epoch.
//   - every report the gateway publishes carries the file's position (at AIS resolution) and
//     the file's time offset from the epoch exactly;
//   - the follower reaches COORDINATING on them, and stays there from 20 s on (no COASTING
//     between 3 s reports: --leader-link ais);
//   - its leader estimate (CoordinationStatus.leader_estimate_*) agrees with the file's track
//     from 30 s on: RMS and 95th percentile within kEstimateRmsBoundM, every status within
//     kEstimateMaxBoundM (on a loaded host a stalled step shows as a transient of about one
//     scenario second of the leader's motion, 6 m at 12 kn; a wrong time offset would be a
//     steady error of 18 m per report interval);
//   - no report rejected, every process exits 0.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/ais/units.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/nmea/aivdm.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "services/ais/test/ais_test_util.h"
#include "tests/common/fleet_args.h"
#include "tests/common/test_domain.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;

constexpr const char* kScenario = "ais.oc";
constexpr double kTimeScale = 5.0;
constexpr double kRunS = 120.0;
constexpr double kReportEveryS = 3.0;
constexpr double kHeadingRad = 0.5;               // ais.oc's leader
constexpr double kSpeedMps = 6.1733333333333333;  // 12 kn
constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::int64_t kFileStartS = 1'700'000'000;
constexpr double kSteadyFromS = 30.0;
/// Leader estimate vs the file's track after kSteadyFromS, m (measured on an idle host: RMS
/// 0.12 m, max 0.29 m). The estimator starts 0.5 m off; AIS rounds the position to ~0.2 m and
/// the heading to 1 deg.
constexpr double kEstimateRmsBoundM = 1.0;
constexpr double kEstimateMaxBoundM = 10.0;
constexpr std::int64_t kNs = 1'000'000'000;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / "ais_end_to_end_test" /
                     (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// The leader's NED position t s after the start of the file.
Eigen::Vector2d leader_ned(double t_s) {
  return kSpeedMps * t_s * Eigen::Vector2d(std::cos(kHeadingRad), std::sin(kHeadingRad));
}

/// The file: a type 5, then a report every kReportEveryS for (kRunS + 60) s.
std::vector<ais::PositionReport> write_leader_file(const fs::path& file,
                                                   const ais::LocalNedFrame& frame) {
  std::ofstream out(file);
  nmea::EncodeOptions eo;
  ais::StaticVoyageData sv;
  sv.mmsi = kLeaderMmsi;
  sv.name = "ALONGSIDE LEADER";
  sv.call_sign = "LEADER1";
  sv.ship_type = 90;
  sv.to_bow_m = 80;
  sv.to_stern_m = 79;
  sv.to_port_m = 14;
  sv.to_starboard_m = 14;
  sv.epfd_type = 1;
  eo.tag_time_ns = kFileStartS * kNs;
  const ais::Result<std::vector<std::string>> five = nmea::encode_static(sv, eo);
  for (const std::string& s : five.value()) out << s << "\r\n";
  std::vector<ais::PositionReport> reports;
  for (double t = 0.0; t <= kRunS + 60.0; t += kReportEveryS) {
    const std::int64_t time_ns = (kFileStartS + std::llround(t)) * kNs;
    ais::PositionFix fix;
    fix.mmsi = kLeaderMmsi;
    fix.source_time_ns = time_ns;
    fix.navigation_status = ais::NavigationStatus::kUnderWayUsingEngine;
    fix.rate_of_turn_radps = 0.0;
    fix.sog_mps = kSpeedMps;
    const ais::GeoPoint p = frame.to_geodetic_2d(leader_ned(t));
    fix.position = p;
    fix.cog_rad = ais::wrap_rad_2pi(frame.heading_at(p, kHeadingRad));
    fix.heading_rad = fix.cog_rad;
    fix.utc_second = ais::utc_second_of(time_ns);
    fix.special_manoeuvre = false;
    const ais::PositionReport r = ais::encode(fix).value();
    eo.tag_time_ns = time_ns;
    const ais::Result<std::vector<std::string>> line = nmea::encode_position(r, eo);
    out << line.value().front() << "\r\n";
    reports.push_back(nmea::quantize(r));
  }
  return reports;
}

TEST(AisEndToEnd, FollowerCoordinatesOnAReplayedNmeaFileThroughTheGateway) {
  const fs::path dir = scratch("run");
  const int domain = testing::test_domain();
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});  // the fleet's default origin
  const fs::path file = dir / "leader.nmea";
  const std::vector<ais::PositionReport> in_file = write_leader_file(file, frame);

  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.profiles_file = ALONGSIDE_PROFILES_FILE;
  dds::Participant participant(po);
  std::mutex mutex;
  std::vector<ais::PositionReport> published;
  std::vector<ais::CoordinationStatus> statuses;
  PositionReader reports(participant, "alongside/position_report", "fleet_position_report_reader",
                         PositionReader::Callback([&](const dds::PositionReport& m) {
                           std::lock_guard<std::mutex> lock(mutex);
                           published.push_back(dds::to_plain(m));
                         }));
  StatusReader status_in(participant, "alongside/coordination_status", "coordination_status_reader",
                         StatusReader::Callback([&](const dds::CoordinationStatus& m) {
                           std::lock_guard<std::mutex> lock(mutex);
                           statuses.push_back(dds::to_plain(m));
                         }));

  const testing::FleetArgs fleet(kScenario, domain, ALONGSIDE_PROFILES_FILE, kTimeScale,
                                 testing::epoch_ahead_ns(5.0), kRunS);
  const std::int64_t epoch = fleet.epoch_unix_ns();
  testing::Process vessel(fleet(ALONGSIDE_VESSEL_BIN), dir / "vessel");
  testing::Process follower(fleet(ALONGSIDE_FOLLOWER_BIN, {"--leader-link", "ais"}),
                            dir / "follower");
  testing::Process gateway(
      {ALONGSIDE_AIS_BIN, "--input", "file://" + file.string(), "--replay", "recorded", "--domain",
       std::to_string(domain), "--profiles", ALONGSIDE_PROFILES_FILE, "--time-scale",
       std::to_string(kTimeScale), "--epoch-unix-ns", std::to_string(epoch), "--stats-out",
       (dir / "stats.jsonl").string(), "--status-period-s", "10"},
      dir / "gateway");

  // The follower runs kRunS scenario s from the epoch (5 wall s ahead), then exits.
  const std::optional<int> follower_code = follower.wait(
      std::chrono::milliseconds(static_cast<long>((5.0 + kRunS / kTimeScale + 30.0) * 1000)));
  ASSERT_TRUE(follower_code.has_value()) << follower.stderr_text();
  EXPECT_EQ(*follower_code, 0) << follower.stderr_text();
  const std::optional<int> vessel_code = vessel.wait(20s);
  ASSERT_TRUE(vessel_code.has_value());
  EXPECT_EQ(*vessel_code, 0) << vessel.stderr_text();
  gateway.signal(SIGTERM);
  const std::optional<int> gateway_code = gateway.wait(10s);
  ASSERT_TRUE(gateway_code.has_value());
  EXPECT_EQ(*gateway_code, 0) << gateway.stderr_text();
  const std::string flog = follower.stderr_text();
  EXPECT_NE(flog.find("leader_link=ais report_profile=ais_leader_position_report_reader"),
            std::string::npos)
      << flog;

  std::lock_guard<std::mutex> lock(mutex);
  // ---- the gateway's reports: the file's, re-timed to the epoch, offsets kept ----
  ASSERT_GE(published.size(), static_cast<std::size_t>(kRunS / kReportEveryS))
      << gateway.stderr_text();
  for (const ais::PositionReport& r : published) {
    ASSERT_EQ(r.mmsi, kLeaderMmsi);
    const std::int64_t offset_ns = r.source_time_ns - epoch;
    ASSERT_GE(offset_ns, 0);
    ASSERT_EQ(offset_ns % (3 * kNs), 0) << offset_ns;
    const std::size_t k = static_cast<std::size_t>(offset_ns / (3 * kNs));
    ASSERT_LT(k, in_file.size());
    EXPECT_EQ(r.sequence_number, k);
    EXPECT_NEAR(r.latitude_deg, in_file[k].latitude_deg, 1e-12) << k;
    EXPECT_NEAR(r.longitude_deg, in_file[k].longitude_deg, 1e-12) << k;
    EXPECT_NEAR(r.sog_kn, 12.0, 1e-9);
    EXPECT_NEAR(r.cog_deg, in_file[k].cog_deg, 1e-9);
  }

  // ---- the follower: COORDINATING on them, its leader estimate on the file's track ----
  ASSERT_FALSE(statuses.empty()) << flog;
  bool coordinating = false;
  std::ofstream errors(dir / "estimate_errors.csv");  // t_s, |estimate - track|, along, across, age
  std::vector<double> error_m;
  double worst_t_s = 0.0, max_along_m = 0.0, max_across_m = 0.0;
  for (const ais::CoordinationStatus& s : statuses) {
    const double t_s = static_cast<double>(s.source_time_ns - epoch) * 1e-9;
    if (s.mode == ais::CoordinationMode::kCoordinating) coordinating = true;
    if (t_s >= 20.0) {
      EXPECT_EQ(s.mode, ais::CoordinationMode::kCoordinating) << "t_s=" << t_s;
    }
    if (t_s < kSteadyFromS) continue;
    ASSERT_TRUE(s.leader_estimate_valid) << t_s;
    const Eigen::Vector2d est = frame.to_ned_2d(
        ais::GeoPoint{s.leader_estimate_latitude_deg, s.leader_estimate_longitude_deg});
    const double e = (est - leader_ned(t_s)).norm();
    errors << t_s << "," << e << "," << s.along_error_m << "," << s.across_error_m << ","
           << s.report_age_s << "\n";
    if (error_m.empty() || e > *std::max_element(error_m.begin(), error_m.end())) worst_t_s = t_s;
    error_m.push_back(e);
    max_along_m = std::max(max_along_m, std::abs(s.along_error_m));
    max_across_m = std::max(max_across_m, std::abs(s.across_error_m));
  }
  EXPECT_TRUE(coordinating);
  ASSERT_GE(error_m.size(), 100U);  // 5 Hz status over the steady part
  double sum_sq = 0.0;
  for (const double e : error_m) sum_sq += e * e;
  const double rms_m = std::sqrt(sum_sq / static_cast<double>(error_m.size()));
  std::vector<double> sorted = error_m;
  std::sort(sorted.begin(), sorted.end());
  const double p95_m = sorted[sorted.size() * 95 / 100];
  const double max_m = sorted.back();
  std::cout << "[ ais e2e  ] " << published.size() << " reports through the gateway, "
            << statuses.size() << " statuses; from t = " << kSteadyFromS
            << " s the leader estimate is off the file's track by RMS " << rms_m << " m, p95 "
            << p95_m << " m, max " << max_m << " m (at t = " << worst_t_s
            << " s); |along| <= " << max_along_m << " m, |across| <= " << max_across_m << " m\n";
  EXPECT_LT(rms_m, kEstimateRmsBoundM);
  EXPECT_LT(p95_m, kEstimateRmsBoundM);
  EXPECT_LT(max_m, kEstimateMaxBoundM);
  const ais::CoordinationStatus& last = statuses.back();
  EXPECT_GE(last.reports_received, static_cast<std::uint64_t>(kRunS / kReportEveryS) - 2);
  EXPECT_EQ(last.reports_rejected, 0U) << flog;
  EXPECT_EQ(flog.find("to=coasting"), std::string::npos) << "COASTING at some point:\n" << flog;
}

}  // namespace
}  // namespace alongside
