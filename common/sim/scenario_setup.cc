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

LinkModel link(const config::Link& l) {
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
  s.leader_params = vessel(leader.model(), "leader.model");
  s.leader_initial.eta_n = pose(leader.initial_pose());
  s.leader_initial.nu_b = body_velocity(leader.initial_velocity());
  s.leader_plan = plan(leader, s.leader_initial.eta_n, s.leader_initial.nu_b.head<2>().norm());
  s.leader_autopilot.kp = config::gain_matrix(leader.autopilot().kp());
  s.leader_autopilot.kd = config::gain_matrix(leader.autopilot().kd());
  s.leader_thrust_limits = limits(leader.autopilot().thrust_limits());

  const config::Follower& follower = sc.follower();
  s.follower_params = vessel(follower.model(), "follower.model");
  s.follower_initial.eta_n = pose(follower.initial_pose());
  s.follower_initial.nu_b = body_velocity(follower.initial_velocity());
  s.follower_thrust_limits = limits(follower.thrust_limits());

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
  if (sc.has_link()) s.link = link(sc.link());
  return s;
}

}  // namespace alongside::sim
