#include "helitrack/control/trajectories/yaw.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace helitrack {

double QuinticBlend(double u, double* slope) noexcept {
  const QuinticBlendRates b = QuinticBlendAt(u, 1.0);
  *slope = b.ds;
  return b.s;
}

QuinticBlendRates QuinticBlendAt(double u, double duration_s) noexcept {
  const double c = std::clamp(u, 0.0, 1.0);
  QuinticBlendRates b;
  b.s = c * c * c * (10.0 - 15.0 * c + 6.0 * c * c);
  if (u <= 0.0 || u >= 1.0) return b;
  b.ds = 30.0 * c * c * (1.0 - c) * (1.0 - c) / duration_s;
  b.dds = 60.0 * c * (1.0 - c) * (1.0 - 2.0 * c) / (duration_s * duration_s);
  b.ddds = 60.0 * (1.0 - 6.0 * c + 6.0 * c * c) / (duration_s * duration_s * duration_s);
  return b;
}

std::optional<std::string> ValidateYawSettings(const YawSettings& s) {
  if (!std::isfinite(s.yaw_rad)) return "yaw_rad must be finite";
  if (!s.point_ned_m.allFinite()) return "point_ned_m must be finite";
  if (!(s.min_speed_mps > 0.0)) return "min_speed_mps must be positive";
  if (!(s.min_distance_m > 0.0)) return "min_distance_m must be positive";
  if (!(s.max_rate_radps > 0.0) || !std::isfinite(s.max_rate_radps)) return "max_rate_radps must be positive";
  if (!(s.unwrap_step_s > 0.0) || !(s.unwrap_horizon_s >= s.unwrap_step_s))
    return "unwrap_horizon_s must be at least unwrap_step_s > 0";
  if (s.unwrap_horizon_s / s.unwrap_step_s > 5e7) return "unwrap_horizon_s / unwrap_step_s exceeds 5e7 grid points";
  if (s.mode == YawMode::kSchedule) {
    if (s.schedule_times_s.empty() || s.schedule_times_s.size() != s.schedule_yaws_rad.size())
      return "schedule: times_s and yaws_rad must be non-empty lists of the same length";
    for (std::size_t i = 0; i < s.schedule_times_s.size(); ++i) {
      if (!std::isfinite(s.schedule_times_s[i]) || !std::isfinite(s.schedule_yaws_rad[i]))
        return "schedule: entry " + std::to_string(i) + " is not finite";
      if (i > 0 && !(s.schedule_times_s[i] > s.schedule_times_s[i - 1]))
        return "schedule: times_s must increase strictly (entry " + std::to_string(i) + ")";
    }
  }
  return std::nullopt;
}

YawedTrajectory::YawedTrajectory(std::unique_ptr<Trajectory> position_source, const YawSettings& settings)
    : source_(std::move(position_source)), settings_(settings) {
  if (!source_) throw std::invalid_argument("YawedTrajectory: no position source");
  if (const auto error = ValidateYawSettings(settings_)) throw std::invalid_argument("yaw." + *error);
  if (settings_.mode != YawMode::kAlongVelocity && settings_.mode != YawMode::kTowardsPoint) return;
  const auto points = static_cast<std::size_t>(std::ceil(settings_.unwrap_horizon_s / settings_.unwrap_step_s)) + 1;
  unwrapped_.resize(points);
  // Unwrap along the grid: each step adds the wrapped increment; undefined headings hold the last defined one,
  // and the ones before the first defined heading take it (or yaw_rad if none is ever defined).
  std::optional<double> previous;
  std::size_t first_defined = points;
  std::vector<double> rates(points, 0.0);
  std::vector<bool> defined(points, false);
  for (std::size_t i = 0; i < points; ++i) {
    double heading = 0.0, rate = 0.0;
    const ReferenceSample sample = source_->Sample(static_cast<double>(i) * settings_.unwrap_step_s);
    if (RawHeading(sample, &heading, &rate)) {
      rates[i] = rate;
      defined[i] = true;
      if (!previous) {
        first_defined = i;
        previous = heading;
      } else {
        previous = *previous + std::remainder(heading - *previous, 2.0 * kPi);
      }
    }
    unwrapped_[i] = previous.value_or(settings_.yaw_rad);
  }
  for (std::size_t i = 0; i < std::min(first_defined, points); ++i)
    unwrapped_[i] = first_defined < points ? unwrapped_[first_defined] : settings_.yaw_rad;
  BlendFastTurns(rates, defined);
}

double YawedTrajectory::Blend::Yaw(double time_s, double* rate) const noexcept {
  const double span = end_s - start_s, s = std::clamp((time_s - start_s) / span, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  *rate = ((6.0 * s2 - 6.0 * s) * start_yaw + (3.0 * s2 - 4.0 * s + 1.0) * span * start_rate +
           (6.0 * s - 6.0 * s2) * end_yaw + (3.0 * s2 - 2.0 * s) * span * end_rate) / span;
  return (2.0 * s3 - 3.0 * s2 + 1.0) * start_yaw + (s3 - 2.0 * s2 + s) * span * start_rate +
         (3.0 * s2 - 2.0 * s3) * end_yaw + (s3 - s2) * span * end_rate;
}

// Every run of grid points where the heading turns faster than max_rate_radps, or is held between two defined
// headings (the horizontal speed passes through zero: a reversal, or a corner's overshoot), is replaced by a cubic
// Hermite between the defined, slow enough headings either side, turning the short way (the net turn wrapped to
// [-pi, pi]); the run is widened 50 ms a side until the blend's peak rate is within the limit (at most 10 s a
// side: beyond that the feasibility check sees the rate). The table after a blend moves by the 2 pi multiple the
// short way took off, so the heading stays continuous.
void YawedTrajectory::BlendFastTurns(const std::vector<double>& rates, const std::vector<bool>& defined) {
  const double step = settings_.unwrap_step_s, limit = settings_.max_rate_radps;
  const std::size_t n = unwrapped_.size();
  const auto slow = [&](std::size_t i) { return defined[i] && std::abs(rates[i]) <= limit; };
  const auto widen = static_cast<std::size_t>(std::ceil(0.05 / step)), widest = static_cast<std::size_t>(10.0 / step);
  std::size_t i = 0;
  while (i < n && !defined[i]) ++i;  // before any motion: held at the first heading, not a turn
  for (; i < n; ++i) {
    if (slow(i)) continue;
    std::size_t end = i;
    while (end < n && !slow(end)) ++end;
    if (end == n) break;  // held to the end of the table (the route has stopped): nothing to blend to
    std::size_t a = i - 1, b = end;  // slow neighbours (i > 0: the first defined point is slow or starts a run)
    Blend blend{};
    for (std::size_t grown = 0;; grown += widen) {
      while (a > 0 && !slow(a)) --a;
      while (b + 1 < n && !slow(b)) ++b;
      blend = {static_cast<double>(a) * step, static_cast<double>(b) * step, unwrapped_[a], rates[a], 0.0, rates[b]};
      blend.end_yaw = unwrapped_[a] + std::remainder(unwrapped_[b] - unwrapped_[a], 2.0 * kPi);
      double peak = 0.0, rate = 0.0;
      for (std::size_t k = a; k <= b; ++k) {
        blend.Yaw(static_cast<double>(k) * step, &rate);
        peak = std::max(peak, std::abs(rate));
      }
      if (peak <= limit || grown >= widest || (a < widen && b + widen >= n)) break;
      a = a >= widen ? a - widen : 0;
      b = std::min(b + widen, n - 1);
    }
    if (!blends_.empty() && blend.start_s <= blends_.back().end_s) {  // grown into the previous blend: join them
      const Blend& previous = blends_.back();
      a = static_cast<std::size_t>(std::llround(previous.start_s / step));
      blend.start_s = previous.start_s;
      blend.start_yaw = previous.start_yaw;
      blend.start_rate = previous.start_rate;
      blend.end_yaw = previous.start_yaw + std::remainder(unwrapped_[b] - previous.start_yaw, 2.0 * kPi);
      blends_.pop_back();
    }
    const double shift = blend.end_yaw - unwrapped_[b];
    double rate = 0.0;
    for (std::size_t k = a; k < b; ++k) unwrapped_[k] = blend.Yaw(static_cast<double>(k) * step, &rate);
    for (std::size_t k = b; k < n; ++k) unwrapped_[k] += shift;
    blends_.push_back(blend);
    i = b;
  }
}

bool YawedTrajectory::RawHeading(const ReferenceSample& r, double* heading, double* rate) const noexcept {
  if (settings_.mode == YawMode::kAlongVelocity) {
    const double vx = r.velocity_ned_mps.x(), vy = r.velocity_ned_mps.y();
    const double speed2 = vx * vx + vy * vy;
    if (!(speed2 > settings_.min_speed_mps * settings_.min_speed_mps)) return false;
    *heading = std::atan2(vy, vx);
    // d/dt atan2(vy, vx) = (vx ay - vy ax) / |v|^2
    *rate = (vx * r.acceleration_ned_mps2.y() - vy * r.acceleration_ned_mps2.x()) / speed2;
    return true;
  }
  const double dx = settings_.point_ned_m.x() - r.position_ned_m.x();
  const double dy = settings_.point_ned_m.y() - r.position_ned_m.y();
  const double d2 = dx * dx + dy * dy;
  if (!(d2 > settings_.min_distance_m * settings_.min_distance_m)) return false;
  *heading = std::atan2(dy, dx);
  // d/dt atan2(dy, dx) with (dx, dy)' = -(vx, vy)
  *rate = (dy * r.velocity_ned_mps.x() - dx * r.velocity_ned_mps.y()) / d2;
  return true;
}

ReferenceSample YawedTrajectory::Sample(double time_s) const noexcept {
  ReferenceSample r = source_->Sample(time_s);
  switch (settings_.mode) {
    case YawMode::kTrajectory:
      return r;
    case YawMode::kFixed:
      r.yaw_rad = settings_.yaw_rad;
      r.yaw_rate_radps = 0.0;
      return r;
    case YawMode::kSchedule: {
      const std::vector<double>& t = settings_.schedule_times_s;
      const std::vector<double>& y = settings_.schedule_yaws_rad;
      r.yaw_rate_radps = 0.0;
      if (!(time_s > t.front())) {
        r.yaw_rad = y.front();
        return r;
      }
      if (time_s >= t.back()) {
        r.yaw_rad = y.back();
        return r;
      }
      const auto k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time_s) - t.begin()) - 1;
      const double duration = t[k + 1] - t[k];
      double slope = 0.0;
      const double blend = QuinticBlend((time_s - t[k]) / duration, &slope);
      r.yaw_rad = y[k] + (y[k + 1] - y[k]) * blend;
      r.yaw_rate_radps = (y[k + 1] - y[k]) * slope / duration;
      return r;
    }
    case YawMode::kAlongVelocity:
    case YawMode::kTowardsPoint: {
      const double grid = std::clamp(std::round(time_s / settings_.unwrap_step_s), 0.0,
                                     static_cast<double>(unwrapped_.size() - 1));
      const auto blend = std::upper_bound(blends_.begin(), blends_.end(), time_s,
                                          [](double t, const Blend& b) { return t < b.end_s; });
      if (blend != blends_.end() && time_s >= blend->start_s) {
        r.yaw_rad = blend->Yaw(time_s, &r.yaw_rate_radps);
        return r;
      }
      const double near = unwrapped_[static_cast<std::size_t>(grid)];
      double heading = 0.0, rate = 0.0;
      if (!RawHeading(r, &heading, &rate)) {
        r.yaw_rad = near;
        r.yaw_rate_radps = 0.0;
        return r;
      }
      // The 2 pi multiple that puts the exact heading next to the tabulated one (they differ by far less than pi).
      r.yaw_rad = heading + 2.0 * kPi * std::round((near - heading) / (2.0 * kPi));
      r.yaw_rate_radps = rate;
      return r;
    }
  }
  return r;
}

}  // namespace helitrack
