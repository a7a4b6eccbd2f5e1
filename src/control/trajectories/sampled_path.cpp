#include "helitrack/control/trajectories/sampled_path.hpp"

#include <cmath>
#include <stdexcept>

namespace helitrack {

SepticSpline SampledPathTrajectory::Build(const PathSamples& s) {
  const std::size_t n = s.times_s.size();
  if (n < 4) throw std::invalid_argument("at least 4 samples are needed, got " + std::to_string(n));
  if (s.positions_ned_m.size() != n) throw std::invalid_argument("one position per time expected");
  if (!s.yaws_rad.empty() && s.yaws_rad.size() != n) throw std::invalid_argument("one yaw per time expected");
  std::vector<SplineVector> values(n);
  double yaw = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.times_s[i]) || !s.positions_ned_m[i].allFinite() ||
        (!s.yaws_rad.empty() && !std::isfinite(s.yaws_rad[i])))
      throw std::invalid_argument("sample " + std::to_string(i) + " is not finite");
    if (i > 0 && !(s.times_s[i] > s.times_s[i - 1]))
      throw std::invalid_argument("sample " + std::to_string(i) + ": time must increase strictly");
    if (!s.yaws_rad.empty()) yaw = i == 0 ? s.yaws_rad[0] : yaw + std::remainder(s.yaws_rad[i] - s.yaws_rad[i - 1], 2.0 * kPi);
    values[i] = SplineVector(s.positions_ned_m[i].x(), s.positions_ned_m[i].y(), s.positions_ned_m[i].z(), yaw);
  }
  return SepticSpline(s.times_s, values, SplineEnds::kNatural);
}

SampledPathTrajectory::SampledPathTrajectory(const PathSamples& samples)
    : has_yaw_(!samples.yaws_rad.empty()), default_yaw_(samples.default_yaw_rad), spline_(Build(samples)) {}

ReferenceSample SampledPathTrajectory::Sample(double time_s) const noexcept {
  SplineVector p, v, a, j;
  spline_.Evaluate(time_s, &p, &v, &a, &j);
  ReferenceSample ref;
  ref.position_ned_m = p.head<3>();
  ref.velocity_ned_mps = v.head<3>();
  ref.acceleration_ned_mps2 = a.head<3>();
  ref.jerk_ned_mps3 = j.head<3>();
  ref.yaw_rad = has_yaw_ ? p(3) : default_yaw_;
  ref.yaw_rate_radps = has_yaw_ ? v(3) : 0.0;
  return ref;
}

}  // namespace helitrack
