#pragma once
// Inspection orbit: a horizontal circle about a centre with the nose on the centre,
// P_d = c + r (cos theta, sin theta, 0), theta = w t + phase, psi_d = theta + pi (unwrapped: grows by 2 pi a lap).
#include <optional>
#include <string>

#include "helitrack/control/reference.hpp"

namespace helitrack {

struct OrbitSettings {
  Vec3 center_ned_m = Vec3(0.0, 0.0, -2.0);  ///< the target; its z is the altitude of the orbit (NED) [m]
  double radius_m = 3.0;                     ///< [m]
  double angular_rate_radps = 0.2;           ///< w; positive clockwise seen from above (NED: north to east) [rad/s]
  double phase_rad = 0.0;                    ///< theta at t = 0 [rad]
};

std::optional<std::string> ValidateOrbitSettings(const OrbitSettings& settings);

class OrbitTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument if the settings are invalid.
  explicit OrbitTrajectory(const OrbitSettings& settings);
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  OrbitSettings settings_;
};

}  // namespace helitrack
