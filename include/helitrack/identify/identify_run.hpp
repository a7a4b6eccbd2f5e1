#pragma once
// `helitrack identify` as one call (docs/identification.md), shared by the command line and Python: the start
// vehicle from a vehicle file and/or a scenario, the logs read, identify::Identify, each validation log checked,
// and the result folder written whole (identify.json, vehicle.yaml, plant.yaml) or not at all.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helitrack/identify/identification.hpp"

namespace helitrack::identify {

struct IdentifyRequest {
  std::vector<std::string> log_dirs;       ///< sensor log folders (io/sensor_log_csv.hpp)
  std::string vehicle_file;                ///< the start vehicle (the priors)
  std::string scenario_file;               ///< its plant section gives the model's structure (and its vehicle the start)
  std::vector<std::string> overrides;      ///< KEY=VALUE on the scenario
  std::vector<std::string> parameters;     ///< empty: DefaultParameters
  std::vector<std::string> validate_dirs;  ///< logs the model is checked on in the time domain
  std::filesystem::path out_dir;
};

struct IdentifyRun {
  IdentificationResult result;
  std::vector<ValidationResult> validations;
  nlohmann::json document;  ///< identify.json
  std::vector<std::string> notes;  ///< how the files combined (the scenario's notes)
};

/// Runs the request. Bad input (a missing or malformed file or log, an unknown parameter, no start vehicle, a log
/// the fit cannot use) throws io::ConfigError naming it, and nothing is written.
IdentifyRun RunIdentification(const IdentifyRequest& request);

}  // namespace helitrack::identify
