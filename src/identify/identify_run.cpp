#include "helitrack/identify/identify_run.hpp"

#include <fmt/core.h>

#include <algorithm>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/sensor_log_csv.hpp"
#include "helitrack/io/vehicle_io.hpp"

namespace helitrack::identify {
namespace {

// The plant settings the fit may change, as a scenario's `plant:` section.
std::string PlantSettingsYaml(const VehicleModel& m) {
  return fmt::format(
      "# Identified plant settings (helitrack identify; docs/identification.md).\n"
      "# Merge into a scenario's plant section (or pass each as --set plant.KEY=VALUE).\nplant:\n"
      "  actuator_delay_s: {:.17g}\n  dynamics:\n    flapping_time_constant_s: {:.17g}\n"
      "    servo_natural_frequency_radps: {:.17g}\n    servo_damping_ratio: {:.17g}\n",
      m.actuator_delay_s, m.plant.dynamics.flapping_time_constant_s, m.plant.dynamics.servo_natural_frequency_radps,
      m.plant.dynamics.servo_damping_ratio);
}

nlohmann::json ValidationToJson(const std::string& dir, const ValidationResult& vr) {
  nlohmann::json v = {{"log", dir}, {"windows", vr.windows}, {"outputs", nlohmann::json::array()}};
  for (const ValidationOutput& out : vr.outputs)
    v["outputs"].push_back(
        {{"output", out.output}, {"theil", out.theil}, {"rms_measured", out.rms_measured}, {"samples", out.samples}});
  // Each output's first checked window, every 4th sample, for the figures.
  nlohmann::json series = nlohmann::json::array();
  for (std::size_t o = 0; o < vr.measured.size(); ++o) {
    if (vr.measured[o].empty()) continue;
    nlohmann::json time = nlohmann::json::array(), measured = nlohmann::json::array(), model = nlohmann::json::array();
    for (std::size_t k = 0; k < vr.time_s[o].size(); k += 4) {
      time.push_back(vr.time_s[o][k]);
      measured.push_back(vr.measured[o][k]);
      model.push_back(vr.model[o][k]);
    }
    series.push_back({{"index", o}, {"time_s", time}, {"measured", measured}, {"model", model}});
  }
  v["series"] = series;
  return v;
}

}  // namespace

IdentifyRun RunIdentification(const IdentifyRequest& r) {
  IdentifyRun run;
  VehicleModel start;
  std::vector<std::string> inputs;
  if (!r.scenario_file.empty()) {
    // The scenario gives the model's structure (force model, servo and flapping options, the delay's prior); its
    // vehicle is the start unless a vehicle file names another.
    const io::Scenario scenario = io::LoadScenario(r.scenario_file, {r.overrides, ""});
    run.notes = scenario.notes;
    start.vehicle = scenario.vehicle;
    start.plant = scenario.simulation.plant;
    start.actuator_delay_s = scenario.simulation.actuators.delay_s;
    inputs = scenario.input_files;
  } else if (!r.overrides.empty()) {
    throw io::ConfigError("identify: --set needs --scenario (the settings it overrides)");
  }
  if (!r.vehicle_file.empty()) {
    start.vehicle = io::LoadVehicleFile(r.vehicle_file);
    inputs.push_back(r.vehicle_file);
  }
  if (r.scenario_file.empty() && r.vehicle_file.empty())
    throw io::ConfigError("identify: give the start vehicle (--vehicle FILE) or a scenario (--scenario FILE)");
  if (r.log_dirs.empty()) throw io::ConfigError("identify: give at least one sensor log folder");
  IdentificationSettings settings;
  settings.parameters = r.parameters;
  const auto& known = IdentifiableParameterKeys();
  for (const std::string& key : settings.parameters) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string names;
      for (const std::string& k : known) (names += names.empty() ? "" : "|") += k;
      throw io::ConfigError("identify --parameters: unknown parameter '" + key + "' (one of " + names + ")");
    }
  }
  std::vector<SensorLog> logs;
  for (const std::string& dir : r.log_dirs) logs.push_back(io::ReadSensorLog(dir));
  std::vector<SensorLog> validation_logs;
  for (const std::string& dir : r.validate_dirs) validation_logs.push_back(io::ReadSensorLog(dir));
  // The folder is checked and locked before the fit: a bad --out costs no work.
  io::StagedResultDirectory staged(r.out_dir, "identify", inputs);
  try {
    run.result = Identify(logs, start, settings);
    for (const SensorLog& log : validation_logs) run.validations.push_back(Validate(run.result.model, log));
  } catch (const IdentificationError& e) {
    throw io::ConfigError(std::string("identify: ") + e.what());  // bad input: exit 2, nothing written
  }
  run.document = IdentificationToJson(run.result);
  run.document["logs"] = r.log_dirs;
  for (std::size_t i = 0; i < run.validations.size(); ++i)
    run.document["validation"].push_back(ValidationToJson(r.validate_dirs[i], run.validations[i]));
  std::string header = "Identified by helitrack identify from";
  for (const std::string& dir : r.log_dirs) header += " " + dir;
  header += "\nParameters held at the start file's values:";
  bool any_held = false;
  for (const IdentifiedParameter& p : run.result.parameters)
    if (!p.identified) {
      header += " " + p.key;
      any_held = true;
    }
  if (!any_held) header += " none";
  header += "\nBounds, correlations and fit: identify.json beside this file (docs/identification.md).";
  io::WriteTextFile(staged.path() / "identify.json", run.document.dump(2) + "\n");
  io::WriteTextFile(staged.path() / "vehicle.yaml", io::VehicleYaml(run.result.model.vehicle, header));
  io::WriteTextFile(staged.path() / "plant.yaml", PlantSettingsYaml(run.result.model));
  staged.Commit();
  return run;
}

}  // namespace helitrack::identify
