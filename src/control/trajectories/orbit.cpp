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
  ReferenceSample ref = HorizontalCircle(s.center_ned_m, s.radius_m, s.angular_rate_radps, s.phase_rad, t);
  // The centre seen from the vehicle is at -r (cos theta, sin theta): heading theta + pi, kept unwrapped.
  ref.yaw_rad = s.angular_rate_radps * t + s.phase_rad + kPi;
  ref.yaw_rate_radps = s.angular_rate_radps;
  return ref;
}

}  // namespace helitrack
