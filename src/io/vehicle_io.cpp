#include "helitrack/io/vehicle_io.hpp"

#include <fmt/format.h>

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

std::string VehicleYaml(const HelicopterParameters& p, const std::string& header) {
  std::string text;
  std::string line;
  for (const char c : header + "\n") {
    if (c != '\n') {
      line += c;
      continue;
    }
    text += line.empty() ? "#\n" : "# " + line + "\n";
    line.clear();
  }
  const auto number = [](double v) { return fmt::format("{:.17g}", v); };
  const auto vector = [&](const Vec3& v) { return "[" + number(v.x()) + ", " + number(v.y()) + ", " + number(v.z()) + "]"; };
  text += "mass_kg: " + number(p.mass_kg) + "\n";
  text += "gravity_mps2: " + number(p.gravity_mps2) + "\n";
  text += "inertia_diag_kgm2: " + vector(p.inertia_diag_kgm2) + "\n";
  text += "main_rotor_hub_m: " + vector(p.main_rotor_hub_m) + "\n";
  text += "tail_rotor_hub_m: " + vector(p.tail_rotor_hub_m) + "\n";
  text += "hub_stiffness_nm_per_rad: " + number(p.hub_stiffness_nm_per_rad) + "\n";
  text += "rotor_torque_coeff_m_per_sqrt_n: " + number(p.rotor_torque_coeff_m_per_sqrt_n) + "\n";
  text += "rotor_torque_offset_nm: " + number(p.rotor_torque_offset_nm) + "\n";
  text += "limits:\n";
  text += "  thrust_main_max_n: " + number(p.thrust_main_max_n) + "\n";
  text += "  tilt_max_rad: " + number(p.tilt_max_rad) + "\n";
  text += "  thrust_tail_max_n: " + number(p.thrust_tail_max_n) + "\n";
  return text;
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
