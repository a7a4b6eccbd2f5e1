#pragma once
// Private to src/model: the plant's right-hand side, eqs (1)-(4) with the rotor force and torque of eqs (7)-(12) and
// the optional servo, flapping and drag dynamics (docs/plant-fidelity.md), written once over the scalar type. The
// double instantiation is what every flight integrates (plant_derivative.cpp, actuators.cpp, fuselage_drag.cpp);
// the forward-mode AutoDiff one gives the exact Jacobians of the same expressions (plant_jacobian.cpp).
#include <type_traits>

#include "helitrack/math/rotation.hpp"
#include "helitrack/model/actuators.hpp"
#include "helitrack/model/disturbance.hpp"
#include "helitrack/model/plant_state.hpp"
#include "rotor_trig.hpp"

namespace helitrack::model_detail {

// v clamped to [lower, upper] element-wise, as v.cwiseMax(lower).cwiseMin(upper) does for double.
template <typename Scalar>
InputsOf<Scalar> ClampToLimits(const InputsOf<Scalar>& v, const ServoLimits& limits) {
  InputsOf<Scalar> clamped;
  for (int i = 0; i < 4; ++i) {
    const Scalar lower(limits.lower[i]), upper(limits.upper[i]);
    const Scalar above = v[i] < lower ? lower : v[i];
    clamped[i] = upper < above ? upper : above;
  }
  return clamped;
}

inline Vec4 ServoRateLimits(const PlantDynamicsParameters& f) {
  return Vec4(f.servo_rate_limit_thrust_main_nps, f.servo_rate_limit_thrust_tail_nps, f.servo_rate_limit_tilt_radps,
              f.servo_rate_limit_tilt_radps);
}

// The (a, b) command the flapping follows: the servo output with servo_dynamics, else the command itself.
template <typename Scalar>
Vec2Of<Scalar> FlapCommand(const InputsOf<Scalar>& servo_output) {
  return Vec2Of<Scalar>(servo_output[kServoTiltLon], servo_output[kServoTiltLat]);
}

// What reaches the rotor: the servo positions (servo_dynamics) and the flapping states (rotor_flapping) replace
// the commands they follow.
template <typename Scalar>
InputsOf<Scalar> RealisedInputs(const HelicopterParameters& p, const PlantOptions& o, const PlantStateOf<Scalar>& x,
                                const InputsOf<Scalar>& commands) {
  InputsOf<Scalar> realised = commands;
  // The stop holds the position inside the limits; the clamp removes an integrator's overshoot past the stop.
  if (o.servo_dynamics) realised = ClampToLimits(x.servo_position, ComputeServoLimits(p));
  if (o.rotor_flapping) {
    realised[kServoTiltLon] = x.flap_rad[0];
    realised[kServoTiltLat] = x.flap_rad[1];
  }
  return realised;
}

// Fuselage drag -1/2 rho S_i v_i |v|, v = R(eta)^T (V - wind_air) (Gavrilets).
template <typename Scalar>
Vec3Of<Scalar> FuselageDragBody(const PlantDynamicsParameters& f, const PlantStateOf<Scalar>& x,
                                const Disturbance& d) {
  // V is the velocity relative to the kinematic wind; the drag sees only the air velocity that does not carry
  // the vehicle (Disturbance::wind_air_ned_mps).
  const Vec3Of<Scalar> v_rel_body = RotationBodyToNedOf(EulerTrigOf<Scalar>(x.euler_rad)).transpose() *
                                    (x.velocity_ned_mps - d.wind_air_ned_mps.cast<Scalar>());
  if constexpr (!std::is_same_v<Scalar, double>) {
    // |v| has no derivative at v = 0, where the drag, quadratic in v, has a zero one.
    if (v_rel_body.squaredNorm() == Scalar(0.0)) return Vec3Of<Scalar>::Zero();
  }
  return (-0.5 * f.air_density_kgpm3 * v_rel_body.norm()) * f.drag_area_m2.cast<Scalar>().cwiseProduct(v_rel_body);
}

template <typename Scalar>
void SetActuatorDerivatives(const HelicopterParameters& p, const PlantOptions& options, const PlantStateOf<Scalar>& x,
                            const InputsOf<Scalar>& commands, PlantStateOf<Scalar>* dx) {
  const PlantDynamicsParameters& f = options.dynamics;
  InputsOf<Scalar> servo_output = commands;
  if (options.servo_dynamics) {
    // Second order y'' = omega_n^2 (c - y) - 2 zeta omega_n y' toward the position-limited command, with the rate
    // state held at the rate limit (no wind-up) and a hard stop at the position limits.
    const ServoLimits limits = ComputeServoLimits(p);
    const Vec4 rate_limit = ServoRateLimits(f);
    const InputsOf<Scalar> target = ClampToLimits(servo_output, limits);
    const double wn = f.servo_natural_frequency_radps;
    const Scalar zero(0.0);
    for (int i = 0; i < 4; ++i) {
      const Scalar y = x.servo_position[i], v = x.servo_rate[i];
      const Scalar rate_max(rate_limit[i]), rate_min(-rate_limit[i]);
      Scalar v_dot = wn * wn * (target[i] - y) - 2.0 * f.servo_damping_ratio * wn * v;
      if ((v >= rate_max && v_dot > zero) || (v <= rate_min && v_dot < zero)) v_dot = zero;
      // std::clamp(v, rate_min, rate_max), spelt out for any scalar.
      Scalar y_dot = v < rate_min ? rate_min : (rate_max < v ? rate_max : v);
      if ((y >= Scalar(limits.upper[i]) && y_dot > zero) || (y <= Scalar(limits.lower[i]) && y_dot < zero)) {
        y_dot = zero;
      }
      dx->servo_position[i] = y_dot;
      dx->servo_rate[i] = v_dot;
    }
    servo_output = ClampToLimits(x.servo_position, limits);
  }
  if (options.rotor_flapping) {
    // First-order tip-path plane (Gavrilets): tau_e a' = a_c - a, tau_e b' = b_c - b (+ body-rate lag terms).
    dx->flap_rad = (FlapCommand(servo_output) - x.flap_rad) / f.flapping_time_constant_s;
    if (options.flapping_rate_coupling) {
      dx->flap_rad -= Vec2Of<Scalar>(x.omega_body_radps.y(), x.omega_body_radps.x());
    }
  }
}

// Time derivative of the plant state, eqs (1)-(4), plus the actuator states of the enabled options.
template <typename Scalar>
PlantStateOf<Scalar> PlantDerivative(const HelicopterParameters& p, const PlantOptions& options,
                                     const PlantStateOf<Scalar>& x, const InputsOf<Scalar>& commands,
                                     const Disturbance& d) {
  PlantStateOf<Scalar> dx;  // actuator states of disabled options keep a zero derivative
  const InputsOf<Scalar> u = RealisedInputs(p, options, x, commands);
  // Each sine and cosine once: this runs four times per RK4 step.
  const EulerTrigOf<Scalar> euler(x.euler_rad);
  const TiltTrigOf<Scalar> tilt(u);
  const Mat3Of<Scalar> body_to_ned = RotationBodyToNedOf(euler);
  const Vec3Of<Scalar> inertia = p.inertia_diag_kgm2.cast<Scalar>();
  const Vec3Of<Scalar> angular_momentum = inertia.cwiseProduct(x.omega_body_radps);
  const Vec3Of<Scalar> torque = BodyTorque(p, u, tilt) + d.torque_body_nm.cast<Scalar>();

  // eq (1) with the wind read as a kinematic velocity (docs/conventions.md, erratum 7).
  dx.position_ned_m = x.velocity_ned_mps + d.wind_kinematic_ned_mps.cast<Scalar>();
  // eq (2) with f^b of (9)/(10): R (rotor force) + R R' m g e3 = R (rotor force) + m g e3.
  dx.velocity_ned_mps = (body_to_ned * (RotorForceBody(options.force_model, u, tilt) + d.force_body_n.cast<Scalar>()) +
                         d.force_ned_n.cast<Scalar>()) /
                        p.mass_kg;
  dx.velocity_ned_mps.z() += Scalar(p.gravity_mps2);
  if (options.fuselage_drag) {
    dx.velocity_ned_mps += body_to_ned * FuselageDragBody(options.dynamics, x, d) / p.mass_kg;
  }
  dx.euler_rad = EulerRateMatrixOf(euler) * x.omega_body_radps;  // eq (3)
  dx.omega_body_radps = (-x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);  // eq (4)

  SetActuatorDerivatives(p, options, x, commands, &dx);
  return dx;
}

}  // namespace helitrack::model_detail
