#pragma once
// The nonlinear 6-DOF helicopter of Section II, eqs (1)-(13), as pure functions of (parameters, state, input,
// disturbance). Frames: NED inertial, body x forward / y right / z down. Units SI, angles in radians.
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

/// Optional plant dynamics beyond the rigid body. All off reproduces the paper's plant.
struct PlantOptions {
  ForceModel force_model = ForceModel::kPaper;
};

/// Plant state. `velocity_ned_mps` is V of eqs (1)-(2): with a kinematic wind the ground velocity is V + V_wind.
struct PlantState {
  Vec3 position_ned_m = Vec3::Zero();    ///< P
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< V
  Vec3 euler_rad = Vec3::Zero();         ///< eta = (phi, theta, psi)
  Vec3 omega_body_radps = Vec3::Zero();  ///< omega^b = (p, q, r)

  [[nodiscard]] bool AllFinite() const;
};

PlantState operator+(const PlantState& x, const PlantState& y);
PlantState operator*(double s, const PlantState& x);

/// External disturbances acting on the plant.
struct Disturbance {
  /// Wind velocity added to the position kinematics, Pdot = V + V_wind (notes item 7, the paper's gust) [m/s].
  Vec3 wind_kinematic_ned_mps = Vec3::Zero();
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

/// Time derivative of the plant state, eqs (1)-(4).
PlantState PlantDerivative(const HelicopterParameters& params, const PlantOptions& options, const PlantState& state,
                           const RotorInputs& inputs, const Disturbance& disturbance);

/// Ground velocity Pdot = V + V_wind, what a GPS/INS measures [m/s].
inline Vec3 GroundVelocity(const PlantState& state, const Disturbance& disturbance) {
  return state.velocity_ned_mps + disturbance.wind_kinematic_ned_mps;
}

}  // namespace helitrack
