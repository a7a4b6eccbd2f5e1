#pragma once
// The baseline users fly today (PX4 / ArduPilot style): position P -> velocity PID with acceleration feed-forward
// and anti-windup -> desired thrust vector (vertical priority, tilt limit) -> attitude from the thrust direction and
// yaw -> attitude P -> body-rate PID -> torque -> the rotor inputs through the same map (13) as the paper's loop.
#include "helitrack/control/controller.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

/// Defaults: the X-Cell 60 tuning of config/controllers/cascaded_pid.yaml (docs/comparison.md).
struct CascadedPidSettings {
  double sample_time_s = 0.01;                      ///< one period for every loop [s]
  Vec3 position_p = Vec3(1.0, 1.0, 1.0);            ///< velocity setpoint per position error [1/s]
  Vec3 velocity_p = Vec3(3.0, 3.0, 3.0);            ///< acceleration per velocity error [1/s]
  Vec3 velocity_i = Vec3(1.0, 1.0, 1.0);            ///< acceleration per integrated velocity error [1/s^2]
  Vec3 velocity_d = Vec3(0.0, 0.0, 0.0);            ///< acceleration per velocity-error rate [-]
  double velocity_integral_limit_mps2 = 3.0;        ///< |integral term| per axis [m/s^2]
  double max_speed_mps = 5.0;                       ///< velocity setpoint limit [m/s]
  double tilt_max_rad = 0.5;                        ///< limit on the commanded tilt [rad]
  double thrust_min_n = 0.0;                        ///< [N]
  double thrust_max_n = 201.105;                    ///< [N]
  Vec3 attitude_p = Vec3(6.0, 6.0, 4.0);            ///< body-rate setpoint per attitude error [1/s]
  Vec3 rate_max_radps = Vec3(3.0, 3.0, 2.0);        ///< body-rate setpoint limit [rad/s]
  Vec3 rate_p = Vec3(8.0, 8.0, 15.0);               ///< angular acceleration per rate error [1/s]
  Vec3 rate_i = Vec3(0.0, 0.0, 0.0);                ///< angular acceleration per integrated rate error [1/s^2]
  Vec3 rate_d = Vec3(0.0, 0.0, 0.0);                ///< angular acceleration per rate-error rate [-]
  /// Angular acceleration per body-rate setpoint [1/s] (PX4 MC_*RATE_FF, ArduPilot ATC_RAT_*_FF): the command that
  /// holds a rate against the rotor's flapping damping (c_m - z_m T) tau_e / I without waiting for the rate error.
  /// X-Cell 60: 70.9 N m/rad * 0.1 s / (0.18, 0.34) kg m^2 = (39.4, 20.9) [1/s]; yaw has no flapping lag.
  Vec3 rate_ff = Vec3(40.0, 20.0, 0.0);
  double tilt_input_max_rad = 0.17;                 ///< |a|, |b| limit [rad]
  double thrust_tail_max_n = 27.0;                  ///< |T_T| limit [N]
};

/// The attitude loop's body-rate setpoint [rad/s] for the attitude R (body to NED) and the desired R_d: PX4's
/// reduced-attitude control, roll and pitch before yaw (cascaded_pid.cpp). Small errors: K .* (rotation vector).
Vec3 AttitudeRateSetpoint(const Mat3& r, const Mat3& r_desired, const Vec3& attitude_p) noexcept;

/// Returns a one-line message naming the first invalid setting, or nothing.
std::optional<std::string> ValidateCascadedPidSettings(const CascadedPidSettings& settings);

class CascadedPid final : public TrackingController {
 public:
  CascadedPid(const HelicopterParameters& params, const CascadedPidSettings& settings);

  double SamplePeriod() const override { return settings_.sample_time_s; }
  void Reset() noexcept override;
  [[nodiscard]] bool AppliesInnerLoopCommandOffset() const override { return true; }
  ControlStatus Step(const Measurement& measurement, const ReferenceSample& reference,
                     ControllerOutput* output) noexcept override;

  const Vec3& velocity_integral() const { return velocity_integral_; }

  /// The velocity and rate integrals and the previous errors of the derivative terms: 12 numbers
  /// (TrackingController::ReadContinuousState).
  [[nodiscard]] int ContinuousStateSize() const override { return 12; }
  void ReadContinuousState(std::span<double> state) const override;
  void WriteContinuousState(std::span<const double> state) noexcept override;

 private:
  HelicopterParameters params_;
  CascadedPidSettings settings_;
  Vec3 velocity_integral_ = Vec3::Zero();  // integral of the velocity error times velocity_i [m/s^2]
  Vec3 rate_integral_ = Vec3::Zero();      // integral of the rate error times rate_i [rad/s^2]
  Vec3 previous_velocity_error_ = Vec3::Zero();
  Vec3 previous_rate_error_ = Vec3::Zero();
  bool has_previous_ = false;
};

}  // namespace helitrack
