// The fleet's data path without DDS or clocks: the leader twin (services/leader) reporting as
// AIS at 10 Hz, the vessel twin (services/vessel) publishing its own-ship state at 50 Hz, and
// the follower core (services/follower) running the scenario's scheme at 100 Hz on what those
// messages say after encode -> validate -> decode -> local NED, as the three processes do on
// one scaled clock with an instant transport. Against sim::run on the same scenario (every
// measurement at every control step) this isolates what sampling and the AIS encoding cost:
// the processes' integration test (tests/integration/unrep_fleet_test.cc) then adds only the
// middleware and real time.

#include "tests/scenario/fleet_twin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <optional>
#include <string>

#include "common/ais/local_ned_frame.h"
#include "common/ais/position_fix.h"
#include "common/config/scenario_loader.h"
#include "common/control/reference_vehicle.h"
#include "common/model/angles.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"
#include "services/follower/follower_core.h"
#include "services/leader/leader_core.h"
#include "services/vessel/vessel_core.h"

namespace alongside {
namespace {

using testing::run_fleet_twin;
using testing::TwinResult;

class FleetTwin : public ::testing::TestWithParam<std::string> {};

TEST_P(FleetTwin, SampledAisDataConvergesLikeTheSimulator) {
  const sim::SimulationSetup setup =
      sim::setup_from_config(config::load_builtin_scenario(GetParam()));
  sim::RunOptions options;
  options.steady_from_s = 150.0;
  double sim_max_heading_rad = 0.0;  // over the whole run, start transient included
  options.on_sample = [&](const sim::Sample& x) {
    const Eigen::Vector3d x_r = control::reference_pose(x.leader.eta_n, setup.reference);
    sim_max_heading_rad =
        std::max(sim_max_heading_rad, std::abs(model::wrap_to_pi(x.follower.eta_n.z() - x_r.z())));
  };
  const sim::Summary twin = sim::run(setup, options);
  const TwinResult fleet = run_fleet_twin(setup, 150.0, follower::BetweenSamples::kExtrapolate);
  std::cout << "[ " << GetParam() << " ] fleet twin rms " << fleet.rms_position_error_m * 1e3
            << " mm max " << fleet.max_position_error_m * 1e3 << " mm, max |heading error| "
            << fleet.max_heading_error_rad << " rad; sim rms " << twin.rms_position_error_m * 1e3
            << " mm max " << twin.max_position_error_m * 1e3 << " mm, max |heading error| "
            << sim_max_heading_rad << " rad\n";
  EXPECT_LE(fleet.rms_position_error_m, 1.1 * twin.rms_position_error_m);
  EXPECT_LE(fleet.max_position_error_m, 1.1 * twin.max_position_error_m);
  // The start transient too: dead reckoning from the first report (SOG, COG, ROT) keeps it
  // the simulator's (waiting 0.1 s for a second report to difference, t3.3 turned the vessel
  // through 180 degrees).
  EXPECT_LE(fleet.max_heading_error_rad, 1.1 * sim_max_heading_rad);
}

TEST(FleetTwin, HoldingTenHertzReportsLosesTheOutputFeedbackFormation) {
  // Why BetweenSamples::kExtrapolate is the default: the thesis's discrete form (a report used
  // once, zero innovation at the other nine of ten steps) cuts t3.3's observer gains tenfold.
  const sim::SimulationSetup setup = sim::setup_from_config(config::load_builtin_scenario("t3.3"));
  const TwinResult held = run_fleet_twin(setup, 150.0, follower::BetweenSamples::kHold);
  EXPECT_GT(held.rms_position_error_m, 0.1);
  // With a report at every control step it is the simulator again.
  const TwinResult every_step = run_fleet_twin(setup, 150.0, follower::BetweenSamples::kHold, 1, 1);
  EXPECT_LT(every_step.rms_position_error_m, 0.002);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, FleetTwin, ::testing::Values("t3.3", "t5.1"));

}  // namespace
}  // namespace alongside
