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

std::vector<std::string> study_names() { return {"robustness"}; }

std::vector<StudyCase> study_cases(std::string_view name) {
  if (name == "robustness") return robustness_cases();
  std::string valid;
  for (const auto& n : study_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown study '" + std::string(name) + "' (valid: " + valid + ")");
}

}  // namespace alongside::sim
