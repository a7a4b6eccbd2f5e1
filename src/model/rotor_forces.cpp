#include "helitrack/model/rotor_forces.hpp"

#include "helitrack/math/rotation.hpp"
#include "rotor_trig.hpp"

namespace helitrack {

using model_detail::TiltTrigOf;

double MainRotorReactionTorque(const HelicopterParameters& p, double thrust_main_n) {
  return model_detail::ReactionTorque(p, thrust_main_n);
}

Vec3 MainRotorThrustBody(const RotorInputs& u) {
  return model_detail::MainRotorThrustBody(u.thrust_main_n, TiltTrigOf<double>(RotorInputsAsVector(u)));
}

Vec3 BodyForce(const HelicopterParameters& p, ForceModel model, const Vec3& euler_rad, const RotorInputs& u) {
  const Vec3 gravity_body = RotationBodyToNed(euler_rad).transpose() * Vec3(0.0, 0.0, p.WeightN());
  const Vec4 inputs = RotorInputsAsVector(u);
  return model_detail::RotorForceBody(model, inputs, TiltTrigOf<double>(inputs)) + gravity_body;  // eq (10) or (8)-(9)
}

Vec3 BodyTorque(const HelicopterParameters& p, const RotorInputs& u) {
  const Vec4 inputs = RotorInputsAsVector(u);
  return model_detail::BodyTorque(p, inputs, TiltTrigOf<double>(inputs));
}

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

}  // namespace helitrack
