// Identification (docs/identification.md): identify::Identify from the 120 s closed-loop log of
// config/identify/hover_chirps_rtk.yaml (target: under 60 s on two cores), and, as the peer measured in the same
// run, the flight that records the log.
#include <benchmark/benchmark.h>

#include <string>

#include "helitrack/identify/identification.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/vehicle_io.hpp"

namespace helitrack::identify {
namespace {

std::string Source(const std::string& relative) { return std::string(HELITRACK_SOURCE_DIR) + "/" + relative; }

SensorLog FlyLogged() {
  SensorLog log;
  SimulateOptions sinks;
  sinks.keep_samples = false;
  (void)io::FlyScenarioLogged(io::LoadScenario(Source("config/identify/hover_chirps_rtk.yaml")), sinks, &log);
  return log;
}

void BM_IdentifyFromA120sLog(benchmark::State& state) {
  const SensorLog log = FlyLogged();
  VehicleModel start;
  start.vehicle = io::LoadVehicleFile(Source("config/vehicles/xcell60.yaml"));
  for (auto _ : state) benchmark::DoNotOptimize(Identify({log}, start));
}
BENCHMARK(BM_IdentifyFromA120sLog)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_FlyTheLoggedIdentificationFlight(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(FlyLogged());
}
BENCHMARK(BM_FlyTheLoggedIdentificationFlight)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
}  // namespace helitrack::identify
