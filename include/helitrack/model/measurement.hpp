#pragma once
// The vehicle's state as a navigation solution gives it: what a controller measures and what a state estimator
// outputs. In the model layer, below both control and estimation, so that neither depends on the other.
#include <cmath>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Full state feedback, with the ground velocity Pdot that a GPS/INS gives (with a kinematic wind that is
/// V + V_wind, not the plant's V).
struct Measurement {
  double time_s = 0.0;
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< ground velocity Pdot
  Vec3 euler_rad = Vec3::Zero();
  Vec3 omega_body_radps = Vec3::Zero();

  [[nodiscard]] bool AllFinite() const {
    return std::isfinite(time_s) && position_ned_m.allFinite() && velocity_ned_mps.allFinite() &&
           euler_rad.allFinite() && omega_body_radps.allFinite();
  }
};

}  // namespace helitrack
