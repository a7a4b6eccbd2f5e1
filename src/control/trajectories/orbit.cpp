#include "helitrack/control/trajectories/orbit.hpp"

#include <cmath>
#include <stdexcept>

namespace helitrack {

std::optional<std::string> ValidateOrbitSettings(const OrbitSettings& s) {
  if (!s.center_ned_m.allFinite()) return "center_ned_m must be finite";
  if (!(s.radius_m > 0.0) || !std::isfinite(s.radius_m)) return "radius_m must be positive";
  if (!std::isfinite(s.angular_rate_radps) || !std::isfinite(s.phase_rad))
    return "angular_rate_radps and phase_rad must be finite";
  return std::nullopt;
}

OrbitTrajectory::OrbitTrajectory(const OrbitSettings& settings) : settings_(settings) {
  if (const auto error = ValidateOrbitSettings(settings_)) throw std::invalid_argument(*error);
}

ReferenceSample OrbitTrajectory::Sample(double t) const noexcept {
  const OrbitSettings& s = settings_;
  const double r = s.radius_m, w = s.angular_rate_radps;
  const double theta = w * t + s.phase_rad;
  const double c = std::cos(theta), sn = std::sin(theta);
  ReferenceSample ref;
  ref.position_ned_m = s.center_ned_m + Vec3(r * c, r * sn, 0.0);
  ref.velocity_ned_mps = Vec3(-r * w * sn, r * w * c, 0.0);
  ref.acceleration_ned_mps2 = Vec3(-r * w * w * c, -r * w * w * sn, 0.0);
  ref.jerk_ned_mps3 = Vec3(r * w * w * w * sn, -r * w * w * w * c, 0.0);
  // The centre seen from the vehicle is at -r (cos theta, sin theta): heading theta + pi, kept unwrapped.
  ref.yaw_rad = theta + kPi;
  ref.yaw_rate_radps = w;
  return ref;
}

}  // namespace helitrack
