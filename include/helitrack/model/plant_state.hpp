#pragma once
// The plant state of eqs (1)-(4) plus the actuator states, and the vector-space arithmetic the integrators need.
#include <utility>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Plant state. `velocity_ned_mps` is V of eqs (1)-(2): with a kinematic wind the ground velocity is V + V_wind.
/// The actuator states are used only when their PlantOptions flag is on; otherwise their derivative is zero.
/// Any scalar type: PlantState (double) is what everything flies; the exact Jacobians of the plant evaluate the same
/// equations on AutoDiff scalars (model/plant_jacobian.hpp).
template <typename Scalar>
struct PlantStateOf {
  Vec3Of<Scalar> position_ned_m = Vec3Of<Scalar>::Zero();    ///< P
  Vec3Of<Scalar> velocity_ned_mps = Vec3Of<Scalar>::Zero();  ///< V
  Vec3Of<Scalar> euler_rad = Vec3Of<Scalar>::Zero();         ///< eta = (phi, theta, psi)
  Vec3Of<Scalar> omega_body_radps = Vec3Of<Scalar>::Zero();  ///< omega^b = (p, q, r)
  /// Realised tip-path-plane tilts (a, b) (rotor_flapping) [rad].
  Vec2Of<Scalar> flap_rad = Vec2Of<Scalar>::Zero();
  /// Servo positions in ServoChannel order (T_M [N], T_T [N], a [rad], b [rad]) (servo_dynamics).
  Vec4Of<Scalar> servo_position = Vec4Of<Scalar>::Zero();
  /// Internal servo rate states, same order and units per second; the position moves at this rate clamped to the
  /// rate limit (servo_dynamics).
  Vec4Of<Scalar> servo_rate = Vec4Of<Scalar>::Zero();

  [[nodiscard]] bool AllFinite() const;
};
using PlantState = PlantStateOf<double>;

/// Number of scalars in a PlantState.
inline constexpr int kPlantStateDimension = 3 + 3 + 3 + 3 + 2 + 4 + 4;

/// Calls `visit(states.field...)` once per field of PlantState, in declaration order, with the same field of every
/// state: the one place that lists the fields, so the arithmetic below (and any other per-field operation) cannot
/// forget one. `visit` must accept every field type (Vec2, Vec3, Vec4), e.g. a generic lambda.
template <typename Visitor, typename... States>
void ForEachField(Visitor&& visit, States&&... states) {
  visit(std::forward<States>(states).position_ned_m...);
  visit(std::forward<States>(states).velocity_ned_mps...);
  visit(std::forward<States>(states).euler_rad...);
  visit(std::forward<States>(states).omega_body_radps...);
  visit(std::forward<States>(states).flap_rad...);
  visit(std::forward<States>(states).servo_position...);
  visit(std::forward<States>(states).servo_rate...);
}

template <typename Scalar>
bool PlantStateOf<Scalar>::AllFinite() const {
  bool finite = true;
  ForEachField([&finite](const auto& field) { finite = finite && field.allFinite(); }, *this);
  return finite;
}

/// The state as one column, fields in ForEachField's order (position, velocity, euler, omega, flap, servo position,
/// servo rate), and back.
using PlantStateVector = Eigen::Matrix<double, kPlantStateDimension, 1>;
PlantStateVector PlantStateAsVector(const PlantState& state);
PlantState PlantStateFromVector(const PlantStateVector& vector);

/// Field-wise sum and scaling: the vector space the integrators of math/rk4.hpp work in.
PlantState operator+(const PlantState& x, const PlantState& y);
PlantState operator*(double s, const PlantState& x);

}  // namespace helitrack
