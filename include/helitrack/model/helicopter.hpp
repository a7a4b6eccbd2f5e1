#pragma once
// The nonlinear 6-DOF helicopter of Section II, eqs (1)-(13), as pure functions of (parameters, state, input,
// disturbance). Frames: NED inertial, body x forward / y right / z down. Units SI, angles in radians.
#include <optional>
#include <string>

#include "helitrack/math/types.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack {

/// Rotor inputs U = (T_M, T_T, a, b) of Section II.
struct RotorInputs {
  double thrust_main_n = 0.0;  ///< T_M, main-rotor thrust magnitude, >= 0 [N]
  double thrust_tail_n = 0.0;  ///< T_T, tail-rotor thrust, positive pushes toward body -y, eq (8) [N]
  double tilt_lon_rad = 0.0;   ///< a, longitudinal tip-path-plane tilt [rad]
  double tilt_lat_rad = 0.0;   ///< b, lateral tip-path-plane tilt [rad]
};

/// Force model of the translational dynamics.
enum class ForceModel {
  kPaper,  ///< eq (10): thrust along body -z only (tail-rotor and flapping side forces neglected / matched)
  kFull,   ///< eq (9) with the exact trigonometry of eq (7): every rotor force component
};

/// Vehicle numbers of the higher-fidelity plant (beyond the paper; docs/plant-fidelity.md). Defaults: Gavrilets'
/// MIT X-Cell 60 (../shared/notes/model-notes.md) except where a field says otherwise. Validate with
/// ValidateDynamicsParameters.
struct PlantDynamicsParameters {
  /// tau_e: effective rotor flapping time constant, first-order lag of the tip-path plane (Gavrilets) [s].
  double flapping_time_constant_s = 0.1;
  /// omega_n of the second-order servo y'' = omega_n^2 (c - y) - 2 zeta omega_n y' (Gavrilets) [rad/s].
  double servo_natural_frequency_radps = 36.0;
  double servo_damping_ratio = 0.5;  ///< zeta of the servo (Gavrilets) [-]
  // Servo slew-rate limits, per channel. Assumed (not in Gavrilets): each channel crosses its whole position range
  // (the HelicopterParameters limits) in about 0.2 s, a hobby servo of ~0.1 s per 60 deg over a +-60 deg throw.
  double servo_rate_limit_thrust_main_nps = 1000.0;  ///< |dT_M/dt| max; 201.1 N / 0.2 s [N/s]
  double servo_rate_limit_thrust_tail_nps = 270.0;   ///< |dT_T/dt| max; 2 * 27 N / 0.2 s [N/s]
  double servo_rate_limit_tilt_radps = 1.7;          ///< |da/dt|, |db/dt| max; 2 * 0.17 rad / 0.2 s [rad/s]
  /// Fuselage drag areas (S_x, S_y, S_z) along the body axes (Gavrilets) [m^2].
  Vec3 drag_area_m2 = Vec3(0.1, 0.22, 0.15);
  /// rho: air density; ISA sea level (Gavrilets' value is not in the notes) [kg/m^3].
  double air_density_kgpm3 = 1.225;
};

/// Optional plant dynamics beyond the rigid body. Every option off (the default) reproduces the paper's plant
/// bit for bit. Channel chain when on: command -> servo (position/rate limited) -> rotor flapping (a, b) -> physics.
struct PlantOptions {
  ForceModel force_model = ForceModel::kPaper;
  /// Realised tilts (a, b) = PlantState::flap_rad follow their command with the first-order lag tau_e.
  bool rotor_flapping = false;
  /// Adds Gavrilets' body-rate terms to the flapping: a' = -q + (a_c - a)/tau_e, b' = -p + (b_c - b)/tau_e (the
  /// tip-path plane lags the fuselage's rotation: rotor pitch/roll damping). Only with rotor_flapping.
  bool flapping_rate_coupling = false;
  /// Each commanded channel (T_M, T_T, a, b) passes through a second-order servo with rate and position limits.
  /// The servos move blade pitch, abstracted here as the commanded thrust/tilt channels.
  bool servo_dynamics = false;
  /// Fuselage drag -1/2 rho S_i v_rel_i |v_rel| in body axes, v_rel = V - Disturbance::wind_air_ned_mps.
  bool fuselage_drag = false;
  PlantDynamicsParameters dynamics{};
};

/// Returns a one-line message naming the first non-physical field (e.g. "dynamics.servo_damping_ratio must be
/// positive, got 0"), or nothing when every field is valid. Fields are validated whether or not their option is on.
std::optional<std::string> ValidateDynamicsParameters(const PlantDynamicsParameters& dynamics);

/// Servo channel order of the Vec4 actuator states: the order of RotorInputs.
enum ServoChannel : int { kServoThrustMain = 0, kServoThrustTail = 1, kServoTiltLon = 2, kServoTiltLat = 3 };

/// Plant state. `velocity_ned_mps` is V of eqs (1)-(2): with a kinematic wind the ground velocity is V + V_wind.
/// The actuator states are used only when their PlantOptions flag is on; otherwise their derivative is zero.
struct PlantState {
  Vec3 position_ned_m = Vec3::Zero();    ///< P
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< V
  Vec3 euler_rad = Vec3::Zero();         ///< eta = (phi, theta, psi)
  Vec3 omega_body_radps = Vec3::Zero();  ///< omega^b = (p, q, r)
  Vec2 flap_rad = Vec2::Zero();          ///< realised tip-path-plane tilts (a, b) (rotor_flapping) [rad]
  /// Servo positions in ServoChannel order (T_M [N], T_T [N], a [rad], b [rad]) (servo_dynamics).
  Vec4 servo_position = Vec4::Zero();
  /// Internal servo rate states, same order and units per second; the position moves at this rate clamped to the
  /// rate limit (servo_dynamics).
  Vec4 servo_rate = Vec4::Zero();

  [[nodiscard]] bool AllFinite() const;
};

PlantState operator+(const PlantState& x, const PlantState& y);
PlantState operator*(double s, const PlantState& x);

/// External disturbances acting on the plant.
struct Disturbance {
  /// Wind velocity added to the position kinematics, Pdot = V + V_wind (notes item 7, the paper's gust) [m/s].
  Vec3 wind_kinematic_ned_mps = Vec3::Zero();
  /// Air velocity over ground that acts only through the fuselage drag (PlantOptions::fuselage_drag), not the
  /// kinematics: the airframe's velocity relative to the air is v_rel = V - wind_air. V is already relative to the
  /// kinematic wind, so the kinematic wind itself causes no drag (docs/plant-fidelity.md) [m/s].
  Vec3 wind_air_ned_mps = Vec3::Zero();
  Vec3 force_ned_n = Vec3::Zero();     ///< additional force in NED (e.g. drag, a test side force) [N]
  Vec3 torque_body_nm = Vec3::Zero();  ///< additional body torque [N m]
};

/// Q_M = C^M T_M^1.5 + D^M, eq (12): main-rotor reaction torque [N m]. Thrust below zero is treated as zero.
double MainRotorReactionTorque(const HelicopterParameters& params, double thrust_main_n);

/// Main-rotor thrust vector in the body frame, eq (7) with exact trigonometry [N].
Vec3 MainRotorThrustBody(const RotorInputs& inputs);

/// Body-frame force f^b including gravity: eq (10) (kPaper) or eq (9) (kFull) [N].
Vec3 BodyForce(const HelicopterParameters& params, ForceModel model, const Vec3& euler_rad,
               const RotorInputs& inputs);

/// Body torque tau^b of eqs (11)-(12) with exact trigonometry: hub moment + h_M x T_M + h_T x T_T [N m].
Vec3 BodyTorque(const HelicopterParameters& params, const RotorInputs& inputs);

/// The affine torque-to-input map of eq (13), tau = A(T_M) v_c + B(T_M) with v_c = (a, b, T_T): the first-order
/// expansion of eqs (11)-(12) in the tilt angles at thrust T_M. A is invertible for every T_M (det A =
/// -x_t (-(Q_M^2) - (c_m - z_m T_M)^2) when x_m = y_m = 0).
struct TorqueInputMap {
  Mat3 a;  ///< A(T_M) [N m/rad, N m/rad, m]
  Vec3 b;  ///< B(T_M) [N m]
};
TorqueInputMap ComputeTorqueInputMap(const HelicopterParameters& params, double thrust_main_n);

/// Position limits of the servo channels in ServoChannel order: T_M in [0, thrust_main_max_n], |T_T| <=
/// thrust_tail_max_n, |a|, |b| <= tilt_max_rad.
struct ServoLimits {
  Vec4 lower;
  Vec4 upper;
};
ServoLimits ComputeServoLimits(const HelicopterParameters& params);

/// The rotor inputs the physics sees: servo output (clamped to its position limits) when servo_dynamics is on, else
/// the command; then (a, b) = flap_rad when rotor_flapping is on. Every option off returns `commands` unchanged.
RotorInputs RealisedRotorInputs(const HelicopterParameters& params, const PlantOptions& options,
                                const PlantState& state, const RotorInputs& commands);

/// `state` with its actuator states at the steady state of constant `commands` at the state's body rates: servo
/// position = the command clamped to the limits, servo rate = 0, flap = the flap command (servo output or command)
/// minus tau_e (q, p) with flapping_rate_coupling. At a trim this makes the whole plant an equilibrium. Options that
/// are off leave their states untouched.
PlantState InitializeActuatorsAtTrim(const HelicopterParameters& params, const PlantOptions& options,
                                     const PlantState& state, const RotorInputs& commands);

/// Fuselage drag in body axes, -1/2 rho S_i v_i |v| with v = R(eta)^T (V - wind_air) (Gavrilets) [N].
Vec3 FuselageDragBody(const PlantDynamicsParameters& dynamics, const PlantState& state, const Disturbance& disturbance);

/// Time derivative of the plant state, eqs (1)-(4), plus the actuator states of the enabled options. The rotor
/// force and torque use RealisedRotorInputs, not the commands.
PlantState PlantDerivative(const HelicopterParameters& params, const PlantOptions& options, const PlantState& state,
                           const RotorInputs& commands, const Disturbance& disturbance);

/// Ground velocity Pdot = V + V_wind, what a GPS/INS measures [m/s].
inline Vec3 GroundVelocity(const PlantState& state, const Disturbance& disturbance) {
  return state.velocity_ned_mps + disturbance.wind_kinematic_ned_mps;
}

}  // namespace helitrack
