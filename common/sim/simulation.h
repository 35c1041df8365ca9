#pragma once
// Closed-loop simulator: leader plant under its own autopilot, follower plant under a
// coordination scheme, both integrated by RK4 at the plant rate; the scheme runs at the
// control rate and its thrust is held (after saturation) over the control period. The scheme
// object is the very class the follower service runs: what is tested here is what runs.
// No DDS, no wall clock: a run goes as fast as it can and is deterministic for a seed.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/control/coordination_law.h"
#include "common/control/leader_autopilot.h"
#include "common/control/manoeuvre_plan.h"
#include "common/control/observer_controller.h"
#include "common/control/virtual_vehicle.h"
#include "common/model/disturbances.h"
#include "common/model/plant.h"
#include "common/model/two_link_arm.h"
#include "common/model/vessel.h"
#include "common/sim/link_model.h"

namespace alongside::sim {

enum class Scheme { kObserverController, kVirtualVehicle };
enum class Feedback { kState, kOutput };

/// Disturbances of Sec. 5.3 (coordination.md sec. 9). As in the thesis, the current and the
/// force bias act on the follower's simulation model only (the leader is the free-running
/// ship whose own control is not under study); measurement noise affects both ships' poses.
struct EnvironmentSetup {
  model::OceanCurrent current;
  model::SinusoidalSignal bias_b;
  Eigen::Vector3d bias_noise_sigma_b = Eigen::Vector3d::Zero();
  double bias_clip_sigmas = 3.0;
  model::SinusoidalSignal measurement_n;
  Eigen::Vector3d measurement_sigma_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_measurement_sigma_n = Eigen::Vector3d::Zero();
  double measurement_clip_sigmas = 3.0;
};

/// Gains of whichever scheme runs (NED, symmetric positive definite; A, B positive diagonal).
/// Lambda is used by state feedback, A and B by the virtual vehicle's output feedback.
struct CoordinationGains {
  Eigen::Matrix3d kp = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d kd = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d l1 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d l2 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d lambda = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d b = Eigen::Matrix3d::Identity();
};

/// A scheduled change of the reference offset.
struct SetpointChange {
  double at_s = 0.0;
  control::ReferenceOffset offset;
};

/// The manipulator case (Sec. 4.4): two two-link arms in operational space, positions in
/// their common base frame (m).
struct ManipulatorSetup {
  model::TwoLinkArmParameters leader_arm, follower_arm;
  Eigen::Vector2d leader_initial_m, follower_initial_m, virtual_initial_m;
  Eigen::Vector2d line_from_m, line_to_m;
  double line_duration_s = 25.0;
  double leader_kp_1_s2 = 200.0, leader_kd_1_s = 150.0;
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();  ///< x_r = x_m + offset
};

/// Everything one run needs, in SI units and radians. Built from a scenario config by
/// sim::setup_from_config (scenario_setup.h) or directly by tests.
struct SimulationSetup {
  std::string scenario_id;
  double duration_s = 300.0;
  double control_rate_hz = 100.0;
  double plant_rate_hz = 200.0;
  std::uint64_t seed = 1;

  model::VesselParameters leader_params;
  model::VesselState leader_initial;
  control::ManoeuvrePlan leader_plan{Eigen::Vector3d::Zero(), 0.0};
  control::AutopilotGains leader_autopilot;
  std::optional<model::ThrustLimits> leader_thrust_limits;

  model::VesselParameters follower_params;
  model::VesselState follower_initial;
  std::optional<model::ThrustLimits> follower_thrust_limits;

  control::ReferenceOffset reference;
  Scheme scheme = Scheme::kObserverController;
  Feedback feedback = Feedback::kState;
  CoordinationGains gains;
  /// Observer-controller: the guess of the follower pose and a velocity seed; virtual
  /// vehicle: x_v(0) = follower_pose_guess_n.
  control::EstimatorInitialState estimator_initial;
  /// Virtual vehicle only: x_ddot_v = -L2 e_v instead of (4.16) (beyond the thesis).
  bool acceleration_feedforward = false;
  /// Dynamic synchronization (4.80) of the approach and of every offset change.
  std::optional<control::DynamicSyncParams> dynamic_sync;
  double min_separation_m = 0.0;
  std::vector<SetpointChange> setpoint_changes;  ///< in time order
  control::Discretization discretization = control::Discretization::kRk4Averaged;

  /// Control-model errors (Sec. 5.3): parameters scaled; D_N dropped.
  double control_model_scale = 1.0;
  bool control_model_linear_damping_only = false;

  EnvironmentSetup environment;

  /// Present: the follower's measurements go through this link (link_model.h): the leader
  /// measurement of step k is the newest report arrived by t_k, dead-reckoned (or held), the
  /// own fix the newest at its period. Absent: both measured at every step, exactly (the
  /// thesis's assumption; bit for bit the simulator before the link model existed).
  std::optional<LinkModel> link;

  /// Present: a manipulator run (the vessel fields above are unused; scheme virtual vehicle,
  /// state feedback; the top-left 2x2 block of each gain).
  std::optional<ManipulatorSetup> manipulator;
};

/// One control step's signals (true states at t_s, what the scheme saw and commanded).
struct Sample {
  double t_s = 0.0;
  model::VesselState leader, follower;
  Eigen::Vector3d leader_eta_dot_n, follower_eta_dot_n;
  /// True reference vehicle pose and velocity.
  Eigen::Vector3d x_r_n, x_dot_r_n;
  control::CoordinationEstimates estimates;
  Eigen::Vector3d tau_b_commanded, tau_b_applied;
  bool saturated = false;
  /// Horizontal distance follower - reference (m), wrapped heading error (rad), horizontal
  /// velocity error (m/s).
  double position_error_m = 0.0, heading_error_rad = 0.0, velocity_error_m_s = 0.0;
};

/// Steady-state and run statistics (the --summary-json shape).
struct Summary {
  std::string scenario;
  std::string scheme;
  std::string feedback;
  double duration_s = 0.0;  ///< simulated time actually run
  bool finite = true;
  /// First non-finite signal, e.g. "follower.nu_b[1]", and its time; empty when finite.
  std::string non_finite_signal;
  double non_finite_time_s = 0.0;
  /// Why the run stopped early if not for a non-finite value (e.g. a manipulator reaching a
  /// singular configuration); "finite" is false then too. Empty otherwise.
  std::string failure;
  std::optional<double> settling_time_s;  ///< error stays under the threshold after this
  double steady_from_s = 0.0;
  double max_position_error_m = 0.0;
  double rms_position_error_m = 0.0;
  double max_heading_error_rad = 0.0;
  double max_velocity_error_m_s = 0.0;
  Eigen::Vector3d max_abs_tau_b = Eigen::Vector3d::Zero();  ///< applied thrust, whole run
  double saturated_fraction = 0.0;  ///< share of control steps with any axis clipped
  /// Thrust energy: the mechanical work of the applied thrust, integral of |tau_b . nu_b| dt
  /// over the run (J).
  double thrust_energy_j = 0.0;
  bool stopped_early = false;  ///< RunOptions::should_stop ended the run
  /// The leader reports of a run with a link (SimulationSetup::link); absent without one.
  std::optional<LinkCounts> link;
};

struct RunOptions {
  /// Start of the steady window; absent: half the duration.
  std::optional<double> steady_from_s;
  /// Settling threshold on the position error, m.
  double settling_threshold_m = 0.05;
  /// Called for every control step (CSV, plots, tests); may be empty.
  std::function<void(const Sample&)> on_sample;
  /// Polled once per control step; returning true ends the run early (for SIGINT/SIGTERM).
  std::function<bool()> should_stop;
};

/// @throws std::invalid_argument for an inconsistent setup (rates, scheme not available).
/// A non-finite signal does not throw: the run stops and the summary says where.
Summary run(const SimulationSetup& setup, const RunOptions& options = {});

/// Builds the scheme the setup names (the factory the follower service uses too).
std::unique_ptr<control::CoordinationLaw> make_coordination_law(const SimulationSetup& setup);

}  // namespace alongside::sim
