#pragma once
// The paper's hierarchical controller (Fig. 1): the outer-loop MPC of Section III at its sample time Delta t, the
// backstepping attitude loop of Section IV at a faster inner rate, zero-order hold between them. Optional
// offset-free tracking (docs/offset-free.md): a disturbance observer's estimate d_hat enters the MPC as a
// known input of model (14), through the reference acceleration a_r - d_hat.
#include "helitrack/control/backstepping.hpp"
#include "helitrack/control/controller.hpp"
#include "helitrack/control/disturbance_observer.hpp"
#include "helitrack/control/outer_loop_mpc.hpp"

namespace helitrack {

struct MpcBacksteppingSettings {
  OuterLoopMpcSettings outer;
  BacksteppingSettings inner;
  double inner_sample_time_s = 0.005;  ///< the backstepping period (200 Hz, docs/inner-loop.md); outer.sample_time_s must be an integer multiple
  /// Offset-free tracking: the MPC is given a_r - d_hat (docs/offset-free.md). Off in the paper configuration.
  bool offset_free = false;
  /// The observer of d, run at the inner rate (used only with offset_free).
  DisturbanceObserverSettings disturbance_observer;
};

/// Returns a one-line message if the rates are inconsistent (outer period not an integer multiple of the inner) or
/// the observer settings are invalid.
std::optional<std::string> ValidateMpcBacksteppingSettings(const MpcBacksteppingSettings& settings);

class MpcBacksteppingController final : public TrackingController {
 public:
  /// Settings must have passed ValidateMpcBacksteppingSettings.
  MpcBacksteppingController(const HelicopterParameters& params, const MpcBacksteppingSettings& settings);

  double SamplePeriod() const override { return settings_.inner_sample_time_s; }
  void Reset() noexcept override;
  [[nodiscard]] bool AppliesInnerLoopCommandOffset() const override { return true; }
  ControlStatus Step(const Measurement& measurement, const ReferenceSample& reference,
                     ControllerOutput* output) noexcept override;

  /// The held outer command (attitude, thrust, yaw rate), the attitude-rate backward difference, the observer and
  /// its model input: 21 numbers (TrackingController::ReadContinuousState).
  [[nodiscard]] int ContinuousStateSize() const override { return kContinuousStateSize; }
  void ReadContinuousState(std::span<double> state) const override;
  void WriteContinuousState(std::span<const double> state) noexcept override;
  /// One outer (MPC) update every ScheduleLength() inner steps, at phase 0.
  [[nodiscard]] int ScheduleLength() const override { return inner_steps_per_outer_; }
  [[nodiscard]] int SchedulePhase() const override { return step_count_ % inner_steps_per_outer_; }
  void SetSchedulePhase(int phase) noexcept override { step_count_ = phase; }

  const OuterLoopCommand& last_outer_command() const { return outer_command_; }
  /// Outer-loop (MPC) solves and inner-loop (backstepping) updates since the last Reset(): the multi-rate schedule
  /// made observable (one solve every outer.sample_time_s, one inner update every Step).
  long outer_update_count() const { return outer_updates_; }
  long inner_update_count() const { return inner_updates_; }
  /// d_hat [m/s^2] (NED); stays zero when offset_free is off.
  const Vec3& disturbance_estimate_mps2() const { return observer_.estimate_mps2(); }

 private:
  static constexpr int kContinuousStateSize = 21;
  HelicopterParameters params_;
  MpcBacksteppingSettings settings_;
  OuterLoopMpc outer_;
  BacksteppingAttitude inner_;
  TranslationalDisturbanceObserver observer_;
  int inner_steps_per_outer_ = 1;
  int step_count_ = 0;
  long outer_updates_ = 0;
  long inner_updates_ = 0;
  OuterLoopCommand outer_command_;            // zero-order hold of the outer loop between its samples
  Vec3 previous_euler_desired_ = Vec3::Zero();
  Vec3 euler_desired_rate_ = Vec3::Zero();    // backward difference over Delta t, for the eta_d_dot extension
  bool has_previous_ = false;
  // The realised command of the last sample (after every limit), the observer's model input over the period.
  double applied_thrust_n_ = 0.0;
  Vec3 applied_thrust_direction_ned_ = Vec3::UnitZ();
  bool has_applied_command_ = false;
};

}  // namespace helitrack
