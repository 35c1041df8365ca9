#include "common/sim/studies.h"

#include <initializer_list>
#include <stdexcept>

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

std::vector<std::string> study_names() { return {"degradation", "robustness"}; }

std::vector<StudyCase> study_cases(std::string_view name) {
  if (name == "robustness") return robustness_cases();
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
