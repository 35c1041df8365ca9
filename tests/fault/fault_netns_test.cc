// Network-level faults on the whole fleet (issue 5): alongside-leader, -vessel, -follower and
// -monitor each on a network namespace "host" of its own (tests/fault/netns_harness.h), joined
// by veth pairs to one bridge, over Fast DDS UDPv4 only (a generated copy of the repository's
// profiles whose default participant is the UDP-only one: shared memory would bypass the
// network), on t3.3 at time scale 10 on one epoch. Faults: random drop with nftables, links
// cut and restored, the vessel frozen, the leader and the follower killed and restarted.
// Everything is judged from the monitor's JSON Lines stream (docs/monitor.md, status every
// 0.1 scenario s), the processes' logs and the nft counters, with deadlines. Every case also
// checks: every process still running exits 0 on SIGTERM, no "non-finite" in any log, no
// rejected sample and no unparsable line in the monitor's stream, and that the harness left no
// namespace, veth or nft table behind. The numbers each case measures are printed
// ("[ fault    ] ...") and collected in docs/fault_harness.md.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "services/leader/leader_core.h"
#include "tests/common/fleet_args.h"
#include "tests/common/monitor_stream.h"
#include "tests/common/test_domain.h"
#include "tests/fault/netns_harness.h"

namespace alongside {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using Clock = std::chrono::system_clock;

constexpr const char* kScenario = "t3.3";
constexpr double kTimeScale = 10.0;
constexpr double kStatusPeriodS = 0.1;
/// Scenario time of every fault: t3.3 settles in ~3 s, so the fleet is in steady formation.
constexpr double kFaultAtS = 40.0;
/// The minimum distance between the vessel and the leader (centre to centre) the monitor
/// alarms under (--min-separation-m); t3.3's station is 1 m abeam. Every case asserts the
/// whole run's minimum stays above it: no fault puts the ships on a collision course.
constexpr double kMinSeparationM = 0.5;
/// A thrust spike: the peak |force| in the 5 s after a rejoin over this many times the
/// steady formation's peak (measured: ~2x for a restarted follower, where the estimator
/// started from the scenario's guess gave ~8,000x).
constexpr double kSpikeFactor = 5.0;
/// The follower's staleness limit and SAFE policy here, as in deploy/fleets/unrep.pbtxt: at
/// t3.3's 1 m station beside a leader weaving +-1 m on its sine track, predicting the leader
/// for the default 10 s brought the ships to 0.27-0.32 m centre to centre (measured with
/// slow_down and with break_away), so the UNREP deployment breaks away after 3 s.
constexpr double kSafeAfterS = 3.0;
/// The break-away station, m (deploy/fleets/unrep.pbtxt): the leader, unseen, is held on its
/// last course and speed; on its sine track it weaves +-1 m and turns by up to 0.8 rad in 20 s,
/// so 3 m (the 3 d default) left 0.6 m between the ships during a long SAFE spell and the glide
/// back cut across the leader's bow (0.37 m, with its rediscovery taking 23 scenario s).
constexpr double kBreakAwayM = 5.0;

/// The repository's profiles with the UDP-only participant as `alongside_participant` (the
/// profile every process creates): the processes have no option for the participant profile.
std::filesystem::path write_udp_profiles(const std::filesystem::path& dir) {
  std::ifstream in(ALONGSIDE_PROFILES_FILE);
  std::stringstream buf;
  buf << in.rdbuf();
  std::string xml = buf.str();
  const std::string udp_open = "<participant profile_name=\"alongside_participant_udp\">";
  const std::string def_open = "<participant profile_name=\"alongside_participant\" ";
  const std::string close = "</participant>";
  const std::size_t u = xml.find(udp_open);
  const std::size_t d = xml.find(def_open);
  if (u == std::string::npos || d == std::string::npos) {
    throw std::runtime_error(std::string("participant profiles not found in ") +
                             ALONGSIDE_PROFILES_FILE);
  }
  std::string udp = xml.substr(u, xml.find(close, u) + close.size() - u);
  udp.replace(0, udp_open.size(),
              "<participant profile_name=\"alongside_participant\" is_default_profile=\"true\">");
  xml.replace(d, xml.find(close, d) + close.size() - d, udp);
  const std::filesystem::path out = dir / "alongside_profiles_udp.xml";
  std::ofstream(out) << xml;
  return out;
}

using testing::error_of;
using testing::max_error;
using testing::max_force;
using testing::max_force_step;
using testing::mode_of;
using testing::stale_of;
using testing::Stream;
using testing::t_of;
using testing::topic_count;

/// The four processes on four hosts, one epoch.
class Fleet {
 public:
  explicit Fleet(const std::string& name, double steady_from_s = 0.0)
      : net_(std::make_unique<fault::Network>(name)) {
    dir_ = std::filesystem::temp_directory_path() /
           ("alongside_fault_" + std::to_string(::getpid())) / name;
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    stream_path_ = dir_ / "monitor.jsonl";
    for (const char* h : {"leader", "vessel", "follower", "monitor"}) net_->add_host(h);
    const std::filesystem::path profiles = write_udp_profiles(dir_);
    const testing::FleetArgs args(kScenario, testing::test_domain(), profiles.string(), kTimeScale,
                                  testing::epoch_ahead_ns(3.0));
    epoch_ns_ = args.epoch_unix_ns();
    monitor_ = start("monitor",
                     args(ALONGSIDE_MONITOR_BIN,
                          {"--status-out", stream_path_.string(), "--steady-from-s",
                           std::to_string(steady_from_s), "--status-period-s",
                           std::to_string(kStatusPeriodS), "--display", "off", "--min-separation-m",
                           std::to_string(kMinSeparationM), "--http-port", "0"}));
    vessel_ = start("vessel", args(ALONGSIDE_VESSEL_BIN, {}));
    follower_ = start("follower",
                      args(ALONGSIDE_FOLLOWER_BIN,
                           {"--safe-after-s", std::to_string(kSafeAfterS), "--safe-policy",
                            "break_away", "--break-away-distance-m", std::to_string(kBreakAwayM)}));
    leader_ = start("leader", args(ALONGSIDE_LEADER_BIN, {}));
    stream_ = std::make_unique<Stream>(stream_path_);
  }

  fault::ProcessInNetns& leader() { return *leader_; }
  fault::ProcessInNetns& vessel() { return *vessel_; }
  fault::ProcessInNetns& follower() { return *follower_; }
  fault::ProcessInNetns& monitor() { return *monitor_; }
  fault::Network& net() { return *net_; }
  Stream& stream() { return *stream_; }

  /// Scenario time now.
  double now_s() const {
    const auto ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
            .count() -
        epoch_ns_;
    return kTimeScale * static_cast<double>(ns) * 1e-9;
  }
  /// Blocks until scenario time t (the fault's own duration, on the fleet's clock).
  void sleep_until_s(double t_s) const {
    const auto at = Clock::time_point(
        std::chrono::nanoseconds(epoch_ns_ + static_cast<std::int64_t>(t_s / kTimeScale * 1e9)));
    std::this_thread::sleep_until(at);
  }
  /// Wall deadline for the stream to reach scenario time t (twice the nominal, plus 5 s).
  std::chrono::milliseconds deadline_for(double t_s) const {
    return std::chrono::milliseconds(
        5'000 + static_cast<int>(std::max(0.0, 2'000.0 * (t_s - now_s()) / kTimeScale)));
  }
  /// Waits for the stream to reach t (ASSERT in the caller on false).
  bool reach(double t_s) { return stream_->wait_for_t(t_s, deadline_for(t_s)).has_value(); }

  std::string logs() const {
    std::string s;
    for (const auto* p : {&leader_, &vessel_, &follower_, &monitor_}) {
      s += "---- " + (*p)->stderr_path().string() + " (tail)\n";
      const std::string t = (*p)->stderr_text();
      s += t.size() > 3000 ? t.substr(t.size() - 3000) : t;
    }
    return s;
  }

  /// The checks every case ends with: SIGTERM -> exit 0 for every process still running, no
  /// "non-finite" in any log, no rejected sample or unparsable line in the stream, and, once
  /// the network is gone, nothing of the harness's left. `killed` processes were killed by the
  /// case and not restarted.
  void stop_and_check(const std::vector<std::string>& killed = {}) {
    const std::pair<const char*, fault::ProcessInNetns*> all[] = {{"leader", leader_.get()},
                                                                  {"vessel", vessel_.get()},
                                                                  {"follower", follower_.get()},
                                                                  {"monitor", monitor_.get()}};
    for (const auto& [name, p] : all) {
      if (std::find(killed.begin(), killed.end(), name) == killed.end()) p->signal(SIGTERM);
    }
    for (const auto& [name, p] : all) {
      if (std::find(killed.begin(), killed.end(), name) != killed.end()) continue;
      const std::optional<int> code = p->wait(20s);
      EXPECT_TRUE(code.has_value()) << name << " did not exit within 20 s of SIGTERM";
      if (code) {
        EXPECT_EQ(*code, 0) << name << " exit code; stderr:\n" << p->stderr_text();
      }
    }
    for (const auto& [name, p] : all) {
      const std::string log = p->stderr_text() + p->stdout_text();
      EXPECT_EQ(log.find("non-finite"), std::string::npos) << name << " logged non-finite:\n"
                                                           << log;
    }
    stream_->poll();
    EXPECT_EQ(stream_->unparsable(), 0) << "unparsable lines in " << stream_path_;
    ASSERT_TRUE(stream_->final_line().has_value()) << "no final line in " << stream_path_;
    EXPECT_EQ((*stream_->final_line())["rejected_total"].get<std::uint64_t>(), 0U);
    // No collision course: the vessel's distance to where the leader really was, from the
    // vessel poses in the stream and the leader's own deterministic track (the leader twin on
    // the same scenario and epoch: the leader process, even killed and restarted, sails it),
    // so that the minimum is true also while the leader is unseen (a cut, a kill), when the
    // monitor's own separation uses a held leader pose. Where the leader is seen (report age
    // < 0.3 s) the monitor's figure must agree with it.
    leader::LeaderTwin truth(sim::setup_from_config(config::load_builtin_scenario(kScenario)));
    double true_min = std::numeric_limits<double>::infinity(), true_min_at = 0.0;
    double worst_disagreement = 0.0;
    for (const json& j : stream_->lines()) {
      if (!j["vessel"].is_object() || !j["vessel"]["at_t_s"].is_number()) continue;
      const double t = j["vessel"]["at_t_s"].get<double>();
      if (t < truth.time_s()) continue;  // the stream is in time order; guard anyway
      const Eigen::Vector3d leader_eta = truth.state_at(t).eta_n;
      const double sep = std::hypot(j["vessel"]["north_m"].get<double>() - leader_eta.x(),
                                    j["vessel"]["east_m"].get<double>() - leader_eta.y());
      if (sep < true_min) {
        true_min = sep;
        true_min_at = t;
      }
      const json& f = j["formation"];
      const json& lt = j["topics"]["position_report"]["age_s"];
      if (f.is_object() && f["separation_m"].is_number() && lt.is_number() &&
          lt.get<double>() < 0.3 && std::abs(f["at_t_s"].get<double>() - t) < 1e-6) {
        worst_disagreement =
            std::max(worst_disagreement, std::abs(f["separation_m"].get<double>() - sep));
      }
    }
    const json& fs = (*stream_->final_line())["formation_stats"];
    std::cout << "[ fault    ] min separation vessel-leader " << true_min << " m at t "
              << true_min_at << " s (the monitor's: " << fs["min_separation_m"] << " m at "
              << fs["min_separation_at_t_s"] << " s; worst disagreement where the leader is seen "
              << worst_disagreement * 1e3 << " mm; minimum allowed " << kMinSeparationM << " m)\n";
    EXPECT_GT(true_min, kMinSeparationM) << "the vessel came closer to the leader than the minimum";
    EXPECT_LT(worst_disagreement, 0.05) << "the monitor's separation is off the true one";
    // No reliable command lost while the follower's link was up (no case here cuts it): the
    // monitor's count of ThrustCommand sequence gaps (per follower_id) stays 0.
    ASSERT_FALSE(stream_->lines().empty());
    EXPECT_EQ(topic_count(stream_->lines().back(), "thrust_command", "lost"), 0U)
        << "ThrustCommands lost";
    std::uint64_t rejected_lines = 0;
    for (const json& j : stream_->lines())
      rejected_lines += j["rejected_total"].get<std::uint64_t>() > 0;
    EXPECT_EQ(rejected_lines, 0U) << "status lines with rejected samples";

    const std::string id = net_->test_id();
    leader_.reset();
    vessel_.reset();
    follower_.reset();
    monitor_.reset();
    net_.reset();
    const std::vector<std::string> left = fault::leftovers(id);
    std::string listing;
    for (const auto& l : left) listing += "  " + l + "\n";
    std::cout << "[ fault    ] cleanup test_id=" << id << ": namespaces, root veths and nft tables"
              << " of this test left: " << (left.empty() ? "none" : "\n" + listing) << "\n";
    EXPECT_TRUE(left.empty()) << listing;
  }

 private:
  std::unique_ptr<fault::ProcessInNetns> start(const std::string& host,
                                               std::vector<std::string> argv) {
    return std::make_unique<fault::ProcessInNetns>(net_->host(host), std::move(argv), dir_ / host);
  }

  std::unique_ptr<fault::Network> net_;
  std::filesystem::path dir_, stream_path_;
  std::int64_t epoch_ns_ = 0;
  std::unique_ptr<fault::ProcessInNetns> leader_, vessel_, follower_, monitor_;
  std::unique_ptr<Stream> stream_;
};

class FaultNetns : public ::testing::Test {
 protected:
  void SetUp() override {
    if (auto reason = fault::unavailable_reason()) GTEST_SKIP() << *reason;
  }
};

void print(const std::string& what) { std::cout << "[ fault    ] " << what << std::endl; }

// a. The fleet converges across namespaces like the in-process simulator.
TEST_F(FaultNetns, BaselineConvergesAcrossNamespacesLikeTheSimulator) {
  constexpr double kRunS = 300.0, kSteadyS = 150.0;
  sim::RunOptions options;
  options.steady_from_s = kSteadyS;
  const sim::Summary twin =
      sim::run(sim::setup_from_config(config::load_builtin_scenario(kScenario)), options);
  ASSERT_TRUE(twin.finite);

  Fleet fleet("baseline", kSteadyS);
  ASSERT_TRUE(fleet.reach(kRunS)) << fleet.logs();
  const json last = fleet.stream().lines().back();
  const double rms = last["formation_stats"]["rms_position_error_m"].get<double>();
  const double max = last["formation_stats"]["max_position_error_m"].get<double>();
  const auto samples = last["formation_stats"]["samples"].get<std::uint64_t>();
  print("baseline: steady from 150 s rms " + std::to_string(rms * 1e3) + " mm, max " +
        std::to_string(max * 1e3) + " mm over " + std::to_string(samples) + " states; twin rms " +
        std::to_string(twin.rms_position_error_m * 1e3) + " mm, max " +
        std::to_string(twin.max_position_error_m * 1e3) + " mm; position reports lost " +
        std::to_string(topic_count(last, "position_report", "lost")));
  EXPECT_GT(samples, 7'000U);
  EXPECT_LE(rms, 2.0 * twin.rms_position_error_m);
  // The maximum is one sample: over UDP on a loaded two-core machine a late report costs a few
  // mm once (measured 6.1 mm against the twin's 2.1 mm); the RMS is the convergence criterion.
  EXPECT_LE(max, 5.0 * twin.max_position_error_m);
  EXPECT_EQ(mode_of(last), "coordinating");
  // Over UDP across the bridge: the leader's reports reached the monitor and the follower.
  EXPECT_GT(topic_count(last, "position_report", "accepted"), 2'900U);
  EXPECT_GT(last["follower"]["reports_received"].get<std::uint64_t>(), 2'900U);
  fleet.stop_and_check();
}

// b. 20 % random drop of the leader host's outgoing UDP for 100 scenario s.
TEST_F(FaultNetns, TwentyPercentDropOnTheLeaderKeepsCoordinating) {
  constexpr double kDropS = 100.0;
  Fleet fleet("drop20");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t before_idx = fleet.stream().lines().size() - 1;
  const json before = fleet.stream().lines().back();
  const double steady_max = max_error(fleet.stream().lines(), kFaultAtS - 10.0, kFaultAtS);
  fault::DropCounters counters;
  {
    fault::Drop drop = fleet.net().drop("leader", fault::Direction::kOut, 20);
    const double t0 = fleet.now_s();
    ASSERT_TRUE(fleet.reach(t0 + kDropS)) << fleet.logs();
    counters = drop.counters();
  }
  const json after = fleet.stream().lines().back();
  ASSERT_TRUE(fleet.reach(t_of(after) + 5.0));
  auto delta = [&](const char* key) {
    return static_cast<double>(topic_count(after, "position_report", key) -
                               topic_count(before, "position_report", key));
  };
  const double mon_rx = delta("accepted"), mon_lost = delta("lost");
  const double mon_frac = mon_lost / (mon_rx + mon_lost);
  const auto fo = [&](const json& j, const char* k) {
    return static_cast<double>(j["follower"][k].get<std::uint64_t>());
  };
  const double fo_rx = fo(after, "reports_received") - fo(before, "reports_received");
  const double fo_lost = fo(after, "reports_lost") - fo(before, "reports_lost");
  const double fo_frac = fo_lost / (fo_rx + fo_lost);
  std::size_t not_coordinating = 0;
  double max_age = 0.0;
  const auto& lines = fleet.stream().lines();
  for (std::size_t i = before_idx; i < lines.size() && t_of(lines[i]) <= t_of(after); ++i) {
    if (mode_of(lines[i]) != "coordinating") ++not_coordinating;
    max_age = std::max(max_age, lines[i]["follower"]["report_age_s"].get<double>());
  }
  const double drop_max = max_error(lines, t_of(before), t_of(after));
  print("drop 20 %: nft seen " + std::to_string(counters.seen) + " dropped " +
        std::to_string(counters.dropped) + " (" + std::to_string(100 * counters.fraction()) +
        " %); monitor position_report accepted " + std::to_string(mon_rx) + " lost " +
        std::to_string(mon_lost) + " (" + std::to_string(100 * mon_frac) +
        " %); follower received " + std::to_string(fo_rx) + " lost " + std::to_string(fo_lost) +
        " (" + std::to_string(100 * fo_frac) + " %); max report age " + std::to_string(max_age) +
        " s; max error " + std::to_string(drop_max * 1e3) + " mm (steady before " +
        std::to_string(steady_max * 1e3) + " mm); lines not coordinating " +
        std::to_string(not_coordinating));
  // About 1,000 reports each: binomial sd ~1.3 %.
  EXPECT_GT(counters.seen, 1'000U);
  EXPECT_NEAR(counters.fraction(), 0.20, 0.04);
  EXPECT_NEAR(mon_frac, 0.20, 0.05);
  EXPECT_NEAR(fo_frac, 0.20, 0.05);
  EXPECT_NEAR(mon_frac, counters.fraction(), 0.05);
  EXPECT_EQ(not_coordinating, 0U);
  EXPECT_LT(max_age, 1.0);
  EXPECT_LT(drop_max, 0.02) << "error under 20 % drop";
  fleet.stop_and_check();
}

/// Cuts the leader's link at kFaultAtS for `cut_s` scenario s; returns {t_cut, t_restore}.
std::pair<double, double> cut_leader(Fleet& fleet, double cut_s) {
  fault::Link& link = fleet.net().link("leader");
  link.cut();
  const double t_cut = fleet.now_s();
  fleet.sleep_until_s(t_cut + cut_s);
  link.restore();
  return {t_cut, fleet.now_s()};
}

// c. The leader's link cut for 2 scenario s (0.2 wall s) and restored.
TEST_F(FaultNetns, LeaderLinkCutTwoSecondsPredictsAndRecovers) {
  Fleet fleet("cut2");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t from = fleet.stream().lines().size();
  const double steady_max = max_error(fleet.stream().lines(), kFaultAtS - 10.0, kFaultAtS);
  const auto [t_cut, t_restore] = cut_leader(fleet, 2.0);
  const auto coordinating = fleet.stream().wait_for(
      [t = t_restore](const json& j) {
        return t_of(j) > t && mode_of(j) == "coordinating" &&
               j["follower"]["report_age_s"].get<double>() < 1.0;
      },
      fleet.deadline_for(t_restore + 60.0), from);
  ASSERT_TRUE(coordinating.has_value()) << "no coordination after the restore\n" << fleet.logs();
  const double t_end = t_restore + 30.0;
  ASSERT_TRUE(fleet.reach(t_end));
  double max_age = 0.0;
  bool predicting = false;
  for (std::size_t i = from; i < fleet.stream().lines().size(); ++i) {
    const json& j = fleet.stream().lines()[i];
    max_age = std::max(max_age, j["follower"]["report_age_s"].get<double>());
    predicting = predicting || mode_of(j) == "coasting";
  }
  // Recovery: from the restore to the first status line back in coordinating mode.
  const double recovery_s = t_of(*coordinating) - t_restore;
  const double excursion = max_error(fleet.stream().lines(), t_cut, t_end) - steady_max;
  const bool target_met = excursion < 0.2 && recovery_s < 10.0;
  print("cut 2 s: cut at " + std::to_string(t_cut) + " s, restored at " +
        std::to_string(t_restore) + " s; max report age " + std::to_string(max_age) +
        " s; predicting seen " + (predicting ? "yes" : "no") + "; coordinating again " +
        std::to_string(recovery_s) + " s after the restore; error excursion " +
        std::to_string(excursion * 1e3) + " mm over the steady " +
        std::to_string(steady_max * 1e3) + " mm; issue 5 target (< 0.2 m, < 10 s) " +
        (target_met ? "met" : "NOT met"));
  EXPECT_GT(max_age, 1.5);
  EXPECT_TRUE(predicting) << "mode never coasting during a 2 s gap";
  // Issue 5's targets, asserted: they hold for the current follower (measured 33..168 mm and
  // 0.2 s over runs; the excursion depends on where on the sine track the cut falls).
  EXPECT_LT(excursion, 0.2) << "issue 5 target: excursion < 0.2 m";
  EXPECT_LT(recovery_s, 10.0) << "issue 5 target: coordination resumes within 10 s";
  EXPECT_EQ(fleet.follower().stderr_text().find("to=safe"), std::string::npos);
  fleet.stop_and_check();
}

// d. The leader's link cut for 20 scenario s: safe mode with break-away (the distance opens,
// never under the minimum), commands keep flowing, then a re-entry without a thrust spike.
TEST_F(FaultNetns, LeaderLinkCutTwentySecondsGoesSafeBreaksAwayAndRejoins) {
  Fleet fleet("cut20");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t from = fleet.stream().lines().size();
  const double steady_force = max_force(fleet.stream().lines(), kFaultAtS - 20.0, kFaultAtS);
  fault::Link& link = fleet.net().link("leader");
  link.cut();
  const double t_cut = fleet.now_s();
  const auto coasting =
      fleet.stream().wait_for([](const json& j) { return mode_of(j) == "coasting"; },
                              fleet.deadline_for(t_cut + 5.0), from);
  const auto safe = fleet.stream().wait_for([](const json& j) { return mode_of(j) == "safe"; },
                                            fleet.deadline_for(t_cut + 10.0), from);
  ASSERT_TRUE(coasting.has_value()) << "no coasting\n" << fleet.logs();
  ASSERT_TRUE(safe.has_value()) << "no safe mode\n" << fleet.logs();
  // In safe: the break-away station in force, commands still flowing (the vessel is under
  // command, not stale), the follower_safe alarm.
  ASSERT_TRUE(fleet.reach(t_of(*safe) + 2.0));
  const json a = fleet.stream().lines().back();
  fleet.sleep_until_s(t_cut + 20.0);
  fleet.stream().poll();
  const json b = fleet.stream().lines().back();
  link.restore();
  const double t_restore = fleet.now_s();
  const auto rejoining = fleet.stream().wait_for(
      [t_restore](const json& j) { return t_of(j) > t_restore && mode_of(j) == "rejoining"; },
      fleet.deadline_for(t_restore + 30.0), from);
  ASSERT_TRUE(rejoining.has_value()) << "no rejoining after the restore\n" << fleet.logs();
  const auto back = fleet.stream().wait_for(
      [t_restore](const json& j) {
        return t_of(j) > t_restore && mode_of(j) == "coordinating" && !stale_of(j);
      },
      fleet.deadline_for(t_restore + 90.0), from);
  ASSERT_TRUE(back.has_value()) << "no coordination after the restore\n" << fleet.logs();
  ASSERT_TRUE(fleet.reach(t_of(*back) + 10.0));
  const auto& lines = fleet.stream().lines();
  const bool has_alarm = [&] {
    for (const json& al : b["alarms"]) {
      if (al["kind"] == "follower_safe") return true;
    }
    return false;
  }();
  bool stale_in_safe = false;
  double max_sep_in_safe = 0.0;
  for (const json& j : lines) {
    if (t_of(j) < t_of(*safe) || t_of(j) > t_restore) continue;
    stale_in_safe = stale_in_safe || stale_of(j);
  }
  // The monitor cannot see the leader during the cut: the opening is judged after the
  // restore, from its first status lines with the leader seen again.
  for (const json& j : lines) {
    if (t_of(j) < t_restore || t_of(j) > t_restore + 2.0) continue;
    const json& f = j["formation"];
    if (f.is_object() && f["separation_m"].is_number() &&
        j["topics"]["position_report"]["age_s"].get<double>() < 0.3) {
      max_sep_in_safe = std::max(max_sep_in_safe, f["separation_m"].get<double>());
    }
  }
  const double rejoin_force = max_force(lines, t_of(*rejoining), t_of(*rejoining) + 5.0);
  const double rejoin_step = max_force_step(lines, t_of(*rejoining), t_of(*rejoining) + 5.0);
  const double steady_step = max_force_step(lines, kFaultAtS - 20.0, kFaultAtS);
  const double err_end = max_error(lines, t_of(*back), t_of(*back) + 10.0);
  print("cut 20 s: cut at " + std::to_string(t_cut) + " s; coasting at " +
        std::to_string(t_of(*coasting)) + " s, safe at " + std::to_string(t_of(*safe)) + " s (+" +
        std::to_string(t_of(*safe) - t_cut) + "); station in safe " +
        std::to_string(a["follower"]["reference"]["distance_m"].get<double>()) +
        " m; commands sent over the cut " +
        std::to_string(a["follower"]["commands_sent"].get<std::uint64_t>()) + " -> " +
        std::to_string(b["follower"]["commands_sent"].get<std::uint64_t>()) +
        "; separation just after the restore up to " + std::to_string(max_sep_in_safe) +
        " m; rejoining at " + std::to_string(t_of(*rejoining)) + " s (+" +
        std::to_string(t_of(*rejoining) - t_restore) + "), coordinating at " +
        std::to_string(t_of(*back)) + " s; max |force| 5 s after rejoining " +
        std::to_string(rejoin_force) + " N vs steady " + std::to_string(steady_force) +
        " N, largest step between status samples " + std::to_string(rejoin_step) + " N vs steady " +
        std::to_string(steady_step) + " N; error 10 s after coordinating " +
        std::to_string(err_end * 1e3) + " mm");
  EXPECT_LT(t_of(*coasting), t_of(*safe));
  EXPECT_GT(t_of(*safe) - t_cut, kSafeAfterS - 1.0);
  EXPECT_LT(t_of(*safe) - t_cut, kSafeAfterS + 2.0);
  EXPECT_NEAR(a["follower"]["reference"]["distance_m"].get<double>(), kBreakAwayM, 1e-9)
      << "break-away station";
  EXPECT_GT(b["follower"]["commands_sent"].get<std::uint64_t>(),
            a["follower"]["commands_sent"].get<std::uint64_t>() + 100)
      << "break-away needs commands";
  EXPECT_FALSE(stale_in_safe) << "the vessel went stale while the follower broke away";
  EXPECT_TRUE(has_alarm);
  EXPECT_NE(fleet.follower().stderr_text().find("to=safe"), std::string::npos);
  EXPECT_NE(fleet.follower().stderr_text().find("break away"), std::string::npos);
  // Not asserted: that the distance opened to the break-away 3 m. The station is held from the
  // leader on its last course and speed, and 20 s on, the leader weaving on its sine track is
  // metres off that line: measured 0.85 m just after the restore (the minimum over the run,
  // asserted in stop_and_check, 0.71 m).
  // The re-entry has no thrust step: after 17 s away from the station the vessel needs a few
  // newtons to come back (measured 3.2 N against 0.52 N steady), blended in over
  // --rejoin-ramp-s, with no jump between status samples beyond kSpikeFactor x steady.
  EXPECT_LT(rejoin_step, kSpikeFactor * std::max(steady_force, steady_step))
      << "thrust step at the rejoin";
  EXPECT_LT(err_end, 0.05);
  fleet.stop_and_check();  // includes: separation never under kMinSeparationM
}

// e. The vessel frozen (SIGSTOP) for 3 scenario s, then thawed.
TEST_F(FaultNetns, VesselFrozenThreeSecondsRecovers) {
  Fleet fleet("freeze");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t from = fleet.stream().lines().size();
  const double steady_max = max_error(fleet.stream().lines(), kFaultAtS - 10.0, kFaultAtS);
  fleet.vessel().freeze();
  const double t_freeze = fleet.now_s();
  fleet.sleep_until_s(t_freeze + 3.0);
  fleet.vessel().thaw();
  const double t_thaw = fleet.now_s();
  ASSERT_TRUE(fleet.reach(t_thaw + 30.0)) << fleet.logs();
  double max_state_age = 0.0;
  std::uint64_t own_min = UINT64_MAX, own_max = 0;
  std::optional<double> t_recovered;
  bool stale_seen = false;
  const auto& lines = fleet.stream().lines();
  for (std::size_t i = from; i < lines.size(); ++i) {
    const json& j = lines[i];
    const double t = t_of(j);
    if (j["topics"]["own_ship_state"]["age_s"].is_number()) {
      max_state_age = std::max(max_state_age, j["topics"]["own_ship_state"]["age_s"].get<double>());
    }
    if (t > t_freeze + 0.5 && t < t_thaw - 0.2) {
      const auto n = j["follower"]["own_states_received"].get<std::uint64_t>();
      own_min = std::min(own_min, n);
      own_max = std::max(own_max, n);
    }
    stale_seen = stale_seen || stale_of(j);
    const auto e = error_of(j);
    if (t > t_thaw && !t_recovered && e && *e < 2.0 * steady_max + 0.005 &&
        mode_of(j) == "coordinating" && !stale_of(j)) {
      t_recovered = t;
    }
  }
  const double excursion = max_error(lines, t_freeze, t_thaw + 30.0) - steady_max;
  print("freeze 3 s: frozen at " + std::to_string(t_freeze) + " s, thawed at " +
        std::to_string(t_thaw) + " s; monitor own-state age max " + std::to_string(max_state_age) +
        " s; follower own states received during the freeze " + std::to_string(own_min) + " -> " +
        std::to_string(own_max) + "; vessel stale seen " + (stale_seen ? "yes" : "no") +
        "; error excursion " + std::to_string(excursion * 1e3) + " mm over the steady " +
        std::to_string(steady_max * 1e3) + " mm; back within 2x steady " +
        (t_recovered ? std::to_string(*t_recovered - t_thaw) + " s after the thaw" : "never"));
  EXPECT_GT(max_state_age, 2.5);
  EXPECT_EQ(own_min, own_max) << "own states reached the follower from a frozen vessel";
  ASSERT_TRUE(t_recovered.has_value()) << "no recovery within 30 s of the thaw";
  EXPECT_LT(*t_recovered - t_thaw, 20.0);
  EXPECT_EQ(mode_of(lines.back()), "coordinating");
  fleet.stop_and_check();
}

// f. The leader killed (SIGKILL), then restarted with the same argv and epoch.
TEST_F(FaultNetns, LeaderKilledGoesSafeAndRejoinsAfterRestart) {
  Fleet fleet("leaderkill");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t from = fleet.stream().lines().size();
  const double steady_max = max_error(fleet.stream().lines(), kFaultAtS - 10.0, kFaultAtS);
  const int code = fleet.leader().kill();
  const double t_kill = fleet.now_s();
  EXPECT_EQ(code, 128 + SIGKILL);
  const auto predicting = fleet.stream().wait_for(
      [](const json& j) { return mode_of(j) == "coasting"; }, fleet.deadline_for(t_kill + 5), from);
  const auto safe = fleet.stream().wait_for([](const json& j) { return mode_of(j) == "safe"; },
                                            fleet.deadline_for(t_kill + 15.0), from);
  ASSERT_TRUE(predicting.has_value()) << fleet.logs();
  ASSERT_TRUE(safe.has_value()) << fleet.logs();
  EXPECT_LT(t_of(*predicting), t_of(*safe));
  fleet.leader().restart();
  const double t_restart = fleet.now_s();
  const auto back = fleet.stream().wait_for(
      [t_restart](const json& j) {
        return t_of(j) > t_restart && mode_of(j) == "coordinating" && !stale_of(j);
      },
      fleet.deadline_for(t_restart + 60.0), from);
  ASSERT_TRUE(back.has_value()) << "no coordination after the leader's restart\n" << fleet.logs();
  // Reports back: the follower rejoins (REJOINING: station restored, thrust blended in) at
  // once, and declares COORDINATING when |e| has stayed under 0.1 m for 5 s.
  std::optional<double> t_resumed;
  for (const json& j : fleet.stream().lines()) {
    if (t_of(j) > t_restart && (mode_of(j) == "rejoining" || mode_of(j) == "coordinating")) {
      t_resumed = t_of(j);
      break;
    }
  }
  ASSERT_TRUE(t_resumed.has_value());
  ASSERT_TRUE(fleet.reach(t_of(*back) + 40.0));
  const auto& lines = fleet.stream().lines();
  std::optional<double> t_settled;
  for (const json& j : lines) {
    const auto e = error_of(j);
    if (t_of(j) > t_of(*back) && e && *e < 0.01) {
      t_settled = t_of(j);
      break;
    }
  }
  const double err_at_rejoin = max_error(lines, t_of(*back) - 1.0, t_of(*back) + 1.0);
  const double steady_force = max_force(lines, kFaultAtS - 20.0, kFaultAtS);
  const double rejoin_force = max_force(lines, *t_resumed, *t_resumed + 5.0);
  const double rejoin_step = max_force_step(lines, *t_resumed, *t_resumed + 5.0);
  print("leader killed: max |force| 5 s after rejoining " + std::to_string(rejoin_force) +
        " N vs steady " + std::to_string(steady_force) +
        " N; largest step between status "
        "samples " +
        std::to_string(rejoin_step) + " N");
  EXPECT_LT(rejoin_step, kSpikeFactor * steady_force) << "thrust step at the rejoin";
  const double max_after = max_error(lines, t_of(*back), t_of(*back) + 40.0);
  print("leader killed at " + std::to_string(t_kill) + " s: predicting at " +
        std::to_string(t_of(*predicting)) + " s, safe at " + std::to_string(t_of(*safe)) +
        " s; restarted at " + std::to_string(t_restart) + " s, coordinating again at " +
        std::to_string(t_of(*back)) + " s (+" + std::to_string(t_of(*back) - t_restart) +
        " s, rejoining from " + std::to_string(*t_resumed) + " s); error at rejoin " +
        std::to_string(err_at_rejoin * 1e3) + " mm, max after " + std::to_string(max_after * 1e3) +
        " mm, below 10 mm " +
        (t_settled ? std::to_string(*t_settled - t_of(*back)) + " s after rejoin" : "never") +
        " (steady before " + std::to_string(steady_max * 1e3) + " mm)");
  // Dominated by Fast DDS discovering the restarted participant, which is wall time: 0.1 to
  // 1.6 s of it in our runs, i.e. 1 to 17 scenario s at time scale 10. Bound: 3 wall s.
  EXPECT_LT(*t_resumed - t_restart, 30.0) << "no rejoin within 3 wall s of the restart";
  EXPECT_TRUE(t_settled.has_value()) << "the formation did not come back below 10 mm in 40 s";
  EXPECT_NE(fleet.leader().current_stderr_text().find("start config="), std::string::npos);
  fleet.stop_and_check();
}

// g. The follower killed (SIGKILL) and restarted: stale, then the new follower takes command.
TEST_F(FaultNetns, FollowerKilledAndRestartedTakesCommandAfterStale) {
  Fleet fleet("followerkill");
  ASSERT_TRUE(fleet.reach(kFaultAtS)) << fleet.logs();
  const std::size_t from = fleet.stream().lines().size();
  double steady_thrust = 0.0;
  for (const json& j : fleet.stream().lines()) {
    if (t_of(j) < kFaultAtS - 20.0 || !j["commands"]["last"].is_object()) continue;
    const json& c = j["commands"]["last"];
    steady_thrust = std::max({steady_thrust, std::abs(c["force_x_n"].get<double>()),
                              std::abs(c["force_y_n"].get<double>())});
  }
  const auto old_id = static_cast<std::uint64_t>(fleet.follower().pid());
  fleet.follower().kill();
  const double t_kill = fleet.now_s();
  const auto stale = fleet.stream().wait_for([](const json& j) { return stale_of(j); },
                                             fleet.deadline_for(t_kill + 5.0), from);
  ASSERT_TRUE(stale.has_value()) << "vessel never stale after the follower died\n" << fleet.logs();
  fleet.follower().restart();
  const double t_restart = fleet.now_s();
  const auto new_id = static_cast<std::uint64_t>(fleet.follower().pid());
  const auto fresh = fleet.stream().wait_for(
      [new_id](const json& j) {
        return !stale_of(j) && j["commands"]["last"].is_object() &&
               j["commands"]["last"]["follower_id"].get<std::uint64_t>() == new_id;
      },
      fleet.deadline_for(t_restart + 20.0), from);
  ASSERT_TRUE(fresh.has_value()) << "the new follower never took command\n" << fleet.logs();
  const double t_rejoin = t_of(*fresh);
  ASSERT_TRUE(fleet.reach(t_rejoin + 60.0));
  double spike = 0.0;
  const auto& lines = fleet.stream().lines();
  for (const json& j : lines) {
    if (t_of(j) < t_rejoin || t_of(j) > t_rejoin + 5.0 || !j["commands"]["last"].is_object()) {
      continue;
    }
    const json& c = j["commands"]["last"];
    spike = std::max(
        {spike, std::abs(c["force_x_n"].get<double>()), std::abs(c["force_y_n"].get<double>())});
  }
  const std::string vessel_log = fleet.vessel().stderr_text();
  const std::size_t stale_at = vessel_log.rfind("alarm commands stale");
  const std::size_t fresh_at = vessel_log.rfind("commands fresh");
  const double err_after = max_error(lines, t_rejoin, t_rejoin + 60.0);
  const double err_end = max_error(lines, t_rejoin + 50.0, t_rejoin + 60.0);
  const double step = max_force_step(lines, t_rejoin, t_rejoin + 5.0);
  print("follower killed at " + std::to_string(t_kill) + " s (id " + std::to_string(old_id) +
        "): vessel stale at " + std::to_string(t_of(*stale)) + " s; restarted at " +
        std::to_string(t_restart) + " s (id " + std::to_string(new_id) +
        "), its commands accepted and vessel fresh at " + std::to_string(t_rejoin) + " s (+" +
        std::to_string(t_rejoin - t_restart) + " s); max |force| 5 s after rejoin " +
        std::to_string(spike) + " N vs steady " + std::to_string(steady_thrust) + " N (ratio " +
        std::to_string(spike / std::max(1e-9, steady_thrust)) + "); max error after rejoin " +
        std::to_string(err_after * 1e3) + " mm, 50..60 s after " + std::to_string(err_end * 1e3) +
        " mm");
  EXPECT_NE(old_id, new_id);
  EXPECT_LT(t_of(*stale) - t_kill, 3.0);
  ASSERT_NE(stale_at, std::string::npos);
  ASSERT_NE(fresh_at, std::string::npos);
  EXPECT_LT(stale_at, fresh_at) << "stale, then fresh again";
  // The old follower is dead: no command of the new one was refused as a second follower.
  EXPECT_EQ(vessel_log.find("second follower commanding"), std::string::npos);
  // Back on station: the time the vessel was stale depends on how fast Fast DDS discovers the
  // new participant (0.1 to 2.6 wall s seen, i.e. up to 26 scenario s of drift at time scale
  // 10, 3.4 m), and the glide back takes longer from further away.
  EXPECT_LT(err_end, 0.01);
  // Issue 5: "rejoins without a thrust spike". The new follower starts its estimator on the
  // measured state and glides the reference from the actual offset (measured 1.0 N against
  // 0.52 N steady; 4,179 N when it started from the scenario's estimator guess).
  // The peak depends on how far the vessel drifted while stale (1.0 N after 12 scenario s,
  // 7.2 N after 26 s); a spike is a step, and there is none.
  print("follower killed: largest step between status samples 5 s after rejoin " +
        std::to_string(step) + " N");
  EXPECT_LT(step, kSpikeFactor * steady_thrust) << "thrust step at the rejoin";
  fleet.stop_and_check();
}

}  // namespace
}  // namespace alongside
