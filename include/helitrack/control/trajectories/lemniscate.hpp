#pragma once
// Figure eight: the lemniscate of Gerono, x = A sin(theta), y = (A/2) sin(2 theta), theta = 2 pi t / period + phase,
// rotated by `heading_rad` about the centre, at a constant altitude. One eight per period (w = 2 pi / period): the
// centre is crossed at speed A w sqrt(2), and |acceleration| <= A w^2 sqrt(5) (x'' = -A w^2 sin, y'' = -2 A w^2 sin 2).
#include <optional>
#include <string>

#include "helitrack/control/reference.hpp"

namespace helitrack {

struct LemniscateSettings {
  double size_m = 3.0;        ///< A: half the length of the eight along its axis [m]
  double period_s = 20.0;     ///< one full eight [s]
  Vec3 center_ned_m = Vec3(0.0, 0.0, -2.0);  ///< crossing point; its z is the altitude (NED, negative up) [m]
  double heading_rad = 0.0;   ///< direction of the eight's long axis from north [rad]
  double phase_rad = 0.0;     ///< theta at t = 0 [rad]
  double yaw_rad = 0.0;       ///< fixed psi_d (other yaw modes: YawedTrajectory)
};

std::optional<std::string> ValidateLemniscateSettings(const LemniscateSettings& settings);

class LemniscateTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument if the settings are invalid.
  explicit LemniscateTrajectory(const LemniscateSettings& settings);
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  LemniscateSettings settings_;
};

}  // namespace helitrack
