#pragma once
// Bringing a new leader report in smoothly (issue 7, item 3; docs/ais_rate.md, "Blending a
// new report in"): beyond the thesis, off by default.
//
// Between reports the follower dead-reckons the leader on its newest report
// (dead_reckoning.h). When a newer report arrives at t_s, the dead-reckoned pose jumps by
// what the old prediction missed, and the coordination schemes turn that step into a thrust
// step (Kp e, and the observers' innovation gains L1, L2: tens of MN at AIS rates in a turn).
// With blend time T > 0 the pose used is instead
//
//   x_m'(t) = x_m,new(t) + (1 - w((t - t_s) / T)) D,     D = x_m'(t_s^-) - x_m,new(t_s)
//   w(s) = 3 s^2 - 2 s^3 on [0, 1] (smoothstep), 1 after
//
// x_m'(t_s^-) the pose this step would have used without the new report (the superseded
// report dead-reckoned to t_s, plus what was left of an earlier blend): x_m' is continuous
// and, as w'(0) = 0, so is its rate; it reaches the new report's dead reckoning after T.
// The heading part of D is wrapped to [-pi, pi). The cost: for T after each report the pose
// lags the new information by up to D.

#include <Eigen/Core>
#include <optional>

namespace alongside::control {

class ReportBlend {
 public:
  /// @param blend_s T, s: >= 0 and finite (0: off, the new report is used at once).
  /// @throws std::invalid_argument naming blend_s otherwise.
  explicit ReportBlend(double blend_s);

  /// One control step at t_s (non-decreasing from call to call).
  /// @param pose_n x_m,new(t): the leader pose the newest report gives now (dead-reckoned).
  /// @param superseded_n when this step brought a newer report: the pose the report it
  ///        replaced gives now (dead-reckoned the same way); nothing otherwise, or when that
  ///        report had none (past its horizon: the new one is then used at once).
  /// @return x_m'(t).
  Eigen::Vector3d step(double t_s, const Eigen::Vector3d& pose_n,
                       const std::optional<Eigen::Vector3d>& superseded_n);

  /// Ends a blend under way (a newer report with no prediction of the one it replaced).
  void reset() { d_n_.setZero(); }

  double blend_s() const { return blend_s_; }
  /// The offset (1 - w) D applied at the last step (zero when off or after the blend).
  const Eigen::Vector3d& last_offset_n() const { return last_offset_n_; }

 private:
  double blend_s_;
  Eigen::Vector3d d_n_ = Eigen::Vector3d::Zero();  // D of the blend under way
  double start_s_ = 0.0;                           // t_s of the blend under way
  Eigen::Vector3d last_offset_n_ = Eigen::Vector3d::Zero();
};

}  // namespace alongside::control
