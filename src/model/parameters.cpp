#include "helitrack/model/parameters.hpp"

#include <cmath>
#include <sstream>

namespace helitrack {
namespace {

std::string Message(const std::string& field, const std::string& requirement, double value) {
  std::ostringstream out;
  out << field << " must be " << requirement << ", got " << value;
  return out.str();
}

}  // namespace

std::optional<std::string> ValidateParameters(const HelicopterParameters& p) {
  struct Scalar {
    const char* name;
    double value;
    bool strictly_positive;
  };
  const Scalar scalars[] = {
      {"mass_kg", p.mass_kg, true},
      {"gravity_mps2", p.gravity_mps2, true},
      {"hub_stiffness_nm_per_rad", p.hub_stiffness_nm_per_rad, true},
      {"rotor_torque_coeff_m_per_sqrt_n", p.rotor_torque_coeff_m_per_sqrt_n, false},
      {"rotor_torque_offset_nm", p.rotor_torque_offset_nm, false},
      {"limits.thrust_main_max_n", p.thrust_main_max_n, true},
      {"limits.tilt_max_rad", p.tilt_max_rad, true},
      {"limits.thrust_tail_max_n", p.thrust_tail_max_n, true},
  };
  for (const Scalar& s : scalars) {
    if (!std::isfinite(s.value)) return Message(s.name, "finite", s.value);
    if (s.strictly_positive && !(s.value > 0.0)) return Message(s.name, "positive", s.value);
    if (!s.strictly_positive && s.value < 0.0) return Message(s.name, "non-negative", s.value);
  }
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::string("inertia_diag_kgm2.") + axes[i];
    if (!std::isfinite(p.inertia_diag_kgm2[i])) return Message(name, "finite", p.inertia_diag_kgm2[i]);
    if (!(p.inertia_diag_kgm2[i] > 0.0)) return Message(name, "positive", p.inertia_diag_kgm2[i]);
    if (!std::isfinite(p.main_rotor_hub_m[i]))
      return Message(std::string("main_rotor_hub_m.") + axes[i], "finite", p.main_rotor_hub_m[i]);
    if (!std::isfinite(p.tail_rotor_hub_m[i]))
      return Message(std::string("tail_rotor_hub_m.") + axes[i], "finite", p.tail_rotor_hub_m[i]);
  }
  // Principal moments of a rigid body obey the triangle inequality.
  const Vec3& j = p.inertia_diag_kgm2;
  if (j.x() > j.y() + j.z() || j.y() > j.x() + j.z() || j.z() > j.x() + j.y())
    return Message("inertia_diag_kgm2", "a physical inertia (each moment at most the sum of the other two)",
                   j.maxCoeff());
  // The yaw channel of eq (13) divides by -x_t: the tail rotor must sit off the centre of mass.
  if (p.tail_rotor_hub_m.x() == 0.0) return Message("tail_rotor_hub_m.x", "non-zero (tail rotor arm)", 0.0);
  if (p.thrust_main_max_n <= p.WeightN())
    return Message("limits.thrust_main_max_n", "greater than the weight m g", p.thrust_main_max_n);
  if (p.tilt_max_rad >= 0.5 * kPi) return Message("limits.tilt_max_rad", "below pi/2", p.tilt_max_rad);
  return std::nullopt;
}

}  // namespace helitrack
