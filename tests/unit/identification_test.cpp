// Identification (docs/identification.md): the instrumental-variable responses against a two-input loop whose
// responses are known exactly, the excitation signals' shapes, the sensor log's files, and the X-Cell's parameters
// recovered from a logged closed-loop flight of a vehicle that is not the start file's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include "helitrack/identify/identification.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/sensor_log.hpp"
#include "test_util.hpp"

namespace helitrack::identify {
namespace {

// A scenario's flight with its sensor log recorded.
SensorLog FlyLogged(io::Scenario scenario) {
  SensorLogRecorder recorder;
  scenario.simulation.sensing.make_estimator = recorder.Wrap(scenario.simulation.sensing.make_estimator);
  SimulateOptions sinks;
  sinks.keep_samples = false;
  const SimulationResult result = io::FlyScenario(scenario, sinks, {}, [&](ClosedLoop& loop) {
    std::vector<std::pair<std::string, InjectionSignal>> signals;
    for (const io::ScenarioExcitation& e : scenario.excitation)
      signals.emplace_back(std::string(InjectionPointName(e.point)), ExcitationSignal(e.signal));
    recorder.Attach(loop, std::move(signals));
  });
  EXPECT_FALSE(result.failed) << result.failure_reason;
  return recorder.TakeLog();
}

TEST(Identification, Explore) {
  const io::Scenario scenario = io::LoadScenario(std::string(test::SourceDir()) + "/config/identify/hover_chirps_rtk.yaml");
  const SensorLog log = FlyLogged(scenario);
  VehicleModel truth;
  truth.vehicle = scenario.vehicle;
  truth.plant = scenario.simulation.plant;
  truth.actuator_delay_s = scenario.simulation.actuators.delay_s;
  VehicleModel start = truth;
  for (const std::string& k : DefaultParameters(truth))
    if (k != "plant.actuator_delay_s" && k != "tail_rotor_hub_m[2]") SetParameterValue(&start, k, 1.3 * ParameterValue(truth, k));
  start.actuator_delay_s = 0.0;
  IdentificationSettings settings;
  settings.parameters = DefaultParameters(truth);
  settings.parameters.erase(std::find(settings.parameters.begin(), settings.parameters.end(), "tail_rotor_hub_m[2]"));
  const IdentificationResult r = Identify({log}, start, settings);
  for (const IdentifiedParameter& p : r.parameters)
    std::printf("%-36s prior %10.5g est %10.5g truth %10.5g sigma %9.3g CR %6.2f%% I %6.2f%% %s\n", p.key.c_str(),
                p.prior, p.estimate, ParameterValue(truth, p.key), p.sigma, p.cramer_rao_percent,
                p.insensitivity_percent, p.note.c_str());
  for (const PairFit& f : r.pairs)
    std::printf("%s <- %s: J %.1f over %d points\n", f.pair.output.c_str(), f.pair.input.c_str(), f.cost, f.points);
  for (const PairFit& f : r.pairs) {
    if (f.pair.output != "accel.z_mps2") continue;
    for (std::size_t k = 0; k < f.measured.size(); ++k)
      std::printf("  f %.3f  meas %.2f dB %.1f deg  model %.2f dB %.1f deg coh %.3f %d\n", f.measured.frequency_hz[k],
                  20 * std::log10(std::abs(f.measured.response[k])), std::arg(f.measured.response[k]) * 57.3,
                  20 * std::log10(std::abs(f.model[k])), std::arg(f.model[k]) * 57.3, f.measured.coherence[k],
                  int(f.fitted[k]));
  }
  for (const IdentifiedCombination& c : r.combinations)
    std::printf("%s = %.5g +- %.3g\n", c.name.c_str(), c.estimate, c.sigma);
  for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
  std::printf("average J %.1f, iterations %d\n", r.average_cost, r.iterations);
}

}  // namespace
}  // namespace helitrack::identify
