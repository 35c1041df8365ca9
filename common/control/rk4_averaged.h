#pragma once
// Classic RK4 over one control step of a scheme's joint estimator / predicted-measurement
// state, with the stage actuator commands averaged by the same weights (1, 2, 2, 1) / 6.
// This is how every coordination law here turns its continuous-time law into the thrust held
// over the coming step (coordination.md sec. 8b; docs/schemes.md).

#include <Eigen/Core>
#include <utility>

namespace alongside::control {

/// Result of one averaged RK4 step.
template <int N, typename Out>
struct Rk4AveragedStep {
  Eigen::Matrix<double, N, 1> z;  ///< state at the end of the step
  decltype(Out::tau) mean_tau;    ///< RK4-weighted mean of the stage outputs' `tau`
  Out first;                      ///< the stage-1 output (at the step's start)
};

/// @param f callable z -> std::pair<z_dot, Out>, where Out has an actuator vector `tau`.
template <int N, typename F>
auto rk4_averaged(const Eigen::Matrix<double, N, 1>& z0, double h, const F& f) {
  using Z = Eigen::Matrix<double, N, 1>;
  const auto [k1, o1] = f(z0);
  const auto [k2, o2] = f(Z(z0 + 0.5 * h * k1));
  const auto [k3, o3] = f(Z(z0 + 0.5 * h * k2));
  const auto [k4, o4] = f(Z(z0 + h * k3));
  using Out = std::decay_t<decltype(o1)>;
  return Rk4AveragedStep<N, Out>{z0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4),
                                 (o1.tau + 2.0 * o2.tau + 2.0 * o3.tau + o4.tau) / 6.0, o1};
}

}  // namespace alongside::control
