#include "helitrack/control/reference.hpp"

#include <cmath>

namespace helitrack {

ReferenceSample HorizontalCircle(const Vec3& center_ned_m, double radius_m, double angular_rate_radps,
                                 double phase_rad, double t) noexcept {
  const double w = angular_rate_radps, r = radius_m;
  const double angle = w * t + phase_rad;
  const double c = std::cos(angle), sn = std::sin(angle);
  ReferenceSample ref;
  ref.position_ned_m = center_ned_m + Vec3(r * c, r * sn, 0.0);
  ref.velocity_ned_mps = Vec3(-r * w * sn, r * w * c, 0.0);
  ref.acceleration_ned_mps2 = Vec3(-r * w * w * c, -r * w * w * sn, 0.0);
  ref.jerk_ned_mps3 = Vec3(r * w * w * w * sn, -r * w * w * w * c, 0.0);
  return ref;
}

ReferenceSample HelixTrajectory::Sample(double t) const noexcept {
  const HelixSettings& s = settings_;
  // The circle climbing at a constant rate (up is -z).
  ReferenceSample ref = HorizontalCircle(s.center_ned_m, s.radius_m, s.angular_rate_radps, s.phase_rad, t);
  ref.position_ned_m.z() += -s.climb_rate_mps * t;
  ref.velocity_ned_mps.z() = -s.climb_rate_mps;
  ref.yaw_rad = s.yaw_rad;
  ref.yaw_rate_radps = 0.0;
  return ref;
}

ReferenceSample HoverTrajectory::Sample(double /*time_s*/) const noexcept {
  ReferenceSample ref;
  ref.position_ned_m = position_;
  ref.yaw_rad = yaw_;
  return ref;
}

ReferenceSample LineTrajectory::Sample(double t) const noexcept {
  ReferenceSample ref;
  ref.position_ned_m = start_ + t * velocity_;
  ref.velocity_ned_mps = velocity_;
  ref.yaw_rad = yaw_;
  return ref;
}

}  // namespace helitrack
