#pragma once
// The leader's manoeuvre plan: a desired NED trajectory x_d(t) = [N_d, E_d, psi_d] with its
// first and second derivatives, built from segments run in order. The follower never sees it.
//
// Segments (each starts where the previous one ended: position, tangent heading, speed):
//   sine:          along-track s = U tau, cross-track y = A (sin(w tau + phi) - sin(phi)), in a
//                  frame whose axis is rotated so the heading is continuous at the start;
//                  psi_d along the tangent (the thesis's track: N_d = U t, E_d = A sin(w t)).
//   straight leg:  constant course at the current (or a given) speed.
//   turn:          constant rate r at the current speed (an arc of radius U / r).
//   speed change:  constant course, speed ramps linearly to a target.
//   hold:          station keeping at the current pose (speed drops to zero).
// After the last segment the leader keeps its final course and speed.

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace alongside::control {

/// Desired pose, velocity and acceleration in NED (m, m/s, m/s^2; rad, rad/s, rad/s^2).
struct TrajectoryPoint {
  Eigen::Vector3d eta_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d eta_dot_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d eta_ddot_n = Eigen::Vector3d::Zero();
};

struct SineSegment {
  double duration_s;
  double speed_m_s;  ///< along-track speed U
  double amplitude_m;
  double frequency_rad_s;
  double phase_rad = 0.0;
};
struct StraightSegment {
  double duration_s;
  std::optional<double> speed_m_s;  ///< absent: keep the current speed
};
struct TurnSegment {
  double duration_s;
  double rate_rad_s;  ///< positive: starboard
};
struct SpeedChangeSegment {
  double duration_s;
  double to_speed_m_s;
};
struct HoldSegment {
  double duration_s;
};

class ManoeuvrePlan {
 public:
  /// @param start_eta_n initial pose (m, m, rad); its heading is the initial course.
  /// @param start_speed_m_s initial speed along the course.
  ManoeuvrePlan(const Eigen::Vector3d& start_eta_n, double start_speed_m_s);
  ~ManoeuvrePlan();
  ManoeuvrePlan(const ManoeuvrePlan&);
  ManoeuvrePlan& operator=(const ManoeuvrePlan&);

  ManoeuvrePlan& add(const SineSegment& s);
  ManoeuvrePlan& add(const StraightSegment& s);
  ManoeuvrePlan& add(const TurnSegment& s);
  ManoeuvrePlan& add(const SpeedChangeSegment& s);
  ManoeuvrePlan& add(const HoldSegment& s);

  /// The desired trajectory at time t_s (>= 0) since the plan started.
  TrajectoryPoint at(double t_s) const;
  /// Sum of the segment durations, s.
  double duration_s() const;

 private:
  struct Entry {
    double start_s;
    double duration_s;
    Eigen::Vector3d start_eta_n;  // position and tangent heading at the segment start
    double start_speed_m_s;
    int kind;
    double p[5];
  };
  void push(int kind, double duration_s, std::initializer_list<double> params);
  TrajectoryPoint evaluate(const Entry& e, double tau_s) const;

  Eigen::Vector3d start_eta_n_;
  double start_speed_m_s_;
  std::vector<Entry> entries_;
  // End state of the last segment, where a new one starts.
  Eigen::Vector3d end_eta_n_;
  double end_speed_m_s_;
  double end_time_s_ = 0.0;
};

}  // namespace alongside::control
