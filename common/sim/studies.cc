#include "common/sim/studies.h"

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/config/scenario_loader.h"
#include "common/model/angles.h"
#include "common/sim/scenario_setup.h"

namespace alongside::sim {
namespace {

// Control-model errors (Sec. 5.3.1): parameters scaled by 1.5, the nonlinear damping D_N
// dropped from the model the scheme uses.
std::vector<std::string> model_errors() {
  return {"control_model.parameter_scale=1.5", "control_model.linear_damping_only=true"};
}

// (5.6) v_c = -[0, 0.2, 0] - [0.1, 0.1, 0.1] sin(0.1 t), m/s (NED).
std::vector<std::string> current() {
  return {"environment.current.mean_n.y=-0.2", "environment.current.amplitude_n.x=-0.1",
          "environment.current.amplitude_n.y=-0.1", "environment.current.amplitude_n.z=-0.1",
          "environment.current.frequency_rad_s=0.1"};
}

// (5.7) w = [0, 0.1, 0] + [0.05, 0.05, 0.05] sin(0.1 t) + w_n, sigma(w_n) = 0.05 N (body).
std::vector<std::string> bias() {
  return {"environment.bias.mean_b.y=0.1",         "environment.bias.amplitude_b.x=0.05",
          "environment.bias.amplitude_b.y=0.05",   "environment.bias.amplitude_b.z=0.05",
          "environment.bias.frequency_rad_s=0.1",  "environment.bias.noise_sigma_b.x=0.05",
          "environment.bias.noise_sigma_b.y=0.05", "environment.bias.noise_sigma_b.z=0.05"};
}

// (5.8) y = x + [0.01, 0.01, 0.01] sin(t) + v_n, sigma(v_n) = 0.02 (m, m, rad).
std::vector<std::string> noise() {
  return {"environment.measurement.amplitude_n.x=0.01",
          "environment.measurement.amplitude_n.y=0.01",
          "environment.measurement.amplitude_n.z=0.01",
          "environment.measurement.frequency_rad_s=1",
          "environment.measurement.noise_sigma_n.x=0.02",
          "environment.measurement.noise_sigma_n.y=0.02",
          "environment.measurement.noise_sigma_n.z=0.02"};
}

// Sec. 1 limits of Cybership II: |tau_X| <= 2 N, |tau_Y| <= 1.5 N, |tau_N| <= 1.5 N m.
std::vector<std::string> saturation() { return {"follower.thrust_limits.enabled=true"}; }

std::vector<std::string> concat(std::initializer_list<std::vector<std::string>> parts) {
  std::vector<std::string> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

}  // namespace

std::vector<StudyCase> robustness_cases() {
  return {
      {"ideal", "no disturbance: exact control model, calm water, perfect measurements", {}},
      {"model_errors", "control model parameters +50 %, linear damping only", model_errors()},
      {"current", "ocean current (5.6): 0.2 m/s westward, +- 0.1 m/s per axis at 0.1 rad/s",
       current()},
      {"bias", "force bias (5.7): 0.1 N in sway, +- 0.05 per axis at 0.1 rad/s, noise sigma 0.05",
       bias()},
      {"noise", "measurement noise (5.8): 0.01 sin(t) + white noise sigma 0.02 on both poses",
       noise()},
      {"saturation", "follower thrust limits 2 N, 1.5 N, 1.5 N m", saturation()},
      {"all", "model errors + current + bias + noise, no thrust limits (Fig. 5.8)",
       concat({model_errors(), current(), bias(), noise()})},
      {"all_saturated", "model errors + current + bias + noise with thrust limits",
       concat({model_errors(), current(), bias(), noise(), saturation()})},
  };
}

std::vector<DegradationPoint> degradation_points() {
  // 50 Hz own fixes (the vessel's rate in the fleet), dead reckoning between samples.
  const std::vector<std::string> link = {"link.own_state_period_s=0.02",
                                         "link.between_samples=extrapolate"};
  const auto number = [](double v) {
    std::string t = std::to_string(v);
    t.erase(t.find_last_not_of('0') + 1);
    if (!t.empty() && t.back() == '.') t.pop_back();
    return t;
  };
  std::vector<DegradationPoint> out;
  for (const char* sweep : {"bernoulli", "gilbert_elliott"}) {
    const bool bursts = sweep[0] == 'g';
    for (int percent = 0; percent <= 70; percent += 10) {
      const double rate = percent / 100.0;
      std::vector<std::string> o = concat({link, {"link.report_period_s=0.1"}});
      o.push_back("link.loss.rate=" + number(rate));
      if (bursts && percent > 0) o.push_back("link.loss.mean_burst_s=1");
      out.push_back({sweep,
                     rate,
                     {std::string(sweep) + "_" + std::to_string(percent),
                      std::to_string(percent) + " % of 10 Hz reports lost" +
                          (bursts ? " in bursts of 1 s mean" : ", independently"),
                      o}});
    }
  }
  for (const double period : {0.1, 0.2, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0}) {
    std::string tag = number(period);
    for (char& c : tag) c = c == '.' ? 'p' : c;
    out.push_back({"report_period",
                   period,
                   {"report_period_" + tag, "a lossless report every " + number(period) + " s",
                    concat({link, {"link.report_period_s=" + number(period)}})}});
  }
  return out;
}

std::vector<StudyCase> ais_rate_cases() {
  // The AIS path with everything off is the 10 Hz exact link: a report every 0.1 s, unrounded,
  // the state at its transmission with its true source time (ais_leader_report round-trips
  // WGS84 to ~1e-9 m).
  const std::vector<std::string> exact_time = {
      "link.ais.fix_on_utc_second=false", "link.ais.time_stamp=source_time", "link.jitter_s=0"};
  const std::vector<std::string> unrounded = {"link.ais.quantize=false"};
  return {
      {"ten_hz_exact",
       "exact leader reports every 0.1 s, true source time (the baseline, as ais.*.10hz)",
       concat({{"link.ais.class_a_intervals=false", "link.ais.report_period_s=0.1"},
               unrounded,
               exact_time})},
      {"ais_rates",
       "class A intervals (10 s straight, 3 1/3 s turning, 6 s at 16 kn), exact values",
       concat({unrounded, exact_time})},
      {"ais_quantized", "class A intervals, every report through the AIS codec, true source time",
       exact_time},
      {"ais",
       "class A, AIS codec, positions of the 1 Hz fix before transmission, arrival U[0, 1] s "
       "after it, stamped with the fix time from the UTC second: the scenario",
       {}},
      {"ais_arrival",
       "as ais, but stamped with the arrival (fix age + U[0, 1] s late)",
       {"link.ais.time_stamp=arrival"}},
      {"ais_blend_3s",
       "as ais, each new report brought in over 3 s (link.report_blend_s, beyond the thesis)",
       {"link.report_blend_s=3"}},
      {"ais_loss_10", "as ais, 10 % of the reports lost independently", {"link.loss.rate=0.1"}},
      {"ais_hold",
       "as ais, HOLD between reports instead of dead reckoning",
       {"link.between_samples=hold"}},
  };
}

std::vector<StationWindow> ais_rate_windows() {
  return {{"steady_12kn", "straight at 12 kn, 300-600 s", 300.0, 600.0},
          {"turn", "30 deg turn at 0.25 deg/s and a minute after, 600-780 s", 600.0, 780.0},
          {"steady_16kn", "straight at 16 kn, 1150-1300 s", 1150.0, 1300.0}};
}

std::vector<StationWindow> ais_rate_windows_8kn() {
  return {{"steady_8kn", "straight at 8 kn, 300-600 s", 300.0, 600.0},
          {"turn", "30 deg turn at 0.25 deg/s and a minute after, 600-780 s", 600.0, 780.0},
          {"steady_9kn", "straight at 9 kn, 1150-1300 s", 1150.0, 1300.0}};
}

StationRun run_station_keeping(const SimulationSetup& setup,
                               const std::vector<StationWindow>& windows) {
  StationRun out;
  out.windows.resize(windows.size());
  RunOptions options;
  options.on_sample = [&](const Sample& s) {
    const double psi_m = s.leader.eta_n.z();
    const Eigen::Vector2d d = s.follower.eta_n.head<2>() - s.x_r_n.head<2>();
    const double along = std::cos(psi_m) * d.x() + std::sin(psi_m) * d.y();
    const double across = -std::sin(psi_m) * d.x() + std::cos(psi_m) * d.y();
    const double heading = std::abs(model::wrap_to_pi(s.follower.eta_n.z() - s.x_r_n.z()));
    const Eigen::Vector3d tau = s.tau_b_applied.cwiseAbs();
    for (size_t i = 0; i < windows.size(); ++i) {
      if (s.t_s < windows[i].from_s - 1e-9 || s.t_s > windows[i].to_s + 1e-9) continue;
      StationStats& w = out.windows[i];
      ++w.samples;
      w.mean_abs_along_m += std::abs(along);
      w.max_abs_along_m = std::max(w.max_abs_along_m, std::abs(along));
      w.mean_abs_across_m += std::abs(across);
      w.max_abs_across_m = std::max(w.max_abs_across_m, std::abs(across));
      w.mean_abs_heading_rad += heading;
      w.max_abs_heading_rad = std::max(w.max_abs_heading_rad, heading);
      w.mean_abs_tau_b += tau;
      w.max_abs_tau_b = w.max_abs_tau_b.cwiseMax(tau);
      if (s.saturated) w.saturated_fraction += 1.0;
    }
  };
  out.summary = run(setup, options);
  for (StationStats& w : out.windows) {
    if (w.samples == 0) continue;
    const double n = static_cast<double>(w.samples);
    w.mean_abs_along_m /= n;
    w.mean_abs_across_m /= n;
    w.mean_abs_heading_rad /= n;
    w.mean_abs_tau_b /= n;
    w.saturated_fraction /= n;
  }
  return out;
}

std::string ais_rate_tables() {
  struct SchemeRow {
    const char* title;
    const char* scenario;
    std::vector<std::string> overrides;
    std::vector<StationWindow> windows;
  };
  const std::vector<SchemeRow> schemes = {
      {"Observer-controller (ais.oc; thesis Ch. 3, Table 5.1 gains)",
       "ais.oc",
       {},
       ais_rate_windows()},
      {"Virtual vehicle, thesis law (ais.vv; Ch. 4, Table 5.2 gains)",
       "ais.vv",
       {},
       ais_rate_windows()},
      {"Virtual vehicle with the acceleration feedforward (ais.vv, "
       "coordination.acceleration_feedforward=true; beyond the thesis)",
       "ais.vv",
       {"coordination.acceleration_feedforward=true"},
       ais_rate_windows()},
      {"Observer-controller at 8 kn, thrust-limited (ais.oc.8kn)",
       "ais.oc.8kn",
       {},
       ais_rate_windows_8kn()},
      {"Virtual vehicle with the feedforward at 8 kn, thrust-limited (ais.vv.8kn, "
       "coordination.acceleration_feedforward=true)",
       "ais.vv.8kn",
       {"coordination.acceleration_feedforward=true"},
       ais_rate_windows_8kn()},
  };
  const double deg = 180.0 / std::numbers::pi;
  std::ostringstream md;
  char buf[512];
  for (const SchemeRow& scheme : schemes) {
    const std::vector<StationWindow>& windows = scheme.windows;
    md << "### " << scheme.title << "\n\n"
       << "| case | window | along mean / max (m) | across mean / max (m) | heading mean / max "
          "(deg) | X mean / max (kN) | Y mean / max (kN) | N mean / max (MN m) | saturated (%) | "
          "reports accepted / sent | max report age (s) | time older than 10 s (s) |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const StudyCase& c : ais_rate_cases()) {
      const StationRun r =
          run_station_keeping(setup_from_config(config::load_builtin_scenario(
                                  scheme.scenario, concat({scheme.overrides, c.overrides}))),
                              windows);
      if (!r.summary.finite) {
        std::snprintf(
            buf, sizeof buf, "| %s | diverged: %s non-finite at %.1f s | | | | | | | | | | |\n",
            c.name.c_str(), r.summary.non_finite_signal.c_str(), r.summary.non_finite_time_s);
        md << buf;
        continue;
      }
      for (size_t i = 0; i < windows.size(); ++i) {
        const StationStats& w = r.windows[i];
        std::string link_cells = " | | |";
        if (i == 0 && r.summary.link) {
          const LinkCounts& l = *r.summary.link;
          char cells[128];
          std::snprintf(cells, sizeof cells, "%ld / %ld | %.1f | %.1f |", l.accepted, l.sent,
                        l.max_report_age_s, l.stale_s);
          link_cells = cells;
        }
        std::snprintf(buf, sizeof buf,
                      "| %s | %s | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.0f / %.0f | %.0f / "
                      "%.0f | %.2f / %.2f | %.1f | %s\n",
                      i == 0 ? c.name.c_str() : "", windows[i].name.c_str(), w.mean_abs_along_m,
                      w.max_abs_along_m, w.mean_abs_across_m, w.max_abs_across_m,
                      w.mean_abs_heading_rad * deg, w.max_abs_heading_rad * deg,
                      w.mean_abs_tau_b.x() * 1e-3, w.max_abs_tau_b.x() * 1e-3,
                      w.mean_abs_tau_b.y() * 1e-3, w.max_abs_tau_b.y() * 1e-3,
                      w.mean_abs_tau_b.z() * 1e-6, w.max_abs_tau_b.z() * 1e-6,
                      100.0 * w.saturated_fraction, link_cells.c_str());
        md << buf;
      }
    }
    md << "\n";
  }
  return md.str();
}

std::vector<std::string> study_names() { return {"ais_rate", "degradation", "robustness"}; }

std::vector<StudyCase> study_cases(std::string_view name) {
  if (name == "robustness") return robustness_cases();
  if (name == "ais_rate") return ais_rate_cases();
  if (name == "degradation") {
    std::vector<StudyCase> cases;
    for (const DegradationPoint& p : degradation_points()) cases.push_back(p.study_case);
    return cases;
  }
  std::string valid;
  for (const auto& n : study_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown study '" + std::string(name) + "' (valid: " + valid + ")");
}

}  // namespace alongside::sim
