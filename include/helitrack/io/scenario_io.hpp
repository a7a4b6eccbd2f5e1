#pragma once
// Scenario files (config/*.yaml): vehicle, plant, initial state, trajectory, wind and controller of one run.
// A section may name a file (`vehicle: {file: vehicles/xcell60.yaml}`, `controller: {file: ...}`, paths relative to
// the scenario) and override what it needs beside it; `--set a.b=value` overrides any scalar last.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/control/controller.hpp"
#include "helitrack/control/mpc_backstepping_controller.hpp"
#include "helitrack/control/reference.hpp"
#include "helitrack/control/trajectories/lemniscate.hpp"
#include "helitrack/control/trajectories/orbit.hpp"
#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/control/trajectories/sampled_path.hpp"
#include "helitrack/control/trajectories/waypoints.hpp"
#include "helitrack/control/trajectories/yaw.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::io {

/// The `trajectory:` section (readers and factory in src/io/trajectory_kinds.cpp).
struct TrajectoryConfig {
  std::string type = "helix";  ///< helix | hover | line | lemniscate | orbit | pirouette | waypoints | file
  HelixSettings helix;
  Vec3 point_ned_m = Vec3(0.0, 0.0, -1.0);    ///< hover: the point; line: the start
  Vec3 velocity_ned_mps = Vec3(1.0, 0.0, 0.0);  ///< line
  double yaw_rad = 0.0;                       ///< hover, line, file without a yaw column
  LemniscateSettings lemniscate;
  OrbitSettings orbit;
  PirouetteSettings pirouette;
  WaypointSettings waypoints;
  std::string path_file;  ///< file: the CSV as resolved (relative to the scenario)
  PathSamples path;       ///< file: its samples, read when the scenario is loaded
  YawSettings yaw;        ///< `yaw:` subsection; mode trajectory keeps the trajectory's own yaw
};

struct ControllerConfig {
  std::string type = "mpc_backstepping";  ///< mpc_backstepping | cascaded_pid
  MpcBacksteppingSettings mpc_backstepping;
  CascadedPidSettings cascaded_pid;
  /// The period at which the simulator samples the selected controller [s].
  double SamplePeriod() const {
    return type == "cascaded_pid" ? cascaded_pid.sample_time_s : mpc_backstepping.inner_sample_time_s;
  }
};

struct Scenario {
  std::string name;
  std::string source_path;
  HelicopterParameters vehicle;
  SimulationSettings simulation;
  TrajectoryConfig trajectory;
  ControllerConfig controller;
  nlohmann::json resolved;  ///< every setting used, as resolved (defaults included)
};

struct ScenarioLoadOptions {
  std::vector<std::string> overrides;   ///< "KEY=VALUE" assignments, applied after the files
  std::string controller_file;          ///< if set, replaces the scenario's controller section with this file
};

/// Loads, resolves and validates a scenario. Throws ConfigError with one line naming the problem.
Scenario LoadScenario(const std::string& path, const ScenarioLoadOptions& options = {});

std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryConfig& config);
std::unique_ptr<TrackingController> MakeController(const HelicopterParameters& vehicle, const ControllerConfig& config);

}  // namespace helitrack::io
