#include "helitrack/io/scenario_flight.hpp"

#include <string>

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
  // The scenario's own excitation (docs/identification.md): every flight of it carries the signals.
  for (std::size_t i = 0; i < scenario.excitation.size(); ++i) {
    const ScenarioExcitation& e = scenario.excitation[i];
    if (loop_->Inject(e.point, ExcitationSignal(e.signal)) == InjectionError::kNotAtThisController)
      throw ConfigError(LocateSettings(scenario, FieldError("excitation[" + std::to_string(i) + "].point",
                                                            "a point of this controller (command points need an "
                                                            "outer/inner cascade)",
                                                            std::string(InjectionPointName(e.point)))));
  }
}

SimulationResult FlyScenario(const Scenario& scenario, const SimulateOptions& sinks,
                             const ScenarioFlightOptions& options, const std::function<void(ClosedLoop&)>& prepare) {
  ScenarioFlight flight(scenario, options);
  if (prepare) prepare(flight.loop());
  return RunClosedLoop(flight.loop(), sinks);
}

}  // namespace helitrack::io
