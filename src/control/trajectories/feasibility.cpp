#include "helitrack/control/trajectories/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace helitrack {

FeasibilityReport CheckFeasibility(const Trajectory& trajectory, const HelicopterParameters& vehicle,
                                   const FeasibilityLimits& limits, double t0, double t1, double step_s) {
  FeasibilityReport report;
  report.min_thrust_n = std::numeric_limits<double>::infinity();
  const auto steps = static_cast<long>(std::ceil((t1 - t0) / step_s - 1e-9));
  const double g = vehicle.gravity_mps2;
  for (long k = 0; k <= std::max(0L, steps); ++k) {
    const double t = std::min(t0 + static_cast<double>(k) * step_s, t1);
    const ReferenceSample r = trajectory.Sample(t);
    const Vec3 specific = Vec3(0.0, 0.0, g) - r.acceleration_ned_mps2;  // thrust per mass, along -body z
    const double thrust = vehicle.mass_kg * specific.norm();
    const double tilt = std::acos(std::clamp(specific.z() / std::max(specific.norm(), 1e-12), -1.0, 1.0));
    report.peak_acceleration_mps2 = std::max(report.peak_acceleration_mps2, r.acceleration_ned_mps2.norm());
    report.peak_tilt_rad = std::max(report.peak_tilt_rad, tilt);
    report.peak_thrust_n = std::max(report.peak_thrust_n, thrust);
    report.min_thrust_n = std::min(report.min_thrust_n, thrust);
    report.peak_yaw_rate_radps = std::max(report.peak_yaw_rate_radps, std::abs(r.yaw_rate_radps));
    if (!report.feasible) continue;
    const auto fail = [&](const char* limit, double value, double bound) {
      report.feasible = false;
      report.violation_time_s = t;
      report.violated_limit = limit;
      report.violation_value = value;
      report.limit_value = bound;
    };
    if (tilt > limits.tilt_max_rad) {
      fail("tilt_max_rad", tilt, limits.tilt_max_rad);
    } else if (thrust > limits.thrust_max_n) {
      fail("thrust_max_n", thrust, limits.thrust_max_n);
    } else if (thrust < limits.thrust_min_n) {
      fail("thrust_min_n", thrust, limits.thrust_min_n);
    }
  }
  return report;
}

}  // namespace helitrack
