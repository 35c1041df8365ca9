// AIS-rate coordination at full scale (issue 7, item 3; docs/ais_rate.md): the Froude-scaled
// UNREP scenarios ais.oc / ais.vv (an 88 m supply ship 50 m abeam of a 159 m main ship at
// 12 kn) with the leader known only through AIS class A reports, against the 10 Hz exact link.
// Bounds are the figures measured here (seeds 1-3) with a margin; the table of the doc is
// sim::ais_rate_tables() (AisRate.Table prints it; ALONGSIDE_AIS_RATE_TABLE=FILE writes it).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/model/vessel.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "common/sim/studies.h"

namespace alongside {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<std::string> overrides_of(const std::string& case_name) {
  for (const sim::StudyCase& c : sim::ais_rate_cases()) {
    if (c.name == case_name) return c.overrides;
  }
  ADD_FAILURE() << "no case " << case_name;
  return {};
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Windows: 0 steady at 12 kn, 1 the turn, 2 steady at 16 kn (sim::ais_rate_windows()).
sim::StationRun station(const std::string& id, const std::vector<std::string>& overrides) {
  return sim::run_station_keeping(
      sim::setup_from_config(config::load_builtin_scenario(id, overrides)),
      sim::ais_rate_windows());
}

void print(const std::string& tag, const sim::StationRun& r,
           const std::vector<sim::StationWindow>& windows = sim::ais_rate_windows()) {
  for (size_t i = 0; i < r.windows.size(); ++i) {
    const sim::StationStats& w = r.windows[i];
    std::printf(
        "[ figures  ] %-26s %-11s along %.3f/%.3f across %.3f/%.3f m heading %.3f/%.3f deg "
        "max|tau| %.3g %.3g %.3g\n",
        tag.c_str(), windows[i].name.c_str(), w.mean_abs_along_m, w.max_abs_along_m,
        w.mean_abs_across_m, w.max_abs_across_m, w.mean_abs_heading_rad / kDeg,
        w.max_abs_heading_rad / kDeg, w.max_abs_tau_b.x(), w.max_abs_tau_b.y(),
        w.max_abs_tau_b.z());
  }
}

TEST(AisRate, ReportIntervalsFollowTheClassATable) {
  // The leader's reports in ais.oc: 10 s while straight at 12 kn, 3 1/3 s while turning at
  // 0.25 deg/s (the control grid's 3.30 / 3.35 s), 6 s straight at 16 kn (14-23 kn band).
  const sim::Summary s = sim::run(sim::setup_from_config(config::load_builtin_scenario("ais.oc")));
  ASSERT_TRUE(s.link);
  const std::vector<double>& t = s.link->sent_times_s;
  ASSERT_GT(t.size(), 100u);
  EXPECT_EQ(t.front(), 0.0);
  int straight = 0, turning = 0, fast = 0;
  double turn_sum = 0.0;
  for (size_t i = 1; i < t.size(); ++i) {
    const double d = t[i] - t[i - 1];
    if (t[i - 1] >= 0.0 && t[i] <= 600.0) {
      EXPECT_NEAR(d, 10.0, 1e-6) << "at " << t[i];
      ++straight;
    } else if (t[i - 1] >= 610.0 && t[i] <= 715.0) {
      EXPECT_TRUE(std::abs(d - 3.30) < 1e-6 || std::abs(d - 3.35) < 1e-6) << d << " at " << t[i];
      turn_sum += d;
      ++turning;
    } else if (t[i - 1] >= 1040.0) {
      EXPECT_NEAR(d, 6.0, 1e-6) << "at " << t[i];
      ++fast;
    }
  }
  EXPECT_EQ(straight, 60);  // 0, 10, ..., 600
  EXPECT_GE(turning, 30);
  EXPECT_NEAR(turn_sum / turning, 10.0 / 3.0, 0.01);
  EXPECT_GE(fast, 40);
  EXPECT_EQ(s.link->accepted, s.link->sent);
  // Between reports the follower's newest report (stamped with its fix time, from the UTC
  // second) ages by a full interval plus the fix's age when sent (1 s for a report sent on a
  // whole second) plus the arrival jitter: at 10 s intervals it passes the follower's 10 s
  // staleness limit (docs/ais_rate.md).
  EXPECT_GT(s.link->max_report_age_s, 11.0);
  EXPECT_LT(s.link->max_report_age_s, 12.0 + 1e-9);
  // Stamped at arrival instead, the age is the interval plus the jitter only.
  const sim::Summary a = sim::run(sim::setup_from_config(
      config::load_builtin_scenario("ais.oc", {"link.ais.time_stamp=arrival"})));
  EXPECT_GT(a.link->max_report_age_s, 10.0);
  EXPECT_LT(a.link->max_report_age_s, 11.0 + 1e-9);
}

struct Bounds {
  double steady_along_m, steady_across_m, steady_heading_deg, turn_across_m;
};

void expect_within(const std::string& tag, const sim::StationRun& r, const Bounds& b) {
  ASSERT_TRUE(r.summary.finite) << tag << ": " << r.summary.non_finite_signal;
  for (int i : {0, 2}) {
    EXPECT_LT(r.windows[i].max_abs_along_m, b.steady_along_m) << tag << " window " << i;
    EXPECT_LT(r.windows[i].max_abs_across_m, b.steady_across_m) << tag << " window " << i;
    EXPECT_LT(r.windows[i].max_abs_heading_rad, b.steady_heading_deg * kDeg)
        << tag << " window " << i;
  }
  EXPECT_LT(r.windows[1].max_abs_across_m, b.turn_across_m) << tag;
}

TEST(AisRate, StationIsHeldWithinTheMeasuredBounds) {
  // Steady windows (12 and 16 kn): max |along|, |across| (m), |heading| (deg); the turn: max
  // |across|. Measured with AIS, stamps from the UTC second (seeds 1-3): observer-controller
  // along 0.32-0.36, across 0.085-0.104, heading 0.33-0.38, turn across 1.45-1.51; virtual
  // vehicle with the feedforward along 0.32-0.37, across 0.09-0.13, heading 0.28-0.35, turn
  // 3.53-3.54; the virtual vehicle's thesis law along 9.05-12.07 (its 9-12 m structural lag),
  // across 0.90-1.74, heading 0.13, turn 4.59-4.60. (With arrival stamps, H3's first model,
  // these were 6-9 m along: AisIsWorseThanTenHertzButBounded.)
  for (const std::uint64_t seed : {1, 2, 3}) {
    const std::vector<std::string> sd = {"seed=" + std::to_string(seed)};
    const sim::StationRun oc = station("ais.oc", sd);
    const sim::StationRun vv = station("ais.vv", sd);
    const sim::StationRun vv_ff =
        station("ais.vv", with(sd, {"coordination.acceleration_feedforward=true"}));
    print("ais.oc seed " + std::to_string(seed), oc);
    print("ais.vv seed " + std::to_string(seed), vv);
    print("ais.vv ff seed " + std::to_string(seed), vv_ff);
    expect_within("ais.oc", oc, {0.6, 0.2, 0.5, 2.0});
    expect_within("ais.vv feedforward", vv_ff, {0.6, 0.2, 0.5, 4.5});
    expect_within("ais.vv", vv, {13.0, 2.0, 0.5, 5.5});
  }
}

TEST(AisRate, AisIsWorseThanTenHertzButBounded) {
  const auto ten = [](const std::string& id, const std::vector<std::string>& o = {}) {
    return station(id, with(o, overrides_of("ten_hz_exact")));
  };
  const std::vector<std::string> ff = {"coordination.acceleration_feedforward=true"};
  const sim::StationRun oc10 = ten("ais.oc"), oc = station("ais.oc", {});
  const sim::StationRun ff10 = ten("ais.vv", ff), vvff = station("ais.vv", ff);
  print("ais.oc 10 Hz", oc10);
  print("ais.vv ff 10 Hz", ff10);
  // 10 Hz exact: the observer-controller and the feedforward virtual vehicle hold the station
  // exactly on a straight leg (mm), the turn costs about a metre across.
  for (const sim::StationRun* r : {&oc10, &ff10}) {
    EXPECT_LT(r->windows[0].max_abs_along_m, 0.01);
    EXPECT_LT(r->windows[0].max_abs_across_m, 0.01);
    EXPECT_LT(r->windows[2].max_abs_along_m, 0.2);
  }
  EXPECT_LT(oc10.windows[1].max_abs_across_m, 1.5);
  EXPECT_LT(ff10.windows[1].max_abs_across_m, 3.5);
  // AIS stamped with the fix time from the UTC second (the scenario): decimetres along track
  // (the codec's 1 deg heading), surge thrust on a straight leg within 1.5 times the 10 Hz
  // run's (measured 1.04-1.36). Stamped at arrival (fix age + U[0, 1] s late at 6.2 m/s):
  // metres along track and surge spikes of over twice the steady thrust (measured 3.7-22).
  const sim::StationRun oc_arr = station("ais.oc", overrides_of("ais_arrival"));
  const sim::StationRun vvff_arr = station("ais.vv", with(ff, overrides_of("ais_arrival")));
  for (const auto& [ais, arr, base] :
       {std::tuple{&oc, &oc_arr, &oc10}, std::tuple{&vvff, &vvff_arr, &ff10}}) {
    for (int i : {0, 2}) {
      EXPECT_LT(ais->windows[i].mean_abs_along_m, 0.35);
      EXPECT_LT(ais->windows[i].max_abs_along_m, 0.5);
      EXPECT_LT(ais->windows[i].max_abs_tau_b.x(), 1.5 * base->windows[i].max_abs_tau_b.x());
      EXPECT_GT(arr->windows[i].mean_abs_along_m, ais->windows[i].mean_abs_along_m + 3.0);
      EXPECT_GT(arr->windows[i].max_abs_tau_b.x(), 2.0 * base->windows[i].max_abs_tau_b.x());
    }
    EXPECT_GE(ais->windows[1].max_abs_across_m, base->windows[1].max_abs_across_m);
  }
  // One effect at a time (observer-controller): the intervals alone cost nothing on a straight
  // leg (dead reckoning on SOG and COG is exact there) and a little in the turn; the codec's
  // 1 deg heading costs about 50 m sin(0.35 deg) = 0.3 m along; the 1 Hz fix's age and the
  // latency, with the fix time recovered, next to nothing more on a straight leg.
  const sim::StationRun rates = station("ais.oc", overrides_of("ais_rates"));
  const sim::StationRun quantized = station("ais.oc", overrides_of("ais_quantized"));
  EXPECT_NEAR(rates.windows[0].max_abs_along_m, oc10.windows[0].max_abs_along_m, 1e-3);
  EXPECT_NEAR(rates.windows[0].max_abs_across_m, oc10.windows[0].max_abs_across_m, 1e-3);
  EXPECT_GT(rates.windows[1].max_abs_across_m, oc10.windows[1].max_abs_across_m);
  EXPECT_NEAR(quantized.windows[0].mean_abs_along_m, 50.0 * std::sin(0.35 * kDeg), 0.05);
  for (int i : {0, 2}) {
    EXPECT_NEAR(oc.windows[i].mean_abs_along_m, quantized.windows[i].mean_abs_along_m, 0.02);
  }
  // Dead reckoning is what makes 10 s intervals workable: HOLD costs more (and loses the
  // virtual vehicle altogether, docs/ais_rate.md).
  const sim::StationRun hold = station("ais.oc", overrides_of("ais_hold"));
  ASSERT_TRUE(hold.summary.finite);
  EXPECT_GT(hold.windows[0].max_abs_along_m, oc.windows[0].max_abs_along_m);
  EXPECT_GT(hold.windows[1].max_abs_across_m, 2.0 * oc.windows[1].max_abs_across_m);
}

TEST(AisRate, ReportBlendSmoothsTheStepsOfAStraightLeg) {
  // link.report_blend_s = 3 (control::ReportBlend): on the straight legs the sway force and
  // yaw moment peaks at each report (the codec's heading steps) come down (measured Y 867 ->
  // 344 kN, N 2.30 -> 1.46 MN m at 12 kn), the station error does not grow; in the turn the
  // yaw peak comes down by a quarter only (98 -> 73 MN m: docs/ais_rate.md).
  const sim::StationRun plain = station("ais.oc", {});
  const sim::StationRun blend = station("ais.oc", overrides_of("ais_blend_3s"));
  for (int i : {0, 2}) {
    EXPECT_LT(blend.windows[i].max_abs_tau_b.y(), 0.6 * plain.windows[i].max_abs_tau_b.y()) << i;
    EXPECT_LT(blend.windows[i].max_abs_tau_b.z(), 0.9 * plain.windows[i].max_abs_tau_b.z()) << i;
    EXPECT_LT(blend.windows[i].max_abs_along_m, plain.windows[i].max_abs_along_m + 0.01) << i;
    EXPECT_LT(blend.windows[i].max_abs_across_m, plain.windows[i].max_abs_across_m + 0.01) << i;
  }
  EXPECT_LT(blend.windows[1].max_abs_tau_b.z(), 0.8 * plain.windows[1].max_abs_tau_b.z());
  EXPECT_LT(blend.windows[1].max_abs_across_m, 2.0);
  // Off by default: the builtin scenarios use a new report at once (the thesis).
  EXPECT_EQ(sim::setup_from_config(config::load_builtin_scenario("ais.oc")).link->report_blend_s,
            0.0);
}

TEST(AisRate, ThrustLimitedAtEightKnots) {
  // ais.oc.8kn / ais.vv.8kn: 8 kn then 9 kn with Cybership II's Froude-scaled limits (704 kN,
  // 527 kN, 36.9 MN m). At 10 Hz no step saturates; with AIS (UTC-second stamps) the station
  // holds to decimetres on the straight legs (measured along 0.33-0.55 m, across 0.08-0.17 m),
  // the observer-controller saturating in 8-29 % of the steps there (its sway and yaw peaks at
  // the reports) and 70 % in the turn, the virtual vehicle with the feedforward never on the
  // straight legs and 18 % in the turn. Stamped at arrival the supply ship falls metres behind
  // and is saturated most of the time.
  const std::vector<sim::StationWindow> w = sim::ais_rate_windows_8kn();
  const auto run8 = [&](const std::string& id, const std::vector<std::string>& o) {
    return sim::run_station_keeping(sim::setup_from_config(config::load_builtin_scenario(id, o)),
                                    w);
  };
  const std::vector<std::string> ff = {"coordination.acceleration_feedforward=true"};
  const sim::SimulationSetup s =
      sim::setup_from_config(config::load_builtin_scenario("ais.oc.8kn"));
  ASSERT_TRUE(s.follower_thrust_limits);
  EXPECT_NEAR(s.follower_thrust_limits->surge_n, 703.1e3, 0.1e3);
  const sim::StationRun oc10 = run8("ais.oc.8kn", overrides_of("ten_hz_exact"));
  const sim::StationRun oc = run8("ais.oc.8kn", {});
  const sim::StationRun oc_arr = run8("ais.oc.8kn", overrides_of("ais_arrival"));
  const sim::StationRun vv = run8("ais.vv.8kn", ff);
  const sim::StationRun vv_arr = run8("ais.vv.8kn", with(ff, overrides_of("ais_arrival")));
  print("ais.oc.8kn", oc, w);
  print("ais.vv.8kn ff", vv, w);
  for (const sim::StationRun* r : {&oc10, &oc, &oc_arr, &vv, &vv_arr}) {
    ASSERT_TRUE(r->summary.finite) << r->summary.non_finite_signal;
  }
  for (int i : {0, 1, 2}) EXPECT_EQ(oc10.windows[i].saturated_fraction, 0.0) << i;
  // The steady surge thrust: 483 kN at 8 kn, 633 kN at 9 kn, under the 704 kN limit.
  EXPECT_NEAR(oc10.windows[0].mean_abs_tau_b.x(), 483e3, 2e3);
  EXPECT_NEAR(oc10.windows[2].mean_abs_tau_b.x(), 633e3, 2e3);
  for (const sim::StationRun* r : {&oc, &vv}) {
    for (int i : {0, 2}) {
      EXPECT_LT(r->windows[i].max_abs_along_m, 0.7) << i;
      EXPECT_LT(r->windows[i].max_abs_across_m, 0.3) << i;
    }
    EXPECT_LT(r->windows[1].max_abs_across_m, 3.0);
  }
  for (int i : {0, 2}) {
    EXPECT_LT(oc.windows[i].saturated_fraction, 0.4) << i;
    EXPECT_EQ(vv.windows[i].saturated_fraction, 0.0) << i;
    EXPECT_GT(oc_arr.windows[i].mean_abs_along_m, 5.0) << i;
    EXPECT_GT(vv_arr.windows[i].mean_abs_along_m, 3.0) << i;
    EXPECT_GT(oc_arr.windows[i].saturated_fraction, 0.5) << i;
    EXPECT_GT(vv_arr.windows[i].saturated_fraction, 0.3) << i;
  }
  EXPECT_GT(oc.windows[1].saturated_fraction, 0.3);  // the turn: yaw at its limit
  EXPECT_LT(vv.windows[1].saturated_fraction, 0.3);
}

TEST(AisRate, BaselineScenarioIsTheTenHertzCase) {
  // ais.oc.10hz (its own link block) and ais.oc with the ten_hz_exact overrides (the AIS path
  // with everything off) are the same run, to the WGS84 round trip.
  const sim::StationRun file = station("ais.oc.10hz", {});
  const sim::StationRun study = station("ais.oc", overrides_of("ten_hz_exact"));
  ASSERT_EQ(file.summary.link->sent, study.summary.link->sent);
  for (size_t i = 0; i < file.windows.size(); ++i) {
    EXPECT_NEAR(file.windows[i].max_abs_along_m, study.windows[i].max_abs_along_m, 1e-6);
    EXPECT_NEAR(file.windows[i].max_abs_across_m, study.windows[i].max_abs_across_m, 1e-6);
    EXPECT_NEAR(file.windows[i].max_abs_heading_rad, study.windows[i].max_abs_heading_rad, 1e-8);
  }
}

TEST(AisRate, FullScaleRunIsTheModelScaleRunScaled) {
  // Froude similarity of the whole closed loop: ais.oc.10hz (both ships and the gains scaled
  // 1:70) against the model-scale run with every time / sqrt(70), length / 70 and the
  // thesis's gains as they are: the errors agree as e_full = 70 e_model at t_full =
  // sqrt(70) t_model. (rho 1.025 scales every force and gain alike: no effect on motion.)
  const double l = 70.0, s = std::sqrt(70.0);
  const auto num = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  const config::Scenario full = config::load_builtin_scenario("ais.oc.10hz");
  const config::Pose& fp = full.follower().initial_pose();
  const config::Pose& ep = full.coordination().estimator().initial_pose();
  const std::vector<std::string> model = {
      "duration_s=" + num(1300 / s),
      "control_rate_hz=" + num(20 * s),
      "plant_rate_hz=" + num(40 * s),
      "leader.froude_scale=1",
      "leader.froude_density_ratio=1",
      "follower.froude_scale=1",
      "follower.froude_density_ratio=1",
      "coordination.gains_froude_scale=1",
      "leader.initial_velocity.surge_m_s=" + num(6.1733333333333333 / s),
      "follower.initial_velocity.surge_m_s=" + num(6.1733333333333333 / s),
      "leader.autopilot.kp.diag=[0.25,0.25,0.25]",
      "leader.autopilot.kd.diag=[1,1,1]",
      "leader.plan[0].straight.duration_s=" + num(600 / s),
      "leader.plan[1].turn.duration_s=" + num(120 / s),
      "leader.plan[1].turn.rate_rad_s=" + num(0.004363323129985824 * s),
      "leader.plan[2].straight.duration_s=" + num(280 / s),
      "leader.plan[3].speed_change.duration_s=" + num(60 / s),
      "leader.plan[3].speed_change.to_speed_m_s=" + num(8.2311111111111111 / s),
      "follower.initial_pose.north_m=" + num(fp.north_m() / l),
      "follower.initial_pose.east_m=" + num(fp.east_m() / l),
      "coordination.estimator.initial_pose.north_m=" + num(ep.north_m() / l),
      "coordination.estimator.initial_pose.east_m=" + num(ep.east_m() / l),
      "reference.distance_m=" + num(50 / l),
      "reference.min_separation_m=" + num(20 / l),
      "link.report_period_s=" + num(0.1 / s),
  };
  std::vector<double> e_full, e_model;
  sim::RunOptions of, om;
  of.on_sample = [&](const sim::Sample& x) { e_full.push_back(x.position_error_m); };
  om.on_sample = [&](const sim::Sample& x) { e_model.push_back(x.position_error_m); };
  const sim::Summary sf = sim::run(sim::setup_from_config(full), of);
  const sim::Summary sm =
      sim::run(sim::setup_from_config(config::load_builtin_scenario("ais.oc.10hz", model)), om);
  ASSERT_TRUE(sf.finite && sm.finite);
  ASSERT_EQ(e_full.size(), e_model.size());
  // To rounding (1e-11 m) up to the speed change at 1000 s; after it about 1e-4 of the error:
  // its acceleration step starts exactly on a plant step at full scale, and the model-scale
  // segment start (600 + 120 + 280 s, each / sqrt(70)) falls a rounding error to one side of
  // it, so one RK4 stage sees the other side of the step.
  double worst_before = 0.0, worst = 0.0, largest = 0.0;
  for (size_t k = 0; k < e_full.size(); ++k) {
    const double d = std::abs(e_full[k] / l - e_model[k]);
    if (k < 20000) worst_before = std::max(worst_before, d);  // 1000 s at 20 Hz
    worst = std::max(worst, d);
    largest = std::max(largest, e_model[k]);
  }
  std::printf(
      "[ figures  ] similarity: max |e_full / 70 - e_model| = %.3g m before 1000 s, %.3g m in "
      "all (max e_model %.3g m)\n",
      worst_before, worst, largest);
  EXPECT_GT(largest, 1e-3);  // the run has errors worth comparing (the turn, the speed change)
  EXPECT_LT(worst_before, 1e-9);
  EXPECT_LT(worst, 1e-3 * largest);
  // The thrust scales by rho lambda^3 (surge, sway) and rho lambda^4 (yaw).
  EXPECT_NEAR(sf.max_abs_tau_b.x() / sm.max_abs_tau_b.x(), 1.025 * l * l * l,
              1e-6 * 1.025 * l * l * l);
}

TEST(AisRate, ScaledShipsAndTheirThrust) {
  // The ships of the family (docs/ais_rate.md, "Ships"): lengths, and Cybership II's limits
  // Froude-scaled against the thrust the supply ship needs to make 12 kn.
  const sim::SimulationSetup s = sim::setup_from_config(config::load_builtin_scenario("ais.oc"));
  EXPECT_NEAR(s.follower_params.length_m, 87.85, 1e-9);
  EXPECT_NEAR(s.leader_params.length_m, 158.9, 1e-9);
  EXPECT_FALSE(s.follower_thrust_limits);
  const sim::SimulationSetup lim = sim::setup_from_config(
      config::load_builtin_scenario("ais.oc", {"follower.model_thrust_limits=true"}));
  ASSERT_TRUE(lim.follower_thrust_limits);
  EXPECT_NEAR(lim.follower_thrust_limits->surge_n, 703.1e3, 0.1e3);
  EXPECT_NEAR(lim.follower_thrust_limits->sway_n, 527.3e3, 0.1e3);
  EXPECT_NEAR(lim.follower_thrust_limits->yaw_nm, 36.91e6, 0.01e6);
  // Steady surge thrust at 12 kn (10 Hz run, steady window): 1.27 MN, over the scaled limit.
  const sim::StationRun r = station("ais.oc.10hz", {});
  EXPECT_NEAR(r.windows[0].mean_abs_tau_b.x(), 1.270e6, 0.005e6);
  EXPECT_GT(r.windows[0].mean_abs_tau_b.x(), lim.follower_thrust_limits->surge_n);
}

TEST(AisRate, ConfigErrorsNameTheField) {
  const auto field_of = [](const std::vector<std::string>& o) -> std::string {
    try {
      sim::setup_from_config(config::load_builtin_scenario("ais.oc", o));
    } catch (const config::ConfigError& e) {
      return e.field_path();
    }
    return "(accepted)";
  };
  EXPECT_EQ(field_of({"follower.froude_scale=1"}), "follower.froude_density_ratio");
  EXPECT_EQ(field_of({"follower.model_thrust_limits=true", "follower.thrust_limits.enabled=true"}),
            "follower.model_thrust_limits");
  EXPECT_EQ(field_of({"follower.froude_scale=0.9"}), "follower.froude_scale");
  EXPECT_EQ(field_of({"link.ais.report_period_s=1"}), "link.ais.report_period_s");
  EXPECT_EQ(field_of({"link.report_blend_s=2", "link.between_samples=hold"}),
            "link.report_blend_s");
  EXPECT_EQ(field_of({"link.report_blend_s=-1"}), "link.report_blend_s");
}

TEST(AisRate, Table) {
  const std::string md = sim::ais_rate_tables();
  std::cout << md;
  EXPECT_NE(md.find("| ten_hz_exact | steady_12kn |"), std::string::npos);
  if (const char* out = std::getenv("ALONGSIDE_AIS_RATE_TABLE"); out != nullptr && *out != 0) {
    std::ofstream(out) << md;
  }
}

}  // namespace
}  // namespace alongside
