#pragma once
// Feasibility of a reference before flight: the thrust vector it asks for, m (g e3 - a_d) (the same feed-forward as
// the outer loop, docs/outer-loop.md), sampled densely against the vehicle's limits. The thrust magnitude must lie in
// [thrust_min, thrust_max] and its tilt from the vertical, acos((g - a_z) / |g e3 - a|), below tilt_max; the yaw
// rate below yaw_rate_max and the yaw acceleration (central difference of the yaw rate) below what the tail rotor
// leaves for the reference, ReferenceYawAccelerationLimit. Peak acceleration, yaw rate and yaw acceleration are
// reported (the acceleration limit is the tilt and thrust limits: a reference within them has
// |a_xy| <= g tan(tilt_max)).
#include <limits>
#include <optional>
#include <string>

#include "helitrack/control/reference.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

struct FeasibilityLimits {
  double thrust_min_n = 0.0;     ///< [N]
  double thrust_max_n = 201.105;  ///< [N]
  double tilt_max_rad = 0.5;      ///< of the thrust vector from the vertical [rad]
  double yaw_rate_max_radps = std::numeric_limits<double>::infinity();  ///< |psi_d_dot| [rad/s]
  /// |T_T| limit the yaw acceleration limit is computed from (ReferenceYawAccelerationLimit); infinite: no limit [N]
  double thrust_tail_max_n = std::numeric_limits<double>::infinity();
};

/// The yaw acceleration a reference may ask for [rad/s^2]: half the tail rotor's authority beyond the hover torque
/// balance, 0.5 |x_t| (T_T,max - T_T,hover) / I_zz (the tail-rotor moment -x_t T_T of eq 11 against the reaction
/// torque Q_M(m g) of eq 12), the other half left to the yaw loop's feedback. X-Cell 60: 0.5 * 0.91 * (27 - 4.22) /
/// 0.28 = 37 rad/s^2.
double ReferenceYawAccelerationLimit(const HelicopterParameters& vehicle, double thrust_tail_max_n) noexcept;

struct FeasibilityReport {
  bool feasible = true;
  double peak_acceleration_mps2 = 0.0;  ///< max |a_d|
  double peak_tilt_rad = 0.0;
  double peak_thrust_n = 0.0;
  double min_thrust_n = 0.0;
  double peak_yaw_rate_radps = 0.0;
  double peak_yaw_acceleration_radps2 = 0.0;
  // The first violation (when !feasible).
  double violation_time_s = 0.0;
  /// "tilt_max_rad", "thrust_max_n", "thrust_min_n", "yaw_rate_max_radps" or "yaw_acceleration_max_radps2"
  std::string violated_limit;
  double violation_value = 0.0;  ///< the reference's value there
  double limit_value = 0.0;      ///< the limit it breaks
};

/// Samples the reference at t0, t0 + step, ..., t1 (both included).
FeasibilityReport CheckFeasibility(const Trajectory& trajectory, const HelicopterParameters& vehicle,
                                   const FeasibilityLimits& limits, double start_time_s, double end_time_s,
                                   double step_s = 0.01);

}  // namespace helitrack
