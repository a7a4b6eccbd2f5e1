#pragma once
// Scenario files (config/*.yaml): vehicle, plant, initial state, trajectory, wind and controller of one run.
// A section may name a file (`vehicle: {file: vehicles/xcell60.yaml}`, `controller: {file: ...}`, paths relative to
// the scenario) and override what it needs beside it; `--set a.b=value` overrides any scalar last. The controller,
// trajectory and estimator sections select their kind with `type:`, the sensors section its profile with
// `profile:` (io/kinds/, docs/extending.md).
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "helitrack/control/controller.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/kinds/controller_kinds.hpp"
#include "helitrack/io/kinds/estimator_kinds.hpp"
#include "helitrack/io/kinds/sensor_kinds.hpp"
#include "helitrack/io/kinds/trajectory_kinds.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/sim/closed_loop.hpp"
#include "helitrack/sim/excitation.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::io {

/// One signal of a scenario's `excitation:` section (docs/identification.md): where it enters the closed loop and
/// what it is. Every flight of the scenario injects it (run, studies, the tuner, Python).
struct ScenarioExcitation {
  InjectionPoint point = InjectionPoint::kActuatorTiltLon;
  ExcitationSettings signal;
};

struct Scenario {
  std::string name;
  std::string source_path;
  /// Every file the scenario was read from (scenario, vehicle, controller, the `file` trajectory's CSV): a result
  /// folder may not contain them.
  std::vector<std::string> input_files;
  HelicopterParameters vehicle;  ///< the vehicle flown: the world
  /// The vehicle the controller is designed on and the estimator assumes (`design_vehicle:`; default: `vehicle`).
  HelicopterParameters design_vehicle;
  SimulationSettings simulation;
  TrajectoryConfig trajectory;
  ControllerConfig controller;
  std::string sensor_profile = "perfect";  ///< `sensors.profile`: its numbers are simulation.sensing.sensors
  /// `estimator:`; simulation.sensing.make_estimator builds it (MakeEstimatorFactory), none for perfect.
  EstimatorConfig estimator;
  std::vector<ScenarioExcitation> excitation;  ///< `excitation:`, in the file's order
  nlohmann::json resolved;  ///< every setting used, as resolved (defaults included)
  /// What the user should know about how the files and options combined (e.g. scenario settings of a controller
  /// that a command-line controller replaced); one line each, printed by the CLI.
  std::vector<std::string> notes;
  /// Where each setting was given (file and line, or option), for the messages of later checks (LocateSettings);
  /// null for a scenario built in code.
  std::shared_ptr<const SettingOrigins> origins;
};

/// The force models by the name the files (plant.fidelity) and `helitrack trim --fidelity` give them.
const std::vector<std::pair<std::string, ForceModel>>& ForceModelNames();

/// The controller rule (README, docs/extending.md): a controller file chosen on the command line (`controller_file`,
/// i.e. `compare`/`robustness --controllers FILE`, or the override `controller.file=FILE`) replaces the scenario's
/// whole controller section, and the settings the scenario wrote beside its own controller file go with that
/// controller (Scenario::notes names them). Every other override, `controller.KEY=VALUE` included, then applies to
/// the controller flown, in the order given.
struct ScenarioLoadOptions {
  std::vector<std::string> overrides;   ///< "KEY=VALUE" assignments, applied after the files
  std::string controller_file;          ///< if set (a path from the working directory), replaces the controller section
};

/// Loads, resolves and validates a scenario. Throws ConfigError with one line naming the problem.
Scenario LoadScenario(const std::string& path, const ScenarioLoadOptions& options = {});

/// Loads a scenario from YAML (or JSON) text as if it were a file in `base_dir`: file sections resolve against
/// `base_dir`, and `source_name` names the source in messages and is the default scenario name.
Scenario LoadScenarioFromText(const std::string& text, const std::string& base_dir, const std::string& source_name,
                              const ScenarioLoadOptions& options = {});

/// `message` with the places of the settings of `scenario` it names (SettingOrigins::Locate), for the checks made
/// after loading (work limits, feasibility); unchanged for a scenario built in code.
std::string LocateSettings(const Scenario& scenario, const std::string& message);

/// The trajectory of the kind held in `config` (TrajectoryKinds()).
std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryConfig& config);
/// The controller of the kind held in `config` (ControllerKinds()), designed for `vehicle`.
std::unique_ptr<TrackingController> MakeController(const HelicopterParameters& vehicle, const ControllerConfig& config);

}  // namespace helitrack::io
