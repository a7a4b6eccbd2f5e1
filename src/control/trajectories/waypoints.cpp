#include "helitrack/control/trajectories/waypoints.hpp"

#include <cmath>
#include <stdexcept>

namespace helitrack {

std::optional<std::string> ValidateWaypointSettings(const WaypointSettings& s) {
  if (s.waypoints_ned_m.size() < 2) return "waypoints_ned_m: at least 2 waypoints are needed";
  for (std::size_t i = 0; i < s.waypoints_ned_m.size(); ++i)
    if (!s.waypoints_ned_m[i].allFinite()) return "waypoints_ned_m[" + std::to_string(i) + "] must be finite";
  if (!std::isfinite(s.start_time_s) || !std::isfinite(s.yaw_rad)) return "start_time_s and yaw_rad must be finite";
  if (!s.segment_times_s.empty()) {
    if (s.segment_times_s.size() + 1 != s.waypoints_ned_m.size())
      return "segment_times_s: expected " + std::to_string(s.waypoints_ned_m.size() - 1) + " times (one per segment)";
    for (std::size_t i = 0; i < s.segment_times_s.size(); ++i)
      if (!(s.segment_times_s[i] > 0.0) || !std::isfinite(s.segment_times_s[i]))
        return "segment_times_s[" + std::to_string(i) + "] must be positive";
    return std::nullopt;
  }
  if (!(s.cruise_speed_mps > 0.0) || !std::isfinite(s.cruise_speed_mps)) return "cruise_speed_mps must be positive";
  if (!(s.acceleration_mps2 > 0.0) || !std::isfinite(s.acceleration_mps2))
    return "acceleration_mps2 must be positive";
  for (std::size_t i = 1; i < s.waypoints_ned_m.size(); ++i)
    if ((s.waypoints_ned_m[i] - s.waypoints_ned_m[i - 1]).norm() < 1e-6)
      return "waypoints_ned_m[" + std::to_string(i) + "] repeats the previous waypoint (give segment_times_s)";
  return std::nullopt;
}

std::vector<double> AllocateSegmentTimes(const std::vector<Vec3>& w, double v, double a) {
  std::vector<double> times;
  for (std::size_t i = 1; i < w.size(); ++i) {
    const double d = (w[i] - w[i - 1]).norm();
    times.push_back(d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a));
  }
  return times;
}

SepticSpline WaypointTrajectory::Build(const WaypointSettings& s) {
  if (const auto error = ValidateWaypointSettings(s)) throw std::invalid_argument(*error);
  const std::vector<double> durations = s.segment_times_s.empty()
                                            ? AllocateSegmentTimes(s.waypoints_ned_m, s.cruise_speed_mps,
                                                                   s.acceleration_mps2)
                                            : s.segment_times_s;
  std::vector<double> times{s.start_time_s};
  for (const double d : durations) times.push_back(times.back() + d);
  std::vector<SplineVector> values;
  for (const Vec3& p : s.waypoints_ned_m) values.push_back(SplineVector(p.x(), p.y(), p.z(), 0.0));
  return SepticSpline(std::move(times), values, SplineEnds::kRest);
}

WaypointTrajectory::WaypointTrajectory(const WaypointSettings& settings)
    : settings_(settings), spline_(Build(settings)) {}

ReferenceSample WaypointTrajectory::Sample(double time_s) const noexcept {
  SplineVector p, v, a, j;
  spline_.Evaluate(time_s, &p, &v, &a, &j);
  ReferenceSample ref;
  ref.position_ned_m = p.head<3>();
  ref.velocity_ned_mps = v.head<3>();
  ref.acceleration_ned_mps2 = a.head<3>();
  ref.jerk_ned_mps3 = j.head<3>();
  ref.yaw_rad = settings_.yaw_rad;
  return ref;
}

}  // namespace helitrack
