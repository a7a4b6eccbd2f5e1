#include "helitrack/io/scenario_io.hpp"

#include <filesystem>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/vehicle_io.hpp"
#include "trajectory_kinds.hpp"

namespace helitrack::io {
namespace {

namespace fs = std::filesystem;

const std::vector<std::pair<std::string, WindEntry>> kWindEntries = {{"kinematic", WindEntry::kKinematic},
                                                                      {"drag", WindEntry::kDrag}};

// A section that names a file: the file is the base, the section's other keys overlay it.
YAML::Node ResolveFileSection(const YAML::Node& section, const fs::path& base_dir, const std::string& name,
                              std::string* file_used) {
  if (!section || !section.IsMap() || !section["file"]) return section;
  if (!section["file"].IsScalar()) throw ConfigError(name + ".file: expected a file path");
  const fs::path file = base_dir / section["file"].Scalar();
  *file_used = file.lexically_normal().string();
  YAML::Node base;
  try {
    base = LoadYamlFile(*file_used);
  } catch (const ConfigError& e) {
    throw ConfigError(name + ".file: " + e.what());
  }
  if (!base.IsMap()) throw ConfigError(name + ".file '" + *file_used + "': expected a map of settings");
  YAML::Node overlay = YAML::Clone(section);
  overlay.remove("file");
  MergeInto(base, overlay);
  return base;
}

void ReadState(ConfigReader r, PlantState* s) {
  r.Read("position_ned_m", &s->position_ned_m);
  r.Read("velocity_ned_mps", &s->velocity_ned_mps);
  r.Read("euler_rad", &s->euler_rad);
  r.Read("omega_body_radps", &s->omega_body_radps);
  r.Finish();
}

template <int N>
void ReadSubsystem(ConfigReader r, SubsystemMpcSettings<N>* s) {
  r.Read("cost_horizon", &s->cost_horizon);
  r.Read("control_horizon", &s->control_horizon);
  Eigen::Matrix<double, N, 1> weight = s->state_weight;
  if constexpr (N == 2) r.Read("state_weight", &weight);
  if constexpr (N == 4) r.Read("state_weight", &weight);
  s->state_weight = weight;
  r.Read("input_weight", &s->input_weight);
  if (s->cost_horizon < 1) throw ConfigError(r.Path("cost_horizon") + " must be at least 1");
  if (s->control_horizon < 1 || s->control_horizon > s->cost_horizon)
    throw ConfigError(r.Path("control_horizon") + " must be between 1 and cost_horizon (" +
                      std::to_string(s->cost_horizon) + ")");
  if ((s->state_weight.array() < 0.0).any()) throw ConfigError(r.Path("state_weight") + " must be non-negative");
  if (!(s->input_weight > 0.0)) throw ConfigError(r.Path("input_weight") + " must be positive");
  r.Finish();
}

void ReadOuter(ConfigReader r, OuterLoopMpcSettings* o) {
  r.Read("sample_time_s", &o->sample_time_s);
  ReadSubsystem(r.Child("height"), &o->height);
  ReadSubsystem(r.Child("horizontal"), &o->horizontal);
  r.ReadEnum("beyond_control_horizon", &o->beyond_control_horizon,
             {{"hold_last_move", BeyondControlHorizon::kHoldLastMove},
              {"zero_deviation", BeyondControlHorizon::kZeroDeviation}});
  r.ReadEnum("terminal_weight", &o->terminal_weight,
             {{"none", TerminalWeight::kNone}, {"lqr", TerminalWeight::kLqr}});
  r.ReadEnum("input_gain_source", &o->input_gain_source,
             {{"current_measurement", InputGainSource::kCurrentMeasurement},
              {"reference", InputGainSource::kReference}});
  r.ReadEnum("solver", &o->solver,
             {{"scaled_gain", OuterLoopSolver::kScaledGain}, {"textbook", OuterLoopSolver::kTextbook}});
  r.Read("tilt_max_rad", &o->tilt_max_rad);
  r.Read("thrust_min_n", &o->thrust_min_n);
  r.Read("thrust_max_n", &o->thrust_max_n);
  r.Read("constrained", &o->constrained);  // issue #7, docs/constrained-mpc.md
  r.Read("qp_max_iterations", &o->qp_max_iterations);
  r.Read("qp_warm_start", &o->qp_warm_start);
  r.ReadEnum("tilt_constraint", &o->tilt_constraint, {{"disk", TiltConstraint::kDisk}, {"box", TiltConstraint::kBox}});
  r.Read("qp_max_disk_passes", &o->qp_max_disk_passes);
  if (!(o->tilt_max_rad > 0.0 && o->tilt_max_rad < 0.5 * kPi))
    throw ConfigError(r.Path("tilt_max_rad") + " must be in (0, pi/2)");
  if (!(o->thrust_min_n >= 0.0 && o->thrust_max_n > o->thrust_min_n))
    throw ConfigError(r.Path("thrust_max_n") + " must exceed thrust_min_n >= 0");
  r.Finish();
}

void ReadInner(ConfigReader r, MpcBacksteppingSettings* s) {
  BacksteppingSettings& b = s->inner;
  r.Read("sample_time_s", &s->inner_sample_time_s);
  r.Read("k_eta", &b.k_eta);
  r.Read("alpha", &b.alpha);
  r.Read("feedforward_euler_rate", &b.feedforward_euler_rate);
  r.Read("k_z", &b.k_z);
  r.Read("tilt_max_rad", &b.tilt_max_rad);
  r.Read("thrust_tail_max_n", &b.thrust_tail_max_n);
  if (!((b.k_eta.array() > 0.0).all())) throw ConfigError(r.Path("k_eta") + " must be positive");
  if (!(b.alpha > 0.0)) throw ConfigError(r.Path("alpha") + " must be positive");
  if ((b.k_z.array() < 0.0).any()) throw ConfigError(r.Path("k_z") + " must be non-negative");
  if (!(b.tilt_max_rad > 0.0)) throw ConfigError(r.Path("tilt_max_rad") + " must be positive");
  if (!(b.thrust_tail_max_n > 0.0)) throw ConfigError(r.Path("thrust_tail_max_n") + " must be positive");
  if (const auto error = ValidateBacksteppingSettings(b)) throw ConfigError(r.Path(*error));
  r.Finish();
}

void ReadCascadedPid(ConfigReader& r, const HelicopterParameters& vehicle, CascadedPidSettings* s) {
  s->thrust_max_n = vehicle.thrust_main_max_n;
  s->tilt_input_max_rad = vehicle.tilt_max_rad;
  s->thrust_tail_max_n = vehicle.thrust_tail_max_n;
  r.Read("sample_time_s", &s->sample_time_s);
  r.Read("position_p", &s->position_p);
  r.Read("velocity_p", &s->velocity_p);
  r.Read("velocity_i", &s->velocity_i);
  r.Read("velocity_d", &s->velocity_d);
  r.Read("velocity_integral_limit_mps2", &s->velocity_integral_limit_mps2);
  r.Read("max_speed_mps", &s->max_speed_mps);
  r.Read("tilt_max_rad", &s->tilt_max_rad);
  r.Read("thrust_min_n", &s->thrust_min_n);
  r.Read("thrust_max_n", &s->thrust_max_n);
  r.Read("attitude_p", &s->attitude_p);
  r.Read("rate_max_radps", &s->rate_max_radps);
  r.Read("rate_p", &s->rate_p);
  r.Read("rate_i", &s->rate_i);
  r.Read("rate_d", &s->rate_d);
  r.Read("rate_ff", &s->rate_ff);
  r.Read("tilt_input_max_rad", &s->tilt_input_max_rad);
  r.Read("thrust_tail_max_n", &s->thrust_tail_max_n);
  if (const auto error = ValidateCascadedPidSettings(*s)) throw ConfigError(*error);
  if (s->thrust_max_n > vehicle.thrust_main_max_n + 1e-9)
    throw ConfigError(r.Path("thrust_max_n") + " exceeds the vehicle's limits.thrust_main_max_n");
  r.Finish();
}

void ReadController(ConfigReader r, const HelicopterParameters& vehicle, ControllerConfig* c) {
  r.ReadEnum<std::string>("type", &c->type,
                          {{"mpc_backstepping", "mpc_backstepping"}, {"cascaded_pid", "cascaded_pid"}});
  if (c->type == "cascaded_pid") {
    ReadCascadedPid(r, vehicle, &c->cascaded_pid);
    return;
  }
  MpcBacksteppingSettings& s = c->mpc_backstepping;
  // Vehicle limits are the defaults of the controller's limits.
  s.outer.thrust_max_n = vehicle.thrust_main_max_n;
  s.inner.tilt_max_rad = vehicle.tilt_max_rad;
  s.inner.thrust_tail_max_n = vehicle.thrust_tail_max_n;
  ReadOuter(r.Child("outer"), &s.outer);
  ReadInner(r.Child("inner"), &s);
  r.Read("offset_free", &s.offset_free);
  {
    ConfigReader dr = r.Child("disturbance_observer");
    dr.Read("bandwidth_radps", &s.disturbance_observer.bandwidth_radps);
    dr.Read("limit_mps2", &s.disturbance_observer.limit_mps2);
    dr.Finish();
  }
  if (const auto error = ValidateOuterLoopMpcSettings(s.outer)) throw ConfigError(r.Path("outer.") + *error);
  if (const auto error = ValidateMpcBacksteppingSettings(s)) throw ConfigError(*error);
  if (s.outer.thrust_max_n > vehicle.thrust_main_max_n + 1e-9)
    throw ConfigError(r.Path("outer.thrust_max_n") + " exceeds the vehicle's limits.thrust_main_max_n");
  r.Finish();
}

}  // namespace

Scenario LoadScenario(const std::string& path, const ScenarioLoadOptions& options) {
  YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap()) throw ConfigError("scenario '" + path + "': expected a map of settings");
  const fs::path base_dir = fs::path(path).parent_path();
  if (!options.controller_file.empty()) {
    YAML::Node section(YAML::NodeType::Map);
    section["file"] = fs::relative(fs::absolute(options.controller_file), fs::absolute(base_dir)).string();
    root["controller"] = section;
  }
  for (const std::string& assignment : options.overrides) {
    const auto [key, value] = SplitOverride(assignment);
    ApplyOverride(root, key, value);
  }

  Scenario sc;
  sc.source_path = path;
  sc.name = fs::path(path).stem().string();
  ConfigReader r(root, "", &sc.resolved);
  r.Read("name", &sc.name);
  r.Read("duration_s", &sc.simulation.duration_s);

  std::string vehicle_file, controller_file;
  const YAML::Node vehicle_node = ResolveFileSection(root["vehicle"], base_dir, "vehicle", &vehicle_file);
  r.Consume("vehicle");
  {
    ConfigReader vr(vehicle_node ? vehicle_node : YAML::Node(YAML::NodeType::Map), "vehicle",
                    &sc.resolved["vehicle"]);
    sc.vehicle = ReadVehicle(vr);
    if (!vehicle_file.empty()) sc.resolved["vehicle"]["file"] = vehicle_file;
  }

  {
    ConfigReader pr = r.Child("plant");
    std::string fidelity = "paper";
    pr.ReadEnum<std::string>("fidelity", &fidelity, {{"paper", "paper"}, {"full", "full"}});
    sc.simulation.plant.force_model = fidelity == "full" ? ForceModel::kFull : ForceModel::kPaper;
    pr.Read("step_s", &sc.simulation.plant_step_s);
    PlantOptions& options = sc.simulation.plant;
    pr.Read("rotor_flapping", &options.rotor_flapping);
    pr.Read("flapping_rate_coupling", &options.flapping_rate_coupling);
    pr.Read("servo_dynamics", &options.servo_dynamics);
    pr.Read("fuselage_drag", &options.fuselage_drag);
    ConfigReader dr = pr.Child("dynamics");
    PlantFidelityParameters& f = options.fidelity;
    dr.Read("flapping_time_constant_s", &f.flapping_time_constant_s);
    dr.Read("servo_natural_frequency_radps", &f.servo_natural_frequency_radps);
    dr.Read("servo_damping_ratio", &f.servo_damping_ratio);
    dr.Read("servo_rate_limit_thrust_main_nps", &f.servo_rate_limit_thrust_main_nps);
    dr.Read("servo_rate_limit_thrust_tail_nps", &f.servo_rate_limit_thrust_tail_nps);
    dr.Read("servo_rate_limit_tilt_radps", &f.servo_rate_limit_tilt_radps);
    dr.Read("drag_area_m2", &f.drag_area_m2);
    dr.Read("air_density_kgpm3", &f.air_density_kgpm3);
    dr.Finish();
    pr.Finish();
  }
  ReadState(r.Child("initial_state"), &sc.simulation.initial_state);
  ReadTrajectory(r.Child("trajectory"), base_dir, sc.simulation.duration_s, &sc.trajectory);
  {
    ConfigReader wr = r.Child("wind");
    ConfigReader gr = wr.Child("gust");
    gr.Read("enabled", &sc.simulation.gust.enabled);
    gr.Read("velocity_ned_mps", &sc.simulation.gust.velocity_ned_mps);
    gr.Read("onset_s", &sc.simulation.gust.onset_s);
    gr.ReadEnum("entry", &sc.simulation.gust.entry, kWindEntries);
    gr.Finish();
    ConfigReader tr = wr.Child("turbulence");
    TurbulenceSettings& turbulence = sc.simulation.turbulence;
    std::string severity = "none";
    tr.ReadEnum<std::string>("severity", &severity,
                             {{"none", "none"}, {"light", "light"}, {"moderate", "moderate"}, {"severe", "severe"}});
    turbulence.enabled = severity != "none";
    turbulence.dryden.severity = severity == "severe"     ? TurbulenceSeverity::kSevere
                                 : severity == "moderate" ? TurbulenceSeverity::kModerate
                                                          : TurbulenceSeverity::kLight;
    tr.ReadEnum("entry", &turbulence.entry, kWindEntries);
    int seed = static_cast<int>(turbulence.dryden.seed);
    tr.Read("seed", &seed);
    if (seed < 0) throw ConfigError(tr.Path("seed") + " must be non-negative");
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
      ResolveFileSection(root["controller"], base_dir, "controller", &controller_file);
  r.Consume("controller");
  {
    ConfigReader cr(controller_node ? controller_node : YAML::Node(YAML::NodeType::Map), "controller",
                    &sc.resolved["controller"]);
    ReadController(cr, sc.vehicle, &sc.controller);
    if (!controller_file.empty()) sc.resolved["controller"]["file"] = controller_file;
  }
  r.Finish();

  if (const auto error = ValidateSimulationSettings(sc.simulation, sc.controller.SamplePeriod()))
    throw ConfigError(*error);
  return sc;
}

std::unique_ptr<TrackingController> MakeController(const HelicopterParameters& vehicle, const ControllerConfig& c) {
  if (c.type == "cascaded_pid") return std::make_unique<CascadedPid>(vehicle, c.cascaded_pid);
  return std::make_unique<MpcBacksteppingController>(vehicle, c.mpc_backstepping);
}

}  // namespace helitrack::io
