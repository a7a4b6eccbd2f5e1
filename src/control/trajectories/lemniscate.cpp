#include "helitrack/control/trajectories/lemniscate.hpp"

#include <cmath>
#include <stdexcept>

namespace helitrack {

std::optional<std::string> ValidateLemniscateSettings(const LemniscateSettings& s) {
  if (!(s.size_m > 0.0) || !std::isfinite(s.size_m)) return "size_m must be positive";
  if (!(s.period_s > 0.0) || !std::isfinite(s.period_s)) return "period_s must be positive";
  if (!s.center_ned_m.allFinite()) return "center_ned_m must be finite";
  if (!std::isfinite(s.heading_rad) || !std::isfinite(s.phase_rad) || !std::isfinite(s.yaw_rad))
    return "heading_rad, phase_rad and yaw_rad must be finite";
  return std::nullopt;
}

LemniscateTrajectory::LemniscateTrajectory(const LemniscateSettings& settings) : settings_(settings) {
  if (const auto error = ValidateLemniscateSettings(settings_)) throw std::invalid_argument(*error);
}

ReferenceSample LemniscateTrajectory::Sample(double t) const noexcept {
  const LemniscateSettings& s = settings_;
  const double a = s.size_m, w = 2.0 * kPi / s.period_s;
  const double theta = w * t + s.phase_rad;
  const double c1 = std::cos(theta), s1 = std::sin(theta), c2 = std::cos(2.0 * theta), s2 = std::sin(2.0 * theta);
  // Local frame (u along the axis, v across): u = A sin(theta), v = (A/2) sin(2 theta), and their derivatives.
  const Vec2 p(a * s1, 0.5 * a * s2);
  const Vec2 v(a * w * c1, a * w * c2);
  const Vec2 acc(-a * w * w * s1, -2.0 * a * w * w * s2);
  const Vec2 jerk(-a * w * w * w * c1, -4.0 * a * w * w * w * c2);
  const double ch = std::cos(s.heading_rad), sh = std::sin(s.heading_rad);
  const auto rotate = [ch, sh](const Vec2& q) { return Vec3(ch * q.x() - sh * q.y(), sh * q.x() + ch * q.y(), 0.0); };
  ReferenceSample ref;
  ref.position_ned_m = s.center_ned_m + rotate(p);
  ref.velocity_ned_mps = rotate(v);
  ref.acceleration_ned_mps2 = rotate(acc);
  ref.jerk_ned_mps3 = rotate(jerk);
  ref.yaw_rad = s.yaw_rad;
  return ref;
}

}  // namespace helitrack
