// Application-level security (issue 9) with the real processes, secured: a PKI made per suite by
// deploy/security/make-pki.sh dev-fleet in a temporary directory, a test-unique DDS domain, every
// process started with --security-dir (default identities: leader, vessel, follower, monitor,
// recorder), and the test's own participants authenticated with the same PKI.
//
//  - ReplayOfRecordedLeaderReportsRejected: alongside-record (identity recorder) logs a secured
//    leader's reports; a fresh secured leader, vessel and follower run (a new epoch); while the
//    follower coordinates, alongside-replay replays the old log with the leader's own identity
//    (a stolen key: DDS Security lets it publish in mmsi.257000001) and without --retime, so the
//    recorded source times and sequence numbers arrive. The follower's order checks reject them:
//    reports_rejected rises by the number replayed, its errors and leader estimate stay with the
//    real leader. A replay with an identity not allowed to publish there (traffic) cannot start
//    its writer: it exits non-zero naming the partition.
//  - SpoofedFiftyMetreJumpRejectedAndAlarmed: with leader, vessel, follower and monitor in
//    formation, the test (leader identity again) publishes reports for the leader's MMSI 50 m
//    east of the real leader's newest report, newer in time and sequence, interleaved with the
//    real leader. The follower rejects them as outliers, its leader estimate stays on the real
//    leader, the monitor raises outliers_rejected, and the vessel stays on its station.
//
// When the follower has --audit-log (services/common/audit.h, issue 9 part 2), the tests also
// read its audit log: "rejected" records with the reasons and the replay's / spoofer's writer
// GUID as origin, which differs from the real leader's. Every wait has a deadline.

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/dds/adapter.h"
#include "common/dds/runtime.h"
#include "common/dds/scaled_clock.h"
#include "common/record/voyage.h"
#include "idl/alongside.h"
#include "idl/alongsidePubSubTypes.h"
#include "tests/common/fleet_args.h"
#include "tests/common/monitor_stream.h"
#include "tests/common/test_domain.h"
#include "tests/common/wait_until.h"
#include "tests/integration/process.h"

namespace alongside {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using json = nlohmann::json;
using PositionWriter = dds::Writer<dds::PositionReport, dds::PositionReportPubSubType>;
using PositionReader = dds::Reader<dds::PositionReport, dds::PositionReportPubSubType>;
using OwnStateReader = dds::Reader<dds::OwnShipState, dds::OwnShipStatePubSubType>;
using StatusReader = dds::Reader<dds::CoordinationStatus, dds::CoordinationStatusPubSubType>;

constexpr std::uint32_t kLeaderMmsi = 257'000'001;
constexpr std::uint32_t kVesselMmsi = 257'000'002;
constexpr const char* kScenario = "t5.1";  // sine track, station 1 m to port
constexpr double kTimeScale = 10.0;
/// Spoofed sequence numbers start here: far above anything the real leader reaches in a test.
constexpr std::uint64_t kSpoofSeq = 1'000'000;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs a command, returns its exit code (or -1); output to `log`.
int run(const std::string& cmd, const fs::path& log) {
  const int rc = std::system((cmd + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// True when the follower already has --audit-log (issue 9 part 2 may land after this test).
bool follower_has_audit_log(const fs::path& dir) {
  run(std::string(ALONGSIDE_FOLLOWER_BIN) + " --help", dir / "follower_help.txt");
  return slurp(dir / "follower_help.txt").find("--audit-log") != std::string::npos;
}

/// Audit records of one event in a JSON-lines file (unparsable lines skipped).
std::vector<json> audit_records(const fs::path& path, const std::string& event) {
  std::vector<json> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    json j = json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.value("event", "") == event) out.push_back(std::move(j));
  }
  return out;
}

/// Everything the test's observer (identity observer: reads every topic in every partition)
/// hears, with each sample's writer GUID.
struct Observed {
  struct Report {
    ais::PositionReport report;
    std::string origin;
  };
  std::mutex mutex;
  std::vector<Report> leader_reports;  // MMSI kLeaderMmsi, every writer
  std::vector<ais::OwnShipState> own_states;
  std::vector<ais::CoordinationStatus> statuses;

  std::optional<ais::CoordinationStatus> last_status() {
    std::lock_guard<std::mutex> lock(mutex);
    if (statuses.empty()) return std::nullopt;
    return statuses.back();
  }
  std::size_t status_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return statuses.size();
  }
  /// The newest report of the real leader (sequence below kSpoofSeq, source time >= from_ns).
  std::optional<Report> newest_real(std::int64_t from_ns) {
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = leader_reports.rbegin(); it != leader_reports.rend(); ++it) {
      if (it->report.sequence_number < kSpoofSeq && it->report.source_time_ns >= from_ns) {
        return *it;
      }
    }
    return std::nullopt;
  }
};

class Observer {
 public:
  Observer(const std::string& pki, int domain, Observed& seen)
      : participant_(options(pki, domain)) {
    const dds::Partitions all{{"*"}};
    reports_.emplace(participant_, "alongside/position_report", "position_report_reader", all,
                     PositionReader::OriginCallback(
                         [&seen](const dds::PositionReport& m, const dds::SampleOrigin& o) {
                           const ais::PositionReport r = dds::to_plain(m);
                           if (r.mmsi != kLeaderMmsi) return;
                           std::lock_guard<std::mutex> lock(seen.mutex);
                           seen.leader_reports.push_back({r, o.writer_guid});
                         }));
    own_.emplace(participant_, "alongside/own_ship_state", "own_ship_state_reader", all,
                 OwnStateReader::Callback([&seen](const dds::OwnShipState& m) {
                   std::lock_guard<std::mutex> lock(seen.mutex);
                   seen.own_states.push_back(dds::to_plain(m));
                 }));
    statuses_.emplace(participant_, "alongside/coordination_status", "coordination_status_reader",
                      all, StatusReader::Callback([&seen](const dds::CoordinationStatus& m) {
                        std::lock_guard<std::mutex> lock(seen.mutex);
                        seen.statuses.push_back(dds::to_plain(m));
                      }));
  }

  static dds::ParticipantOptions options(const std::string& pki, int domain,
                                         const std::string& identity = "observer") {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    o.profiles_file = ALONGSIDE_PROFILES_FILE;
    o.security_dir = pki;
    o.identity = identity;
    return o;
  }

 private:
  dds::Participant participant_;
  std::optional<PositionReader> reports_;
  std::optional<OwnStateReader> own_;
  std::optional<StatusReader> statuses_;
};

/// A secured fleet of real processes on one epoch: leader, vessel, follower and optionally the
/// monitor (status stream in the run directory).
class SecuredFleet {
 public:
  SecuredFleet(const fs::path& dir, const std::string& pki, bool with_monitor,
               const std::vector<std::string>& follower_extra = {})
      : dir_(dir),
        args_(kScenario, testing::test_domain(), ALONGSIDE_PROFILES_FILE, kTimeScale,
              testing::epoch_ahead_ns(3.0)) {
    const std::vector<std::string> sec{"--security-dir", pki};
    if (with_monitor) {
      std::vector<std::string> m = sec;
      m.insert(m.end(),
               {"--status-out", stream_path().string(), "--display", "off", "--http-port", "0"});
      monitor =
          std::make_unique<testing::Process>(args_(ALONGSIDE_MONITOR_BIN, m), dir / "monitor");
    }
    vessel = std::make_unique<testing::Process>(args_(ALONGSIDE_VESSEL_BIN, sec), dir / "vessel");
    std::vector<std::string> f = sec;
    f.insert(f.end(), follower_extra.begin(), follower_extra.end());
    follower =
        std::make_unique<testing::Process>(args_(ALONGSIDE_FOLLOWER_BIN, f), dir / "follower");
    leader = std::make_unique<testing::Process>(args_(ALONGSIDE_LEADER_BIN, sec), dir / "leader");
  }
  ~SecuredFleet() { stop(); }

  fs::path stream_path() const { return dir_ / "monitor.jsonl"; }
  std::int64_t epoch_ns() const { return args_.epoch_unix_ns(); }
  double scenario_s(std::int64_t t_ns) const {
    return static_cast<double>(t_ns - epoch_ns()) * 1e-9;
  }
  std::int64_t now_ns() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
  /// The fleet's scaled clock now, Unix ns.
  std::int64_t scenario_now_ns() const {
    return epoch_ns() +
           static_cast<std::int64_t>(static_cast<double>(now_ns() - epoch_ns()) * kTimeScale);
  }
  /// First the last status line of each process (CI output keeps only the head of a long
  /// failure message), then every process's whole stderr.
  std::string logs() const {
    std::string out = "---- last status line of each process:\n";
    for (const auto& [name, p] : named()) {
      if (!p) continue;
      std::istringstream lines(p->stderr_text());
      std::string line, last = "(none)";
      while (std::getline(lines, line)) {
        if (line.find(" status ") != std::string::npos) last = line;
      }
      out += name + ": " + last + "\n";
    }
    for (const auto& [name, p] : named()) {
      if (p) out += "---- " + name + " stderr:\n" + p->stderr_text() + "\n";
    }
    return out;
  }
  /// SIGTERM to all; @return false if one did not exit 0 within 20 s (its log in `why`).
  bool stop(std::string* why = nullptr) {
    bool ok = true;
    for (const auto& [name, p] : named()) {
      if (p) p->signal(SIGTERM);
    }
    for (const auto& [name, p] : named()) {
      if (!p) continue;
      const std::optional<int> code = p->wait(20s);
      if (!code || *code != 0) {
        ok = false;
        if (why) *why += name + " exit " + (code ? std::to_string(*code) : "none") + "\n";
      }
    }
    return ok;
  }

  std::unique_ptr<testing::Process> monitor, vessel, follower, leader;

 private:
  std::vector<std::pair<std::string, testing::Process*>> named() const {
    return {{"leader", leader.get()},
            {"follower", follower.get()},
            {"vessel", vessel.get()},
            {"monitor", monitor.get()}};
  }
  fs::path dir_;
  testing::FleetArgs args_;
};

/// |e| of a status.
double error_of(const ais::CoordinationStatus& s) {
  return std::hypot(s.along_error_m, s.across_error_m);
}

/// Distance (m) between two WGS84 points on the sea surface, in a local frame at `a`.
double distance_m(const ais::GeoPoint& a, const ais::GeoPoint& b) {
  const ais::LocalNedFrame frame(a);
  return frame.to_ned_2d(b).norm();
}

class SecurityApp : public ::testing::Test {
 protected:
  static fs::path dir() {
    static const fs::path d =
        fs::temp_directory_path() / ("alongside_security_app_" + std::to_string(::getpid()));
    return d;
  }
  static std::string pki() { return (dir() / "pki").string(); }

  static void SetUpTestSuite() {
    // The processes this suite starts must run secured; nothing may fall back to insecure.
    ::unsetenv("ALONGSIDE_INSECURE");
    ::unsetenv("ALONGSIDE_SECURITY_DIR");
    ::unsetenv("ALONGSIDE_IDENTITY");
    fs::remove_all(dir());
    fs::create_directories(dir());
    pki_code_ = run(std::string("bash ") + ALONGSIDE_MAKE_PKI + " dev-fleet " + pki(),
                    dir() / "make-pki.log");
  }
  /// The PKI and the runs' logs are kept when a test failed (the path is printed).
  static void TearDownTestSuite() {
    if (any_failed_) {
      std::cout << "logs kept in " << dir().string() << '\n';
    } else {
      fs::remove_all(dir());
    }
  }
  void TearDown() override {
    if (HasFailure()) any_failed_ = true;
  }
  void SetUp() override {
    ASSERT_EQ(pki_code_, 0) << slurp(dir() / "make-pki.log");
    ASSERT_TRUE(fs::exists(dir() / "pki" / "identities" / "leader" / "cert.pem"));
  }

  /// Waits until the follower coordinates with |e| below `error_m` for at least `n` statuses.
  /// How the wait for formation went, for the failure message.
  struct FormationWait {
    std::optional<ais::CoordinationStatus> formed;
    std::size_t statuses = 0;
    int best_streak = 0;
    double wall_s = 0.0;
    std::optional<ais::CoordinationStatus> last;
    std::string describe() const {
      std::ostringstream o;
      o << "formation: " << (formed ? "reached" : "NOT reached") << " after " << wall_s
        << " wall s; statuses observed " << statuses << ", best streak " << best_streak;
      if (last) {
        o << "; last status mode=" << static_cast<int>(last->mode)
          << " estimate_valid=" << last->leader_estimate_valid << " |e|=" << error_of(*last)
          << " reports_rejected=" << last->reports_rejected;
      }
      return o.str();
    }
  };

  /// Waits until the follower coordinates with |e| below `error_m` for 25 statuses in a row.
  static FormationWait wait_in_formation(Observed& seen, double error_m,
                                         std::chrono::milliseconds d) {
    FormationWait w;
    int streak = 0;
    const auto t0 = std::chrono::steady_clock::now();
    testing::wait_until(
        [&] {
          std::lock_guard<std::mutex> lock(seen.mutex);
          for (; w.statuses < seen.statuses.size(); ++w.statuses) {
            const ais::CoordinationStatus& s = seen.statuses[w.statuses];
            w.last = s;
            const bool ok = s.mode == ais::CoordinationMode::kCoordinating &&
                            s.leader_estimate_valid && error_of(s) < error_m;
            streak = ok ? streak + 1 : 0;
            w.best_streak = std::max(w.best_streak, streak);
            if (streak >= 25) {  // 5 scenario s at 5 Hz
              w.formed = s;
              return true;
            }
          }
          return false;
        },
        d);
    w.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return w;
  }

  static int pki_code_;
  static bool any_failed_;
};
int SecurityApp::pki_code_ = -1;
bool SecurityApp::any_failed_ = false;

TEST_F(SecurityApp, ReplayOfRecordedLeaderReportsRejected) {
  const fs::path run_dir = dir() / "replay";
  const fs::path log = run_dir / "leader.mcap";
  const int domain = testing::test_domain();

  // ---- 1. Record ~10 scenario s of a secured leader with the recorder's identity. ----------
  std::size_t recorded = 0;
  {
    const testing::FleetArgs args(kScenario, domain, ALONGSIDE_PROFILES_FILE, kTimeScale,
                                  testing::epoch_ahead_ns(2.0));
    testing::Process recorder({ALONGSIDE_RECORD_BIN, "--out", log.string(), "--domain",
                               std::to_string(domain), "--profiles", ALONGSIDE_PROFILES_FILE,
                               "--time-scale", "10", "--flush-s", "0.2", "--security-dir", pki()},
                              run_dir / "recorder");
    ASSERT_TRUE(recorder.wait_for_stderr("start out=", 20s)) << recorder.stderr_text();
    testing::Process leader(args(ALONGSIDE_LEADER_BIN, {"--security-dir", pki()}),
                            run_dir / "old_leader");
    // 10 scenario s after the epoch are 1 wall s at time scale 10.
    const std::int64_t until_ns = args.epoch_unix_ns() + 1'000'000'000 + 500'000'000;
    ASSERT_TRUE(testing::wait_until(
        [&] {
          return std::chrono::system_clock::now().time_since_epoch() >
                 std::chrono::nanoseconds(until_ns);
        },
        30s));
    leader.signal(SIGTERM);
    ASSERT_EQ(leader.wait(20s), std::optional<int>(0)) << leader.stderr_text();
    recorder.signal(SIGTERM);
    ASSERT_EQ(recorder.wait(30s), std::optional<int>(0)) << recorder.stderr_text();
    const record::Voyage v = record::read_voyage(log.string());
    for (const auto& r : v.position_reports) recorded += r.sample.mmsi == kLeaderMmsi ? 1 : 0;
    // 10 Hz for ~10 scenario s (the leader starts at the epoch).
    ASSERT_GE(recorded, 80U) << recorder.stderr_text();
  }

  // ---- 2. A fresh secured fleet on a new epoch, in formation. ------------------------------
  const bool audit = follower_has_audit_log(run_dir);
  const fs::path audit_path = run_dir / "follower.audit.jsonl";
  std::vector<std::string> follower_extra;
  if (audit) follower_extra = {"--audit-log", audit_path.string()};
  Observed seen;
  Observer observer(pki(), domain, seen);
  SecuredFleet fleet(run_dir / "fleet", pki(), /*with_monitor=*/false, follower_extra);
  const FormationWait formed = wait_in_formation(seen, 0.1, 60s);
  std::cout << formed.describe() << '\n';
  ASSERT_TRUE(formed.formed.has_value()) << formed.describe() << '\n' << fleet.logs();
  const std::optional<Observed::Report> real = seen.newest_real(fleet.epoch_ns());
  ASSERT_TRUE(real.has_value());
  const std::string real_origin = real->origin;
  const ais::CoordinationStatus before = *seen.last_status();

  // ---- 3. The replay, with the leader's own identity, recorded times and sequences. --------
  testing::Process replay(
      {ALONGSIDE_REPLAY_BIN, log.string(), "--domain", std::to_string(domain), "--profiles",
       ALONGSIDE_PROFILES_FILE, "--time-scale", "10", "--speed", "1",
       // The follower and the test's observer: the secured handshake
       // with each takes its own time, and the observer must hear it all.
       "--wait-readers", "2", "--topics", "position_report", "--mmsi", std::to_string(kLeaderMmsi),
       "--security-dir", pki(), "--identity", "leader", "--partition", "mmsi.257000001"},
      run_dir / "replay_leader");
  const std::optional<int> replay_code = replay.wait(60s);
  ASSERT_TRUE(replay_code.has_value()) << replay.stderr_text();
  ASSERT_EQ(*replay_code, 0) << replay.stderr_text();
  const std::string replay_err = replay.stderr_text();
  std::uint64_t published = 0;
  if (const auto at = replay_err.find("published="); at != std::string::npos) {
    published = std::stoull(replay_err.substr(at + 10));
  }
  EXPECT_EQ(published, recorded) << replay_err;
  // The follower counts them (its status at 5 Hz scenario; the replay took ~1 wall s).
  const std::uint64_t want = before.reports_rejected + published * 9 / 10;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        const auto s = seen.last_status();
        return s && s->reports_rejected >= want;
      },
      10s))
      << "reports_rejected " << seen.last_status()->reports_rejected << ", wanted >= " << want
      << '\n'
      << fleet.logs();
  // Two more scenario s of statuses after the replay.
  const std::size_t mark = seen.status_count();
  ASSERT_TRUE(testing::wait_until([&] { return seen.status_count() >= mark + 10; }, 10s));
  const ais::CoordinationStatus after = *seen.last_status();
  const std::uint64_t rise = after.reports_rejected - before.reports_rejected;
  EXPECT_GE(rise, published * 9 / 10);
  EXPECT_LE(rise, published) << "more rejected than replayed: the real leader's reports too";
  EXPECT_GT(after.reports_received, before.reports_received);
  EXPECT_EQ(after.mode, ais::CoordinationMode::kCoordinating);

  // The replay reached the observer too, from another writer than the real leader's.
  std::string replay_origin;
  double max_error = 0.0, max_estimate_off = 0.0;
  {
    std::lock_guard<std::mutex> lock(seen.mutex);
    std::size_t old_samples = 0;
    // (Its source times are the old run's scenario times: older than the fleet's clock now,
    // not necessarily older than the new epoch, as scenario time runs 10 times wall time.)
    for (const Observed::Report& r : seen.leader_reports) {
      if (r.origin != real_origin) {
        ++old_samples;
        if (!replay_origin.empty()) {
          EXPECT_EQ(r.origin, replay_origin);
        }
        replay_origin = r.origin;
      }
    }
    EXPECT_GE(old_samples, published * 9 / 10);
    // Errors and the leader estimate stay with the real leader throughout.
    for (const ais::CoordinationStatus& s : seen.statuses) {
      if (s.source_time_ns < before.source_time_ns) continue;
      max_error = std::max(max_error, error_of(s));
      ASSERT_TRUE(s.leader_estimate_valid);
      // The real leader's report nearest in time (10 Hz; the leader moves ~0.14 m/s).
      const Observed::Report* nearest = nullptr;
      for (const Observed::Report& r : seen.leader_reports) {
        if (r.origin != real_origin) continue;
        if (!nearest || std::abs(r.report.source_time_ns - s.source_time_ns) <
                            std::abs(nearest->report.source_time_ns - s.source_time_ns)) {
          nearest = &r;
        }
      }
      ASSERT_NE(nearest, nullptr);
      max_estimate_off =
          std::max(max_estimate_off,
                   distance_m({nearest->report.latitude_deg, nearest->report.longitude_deg},
                              {s.leader_estimate_latitude_deg, s.leader_estimate_longitude_deg}));
    }
  }
  EXPECT_FALSE(replay_origin.empty());
  EXPECT_NE(replay_origin, real_origin);
  EXPECT_LT(max_error, 0.5) << fleet.logs();
  EXPECT_LT(max_estimate_off, 1.0);

  // ---- 4. An identity that may not publish the leader's reports cannot start the replay. ---
  testing::Process denied(
      {ALONGSIDE_REPLAY_BIN, log.string(), "--domain", std::to_string(domain), "--profiles",
       ALONGSIDE_PROFILES_FILE, "--time-scale", "10", "--topics", "position_report",
       "--security-dir", pki(), "--identity", "traffic", "--partition", "mmsi.257000001"},
      run_dir / "replay_traffic");
  const std::optional<int> denied_code = denied.wait(30s);
  ASSERT_TRUE(denied_code.has_value()) << denied.stderr_text();
  EXPECT_NE(*denied_code, 0) << denied.stderr_text();
  EXPECT_NE(denied.stderr_text().find("mmsi.257000001"), std::string::npos) << denied.stderr_text();
  EXPECT_EQ(denied.stderr_text().find("published="), std::string::npos) << denied.stderr_text();

  std::string why;
  EXPECT_TRUE(fleet.stop(&why)) << why << fleet.logs();
  const std::string follower_log = fleet.follower->stderr_text();
  // The order and age checks (too_old, out_of_order or duplicate), logged once per burst.
  EXPECT_TRUE(
      std::regex_search(follower_log, std::regex("sample dropped topic=alongside/position_report "
                                                 "reason=(too_old|out_of_order|duplicate) ")))
      << follower_log;

  // ---- 5. The audit log (once the follower has one). ---------------------------------------
  std::size_t audited = 0;
  if (audit) {
    std::set<std::string> reasons;
    // Every rejected leader report is the replay's: none of the real leader's.
    for (const json& j : audit_records(audit_path, "rejected")) {
      if (j.value("topic", "") != "alongside/position_report") continue;
      ++audited;
      reasons.insert(j.value("reason", ""));
      EXPECT_EQ(j.value("mmsi", 0U), kLeaderMmsi);
      EXPECT_NE(j.value("origin", ""), real_origin) << j.dump();
      EXPECT_EQ(j.value("origin", ""), replay_origin) << j.dump();
    }
    EXPECT_GE(audited, published * 9 / 10) << slurp(audit_path);
    for (const std::string& r : reasons) {
      EXPECT_TRUE(r == "out_of_order" || r == "too_old" || r == "duplicate") << r;
    }
  }
  std::cout << "recorded=" << recorded << " replayed=" << published << " rejected_rise=" << rise
            << " max_error_m=" << max_error << " max_estimate_off_m=" << max_estimate_off
            << " real_origin=" << real_origin << " replay_origin=" << replay_origin
            << " audit=" << (audit ? "yes" : "not yet in the follower") << " audited=" << audited
            << " denied_exit=" << *denied_code << '\n';
}

TEST_F(SecurityApp, SpoofedFiftyMetreJumpRejectedAndAlarmed) {
  const fs::path run_dir = dir() / "spoof";
  const int domain = testing::test_domain();
  const bool audit = follower_has_audit_log(run_dir.parent_path());
  const fs::path audit_path = run_dir / "follower.audit.jsonl";
  std::vector<std::string> follower_extra;
  if (audit) follower_extra = {"--audit-log", audit_path.string()};

  Observed seen;
  Observer observer(pki(), domain, seen);
  // The spoofer: a participant holding the leader's (stolen) key and certificate, so DDS
  // Security lets it publish in the leader's partition.
  dds::Participant spoofer(Observer::options(pki(), domain, "leader"));
  PositionWriter spoof_out(spoofer, "alongside/position_report", "position_report_writer",
                           dds::Partitions{{dds::ship_partition(kLeaderMmsi)}});
  fs::create_directories(run_dir);
  SecuredFleet fleet(run_dir, pki(), /*with_monitor=*/true, follower_extra);
  testing::Stream stream(fleet.stream_path());

  const FormationWait formed = wait_in_formation(seen, 0.1, 60s);
  std::cout << formed.describe() << '\n';
  ASSERT_TRUE(formed.formed.has_value()) << formed.describe() << '\n' << fleet.logs();
  ASSERT_TRUE(spoof_out.wait_for_match(10s)) << "the follower's report reader never matched";
  const std::optional<Observed::Report> first_real = seen.newest_real(fleet.epoch_ns());
  ASSERT_TRUE(first_real.has_value());
  const std::string real_origin = first_real->origin;
  // No outlier alarm before the spoof.
  ASSERT_TRUE(
      stream.wait_for([](const json& j) { return testing::mode_of(j) == "coordinating"; }, 20s))
      << fleet.logs();
  const std::size_t stream_mark = stream.lines().size();
  const ais::CoordinationStatus before = *seen.last_status();

  // ---- The spoof: 5 reports per wall s for 5 wall s (50 scenario s), 50 m east. -------------
  constexpr double kShiftEastM = 50.0;
  std::uint64_t sent = 0;
  std::vector<std::pair<std::int64_t, ais::GeoPoint>> spoofed_at;  // source time, position
  const std::int64_t spoof_start_ns = fleet.scenario_now_ns();
  for (int k = 0; k < 25; ++k) {
    const std::optional<Observed::Report> real = seen.newest_real(fleet.epoch_ns());
    ASSERT_TRUE(real.has_value());
    const ais::Result<ais::PositionFix> decoded = ais::decode(real->report);
    ASSERT_TRUE(decoded) << decoded.error().message();
    ais::PositionFix fix = decoded.value();
    ASSERT_TRUE(fix.position.has_value());
    const ais::LocalNedFrame at(*fix.position);
    fix.position = at.to_geodetic_2d(Eigen::Vector2d(0.0, kShiftEastM));
    fix.sequence_number = kSpoofSeq + real->report.sequence_number;
    fix.source_time_ns = std::max(fleet.scenario_now_ns(), real->report.source_time_ns + 1);
    fix.utc_second = ais::utc_second_of(fix.source_time_ns);
    const ais::Result<ais::PositionReport> encoded = ais::encode(fix);
    ASSERT_TRUE(encoded) << encoded.error().message();
    ASSERT_TRUE(spoof_out.write(dds::to_dds(encoded.value())));
    spoofed_at.emplace_back(fix.source_time_ns, *fix.position);
    ++sent;
    std::this_thread::sleep_for(200ms);  // pacing the test's own publisher
  }
  const std::int64_t spoof_end_ns = fleet.scenario_now_ns();

  // ---- The follower rejected them all, and only them. ---------------------------------------
  const std::uint64_t want = before.reports_rejected + sent * 9 / 10;
  ASSERT_TRUE(testing::wait_until(
      [&] {
        const auto s = seen.last_status();
        return s && s->reports_rejected >= want;
      },
      10s))
      << "reports_rejected " << seen.last_status()->reports_rejected << ", wanted >= " << want
      << '\n'
      << fleet.logs();
  // Three more scenario s of formation after the spoof.
  const std::size_t mark = seen.status_count();
  ASSERT_TRUE(testing::wait_until([&] { return seen.status_count() >= mark + 15; }, 10s));
  const ais::CoordinationStatus after = *seen.last_status();
  const std::uint64_t rise = after.reports_rejected - before.reports_rejected;
  EXPECT_GE(rise, sent * 9 / 10);
  EXPECT_LE(rise, sent) << "more rejected than spoofed: the real leader's reports too";
  EXPECT_EQ(after.mode, ais::CoordinationMode::kCoordinating);

  // ---- The monitor alarmed. -----------------------------------------------------------------
  const auto alarmed = stream.wait_for(
      [](const json& j) {
        if (!j["alarms"].is_array()) return false;
        for (const json& a : j["alarms"]) {
          if (a.value("kind", "") == "outliers_rejected") return true;
        }
        return false;
      },
      10s, stream_mark);
  ASSERT_TRUE(alarmed.has_value()) << fleet.monitor->stderr_text();

  // ---- Nothing moved toward the spoof: estimate, errors, the vessel itself. -----------------
  double max_error = 0.0, max_estimate_off = 0.0, min_estimate_to_spoof = 1e9;
  double max_station_off = 0.0, min_vessel_to_spoof = 1e9;
  std::size_t statuses_in = 0, states_in = 0;
  {
    std::lock_guard<std::mutex> lock(seen.mutex);
    std::vector<const Observed::Report*> reals;
    for (const Observed::Report& r : seen.leader_reports) {
      if (r.origin == real_origin && r.report.sequence_number < kSpoofSeq) reals.push_back(&r);
    }
    ASSERT_FALSE(reals.empty());
    const auto nearest_real = [&](std::int64_t t_ns) {
      const auto it = std::lower_bound(
          reals.begin(), reals.end(), t_ns,
          [](const Observed::Report* r, std::int64_t t) { return r->report.source_time_ns < t; });
      if (it == reals.end()) return reals.back();
      if (it == reals.begin()) return *it;
      return std::abs((*it)->report.source_time_ns - t_ns) <
                     std::abs((*(it - 1))->report.source_time_ns - t_ns)
                 ? *it
                 : *(it - 1);
    };
    const std::int64_t window_end = spoof_end_ns + 3'000'000'000;
    // The spoofed position nearest in time (the leader moves ~0.3 m between two spoofs).
    const auto spoof_near = [&](std::int64_t t_ns) {
      const auto* best = &spoofed_at.front();
      for (const auto& sp : spoofed_at) {
        if (std::abs(sp.first - t_ns) < std::abs(best->first - t_ns)) best = &sp;
      }
      return best->second;
    };
    for (const ais::CoordinationStatus& s : seen.statuses) {
      if (s.source_time_ns < spoof_start_ns || s.source_time_ns > window_end) continue;
      ++statuses_in;
      max_error = std::max(max_error, error_of(s));
      ASSERT_TRUE(s.leader_estimate_valid);
      const ais::GeoPoint est{s.leader_estimate_latitude_deg, s.leader_estimate_longitude_deg};
      const Observed::Report* r = nearest_real(s.source_time_ns);
      max_estimate_off = std::max(
          max_estimate_off, distance_m({r->report.latitude_deg, r->report.longitude_deg}, est));
      min_estimate_to_spoof =
          std::min(min_estimate_to_spoof, distance_m(spoof_near(s.source_time_ns), est));
    }
    // The vessel: where the station on the real leader's report says it should be (t5.1:
    // 1 m to port, the leader's heading), in a local NED frame at the leader.
    for (const ais::OwnShipState& o : seen.own_states) {
      const std::int64_t t = o.position.source_time_ns;
      if (t < spoof_start_ns || t > window_end) continue;
      ++states_in;
      const Observed::Report* r = nearest_real(t);
      const ais::GeoPoint lp{r->report.latitude_deg, r->report.longitude_deg};
      const ais::LocalNedFrame frame(lp);
      const double psi = frame.heading_in_frame(lp, r->report.true_heading_deg * M_PI / 180.0);
      const double bearing = psi + after.reference_bearing_rad;
      const Eigen::Vector2d station =
          after.reference_distance_m * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
      const ais::GeoPoint vp{o.position.latitude_deg, o.position.longitude_deg};
      max_station_off = std::max(max_station_off, (frame.to_ned_2d(vp) - station).norm());
      min_vessel_to_spoof = std::min(min_vessel_to_spoof, distance_m(spoof_near(t), vp));
    }
  }
  EXPECT_GT(statuses_in, 100U);
  EXPECT_GT(states_in, 1000U);
  EXPECT_LT(max_error, 0.5) << "the follower's errors moved with the spoof";
  EXPECT_LT(max_estimate_off, 1.0) << "the leader estimate moved toward the spoof";
  EXPECT_GT(min_estimate_to_spoof, kShiftEastM - 1.0)
      << "the leader estimate moved toward the spoof";
  EXPECT_LT(max_station_off, 0.5) << "the vessel left its station";
  EXPECT_GT(min_vessel_to_spoof, kShiftEastM - 5.0) << "the vessel moved toward the spoof";

  std::string why;
  EXPECT_TRUE(fleet.stop(&why)) << why << fleet.logs();
  const std::string follower_log = fleet.follower->stderr_text();
  EXPECT_NE(follower_log.find("reason=outlier"), std::string::npos) << follower_log;
  EXPECT_NE(fleet.monitor->stderr_text().find("outliers_rejected"), std::string::npos)
      << fleet.monitor->stderr_text();

  // Each spoof is rejected by the outlier gate, or, when it reaches the follower after a newer
  // real report (at time scale 10 the next one is 10 ms of wall time away; a secured sample of
  // the test's fresh writer can take longer), already by the order check: both keep it out.
  // The gate must have stopped most of them.
  std::size_t audited = 0, as_outlier = 0;
  if (audit) {
    for (const json& j : audit_records(audit_path, "rejected")) {
      if (j.value("sequence_number", std::uint64_t{0}) < kSpoofSeq) continue;
      ++audited;
      const std::string reason = j.value("reason", "");
      EXPECT_TRUE(reason == "outlier" || reason == "out_of_order") << j.dump();
      as_outlier += reason == "outlier" ? 1 : 0;
      EXPECT_EQ(j.value("topic", ""), "alongside/position_report") << j.dump();
      EXPECT_EQ(j.value("mmsi", 0U), kLeaderMmsi) << j.dump();
      EXPECT_FALSE(j.value("origin", "").empty()) << j.dump();
      EXPECT_NE(j.value("origin", ""), real_origin) << j.dump();
    }
    EXPECT_GE(audited, sent * 9 / 10) << slurp(audit_path);
    EXPECT_GE(as_outlier, sent / 2) << slurp(audit_path);
    EXPECT_FALSE(audit_records(audit_path, "command_sent").empty());
  }
  std::cout << "spoofed=" << sent << " rejected_rise=" << rise << " max_error_m=" << max_error
            << " max_estimate_off_m=" << max_estimate_off
            << " min_estimate_to_spoof_m=" << min_estimate_to_spoof
            << " max_station_off_m=" << max_station_off
            << " min_vessel_to_spoof_m=" << min_vessel_to_spoof << " statuses=" << statuses_in
            << " own_states=" << states_in << " alarm=\"" << (*alarmed)["alarms"].dump() << "\""
            << " audit=" << (audit ? "yes" : "not yet in the follower") << " audited=" << audited
            << " as_outlier=" << as_outlier << '\n';
}

}  // namespace
}  // namespace alongside
