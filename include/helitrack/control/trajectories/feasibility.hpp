#pragma once
// Feasibility of a reference before flight: the thrust vector it asks for, m (g e3 - a_d) (the same feed-forward as
// the outer loop, docs/outer-loop.md), sampled densely against the vehicle's limits. The thrust magnitude must lie in
// [thrust_min, thrust_max] and its tilt from the vertical, acos((g - a_z) / |g e3 - a|), below tilt_max; peak
// acceleration and yaw rate are reported (the acceleration limit is the tilt and thrust limits: a reference within
// them has |a_xy| <= g tan(tilt_max)).
#include <optional>
#include <string>

#include "helitrack/control/reference.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

struct FeasibilityLimits {
  double thrust_min_n = 0.0;     ///< [N]
  double thrust_max_n = 201.105;  ///< [N]
  double tilt_max_rad = 0.5;      ///< of the thrust vector from the vertical [rad]
};

struct FeasibilityReport {
  bool feasible = true;
  double peak_acceleration_mps2 = 0.0;  ///< max |a_d|
  double peak_tilt_rad = 0.0;
  double peak_thrust_n = 0.0;
  double min_thrust_n = 0.0;
  double peak_yaw_rate_radps = 0.0;
  // The first violation (when !feasible).
  double violation_time_s = 0.0;
  std::string violated_limit;    ///< "tilt_max_rad", "thrust_max_n" or "thrust_min_n"
  double violation_value = 0.0;  ///< the reference's value there
  double limit_value = 0.0;      ///< the limit it breaks
};

/// Samples the reference at t0, t0 + step, ..., t1 (both included).
FeasibilityReport CheckFeasibility(const Trajectory& trajectory, const HelicopterParameters& vehicle,
                                   const FeasibilityLimits& limits, double start_time_s, double end_time_s,
                                   double step_s = 0.01);

}  // namespace helitrack
