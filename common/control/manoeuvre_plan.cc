#include "common/control/manoeuvre_plan.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace alongside::control {
namespace {

enum Kind : int { kSine = 0, kStraight = 1, kTurn = 2, kSpeedChange = 3, kHold = 4 };

void check(bool ok, const char* what, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("ManoeuvrePlan: ") + what + " (got " +
                                std::to_string(value) + ")");
  }
}

// Local-frame (along, cross) kinematics of a segment at local time tau, plus heading
// relative to the segment axis and its derivatives.
struct Local {
  Eigen::Vector2d p, v, a;
  double heading = 0.0, heading_rate = 0.0, heading_acc = 0.0;
};

}  // namespace

ManoeuvrePlan::ManoeuvrePlan(const Eigen::Vector3d& start_eta_n, double start_speed_m_s)
    : start_eta_n_(start_eta_n),
      start_speed_m_s_(start_speed_m_s),
      end_eta_n_(start_eta_n),
      end_speed_m_s_(start_speed_m_s) {
  check(start_eta_n.allFinite(), "start pose must be finite", start_eta_n.sum());
  check(std::isfinite(start_speed_m_s) && start_speed_m_s >= 0.0, "start speed must be >= 0",
        start_speed_m_s);
}
ManoeuvrePlan::~ManoeuvrePlan() = default;
ManoeuvrePlan::ManoeuvrePlan(const ManoeuvrePlan&) = default;
ManoeuvrePlan& ManoeuvrePlan::operator=(const ManoeuvrePlan&) = default;

void ManoeuvrePlan::push(int kind, double duration_s, std::initializer_list<double> params) {
  check(std::isfinite(duration_s) && duration_s > 0.0, "segment duration must be > 0", duration_s);
  Entry e{};
  e.start_s = end_time_s_;
  e.duration_s = duration_s;
  e.start_eta_n = end_eta_n_;
  e.start_speed_m_s = end_speed_m_s_;
  e.kind = kind;
  int i = 0;
  for (double p : params) {
    check(std::isfinite(p), "segment parameters must be finite", p);
    e.p[i++] = p;
  }
  entries_.push_back(e);
  const TrajectoryPoint end = evaluate(e, duration_s);
  end_eta_n_ = end.eta_n;
  end_speed_m_s_ = end.eta_dot_n.head<2>().norm();
  end_time_s_ += duration_s;
}

ManoeuvrePlan& ManoeuvrePlan::add(const SineSegment& s) {
  check(s.speed_m_s > 0.0, "sine along-track speed must be > 0", s.speed_m_s);
  check(s.amplitude_m >= 0.0, "sine amplitude must be >= 0", s.amplitude_m);
  check(s.frequency_rad_s >= 0.0, "sine frequency must be >= 0", s.frequency_rad_s);
  push(kSine, s.duration_s, {s.speed_m_s, s.amplitude_m, s.frequency_rad_s, s.phase_rad});
  return *this;
}
ManoeuvrePlan& ManoeuvrePlan::add(const StraightSegment& s) {
  const double speed = s.speed_m_s.value_or(end_speed_m_s_);
  check(speed >= 0.0, "straight-leg speed must be >= 0", speed);
  push(kStraight, s.duration_s, {speed});
  return *this;
}
ManoeuvrePlan& ManoeuvrePlan::add(const TurnSegment& s) {
  push(kTurn, s.duration_s, {s.rate_rad_s});
  return *this;
}
ManoeuvrePlan& ManoeuvrePlan::add(const SpeedChangeSegment& s) {
  check(s.to_speed_m_s >= 0.0, "target speed must be >= 0", s.to_speed_m_s);
  push(kSpeedChange, s.duration_s, {s.to_speed_m_s});
  return *this;
}
ManoeuvrePlan& ManoeuvrePlan::add(const HoldSegment& s) {
  push(kHold, s.duration_s, {});
  return *this;
}

double ManoeuvrePlan::duration_s() const { return end_time_s_; }

TrajectoryPoint ManoeuvrePlan::evaluate(const Entry& e, double tau) const {
  Local l;
  double axis = e.start_eta_n.z();
  const double u0 = e.start_speed_m_s;
  switch (e.kind) {
    case kSine: {
      const double U = e.p[0], A = e.p[1], w = e.p[2], phi = e.p[3];
      const double th = w * tau + phi;
      const double vy = A * w * std::cos(th);
      const double ay = -A * w * w * std::sin(th);
      const double jy = -A * w * w * w * std::cos(th);
      axis -= std::atan2(A * w * std::cos(phi), U);
      l.p = {U * tau, A * (std::sin(th) - std::sin(phi))};
      l.v = {U, vy};
      l.a = {0.0, ay};
      const double q = U * U + vy * vy;
      l.heading = std::atan2(vy, U);
      l.heading_rate = U * ay / q;
      l.heading_acc = U * jy / q - 2.0 * U * ay * vy * ay / (q * q);
      break;
    }
    case kStraight: {
      const double U = e.p[0];
      l.p = {U * tau, 0.0};
      l.v = {U, 0.0};
      l.a = {0.0, 0.0};
      break;
    }
    case kTurn: {
      const double r = e.p[0];
      const double th = r * tau;
      if (std::abs(r) < 1e-12) {
        l.p = {u0 * tau, 0.0};
      } else {
        l.p = {u0 / r * std::sin(th), u0 / r * (1.0 - std::cos(th))};
      }
      l.v = {u0 * std::cos(th), u0 * std::sin(th)};
      l.a = {-u0 * r * std::sin(th), u0 * r * std::cos(th)};
      l.heading = th;
      l.heading_rate = r;
      break;
    }
    case kSpeedChange: {
      const double acc = (e.p[0] - u0) / e.duration_s;
      l.p = {u0 * tau + 0.5 * acc * tau * tau, 0.0};
      l.v = {u0 + acc * tau, 0.0};
      l.a = {acc, 0.0};
      break;
    }
    case kHold:
    default:
      l.p = {0.0, 0.0};
      l.v = {0.0, 0.0};
      l.a = {0.0, 0.0};
      break;
  }
  const double c = std::cos(axis);
  const double s = std::sin(axis);
  const auto rot = [c, s](const Eigen::Vector2d& v) {
    return Eigen::Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y());
  };
  TrajectoryPoint out;
  out.eta_n << e.start_eta_n.head<2>() + rot(l.p), axis + l.heading;
  out.eta_dot_n << rot(l.v), l.heading_rate;
  out.eta_ddot_n << rot(l.a), l.heading_acc;
  return out;
}

TrajectoryPoint ManoeuvrePlan::at(double t_s) const {
  if (t_s < 0.0) t_s = 0.0;
  for (const Entry& e : entries_) {
    if (t_s < e.start_s + e.duration_s) return evaluate(e, t_s - e.start_s);
  }
  // Past the plan: keep the final course and speed.
  Entry tail{};
  tail.start_s = end_time_s_;
  tail.duration_s = 1.0;
  tail.start_eta_n = end_eta_n_;
  tail.start_speed_m_s = end_speed_m_s_;
  tail.kind = kStraight;
  tail.p[0] = end_speed_m_s_;
  return evaluate(tail, t_s - end_time_s_);
}

}  // namespace alongside::control
