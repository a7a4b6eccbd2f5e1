// The study runner (docs/scale.md): a fixed robustness study (docs/robustness.md's mass, inertia and gust ranges,
// two controllers, 40 s flights) flown at 1 thread and at every core in the same run; flights per second, flights
// per core-second, and the speed-up and parallel efficiency of the pool. Also at the plant step that
// `--plant-step auto` chooses. Wall time (UseRealTime): threads are what is measured.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "helitrack/study/robustness.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack {
namespace {

constexpr int kSamples = 8;  // 16 flights: a few seconds per iteration at 1 thread

study::RobustnessSettings Settings(bool auto_step) {
  const std::string source = HELITRACK_SOURCE_DIR;
  study::RobustnessSettings s;
  s.scenario_file = source + "/config/paper_helix.yaml";
  s.scales = {"vehicle.mass_kg=0.85:1.15", "vehicle.inertia_diag_kgm2=0.8:1.2", "wind.gust.velocity_ned_mps=0:2"};
  s.samples = kSamples;
  s.seed = 1;
  s.controller_files = {source + "/config/controllers/mpc_backstepping_robust.yaml",
                        source + "/config/controllers/cascaded_pid.yaml"};
  s.plant_step_auto = auto_step;
  return s;
}

// Flies every flight of the plan on `jobs` threads; returns the wall time [s].
double FlyAll(const study::RobustnessPlan& plan, int jobs) {
  std::vector<std::size_t> todo(plan.FlightCount());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  study::RunnerOptions options;
  options.jobs = jobs;
  std::size_t done = 0;
  const auto start = std::chrono::steady_clock::now();
  study::RunFlights([&](std::size_t i) { return plan.MakeFlight(i); }, todo, options,
                    [&](study::FlightOutcome&&) { ++done; });
  benchmark::DoNotOptimize(done);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int Cores() { return study::ResolveJobs(0); }

// Arg 0: threads (0: every core); arg 1: 1 for the step --plant-step auto chooses.
void BM_RobustnessStudy(benchmark::State& state) {
  const int jobs = state.range(0) == 0 ? Cores() : static_cast<int>(state.range(0));
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(Settings(state.range(1) == 1), jobs);
  for (auto _ : state) FlyAll(plan, jobs);
  const double flights = static_cast<double>(plan.FlightCount()) * static_cast<double>(state.iterations());
  state.counters["flights_per_s"] = benchmark::Counter(flights, benchmark::Counter::kIsRate);
  state.counters["flights_per_core_s"] =
      benchmark::Counter(flights / jobs, benchmark::Counter::kIsRate);
  state.counters["threads"] = jobs;
  state.counters["plant_step_ms"] = 1e3 * (plan.plant_step ? plan.plant_step->chosen_step_s : 0.001);
}
BENCHMARK(BM_RobustnessStudy)
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Args({0, 1})
    ->ArgNames({"threads", "auto_step"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

// One thread and every core alternately in each iteration (the same load on both): speed-up and efficiency.
void BM_RobustnessStudySpeedup(benchmark::State& state) {
  const int cores = Cores();
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(Settings(false), cores);
  double serial_s = 0.0, parallel_s = 0.0;
  for (auto _ : state) {
    serial_s += FlyAll(plan, 1);
    parallel_s += FlyAll(plan, cores);
  }
  const double speedup = serial_s / parallel_s;
  state.counters["cores"] = cores;
  state.counters["speedup"] = speedup;
  state.counters["efficiency"] = speedup / cores;
}
BENCHMARK(BM_RobustnessStudySpeedup)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace helitrack
