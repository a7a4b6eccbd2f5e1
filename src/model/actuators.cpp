#include "helitrack/model/actuators.hpp"

#include "plant_equations.hpp"

namespace helitrack {

using model_detail::ClampToLimits;
using model_detail::FlapCommand;

ServoLimits ComputeServoLimits(const HelicopterParameters& p) {
  ServoLimits limits;
  limits.lower = Vec4(0.0, -p.thrust_tail_max_n, -p.tilt_max_rad, -p.tilt_max_rad);
  limits.upper = Vec4(p.thrust_main_max_n, p.thrust_tail_max_n, p.tilt_max_rad, p.tilt_max_rad);
  return limits;
}

RotorInputs RealisedRotorInputs(const HelicopterParameters& p, const PlantOptions& o, const PlantState& x,
                                const RotorInputs& commands) {
  return RotorInputsFromVector(model_detail::RealisedInputs(p, o, x, RotorInputsAsVector(commands)));
}

PlantState InitializeActuatorsAtTrim(const HelicopterParameters& p, const PlantOptions& o, const PlantState& state,
                                     const RotorInputs& commands) {
  PlantState x = state;
  Vec4 servo_output = RotorInputsAsVector(commands);
  if (o.servo_dynamics) {
    const ServoLimits limits = ComputeServoLimits(p);
    servo_output = ClampToLimits(servo_output, limits);
    x.servo_position = servo_output;
    x.servo_rate = Vec4::Zero();
  }
  if (o.rotor_flapping) {
    x.flap_rad = FlapCommand(servo_output);
    if (o.flapping_rate_coupling) {
      // Steady state of a' = -q + (a_c - a)/tau_e, b' = -p + (b_c - b)/tau_e.
      const double tau = o.dynamics.flapping_time_constant_s;
      x.flap_rad -= tau * Vec2(x.omega_body_radps.y(), x.omega_body_radps.x());
    }
  }
  return x;
}

void SetActuatorDerivatives(const HelicopterParameters& p, const PlantOptions& options, const PlantState& x,
                            const RotorInputs& commands, PlantState* dx) {
  model_detail::SetActuatorDerivatives(p, options, x, RotorInputsAsVector(commands), dx);
}

}  // namespace helitrack
