#pragma once
// A waypoint route: the minimum-snap piecewise septic polynomial through the waypoints (SepticSpline, rest ends),
// continuous to snap, starting and ending at rest; before the start and after the end it holds the end waypoint.
#include <optional>
#include <string>
#include <vector>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/trajectories/septic_spline.hpp"

namespace helitrack {

struct WaypointSettings {
  /// At least 2; consecutive ones distinct when times are allocated. Default: an L of two 4 m legs [m].
  std::vector<Vec3> waypoints_ned_m = {Vec3(0.0, 0.0, -1.0), Vec3(4.0, 0.0, -1.0), Vec3(4.0, 4.0, -1.0)};
  std::vector<double> segment_times_s;   ///< one per segment; empty: allocated from the speeds below [s]
  double cruise_speed_mps = 2.0;         ///< allocation: trapezoidal speed profile per segment [m/s]
  double acceleration_mps2 = 1.0;        ///< allocation: its acceleration [m/s^2]
  double start_time_s = 0.0;             ///< time of the first waypoint [s]
  double yaw_rad = 0.0;                  ///< fixed psi_d (other yaw modes: YawedTrajectory)
};

std::optional<std::string> ValidateWaypointSettings(const WaypointSettings& settings);

/// Segment times of a trapezoidal rest-to-rest speed profile per segment: d/v + v/a when the cruise speed is reached
/// (d >= v^2/a), 2 sqrt(d/a) otherwise. A heuristic: the septic rest-to-rest segment peaks at 1.88 times the
/// trapezoid's acceleration (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7 has max s'' = 7.51), so the feasibility check, not the
/// allocation, is what guarantees the vehicle's limits.
std::vector<double> AllocateSegmentTimes(const std::vector<Vec3>& waypoints_ned_m, double cruise_speed_mps,
                                         double acceleration_mps2);

class WaypointTrajectory final : public Trajectory {
 public:
  /// Solves the minimum-snap problem once. Throws std::invalid_argument naming the bad setting.
  explicit WaypointTrajectory(const WaypointSettings& settings);
  ReferenceSample Sample(double time_s) const noexcept override;

  const SepticSpline& spline() const { return spline_; }
  double end_time_s() const { return spline_.end_time_s(); }

 private:
  static SepticSpline Build(const WaypointSettings& settings);
  WaypointSettings settings_;
  SepticSpline spline_;
};

}  // namespace helitrack
