#include "helitrack/sim/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "helitrack/math/rotation.hpp"
#include "helitrack/math/statistics.hpp"
#include "helitrack/model/rotor_forces.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {

namespace {
constexpr double kLastWindowS = 10.0;  ///< rms_pos_error_last10s_m: the final 10 s of the run
constexpr double kTimeSlackS = 1e-9;
constexpr double kLimitSlack = 1e-9;

constexpr double kJerkWindowS = 5.0;  ///< the reference's acceleration change is bounded over this after the onset

HoverTrim TrimOf(const HelicopterParameters& params, const SimulationSettings& settings) {
  return SolveHoverTrim(params, settings.plant.force_model);
}

// The rotor inputs the physics flies at a sample: the realised actuator states where the plant has them, else the
// command held since the previous sample (zero-order hold).
RotorInputs RealisedAtSample(const PlantOptions& plant, const PlantState& state, const RotorInputs& held) {
  RotorInputs r = held;
  if (plant.servo_dynamics) {
    r.thrust_main_n = state.servo_position[0];
    r.thrust_tail_n = state.servo_position[1];
    r.tilt_lon_rad = state.servo_position[2];
    r.tilt_lat_rad = state.servo_position[3];
  }
  if (plant.rotor_flapping) {
    r.tilt_lon_rad = state.flap_rad.x();
    r.tilt_lat_rad = state.flap_rad.y();
  }
  return r;
}
}  // namespace

void InputCostAccumulator::Add(double u) {
  sum_sq_ += (u - trim_) * (u - trim_);
  if (count_ > 0) travel_ += std::abs(u - previous_);
  const double slack = 1e-6 * std::max(std::abs(lower_), std::abs(upper_));
  if (u <= lower_ + slack || u >= upper_ - slack) ++on_limit_;
  previous_ = u;
  ++count_;
}

InputCost InputCostAccumulator::Finish(double duration_s) const {
  InputCost c;
  if (count_ == 0) return c;
  c.rms_from_trim = std::sqrt(sum_sq_ / static_cast<double>(count_));
  c.travel_per_s = duration_s > 0.0 ? travel_ / duration_s : 0.0;
  c.on_limit_fraction = static_cast<double>(on_limit_) / static_cast<double>(count_);
  return c;
}

MetricsAccumulator::MetricsAccumulator(const HelicopterParameters& params, const SimulationSettings& settings)
    : MetricsAccumulator(params, settings, TrimOf(params, settings)) {}

MetricsAccumulator::MetricsAccumulator(const HelicopterParameters& params, const SimulationSettings& settings,
                                       const HoverTrim& trim)
    : params_(params),
      gust_(settings.gust),
      cost_main_(trim.inputs.thrust_main_n, 0.0, params.thrust_main_max_n),
      cost_tail_(trim.inputs.thrust_tail_n, -params.thrust_tail_max_n, params.thrust_tail_max_n),
      cost_lon_(trim.inputs.tilt_lon_rad, -params.tilt_max_rad, params.tilt_max_rad),
      cost_lat_(trim.inputs.tilt_lat_rad, -params.tilt_max_rad, params.tilt_max_rad),
      sensing_active_(settings.sensing.Active()) {
  plant_ = settings.plant;
  command_delay_s_ = settings.actuators.delay_s + std::max(0.0, settings.actuators.channel_delay_s.minCoeff());
  m_.T_M_min_N = m_.T_T_min_N = std::numeric_limits<double>::infinity();
  m_.T_M_max_N = m_.T_T_max_N = -std::numeric_limits<double>::infinity();
}

void MetricsAccumulator::Add(const SimulationSample& s) {
  RunMetrics& m = m_;
  if (count_ == 0) first_time_s_ = s.time_s;
  if (count_ == 1) second_time_s_ = s.time_s;
  last_time_s_ = s.time_s;
  ++count_;
  const double e = (s.state.position_ned_m - s.reference.position_ned_m).norm();
  const RotorInputs& u = s.output.inputs;
  m.all_finite = m.all_finite && s.state.AllFinite() && std::isfinite(u.thrust_main_n) &&
                 std::isfinite(u.thrust_tail_n) && std::isfinite(u.tilt_lon_rad) && std::isfinite(u.tilt_lat_rad);
  sum_sq_ += e * e;
  m.max_pos_error_m = std::max(m.max_pos_error_m, e);
  // The window ends at the last sample, which is not known yet: keep the samples of the last 10 s so far.
  last_window_.emplace_back(s.time_s, e * e);
  while (last_window_.front().first < s.time_s - kLastWindowS - kTimeSlackS) last_window_.pop_front();
  // A gust whose onset lies after the run's end has no sample at or after it, so it adds nothing here.
  if (gust_.enabled && s.time_s >= gust_.onset_s) {
    max_after_gust_ = std::max(max_after_gust_, e);
    if (e >= kRecoveryThresholdM) last_time_above_ = s.time_s;
    if (gust_.entry == WindEntry::kKinematic) {
      if (!gust_onset_) {
        // The state the bound starts from (control/gust_peak_bound.hpp): relative to the reference, the thrust
        // direction of eq (10) (body -z), the realised inputs and their torque, eqs (11)-(12).
        GustOnsetState o;
        o.gust_ned_mps = gust_.velocity_ned_mps;
        o.position_error_ned_m = s.state.position_ned_m - s.reference.position_ned_m;
        o.velocity_error_ned_mps = s.state.velocity_ned_mps - s.reference.velocity_ned_mps;
        o.reference_acceleration_ned_mps2 = s.reference.acceleration_ned_mps2;
        o.reference_jerk_bound_mps3 = s.reference.jerk_ned_mps3.norm();
        const RotorInputs realised =
            RealisedAtSample(plant_, s.state, has_previous_inputs_ ? previous_inputs_ : u);
        o.thrust_direction_ned = -RotationBodyToNed(s.state.euler_rad).col(2);
        o.thrust_n = realised.thrust_main_n;
        o.body_rate_xy_radps = s.state.omega_body_radps.head<2>().norm();
        o.torque_xy_nm = BodyTorque(params_, realised).head<2>().norm();
        o.rotor_tilt_rad = Vec2(realised.tilt_lon_rad, realised.tilt_lat_rad);
        gust_onset_ = o;
        gust_onset_time_s_ = s.time_s;
      } else if (s.time_s - gust_onset_time_s_ <= kJerkWindowS) {
        // The reference's acceleration change since the onset, per second: J of the bound.
        const double change =
            (s.reference.acceleration_ned_mps2 - gust_onset_->reference_acceleration_ned_mps2).norm();
        gust_onset_->reference_jerk_bound_mps3 =
            std::max(gust_onset_->reference_jerk_bound_mps3, change / (s.time_s - gust_onset_time_s_));
      }
    }
  }
  m.max_abs_a_rad = std::max(m.max_abs_a_rad, std::abs(u.tilt_lon_rad));
  m.max_abs_b_rad = std::max(m.max_abs_b_rad, std::abs(u.tilt_lat_rad));
  m.T_M_min_N = std::min(m.T_M_min_N, u.thrust_main_n);
  m.T_M_max_N = std::max(m.T_M_max_N, u.thrust_main_n);
  m.T_T_min_N = std::min(m.T_T_min_N, u.thrust_tail_n);
  m.T_T_max_N = std::max(m.T_T_max_N, u.thrust_tail_n);
  if (s.output.saturated) ++n_saturated_;
  cost_main_.Add(u.thrust_main_n);
  cost_tail_.Add(u.thrust_tail_n);
  cost_lon_.Add(u.tilt_lon_rad);
  cost_lat_.Add(u.tilt_lat_rad);
  const bool inside = u.thrust_main_n >= -kLimitSlack && u.thrust_main_n <= params_.thrust_main_max_n + kLimitSlack &&
                      std::abs(u.tilt_lon_rad) <= params_.tilt_max_rad + kLimitSlack &&
                      std::abs(u.tilt_lat_rad) <= params_.tilt_max_rad + kLimitSlack &&
                      std::abs(u.thrust_tail_n) <= params_.thrust_tail_max_n + kLimitSlack;
  m.inputs_within_limits = m.inputs_within_limits && inside;
  if (sensing_active_ && s.estimate.status != EstimatorStatus::kAligning) {
    const Measurement& est = s.estimate.measurement;
    const Vec3 position_sq = (est.position_ned_m - s.state.position_ned_m).cwiseAbs2();
    est_position_sq_ += position_sq;
    est_last_window_.emplace_back(s.time_s, position_sq);
    while (est_last_window_.front().first < s.time_s - kLastWindowS - kTimeSlackS) est_last_window_.pop_front();
    est_velocity_sq_ += (est.velocity_ned_mps - s.ground_velocity_ned_mps).squaredNorm();
    const Eigen::AngleAxisd d(Eigen::Quaterniond(RotationBodyToNed(s.state.euler_rad)) *
                              Eigen::Quaterniond(RotationBodyToNed(est.euler_rad)).conjugate());
    est_attitude_sq_ += d.angle() * d.angle();
    est_dead_reckoning_ += s.estimate.status == EstimatorStatus::kDeadReckoning;
    est_failsafe_ += s.failsafe;
    ++est_count_;
    AddEstimationEvents(s);
  }
  previous_inputs_ = u;
  has_previous_inputs_ = true;
}

void MetricsAccumulator::AddEstimationEvents(const SimulationSample& s) {
  EstimationMetrics& e = est_;
  const Vec3 error = s.estimate.measurement.position_ned_m - s.state.position_ned_m;
  e.position_error_max_m = std::max(e.position_error_max_m, error.norm());
  double normalised = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double sigma = s.estimate.position_sigma_m[i];
    // A filter never reports a zero sigma once aligned; an estimator that does (the truth passed through) is skipped.
    if (sigma > 0.0) normalised = std::max(normalised, std::abs(error[i]) / sigma);
  }
  e.position_normalised_error_max = std::max(e.position_normalised_error_max, normalised);
  const bool dead_reckoning = s.estimate.status == EstimatorStatus::kDeadReckoning;
  if (dead_reckoning) {
    e.dead_reckoning_normalised_error_max = std::max(e.dead_reckoning_normalised_error_max, normalised);
    if (!e.dead_reckoning_first_s) e.dead_reckoning_first_s = s.time_s;
  }
  if (s.time_s >= kHeadingWindowStartS - kTimeSlackS) {
    const double heading_error = WrapAngle(s.estimate.measurement.euler_rad.z() - s.state.euler_rad.z());
    est_heading_sq_ += heading_error * heading_error;
    ++est_heading_count_;
  }
  if (s.failsafe) {
    if (!e.failsafe_first_s) e.failsafe_first_s = s.time_s;
    e.failsafe_max_deviation_m =
        std::max(e.failsafe_max_deviation_m, (s.state.position_ned_m - s.reference.position_ned_m).norm());
  }
  if (est_was_dead_reckoning_ && s.estimate.status == EstimatorStatus::kOk && !e.gnss_recovery_s)
    e.gnss_recovery_s = s.time_s;
  est_was_dead_reckoning_ = dead_reckoning;
  if (e.gnss_recovery_s && has_previous_inputs_ && s.time_s <= *e.gnss_recovery_s + kRecoveryStepWindowS + kTimeSlackS) {
    const RotorInputs& u = s.output.inputs;
    const RotorInputs& v = previous_inputs_;
    e.gnss_recovery_tilt_step_max_rad = std::max({e.gnss_recovery_tilt_step_max_rad,
                                                  std::abs(u.tilt_lon_rad - v.tilt_lon_rad),
                                                  std::abs(u.tilt_lat_rad - v.tilt_lat_rad)});
    e.gnss_recovery_thrust_step_max_n =
        std::max(e.gnss_recovery_thrust_step_max_n, std::abs(u.thrust_main_n - v.thrust_main_n));
  }
}

// GCC 12 at -O3 reports the disengaged std::optional<EstimationMetrics> in the copy of m_ as "maybe uninitialized"
// (a known false positive of its optional copy); every field has a default initializer.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
RunMetrics MetricsAccumulator::Finish(const SimulationResult& result) const {
  if (count_ == 0) {
    RunMetrics m;
    m.failed = true;
    return m;
  }
  RunMetrics m = m_;
  m.failed = result.failed;
  const double t_end = last_time_s_;
  const bool gust = gust_.enabled && gust_.onset_s <= t_end;
  double sum_sq_last = 0.0;
  long n_last = 0;
  for (const auto& [time_s, error_sq] : last_window_) {
    if (time_s >= t_end - kLastWindowS - kTimeSlackS) {
      sum_sq_last += error_sq;
      ++n_last;
    }
  }
  const double n = static_cast<double>(count_);
  m.rms_pos_error_m = std::sqrt(sum_sq_ / n);
  m.rms_pos_error_last10s_m = n_last > 0 ? std::sqrt(sum_sq_last / static_cast<double>(n_last)) : 0.0;
  if (gust) {
    m.max_pos_error_after_gust_m = max_after_gust_;
    if (!last_time_above_) {
      m.recovery_time_s = 0.0;
    } else if (*last_time_above_ < t_end) {
      // The error is below the threshold from the next sample on.
      const double period = count_ > 1 ? second_time_s_ - first_time_s_ : 0.0;
      m.recovery_time_s = *last_time_above_ + period - gust_.onset_s;
    }  // else: never recovered within the run, left empty
  }
  if (gust && gust_onset_) {
    const GustBoundChain chain = GustBoundChainFor(params_, plant_, command_delay_s_, controller_limits_);
    m.gust_peak_bound_m = ComputeGustPeakBound(chain, *gust_onset_).peak_m;
    if (*m.gust_peak_bound_m > 0.0) m.gust_peak_ratio = max_after_gust_ / *m.gust_peak_bound_m;
  }
  m.saturated_fraction = static_cast<double>(n_saturated_) / n;
  const double duration = t_end - first_time_s_;
  m.thrust_main = cost_main_.Finish(duration);
  m.thrust_tail = cost_tail_.Finish(duration);
  m.tilt_lon = cost_lon_.Finish(duration);
  m.tilt_lat = cost_lat_.Finish(duration);
  m.controller_step_us_p50 = Quantile(result.controller_step_us, 0.50);
  m.controller_step_us_p99 = Quantile(result.controller_step_us, 0.99);
  m.wall_s = result.wall_s;
  m.realtime_factor = result.wall_s > 0.0 ? t_end / result.wall_s : 0.0;
  m.failed = m.failed || !m.all_finite;
  if (result.sensing.active) {
    EstimationMetrics e = est_;
    if (est_heading_count_ > 0) e.heading_rms_from_20s_rad = std::sqrt(est_heading_sq_ / static_cast<double>(est_heading_count_));
    Vec3 position_sq_last = Vec3::Zero();
    long count_last = 0;
    for (const auto& [time_s, error_sq] : est_last_window_) {
      if (time_s >= t_end - kLastWindowS - kTimeSlackS) {
        position_sq_last += error_sq;
        ++count_last;
      }
    }
    const long count = est_count_;
    const Vec3& position_sq = est_position_sq_;
    if (count > 0) {
      const double c = static_cast<double>(count);
      e.position_rms_m = (position_sq / c).cwiseSqrt();
      e.position_rms_norm_m = std::sqrt(position_sq.sum() / c);
      if (count_last > 0) e.position_rms_last10s_m = (position_sq_last / static_cast<double>(count_last)).cwiseSqrt();
      e.velocity_rms_mps = std::sqrt(est_velocity_sq_ / c);
      e.attitude_rms_rad = std::sqrt(est_attitude_sq_ / c);
      e.dead_reckoning_fraction = static_cast<double>(est_dead_reckoning_) / c;
      e.failsafe_fraction = static_cast<double>(est_failsafe_) / c;
    }
    if (result.sensing.raw_gnss_count > 0)
      e.raw_gnss_position_rms_m =
          (result.sensing.raw_gnss_position_error_sq_sum / static_cast<double>(result.sensing.raw_gnss_count)).cwiseSqrt();
    e.counters = result.sensing.counters;
    e.failsafe_engagements = result.sensing.failsafe_engagements;
    m.estimation = e;
  }
  return m;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

RunMetrics ComputeMetrics(const HelicopterParameters& params, const SimulationSettings& settings,
                          const SimulationResult& result, const std::optional<FeasibilityLimits>& controller_limits) {
  MetricsAccumulator accumulator(params, settings);
  accumulator.SetControllerLimits(controller_limits);
  for (const SimulationSample& s : result.samples) accumulator.Add(s);
  return accumulator.Finish(result);
}

}  // namespace helitrack
