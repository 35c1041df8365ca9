#pragma once
// Angle helpers: wrapping for display and error reporting, unwrapping for estimation
// (coordination.md sec. 10: "unwrap every measured heading into a continuous angle before it
// enters an observer; wrap only the displayed error").

#include <cmath>
#include <numbers>

namespace alongside::model {

/// Wraps an angle to [-pi, pi). @param angle_rad any finite angle, rad.
inline double wrap_to_pi(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle_rad + std::numbers::pi, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  return wrapped - std::numbers::pi;
}

/// Turns a sequence of wrapped headings into a continuous one: each new sample is placed
/// within pi of the previous unwrapped value, so 359 deg -> 1 deg is a +2 deg step.
class AngleUnwrapper {
 public:
  /// @param angle_rad a heading in any range, rad. @return the continuous heading, rad.
  double unwrap(double angle_rad) {
    if (!initialised_) {
      initialised_ = true;
      last_rad_ = angle_rad;
      return last_rad_;
    }
    last_rad_ += wrap_to_pi(angle_rad - last_rad_);
    return last_rad_;
  }
  /// Seeds the unwrapper so the first sample lands near `angle_rad`.
  void reset(double angle_rad) {
    initialised_ = true;
    last_rad_ = angle_rad;
  }
  bool initialised() const { return initialised_; }
  double last_rad() const { return last_rad_; }

 private:
  bool initialised_ = false;
  double last_rad_ = 0.0;
};

}  // namespace alongside::model
