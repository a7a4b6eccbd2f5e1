#pragma once
// Estimate of the lumped translational disturbance d [m/s^2] of the translational model (14) (magnitude convention,
// docs/conventions.md):  Vdot = g e3 - (T_M / m) R(eta) e3 + d,
// from the measured ground velocity and the thrust vector that was actually commanded (after every limit). Used by
// the offset-free option of the MPC + backstepping cascade (docs/offset-free.md).
//
// Per axis, a discrete Luenberger observer on (v, d) with d modelled as a constant, in predictor-corrector form at
// the period h:
//   v^- = v_hat + h (a_cmd + d_hat),  e = v_meas - v^-,  v_hat = v^- + k_v e,  d_hat = d_hat + k_d e,
// with a_cmd = g e3 - (T_cmd / m) n_cmd. Its error dynamics [[1 - k_v, (1 - k_v) h], [-k_d, 1 - k_d h]] have
// det = 1 - k_v and trace = 2 - k_v - k_d h; both poles at p = exp(-omega h) (critically damped, bandwidth omega)
// give k_v = 1 - p^2 and k_d = (1 - p)^2 / h.
//
// d is "lumped": with the commanded (not the measured) attitude in the model, it contains every unmodelled force
// (tail rotor, flapping, drag, external force) and any steady attitude-loop error, which is what must be cancelled
// to remove the position offset. Bounds: each component of d_hat is clipped to +-limit (a projection, so the estimate
// never exceeds the limit and leaves it as soon as the innovation changes sign), and on a clipped axis v_hat is reset
// to the measurement, so that the velocity estimate does not accumulate what d_hat cannot absorb: no wind-up.
#include <optional>
#include <string>

#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

struct DisturbanceObserverSettings {
  /// omega: both observer poles at exp(-omega h). Well below the attitude loop (alpha = 20 1/s) and near the
  /// outer loop's closed-loop bandwidth (docs/offset-free.md) [rad/s].
  double bandwidth_radps = 1.0;
  /// Per-axis bound on |d_hat| [m/s^2].
  double limit_mps2 = 3.0;
};

/// Returns a one-line message naming the first bad field and its value, or nothing when the settings are valid.
/// The bandwidth must be positive and below the Nyquist rate pi / h of the observer period h.
std::optional<std::string> ValidateDisturbanceObserverSettings(const DisturbanceObserverSettings& settings,
                                                               double sample_time_s);

class TranslationalDisturbanceObserver {
 public:
  /// Throws std::invalid_argument if ValidateDisturbanceObserverSettings reports an error.
  TranslationalDisturbanceObserver(const HelicopterParameters& params, const DisturbanceObserverSettings& settings,
                                   double sample_time_s);

  /// Forgets the velocity estimate and sets d_hat = 0; the next Update initialises from its measurement.
  void Reset() noexcept;

  /// One sample at the observer period. `velocity_ned_mps` is the ground velocity measured now; thrust_n and
  /// thrust_direction_ned (unit vector R(eta_cmd) e3) are the command held over the last period. With
  /// `command_valid` false (no command was applied, e.g. the first sample or a safe output) the velocity estimate
  /// is re-synchronised to the measurement and d_hat is held. A non-finite input changes nothing and returns
  /// kInvalidInput; kSaturated means a component of d_hat is at its limit. No allocation, no throw.
  ControlStatus Update(const Vec3& velocity_ned_mps, double thrust_n, const Vec3& thrust_direction_ned,
                       bool command_valid) noexcept;

  const Vec3& estimate_mps2() const { return disturbance_; }
  /// Sets (v_hat, d_hat), for the linear analysis's perturbations (TrackingController::WriteContinuousState).
  void SetEstimates(const Vec3& velocity_mps, const Vec3& disturbance_mps2) noexcept {
    velocity_ = velocity_mps;
    disturbance_ = disturbance_mps2;
  }
  const Vec3& velocity_estimate_mps() const { return velocity_; }
  bool limited() const { return limited_; }
  double velocity_gain() const { return gain_velocity_; }
  double disturbance_gain_per_s() const { return gain_disturbance_; }
  const DisturbanceObserverSettings& settings() const { return settings_; }

 private:
  double mass_kg_;
  double gravity_mps2_;
  DisturbanceObserverSettings settings_;
  double sample_time_s_;
  double gain_velocity_ = 0.0;      // k_v
  double gain_disturbance_ = 0.0;   // k_d [1/s]
  Vec3 velocity_ = Vec3::Zero();    // v_hat
  Vec3 disturbance_ = Vec3::Zero(); // d_hat
  bool initialised_ = false;
  bool limited_ = false;
};

}  // namespace helitrack
