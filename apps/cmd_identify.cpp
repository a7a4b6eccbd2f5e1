// `helitrack identify LOG_DIR ...`: the vehicle's physical parameters from its sensor logs (docs/identification.md;
// the computation is identify::Identify). Writes identify.json, the identified vehicle file and the plant settings
// beside it, whole or not at all.
#include <fmt/core.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/identify/identification.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/sensor_log_csv.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "notes.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

// The plant settings the fit may change, as a scenario's `plant:` section.
std::string PlantSettingsYaml(const identify::VehicleModel& m, const std::string& header) {
  return fmt::format(
      "# {}\n# Merge into a scenario's plant section (or pass each as --set plant.KEY=VALUE).\nplant:\n"
      "  actuator_delay_s: {:.17g}\n  dynamics:\n    flapping_time_constant_s: {:.17g}\n"
      "    servo_natural_frequency_radps: {:.17g}\n    servo_damping_ratio: {:.17g}\n",
      header, m.actuator_delay_s, m.plant.dynamics.flapping_time_constant_s,
      m.plant.dynamics.servo_natural_frequency_radps, m.plant.dynamics.servo_damping_ratio);
}

}  // namespace

int RunIdentify(const IdentifyCliOptions& o) {
  identify::VehicleModel start;
  std::vector<std::string> inputs;
  if (!o.scenario_file.empty()) {
    // The scenario gives the model's structure (force model, servo and flapping options, the delay's prior) and
    // the IMU's lever arm; its vehicle is the start unless --vehicle names another.
    const io::Scenario scenario = io::LoadScenario(o.scenario_file, {o.overrides, ""});
    PrintNotes(scenario.notes);
    start.vehicle = scenario.vehicle;
    start.plant = scenario.simulation.plant;
    start.actuator_delay_s = scenario.simulation.actuators.delay_s;
    inputs = scenario.input_files;
  } else if (!o.overrides.empty()) {
    throw io::ConfigError("identify: --set needs --scenario (the settings it overrides)");
  }
  if (!o.vehicle_file.empty()) {
    start.vehicle = io::LoadVehicleFile(o.vehicle_file);
    inputs.push_back(o.vehicle_file);
  }
  if (o.scenario_file.empty() && o.vehicle_file.empty())
    throw io::ConfigError("identify: give the start vehicle (--vehicle FILE) or a scenario (--scenario FILE)");
  identify::IdentificationSettings settings;
  settings.parameters = o.parameters;
  for (const std::string& key : settings.parameters) {
    const auto& known = identify::IdentifiableParameterKeys();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string names;
      for (const std::string& k : known) (names += names.empty() ? "" : "|") += k;
      throw io::ConfigError("identify --parameters: unknown parameter '" + key + "' (one of " + names + ")");
    }
  }
  std::vector<SensorLog> logs;
  for (const std::string& dir : o.log_dirs) logs.push_back(io::ReadSensorLog(dir));
  const fs::path out = o.out_dir.empty() ? fs::path("results") / "identify" : fs::path(o.out_dir);
  io::StagedResultDirectory staged(out, "identify", inputs);
  identify::IdentificationResult result;
  try {
    result = identify::Identify(logs, start, settings);
  } catch (const identify::IdentificationError& e) {
    throw io::ConfigError(std::string("identify: ") + e.what());  // bad input: exit 2, nothing written
  }
  nlohmann::json doc = identify::IdentificationToJson(result);
  doc["logs"] = o.log_dirs;
  std::vector<identify::ValidationResult> validations;
  for (const std::string& dir : o.validate_dirs) {
    try {
      validations.push_back(identify::Validate(result.model, io::ReadSensorLog(dir)));
    } catch (const identify::IdentificationError& e) {
      throw io::ConfigError("identify --validate " + dir + ": " + e.what());
    }
    nlohmann::json v = {{"log", dir}, {"windows", validations.back().windows}, {"outputs", nlohmann::json::array()}};
    for (const identify::ValidationOutput& out : validations.back().outputs)
      v["outputs"].push_back({{"output", out.output}, {"theil", out.theil}, {"rms_measured", out.rms_measured},
                              {"samples", out.samples}});
    // Each output's first checked window, every 4th sample, for the figures.
    const identify::ValidationResult& vr = validations.back();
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
    doc["validation"].push_back(v);
  }
  std::string header = "Identified by helitrack identify from";
  for (const std::string& dir : o.log_dirs) header += " " + dir;
  header += "\nParameters held at the start file's values:";
  bool any_held = false;
  for (const identify::IdentifiedParameter& p : result.parameters)
    if (!p.identified) {
      header += " " + p.key;
      any_held = true;
    }
  if (!any_held) header += " none";
  header += "\nBounds, correlations and fit: identify.json beside this file (docs/identification.md).";
  io::WriteTextFile(staged.path() / "identify.json", doc.dump(2) + "\n");
  io::WriteTextFile(staged.path() / "vehicle.yaml", io::VehicleYaml(result.model.vehicle, header));
  io::WriteTextFile(staged.path() / "plant.yaml", PlantSettingsYaml(result.model, "Identified plant settings"));
  staged.Commit();
  if (!o.quiet) {
    for (const identify::IdentifiedParameter& p : result.parameters) {
      if (p.identified)
        fmt::print("{:<42} {:>12.6g}  +- {:<10.3g} (CR {:.1f} %, insensitivity {:.1f} %)\n", p.key, p.estimate,
                   p.sigma, p.cramer_rao_percent, p.insensitivity_percent);
      else
        fmt::print("{:<42} {:>12.6g}  {}\n", p.key, p.estimate, p.note);
    }
    for (const identify::PairFit& f : result.pairs)
      if (f.points >= 5) fmt::print("  {} from {}: J = {:.1f} over {} frequencies\n", f.pair.output, f.pair.input, f.cost, f.points);
    for (const std::string& note : result.notes) fmt::print("  note: {}\n", note);
    for (std::size_t i = 0; i < validations.size(); ++i) {
      std::string line;
      for (const identify::ValidationOutput& out : validations[i].outputs)
        line += fmt::format(" {} {:.3f}", out.output, out.theil);
      fmt::print("  validation on {} ({} windows), Theil:{}\n", o.validate_dirs[i], validations[i].windows, line);
    }
    fmt::print("identify: average J = {:.1f}; {}/vehicle.yaml, {}/plant.yaml, {}/identify.json\n", result.average_cost,
               out.string(), out.string(), out.string());
  }
  return kExitOk;
}

}  // namespace helitrack::app
