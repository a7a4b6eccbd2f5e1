#pragma once
// The interface every trajectory-tracking controller implements (the paper's MPC + backstepping, the cascaded PID
// baseline, ...), so that the simulator, the CLI and a flight computer drive them the same way.
#include <cmath>
#include <span>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/measurement.hpp"

namespace helitrack {

/// What a controller outputs at one sample.
struct ControllerOutput {
  RotorInputs inputs;                     ///< commanded (T_M, T_T, a, b), inside the vehicle limits
  Vec3 euler_desired_rad = Vec3::Zero();  ///< attitude the inner loop tracks (for logs and figures)
  bool saturated = false;                 ///< a limit was applied somewhere in the cascade this sample
  ControlStatus status = ControlStatus::kOk;
};

/// An additive offset on the command a cascade's outer (position) loop hands its inner (attitude) loop: the
/// attitude the inner loop is asked to track and the main-rotor thrust. An injection point of the closed loop
/// (sim/closed_loop.hpp), for loop breaks and excitation at the outer/inner interface; zero by default.
struct InnerLoopCommandOffset {
  Vec3 euler_rad = Vec3::Zero();  ///< added to (phi_d, theta_d, psi_d) [rad]
  double thrust_main_n = 0.0;     ///< added to the main-rotor thrust command T_M [N]
};

/// A tracking controller called once per sample at its own fixed period. Step() never allocates, never throws,
/// and on failure returns a non-usable status with a safe output.
class TrackingController {
 public:
  virtual ~TrackingController() = default;
  /// The period at which Step() must be called [s].
  virtual double SamplePeriod() const = 0;
  /// Clears every internal state (integrators, holds, warm starts).
  virtual void Reset() noexcept = 0;
  virtual ControlStatus Step(const Measurement& measurement, const ReferenceSample& reference,
                             ControllerOutput* output) noexcept = 0;
  /// Whether the controller is a cascade that applies InnerLoopCommandOffset (the shipped ones do).
  [[nodiscard]] virtual bool AppliesInnerLoopCommandOffset() const { return false; }
  /// The offset applied from the next Step() on; not cleared by Reset() (it is an input, not a state).
  /// The state Step() carries from one sample to the next that moves continuously with its inputs (holds of a
  /// multirate cascade, integrators, backward differences, observers), as numbers: read and written by the linear
  /// analysis, which perturbs it about an operating point to linearise Step() (analysis/linear_loop.hpp). Flags and
  /// counters are not part of it; a controller without such state (the default) has size 0.
  [[nodiscard]] virtual int ContinuousStateSize() const { return 0; }
  virtual void ReadContinuousState(std::span<double> state) const { (void)state; }
  virtual void WriteContinuousState(std::span<const double> state) noexcept { (void)state; }
  /// A multirate controller's schedule: its Step() repeats after ScheduleLength() samples (1 when single-rate), and
  /// the next Step() is sample SchedulePhase() of it.
  [[nodiscard]] virtual int ScheduleLength() const { return 1; }
  [[nodiscard]] virtual int SchedulePhase() const { return 0; }
  virtual void SetSchedulePhase(int phase) noexcept { (void)phase; }

  void SetInnerLoopCommandOffset(const InnerLoopCommandOffset& offset) noexcept { inner_loop_offset_ = offset; }
  [[nodiscard]] const InnerLoopCommandOffset& inner_loop_command_offset() const noexcept { return inner_loop_offset_; }

 private:
  InnerLoopCommandOffset inner_loop_offset_;
};

}  // namespace helitrack
