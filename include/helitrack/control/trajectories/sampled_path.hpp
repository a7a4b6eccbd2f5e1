#pragma once
// A path given as samples (a logged flight, a CSV file read by the io layer): time, position and optionally yaw,
// interpolated by the natural septic spline that minimises the snap integral (SepticSpline, natural ends). It
// passes through every sample and is C^6 inside, so the velocity, acceleration and jerk the controllers feed
// forward are continuous. The yaw column is unwrapped first (steps of more than pi between rows are taken as the
// short way round) and splined with the position. Before the first and after the last sample the path holds the end
// sample (a file should start and end at rest, or the velocity steps there).
#include <optional>
#include <string>
#include <vector>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/trajectories/septic_spline.hpp"

namespace helitrack {

struct PathSamples {
  std::vector<double> times_s;          ///< strictly increasing, at least 4
  std::vector<Vec3> positions_ned_m;    ///< one per time
  std::vector<double> yaws_rad;         ///< one per time, or empty (then psi_d = default_yaw_rad)
  double default_yaw_rad = 0.0;
};

class SampledPathTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument naming the first bad sample (index from 0).
  explicit SampledPathTrajectory(const PathSamples& samples);
  ReferenceSample Sample(double time_s) const noexcept override;

  const SepticSpline& spline() const { return spline_; }

 private:
  static SepticSpline Build(const PathSamples& samples);
  bool has_yaw_;
  double default_yaw_;
  SepticSpline spline_;
};

}  // namespace helitrack
