#pragma once
// Pirouette: a straight translation at constant velocity while yawing at a constant rate,
// P_d = start + v t, psi_d = yaw0 + r t (unwrapped: passes +-pi every half turn).
#include <optional>
#include <string>

#include "helitrack/control/reference.hpp"

namespace helitrack {

struct PirouetteSettings {
  Vec3 start_ned_m = Vec3(0.0, 0.0, -2.0);      ///< [m]
  Vec3 velocity_ned_mps = Vec3(0.5, 0.0, 0.0);  ///< [m/s]
  double initial_yaw_rad = 0.0;                 ///< [rad]
  double yaw_rate_radps = 1.0;                  ///< positive clockwise seen from above [rad/s]
};

std::optional<std::string> ValidatePirouetteSettings(const PirouetteSettings& settings);

class PirouetteTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument if the settings are invalid.
  explicit PirouetteTrajectory(const PirouetteSettings& settings);
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  PirouetteSettings settings_;
};

}  // namespace helitrack
