#include "helitrack/io/scenario_flight.hpp"

#include <string>
#include <utility>
#include <vector>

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

SimulationResult FlyScenarioLogged(const Scenario& scenario, const SimulateOptions& sinks, SensorLog* log) {
  if (!scenario.simulation.sensing.Active())
    throw ConfigError("a sensor log needs sensors and an estimator (perfect feedback records no sensors): set "
                      "sensors.profile and estimator.type");
  // The recorder sits between the sensors and the estimator: the factory is wrapped before the loop is built.
  Scenario logged = scenario;
  SensorLogRecorder recorder;
  logged.simulation.sensing.make_estimator = recorder.Wrap(scenario.simulation.sensing.make_estimator);
  SimulationResult result = FlyScenario(logged, sinks, {}, [&](ClosedLoop& loop) {
    std::vector<std::pair<std::string, InjectionSignal>> signals;
    for (const ScenarioExcitation& e : scenario.excitation)
      signals.emplace_back(std::string(InjectionPointName(e.point)), ExcitationSignal(e.signal));
    recorder.Attach(loop, std::move(signals));
  });
  *log = recorder.TakeLog();
  return result;
}

}  // namespace helitrack::io
