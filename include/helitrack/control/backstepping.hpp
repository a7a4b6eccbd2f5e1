#pragma once
// Inner loop of Section IV: backstepping attitude control with the Lyapunov functions
//   W1 = 1/2 eta_err' K_eta eta_err,  omega_d = -alpha H^-1 eta_err,  z1 = omega - omega_d,
//   W2 = W1 + 1/2 z1' I z1,
//   tau = omega x I omega - alpha I gamma eta_dot - alpha I gamma_dot eta_err - H' K_eta eta_err   (gamma = H^-1),
// and the rotor inputs v_c = (a, b, T_T) = A^-1(T_M) (tau - B(T_M)) of eq (13).
//
// With the paper's law and a constant eta_d, W2dot = -alpha eta_err' K_eta eta_err exactly (derivation, gains,
// sample rate and errata: docs/inner-loop.md). The two extensions below are off in the paper configuration:
//   feed-forward:  omega_d = gamma (eta_d_dot - alpha eta_err), eta_err_dot = eta_dot - eta_d_dot,
//                  tau = omega x I omega + I omega_d_dot - H' K_eta eta_err
//                  (with eta_d_ddot supplied, W2dot = -alpha eta_err' K_eta eta_err for a moving eta_d too);
//   damping:       tau += -K_z z1, so W2dot gains -z1' K_z z1.
#include <optional>
#include <string>

#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

/// Recommended gains (docs/inner-loop.md): the linearised loop eta'' + alpha eta' + I^-1 K_eta eta = 0 critically
/// damped on every axis, K_eta = alpha^2 I / 4, i.e. a double pole at -alpha/2 = -10 rad/s: ten times the outer
/// loop's ~1 rad/s position bandwidth and below the X-Cell servo bandwidth (36 rad/s).
inline constexpr double kBacksteppingRecommendedAlpha = 20.0;  ///< [1/s]
/// Recommended inner-loop rate: 200 Hz, 5 plant steps of 1 ms, 10 samples per MPC step of 0.05 s.
inline constexpr double kBacksteppingRecommendedSamplePeriodS = 0.005;

struct BacksteppingSettings {
  /// diag(K_eta) [N m / rad]; not in the paper. Default: alpha^2 I / 4 with the paper's inertia (0.18, 0.34, 0.28)
  /// and alpha = 20, i.e. PaperBacksteppingSettings(HelicopterParameters{}).k_eta.
  Vec3 k_eta = Vec3(18.0, 34.0, 28.0);
  double alpha = kBacksteppingRecommendedAlpha;  ///< [1/s]; not in the paper (docs/inner-loop.md)
  /// Extension (off in the paper configuration): feed-forward of the desired attitude's rate eta_d_dot (and, when
  /// the command carries it, of its acceleration eta_d_ddot).
  bool feedforward_euler_rate = false;
  /// Extension (off in the paper configuration): damping -K_z z1 added to the torque [N m s / rad].
  Vec3 k_z = Vec3::Zero();
  double tilt_max_rad = 0.17;       ///< |a|, |b| limit
  double thrust_tail_max_n = 27.0;  ///< |T_T| limit
};

/// The recommended paper configuration for a vehicle: K_eta = alpha^2 I / 4, alpha = 20 1/s, both extensions off,
/// the limits of `params` (tilt_max_rad, thrust_tail_max_n).
BacksteppingSettings PaperBacksteppingSettings(const HelicopterParameters& params);

/// Returns a message naming the first invalid field (K_eta, alpha > 0 and finite; K_z >= 0; limits > 0), or nothing.
std::optional<std::string> ValidateBacksteppingSettings(const BacksteppingSettings& settings);

struct AttitudeMeasurement {
  Vec3 euler_rad = Vec3::Zero();
  Vec3 omega_body_radps = Vec3::Zero();
};

struct AttitudeCommand {
  Vec3 euler_desired_rad = Vec3::Zero();
  Vec3 euler_rate_desired_radps = Vec3::Zero();  ///< used only with feedforward_euler_rate
  /// eta_d_ddot, used only with feedforward_euler_rate; leave zero when the outer loop does not provide it.
  Vec3 euler_accel_desired_radps2 = Vec3::Zero();
  double thrust_main_n = 0.0;                    ///< T_M from the outer loop; sets A(T_M), B(T_M)
};

struct BacksteppingOutput {
  RotorInputs inputs;                       ///< T_M passed through, (a, b, T_T) from eq (13) after limits
  Vec3 torque_requested_nm = Vec3::Zero();  ///< tau of the backstepping law
  /// A(T_M) v_c + B(T_M) with the limited v_c: the torque eq (13) predicts; equals the request unless saturated.
  Vec3 torque_commanded_nm = Vec3::Zero();
  Vec3 euler_error_rad = Vec3::Zero();      ///< eta - eta_d, yaw wrapped to (-pi, pi]
  bool saturated = false;                   ///< a limit on a, b or T_T was applied
  ControlStatus status = ControlStatus::kOk;
};

/// The attitude controller. Update() never allocates or throws. A non-finite input gives kInvalidInput and the
/// safe output: hover-trim tilt and tail thrust at the commanded (or, if that is invalid, hover) main thrust.
///
/// Domain: |theta| < pi/2 (H of eq (6) is singular at +-pi/2); a measurement with cos(theta) <= kMinCosPitch and a
/// negative main thrust are out of domain (kInvalidInput). Limits: T_T is clipped to +-thrust_tail_max_n first and
/// (a, b) re-solved from the roll and pitch rows of (13) with the clipped T_T (roll/pitch have priority over yaw);
/// then, if max(|a|, |b|) > tilt_max_rad, (a, b) is scaled down uniformly, which keeps the direction of the
/// roll/pitch torque. Either limit sets `saturated` and kSaturated.
class BacksteppingAttitude {
 public:
  /// cos(theta) below which the Euler-rate matrix H is treated as singular (theta within ~0.06 deg of +-90 deg).
  static constexpr double kMinCosPitch = 1e-3;

  /// Throws std::invalid_argument if ValidateBacksteppingSettings or ValidateParameters reports an error.
  BacksteppingAttitude(const HelicopterParameters& params, const BacksteppingSettings& settings);

  ControlStatus Update(const AttitudeMeasurement& measurement, const AttitudeCommand& command,
                       BacksteppingOutput* output) const noexcept;

  /// Lyapunov functions of Section IV at a state (for tests and diagnostics). W2 uses the virtual rate omega_d of the
  /// configured law (with feed-forward: gamma (eta_d_dot - alpha eta_err)).
  double W1(const Vec3& euler_error_rad) const;
  double W2(const AttitudeMeasurement& measurement, const AttitudeCommand& command) const;

  /// eta - eta_d with the yaw component wrapped to (-pi, pi].
  static Vec3 EulerError(const Vec3& euler_rad, const Vec3& euler_desired_rad);

  const BacksteppingSettings& settings() const { return settings_; }
  /// The safe output's rotor inputs (hover trim of the paper plant, T_M = m g).
  const RotorInputs& safe_inputs() const { return safe_inputs_; }

 private:
  Vec3 VirtualRate(const Vec3& euler_rad, const Vec3& euler_error_rad, const AttitudeCommand& command) const;

  HelicopterParameters params_;
  BacksteppingSettings settings_;
  RotorInputs safe_inputs_;  // hover trim of the paper plant, computed at construction
};

}  // namespace helitrack
