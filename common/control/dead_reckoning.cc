#include "common/control/dead_reckoning.h"

#include <algorithm>
#include <cmath>

#include "common/model/angles.h"

namespace alongside::control {
namespace {

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

Eigen::Vector3d leader_pose_at(const PoseSample& newest, const std::optional<PoseSample>& previous,
                               std::int64_t time_ns) {
  const bool have_two = previous && previous->source_time_ns < newest.source_time_ns;
  const double ahead_s = seconds(time_ns - newest.source_time_ns);
  // Finite difference of the two newest samples, per second (heading unwrapped).
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
  if (have_two) {
    const double span_s = seconds(newest.source_time_ns - previous->source_time_ns);
    rate = newest.eta_n - previous->eta_n;
    rate.z() = model::wrap_to_pi(rate.z());
    rate /= span_s;
  }
  if (ahead_s < 0.0) {
    return have_two ? Eigen::Vector3d(newest.eta_n + rate * ahead_s) : newest.eta_n;
  }
  if (newest.ground_velocity_n) rate.head<2>() = *newest.ground_velocity_n;
  if (newest.rate_of_turn_radps) rate.z() = *newest.rate_of_turn_radps;
  return newest.eta_n + rate * ahead_s;
}

std::optional<Eigen::Vector3d> extrapolated_leader_pose(const PoseSample& newest,
                                                        const std::optional<PoseSample>& previous,
                                                        std::int64_t now_ns, double horizon_s) {
  const bool have_two = previous && previous->source_time_ns < newest.source_time_ns;
  if (!have_two && !newest.ground_velocity_n) return std::nullopt;  // nothing to reckon with
  const double by_intervals_ns =
      have_two ? kExtrapolateIntervals *
                     static_cast<double>(newest.source_time_ns - previous->source_time_ns)
               : 0.0;
  const double horizon_ns = std::max(horizon_s * 1e9, by_intervals_ns);
  if (static_cast<double>(now_ns - newest.source_time_ns) > horizon_ns) return std::nullopt;
  return leader_pose_at(newest, previous, now_ns);
}

Eigen::Vector3d leader_pose_on_last_course(const PoseSample& newest,
                                           const std::optional<PoseSample>& previous,
                                           std::int64_t time_ns, double horizon_s) {
  Eigen::Vector3d pose = leader_pose_at(newest, previous, time_ns);
  const auto turn_until_ns =
      newest.source_time_ns + static_cast<std::int64_t>(std::llround(horizon_s * 1e9));
  if (time_ns > turn_until_ns) pose.z() = leader_pose_at(newest, previous, turn_until_ns).z();
  return pose;
}

Eigen::Vector3d own_pose_at(const PoseSample& newest, const std::optional<PoseSample>& previous,
                            std::int64_t time_ns) {
  const double ahead_s = seconds(time_ns - newest.source_time_ns);
  if (!(ahead_s > 0.0)) return newest.eta_n;
  if (newest.eta_dot_n) return newest.eta_n + *newest.eta_dot_n * ahead_s;
  if (!previous || previous->source_time_ns >= newest.source_time_ns) return newest.eta_n;
  const double span_s = seconds(newest.source_time_ns - previous->source_time_ns);
  Eigen::Vector3d delta = newest.eta_n - previous->eta_n;
  delta.z() = model::wrap_to_pi(delta.z());
  return newest.eta_n + delta * (ahead_s / span_s);
}

}  // namespace alongside::control
