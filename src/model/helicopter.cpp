#include "helitrack/model/helicopter.hpp"
#include "helitrack/math/validation.hpp"

#include <algorithm>
#include <cmath>

#include "helitrack/math/rotation.hpp"

namespace helitrack {

namespace {


Vec4 AsVec4(const RotorInputs& u) { return Vec4(u.thrust_main_n, u.thrust_tail_n, u.tilt_lon_rad, u.tilt_lat_rad); }

RotorInputs AsRotorInputs(const Vec4& v) { return RotorInputs{v[0], v[1], v[2], v[3]}; }

Vec4 Clamp(const Vec4& v, const Vec4& lower, const Vec4& upper) { return v.cwiseMax(lower).cwiseMin(upper); }

Vec4 ServoRateLimits(const PlantDynamicsParameters& f) {
  return Vec4(f.servo_rate_limit_thrust_main_nps, f.servo_rate_limit_thrust_tail_nps, f.servo_rate_limit_tilt_radps,
              f.servo_rate_limit_tilt_radps);
}

/// The (a, b) command the flapping follows: the servo output with servo_dynamics, else the command itself.
Vec2 FlapCommand(const Vec4& servo_output) { return Vec2(servo_output[kServoTiltLon], servo_output[kServoTiltLat]); }

}  // namespace

std::optional<std::string> ValidateDynamicsParameters(const PlantDynamicsParameters& f) {
  // Field names relative to the struct, as the scenario file writes them under plant.dynamics.
  const ScalarRule scalars[] = {
      {"flapping_time_constant_s", f.flapping_time_constant_s, true},
      {"servo_natural_frequency_radps", f.servo_natural_frequency_radps, true},
      {"servo_damping_ratio", f.servo_damping_ratio, true},
      {"servo_rate_limit_thrust_main_nps", f.servo_rate_limit_thrust_main_nps, true},
      {"servo_rate_limit_thrust_tail_nps", f.servo_rate_limit_thrust_tail_nps, true},
      {"servo_rate_limit_tilt_radps", f.servo_rate_limit_tilt_radps, true},
      {"drag_area_m2[0]", f.drag_area_m2.x(), false},
      {"drag_area_m2[1]", f.drag_area_m2.y(), false},
      {"drag_area_m2[2]", f.drag_area_m2.z(), false},
      {"air_density_kgpm3", f.air_density_kgpm3, true},
  };
  if (auto error = CheckScalars(scalars)) return error;
  return std::nullopt;
}

bool PlantState::AllFinite() const {
  return position_ned_m.allFinite() && velocity_ned_mps.allFinite() && euler_rad.allFinite() &&
         omega_body_radps.allFinite() && flap_rad.allFinite() && servo_position.allFinite() &&
         servo_rate.allFinite();
}

PlantState operator+(const PlantState& x, const PlantState& y) {
  PlantState s;
  s.position_ned_m = x.position_ned_m + y.position_ned_m;
  s.velocity_ned_mps = x.velocity_ned_mps + y.velocity_ned_mps;
  s.euler_rad = x.euler_rad + y.euler_rad;
  s.omega_body_radps = x.omega_body_radps + y.omega_body_radps;
  s.flap_rad = x.flap_rad + y.flap_rad;
  s.servo_position = x.servo_position + y.servo_position;
  s.servo_rate = x.servo_rate + y.servo_rate;
  return s;
}

PlantState operator*(double k, const PlantState& x) {
  PlantState s;
  s.position_ned_m = k * x.position_ned_m;
  s.velocity_ned_mps = k * x.velocity_ned_mps;
  s.euler_rad = k * x.euler_rad;
  s.omega_body_radps = k * x.omega_body_radps;
  s.flap_rad = k * x.flap_rad;
  s.servo_position = k * x.servo_position;
  s.servo_rate = k * x.servo_rate;
  return s;
}

double MainRotorReactionTorque(const HelicopterParameters& p, double thrust_main_n) {
  const double t = std::max(thrust_main_n, 0.0);
  return p.rotor_torque_coeff_m_per_sqrt_n * t * std::sqrt(t) + p.rotor_torque_offset_nm;
}

namespace {

// Sines and cosines of the rotor tilts, computed once per evaluation and shared by force and torque.
struct TiltTrig {
  double sa, ca, sb, cb;
  explicit TiltTrig(const RotorInputs& u)
      : sa(std::sin(u.tilt_lon_rad)), ca(std::cos(u.tilt_lon_rad)), sb(std::sin(u.tilt_lat_rad)),
        cb(std::cos(u.tilt_lat_rad)) {}
};

Vec3 MainRotorThrustBody(double thrust_main_n, const TiltTrig& t) {
  return thrust_main_n * Vec3(-t.sa * t.cb, t.ca * t.sb, -t.ca * t.cb);  // eq (7)
}

// Rotor force in the body frame, without gravity: eq (10) or eqs (7)-(9).
Vec3 RotorForceBody(ForceModel model, const RotorInputs& u, const TiltTrig& t) {
  if (model == ForceModel::kPaper) return Vec3(0.0, 0.0, -u.thrust_main_n);
  return MainRotorThrustBody(u.thrust_main_n, t) + Vec3(0.0, -u.thrust_tail_n, 0.0);
}

Vec3 BodyTorque(const HelicopterParameters& p, const RotorInputs& u, const TiltTrig& t) {
  const double q_m = MainRotorReactionTorque(p, u.thrust_main_n);
  const double c_m = p.hub_stiffness_nm_per_rad;
  // eq (12): hub moment tau_M = (R_M, M_M, N_M).
  const Vec3 hub(c_m * u.tilt_lat_rad - q_m * t.sa * t.cb, c_m * u.tilt_lon_rad + q_m * t.sb * t.ca,
                 -q_m * t.ca * t.cb);
  // eq (11): tau = tau_M + h_M x T_M + h_T x T_T.
  const Vec3 tail_thrust(0.0, -u.thrust_tail_n, 0.0);  // eq (8)
  return hub + p.main_rotor_hub_m.cross(MainRotorThrustBody(u.thrust_main_n, t)) +
         p.tail_rotor_hub_m.cross(tail_thrust);
}

}  // namespace

Vec3 MainRotorThrustBody(const RotorInputs& u) { return MainRotorThrustBody(u.thrust_main_n, TiltTrig(u)); }

Vec3 BodyForce(const HelicopterParameters& p, ForceModel model, const Vec3& euler_rad, const RotorInputs& u) {
  const Vec3 gravity_body = RotationBodyToNed(euler_rad).transpose() * Vec3(0.0, 0.0, p.WeightN());
  return RotorForceBody(model, u, TiltTrig(u)) + gravity_body;  // eq (10), or eqs (8)-(9) for kFull
}

Vec3 BodyTorque(const HelicopterParameters& p, const RotorInputs& u) { return BodyTorque(p, u, TiltTrig(u)); }

TorqueInputMap ComputeTorqueInputMap(const HelicopterParameters& p, double thrust_main_n) {
  const double t = thrust_main_n;
  const double q_m = MainRotorReactionTorque(p, t);
  const double x_m = p.main_rotor_hub_m.x(), y_m = p.main_rotor_hub_m.y(), z_m = p.main_rotor_hub_m.z();
  const double x_t = p.tail_rotor_hub_m.x(), z_t = p.tail_rotor_hub_m.z();
  const double flap_gain = p.hub_stiffness_nm_per_rad - z_m * t;  // c_m - z_m T: hub stiffness + thrust moment
  TorqueInputMap map;
  // Columns: a, b, T_T. Rows: roll, pitch, yaw torque. First order in (a, b) of eqs (7), (11), (12).
  map.a << -q_m, flap_gain, z_t,  //
      flap_gain, q_m, 0.0,        //
      y_m * t, x_m * t, -x_t;
  map.b = Vec3(-y_m * t, x_m * t, -q_m);
  return map;
}

ServoLimits ComputeServoLimits(const HelicopterParameters& p) {
  ServoLimits limits;
  limits.lower = Vec4(0.0, -p.thrust_tail_max_n, -p.tilt_max_rad, -p.tilt_max_rad);
  limits.upper = Vec4(p.thrust_main_max_n, p.thrust_tail_max_n, p.tilt_max_rad, p.tilt_max_rad);
  return limits;
}

RotorInputs RealisedRotorInputs(const HelicopterParameters& p, const PlantOptions& o, const PlantState& x,
                                const RotorInputs& commands) {
  RotorInputs realised = commands;
  if (o.servo_dynamics) {
    const ServoLimits limits = ComputeServoLimits(p);
    // The stop holds the position inside the limits; the clamp removes an integrator's overshoot past the stop.
    realised = AsRotorInputs(Clamp(x.servo_position, limits.lower, limits.upper));
  }
  if (o.rotor_flapping) {
    realised.tilt_lon_rad = x.flap_rad[0];
    realised.tilt_lat_rad = x.flap_rad[1];
  }
  return realised;
}

PlantState InitializeActuatorsAtTrim(const HelicopterParameters& p, const PlantOptions& o, const PlantState& state,
                                     const RotorInputs& commands) {
  PlantState x = state;
  Vec4 servo_output = AsVec4(commands);
  if (o.servo_dynamics) {
    const ServoLimits limits = ComputeServoLimits(p);
    servo_output = Clamp(servo_output, limits.lower, limits.upper);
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

Vec3 FuselageDragBody(const PlantDynamicsParameters& f, const PlantState& x, const Disturbance& d) {
  // V is the velocity relative to the kinematic wind; the drag sees only the air velocity that does not carry
  // the vehicle (Disturbance::wind_air_ned_mps).
  const Vec3 v_rel_body = RotationBodyToNed(x.euler_rad).transpose() * (x.velocity_ned_mps - d.wind_air_ned_mps);
  return (-0.5 * f.air_density_kgpm3 * v_rel_body.norm()) * f.drag_area_m2.cwiseProduct(v_rel_body);
}

PlantState PlantDerivative(const HelicopterParameters& p, const PlantOptions& options, const PlantState& x,
                           const RotorInputs& commands, const Disturbance& d) {
  PlantState dx;  // actuator states of disabled options keep a zero derivative
  const RotorInputs u = RealisedRotorInputs(p, options, x, commands);
  // Each sine and cosine once: this runs four times per RK4 step.
  const EulerTrig euler(x.euler_rad);
  const TiltTrig tilt(u);
  const Mat3 body_to_ned = RotationBodyToNed(euler);
  const Vec3& inertia = p.inertia_diag_kgm2;
  const Vec3 angular_momentum = inertia.cwiseProduct(x.omega_body_radps);
  const Vec3 torque = BodyTorque(p, u, tilt) + d.torque_body_nm;

  dx.position_ned_m = x.velocity_ned_mps + d.wind_kinematic_ned_mps;  // eq (1), notes item 7
  // eq (2) with f^b of (9)/(10): R (rotor force) + R R' m g e3 = R (rotor force) + m g e3.
  dx.velocity_ned_mps = (body_to_ned * RotorForceBody(options.force_model, u, tilt) + d.force_ned_n) / p.mass_kg;
  dx.velocity_ned_mps.z() += p.gravity_mps2;
  if (options.fuselage_drag) {
    dx.velocity_ned_mps += body_to_ned * FuselageDragBody(options.dynamics, x, d) / p.mass_kg;
  }
  dx.euler_rad = EulerRateMatrix(euler) * x.omega_body_radps;  // eq (3)
  dx.omega_body_radps =
      (-x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);   // eq (4)

  const PlantDynamicsParameters& f = options.dynamics;
  Vec4 servo_output = AsVec4(commands);
  if (options.servo_dynamics) {
    // Second order y'' = omega_n^2 (c - y) - 2 zeta omega_n y' toward the position-limited command, with the rate
    // state held at the rate limit (no wind-up) and a hard stop at the position limits.
    const ServoLimits limits = ComputeServoLimits(p);
    const Vec4 rate_limit = ServoRateLimits(f);
    const Vec4 target = Clamp(servo_output, limits.lower, limits.upper);
    const double wn = f.servo_natural_frequency_radps;
    for (int i = 0; i < 4; ++i) {
      const double y = x.servo_position[i], v = x.servo_rate[i];
      double v_dot = wn * wn * (target[i] - y) - 2.0 * f.servo_damping_ratio * wn * v;
      if ((v >= rate_limit[i] && v_dot > 0.0) || (v <= -rate_limit[i] && v_dot < 0.0)) v_dot = 0.0;
      double y_dot = std::clamp(v, -rate_limit[i], rate_limit[i]);
      if ((y >= limits.upper[i] && y_dot > 0.0) || (y <= limits.lower[i] && y_dot < 0.0)) y_dot = 0.0;
      dx.servo_position[i] = y_dot;
      dx.servo_rate[i] = v_dot;
    }
    servo_output = Clamp(x.servo_position, limits.lower, limits.upper);
  }
  if (options.rotor_flapping) {
    // First-order tip-path plane (Gavrilets): tau_e a' = a_c - a, tau_e b' = b_c - b (+ body-rate lag terms).
    dx.flap_rad = (FlapCommand(servo_output) - x.flap_rad) / f.flapping_time_constant_s;
    if (options.flapping_rate_coupling) dx.flap_rad -= Vec2(x.omega_body_radps.y(), x.omega_body_radps.x());
  }
  return dx;
}

}  // namespace helitrack
