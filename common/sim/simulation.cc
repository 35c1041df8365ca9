#include "common/sim/simulation.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/model/angles.h"

namespace alongside::sim {
namespace {

std::uint64_t split_mix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Names the first non-finite entry of a vector, or returns false.
bool first_non_finite(const Eigen::Vector3d& v, const char* name, std::string& out) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i])) {
      std::ostringstream s;
      s << name << "[" << i << "]";
      out = s.str();
      return true;
    }
  }
  return false;
}

std::string scheme_name(Scheme s) {
  return s == Scheme::kObserverController ? "observer_controller" : "virtual_vehicle";
}
std::string feedback_name(Feedback f) { return f == Feedback::kState ? "state" : "output"; }

}  // namespace

std::unique_ptr<control::CoordinationLaw> make_coordination_law(const SimulationSetup& setup) {
  const bool linear_only =
      setup.control_model_linear_damping_only || setup.feedback == Feedback::kOutput;
  auto control_model = std::make_shared<const model::VesselModel>(
      model::with_model_errors(setup.follower_params, setup.control_model_scale, linear_only));
  if (setup.scheme != Scheme::kObserverController) {
    throw std::invalid_argument("scheme virtual_vehicle is not implemented yet");
  }
  if (setup.feedback == Feedback::kState) {
    return std::make_unique<control::ObserverControllerStateFeedback>(
        control_model, setup.gains, setup.reference, setup.estimator_initial, setup.discretization);
  }
  return std::make_unique<control::ObserverControllerOutputFeedback>(
      control_model, setup.gains, setup.reference, setup.estimator_initial, setup.discretization);
}

Summary run(const SimulationSetup& setup, const RunOptions& options) {
  if (!(setup.duration_s > 0.0) || !(setup.control_rate_hz > 0.0) || !(setup.plant_rate_hz > 0.0)) {
    throw std::invalid_argument(
        "simulation: duration_s, control_rate_hz and plant_rate_hz must be > 0");
  }
  const double ratio = setup.plant_rate_hz / setup.control_rate_hz;
  const long substeps = std::lround(ratio);
  if (substeps < 1 || std::abs(ratio - static_cast<double>(substeps)) > 1e-9 * ratio) {
    throw std::invalid_argument("simulation: plant_rate_hz (" +
                                std::to_string(setup.plant_rate_hz) +
                                ") must be an integer multiple of control_rate_hz (" +
                                std::to_string(setup.control_rate_hz) + ")");
  }
  const double dt_c = 1.0 / setup.control_rate_hz;
  const double dt_p = dt_c / static_cast<double>(substeps);
  const long n_steps = std::lround(setup.duration_s * setup.control_rate_hz);

  const model::VesselModel leader_model(setup.leader_params);
  const model::VesselModel follower_model(setup.follower_params);
  const control::LeaderAutopilot autopilot(leader_model, setup.leader_plan, setup.leader_autopilot,
                                           setup.leader_thrust_limits);
  std::unique_ptr<control::CoordinationLaw> law = make_coordination_law(setup);

  const EnvironmentSetup& env = setup.environment;
  std::uint64_t seed = setup.seed;
  model::ForceBias follower_bias(env.bias_b, env.bias_noise_sigma_b, env.bias_clip_sigmas,
                                 split_mix(seed));
  model::MeasurementNoise leader_meas(env.measurement_n, env.measurement_sigma_n,
                                      Eigen::Vector3d::Zero(), env.measurement_clip_sigmas,
                                      split_mix(seed));
  model::MeasurementNoise follower_meas(env.measurement_n, env.measurement_sigma_n,
                                        env.velocity_measurement_sigma_n,
                                        env.measurement_clip_sigmas, split_mix(seed));

  Summary sum;
  sum.scenario = setup.scenario_id;
  sum.scheme = scheme_name(setup.scheme);
  sum.feedback = feedback_name(setup.feedback);
  sum.steady_from_s = options.steady_from_s.value_or(0.5 * setup.duration_s);
  const bool state_feedback = setup.feedback == Feedback::kState;

  model::VesselState leader = setup.leader_initial;
  model::VesselState follower = setup.follower_initial;
  double last_unsettled_t = -1.0;
  bool last_unsettled_is_final = false;
  double sum_sq = 0.0;
  long steady_n = 0;
  long saturated_n = 0;
  long steps_run = 0;
  double t = 0.0;

  for (long k = 0; k <= n_steps; ++k) {
    t = static_cast<double>(k) * dt_c;
    Sample s;
    s.t_s = t;
    s.leader = leader;
    s.follower = follower;
    std::string bad;
    if (first_non_finite(leader.eta_n, "leader.eta_n", bad) ||
        first_non_finite(leader.nu_b, "leader.nu_b", bad) ||
        first_non_finite(follower.eta_n, "follower.eta_n", bad) ||
        first_non_finite(follower.nu_b, "follower.nu_b", bad)) {
      sum.finite = false;
      sum.non_finite_signal = bad;
      sum.non_finite_time_s = t;
      break;
    }
    s.leader_eta_dot_n = leader.eta_dot_n();
    s.follower_eta_dot_n = follower.eta_dot_n();
    s.x_r_n = control::reference_pose(leader.eta_n, setup.reference);
    s.x_dot_r_n = control::reference_velocity(leader.eta_n, s.leader_eta_dot_n, setup.reference);

    control::CoordinationMeasurements m;
    m.t_s = t;
    m.leader_eta_n = leader_meas.measure_pose(leader.eta_n, t);
    m.follower_eta_n = follower_meas.measure_pose(follower.eta_n, t);
    if (state_feedback) m.follower_eta_dot_n = follower_meas.measure_velocity(s.follower_eta_dot_n);
    const control::CoordinationCommand cmd = law->step(m, dt_c);
    s.estimates = cmd.estimates;
    s.tau_b_commanded = cmd.tau_b;
    if (first_non_finite(cmd.tau_b, "tau_b", bad) ||
        first_non_finite(cmd.estimates.e_hat_n, "estimates.e_hat_n", bad) ||
        first_non_finite(cmd.estimates.x_dot_r_hat_n, "estimates.x_dot_r_hat_n", bad) ||
        first_non_finite(cmd.estimates.x_ddot_r_hat_n, "estimates.x_ddot_r_hat_n", bad)) {
      sum.finite = false;
      sum.non_finite_signal = bad;
      sum.non_finite_time_s = t;
      break;
    }
    s.tau_b_applied = cmd.tau_b;
    if (setup.follower_thrust_limits) {
      s.saturated = model::saturate(s.tau_b_applied, *setup.follower_thrust_limits);
    }

    s.position_error_m = (follower.eta_n.head<2>() - s.x_r_n.head<2>()).norm();
    s.heading_error_rad = std::abs(model::wrap_to_pi(follower.eta_n.z() - s.x_r_n.z()));
    s.velocity_error_m_s = (s.follower_eta_dot_n.head<2>() - s.x_dot_r_n.head<2>()).norm();

    ++steps_run;
    if (s.saturated) ++saturated_n;
    sum.max_abs_tau_b = sum.max_abs_tau_b.cwiseMax(s.tau_b_applied.cwiseAbs());
    if (s.position_error_m >= options.settling_threshold_m) {
      last_unsettled_t = t;
      last_unsettled_is_final = true;
    } else {
      last_unsettled_is_final = false;
    }
    if (t >= sum.steady_from_s - 1e-9) {
      ++steady_n;
      sum_sq += s.position_error_m * s.position_error_m;
      sum.max_position_error_m = std::max(sum.max_position_error_m, s.position_error_m);
      sum.max_heading_error_rad = std::max(sum.max_heading_error_rad, s.heading_error_rad);
      sum.max_velocity_error_m_s = std::max(sum.max_velocity_error_m_s, s.velocity_error_m_s);
    }
    if (options.on_sample) options.on_sample(s);
    if (k == n_steps) break;
    if (options.should_stop && options.should_stop()) {
      sum.stopped_early = true;
      break;
    }

    for (long j = 0; j < substeps; ++j) {
      const double tp = t + static_cast<double>(j) * dt_p;
      const Eigen::Vector3d tau_leader = autopilot.thrust_b(tp, leader.eta_n, leader.eta_dot_n());
      const Eigen::Vector3d w_follower = follower_bias.sample(tp);
      leader = model::step_rk4(leader_model, leader, tau_leader, Eigen::Vector3d::Zero(),
                               model::OceanCurrent{}, tp, dt_p);
      follower = model::step_rk4(follower_model, follower, s.tau_b_applied, w_follower, env.current,
                                 tp, dt_p);
    }
  }

  sum.duration_s = t;
  sum.rms_position_error_m = steady_n > 0 ? std::sqrt(sum_sq / static_cast<double>(steady_n)) : 0.0;
  sum.saturated_fraction =
      steps_run > 0 ? static_cast<double>(saturated_n) / static_cast<double>(steps_run) : 0.0;
  if (sum.finite && !last_unsettled_is_final) {
    sum.settling_time_s = last_unsettled_t < 0.0 ? 0.0 : last_unsettled_t + dt_c;
  }
  return sum;
}

}  // namespace alongside::sim
