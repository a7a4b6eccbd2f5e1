#include "helitrack/io/scenario_io.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <optional>
#include <variant>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/range_option.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack::io {

const std::vector<std::pair<std::string, ForceModel>>& ForceModelNames() {
  static const std::vector<std::pair<std::string, ForceModel>> names = {{"paper", ForceModel::kPaper},
                                                                        {"full", ForceModel::kFull}};
  return names;
}

namespace {

namespace fs = std::filesystem;

// The plant's and the wind's options as the file names them: one table of (name, value) per option, read by
// ConfigReader::ReadEnum, whose message for any other name is the one of the kind tables (OneOfMessage). An option
// selects a value inside one model, with no settings or factory of its own, so a name table is its whole row.
const std::vector<std::pair<std::string, ForceModel>>& kForceModels = ForceModelNames();
const std::vector<std::pair<std::string, WindEntry>> kWindEntries = {{"kinematic", WindEntry::kKinematic},
                                                                      {"drag", WindEntry::kDrag}};
// `none` switches the turbulence off.
const std::vector<std::pair<std::string, std::optional<TurbulenceSeverity>>> kTurbulenceSeverities = {
    {"none", std::nullopt},
    {"light", TurbulenceSeverity::kLight},
    {"moderate", TurbulenceSeverity::kModerate},
    {"severe", TurbulenceSeverity::kSevere}};

// SimulationSettings' fields as the scenario file spells them (the rest have the same name in both).
const std::vector<std::pair<std::string, std::string>> kSimulationFieldsInTheFile = {
    {"plant_step_s", "plant.step_s"},
    {"gust.", "wind.gust."},
    {"turbulence.dryden.", "wind.turbulence."},
    {"turbulence.", "wind.turbulence."},
    {"external_force_ned_n", "disturbance.force_ned_n"},
    {"actuators.delay_s", "plant.actuator_delay_s"},
    {"actuators.effectiveness", "plant.actuator_effectiveness"},
    {"actuators.channel_delay_s", "plant.actuator_channel_delay_s"},
};

// A section that names a file: the file is the base, the section's other keys overlay it.
YAML::Node ResolveFileSection(const YAML::Node& section, const fs::path& base_dir, const std::string& name,
                              std::string* file_used, SettingOrigins* origins) {
  if (!section || !section.IsMap() || !section["file"]) return section;
  if (!section["file"].IsScalar()) throw ConfigError(FieldError(name + ".file", "a file path", "a list or map"));
  const fs::path file = base_dir / section["file"].Scalar();
  *file_used = file.lexically_normal().string();
  YAML::Node base;
  SettingOrigins file_origins;
  try {
    base = LoadYamlFile(*file_used, &file_origins);
  } catch (const ConfigError& e) {
    throw ConfigError(name + ".file: " + e.what());
  }
  if (!base.IsMap()) throw ConfigError(name + ".file '" + *file_used + "': expected a map of settings");
  YAML::Node overlay = YAML::Clone(section);
  overlay.remove("file");
  MergeInto(base, overlay);
  origins->Graft(name, file_origins);
  return base;
}

// The scenario name is the default result folder results/<name>: a plain name, so it cannot point elsewhere.
void CheckPlainName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.front() == '.' ||
      name.find_first_of("/\\") != std::string::npos || name.find('\0') != std::string::npos)
    throw ConfigError("name: '" + CutValue(name) +
                      "' must be a plain folder name (no '/', not '.' or '..', no leading '.'), e.g. name: my_run");
}

// Replaces the controller section by `{file: file}` (relative to the scenario). The keys the scenario wrote beside
// its own controller file tuned that controller: they go with it, and a note names them.
void ReplaceControllerSection(YAML::Node root, const std::string& file, std::vector<std::string>* notes) {
  const YAML::Node old = root["controller"];
  std::string dropped;
  if (old && old.IsMap()) {
    for (const auto& kv : old) {
      const std::string key = kv.first.as<std::string>();
      if (key != "file") dropped += (dropped.empty() ? "" : ", ") + key;
    }
  }
  if (!dropped.empty()) {
    const std::string was = old["file"] && old["file"].IsScalar() ? " beside " + old["file"].Scalar() : "";
    notes->push_back("controller " + file + " replaces the scenario's controller section: its settings" + was +
                     " (" + dropped + ") are not applied");
  }
  YAML::Node section(YAML::NodeType::Map);
  section["file"] = file;
  root["controller"] = section;
}

// The `excitation:` list (docs/identification.md): each element a point, a type and that type's fields; the signal
// is held at the controller period unless the element says otherwise (a flight computer injects at its loop rate).
std::vector<ScenarioExcitation> ReadExcitation(ConfigReader* r, double controller_period_s, double duration_s,
                                               bool sensing) {
  std::vector<ScenarioExcitation> excitation;
  std::vector<ConfigReader> items = r->Items("excitation");
  for (ConfigReader& item : items) {
    ScenarioExcitation e;
    std::string point;
    item.Read("point", &point);
    const std::optional<InjectionPoint> found = InjectionPointFromName(point);
    if (!found) {
      std::string names;
      for (const auto& [name, p] : InjectionPointNames()) (names += names.empty() ? "" : "|") += name;
      throw ConfigError(OneOfMessage(item.Path("point"), names, point));
    }
    e.point = *found;
    if (!sensing && point.rfind("sensor.", 0) == 0)
      throw ConfigError(FieldError(item.Path("point"), "a point the flight has (sensor points need sensors and an "
                                                       "estimator)", point));
    std::string type = "log_chirp";
    item.Read("type", &type);
    if (type == "log_chirp") {
      LogChirpSettings c;
      c.hold_period_s = controller_period_s;
      for (auto [key, member] : {std::pair{"magnitude", &c.magnitude}, {"start_frequency_hz", &c.start_frequency_hz},
                                 {"stop_frequency_hz", &c.stop_frequency_hz}, {"hold_s", &c.hold_s},
                                 {"sweep_s", &c.sweep_s}, {"fade_in_s", &c.fade_in_s}, {"fade_out_s", &c.fade_out_s},
                                 {"start_time_s", &c.start_time_s}, {"hold_period_s", &c.hold_period_s}})
        item.Read(key, member);
      e.signal = c;
    } else if (type == "multisine") {
      MultisineSettings m;
      m.hold_period_s = controller_period_s;
      for (auto [key, member] : {std::pair{"magnitude", &m.magnitude}, {"low_frequency_hz", &m.low_frequency_hz},
                                 {"high_frequency_hz", &m.high_frequency_hz}, {"period_s", &m.period_s},
                                 {"duration_s", &m.duration_s}, {"fade_in_s", &m.fade_in_s},
                                 {"fade_out_s", &m.fade_out_s}, {"start_time_s", &m.start_time_s},
                                 {"hold_period_s", &m.hold_period_s}})
        item.Read(key, member);
      item.Read("axis_index", &m.axis_index);
      item.Read("axis_count", &m.axis_count);
      e.signal = m;
    } else if (type == "doublet" || type == "3211") {
      PulseTrainSettings p;
      p.type = type == "doublet" ? PulseTrainType::kDoublet : PulseTrainType::kThreeTwoOneOne;
      p.hold_period_s = controller_period_s;
      for (auto [key, member] : {std::pair{"magnitude", &p.magnitude}, {"pulse_s", &p.pulse_s},
                                 {"start_time_s", &p.start_time_s}, {"hold_period_s", &p.hold_period_s}})
        item.Read(key, member);
      e.signal = p;
    } else {
      throw ConfigError(OneOfMessage(item.Path("type"), "log_chirp|multisine|doublet|3211", type));
    }
    item.Finish();
    if (const auto error = ValidateExcitation(e.signal)) throw ConfigError(item.Path(*error));
    if (ExcitationEndS(e.signal) > duration_s + 1e-9)
      throw ConfigError(FieldError(item.Path("start_time_s"),
                                   "early enough for the signal to end by duration_s (" + FormatNumber(duration_s) +
                                       " s; it ends at " + FormatNumber(ExcitationEndS(e.signal)) + " s)",
                                   std::visit([](const auto& s) { return s.start_time_s; }, e.signal)));
    excitation.push_back(std::move(e));
  }
  return excitation;
}

void ReadState(ConfigReader r, PlantState* s) {
  r.Read("position_ned_m", &s->position_ned_m);
  r.Read("velocity_ned_mps", &s->velocity_ned_mps);
  r.Read("euler_rad", &s->euler_rad);
  r.Read("omega_body_radps", &s->omega_body_radps);
  r.Finish();
}

// The gust's two forms (docs/conventions.md, "Gust direction"): the vector velocity_ned_mps, or speed_mps and
// azimuth_rad with an optional elevation_rad (0: horizontal). Exactly one form; absent both, the default vector.
const char* const kGustDirectionKeys[] = {"speed_mps", "azimuth_rad", "elevation_rad"};

void ReadGustVelocity(ConfigReader* gr, Vec3* velocity_ned_mps) {
  std::string direction_keys;
  for (const char* key : kGustDirectionKeys)
    if (gr->Has(key)) direction_keys += (direction_keys.empty() ? "" : " and ") + gr->Path(key);
  if (direction_keys.empty()) {
    gr->Read("velocity_ned_mps", velocity_ned_mps);
    return;
  }
  if (gr->Has("velocity_ned_mps"))
    throw ConfigError(gr->Path("velocity_ned_mps") + " and " + direction_keys +
                      ": give the gust one way, as a vector or by speed and direction, not both");
  for (const char* key : {"speed_mps", "azimuth_rad"})
    if (!gr->Has(key))
      throw ConfigError(gr->Path(key) + " is missing: a gust by direction needs " + gr->Path("speed_mps") + " and " +
                        gr->Path("azimuth_rad") + " (" + gr->Path("elevation_rad") + " is optional, 0), given " +
                        direction_keys);
  GustDirection direction;
  gr->Read("speed_mps", &direction.speed_mps);
  gr->Read("azimuth_rad", &direction.azimuth_rad);
  gr->Read("elevation_rad", &direction.elevation_rad);
  if (!(std::isfinite(direction.speed_mps) && direction.speed_mps >= 0.0))
    throw ConfigError(FieldError(gr->Path("speed_mps"), "non-negative and finite", direction.speed_mps));
  if (!std::isfinite(direction.azimuth_rad))
    throw ConfigError(FieldError(gr->Path("azimuth_rad"), "finite", direction.azimuth_rad));
  if (!(std::abs(direction.elevation_rad) <= 0.5 * kPi))
    throw ConfigError(FieldError(gr->Path("elevation_rad"), "within [-pi/2, pi/2]", direction.elevation_rad));
  *velocity_ned_mps = GustVelocityOf(direction);
}

// An override of one gust form replaces the other form already there (the file's, or an earlier override's): a
// direction key over a vector first turns the vector into its (speed, azimuth, elevation), so that
// `--set wind.gust.azimuth_rad=X` (or a study's --draw of it) turns the scenario's gust to azimuth X keeping its
// speed and elevation; velocity_ned_mps over a direction drops the direction's keys.
void ReplaceOtherGustForm(YAML::Node root, const std::string& key) {
  static const std::string kGust = "wind.gust.";
  if (key.rfind(kGust, 0) != 0) return;
  const std::string field = key.substr(kGust.size());
  const bool direction_key =
      std::any_of(std::begin(kGustDirectionKeys), std::end(kGustDirectionKeys), [&](const char* k) { return field == k; });
  if (!direction_key && field != "velocity_ned_mps") return;
  if (!root.IsMap() || !root["wind"].IsMap() || !root["wind"]["gust"].IsMap()) return;
  YAML::Node gust = root["wind"]["gust"];
  if (field == "velocity_ned_mps") {
    for (const char* k : kGustDirectionKeys) gust.remove(k);
    return;
  }
  const YAML::Node vector = gust["velocity_ned_mps"];
  if (!vector || !vector.IsSequence() || vector.size() != 3) return;  // the reader names what is wrong with it
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> element = vector[i].IsScalar() ? FiniteNumberIn(vector[i].Scalar()) : std::nullopt;
    if (!element) return;
    v[i] = *element;
  }
  const GustDirection d = GustDirectionOf(v);
  gust.remove("velocity_ned_mps");
  gust["speed_mps"] = FormatExactNumber(d.speed_mps);
  gust["azimuth_rad"] = FormatExactNumber(d.azimuth_rad);
  gust["elevation_rad"] = FormatExactNumber(d.elevation_rad);
}

// The controller section replaced by a file an option names (`source`): the section's places go with it.
void ReplaceControllerOrigins(const std::string& source, SettingOrigins* origins) {
  origins->ReplaceByOption("controller", source);
  origins->Record("controller", {source, 0, true, false});
  origins->Record("controller.file", {source, 0, false, false});
}

Scenario LoadScenarioFromRoot(YAML::Node root, const std::string& path, const fs::path& base_dir,
                              const ScenarioLoadOptions& options, SettingOrigins* origins);

// `path` names the source in messages and gives the default name; file sections resolve against `base_dir`;
// `origins` holds the places of the root's values. Every message names the places of the settings it names.
Scenario LoadLocatedScenario(YAML::Node root, const std::string& path, const fs::path& base_dir,
                             const ScenarioLoadOptions& options, SettingOrigins origins) {
  auto shared = std::make_shared<SettingOrigins>(std::move(origins));
  try {
    Scenario sc = LoadScenarioFromRoot(std::move(root), path, base_dir, options, shared.get());
    sc.origins = std::move(shared);
    return sc;
  } catch (const ConfigError& e) {
    throw ConfigError(shared->Locate(e.what()));
  }
}

Scenario LoadScenarioFromRoot(YAML::Node root, const std::string& path, const fs::path& base_dir,
                              const ScenarioLoadOptions& options, SettingOrigins* origins) {
  if (!root.IsMap()) throw ConfigError("scenario '" + path + "': expected a map of settings");
  Scenario sc;
  // The controller rule (docs/extending.md, "Controller overrides"): a controller chosen on the command line
  // replaces the scenario's whole controller section; then every other --set applies, in order.
  std::vector<std::pair<std::string, std::string>> assignments;
  for (const std::string& assignment : options.overrides) assignments.push_back(SplitOverride(assignment));
  if (!options.controller_file.empty()) {
    ReplaceControllerSection(root, fs::relative(fs::absolute(options.controller_file), fs::absolute(base_dir)).string(),
                             &sc.notes);
    ReplaceControllerOrigins("from the command line's controller file", origins);
  }
  for (const auto& [key, value] : assignments) {
    if (key != "controller.file") continue;
    ReplaceControllerSection(root, value, &sc.notes);
    ReplaceControllerOrigins("from --set controller.file", origins);
  }
  for (const auto& [key, value] : assignments) {
    if (key == "controller.file") continue;
    ReplaceOtherGustForm(root, key);
    ApplyOverride(root, key, value);
    origins->ReplaceByOption(key, "from --set " + key);
  }

  sc.source_path = path;
  sc.name = fs::path(path).stem().string();
  ConfigReader r(root, "", &sc.resolved);
  r.Read("name", &sc.name);
  CheckPlainName(sc.name);
  r.Read("duration_s", &sc.simulation.duration_s);

  std::string vehicle_file, controller_file;
  const YAML::Node vehicle_node = ResolveFileSection(root["vehicle"], base_dir, "vehicle", &vehicle_file, origins);
  r.Consume("vehicle");
  {
    ConfigReader vr(vehicle_node ? vehicle_node : YAML::Node(YAML::NodeType::Map), "vehicle",
                    &sc.resolved["vehicle"]);
    sc.vehicle = ReadVehicle(vr);
    if (!vehicle_file.empty()) sc.resolved["vehicle"]["file"] = vehicle_file;
  }
  // The vehicle the controller is designed on (and the estimator assumes), when it is not the one flown: the
  // world and the design apart (docs/closed-loop.md). Same section form as `vehicle:`.
  std::string design_vehicle_file;
  sc.design_vehicle = sc.vehicle;
  if (root["design_vehicle"]) {
    const YAML::Node design_node =
        ResolveFileSection(root["design_vehicle"], base_dir, "design_vehicle", &design_vehicle_file, origins);
    ConfigReader dvr(design_node, "design_vehicle", &sc.resolved["design_vehicle"]);
    sc.design_vehicle = ReadVehicle(dvr);
    if (!design_vehicle_file.empty()) sc.resolved["design_vehicle"]["file"] = design_vehicle_file;
  }
  r.Consume("design_vehicle");

  {
    ConfigReader pr = r.Child("plant");
    PlantOptions& options = sc.simulation.plant;
    pr.ReadEnum("fidelity", &options.force_model, kForceModels);
    pr.Read("step_s", &sc.simulation.plant_step_s);
    pr.Read("rotor_flapping", &options.rotor_flapping);
    pr.Read("flapping_rate_coupling", &options.flapping_rate_coupling);
    pr.Read("servo_dynamics", &options.servo_dynamics);
    pr.Read("fuselage_drag", &options.fuselage_drag);
    pr.Read("actuator_delay_s", &sc.simulation.actuators.delay_s);
    pr.Read("actuator_effectiveness", &sc.simulation.actuators.effectiveness);
    pr.Read("actuator_channel_delay_s", &sc.simulation.actuators.channel_delay_s);
    ConfigReader dr = pr.Child("dynamics");
    dr.ReadFields(DynamicsScalarFields(), &options.dynamics);
    dr.Read("drag_area_m2", &options.dynamics.drag_area_m2);
    dr.Finish();
    pr.Finish();
  }
  ReadState(r.Child("initial_state"), &sc.simulation.initial_state);
  {
    ConfigReader tr = r.Child("trajectory");
    // yaw: is common to every kind, read before the kind's row (which finishes the section).
    if (tr.Has("yaw")) ReadYawSettings(tr.Child("yaw"), sc.simulation.duration_s, &sc.trajectory.yaw);
    sc.trajectory.settings = TrajectoryKinds().Read(tr, TrajectoryReadContext{base_dir});
  }
  {
    ConfigReader wr = r.Child("wind");
    ConfigReader gr = wr.Child("gust");
    gr.Read("enabled", &sc.simulation.gust.enabled);
    ReadGustVelocity(&gr, &sc.simulation.gust.velocity_ned_mps);
    gr.Read("onset_s", &sc.simulation.gust.onset_s);
    gr.ReadEnum("entry", &sc.simulation.gust.entry, kWindEntries);
    gr.Finish();
    ConfigReader tr = wr.Child("turbulence");
    TurbulenceSettings& turbulence = sc.simulation.turbulence;
    std::optional<TurbulenceSeverity> severity;
    if (turbulence.enabled) severity = turbulence.dryden.severity;
    tr.ReadEnum("severity", &severity, kTurbulenceSeverities);
    turbulence.enabled = severity.has_value();
    turbulence.dryden.severity = severity.value_or(TurbulenceSeverity::kLight);
    tr.ReadEnum("entry", &turbulence.entry, kWindEntries);
    int seed = static_cast<int>(turbulence.dryden.seed);
    tr.Read("seed", &seed);
    if (seed < 0) throw ConfigError(FieldError(tr.Path("seed"), "non-negative", seed));
    turbulence.dryden.seed = static_cast<std::uint64_t>(seed);
    tr.Read("sample_time_s", &turbulence.dryden.sample_time_s);
    tr.Read("min_airspeed_mps", &turbulence.dryden.min_airspeed_mps);
    tr.Read("mean_wind_azimuth_rad", &turbulence.dryden.mean_wind_azimuth_rad);
    tr.Finish();
    wr.Finish();
  }
  {
    ConfigReader dr = r.Child("disturbance");
    dr.Read("force_ned_n", &sc.simulation.external_force_ned_n);
    dr.Finish();
  }
  r.Read("divergence_position_error_m", &sc.simulation.divergence_position_error_m);

  const YAML::Node controller_node =
      ResolveFileSection(root["controller"], base_dir, "controller", &controller_file, origins);
  r.Consume("controller");
  {
    ConfigReader cr(controller_node ? controller_node : YAML::Node(YAML::NodeType::Map), "controller",
                    &sc.resolved["controller"]);
    sc.controller.settings = ControllerKinds().Read(cr, sc.design_vehicle);
    if (!controller_file.empty()) sc.resolved["controller"]["file"] = controller_file;
  }
  // The controller's period against the plant step: a rule between two sections, named by both keys here, where
  // the controller's key is known (ValidateSimulationSettings checks it too, for callers without a file).
  const double period = sc.controller.SamplePeriod(), step = sc.simulation.plant_step_s;
  if (step > 0.0 && period > 0.0 && IntegerPeriodRatio(period, step) == 0)
    throw ConfigError(FieldError("controller." + sc.controller.SamplePeriodKey(),
                                 "a whole multiple of plant.step_s (" + FormatNumber(step) + " s)", period));
  {
    // The sensors, then the estimator fed by them (io/kinds/sensor_kinds.hpp, estimator_kinds.hpp): after the
    // controller, whose period the plant step must divide before the sensors' periods are held against it.
    EstimatorReadContext context{ReadSensors(r.Child("sensors"), step), sc.design_vehicle.gravity_mps2,
                                 sc.simulation.initial_state};
    sc.sensor_profile = context.sensors.profile;
    sc.estimator = ReadEstimator(r.Child("estimator"), context);
    sc.simulation.sensing.sensors = context.sensors.settings;
    sc.simulation.sensing.make_estimator = MakeEstimatorFactory(sc.estimator);
  }
  sc.excitation = ReadExcitation(&r, period, sc.simulation.duration_s, sc.simulation.sensing.Active());
  r.Finish();
  sc.input_files = {path};
  if (!vehicle_file.empty()) sc.input_files.push_back(vehicle_file);
  if (!controller_file.empty()) sc.input_files.push_back(controller_file);
  if (!design_vehicle_file.empty()) sc.input_files.push_back(design_vehicle_file);
  if (const auto* path_file = std::get_if<PathFileSettings>(&sc.trajectory.settings))
    sc.input_files.push_back(path_file->file);  // the `file` trajectory's CSV: an input, like the YAML files

  if (const auto error = ValidateSimulationSettings(sc.simulation, period))
    throw ConfigError(RenameFields(*error, kSimulationFieldsInTheFile));
  return sc;
}

}  // namespace

Scenario LoadScenario(const std::string& path, const ScenarioLoadOptions& options) {
  // A bare file name's folder is the working folder: ".", not "" (which std::filesystem cannot make absolute).
  const fs::path folder = fs::path(path).parent_path();
  SettingOrigins origins;
  YAML::Node root = LoadYamlFile(path, &origins);
  return LoadLocatedScenario(std::move(root), path, folder.empty() ? fs::path(".") : folder, options,
                             std::move(origins));
}

Scenario LoadScenarioFromText(const std::string& text, const std::string& base_dir, const std::string& source_name,
                              const ScenarioLoadOptions& options) {
  // The files' strict loader (one document, keys once, UTF-8), which also records the places of the values.
  SettingOrigins origins;
  YAML::Node root = LoadYamlString(text, source_name, &origins);
  return LoadLocatedScenario(std::move(root), source_name, base_dir.empty() ? fs::path(".") : fs::path(base_dir),
                             options, std::move(origins));
}

std::string LocateSettings(const Scenario& scenario, const std::string& message) {
  return scenario.origins ? scenario.origins->Locate(message) : message;
}

std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryConfig& c) {
  std::unique_ptr<Trajectory> trajectory = TrajectoryKinds().Make(c.settings);
  if (c.yaw.mode == YawMode::kTrajectory) return trajectory;
  return std::make_unique<YawedTrajectory>(std::move(trajectory), c.yaw);
}

std::unique_ptr<TrackingController> MakeController(const HelicopterParameters& vehicle, const ControllerConfig& c) {
  return ControllerKinds().Make(c.settings, vehicle);
}

}  // namespace helitrack::io
