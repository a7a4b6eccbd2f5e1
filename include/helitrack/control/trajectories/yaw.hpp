#pragma once
// Yaw modes for any trajectory: the position comes from the trajectory, psi_d and psi_d_dot from the mode.
//
// The reference yaw is continuous and unwrapped: it may grow without bound (an orbit adds 2 pi per lap) and never
// jumps by 2 pi at +-pi; the controllers wrap the yaw error, not the reference. Headings computed from atan2 (along
// the velocity, towards a point) are unwrapped against a table built once at construction on a fine grid, so
// Sample() stays const and allocation-free and returns the same value at a given time whatever was asked before.
#include <optional>
#include <string>
#include <memory>
#include <vector>

#include "helitrack/control/reference.hpp"

namespace helitrack {

enum class YawMode {
  kTrajectory,     ///< keep the trajectory's own yaw (e.g. an orbit's nose on the centre)
  kFixed,          ///< psi_d = yaw_rad
  kAlongVelocity,  ///< nose along the horizontal reference velocity (held where the speed vanishes)
  kTowardsPoint,   ///< nose towards a fixed point (held where the vehicle is above it)
  kSchedule,       ///< through (time, yaw) knots with quintic blends: yaw rate zero at each knot
};

struct YawSettings {
  YawMode mode = YawMode::kTrajectory;
  double yaw_rad = 0.0;                       ///< kFixed; the yaw before any heading is defined
  Vec3 point_ned_m = Vec3::Zero();            ///< kTowardsPoint
  std::vector<double> schedule_times_s;       ///< kSchedule: strictly increasing
  std::vector<double> schedule_yaws_rad;      ///< kSchedule: taken literally (0 -> 4 turns +4 rad through pi)
  double min_speed_mps = 0.05;                ///< kAlongVelocity: below it the heading is held [m/s]
  double min_distance_m = 0.2;                ///< kTowardsPoint: closer than this horizontally it is held [m]
  double unwrap_horizon_s = 3600.0;           ///< the table spans [0, horizon]; beyond it the last turn is kept
  double unwrap_step_s = 0.005;               ///< table grid; the heading must turn less than pi per step
  /// kAlongVelocity, kTowardsPoint: where the heading would turn faster than this (or is held: the speed or the
  /// distance vanishes mid-flight, as at a minimum-snap corner that reverses or overshoots), it is replaced by a
  /// cubic blend that turns the short way at most this fast [rad/s]. 1.5: below the controllers' 2 rad/s yaw-rate
  /// limit (docs/trajectories.md), above the 1.25 rad/s the lemniscate of config/suite asks.
  double max_rate_radps = 1.5;
};

/// Returns a one-line message naming the first invalid setting, or nothing.
std::optional<std::string> ValidateYawSettings(const YawSettings& settings);

/// A trajectory whose yaw is replaced according to a YawMode.
class YawedTrajectory final : public Trajectory {
 public:
  /// Throws std::invalid_argument if the settings are invalid.
  YawedTrajectory(std::unique_ptr<Trajectory> position_source, const YawSettings& settings);
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  // Raw heading (in (-pi, pi]) and its rate for a sample; false where the heading is undefined.
  bool RawHeading(const ReferenceSample& sample, double* heading, double* rate) const noexcept;

  // A cubic Hermite from (start_yaw, start_rate) at start_s to (end_yaw, end_rate) at end_s.
  struct Blend {
    double start_s, end_s, start_yaw, start_rate, end_yaw, end_rate;
    double Yaw(double time_s, double* rate) const noexcept;
  };
  void BlendFastTurns(const std::vector<double>& rates, const std::vector<bool>& defined);

  std::unique_ptr<Trajectory> source_;
  YawSettings settings_;
  std::vector<double> unwrapped_;  // the heading on the grid, unwrapped (kAlongVelocity, kTowardsPoint)
  std::vector<Blend> blends_;      // sorted, disjoint: where the heading turns the short way instead
};

/// The quintic blend s(u) = 10u^3 - 15u^4 + 6u^5 from 0 to 1 over [0, 1] (zero slope and curvature at both ends).
double QuinticBlend(double u, double* slope) noexcept;

/// The same blend run over `duration_s`, u = t / duration_s, and its first three time derivatives (ds = ds/dt, ...);
/// 0 before u = 0 and 1 after u = 1, every derivative zero there.
struct QuinticBlendRates {
  double s = 0.0, ds = 0.0, dds = 0.0, ddds = 0.0;
};
QuinticBlendRates QuinticBlendAt(double u, double duration_s) noexcept;

}  // namespace helitrack
