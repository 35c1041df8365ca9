#include "common/control/report_blend.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/model/angles.h"

namespace alongside::control {

ReportBlend::ReportBlend(double blend_s) : blend_s_(blend_s) {
  if (!std::isfinite(blend_s) || blend_s < 0.0) {
    throw std::invalid_argument("ReportBlend: blend_s must be finite and >= 0, got " +
                                std::to_string(blend_s));
  }
}

Eigen::Vector3d ReportBlend::step(double t_s, const Eigen::Vector3d& pose_n,
                                  const std::optional<Eigen::Vector3d>& superseded_n) {
  if (blend_s_ <= 0.0) {
    last_offset_n_.setZero();
    return pose_n;
  }
  if (superseded_n) {
    // What this step would have used without the new report: the old prediction plus what
    // is left of the blend under way (last_offset_n_ is that of the previous step; the one
    // now is the same blend at t_s).
    const double s_old = std::clamp((t_s - start_s_) / blend_s_, 0.0, 1.0);
    const double left = 1.0 - s_old * s_old * (3.0 - 2.0 * s_old);
    Eigen::Vector3d d = *superseded_n + left * d_n_ - pose_n;
    d.z() = model::wrap_to_pi(d.z());
    d_n_ = d;
    start_s_ = t_s;
  }
  const double s = std::clamp((t_s - start_s_) / blend_s_, 0.0, 1.0);
  const double w = s * s * (3.0 - 2.0 * s);
  last_offset_n_ = (1.0 - w) * d_n_;
  if (s >= 1.0) d_n_.setZero();
  return pose_n + last_offset_n_;
}

}  // namespace alongside::control
