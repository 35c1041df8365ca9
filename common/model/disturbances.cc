#include "common/model/disturbances.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace alongside::model {

Eigen::Vector3d SinusoidalSignal::at(double t_s) const {
  if (amplitude.isZero(0.0)) return mean;
  return mean + amplitude * std::sin(frequency_rad_s * t_s);
}

BoundedGaussian::BoundedGaussian(const Eigen::Vector3d& sigma, double clip_sigmas,
                                 std::uint64_t seed)
    : sigma_(sigma), clip_sigmas_(clip_sigmas), rng_(seed) {}

Eigen::Vector3d BoundedGaussian::sample() {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  if (is_zero()) return out;
  for (int i = 0; i < 3; ++i) {
    const double z = std::clamp(normal_(rng_), -clip_sigmas_, clip_sigmas_);
    out[i] = sigma_[i] * z;
  }
  return out;
}

ForceBias::ForceBias(SinusoidalSignal signal_b, const Eigen::Vector3d& noise_sigma_b,
                     double clip_sigmas, std::uint64_t seed)
    : signal_b_(std::move(signal_b)), noise_(noise_sigma_b, clip_sigmas, seed) {}

Eigen::Vector3d ForceBias::sample(double t_s) { return signal_b_.at(t_s) + noise_.sample(); }

MeasurementNoise::MeasurementNoise(SinusoidalSignal pose_signal_n,
                                   const Eigen::Vector3d& pose_sigma_n,
                                   const Eigen::Vector3d& velocity_sigma_n, double clip_sigmas,
                                   std::uint64_t seed)
    : pose_signal_n_(std::move(pose_signal_n)),
      pose_noise_(pose_sigma_n, clip_sigmas, seed),
      velocity_noise_(velocity_sigma_n, clip_sigmas, seed ^ 0x9E3779B97F4A7C15ULL) {}

Eigen::Vector3d MeasurementNoise::measure_pose(const Eigen::Vector3d& eta_n, double t_s) {
  return eta_n + pose_signal_n_.at(t_s) + pose_noise_.sample();
}

Eigen::Vector3d MeasurementNoise::measure_velocity(const Eigen::Vector3d& eta_dot_n) {
  return eta_dot_n + velocity_noise_.sample();
}

}  // namespace alongside::model
