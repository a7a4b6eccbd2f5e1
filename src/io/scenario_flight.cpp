#include "helitrack/io/scenario_flight.hpp"

namespace helitrack::io {

ScenarioFlight::ScenarioFlight(const Scenario& scenario, const ScenarioFlightOptions& options)
    : trajectory_(MakeTrajectory(scenario.trajectory)) {
  if (options.controller != nullptr) {
    controller_ = options.controller;
  } else {
    owned_controller_ =
        MakeController(options.design_vehicle ? *options.design_vehicle : scenario.design_vehicle, scenario.controller);
    controller_ = owned_controller_.get();
  }
  loop_ = std::make_unique<ClosedLoop>(scenario.vehicle, scenario.simulation, *trajectory_, *controller_);
}

SimulationResult FlyScenario(const Scenario& scenario, const SimulateOptions& sinks,
                             const ScenarioFlightOptions& options, const std::function<void(ClosedLoop&)>& prepare) {
  ScenarioFlight flight(scenario, options);
  if (prepare) prepare(flight.loop());
  return RunClosedLoop(flight.loop(), sinks);
}

}  // namespace helitrack::io
