#pragma once
// Environmental disturbances of the robustness study (thesis Sec. 5.3, coordination.md sec. 9):
//   ocean current (5.6):   v_c_n(t) = mean_n + amplitude_n sin(w t)            (m/s, m/s, rad/s)
//   force bias (5.7):      w_b(t)   = mean_b + amplitude_b sin(w t) + w_n      (N, N, N m)
//   measurement (5.8):     y        = x + amplitude_n sin(w t) + v_n           (m, m, rad)
// w_n and v_n are Gaussian per axis, clipped at +-clip_sigmas sigma (bounded, as the analysis
// requires). Random streams are seeded, so a run is deterministic for a seed.

#include <Eigen/Core>
#include <cstdint>
#include <random>

namespace alongside::model {

/// A signal mean + amplitude * sin(frequency * t), per axis.
struct SinusoidalSignal {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();
  double frequency_rad_s = 0.0;

  Eigen::Vector3d at(double t_s) const;
  bool is_zero() const { return mean.isZero(0.0) && amplitude.isZero(0.0); }
};

/// Ocean current in NED, (5.6).
struct OceanCurrent {
  SinusoidalSignal signal_n;

  Eigen::Vector3d velocity_n(double t_s) const { return signal_n.at(t_s); }
  bool is_zero() const { return signal_n.is_zero(); }
};

/// Bounded Gaussian noise: N(0, sigma^2) per axis, clipped at +-clip_sigmas * sigma.
class BoundedGaussian {
 public:
  BoundedGaussian(const Eigen::Vector3d& sigma, double clip_sigmas, std::uint64_t seed);
  Eigen::Vector3d sample();
  bool is_zero() const { return sigma_.isZero(0.0); }

 private:
  Eigen::Vector3d sigma_;
  double clip_sigmas_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Slowly varying force bias with bounded Gaussian noise, body frame, (5.7).
class ForceBias {
 public:
  ForceBias(SinusoidalSignal signal_b, const Eigen::Vector3d& noise_sigma_b, double clip_sigmas,
            std::uint64_t seed);
  /// Draws the bias for one plant step starting at t_s.
  Eigen::Vector3d sample(double t_s);

 private:
  SinusoidalSignal signal_b_;
  BoundedGaussian noise_;
};

/// Measurement disturbance of a pose (and, for state feedback, a velocity), (5.8).
class MeasurementNoise {
 public:
  MeasurementNoise(SinusoidalSignal pose_signal_n, const Eigen::Vector3d& pose_sigma_n,
                   const Eigen::Vector3d& velocity_sigma_n, double clip_sigmas, std::uint64_t seed);
  /// y = eta + a sin(w t) + v_n.
  Eigen::Vector3d measure_pose(const Eigen::Vector3d& eta_n, double t_s);
  Eigen::Vector3d measure_velocity(const Eigen::Vector3d& eta_dot_n);

 private:
  SinusoidalSignal pose_signal_n_;
  BoundedGaussian pose_noise_;
  BoundedGaussian velocity_noise_;
};

}  // namespace alongside::model
