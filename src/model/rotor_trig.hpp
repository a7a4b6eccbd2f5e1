#pragma once
// Private to src/model: the rotor force and torque of eqs (7)-(12) on precomputed tilt sines and cosines, shared by
// rotor_forces.cpp, plant_derivative.cpp and plant_jacobian.cpp. Inline so that the derivative, which runs four times
// per RK4 step, computes each sine and cosine once and calls nothing across translation units; templated on the
// scalar so that the exact Jacobians evaluate these very expressions on AutoDiff scalars.
#include <cmath>

#include "helitrack/math/types.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/plant_options.hpp"
#include "helitrack/model/rotor_inputs.hpp"

namespace helitrack::model_detail {

// The rotor inputs (T_M, T_T, a, b) in ServoChannel order as one vector of any scalar type.
template <typename Scalar>
using InputsOf = Vec4Of<Scalar>;

// Sines and cosines of the rotor tilts, computed once per evaluation and shared by force and torque.
template <typename Scalar>
struct TiltTrigOf {
  Scalar sa, ca, sb, cb;
  explicit TiltTrigOf(const InputsOf<Scalar>& u) {
    using std::cos;  // std:: for double, Eigen's overloads (found by argument) for AutoDiff
    using std::sin;
    sa = sin(u[kServoTiltLon]);
    ca = cos(u[kServoTiltLon]);
    sb = sin(u[kServoTiltLat]);
    cb = cos(u[kServoTiltLat]);
  }
};

// eq (12): Q_M = C^M T_M^1.5 + D^M, thrust below zero treated as zero (as std::max(T_M, 0) does, NaN kept).
template <typename Scalar>
Scalar ReactionTorque(const HelicopterParameters& p, const Scalar& thrust_main_n) {
  using std::sqrt;
  const Scalar t = thrust_main_n < Scalar(0.0) ? Scalar(0.0) : thrust_main_n;
  return p.rotor_torque_coeff_m_per_sqrt_n * t * sqrt(t) + p.rotor_torque_offset_nm;
}

template <typename Scalar>
Vec3Of<Scalar> MainRotorThrustBody(const Scalar& thrust_main_n, const TiltTrigOf<Scalar>& t) {
  return thrust_main_n * Vec3Of<Scalar>(-t.sa * t.cb, t.ca * t.sb, -t.ca * t.cb);  // eq (7)
}

// Rotor force in the body frame, without gravity: eq (10) or eqs (7)-(9).
template <typename Scalar>
Vec3Of<Scalar> RotorForceBody(ForceModel model, const InputsOf<Scalar>& u, const TiltTrigOf<Scalar>& t) {
  const Scalar zero(0.0);
  if (model == ForceModel::kPaper) return Vec3Of<Scalar>(zero, zero, -u[kServoThrustMain]);
  return MainRotorThrustBody(u[kServoThrustMain], t) + Vec3Of<Scalar>(zero, -u[kServoThrustTail], zero);
}

template <typename Scalar>
Vec3Of<Scalar> BodyTorque(const HelicopterParameters& p, const InputsOf<Scalar>& u, const TiltTrigOf<Scalar>& t) {
  const Scalar q_m = ReactionTorque(p, Scalar(u[kServoThrustMain]));
  const double c_m = p.hub_stiffness_nm_per_rad;
  // eq (12): hub moment tau_M = (R_M, M_M, N_M).
  const Vec3Of<Scalar> hub(c_m * u[kServoTiltLat] - q_m * t.sa * t.cb, c_m * u[kServoTiltLon] + q_m * t.sb * t.ca,
                           -q_m * t.ca * t.cb);
  // eq (11): tau = tau_M + h_M x T_M + h_T x T_T.
  const Scalar zero(0.0);
  const Vec3Of<Scalar> tail_thrust(zero, -u[kServoThrustTail], zero);  // eq (8)
  return hub + p.main_rotor_hub_m.cast<Scalar>().cross(MainRotorThrustBody(Scalar(u[kServoThrustMain]), t)) +
         p.tail_rotor_hub_m.cast<Scalar>().cross(tail_thrust);
}

}  // namespace helitrack::model_detail
