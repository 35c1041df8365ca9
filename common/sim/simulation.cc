#include "common/sim/simulation.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/control/dead_reckoning.h"
#include "common/control/report_blend.h"
#include "common/control/trapezoid_line.h"
#include "common/model/angles.h"
#include "common/model/two_link_arm.h"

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
  // The output-feedback observer-controller assumes linear damping (Assumption 3.1); the
  // virtual vehicle's output feedback uses the full damping d* (4.40).
  const bool linear_only =
      setup.control_model_linear_damping_only ||
      (setup.scheme == Scheme::kObserverController && setup.feedback == Feedback::kOutput);
  auto control_model = std::make_shared<const model::VesselModel>(
      model::with_model_errors(setup.follower_params, setup.control_model_scale, linear_only));
  const CoordinationGains& g = setup.gains;
  std::unique_ptr<control::CoordinationLaw> law;
  if (setup.scheme == Scheme::kVirtualVehicle) {
    const control::VirtualVehicleGains<3> vv{g.kp, g.kd, g.l1, g.l2, g.lambda, g.a, g.b};
    law = std::make_unique<control::VirtualVehicle>(
        control_model, vv,
        setup.feedback == Feedback::kState ? control::VirtualVehicleFeedback::kState
                                           : control::VirtualVehicleFeedback::kOutput,
        setup.acceleration_feedforward, setup.reference,
        setup.estimator_initial.follower_pose_guess_n, setup.discretization);
  } else {
    const control::ObserverControllerGains oc{g.kp, g.kd, g.l1, g.l2, g.lambda};
    if (setup.feedback == Feedback::kState) {
      law = std::make_unique<control::ObserverControllerStateFeedback>(
          control_model, oc, setup.reference, setup.estimator_initial, setup.discretization);
    } else {
      law = std::make_unique<control::ObserverControllerOutputFeedback>(
          control_model, oc, setup.reference, setup.estimator_initial, setup.discretization);
    }
  }
  law->front_end().set_min_separation(setup.min_separation_m);
  if (setup.dynamic_sync) law->front_end().enable_dynamic_sync(*setup.dynamic_sync);
  return law;
}

namespace {

// Rates: the control period and the number of plant steps in it.
struct Timing {
  double dt_c, dt_p;
  long substeps, n_steps;
};

Timing timing(const SimulationSetup& setup) {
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
  return {dt_c, dt_c / static_cast<double>(substeps), substeps,
          std::lround(setup.duration_s * setup.control_rate_hz)};
}

// Control steps per link period (0: every step).
long steps_per(double period_s, double dt_c) {
  return period_s > 0.0 ? std::max(1L, std::lround(period_s / dt_c)) : 1L;
}

// The follower's end of a LinkModel (link_model.h): the leader reports through their channel,
// the own fixes at their period, and a step's measurements from them as the distributed
// follower assembles them (services/follower: assemble, between_samples).
class FollowerLink {
 public:
  FollowerLink(const LinkModel& link, const Timing& tm, std::uint64_t seed)
      : link_(link),
        reporter_(link, tm.dt_c),
        own_every_(steps_per(link.own_state_period_s, tm.dt_c)),
        period_ns_(std::llround(tm.dt_c * 1e9)),
        channel_(link, reporter_.nominal_period_s(), seed),
        blend_(link.report_blend_s) {}

  /// Step k: takes the reports and fixes due, delivers what arrived, and fills m (t_s set)
  /// from the newest. @return false while no leader report has arrived (no step then).
  /// @param leader_eta_n, follower_eta_n, follower_eta_dot_n what the sensors measure at t_k.
  /// (Taken by value: m is where they come from.)
  bool measure(long k, Eigen::Vector3d leader_eta_n, Eigen::Vector3d leader_eta_dot_n,
               double leader_yaw_rate_radps, Eigen::Vector3d follower_eta_n,
               Eigen::Vector3d follower_eta_dot_n, bool state_feedback,
               control::CoordinationMeasurements& m) {
    const std::int64_t now_ns = static_cast<std::int64_t>(k) * period_ns_;
    if (const auto report = reporter_.at_step(k, now_ns, leader_eta_n, leader_eta_dot_n.head<2>(),
                                              leader_yaw_rate_radps)) {
      channel_.send(*report);
    }
    // The pose the newest report gives now, before a newer one replaces it (the blend's start).
    std::optional<Eigen::Vector3d> superseded;
    if (blend_.blend_s() > 0.0 && channel_.newest()) {
      superseded =
          control::extrapolated_leader_pose(*channel_.newest(), channel_.previous(), now_ns);
    }
    const bool fresh = channel_.deliver(now_ns);
    if (k % own_every_ == 0) {
      previous_own_ = own_;
      control::PoseSample fix;
      fix.source_time_ns = now_ns;
      fix.eta_n = follower_eta_n;
      fix.eta_dot_n = follower_eta_dot_n;
      own_ = fix;
    }
    if (!channel_.newest()) return false;
    const double age_s = static_cast<double>(now_ns - channel_.newest()->source_time_ns) * 1e-9;
    max_age_s_ = std::max(max_age_s_, age_s);
    if (age_s > control::kDeadReckonHorizonS + 1e-9) stale_steps_ += 1;
    m.leader_eta_n.reset();
    if (fresh) m.leader_eta_n = channel_.newest()->eta_n;
    m.follower_eta_n = own_->eta_n;
    if (state_feedback) m.follower_eta_dot_n = own_->eta_dot_n;
    if (link_.between_samples == BetweenSamples::kExtrapolate) {
      m.follower_eta_n = control::own_pose_at(*own_, previous_own_, now_ns);
      if (const auto p =
              control::extrapolated_leader_pose(*channel_.newest(), channel_.previous(), now_ns)) {
        if (fresh && !superseded) blend_.reset();
        m.leader_eta_n =
            blend_.step(static_cast<double>(now_ns) * 1e-9, *p, fresh ? superseded : std::nullopt);
      }
    }
    return true;
  }

  LinkCounts counts() const {
    LinkCounts c = channel_.counts();
    c.max_report_age_s = max_age_s_;
    c.stale_s = static_cast<double>(stale_steps_) * static_cast<double>(period_ns_) * 1e-9;
    return c;
  }

 private:
  const LinkModel& link_;
  LeaderReporter reporter_;  // when the leader reports, and what (AIS or not)
  long own_every_;
  std::int64_t period_ns_;
  ReportChannel channel_;
  control::ReportBlend blend_;  // a newer report brought in smoothly (link.report_blend_s)
  std::optional<control::PoseSample> own_, previous_own_;
  double max_age_s_ = 0.0;
  long stale_steps_ = 0;
};

// Run statistics, fed one control-step Sample at a time (the --summary-json figures).
class Metrics {
 public:
  Metrics(const SimulationSetup& setup, const RunOptions& options) : options_(options) {
    sum_.scenario = setup.scenario_id;
    sum_.scheme = scheme_name(setup.scheme);
    sum_.feedback = feedback_name(setup.feedback);
    sum_.steady_from_s = options.steady_from_s.value_or(0.5 * setup.duration_s);
  }

  void fail(const std::string& signal, double t_s, std::string failure = {}) {
    sum_.finite = false;
    sum_.non_finite_signal = signal;
    sum_.non_finite_time_s = t_s;
    sum_.failure = std::move(failure);
  }

  /// @param work_j the applied thrust's work over the coming step, J.
  void add(const Sample& s, double dt_c, double work_j) {
    ++steps_;
    if (s.saturated) ++saturated_;
    sum_.max_abs_tau_b = sum_.max_abs_tau_b.cwiseMax(s.tau_b_applied.cwiseAbs());
    sum_.thrust_energy_j += work_j;
    if (s.position_error_m >= options_.settling_threshold_m) {
      last_unsettled_t_ = s.t_s;
      unsettled_at_end_ = true;
    } else {
      unsettled_at_end_ = false;
    }
    if (s.t_s >= sum_.steady_from_s - 1e-9) {
      ++steady_n_;
      sum_sq_ += s.position_error_m * s.position_error_m;
      sum_.max_position_error_m = std::max(sum_.max_position_error_m, s.position_error_m);
      sum_.max_heading_error_rad = std::max(sum_.max_heading_error_rad, s.heading_error_rad);
      sum_.max_velocity_error_m_s = std::max(sum_.max_velocity_error_m_s, s.velocity_error_m_s);
    }
    dt_c_ = dt_c;
    if (options_.on_sample) options_.on_sample(s);
  }

  Summary finish(double t_end_s, bool stopped_early) {
    sum_.duration_s = t_end_s;
    sum_.stopped_early = stopped_early;
    sum_.rms_position_error_m =
        steady_n_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(steady_n_)) : 0.0;
    sum_.saturated_fraction =
        steps_ > 0 ? static_cast<double>(saturated_) / static_cast<double>(steps_) : 0.0;
    if (sum_.finite && !unsettled_at_end_) {
      sum_.settling_time_s = last_unsettled_t_ < 0.0 ? 0.0 : last_unsettled_t_ + dt_c_;
    }
    return sum_;
  }

 private:
  const RunOptions& options_;
  Summary sum_;
  double last_unsettled_t_ = -1.0;
  bool unsettled_at_end_ = false;
  double sum_sq_ = 0.0, dt_c_ = 0.0;
  long steady_n_ = 0, saturated_ = 0, steps_ = 0;
};

bool stop_requested(const RunOptions& options) {
  return options.should_stop && options.should_stop();
}

// The manipulator case (Sec. 4.4): leader arm on its line under computed torque, follower arm
// under the virtual manipulator (the virtual-vehicle state-feedback law on the operational-
// space model). Samples carry x, y in the N, E slots, the end-effector velocity in the u, v
// slots and the joint torques (N m) in the thrust slots.
Summary run_manipulator(const SimulationSetup& setup, const RunOptions& options) {
  const Timing tm = timing(setup);
  const ManipulatorSetup& ms = *setup.manipulator;
  const model::TwoLinkArmModel leader_model(ms.leader_arm);
  const model::TwoLinkArmModel follower_model(ms.follower_arm);
  model::TwoLinkArmParameters control_params = ms.follower_arm;
  for (double* p : {&control_params.link_mass_kg, &control_params.link_inertia_kg_m2,
                    &control_params.motor_mass_kg, &control_params.motor_inertia_kg_m2}) {
    *p *= setup.control_model_scale;
  }
  auto control_model = std::make_shared<const model::TwoLinkArmModel>(control_params);
  const control::TrapezoidalLine line(ms.line_from_m, ms.line_to_m, ms.line_duration_s);
  const control::ArmTrackingController leader_ctrl(
      leader_model, {ms.leader_kp_1_s2 * Eigen::Matrix2d::Identity(),
                     ms.leader_kd_1_s * Eigen::Matrix2d::Identity()});
  const CoordinationGains& g = setup.gains;
  const control::VirtualVehicleGains<2> gains{
      g.kp.topLeftCorner<2, 2>(), g.kd.topLeftCorner<2, 2>(),     g.l1.topLeftCorner<2, 2>(),
      g.l2.topLeftCorner<2, 2>(), g.lambda.topLeftCorner<2, 2>(), g.a.topLeftCorner<2, 2>(),
      g.b.topLeftCorner<2, 2>()};
  control::VirtualVehicleCore<2> law(control_model, gains, control::VirtualVehicleFeedback::kState,
                                     setup.acceleration_feedforward, ms.virtual_initial_m,
                                     setup.discretization);

  model::ArmState leader = model::arm_state_from_task(leader_model, ms.leader_initial_m);
  model::ArmState follower = model::arm_state_from_task(follower_model, ms.follower_initial_m);
  Metrics metrics(setup, options);
  const auto planar = [](const Eigen::Vector2d& v) { return Eigen::Vector3d(v.x(), v.y(), 0.0); };
  double t = 0.0;
  bool stopped = false;
  for (long k = 0; k <= tm.n_steps; ++k) {
    t = static_cast<double>(k) * tm.dt_c;
    const Eigen::Vector2d x_m = model::end_effector_position_m(leader_model, leader);
    const Eigen::Vector2d v_m = model::end_effector_velocity_m_s(leader_model, leader);
    const Eigen::Vector2d x = model::end_effector_position_m(follower_model, follower);
    const Eigen::Vector2d v = model::end_effector_velocity_m_s(follower_model, follower);
    Sample s;
    s.t_s = t;
    s.leader.eta_n = planar(x_m);
    s.leader.nu_b = planar(v_m);
    s.follower.eta_n = planar(x);
    s.follower.nu_b = planar(v);
    std::string bad;
    if (first_non_finite(s.leader.eta_n, "leader.x_m", bad) ||
        first_non_finite(s.leader.nu_b, "leader.x_dot_m_s", bad) ||
        first_non_finite(s.follower.eta_n, "follower.x_m", bad) ||
        first_non_finite(s.follower.nu_b, "follower.x_dot_m_s", bad)) {
      metrics.fail(bad, t);
      break;
    }
    s.leader_eta_dot_n = s.leader.nu_b;
    s.follower_eta_dot_n = s.follower.nu_b;
    const Eigen::Vector2d x_r = x_m + ms.offset_m;
    s.x_r_n = planar(x_r);
    s.x_dot_r_n = planar(v_m);
    control::VirtualVehicleCore<2>::Output o;
    try {
      o = law.step(x_r, x, v, tm.dt_c);
    } catch (const std::domain_error& e) {
      // The operational-space model has no inverse at a singular configuration.
      metrics.fail("follower.q", t, e.what());
      break;
    }
    if (first_non_finite(planar(o.tau_act), "tau_q", bad) ||
        first_non_finite(planar(o.x_v), "estimates.x_v", bad)) {
      metrics.fail(bad, t);
      break;
    }
    s.tau_b_commanded = planar(o.tau_act);
    s.tau_b_applied = s.tau_b_commanded;
    s.estimates.x_r_n = s.x_r_n;
    s.estimates.x_dot_r_hat_n = planar(o.x_dot_v);
    s.estimates.x_ddot_r_hat_n = planar(o.x_ddot_v);
    s.estimates.e_n = planar(x - x_r);
    s.estimates.e_hat_n = planar(o.x_v - x_r);
    s.estimates.e_tilde_n = planar(x - o.x_v);
    s.estimates.s_hat_n = planar(o.s);
    s.estimates.x_hat_n = s.follower.eta_n;
    s.estimates.x_dot_hat_n = s.follower.nu_b;
    s.estimates.x_v_n = planar(o.x_v);
    s.estimates.leader_fresh = true;
    s.position_error_m = (x - x_r).norm();
    s.velocity_error_m_s = (v - v_m).norm();
    const Eigen::Vector2d q_dot = follower.q_dot_rad_s;
    metrics.add(s, tm.dt_c, std::abs(o.tau_act.dot(q_dot)) * tm.dt_c);
    if (k == tm.n_steps) break;
    if (stop_requested(options)) {
      stopped = true;
      break;
    }
    for (long j = 0; j < tm.substeps; ++j) {
      const double tp = t + static_cast<double>(j) * tm.dt_p;
      const Eigen::Vector2d tau_leader = leader_ctrl.joint_torque_nm(leader, line.at(tp));
      leader = model::step_rk4(leader_model, leader, tau_leader, tm.dt_p);
      follower = model::step_rk4(follower_model, follower, o.tau_act, tm.dt_p);
    }
  }
  return metrics.finish(t, stopped);
}

}  // namespace

Summary run(const SimulationSetup& setup, const RunOptions& options) {
  if (setup.manipulator) return run_manipulator(setup, options);
  const Timing tm = timing(setup);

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
  const bool state_feedback = setup.feedback == Feedback::kState;
  // The link's draws have their own split of the seed: the streams above are the same with
  // and without a link.
  std::optional<FollowerLink> link;
  if (setup.link) {
    std::uint64_t link_seed = setup.seed ^ 0x6C696E6B6D6F64ULL;  // "linkmod"
    link.emplace(*setup.link, tm, split_mix(link_seed));
  }

  Metrics metrics(setup, options);
  model::VesselState leader = setup.leader_initial;
  model::VesselState follower = setup.follower_initial;
  control::ReferenceOffset reference = setup.reference;  // the offset in force (truth)
  size_t next_change = 0;
  double t = 0.0;
  bool stopped = false;

  for (long k = 0; k <= tm.n_steps; ++k) {
    t = static_cast<double>(k) * tm.dt_c;
    while (next_change < setup.setpoint_changes.size() &&
           setup.setpoint_changes[next_change].at_s <= t + 1e-9) {
      reference = setup.setpoint_changes[next_change++].offset;
      law->set_reference(reference);
    }
    Sample s;
    s.t_s = t;
    s.leader = leader;
    s.follower = follower;
    std::string bad;
    if (first_non_finite(leader.eta_n, "leader.eta_n", bad) ||
        first_non_finite(leader.nu_b, "leader.nu_b", bad) ||
        first_non_finite(follower.eta_n, "follower.eta_n", bad) ||
        first_non_finite(follower.nu_b, "follower.nu_b", bad)) {
      metrics.fail(bad, t);
      break;
    }
    s.leader_eta_dot_n = leader.eta_dot_n();
    s.follower_eta_dot_n = follower.eta_dot_n();
    s.x_r_n = control::reference_pose(leader.eta_n, reference);
    s.x_dot_r_n = control::reference_velocity(leader.eta_n, s.leader_eta_dot_n, reference);

    control::CoordinationMeasurements m;
    m.t_s = t;
    m.leader_eta_n = leader_meas.measure_pose(leader.eta_n, t);
    m.follower_eta_n = follower_meas.measure_pose(follower.eta_n, t);
    if (state_feedback) m.follower_eta_dot_n = follower_meas.measure_velocity(s.follower_eta_dot_n);
    // With a link, what the sensors measured at t goes into a report or fix when one is due,
    // and the law gets what the follower has (nothing before the first leader report: no
    // step, zero thrust, as the follower commands nothing while it waits).
    control::CoordinationCommand cmd;
    const bool step =
        !link ||
        link->measure(k, *m.leader_eta_n, s.leader_eta_dot_n, leader.nu_b.z(), m.follower_eta_n,
                      m.follower_eta_dot_n.value_or(s.follower_eta_dot_n), state_feedback, m);
    if (step) cmd = law->step(m, tm.dt_c);
    s.estimates = cmd.estimates;
    s.tau_b_commanded = cmd.tau_b;
    if (first_non_finite(cmd.tau_b, "tau_b", bad) ||
        first_non_finite(cmd.estimates.e_hat_n, "estimates.e_hat_n", bad) ||
        first_non_finite(cmd.estimates.x_dot_r_hat_n, "estimates.x_dot_r_hat_n", bad) ||
        first_non_finite(cmd.estimates.x_ddot_r_hat_n, "estimates.x_ddot_r_hat_n", bad)) {
      metrics.fail(bad, t);
      break;
    }
    s.tau_b_applied = cmd.tau_b;
    if (setup.follower_thrust_limits) {
      s.saturated = model::saturate(s.tau_b_applied, *setup.follower_thrust_limits);
    }
    s.position_error_m = (follower.eta_n.head<2>() - s.x_r_n.head<2>()).norm();
    s.heading_error_rad = std::abs(model::wrap_to_pi(follower.eta_n.z() - s.x_r_n.z()));
    s.velocity_error_m_s = (s.follower_eta_dot_n.head<2>() - s.x_dot_r_n.head<2>()).norm();
    // Work of the applied thrust over the coming step (rectangle rule at the control rate).
    metrics.add(s, tm.dt_c, std::abs(s.tau_b_applied.dot(follower.nu_b)) * tm.dt_c);
    if (k == tm.n_steps) break;
    if (stop_requested(options)) {
      stopped = true;
      break;
    }
    for (long j = 0; j < tm.substeps; ++j) {
      const double tp = t + static_cast<double>(j) * tm.dt_p;
      const Eigen::Vector3d tau_leader = autopilot.thrust_b(tp, leader.eta_n, leader.eta_dot_n());
      const Eigen::Vector3d w_follower = follower_bias.sample(tp);
      leader = model::step_rk4(leader_model, leader, tau_leader, Eigen::Vector3d::Zero(),
                               model::OceanCurrent{}, tp, tm.dt_p);
      follower = model::step_rk4(follower_model, follower, s.tau_b_applied, w_follower, env.current,
                                 tp, tm.dt_p);
    }
  }
  Summary summary = metrics.finish(t, stopped);
  if (link) summary.link = link->counts();
  return summary;
}

}  // namespace alongside::sim
