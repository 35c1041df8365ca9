#pragma once
// What every coordination scheme (observer-controller, Ch. 3; virtual vehicle, Ch. 4) takes
// and returns. A service or the simulator calls step() once per control period with the
// newest measurements; the returned body-frame thrust is held until the next call.
//
// Frames and units: *_n are NED (m, m, rad or their rates), *_b body (N, N, N m). Headings
// may arrive wrapped (compass angles); every scheme unwraps them before they enter an
// observer (coordination.md sec. 10) and reports continuous angles.

#include <Eigen/Core>
#include <optional>
#include <string_view>

#include "common/control/reference_vehicle.h"

namespace alongside::control {

class MeasurementFrontEnd;

/// Parameters of dynamic synchronization's reference model (4.80, measurement_front_end.h):
/// lambda > 0, Omega > 0 per axis (rad/s).
struct DynamicSyncParams {
  double lambda = 0.77;
  Eigen::Vector3d omega_rad_s = Eigen::Vector3d::Constant(0.2);
};

/// Measurements available at one control step.
struct CoordinationMeasurements {
  /// Time the measurements were taken, s.
  double t_s = 0.0;
  /// Fresh leader pose report x_m (N m, E m, heading rad), or none this step: the estimator
  /// then predicts without correction (innovation zero, the predicted error replaces the
  /// measured one in the K_p e terms).
  std::optional<Eigen::Vector3d> leader_eta_n;
  /// Follower pose x (N m, E m, heading rad).
  Eigen::Vector3d follower_eta_n = Eigen::Vector3d::Zero();
  /// Follower NED velocity x_dot (m/s, m/s, rad/s); required by state-feedback schemes.
  std::optional<Eigen::Vector3d> follower_eta_dot_n;
  /// Rates the reports themselves state, read only when the scheme (re)starts its estimator
  /// from the measurements (CoordinationLaw::restart_from_measurements); an output-feedback
  /// law never uses them otherwise.
  struct ReportedRates {
    /// The leader's x_dot_m = [N m/s, E m/s, rad/s] from its report's SOG, COG and ROT.
    std::optional<Eigen::Vector3d> leader_eta_dot_n;
    /// The follower's own measured NED velocity (its own-ship state's R(psi) [u, v, r]).
    std::optional<Eigen::Vector3d> follower_eta_dot_n;
  } reported;
};

/// What a scheme knows after a step, at the step's time (all NED).
struct CoordinationEstimates {
  /// Reference pose used: measured x_r, or predicted when no leader report came.
  Eigen::Vector3d x_r_n = Eigen::Vector3d::Zero();
  /// Estimated reference velocity x_dot_r_hat and acceleration x_ddot_r_hat.
  Eigen::Vector3d x_dot_r_hat_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_ddot_r_hat_n = Eigen::Vector3d::Zero();
  /// Synchronization error e = x - x_r (from the measurements), its estimate e_hat and the
  /// estimation error e_tilde = e - e_hat.
  Eigen::Vector3d e_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_hat_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_tilde_n = Eigen::Vector3d::Zero();
  /// Scheme-specific velocity-level state: s_hat (state feedback) or e_dot_hat (output
  /// feedback) for the observer-controller.
  Eigen::Vector3d s_hat_n = Eigen::Vector3d::Zero();
  /// Follower estimates x_hat, x_dot_hat (output feedback; equal to the measurements else).
  Eigen::Vector3d x_hat_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_dot_hat_n = Eigen::Vector3d::Zero();
  /// Virtual-vehicle pose x_v (virtual-vehicle scheme; zero for the observer-controller).
  /// There e_hat_n = x_v - x_r (the virtual error e_v) and e_tilde_n = x - x_v.
  Eigen::Vector3d x_v_n = Eigen::Vector3d::Zero();
  /// Whether this step had a fresh leader report.
  bool leader_fresh = false;
};

/// The thrust to hold over the coming step and the estimates behind it.
struct CoordinationCommand {
  /// Body-frame thrust (N, N, N m), before any actuator saturation.
  Eigen::Vector3d tau_b = Eigen::Vector3d::Zero();
  /// The same in NED, R(psi_k) tau_b.
  Eigen::Vector3d tau_n = Eigen::Vector3d::Zero();
  CoordinationEstimates estimates;
};

/// How the continuous-time law is turned into a sampled controller.
enum class Discretization {
  /// The law is evaluated over the coming step by RK4 on the joint estimator and predicted-
  /// measurement dynamics (the measurement is predicted with the control model from x_k and
  /// the estimator state: causal), and the applied thrust is the RK4-weighted average of the
  /// stage thrusts. Removes the L_2 V T / 2 bias of holding the measurement (sec. 8b).
  kRk4Averaged,
  /// Measurement held constant across the step, law evaluated at t_k, estimator advanced by
  /// RK4 with the held measurement. The textbook sampled form, kept for comparison.
  kMeasurementHold,
};

class CoordinationLaw {
 public:
  virtual ~CoordinationLaw() = default;
  /// Advances the scheme by one control step of dt_s seconds.
  /// @throws std::invalid_argument for dt_s <= 0, non-finite inputs, or a missing follower
  ///         velocity in a state-feedback scheme.
  virtual CoordinationCommand step(const CoordinationMeasurements& m, double dt_s) = 0;
  /// Changes the desired offset from the leader (takes effect at the next step; smoothly if
  /// dynamic synchronization is enabled on the front end).
  /// @throws std::invalid_argument if refused (non-finite, under the minimum separation).
  void set_reference(const ReferenceOffset& offset);
  /// The shared input stage: heading unwrapping, reference vehicle, dynamic synchronization.
  virtual MeasurementFrontEnd& front_end() = 0;
  /// Re-entry (issue 5: SAFE -> REJOINING, or a follower joining a fleet under way): from the
  /// next step with a leader report, the reference is shaped by dynamic synchronization
  /// (Sec. 4.5, coordination.md sec. 6) from the follower's actual offset to the station
  /// (MeasurementFrontEnd::restart_sync_from_actual, with `sync` if the scheme has no dynamic
  /// synchronization of its own), and the estimator restarts from the measurements
  /// (restart_estimator), so neither the observer's stale or default state nor the distance
  /// from the station becomes a thrust step.
  void restart_from_measurements(const DynamicSyncParams& sync = DynamicSyncParams{});
  virtual std::string_view scheme() const = 0;    ///< "observer_controller" | "virtual_vehicle"
  virtual std::string_view feedback() const = 0;  ///< "state" | "output"

 protected:
  /// The scheme's part of restart_from_measurements(): its estimator is initialised again at
  /// the next step with a leader report, from the measured state (each scheme documents how).
  virtual void restart_estimator() = 0;
};

}  // namespace alongside::control
