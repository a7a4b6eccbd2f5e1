#include "helitrack/io/vehicle_io.hpp"

namespace helitrack::io {

HelicopterParameters ReadVehicle(ConfigReader& r) {
  HelicopterParameters p;
  r.Read("mass_kg", &p.mass_kg);
  r.Read("gravity_mps2", &p.gravity_mps2);
  r.Read("inertia_diag_kgm2", &p.inertia_diag_kgm2);
  r.Read("main_rotor_hub_m", &p.main_rotor_hub_m);
  r.Read("tail_rotor_hub_m", &p.tail_rotor_hub_m);
  r.Read("hub_stiffness_nm_per_rad", &p.hub_stiffness_nm_per_rad);
  r.Read("rotor_torque_coeff_m_per_sqrt_n", &p.rotor_torque_coeff_m_per_sqrt_n);
  r.Read("rotor_torque_offset_nm", &p.rotor_torque_offset_nm);
  ConfigReader limits = r.Child("limits");
  limits.Read("thrust_main_max_n", &p.thrust_main_max_n);
  limits.Read("tilt_max_rad", &p.tilt_max_rad);
  limits.Read("thrust_tail_max_n", &p.thrust_tail_max_n);
  limits.Finish();
  r.Finish();
  if (const auto error = ValidateParameters(p)) r.Fail(*error);
  return p;
}

HelicopterParameters LoadVehicleFile(const std::string& path, nlohmann::json* resolved) {
  SettingOrigins origins;
  ConfigReader reader(LoadYamlFile(path, &origins), "", resolved);
  try {
    return ReadVehicle(reader);
  } catch (const ConfigError& e) {
    throw ConfigError("vehicle '" + path + "': " + origins.Locate(e.what()));
  }
}

}  // namespace helitrack::io
