#pragma once
// What the plant simulates beyond the paper's rigid body: the force model (eq 9 or 10) and the optional actuator and
// drag dynamics with their vehicle numbers (docs/plant-fidelity.md).
#include <optional>
#include <span>
#include <string>

#include "helitrack/math/types.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {

/// Force model of the translational dynamics.
enum class ForceModel {
  kPaper,  ///< eq (10): thrust along body -z only (tail-rotor and flapping side forces neglected / matched)
  kFull,   ///< eq (9) with the exact trigonometry of eq (7): every rotor force component
};

/// Vehicle numbers of the higher-fidelity plant (beyond the paper; docs/plant-fidelity.md), the YAML section
/// `plant.dynamics`. Defaults: Gavrilets' MIT X-Cell 60 (docs/conventions.md, "Higher-fidelity plant data") except
/// where a field says otherwise. Validate with ValidateDynamicsParameters.
struct PlantDynamicsParameters {
  /// tau_e: effective rotor flapping time constant, first-order lag of the tip-path plane (Gavrilets) [s].
  double flapping_time_constant_s = 0.1;
  /// omega_n of the second-order servo y'' = omega_n^2 (c - y) - 2 zeta omega_n y' (Gavrilets) [rad/s].
  double servo_natural_frequency_radps = 36.0;
  double servo_damping_ratio = 0.5;  ///< zeta of the servo (Gavrilets) [-]
  // Servo slew-rate limits, per channel. Assumed (not in Gavrilets): each channel crosses its whole position range
  // (the HelicopterParameters limits) in about 0.2 s, a hobby servo of ~0.1 s per 60 deg over a +-60 deg throw.
  double servo_rate_limit_thrust_main_nps = 1000.0;  ///< |dT_M/dt| max; 201.1 N / 0.2 s [N/s]
  double servo_rate_limit_thrust_tail_nps = 270.0;   ///< |dT_T/dt| max; 2 * 27 N / 0.2 s [N/s]
  double servo_rate_limit_tilt_radps = 1.7;          ///< |da/dt|, |db/dt| max; 2 * 0.17 rad / 0.2 s [rad/s]
  /// Fuselage drag areas (S_x, S_y, S_z) along the body axes (Gavrilets) [m^2].
  Vec3 drag_area_m2 = Vec3(0.1, 0.22, 0.15);
  /// rho: air density; ISA sea level (an assumption: no density is taken from Gavrilets) [kg/m^3].
  double air_density_kgpm3 = 1.225;
};

/// Optional plant dynamics beyond the rigid body. Every option off (the default) reproduces the paper's plant
/// bit for bit. Channel chain when on: command -> servo (position/rate limited) -> rotor flapping (a, b) -> physics.
struct PlantOptions {
  ForceModel force_model = ForceModel::kPaper;
  /// Realised tilts (a, b) = PlantState::flap_rad follow their command with the first-order lag tau_e.
  bool rotor_flapping = false;
  /// Adds Gavrilets' body-rate terms to the flapping: a' = -q + (a_c - a)/tau_e, b' = -p + (b_c - b)/tau_e (the
  /// tip-path plane lags the fuselage's rotation: rotor pitch/roll damping). Only with rotor_flapping.
  bool flapping_rate_coupling = false;
  /// Each commanded channel (T_M, T_T, a, b) passes through a second-order servo with rate and position limits.
  /// The servos move blade pitch, abstracted here as the commanded thrust/tilt channels.
  bool servo_dynamics = false;
  /// Fuselage drag -1/2 rho S_i v_rel_i |v_rel| in body axes, v_rel = V - Disturbance::wind_air_ned_mps.
  bool fuselage_drag = false;
  PlantDynamicsParameters dynamics{};
};

/// The scalar fields of PlantDynamicsParameters with their sign rules, named as the file writes them under
/// `plant.dynamics.` (all but drag_area_m2, a vector): the scenario reader reads and ValidateDynamicsParameters
/// checks the same list.
std::span<const ScalarField<PlantDynamicsParameters>> DynamicsScalarFields();

/// Returns a one-line message naming the first non-physical field relative to the struct (e.g.
/// "servo_damping_ratio ..."; the caller adds "plant.dynamics."), or nothing when every field is valid. Fields are
/// validated whether or not their option is on.
std::optional<std::string> ValidateDynamicsParameters(const PlantDynamicsParameters& dynamics);

}  // namespace helitrack
