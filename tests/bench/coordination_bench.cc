// Benchmarks of one controller step of each scheme, one plant step, and a whole T5.1 run.
//   alongside_bench [--benchmark_filter=...] [--benchmark_repetitions=5]
// The whole-run benchmark reports `realtime_x`: simulated seconds per wall-clock second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "common/config/scenario_loader.h"
#include "common/control/observer_controller.h"
#include "common/model/plant.h"
#include "common/sim/scenario_setup.h"
#include "common/sim/simulation.h"

namespace alongside {
namespace {

control::ObserverControllerGains t51_gains() {
  const auto diag = [](double a, double b, double c) {
    return Eigen::Vector3d(a, b, c).asDiagonal().toDenseMatrix();
  };
  control::ObserverControllerGains g;
  g.kp = diag(20, 50, 20);
  g.kd = diag(10, 20, 20);
  g.l1 = diag(4, 4, 2);
  g.l2 = diag(41, 41, 21);
  g.lambda = diag(0.1, 0.1, 0.1);
  return g;
}

// Feeds a leader moving on a circle and a follower near its reference, one step per iteration.
template <typename Law>
void run_steps(benchmark::State& state, Law& law, bool with_velocity) {
  const double dt = 0.01;
  double t = 0.0;
  control::CoordinationMeasurements m;
  for (auto _ : state) {
    m.t_s = t;
    m.leader_eta_n = Eigen::Vector3d(5.0 * std::sin(0.02 * t), 5.0 * std::cos(0.02 * t), 0.02 * t);
    m.follower_eta_n = Eigen::Vector3d(m.leader_eta_n->x() + 0.01, m.leader_eta_n->y() - 1.0,
                                       0.02 * t + 0.001);
    if (with_velocity) m.follower_eta_dot_n = Eigen::Vector3d(0.1, 0.0, 0.02);
    benchmark::DoNotOptimize(law.step(m, dt));
    t += dt;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ObserverControllerStateFeedbackStep(benchmark::State& state) {
  auto model = std::make_shared<const model::VesselModel>(model::cybership_ii());
  control::ObserverControllerStateFeedback law(model, t51_gains(), {1.0, -std::numbers::pi / 2, 0.0},
                                               {});
  run_steps(state, law, true);
}
BENCHMARK(BM_ObserverControllerStateFeedbackStep);

void BM_ObserverControllerOutputFeedbackStep(benchmark::State& state) {
  auto model = std::make_shared<const model::VesselModel>(
      model::with_model_errors(model::cybership_ii(), 1.0, true));
  control::ObserverControllerOutputFeedback law(model, t51_gains(),
                                                {1.0, -std::numbers::pi / 2, 0.0}, {});
  run_steps(state, law, false);
}
BENCHMARK(BM_ObserverControllerOutputFeedbackStep);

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
  const sim::SimulationSetup setup = sim::setup_from_config(config::LoadBuiltinScenario("t5.1"));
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
