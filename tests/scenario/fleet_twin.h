#pragma once
// The fleet's data path in one process (no DDS, no clocks): the leader twin (services/leader)
// reporting as AIS every `report_every` control steps, the vessel twin (services/vessel)
// publishing its own-ship state every `state_every` steps, and the follower core
// (services/follower) running the scenario's scheme on what those messages say after
// encode -> validate -> decode -> local NED, as the three processes do on one scaled clock with
// an instant transport. Used by fleet_twin_test.cc and link_twin_test.cc.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/control/reference_vehicle.h"
#include "common/model/angles.h"
#include "common/sim/simulation.h"
#include "services/follower/follower_core.h"
#include "services/leader/leader_core.h"
#include "services/vessel/vessel_core.h"

namespace alongside::testing {

inline constexpr std::int64_t kEpochNs = 1'800'000'000'000'000'000;
inline constexpr std::uint32_t kLeaderMmsi = 257'000'001;
inline constexpr std::uint32_t kVesselMmsi = 257'000'002;

struct TwinResult {
  double rms_position_error_m = 0.0;   ///< over t >= steady_from_s
  double max_position_error_m = 0.0;   ///< over t >= steady_from_s
  double max_heading_error_rad = 0.0;  ///< over the whole run
};

inline TwinResult run_fleet_twin(const sim::SimulationSetup& setup, double steady_from_s,
                                 follower::BetweenSamples between, int report_every = 10,
                                 int state_every = 2) {
  const ais::LocalNedFrame frame(ais::GeoPoint{63.45, 10.38});
  leader::LeaderTwin leader_ship(setup);
  vessel::VesselTwin vessel_ship(setup, kVesselMmsi, kEpochNs, 500'000'000);
  const follower::Identity ids{kLeaderMmsi, kVesselMmsi};
  follower::SampleGate gate(frame, ids);
  auto law = sim::make_coordination_law(setup);

  std::optional<follower::LeaderFix> newest, previous, fresh;
  std::optional<follower::OwnFix> own, previous_own;
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / setup.control_rate_hz));
  const auto steps =
      static_cast<std::int64_t>(std::llround(setup.duration_s * setup.control_rate_hz));
  TwinResult out;
  double sum_sq = 0.0;
  std::int64_t n = 0;
  for (std::int64_t k = 0; k <= steps; ++k) {
    const std::int64_t t_ns = k * period_ns;
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    const model::VesselState leader_x = leader_ship.state_at(t_s);
    const model::VesselState vessel_x = vessel_ship.state_at(t_s);
    if (k % report_every == 0) {
      const auto report = ais::encode(leader::position_fix(
          leader_x, frame, kLeaderMmsi, static_cast<std::uint64_t>(k), kEpochNs + t_ns));
      EXPECT_TRUE(report.ok());
      const auto v = gate.accept(report.value());
      EXPECT_TRUE(v) << v.detail;
      previous = newest;
      newest = fresh = v.value;
    }
    if (k % state_every == 0) {
      const auto state = ais::encode(vessel::own_ship_fix(
          vessel_x, frame, kVesselMmsi, static_cast<std::uint64_t>(k), kEpochNs + t_ns, false));
      EXPECT_TRUE(state.ok());
      const auto v = gate.accept(state.value());
      EXPECT_TRUE(v) << v.detail;
      previous_own = own;
      own = v.value;
    }
    follower::Assembly a = follower::assemble(t_s, fresh, newest.has_value(), own, setup.feedback);
    if (!a.measurements) continue;
    fresh.reset();
    follower::between_samples(*a.measurements, between, kEpochNs + t_ns, newest, previous, *own,
                              previous_own);
    const control::CoordinationCommand c =
        law->step(*a.measurements, static_cast<double>(period_ns) * 1e-9);
    const ais::ThrustCommand cmd =
        follower::make_command(ids, 1, static_cast<std::uint64_t>(k), kEpochNs + t_ns,
                               3 * period_ns, newest->source_time_ns, c.tau_b);
    EXPECT_EQ(vessel_ship.offer(cmd, t_ns), vessel::CommandVerdict::kAccepted);

    // The true error, from the plants' states (not from any message).
    const Eigen::Vector3d x_r = control::reference_pose(leader_x.eta_n, setup.reference);
    const Eigen::Vector3d e = vessel_x.eta_n - x_r;
    out.max_heading_error_rad =
        std::max(out.max_heading_error_rad, std::abs(model::wrap_to_pi(e.z())));
    if (t_s >= steady_from_s) {
      const double p = e.head<2>().norm();
      sum_sq += p * p;
      ++n;
      out.max_position_error_m = std::max(out.max_position_error_m, p);
    }
  }
  out.rms_position_error_m = n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0;
  return out;
}

}  // namespace alongside::testing
