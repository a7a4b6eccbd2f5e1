#include "helitrack/control/disturbance_observer.hpp"

#include <cmath>
#include <stdexcept>

#include "helitrack/math/validation.hpp"

namespace helitrack {

std::optional<std::string> ValidateDisturbanceObserverSettings(const DisturbanceObserverSettings& s,
                                                               double sample_time_s) {
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s))
    return FieldError("the observer's sample time", "positive", sample_time_s);
  if (!(s.bandwidth_radps > 0.0) || !(s.bandwidth_radps * sample_time_s < kPi)) {
    return FieldError("bandwidth_radps", "in (0, pi / sample time = " + FormatNumber(kPi / sample_time_s) + ")", s.bandwidth_radps);
  }
  if (!(s.limit_mps2 > 0.0) || !std::isfinite(s.limit_mps2)) return FieldError("limit_mps2", "positive", s.limit_mps2);
  return std::nullopt;
}

TranslationalDisturbanceObserver::TranslationalDisturbanceObserver(const HelicopterParameters& params,
                                                                   const DisturbanceObserverSettings& settings,
                                                                   double sample_time_s)
    : mass_kg_(params.mass_kg), gravity_mps2_(params.gravity_mps2), settings_(settings), sample_time_s_(sample_time_s) {
  if (const auto error = ValidateDisturbanceObserverSettings(settings, sample_time_s))
    throw std::invalid_argument(*error);
  if (!(mass_kg_ > 0.0)) throw std::invalid_argument("mass_kg must be positive");
  const double pole = std::exp(-settings.bandwidth_radps * sample_time_s);
  gain_velocity_ = 1.0 - pole * pole;                                 // det = p^2
  gain_disturbance_ = (1.0 - pole) * (1.0 - pole) / sample_time_s;    // trace = 2 p
  Reset();
}

void TranslationalDisturbanceObserver::Reset() noexcept {
  velocity_.setZero();
  disturbance_.setZero();
  initialised_ = false;
  limited_ = false;
}

ControlStatus TranslationalDisturbanceObserver::Update(const Vec3& velocity_ned_mps, double thrust_n,
                                                       const Vec3& thrust_direction_ned, bool command_valid) noexcept {
  if (!velocity_ned_mps.allFinite()) return ControlStatus::kInvalidInput;
  if (!initialised_ || !command_valid) {
    velocity_ = velocity_ned_mps;
    initialised_ = true;
    return limited_ ? ControlStatus::kSaturated : ControlStatus::kOk;
  }
  if (!std::isfinite(thrust_n) || !thrust_direction_ned.allFinite()) return ControlStatus::kInvalidInput;
  // Model (14): the acceleration the realised command gives without disturbance.
  const Vec3 accel_command = Vec3(0.0, 0.0, gravity_mps2_) - (thrust_n / mass_kg_) * thrust_direction_ned;
  const Vec3 velocity_predicted = velocity_ + sample_time_s_ * (accel_command + disturbance_);
  const Vec3 innovation = velocity_ned_mps - velocity_predicted;
  velocity_ = velocity_predicted + gain_velocity_ * innovation;
  disturbance_ += gain_disturbance_ * innovation;
  limited_ = false;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(disturbance_[i]) > settings_.limit_mps2) {
      disturbance_[i] = std::copysign(settings_.limit_mps2, disturbance_[i]);
      // The part of the innovation a clipped d_hat cannot absorb is not stored in v_hat either (no wind-up of the
      // velocity estimate): the axis restarts from the measurement, as from a fresh start with d_hat at the limit.
      velocity_[i] = velocity_ned_mps[i];
      limited_ = true;
    }
  }
  return limited_ ? ControlStatus::kSaturated : ControlStatus::kOk;
}

}  // namespace helitrack
