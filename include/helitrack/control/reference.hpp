#pragma once
// Reference trajectories (Section V): position and its derivatives in NED, and the desired yaw.
#include "helitrack/math/types.hpp"

namespace helitrack {

/// What the controllers need of the reference at one instant.
struct ReferenceSample {
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();
  Vec3 acceleration_ned_mps2 = Vec3::Zero();
  Vec3 jerk_ned_mps3 = Vec3::Zero();
  double yaw_rad = 0.0;         ///< psi_d
  double yaw_rate_radps = 0.0;  ///< psi_d_dot
};

/// A reference trajectory with analytic derivatives. Sample() is const, allocation-free and never throws.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual ReferenceSample Sample(double time_s) const noexcept = 0;
};

/// The ascending helix of Section V: P_d = c + (r cos(w t + phi0), r sin(w t + phi0), -v_climb t), psi_d = yaw.
/// Defaults give the paper's P_d = (2 cos(t/3), 2 sin(t/3), -1 - t), psi_d = 0.
struct HelixSettings {
  double radius_m = 2.0;
  double angular_rate_radps = 1.0 / 3.0;
  double climb_rate_mps = 1.0;  ///< upward (NED z decreases) [m/s]
  Vec3 center_ned_m = Vec3(0.0, 0.0, -1.0);
  double phase_rad = 0.0;
  double yaw_rad = 0.0;
};

/// A horizontal circle of radius r about `center_ned_m`, at angle w t + phase from north toward east: position,
/// velocity, acceleration and jerk (yaw left to the caller). The helix and the orbit are made of it.
ReferenceSample HorizontalCircle(const Vec3& center_ned_m, double radius_m, double angular_rate_radps,
                                 double phase_rad, double time_s) noexcept;

class HelixTrajectory final : public Trajectory {
 public:
  explicit HelixTrajectory(const HelixSettings& settings) : settings_(settings) {}
  ReferenceSample Sample(double time_s) const noexcept override;
  const HelixSettings& settings() const { return settings_; }

 private:
  HelixSettings settings_;
};

/// Hold a point with a fixed yaw.
class HoverTrajectory final : public Trajectory {
 public:
  HoverTrajectory(const Vec3& position_ned_m, double yaw_rad) : position_(position_ned_m), yaw_(yaw_rad) {}
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  Vec3 position_;
  double yaw_;
};

/// Straight line at constant velocity from a start point, with a fixed yaw.
class LineTrajectory final : public Trajectory {
 public:
  LineTrajectory(const Vec3& start_ned_m, const Vec3& velocity_ned_mps, double yaw_rad)
      : start_(start_ned_m), velocity_(velocity_ned_mps), yaw_(yaw_rad) {}
  ReferenceSample Sample(double time_s) const noexcept override;

 private:
  Vec3 start_;
  Vec3 velocity_;
  double yaw_;
};

}  // namespace helitrack
