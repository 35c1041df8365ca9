#pragma once
// Helpers shared by the scenario tests.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"

namespace alongside::sim::testing {

inline SimulationSetup builtin(const std::string& id,
                               const std::vector<std::string>& overrides = {}) {
  return setup_from_config(config::load_builtin_scenario(id, overrides));
}

/// Runs and records the headline figures as test properties (they land in the XML report).
inline Summary run_and_record(const SimulationSetup& setup, const std::string& tag,
                              RunOptions options = {}) {
  const Summary s = run(setup, options);
  ::testing::Test::RecordProperty(tag + ".max_position_error_m",
                                  std::to_string(s.max_position_error_m));
  ::testing::Test::RecordProperty(tag + ".rms_position_error_m",
                                  std::to_string(s.rms_position_error_m));
  ::testing::Test::RecordProperty(tag + ".settling_time_s",
                                  s.settling_time_s ? std::to_string(*s.settling_time_s) : "null");
  std::printf(
      "[ figures  ] %-28s finite=%d settling=%7.2f s steady max=%.3e m rms=%.3e m "
      "heading=%.3e rad velocity=%.3e m/s max|tau|=[%.3g %.3g %.3g] saturated=%.3f\n",
      tag.c_str(), s.finite, s.settling_time_s.value_or(-1.0), s.max_position_error_m,
      s.rms_position_error_m, s.max_heading_error_rad, s.max_velocity_error_m_s,
      s.max_abs_tau_b.x(), s.max_abs_tau_b.y(), s.max_abs_tau_b.z(), s.saturated_fraction);
  return s;
}

}  // namespace alongside::sim::testing
