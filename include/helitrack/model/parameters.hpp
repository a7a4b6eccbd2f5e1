#pragma once
// Physical parameters of the helicopter (Section II, values of Section V: the MIT X-Cell 60 of Gavrilets et al.).
#include <optional>
#include <string>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Vehicle parameters. Defaults are the paper's Section V values; the limits are not in the paper and come from
/// Gavrilets' X-Cell data (see ../shared/notes/model-notes.md). Immutable once validated.
struct HelicopterParameters {
  double mass_kg = 8.2;                                  ///< m
  double gravity_mps2 = 9.81;                            ///< g
  Vec3 inertia_diag_kgm2 = Vec3(0.18, 0.34, 0.28);       ///< I = diag(Ixx, Iyy, Izz) [kg m^2]
  Vec3 main_rotor_hub_m = Vec3(0.0, 0.0, -0.235);        ///< h_M = (x_m, y_m, z_m), body frame [m]
  Vec3 tail_rotor_hub_m = Vec3(-0.91, 0.0, -0.08);       ///< h_T = (x_t, y_t, z_t), body frame [m]
  double hub_stiffness_nm_per_rad = 52.0;                ///< c_m, eq (12) [N m / rad]
  double rotor_torque_coeff_m_per_sqrt_n = 0.004452;     ///< C^M of Q_M = C^M T_M^1.5 + D^M, eq (12) [m / sqrt(N)]
  double rotor_torque_offset_nm = 0.6304;                ///< D^M, eq (12) [N m]

  // Actuator limits (beyond the paper).
  double thrust_main_max_n = 201.105;  ///< about 2.5 m g (Gavrilets) [N]
  double tilt_max_rad = 0.17;          ///< |a|, |b|: validity limit of the linear rotor-force model (~10 deg) [rad]
  double thrust_tail_max_n = 27.0;     ///< |T_T| cap (Gavrilets) [N]

  /// Weight m g [N].
  [[nodiscard]] double WeightN() const { return mass_kg * gravity_mps2; }
};

/// Returns a one-line message naming the first non-physical field (e.g. "mass_kg must be positive, got -1"; the
/// limits as the vehicle file groups them, "limits.tilt_max_rad"; vector elements "inertia_diag_kgm2[2]"), or
/// nothing when every field is valid.
std::optional<std::string> ValidateParameters(const HelicopterParameters& params);

}  // namespace helitrack
