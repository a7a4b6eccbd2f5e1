#pragma once
// Figures of merit of a closed-loop run (Section V and the acceptance criteria of the project).
#include <deque>
#include <optional>
#include <utility>

#include "helitrack/control/gust_peak_bound.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack {

/// What one rotor input costs over a run: how far it works from hover, how much the servo travels, how often it sits
/// on the vehicle's limit (a controller that buys tracking with chatter shows here, not in the position error).
struct InputCost {
  double rms_from_trim = 0.0;      ///< RMS of u - u_trim (hover trim of the simulated force model) [input units]
  double travel_per_s = 0.0;       ///< total variation sum |u_k - u_(k-1)| over the run's duration [units/s]
  double on_limit_fraction = 0.0;  ///< share of samples within 1e-6 (relative) of a vehicle limit
};

/// How well the estimator knew the state the controller flew on (docs/sensing.md): RMS over the controller samples
/// after alignment of estimate minus truth, and what it did with its measurements.
struct EstimationMetrics {
  Vec3 position_rms_m = Vec3::Zero();      ///< per NED axis
  double position_rms_norm_m = 0.0;
  Vec3 position_rms_last10s_m = Vec3::Zero();  ///< per NED axis, over the final 10 s (the tracking metric's window)
  double velocity_rms_mps = 0.0;           ///< of the error's norm
  double attitude_rms_rad = 0.0;           ///< of the rotation angle between estimate and truth
  Vec3 raw_gnss_position_rms_m = Vec3::Zero();  ///< the receiver's solutions against the truth at validity
  EstimatorCounters counters;
  double dead_reckoning_fraction = 0.0;    ///< of controller samples
  double failsafe_fraction = 0.0;          ///< of controller samples flown by the position failsafe
  long failsafe_engagements = 0;           ///< times the position failsafe engaged
  // How far the estimate may be trusted and how the loop lives through an outage (docs/sensing.md, "Closed loop on estimated state, over seeds").
  double position_error_max_m = 0.0;       ///< largest |estimate - truth| of the position
  /// Largest |e_i| / sigma_i over the samples and the NED axes: the error against the 1-sigma the estimator reported.
  double position_normalised_error_max = 0.0;
  /// The same over the samples the estimator reported dead reckoning (0 when it never did).
  double dead_reckoning_normalised_error_max = 0.0;
  /// RMS of the wrapped yaw error from kHeadingWindowStartS on (0 when the run is shorter) [rad].
  double heading_rms_from_20s_rad = 0.0;
  std::optional<double> dead_reckoning_first_s;  ///< first sample reported dead reckoning; none if never
  std::optional<double> failsafe_first_s;        ///< first sample the position failsafe flew; none if never
  double failsafe_max_deviation_m = 0.0;         ///< largest |truth - reference| while the failsafe flew
  /// The first sample reported ok again after dead reckoning (GNSS fused again); none if it never recovered.
  std::optional<double> gnss_recovery_s;
  /// The command's largest change from one controller sample to the next over [recovery, recovery + 1 s]: rotor
  /// tilts a, b [rad] and main thrust [N]; 0 without a recovery.
  double gnss_recovery_tilt_step_max_rad = 0.0;
  double gnss_recovery_thrust_step_max_n = 0.0;
};

/// The heading error's window of EstimationMetrics::heading_rms_from_20s_rad: from 20 s on, after the alignment's
/// heading error (and a hard iron being learnt) has settled [s].
inline constexpr double kHeadingWindowStartS = 20.0;
/// The window after GNSS recovery over which the command's steps are measured [s].
inline constexpr double kRecoveryStepWindowS = 1.0;

struct RunMetrics {
  double rms_pos_error_m = 0.0;
  double max_pos_error_m = 0.0;
  double rms_pos_error_last10s_m = 0.0;                   ///< over the final 10 s of the run
  std::optional<double> max_pos_error_after_gust_m;       ///< from gust onset to the end; none without a gust
  std::optional<double> recovery_time_s;                  ///< from gust onset until the error stays below 0.1 m
  /// Lower bound on max_pos_error_after_gust_m that no controller within the vehicle's and the controller's limits
  /// can beat (control/gust_peak_bound.hpp, docs/gust-bound.md), from the state at the first sample after the
  /// onset; none without a kinematic gust in the run.
  std::optional<double> gust_peak_bound_m;
  /// max_pos_error_after_gust_m / gust_peak_bound_m (>= 1: how far from the best any controller could do); none
  /// without the bound or when it is 0.
  std::optional<double> gust_peak_ratio;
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
  std::optional<EstimationMetrics> estimation;  ///< with sensing active
};

inline constexpr double kRecoveryThresholdM = 0.1;

/// `controller_limits`: the thrust and tilt limits the controller commands within (io::ControllerConfig::
/// ReferenceLimits), which tighten gust_peak_bound_m; none: the bound of any controller on the vehicle.
RunMetrics ComputeMetrics(const HelicopterParameters& params, const SimulationSettings& settings,
                          const SimulationResult& result,
                          const std::optional<FeasibilityLimits>& controller_limits = std::nullopt);

/// ComputeMetrics one sample at a time, for a run whose samples are streamed rather than kept
/// (SimulateOptions::keep_samples = false): it holds only the samples of the last 10 s. ComputeMetrics is this
/// accumulator over result.samples, so both give the same figures.
/// One input's InputCost, accumulated sample by sample.
class InputCostAccumulator {
 public:
  InputCostAccumulator(double trim, double lower, double upper) : trim_(trim), lower_(lower), upper_(upper) {}
  void Add(double u);
  /// The cost of the samples added over a run of `duration_s`.
  InputCost Finish(double duration_s) const;

 private:
  double trim_, lower_, upper_;
  double sum_sq_ = 0.0, travel_ = 0.0, previous_ = 0.0;
  long count_ = 0, on_limit_ = 0;
};

class MetricsAccumulator {
 public:
  MetricsAccumulator(const HelicopterParameters& params, const SimulationSettings& settings);
  /// With the hover trim of the simulated force model already solved (the input costs' reference).
  MetricsAccumulator(const HelicopterParameters& params, const SimulationSettings& settings, const HoverTrim& trim);
  /// The controller's thrust and tilt limits for gust_peak_bound_m (default: none, the vehicle's alone).
  void SetControllerLimits(const std::optional<FeasibilityLimits>& limits) { controller_limits_ = limits; }
  /// The next logged sample, in time order.
  void Add(const SimulationSample& sample);
  /// The metrics of the samples added; failure, controller step times and wall time come from `result`.
  RunMetrics Finish(const SimulationResult& result) const;

 private:
  void AddEstimationEvents(const SimulationSample& sample);  ///< EstimationMetrics' maxima and event times

  HelicopterParameters params_;
  GustSettings gust_;
  PlantOptions plant_;
  double command_delay_s_ = 0.0;  ///< the actuator path's delay plus its smallest extra channel delay
  std::optional<FeasibilityLimits> controller_limits_;
  std::optional<GustOnsetState> gust_onset_;  ///< at the first sample at or after a kinematic gust's onset
  double gust_onset_time_s_ = 0.0;
  RunMetrics m_;
  long count_ = 0;
  double first_time_s_ = 0.0, second_time_s_ = 0.0, last_time_s_ = 0.0;
  double sum_sq_ = 0.0, max_after_gust_ = 0.0;
  long n_saturated_ = 0;
  std::optional<double> last_time_above_;      ///< last sample after onset with error >= threshold
  std::deque<std::pair<double, double>> last_window_;  ///< (time, error^2) of the last 10 s
  // Input costs against the hover trim of the simulated force model; limits as in RunMetrics.
  InputCostAccumulator cost_main_, cost_tail_, cost_lon_, cost_lat_;
  // Estimation error sums (sensing active), over the samples after alignment.
  bool sensing_active_ = false;
  Vec3 est_position_sq_ = Vec3::Zero();
  double est_velocity_sq_ = 0.0, est_attitude_sq_ = 0.0;
  long est_count_ = 0, est_dead_reckoning_ = 0, est_failsafe_ = 0;
  std::deque<std::pair<double, Vec3>> est_last_window_;  ///< (time, per-axis position error^2) of the last 10 s
  double est_heading_sq_ = 0.0;
  long est_heading_count_ = 0;
  bool est_was_dead_reckoning_ = false;
  /// The previous sample's command: what the plant flew up to this sample (the paper plant's hold), and the base of
  /// the command steps after a GNSS recovery.
  bool has_previous_inputs_ = false;
  RotorInputs previous_inputs_;
  EstimationMetrics est_;  ///< the maxima and event times above, filled as the samples arrive
};

}  // namespace helitrack
