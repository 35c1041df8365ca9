// Benchmarks of one controller step of each scheme, one plant step, and a whole T5.1 run.
//   alongside_bench [--benchmark_filter=...] [--benchmark_repetitions=5]
// The whole-run benchmark reports `realtime_x`: simulated seconds per wall-clock second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

#include "common/config/scenario_loader.h"
#include "common/control/coordination_law.h"
#include "common/control/virtual_vehicle.h"
#include "common/model/plant.h"
#include "common/model/two_link_arm.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"

namespace alongside {
namespace {

// Feeds a leader moving on a circle and a follower near its reference, one step per iteration.
void run_steps(benchmark::State& state, control::CoordinationLaw& law, bool with_velocity) {
  const double dt = 0.01;
  double t = 0.0;
  control::CoordinationMeasurements m;
  for (auto _ : state) {
    m.t_s = t;
    m.leader_eta_n = Eigen::Vector3d(5.0 * std::sin(0.02 * t), 5.0 * std::cos(0.02 * t), 0.02 * t);
    m.follower_eta_n =
        Eigen::Vector3d(m.leader_eta_n->x() + 0.01, m.leader_eta_n->y() - 1.0, 0.02 * t + 0.001);
    if (with_velocity) m.follower_eta_dot_n = Eigen::Vector3d(0.1, 0.0, 0.02);
    benchmark::DoNotOptimize(law.step(m, dt));
    t += dt;
  }
  state.SetItemsProcessed(state.iterations());
}

// The scheme exactly as the simulator builds it for a builtin scenario.
std::unique_ptr<control::CoordinationLaw> builtin_law(const char* id) {
  return sim::make_coordination_law(sim::setup_from_config(config::load_builtin_scenario(id)));
}

void BM_ObserverControllerStateFeedbackStep(benchmark::State& state) {
  const auto law = builtin_law("t5.1");
  run_steps(state, *law, true);
}
BENCHMARK(BM_ObserverControllerStateFeedbackStep);

void BM_ObserverControllerOutputFeedbackStep(benchmark::State& state) {
  const auto law = builtin_law("t3.3");
  run_steps(state, *law, false);
}
BENCHMARK(BM_ObserverControllerOutputFeedbackStep);

void BM_VirtualVehicleStateFeedbackStep(benchmark::State& state) {
  const auto law = builtin_law("t5.2");
  run_steps(state, *law, true);
}
BENCHMARK(BM_VirtualVehicleStateFeedbackStep);

void BM_VirtualVehicleOutputFeedbackStep(benchmark::State& state) {
  const auto law = builtin_law("t4.2");
  run_steps(state, *law, false);
}
BENCHMARK(BM_VirtualVehicleOutputFeedbackStep);

void BM_VirtualVehicleDynamicSyncStep(benchmark::State& state) {
  const auto law = builtin_law("t4.4");
  run_steps(state, *law, true);
}
BENCHMARK(BM_VirtualVehicleDynamicSyncStep);

void BM_VirtualManipulatorStep(benchmark::State& state) {
  // The 2-DOF virtual manipulator on the operational-space arm model (t4.4m's gains).
  auto arm = std::make_shared<const model::TwoLinkArmModel>(model::thesis_follower_arm());
  control::VirtualVehicleGains<2> g;
  g.kp *= 2000.0;
  g.kd *= 2500.0;
  g.l1 *= 3.0;
  g.l2 *= 2.0;
  g.lambda *= 0.5;
  control::VirtualVehicleCore<2> law(arm, g, control::VirtualVehicleFeedback::kState, true,
                                     Eigen::Vector2d(0.9, 0.0));
  double t = 0.0;
  for (auto _ : state) {
    const Eigen::Vector2d x_r(0.4 + 0.1 * std::sin(0.2 * t), 0.3);
    benchmark::DoNotOptimize(
        law.step(x_r, Eigen::Vector2d(0.41, 0.31), Eigen::Vector2d(0.01, 0.0), 0.005));
    t += 0.005;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_VirtualManipulatorStep);

void BM_PlantRk4Step(benchmark::State& state) {
  const model::VesselModel ship(model::cybership_ii());
  model::VesselState s;
  s.nu_b << 0.2, 0.05, 0.01;
  const Eigen::Vector3d tau(0.5, 0.2, 0.1);
  for (auto _ : state) {
    s = model::step_rk4(ship, s, tau, Eigen::Vector3d::Zero(), model::OceanCurrent{}, 0.0, 0.005);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_PlantRk4Step);

void BM_WholeRunT51(benchmark::State& state) {
  const sim::SimulationSetup setup = sim::setup_from_config(config::load_builtin_scenario("t5.1"));
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim::run(setup));
  }
  state.counters["realtime_x"] = benchmark::Counter(
      setup.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WholeRunT51)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace alongside

BENCHMARK_MAIN();
