#pragma once
// External disturbances acting on the plant: winds, an additional force and torque.
#include "helitrack/math/types.hpp"
#include "helitrack/model/plant_state.hpp"

namespace helitrack {

/// External disturbances acting on the plant.
struct Disturbance {
  /// Wind velocity added to the position kinematics, Pdot = V + V_wind (the paper's gust; docs/conventions.md,
  /// erratum 7) [m/s].
  Vec3 wind_kinematic_ned_mps = Vec3::Zero();
  /// Air velocity over ground that acts only through the fuselage drag (PlantOptions::fuselage_drag), not the
  /// kinematics: the airframe's velocity relative to the air is v_rel = V - wind_air. V is already relative to the
  /// kinematic wind, so the kinematic wind itself causes no drag (docs/plant-fidelity.md) [m/s].
  Vec3 wind_air_ned_mps = Vec3::Zero();
  Vec3 force_ned_n = Vec3::Zero();     ///< additional force in NED (e.g. drag, a test side force) [N]
  Vec3 force_body_n = Vec3::Zero();    ///< additional force in body axes, turning with the airframe [N]
  Vec3 torque_body_nm = Vec3::Zero();  ///< additional body torque [N m]
};

/// Ground velocity Pdot = V + V_wind, what a GPS/INS measures [m/s].
inline Vec3 GroundVelocity(const PlantState& state, const Disturbance& disturbance) {
  return state.velocity_ned_mps + disturbance.wind_kinematic_ned_mps;
}

}  // namespace helitrack
