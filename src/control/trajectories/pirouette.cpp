#include "helitrack/control/trajectories/pirouette.hpp"

#include <cmath>
#include <stdexcept>

namespace helitrack {

std::optional<std::string> ValidatePirouetteSettings(const PirouetteSettings& s) {
  if (!s.start_ned_m.allFinite() || !s.velocity_ned_mps.allFinite()) return "start and velocity must be finite";
  if (!std::isfinite(s.initial_yaw_rad) || !std::isfinite(s.yaw_rate_radps))
    return "initial_yaw_rad and yaw_rate_radps must be finite";
  return std::nullopt;
}

PirouetteTrajectory::PirouetteTrajectory(const PirouetteSettings& settings) : settings_(settings) {
  if (const auto error = ValidatePirouetteSettings(settings_)) throw std::invalid_argument(*error);
}

ReferenceSample PirouetteTrajectory::Sample(double t) const noexcept {
  ReferenceSample ref;
  ref.position_ned_m = settings_.start_ned_m + t * settings_.velocity_ned_mps;
  ref.velocity_ned_mps = settings_.velocity_ned_mps;
  ref.yaw_rad = settings_.initial_yaw_rad + settings_.yaw_rate_radps * t;
  ref.yaw_rate_radps = settings_.yaw_rate_radps;
  return ref;
}

}  // namespace helitrack
