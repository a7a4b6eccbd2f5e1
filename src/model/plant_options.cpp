#include "helitrack/model/plant_options.hpp"

#include "helitrack/math/validation.hpp"

namespace helitrack {

std::span<const ScalarField<PlantDynamicsParameters>> DynamicsScalarFields() {
  using S = PlantDynamicsParameters;
  static const ScalarField<S> fields[] = {
      {"flapping_time_constant_s", &S::flapping_time_constant_s, true},
      {"servo_natural_frequency_radps", &S::servo_natural_frequency_radps, true},
      {"servo_damping_ratio", &S::servo_damping_ratio, true},
      {"servo_rate_limit_thrust_main_nps", &S::servo_rate_limit_thrust_main_nps, true},
      {"servo_rate_limit_thrust_tail_nps", &S::servo_rate_limit_thrust_tail_nps, true},
      {"servo_rate_limit_tilt_radps", &S::servo_rate_limit_tilt_radps, true},
      {"air_density_kgpm3", &S::air_density_kgpm3, true},
  };
  return fields;
}

std::optional<std::string> ValidateDynamicsParameters(const PlantDynamicsParameters& f) {
  // Field names relative to the struct, as the scenario file writes them under plant.dynamics.
  if (auto error = CheckScalarFields(f, DynamicsScalarFields())) return error;
  for (int i = 0; i < 3; ++i)
    if (auto error = CheckScalar(ElementName("drag_area_m2", i), f.drag_area_m2[i], false)) return error;
  return std::nullopt;
}

}  // namespace helitrack
