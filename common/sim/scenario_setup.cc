#include "common/sim/scenario_setup.h"

#include <cmath>
#include <string>

#include "common/config/scenario_loader.h"

namespace alongside::sim {
namespace {

Eigen::Vector3d vec(const config::Vec3& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d pose(const config::Pose& p) { return {p.north_m(), p.east_m(), p.heading_rad()}; }

Eigen::Vector3d body_velocity(const config::BodyVelocity& v) {
  return {v.surge_m_s(), v.sway_m_s(), v.yaw_rate_rad_s()};
}

model::VesselParameters vessel(config::VesselModel m, const char* field) {
  switch (m) {
    case config::CYBERSHIP_II:
      return model::cybership_ii();
    case config::CYBERSHIP_III:
      return model::cybership_iii();
    default:
      throw config::ConfigError(std::string(field) + ": no vessel model given", "", 0, field);
  }
}

// The model, Froude-scaled by `froude_scale` and `froude_density_ratio` of the ship's message
// (`ship` names it in errors: "leader" or "follower").
template <typename Ship>
model::VesselParameters scaled_vessel(const Ship& ship, const std::string& name) {
  model::VesselParameters p = vessel(ship.model(), (name + ".model").c_str());
  if (ship.froude_scale() == 1.0 && ship.froude_density_ratio() != 1.0) {
    const std::string f = name + ".froude_density_ratio";
    throw config::ConfigError(f + ": only with froude_scale > 1 (the model is used as identified)",
                              "", 0, f);
  }
  return model::froude_scaled(p, ship.froude_scale(), ship.froude_density_ratio());
}

// Coordination gains of a 1:lambda model Froude-scaled to full scale (scenario.proto,
// Coordination.gains_froude_scale): entry (i, j) by lambda^(offset - l_i - l_j) or
// lambda^(offset + l_i - l_j), l = [1, 1, 0] (N, E in m; psi in rad).
Eigen::Matrix3d froude_gain(const Eigen::Matrix3d& g, double lambda, double rho, double offset,
                            bool force_per_error) {
  const double l[3] = {1.0, 1.0, 0.0};
  Eigen::Matrix3d out = g;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out(i, j) *= force_per_error ? rho * std::pow(lambda, offset - l[i] - l[j])
                                   : std::pow(lambda, offset + l[i] - l[j]);
    }
  }
  return out;
}

void scale_gains(CoordinationGains& g, double lambda, double rho) {
  if (lambda == 1.0) return;
  g.kp = froude_gain(g.kp, lambda, rho, 4.0, true);
  g.kd = froude_gain(g.kd, lambda, rho, 4.5, true);
  for (Eigen::Matrix3d* rate : {&g.l1, &g.lambda, &g.a, &g.b}) {
    *rate = froude_gain(*rate, lambda, rho, -0.5, false);
  }
  g.l2 = froude_gain(g.l2, lambda, rho, -1.0, false);
}

std::optional<model::ThrustLimits> limits(const config::ThrustLimits& l) {
  if (!l.enabled()) return std::nullopt;
  return model::ThrustLimits{l.surge_n(), l.sway_n(), l.yaw_nm()};
}

model::SinusoidalSignal signal(const config::Vec3& mean, const config::Vec3& amplitude,
                               double frequency_rad_s) {
  return {vec(mean), vec(amplitude), frequency_rad_s};
}

control::ManoeuvrePlan plan(const config::Leader& leader, const Eigen::Vector3d& eta0,
                            double speed0) {
  control::ManoeuvrePlan p(eta0, speed0);
  for (const config::Manoeuvre& m : leader.plan()) {
    switch (m.kind_case()) {
      case config::Manoeuvre::kSine:
        p.add(control::SineSegment{m.sine().duration_s(), m.sine().speed_m_s(),
                                   m.sine().amplitude_m(), m.sine().frequency_rad_s(),
                                   m.sine().phase_rad()});
        break;
      case config::Manoeuvre::kStraight:
        p.add(control::StraightSegment{m.straight().duration_s(),
                                       m.straight().has_speed_m_s()
                                           ? std::optional<double>(m.straight().speed_m_s())
                                           : std::nullopt});
        break;
      case config::Manoeuvre::kTurn:
        p.add(control::TurnSegment{m.turn().duration_s(), m.turn().rate_rad_s()});
        break;
      case config::Manoeuvre::kSpeedChange:
        p.add(control::SpeedChangeSegment{m.speed_change().duration_s(),
                                          m.speed_change().to_speed_m_s()});
        break;
      case config::Manoeuvre::kHold:
        p.add(control::HoldSegment{m.hold().duration_s()});
        break;
      case config::Manoeuvre::KIND_NOT_SET:
        break;
    }
  }
  return p;
}

Eigen::Vector2d point(const config::Point2& p) { return {p.x_m(), p.y_m()}; }

model::TwoLinkArmParameters arm(config::ArmModel m, const char* field) {
  switch (m) {
    case config::THESIS_LEADER_ARM:
      return model::thesis_leader_arm();
    case config::THESIS_FOLLOWER_ARM:
      return model::thesis_follower_arm();
    default:
      throw config::ConfigError(std::string(field) + ": no arm model given", "", 0, field);
  }
}

ManipulatorSetup manipulator(const config::Manipulator& m) {
  ManipulatorSetup ms;
  ms.leader_arm = arm(m.leader_arm(), "manipulator.leader_arm");
  ms.follower_arm = arm(m.follower_arm(), "manipulator.follower_arm");
  ms.leader_initial_m = point(m.leader_initial());
  ms.follower_initial_m = point(m.follower_initial());
  ms.virtual_initial_m = point(m.virtual_initial());
  ms.line_from_m = point(m.line_from());
  ms.line_to_m = point(m.line_to());
  ms.line_duration_s = m.line_duration_s();
  ms.leader_kp_1_s2 = m.leader_kp_1_s2();
  ms.leader_kd_1_s = m.leader_kd_1_s();
  ms.offset_m << m.offset_x_m(), m.offset_y_m();
  return ms;
}

LinkModel link(const config::Link& l, double dt_c) {
  LinkModel out;
  out.report_period_s = l.report_period_s();
  out.own_state_period_s = l.own_state_period_s();
  out.loss_rate = l.loss().rate();
  out.mean_burst_s = l.loss().mean_burst_s();
  out.delay_s = l.delay_s();
  out.jitter_s = l.jitter_s();
  out.position_quantum_m = l.quantization().position_m();
  out.heading_quantum_rad = l.quantization().heading_rad();
  out.speed_quantum_mps = l.quantization().speed_mps();
  for (const config::Blackout& b : l.blackouts())
    out.blackouts.push_back({b.start_s(), b.duration_s()});
  out.between_samples =
      l.between_samples() == config::HOLD ? BetweenSamples::kHold : BetweenSamples::kExtrapolate;
  out.report_blend_s = l.report_blend_s();
  if (out.report_blend_s > 0.0 && out.between_samples != BetweenSamples::kExtrapolate) {
    const char* f = "link.report_blend_s";
    throw config::ConfigError(std::string(f) + ": only with between_samples EXTRAPOLATE", "", 0, f);
  }
  if (l.has_ais()) {
    const config::AisReporting& a = l.ais();
    AisReportingModel m;
    m.class_a_intervals = a.class_a_intervals();
    m.quantize = a.quantize();
    m.changing_course_rate_radps = a.changing_course_rate_rad_s();
    m.fix_on_utc_second = a.fix_on_utc_second();
    switch (a.time_stamp()) {
      case config::ARRIVAL:
        m.time_stamp = AisReportingModel::TimeStamp::kArrival;
        break;
      case config::UTC_SECOND:
        m.time_stamp = AisReportingModel::TimeStamp::kUtcSecond;
        break;
      case config::SOURCE_TIME:
        m.time_stamp = AisReportingModel::TimeStamp::kSource;
        break;
      default: {
        const char* f = "link.ais.time_stamp";
        throw config::ConfigError(std::string(f) + ": ARRIVAL, UTC_SECOND or SOURCE_TIME", "", 0,
                                  f);
      }
    }
    m.report_period_s = a.report_period_s();
    m.origin = {a.origin_latitude_deg(), a.origin_longitude_deg()};
    if (a.class_a_intervals() && a.report_period_s() > 0.0) {
      const char* f = "link.ais.report_period_s";
      throw config::ConfigError(std::string(f) + ": only with class_a_intervals false", "", 0, f);
    }
    if (!a.class_a_intervals() && a.report_period_s() > 0.0) {
      const double n = std::round(a.report_period_s() / dt_c);
      if (n < 1 || std::abs(a.report_period_s() / dt_c - n) > 1e-6 * (a.report_period_s() / dt_c)) {
        const char* f = "link.ais.report_period_s";
        throw config::ConfigError(std::string(f) + ": " + std::to_string(a.report_period_s()) +
                                      " s is not a multiple of the control period",
                                  "", 0, f);
      }
    }
    out.ais = m;
  }
  return out;
}

}  // namespace

SimulationSetup setup_from_config(const config::Scenario& sc) {
  SimulationSetup s;
  if (sc.has_manipulator()) {
    s.scenario_id = sc.id();
    s.duration_s = sc.duration_s();
    s.control_rate_hz = sc.control_rate_hz();
    s.plant_rate_hz = sc.plant_rate_hz();
    s.seed = sc.seed();
    s.scheme = Scheme::kVirtualVehicle;
    s.feedback = Feedback::kState;
    const config::Gains& g = sc.coordination().gains();
    s.gains.kp = config::gain_matrix(g.kp());
    s.gains.kd = config::gain_matrix(g.kd());
    s.gains.l1 = config::gain_matrix(g.l1());
    s.gains.l2 = config::gain_matrix(g.l2());
    s.gains.lambda = config::gain_matrix(g.lambda());
    s.acceleration_feedforward = sc.coordination().acceleration_feedforward();
    s.control_model_scale = sc.control_model().parameter_scale();
    s.manipulator = manipulator(sc.manipulator());
    return s;
  }
  s.scenario_id = sc.id();
  s.duration_s = sc.duration_s();
  s.control_rate_hz = sc.control_rate_hz();
  s.plant_rate_hz = sc.plant_rate_hz();
  s.seed = sc.seed();

  const config::Leader& leader = sc.leader();
  s.leader_params = scaled_vessel(leader, "leader");
  s.leader_initial.eta_n = pose(leader.initial_pose());
  s.leader_initial.nu_b = body_velocity(leader.initial_velocity());
  s.leader_plan = plan(leader, s.leader_initial.eta_n, s.leader_initial.nu_b.head<2>().norm());
  s.leader_autopilot.kp = config::gain_matrix(leader.autopilot().kp());
  s.leader_autopilot.kd = config::gain_matrix(leader.autopilot().kd());
  s.leader_thrust_limits = limits(leader.autopilot().thrust_limits());

  const config::Follower& follower = sc.follower();
  s.follower_params = scaled_vessel(follower, "follower");
  s.follower_initial.eta_n = pose(follower.initial_pose());
  s.follower_initial.nu_b = body_velocity(follower.initial_velocity());
  s.follower_thrust_limits = limits(follower.thrust_limits());
  if (follower.model_thrust_limits()) {
    if (follower.thrust_limits().enabled()) {
      const char* f = "follower.model_thrust_limits";
      throw config::ConfigError(std::string(f) + ": give either it or thrust_limits, not both", "",
                                0, f);
    }
    s.follower_thrust_limits = s.follower_params.thrust_limits;
  }

  s.reference = {sc.reference().distance_m(), sc.reference().bearing_rad(),
                 sc.reference().heading_offset_rad()};

  const config::Coordination& c = sc.coordination();
  s.scheme =
      c.scheme() == config::VIRTUAL_VEHICLE ? Scheme::kVirtualVehicle : Scheme::kObserverController;
  s.feedback = c.feedback() == config::OUTPUT ? Feedback::kOutput : Feedback::kState;
  const config::Gains& g = c.gains();
  s.gains.kp = config::gain_matrix(g.kp());
  s.gains.kd = config::gain_matrix(g.kd());
  s.gains.l1 = config::gain_matrix(g.l1());
  s.gains.l2 = config::gain_matrix(g.l2());
  if (g.has_lambda()) s.gains.lambda = config::gain_matrix(g.lambda());
  if (g.has_a()) s.gains.a = config::gain_matrix(g.a());
  if (g.has_b()) s.gains.b = config::gain_matrix(g.b());
  scale_gains(s.gains, c.gains_froude_scale(), follower.froude_density_ratio());
  s.acceleration_feedforward = c.acceleration_feedforward();
  if (c.dynamic_sync().enabled()) {
    const config::DynamicSync& d = c.dynamic_sync();
    s.dynamic_sync = control::DynamicSyncParams{
        d.lambda(), Eigen::Vector3d(d.omega_n_rad_s(), d.omega_e_rad_s(), d.omega_psi_rad_s())};
  }
  s.min_separation_m = sc.reference().min_separation_m();
  for (const config::SetpointChange& ch : sc.setpoint_changes()) {
    s.setpoint_changes.push_back(
        {ch.at_s(), {ch.distance_m(), ch.bearing_rad(), ch.heading_offset_rad()}});
  }
  if (c.has_estimator()) {
    if (c.estimator().has_initial_pose()) {
      s.estimator_initial.follower_pose_guess_n = pose(c.estimator().initial_pose());
    } else {
      s.estimator_initial.follower_pose_guess_n = s.follower_initial.eta_n;
    }
    s.estimator_initial.velocity_n = vec(c.estimator().initial_velocity_n());
  } else {
    s.estimator_initial.follower_pose_guess_n = s.follower_initial.eta_n;
  }

  s.control_model_scale = sc.control_model().parameter_scale();
  s.control_model_linear_damping_only = sc.control_model().linear_damping_only();

  const config::Environment& env = sc.environment();
  s.environment.current.signal_n =
      signal(env.current().mean_n(), env.current().amplitude_n(), env.current().frequency_rad_s());
  s.environment.bias_b =
      signal(env.bias().mean_b(), env.bias().amplitude_b(), env.bias().frequency_rad_s());
  s.environment.bias_noise_sigma_b = vec(env.bias().noise_sigma_b());
  s.environment.bias_clip_sigmas = env.bias().noise_clip_sigmas();
  s.environment.measurement_n =
      signal(config::Vec3{}, env.measurement().amplitude_n(), env.measurement().frequency_rad_s());
  s.environment.measurement_sigma_n = vec(env.measurement().noise_sigma_n());
  s.environment.velocity_measurement_sigma_n = vec(env.measurement().velocity_noise_sigma_n());
  s.environment.measurement_clip_sigmas = env.measurement().noise_clip_sigmas();
  if (sc.has_link()) s.link = link(sc.link(), 1.0 / sc.control_rate_hz());
  return s;
}

}  // namespace alongside::sim
