#pragma once
// Figures of merit of a closed-loop run (Section V and the acceptance criteria of the project).
#include <optional>

#include "helitrack/model/parameters.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack {

/// What one rotor input costs over a run: how far it works from hover, how much the servo travels, how often it sits
/// on the vehicle's limit (a controller that buys tracking with chatter shows here, not in the position error).
struct InputCost {
  double rms_from_trim = 0.0;      ///< RMS of u - u_trim (hover trim of the simulated force model) [input units]
  double travel_per_s = 0.0;       ///< total variation sum |u_k - u_(k-1)| over the run's duration [units/s]
  double on_limit_fraction = 0.0;  ///< share of samples within 1e-6 (relative) of a vehicle limit
};

struct RunMetrics {
  double rms_pos_error_m = 0.0;
  double max_pos_error_m = 0.0;
  double rms_pos_error_last10s_m = 0.0;                   ///< over the final 10 s of the run
  std::optional<double> max_pos_error_after_gust_m;       ///< from gust onset to the end; none without a gust
  std::optional<double> recovery_time_s;                  ///< from gust onset until the error stays below 0.1 m
  double max_abs_a_rad = 0.0;
  double max_abs_b_rad = 0.0;
  double T_M_min_N = 0.0;
  double T_M_max_N = 0.0;
  double T_T_min_N = 0.0;
  double T_T_max_N = 0.0;
  double saturated_fraction = 0.0;  ///< share of controller samples in which a limit was applied
  InputCost thrust_main;  ///< T_M [N]; limits 0 and thrust_main_max_n
  InputCost thrust_tail;  ///< T_T [N]; limits +-thrust_tail_max_n
  InputCost tilt_lon;     ///< a [rad]; limits +-tilt_max_rad
  InputCost tilt_lat;     ///< b [rad]; limits +-tilt_max_rad
  bool inputs_within_limits = true;  ///< every commanded input inside the vehicle limits
  bool all_finite = true;
  bool failed = false;
  double controller_step_us_p50 = 0.0;
  double controller_step_us_p99 = 0.0;
  double wall_s = 0.0;
  double realtime_factor = 0.0;  ///< simulated time / wall time
};

inline constexpr double kRecoveryThresholdM = 0.1;

RunMetrics ComputeMetrics(const HelicopterParameters& params, const SimulationSettings& settings,
                          const SimulationResult& result);

}  // namespace helitrack
