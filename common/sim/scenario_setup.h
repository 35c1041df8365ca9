#pragma once
// Turns a validated, defaulted scenario config (common/config/scenario.proto) into the plain
// SimulationSetup the simulator runs. Units are already SI and radians in the config.

#include "common/config/scenario.pb.h"
#include "common/sim/simulation.h"

namespace alongside::sim {

/// @param scenario as returned by config::load_scenario (validated, defaults filled).
/// @throws config::ConfigError for values only checkable here (naming the field).
SimulationSetup setup_from_config(const config::Scenario& scenario);

}  // namespace alongside::sim
