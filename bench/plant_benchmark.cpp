// Plant and closed-loop benchmarks (docs/performance.md). Run: make bench (results in build/bench/results.json).
#include <benchmark/benchmark.h>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/rk4.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack {
namespace {

PlantState SomeState() {
  PlantState x;
  x.position_ned_m = Vec3(1.0, -2.0, -3.0);
  x.velocity_ned_mps = Vec3(0.5, 0.3, -1.0);
  x.euler_rad = Vec3(0.05, -0.03, 0.4);
  x.omega_body_radps = Vec3(0.1, -0.2, 0.05);
  return x;
}

void BM_PlantDerivative(benchmark::State& state) {
  const HelicopterParameters p;
  const PlantOptions options{static_cast<ForceModel>(state.range(0))};
  const RotorInputs u{82.0, 4.2, 0.01, -0.005};
  PlantState x = SomeState();
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    PlantState dx = PlantDerivative(p, options, x, u, Disturbance{});
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(BM_PlantDerivative)->Arg(0)->Arg(1)->ArgName("full_force_model");

void BM_Rk4Step(benchmark::State& state) {
  const HelicopterParameters p;
  const PlantOptions options;
  const RotorInputs u{82.0, 4.2, 0.01, -0.005};
  PlantState x = SomeState();
  const auto f = [&](double, const PlantState& s) { return PlantDerivative(p, options, s, u, Disturbance{}); };
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    PlantState next = Rk4Step(f, 0.0, x, 1e-3);
    benchmark::DoNotOptimize(next);
  }
}
BENCHMARK(BM_Rk4Step);

void BM_PaperScenario(benchmark::State& state) {
  const io::Scenario scenario = io::LoadScenario(std::string(HELITRACK_SOURCE_DIR) + "/config/paper_helix.yaml");
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const auto controller = io::MakeController(scenario.vehicle, scenario.controller);
  for (auto _ : state) {
    SimulationResult r = Simulate(scenario.vehicle, scenario.simulation, *trajectory, *controller);
    benchmark::DoNotOptimize(r.samples.data());
    if (r.failed) state.SkipWithError("the paper scenario failed");
  }
  state.counters["simulated_s"] = scenario.simulation.duration_s;
}
BENCHMARK(BM_PaperScenario)->Unit(benchmark::kMillisecond);

// The paper scenario flown on estimated state (config/paper_helix_rtk.yaml: the rtk sensors and the error-state EKF
// between plant and controller) against the same scenario on perfect feedback, in the same run; arg 0 the tuned
// MPC + backstepping, arg 1 the cascaded PID; arg 2 (sensing) 0 perfect, 1 rtk. `real_time_factor` = simulated
// seconds per wall second (docs/sensing.md, "Speed"). No samples kept, as in a study.
void BM_PaperScenarioSensing(benchmark::State& state) {
  const std::string config = std::string(HELITRACK_SOURCE_DIR) + "/config/";
  const char* controllers[] = {"controllers/mpc_backstepping_tuned.yaml", "controllers/cascaded_pid.yaml"};
  io::ScenarioLoadOptions load;
  load.controller_file = config + controllers[state.range(0)];
  const io::Scenario scenario =
      io::LoadScenario(config + (state.range(1) == 0 ? "paper_helix.yaml" : "paper_helix_rtk.yaml"), load);
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const auto controller = io::MakeController(scenario.vehicle, scenario.controller);
  SimulateOptions options;
  options.keep_samples = false;
  for (auto _ : state) {
    SimulationResult r = Simulate(scenario.vehicle, scenario.simulation, *trajectory, *controller, options);
    benchmark::DoNotOptimize(r.failed);
    if (r.failed) state.SkipWithError("the scenario failed");
  }
  state.counters["real_time_factor"] = benchmark::Counter(
      scenario.simulation.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperScenarioSensing)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"pid", "rtk"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace helitrack
