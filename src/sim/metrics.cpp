#include "helitrack/sim/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "helitrack/math/statistics.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {
namespace {

// Accumulates one input's cost sample by sample.
class InputCostAccumulator {
 public:
  InputCostAccumulator(double trim, double lower, double upper) : trim_(trim), lower_(lower), upper_(upper) {}
  void Add(double u) {
    sum_sq_ += (u - trim_) * (u - trim_);
    if (count_ > 0) travel_ += std::abs(u - previous_);
    const double slack = 1e-6 * std::max(std::abs(lower_), std::abs(upper_));
    if (u <= lower_ + slack || u >= upper_ - slack) ++on_limit_;
    previous_ = u;
    ++count_;
  }
  InputCost Finish(double duration_s) const {
    InputCost c;
    if (count_ == 0) return c;
    c.rms_from_trim = std::sqrt(sum_sq_ / static_cast<double>(count_));
    c.travel_per_s = duration_s > 0.0 ? travel_ / duration_s : 0.0;
    c.on_limit_fraction = static_cast<double>(on_limit_) / static_cast<double>(count_);
    return c;
  }

 private:
  double trim_, lower_, upper_;
  double sum_sq_ = 0.0, travel_ = 0.0, previous_ = 0.0;
  long count_ = 0, on_limit_ = 0;
};

}  // namespace

RunMetrics ComputeMetrics(const HelicopterParameters& params, const SimulationSettings& settings,
                          const SimulationResult& result) {
  RunMetrics m;
  m.failed = result.failed;
  const auto& samples = result.samples;
  if (samples.empty()) {
    m.failed = true;
    return m;
  }
  const double t_end = samples.back().time_s;
  const double last_window_start = t_end - 10.0;
  const bool gust = settings.gust.enabled && settings.gust.onset_s <= t_end;
  double sum_sq = 0.0, sum_sq_last = 0.0, max_after_gust = 0.0;
  long n_last = 0, n_saturated = 0;
  std::optional<double> last_time_above;  // last sample after onset with error >= threshold
  m.T_M_min_N = m.T_T_min_N = std::numeric_limits<double>::infinity();
  m.T_M_max_N = m.T_T_max_N = -std::numeric_limits<double>::infinity();
  constexpr double kLimitSlack = 1e-9;
  const HoverTrim trim = SolveHoverTrim(params, settings.plant.force_model);
  InputCostAccumulator cost_main(trim.inputs.thrust_main_n, 0.0, params.thrust_main_max_n);
  InputCostAccumulator cost_tail(trim.inputs.thrust_tail_n, -params.thrust_tail_max_n, params.thrust_tail_max_n);
  InputCostAccumulator cost_lon(trim.inputs.tilt_lon_rad, -params.tilt_max_rad, params.tilt_max_rad);
  InputCostAccumulator cost_lat(trim.inputs.tilt_lat_rad, -params.tilt_max_rad, params.tilt_max_rad);
  for (const SimulationSample& s : samples) {
    const double e = (s.state.position_ned_m - s.reference.position_ned_m).norm();
    const RotorInputs& u = s.output.inputs;
    m.all_finite = m.all_finite && s.state.AllFinite() && std::isfinite(u.thrust_main_n) &&
                   std::isfinite(u.thrust_tail_n) && std::isfinite(u.tilt_lon_rad) && std::isfinite(u.tilt_lat_rad);
    sum_sq += e * e;
    m.max_pos_error_m = std::max(m.max_pos_error_m, e);
    if (s.time_s >= last_window_start - 1e-9) {
      sum_sq_last += e * e;
      ++n_last;
    }
    if (gust && s.time_s >= settings.gust.onset_s) {
      max_after_gust = std::max(max_after_gust, e);
      if (e >= kRecoveryThresholdM) last_time_above = s.time_s;
    }
    m.max_abs_a_rad = std::max(m.max_abs_a_rad, std::abs(u.tilt_lon_rad));
    m.max_abs_b_rad = std::max(m.max_abs_b_rad, std::abs(u.tilt_lat_rad));
    m.T_M_min_N = std::min(m.T_M_min_N, u.thrust_main_n);
    m.T_M_max_N = std::max(m.T_M_max_N, u.thrust_main_n);
    m.T_T_min_N = std::min(m.T_T_min_N, u.thrust_tail_n);
    m.T_T_max_N = std::max(m.T_T_max_N, u.thrust_tail_n);
    if (s.output.saturated) ++n_saturated;
    cost_main.Add(u.thrust_main_n);
    cost_tail.Add(u.thrust_tail_n);
    cost_lon.Add(u.tilt_lon_rad);
    cost_lat.Add(u.tilt_lat_rad);
    const bool inside = u.thrust_main_n >= -kLimitSlack && u.thrust_main_n <= params.thrust_main_max_n + kLimitSlack &&
                        std::abs(u.tilt_lon_rad) <= params.tilt_max_rad + kLimitSlack &&
                        std::abs(u.tilt_lat_rad) <= params.tilt_max_rad + kLimitSlack &&
                        std::abs(u.thrust_tail_n) <= params.thrust_tail_max_n + kLimitSlack;
    m.inputs_within_limits = m.inputs_within_limits && inside;
  }
  const double n = static_cast<double>(samples.size());
  m.rms_pos_error_m = std::sqrt(sum_sq / n);
  m.rms_pos_error_last10s_m = n_last > 0 ? std::sqrt(sum_sq_last / static_cast<double>(n_last)) : 0.0;
  if (gust) {
    m.max_pos_error_after_gust_m = max_after_gust;
    if (!last_time_above) {
      m.recovery_time_s = 0.0;
    } else if (*last_time_above < samples.back().time_s) {
      // The error is below the threshold from the next sample on.
      const double period = samples.size() > 1 ? samples[1].time_s - samples[0].time_s : 0.0;
      m.recovery_time_s = *last_time_above + period - settings.gust.onset_s;
    }  // else: never recovered within the run, left empty
  }
  m.saturated_fraction = static_cast<double>(n_saturated) / n;
  const double duration = t_end - samples.front().time_s;
  m.thrust_main = cost_main.Finish(duration);
  m.thrust_tail = cost_tail.Finish(duration);
  m.tilt_lon = cost_lon.Finish(duration);
  m.tilt_lat = cost_lat.Finish(duration);
  m.controller_step_us_p50 = Quantile(result.controller_step_us, 0.50);
  m.controller_step_us_p99 = Quantile(result.controller_step_us, 0.99);
  m.wall_s = result.wall_s;
  m.realtime_factor = result.wall_s > 0.0 ? t_end / result.wall_s : 0.0;
  m.failed = m.failed || !m.all_finite;
  return m;
}

}  // namespace helitrack
