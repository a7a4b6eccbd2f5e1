#pragma once
// Inner loop of Section IV: backstepping attitude control with the Lyapunov functions
//   W1 = 1/2 eta_err' K_eta eta_err,  omega_d = -alpha H^-1 eta_err,  z1 = omega - omega_d,
//   W2 = W1 + 1/2 z1' I z1,
//   tau = omega x I omega - alpha I gamma eta_dot - alpha I gamma_dot eta_err - H' K_eta eta_err   (gamma = H^-1),
// and the rotor inputs v_c = (a, b, T_T) = A^-1(T_M) (tau - B(T_M)) of eq (13).
//
// STATUS: interface fixed; implementation is issue #4 (src/control/backstepping.cpp).
#include "helitrack/control/status.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

struct BacksteppingSettings {
  Vec3 k_eta = Vec3::Zero();  ///< diag(K_eta) [N m / rad]; not in the paper, chosen in docs (issue #4)
  double alpha = 0.0;         ///< [1/s]; not in the paper, chosen in docs (issue #4)
  /// Extension (off in the paper configuration): feed-forward of the desired attitude's rate eta_d_dot.
  bool feedforward_euler_rate = false;
  /// Extension (off in the paper configuration): damping -K_z z1 added to the torque [N m s / rad].
  Vec3 k_z = Vec3::Zero();
  double tilt_max_rad = 0.17;       ///< |a|, |b| limit
  double thrust_tail_max_n = 27.0;  ///< |T_T| limit
};

struct AttitudeMeasurement {
  Vec3 euler_rad = Vec3::Zero();
  Vec3 omega_body_radps = Vec3::Zero();
};

struct AttitudeCommand {
  Vec3 euler_desired_rad = Vec3::Zero();
  Vec3 euler_rate_desired_radps = Vec3::Zero();  ///< used only with feedforward_euler_rate
  double thrust_main_n = 0.0;                    ///< T_M from the outer loop; sets A(T_M), B(T_M)
};

struct BacksteppingOutput {
  RotorInputs inputs;                       ///< T_M passed through, (a, b, T_T) from eq (13) after limits
  Vec3 torque_requested_nm = Vec3::Zero();  ///< tau of the backstepping law
  Vec3 euler_error_rad = Vec3::Zero();      ///< eta - eta_d, yaw wrapped to (-pi, pi]
  bool saturated = false;                   ///< a limit on a, b or T_T was applied
  ControlStatus status = ControlStatus::kOk;
};

/// The attitude controller. Update() never allocates or throws. A non-finite input gives kInvalidInput and the
/// safe output: hover-trim tilt and tail thrust at the commanded (or, if that is invalid, hover) main thrust.
class BacksteppingAttitude {
 public:
  BacksteppingAttitude(const HelicopterParameters& params, const BacksteppingSettings& settings);

  ControlStatus Update(const AttitudeMeasurement& measurement, const AttitudeCommand& command,
                       BacksteppingOutput* output) const noexcept;

  /// Lyapunov functions of Section IV at a state (for tests and diagnostics).
  double W1(const Vec3& euler_error_rad) const;
  double W2(const AttitudeMeasurement& measurement, const AttitudeCommand& command) const;

  const BacksteppingSettings& settings() const { return settings_; }

 private:
  HelicopterParameters params_;
  BacksteppingSettings settings_;
  RotorInputs safe_inputs_;  // hover trim of the paper plant, computed at construction
};

}  // namespace helitrack
