#include "helitrack/control/trajectories/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "helitrack/model/rotor_forces.hpp"

namespace helitrack {

double ReferenceYawAccelerationLimit(const HelicopterParameters& vehicle, double thrust_tail_max_n) noexcept {
  if (!std::isfinite(thrust_tail_max_n)) return std::numeric_limits<double>::infinity();
  const double arm = std::abs(vehicle.tail_rotor_hub_m.x());
  const double tail_hover = MainRotorReactionTorque(vehicle, vehicle.WeightN()) / arm;
  return 0.5 * arm * std::max(0.0, thrust_tail_max_n - std::abs(tail_hover)) / vehicle.inertia_diag_kgm2.z();
}

FeasibilityReport CheckFeasibility(const Trajectory& trajectory, const HelicopterParameters& vehicle,
                                   const FeasibilityLimits& limits, double t0, double t1, double step_s) {
  FeasibilityReport report;
  report.min_thrust_n = std::numeric_limits<double>::infinity();
  const auto steps = static_cast<long>(std::ceil((t1 - t0) / step_s - 1e-9));
  const double g = vehicle.gravity_mps2;
  const double yaw_acceleration_max = ReferenceYawAccelerationLimit(vehicle, limits.thrust_tail_max_n);
  // The yaw acceleration by a central difference of the yaw rate over +-h (exact for a quadratic yaw rate).
  const double h = std::min(1e-3, 0.5 * step_s);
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
    // The yaw rate is the larger of psi_d_dot and the yaw's own change over +-h: a reference whose yaw jumps (a
    // heading held and released) while its rate field stays small is not fed to the yaw loop either.
    const ReferenceSample before = trajectory.Sample(t - h), after = trajectory.Sample(t + h);
    const double yaw_rate = std::max(std::abs(r.yaw_rate_radps), std::abs(after.yaw_rad - before.yaw_rad) / (2.0 * h));
    report.peak_yaw_rate_radps = std::max(report.peak_yaw_rate_radps, yaw_rate);
    const double yaw_acceleration = std::abs(after.yaw_rate_radps - before.yaw_rate_radps) / (2.0 * h);
    report.peak_yaw_acceleration_radps2 = std::max(report.peak_yaw_acceleration_radps2, yaw_acceleration);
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
    } else if (yaw_rate > limits.yaw_rate_max_radps) {
      fail("yaw_rate_max_radps", yaw_rate, limits.yaw_rate_max_radps);
    } else if (yaw_acceleration > yaw_acceleration_max) {
      fail("yaw_acceleration_max_radps2", yaw_acceleration, yaw_acceleration_max);
    }
  }
  return report;
}

}  // namespace helitrack
