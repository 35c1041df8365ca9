#include "common/sim/link_model.h"

#include <algorithm>
#include <cmath>

namespace alongside::sim {
namespace {

// Below this speed over ground an AIS report has no course (services/common/ship.h).
constexpr double kCourseMinSpeedMps = 1e-4;

std::uint64_t split_mix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

double quantize(double x, double quantum) {
  return quantum > 0.0 ? std::round(x / quantum) * quantum : x;
}

control::PoseSample leader_report(std::int64_t source_time_ns, const Eigen::Vector3d& eta_n,
                                  const Eigen::Vector2d& ground_velocity_n,
                                  double rate_of_turn_radps, const LinkModel& link) {
  control::PoseSample r;
  r.source_time_ns = source_time_ns;
  r.eta_n = eta_n;
  r.rate_of_turn_radps = rate_of_turn_radps;
  const bool exact = link.position_quantum_m == 0.0 && link.heading_quantum_rad == 0.0 &&
                     link.speed_quantum_mps == 0.0;
  if (exact) {
    // No rounding: the velocity as it is (bit for bit, so an exact link at every step is the
    // simulator without a link).
    if (ground_velocity_n.norm() >= kCourseMinSpeedMps) r.ground_velocity_n = ground_velocity_n;
    return r;
  }
  r.eta_n.x() = quantize(eta_n.x(), link.position_quantum_m);
  r.eta_n.y() = quantize(eta_n.y(), link.position_quantum_m);
  r.eta_n.z() = quantize(eta_n.z(), link.heading_quantum_rad);
  const double speed = ground_velocity_n.norm();
  const double sog = quantize(speed, link.speed_quantum_mps);
  if (sog == 0.0) {
    r.ground_velocity_n = Eigen::Vector2d::Zero();
  } else if (speed >= kCourseMinSpeedMps) {
    const double cog = quantize(std::atan2(ground_velocity_n.y(), ground_velocity_n.x()),
                                link.heading_quantum_rad);
    r.ground_velocity_n = sog * Eigen::Vector2d(std::cos(cog), std::sin(cog));
  }
  return r;
}

ReportChannel::ReportChannel(const LinkModel& link, double report_period_s, std::uint64_t seed)
    : link_(link), rng_(seed) {
  const double rate = link.loss_rate;
  if (link.mean_burst_s > 0.0 && rate > 0.0 && rate < 1.0) {
    p_bad_to_good_ = std::min(1.0, report_period_s / link.mean_burst_s);
    p_good_to_bad_ = std::min(1.0, rate / (1.0 - rate) * p_bad_to_good_);
    bad_ = uniform() < rate;  // the stationary distribution
  }
}

double ReportChannel::uniform() { return static_cast<double>(split_mix(rng_) >> 11) * 0x1.0p-53; }

bool ReportChannel::lose() {
  const double rate = link_.loss_rate;
  if (rate <= 0.0) return false;
  if (rate >= 1.0) return true;
  if (link_.mean_burst_s <= 0.0) return uniform() < rate;
  bad_ = bad_ ? !(uniform() < p_bad_to_good_) : uniform() < p_good_to_bad_;
  return bad_;
}

void ReportChannel::send(const control::PoseSample& report) {
  ++counts_.sent;
  const double t_s = static_cast<double>(report.source_time_ns) * 1e-9;
  // The loss chain steps at every report, a blackout's too (it runs on the radio's time).
  const bool lost = lose();
  for (const Blackout& b : link_.blackouts) {
    if (t_s >= b.start_s - 1e-9 && t_s < b.start_s + b.duration_s - 1e-9) {
      ++counts_.blacked_out;
      return;
    }
  }
  if (lost) {
    ++counts_.lost;
    return;
  }
  const double delay_s = link_.delay_s + (link_.jitter_s > 0.0 ? uniform() * link_.jitter_s : 0.0);
  in_flight_.push_back({report.source_time_ns + std::llround(delay_s * 1e9), counts_.sent, report});
}

bool ReportChannel::deliver(std::int64_t now_ns) {
  if (in_flight_.empty()) return false;
  // Arrived by now, in arrival order (ties: in the order sent).
  auto arrived = std::partition(in_flight_.begin(), in_flight_.end(),
                                [now_ns](const InFlight& f) { return f.arrival_ns > now_ns; });
  if (arrived == in_flight_.end()) return false;
  std::sort(arrived, in_flight_.end(), [](const InFlight& a, const InFlight& b) {
    return a.arrival_ns != b.arrival_ns ? a.arrival_ns < b.arrival_ns : a.order < b.order;
  });
  bool fresh = false;
  for (auto it = arrived; it != in_flight_.end(); ++it) {
    if (newest_ && it->report.source_time_ns <= newest_->source_time_ns) {
      ++counts_.out_of_order;
      continue;
    }
    previous_ = newest_;
    newest_ = it->report;
    ++counts_.accepted;
    fresh = true;
  }
  in_flight_.erase(arrived, in_flight_.end());
  return fresh;
}

}  // namespace alongside::sim
