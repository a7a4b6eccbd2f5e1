#pragma once
// What the closed loop flies when the estimator declares its position invalid (EstimatorOutput::position_valid,
// docs/sensing.md "Dead-reckoning limit and failsafe"): one failsafe for every controller kind, made of what each
// already takes, a measurement and a reference, so that no controller needs a mode of its own.
//
// Engaged, the reference is a hover at the last position the estimator reported valid (its horizontal position and
// the height at that sample, the yaw of the reference, every derivative zero), and the measurement's horizontal
// position is replaced by that hover point: zero horizontal position error, so the controller flies no drifting
// position; it still damps the dead-reckoned velocity and holds the baro-aided height (the filter fuses the baro
// throughout). This is ArduPilot's and PX4's "no position: hold attitude level and altitude" in the form a position
// tracker can fly.
// Recovered (the position valid again), the reference rejoins the trajectory from the recovered estimate's
// horizontal position and the held height over kRejoinS with a quintic blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,
// whose first and second derivatives vanish at both ends: the position error, the reference velocity and
// acceleration are continuous at recovery, so the command does not kick.
#include "helitrack/control/reference.hpp"
#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/model/measurement.hpp"

namespace helitrack {

class PositionFailsafe {
 public:
  /// The rejoin's duration: the helix's 1.2 m/s at its fastest, ten seconds of it, is rejoined at a peak of
  /// 1.875 d / kRejoinS, about 2.3 m/s [s].
  static constexpr double kRejoinS = 10.0;

  void Reset() noexcept { *this = PositionFailsafe{}; }

  /// Rewrites `measurement` and `reference` for the controller at time_s given whether the estimate's position is
  /// valid; leaves both untouched while it is valid and no rejoin is under way. Returns whether the failsafe is
  /// engaged at this sample. Never allocates, never throws.
  bool Apply(bool position_valid, double time_s, Measurement* measurement, ReferenceSample* reference) noexcept;

  [[nodiscard]] bool engaged() const noexcept { return engaged_; }
  /// Times the failsafe engaged since Reset.
  [[nodiscard]] long engagements() const noexcept { return engagements_; }

 private:
  bool engaged_ = false;
  bool rejoining_ = false;
  long engagements_ = 0;
  Vec3 last_valid_position_ned_m_ = Vec3::Zero();
  bool has_valid_ = false;
  ReferenceSample hold_;      ///< the hover flown while engaged
  Vec3 rejoin_from_ned_m_ = Vec3::Zero();
  double rejoin_start_s_ = 0.0;
};

/// What the closed loop does with an estimator's reset (EstimatorOutput::reset_count, position_reset_ned_m,
/// velocity_reset_ned_mps), as PX4's position controller does with EKF2's reset counters: the reference is shifted
/// by the step, so the error the controller sees does not jump and it does not kick; the shift then decays to zero
/// over kBlendS, o(t) = (dp + dv (t - t0)) (1 - s((t - t0) / kBlendS)) with the quintic s: at t0 the shift is dp with
/// the rate dv and no acceleration, at the end zero with its first two derivatives. The vehicle is thus brought back
/// onto its reference as smoothly as the rejoin, not in one sample.
/// The failsafe (PositionFailsafe) defines the horizontal position error itself while it flies and at its rejoin,
/// which starts from the estimate after the step: a reset then shifts the velocity alone.
class ResetCompensation {
 public:
  /// The shift's decay: about the outer loop's settling time (docs/sensing.md) [s].
  static constexpr double kBlendS = 3.0;

  void Reset() noexcept { *this = ResetCompensation{}; }

  /// Adds the shift of the resets seen so far to `reference` at time_s (position, velocity, acceleration, jerk).
  /// `failsafe_flies`: the failsafe flew this sample or the previous one (its horizontal position stands). Never
  /// allocates, never throws.
  void Apply(const EstimatorOutput& estimate, bool failsafe_flies, double time_s, ReferenceSample* reference) noexcept;

  /// Resets taken out since Reset.
  [[nodiscard]] long resets() const noexcept { return resets_; }

 private:
  bool has_count_ = false;
  long last_count_ = 0;
  long resets_ = 0;
  bool active_ = false;
  Vec3 shift_ned_m_ = Vec3::Zero();      ///< dp of the blend under way
  Vec3 shift_rate_ned_mps_ = Vec3::Zero();  ///< dv
  double start_s_ = 0.0;
};

}  // namespace helitrack
