#pragma once
// Shared input stage of every vessel coordination scheme: checks the measurements, unwraps
// both headings into continuous angles (coordination.md sec. 10) and forms the reference
// vehicle pose x_r = x_m + R(psi_m) d_r (Sec. 2.2.5).

#include <Eigen/Core>
#include <optional>

#include "common/control/coordination_law.h"
#include "common/model/angles.h"

namespace alongside::control {

class MeasurementFrontEnd {
 public:
  explicit MeasurementFrontEnd(const ReferenceOffset& offset) : offset_(offset) {}

  struct Processed {
    Eigen::Vector3d x_n;                     ///< follower pose, heading continuous
    std::optional<Eigen::Vector3d> x_dot_n;  ///< follower NED velocity
    std::optional<Eigen::Vector3d> x_r_n;    ///< reference pose if a leader report came
  };

  /// @throws std::invalid_argument naming the field for a non-finite value, dt_s <= 0, or a
  ///         missing velocity when `need_velocity`.
  Processed process(const CoordinationMeasurements& m, double dt_s, bool need_velocity);

  void set_reference(const ReferenceOffset& offset) { offset_ = offset; }
  const ReferenceOffset& reference() const { return offset_; }

 private:
  ReferenceOffset offset_;
  model::AngleUnwrapper leader_heading_;
  model::AngleUnwrapper follower_heading_;
};

}  // namespace alongside::control
