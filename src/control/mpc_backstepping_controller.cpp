#include "helitrack/control/mpc_backstepping_controller.hpp"

#include <cmath>

#include "helitrack/math/rotation.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

ControlStatus Worse(ControlStatus a, ControlStatus b) { return static_cast<int>(a) >= static_cast<int>(b) ? a : b; }

}  // namespace

std::optional<std::string> ValidateMpcBacksteppingSettings(const MpcBacksteppingSettings& s) {
  if (!(std::isfinite(s.inner_sample_time_s) && s.inner_sample_time_s > 0.0))
    return FieldError("inner_sample_time_s", "positive", s.inner_sample_time_s);
  if (!(std::isfinite(s.outer.sample_time_s) && s.outer.sample_time_s > 0.0))
    return FieldError("outer.sample_time_s", "positive", s.outer.sample_time_s);
  if (IntegerPeriodRatio(s.outer.sample_time_s, s.inner_sample_time_s) == 0) {
    return FieldError("outer.sample_time_s", "a whole multiple of inner_sample_time_s (" + FormatNumber(s.inner_sample_time_s) + " s)",
                      s.outer.sample_time_s);
  }
  if (const auto error = ValidateDisturbanceObserverSettings(s.disturbance_observer, s.inner_sample_time_s))
    return "disturbance_observer." + *error;
  return std::nullopt;
}

MpcBacksteppingController::MpcBacksteppingController(const HelicopterParameters& params,
                                                     const MpcBacksteppingSettings& settings)
    : params_(params),
      settings_(settings),
      outer_(params, settings.outer),
      inner_(params, settings.inner),
      observer_(params, settings.disturbance_observer, settings.inner_sample_time_s),
      inner_steps_per_outer_(static_cast<int>(
          std::max(1L, IntegerPeriodRatio(settings.outer.sample_time_s, settings.inner_sample_time_s)))) {
  Reset();
}

void MpcBacksteppingController::Reset() noexcept {
  outer_.Reset();
  observer_.Reset();
  applied_thrust_n_ = 0.0;
  applied_thrust_direction_ned_ = Vec3::UnitZ();
  has_applied_command_ = false;
  step_count_ = 0;
  outer_updates_ = 0;
  inner_updates_ = 0;
  outer_command_ = OuterLoopCommand{};
  outer_command_.thrust_main_n = params_.WeightN();
  previous_euler_desired_.setZero();
  euler_desired_rate_.setZero();
  has_previous_ = false;
}

ControlStatus MpcBacksteppingController::Step(const Measurement& m, const ReferenceSample& reference,
                                              ControllerOutput* output) noexcept {
  if (settings_.offset_free) {
    // At the inner rate: every velocity sample is used and the model input is exactly what was sent over the last
    // period (the thrust changes each inner step through the inner loop's pass-through and limits).
    observer_.Update(m.velocity_ned_mps, applied_thrust_n_, applied_thrust_direction_ned_, has_applied_command_);
  }
  ControlStatus outer_status = outer_command_.status;
  if (step_count_ % inner_steps_per_outer_ == 0) {
    ++outer_updates_;
    const TranslationalMeasurement translational{m.position_ned_m, m.velocity_ned_mps, m.euler_rad};
    if (settings_.offset_free) {
      // d_hat as a known input of (14): the feed-forward T_Mr R(eta_r) e3 = m (g e3 - (a_r - d_hat)) cancels it, and
      // the deviation model the MPC predicts is unchanged (docs/offset-free.md).
      ReferenceSample compensated = reference;
      compensated.acceleration_ned_mps2 -= observer_.estimate_mps2();
      outer_status = outer_.Update(translational, compensated, &outer_command_);
    } else {
      outer_status = outer_.Update(translational, reference, &outer_command_);
    }
    // eta_d_dot for the optional feed-forward: backward difference of the held attitude command, yaw unwrapped.
    if (has_previous_ && IsUsable(outer_status)) {
      Vec3 delta = outer_command_.euler_desired_rad - previous_euler_desired_;
      delta.z() = WrapAngle(delta.z());
      euler_desired_rate_ = delta / settings_.outer.sample_time_s;
      euler_desired_rate_.z() = outer_command_.yaw_rate_desired_radps;
    } else {
      euler_desired_rate_ = Vec3(0.0, 0.0, outer_command_.yaw_rate_desired_radps);
    }
    previous_euler_desired_ = outer_command_.euler_desired_rad;
    has_previous_ = IsUsable(outer_status);
  }
  ++step_count_;

  AttitudeMeasurement attitude;
  attitude.euler_rad = m.euler_rad;
  attitude.omega_body_radps = m.omega_body_radps;
  AttitudeCommand command;
  command.euler_desired_rad = outer_command_.euler_desired_rad;
  command.euler_rate_desired_radps = euler_desired_rate_;
  // psi_d at the inner rate: the reference's yaw rather than the one held since the last outer sample, so a yawing
  // reference (orbit, pirouette) is not a 10 Hz staircase for the tail rotor. The MPC's roll/pitch were extracted
  // at the held psi_d (eq 16); the rotation between the two is psi_d_dot times less than one outer period.
  if (std::isfinite(reference.yaw_rad) && std::isfinite(reference.yaw_rate_radps) && IsUsable(outer_status)) {
    command.euler_desired_rad.z() = reference.yaw_rad;
    command.euler_rate_desired_radps.z() = reference.yaw_rate_radps;
  }
  command.thrust_main_n = outer_command_.thrust_main_n;
  // The outer/inner interface's injection point (zero unless a closed loop injects there): added after the
  // reference's yaw so that it offsets the command the inner loop tracks, whatever its source.
  const InnerLoopCommandOffset& offset = inner_loop_command_offset();
  command.euler_desired_rad += offset.euler_rad;
  command.thrust_main_n += offset.thrust_main_n;
  BacksteppingOutput inner_output;
  const ControlStatus inner_status = inner_.Update(attitude, command, &inner_output);
  ++inner_updates_;

  output->inputs = inner_output.inputs;
  output->euler_desired_rad = command.euler_desired_rad;
  output->saturated = inner_output.saturated || outer_command_.thrust_saturated || outer_command_.tilt_saturated;
  ControlStatus status = Worse(outer_status, inner_status);
  if (status == ControlStatus::kOk && output->saturated) status = ControlStatus::kSaturated;
  output->status = status;
  // Realised command for the observer: the main thrust sent and the thrust direction R(eta_d) e3 of the attitude
  // the inner loop is tracking (after the tilt limit). A safe output is not modelled: the observer re-synchronises.
  has_applied_command_ = IsUsable(status);
  if (has_applied_command_) {
    applied_thrust_n_ = output->inputs.thrust_main_n;
    applied_thrust_direction_ned_ = RotationBodyToNed(outer_command_.euler_desired_rad + offset.euler_rad).col(2);
  }
  return status;
}

// The continuous state in a fixed order: held attitude command (3), thrust (1) and yaw rate (1), previous attitude
// command (3) and its backward difference (3), the observer's v_hat (3) and d_hat (3), its model input: thrust (1)
// and direction (3).
void MpcBacksteppingController::ReadContinuousState(std::span<double> state) const {
  Eigen::Map<Eigen::Matrix<double, kContinuousStateSize, 1>> x(state.data());
  x << outer_command_.euler_desired_rad, outer_command_.thrust_main_n, outer_command_.yaw_rate_desired_radps,
      previous_euler_desired_, euler_desired_rate_, observer_.velocity_estimate_mps(), observer_.estimate_mps2(),
      applied_thrust_n_, applied_thrust_direction_ned_;
}

void MpcBacksteppingController::WriteContinuousState(std::span<const double> state) noexcept {
  const Eigen::Map<const Eigen::Matrix<double, kContinuousStateSize, 1>> x(state.data());
  outer_command_.euler_desired_rad = x.segment<3>(0);
  outer_command_.thrust_main_n = x[3];
  outer_command_.yaw_rate_desired_radps = x[4];
  previous_euler_desired_ = x.segment<3>(5);
  euler_desired_rate_ = x.segment<3>(8);
  observer_.SetEstimates(x.segment<3>(11), x.segment<3>(14));
  applied_thrust_n_ = x[17];
  applied_thrust_direction_ned_ = x.segment<3>(18);
}

}  // namespace helitrack
