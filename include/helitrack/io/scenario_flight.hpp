#pragma once
// The one place a flight is assembled from a resolved scenario: its trajectory, its controller (designed on the
// design vehicle) and the closed loop of the vehicle flown (docs/closed-loop.md). `run`, every study, the tuner and
// Python fly through it.
#include <functional>
#include <memory>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/closed_loop.hpp"
#include "helitrack/sim/sensor_log.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::io {

struct ScenarioFlightOptions {
  /// The vehicle the scenario's controller is designed on; null: the scenario's design_vehicle (a study of model
  /// error passes its nominal vehicle here while the scenario's vehicle is the drawn world).
  const HelicopterParameters* design_vehicle = nullptr;
  /// A controller to fly instead of the scenario's (Python's own controllers); null: the scenario's. Not owned.
  TrackingController* controller = nullptr;
};

/// A scenario's closed loop, ready to step: owns the trajectory and the controller it made; refers to `scenario`,
/// which must outlive it. Not copyable or movable (the loop refers to its parts).
class ScenarioFlight {
 public:
  explicit ScenarioFlight(const Scenario& scenario, const ScenarioFlightOptions& options = {});
  ScenarioFlight(const ScenarioFlight&) = delete;
  ScenarioFlight& operator=(const ScenarioFlight&) = delete;

  [[nodiscard]] ClosedLoop& loop() { return *loop_; }
  [[nodiscard]] TrackingController& controller() { return *controller_; }
  [[nodiscard]] const Trajectory& trajectory() const { return *trajectory_; }

 private:
  std::unique_ptr<Trajectory> trajectory_;
  std::unique_ptr<TrackingController> owned_controller_;
  TrackingController* controller_ = nullptr;
  std::unique_ptr<ClosedLoop> loop_;
};

/// Flies the scenario to the end: the loop with `sinks` (as Simulate's options) subscribed and, before it flies,
/// `prepare` called on it (to inject signals or subscribe more sinks).
SimulationResult FlyScenario(const Scenario& scenario, const SimulateOptions& sinks,
                             const ScenarioFlightOptions& options = {},
                             const std::function<void(ClosedLoop&)>& prepare = {});

/// FlyScenario with the flight's sensor log recorded into `log` (`run --sensor-log`; docs/identification.md): what
/// the estimator is fed, and the commands and excitation at each controller sample. Throws ConfigError when the
/// scenario has no sensors and estimator (perfect feedback records no sensors).
SimulationResult FlyScenarioLogged(const Scenario& scenario, const SimulateOptions& sinks, SensorLog* log);

}  // namespace helitrack::io
