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

}  // namespace helitrack
