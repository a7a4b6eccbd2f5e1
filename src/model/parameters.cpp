#include "helitrack/model/parameters.hpp"

#include <cmath>

#include "helitrack/math/validation.hpp"

namespace helitrack {

std::optional<std::string> ValidateParameters(const HelicopterParameters& p) {
  const ScalarRule scalars[] = {
      {"mass_kg", p.mass_kg, true},
      {"gravity_mps2", p.gravity_mps2, true},
      {"hub_stiffness_nm_per_rad", p.hub_stiffness_nm_per_rad, true},
      {"rotor_torque_coeff_m_per_sqrt_n", p.rotor_torque_coeff_m_per_sqrt_n, false},
      {"rotor_torque_offset_nm", p.rotor_torque_offset_nm, false},
      {"limits.thrust_main_max_n", p.thrust_main_max_n, true},
      {"limits.tilt_max_rad", p.tilt_max_rad, true},
      {"limits.thrust_tail_max_n", p.thrust_tail_max_n, true},
  };
  if (auto error = CheckScalars(scalars)) return error;
  for (int i = 0; i < 3; ++i) {
    const std::string name = ElementName("inertia_diag_kgm2", i);
    if (!std::isfinite(p.inertia_diag_kgm2[i])) return FieldError(name, "finite", p.inertia_diag_kgm2[i]);
    if (!(p.inertia_diag_kgm2[i] > 0.0)) return FieldError(name, "positive", p.inertia_diag_kgm2[i]);
    if (!std::isfinite(p.main_rotor_hub_m[i]))
      return FieldError(ElementName("main_rotor_hub_m", i), "finite", p.main_rotor_hub_m[i]);
    if (!std::isfinite(p.tail_rotor_hub_m[i]))
      return FieldError(ElementName("tail_rotor_hub_m", i), "finite", p.tail_rotor_hub_m[i]);
  }
  // Principal moments of a rigid body obey the triangle inequality.
  const Vec3& j = p.inertia_diag_kgm2;
  if (j.x() > j.y() + j.z() || j.y() > j.x() + j.z() || j.z() > j.x() + j.y())
    return FieldError("inertia_diag_kgm2", "a physical inertia (each moment at most the sum of the other two)",
                   j.maxCoeff());
  // The yaw channel of eq (13) divides by -x_t: the tail rotor must sit off the centre of mass.
  if (p.tail_rotor_hub_m.x() == 0.0) return FieldError("tail_rotor_hub_m[0]", "non-zero (tail rotor arm)", 0.0);
  if (p.thrust_main_max_n <= p.WeightN()) {
    return FieldError("limits.thrust_main_max_n",
                      "greater than the weight mass_kg * gravity_mps2 = " + FormatNumber(p.WeightN()) + " N", p.thrust_main_max_n);
  }
  if (p.tilt_max_rad >= 0.5 * kPi) return FieldError("limits.tilt_max_rad", "below pi/2", p.tilt_max_rad);
  return std::nullopt;
}

}  // namespace helitrack
