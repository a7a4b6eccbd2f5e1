#include "helitrack/model/plant_derivative.hpp"

#include "helitrack/math/rotation.hpp"
#include "helitrack/model/actuators.hpp"
#include "helitrack/model/fuselage_drag.hpp"
#include "rotor_trig.hpp"

namespace helitrack {

PlantState PlantDerivative(const HelicopterParameters& p, const PlantOptions& options, const PlantState& x,
                           const RotorInputs& commands, const Disturbance& d) {
  PlantState dx;  // actuator states of disabled options keep a zero derivative
  const RotorInputs u = RealisedRotorInputs(p, options, x, commands);
  // Each sine and cosine once: this runs four times per RK4 step.
  const EulerTrig euler(x.euler_rad);
  const model_detail::TiltTrig tilt(u);
  const Mat3 body_to_ned = RotationBodyToNed(euler);
  const Vec3& inertia = p.inertia_diag_kgm2;
  const Vec3 angular_momentum = inertia.cwiseProduct(x.omega_body_radps);
  const Vec3 torque = model_detail::BodyTorque(p, u, tilt) + d.torque_body_nm;

  // eq (1) with the wind read as a kinematic velocity (docs/conventions.md, erratum 7).
  dx.position_ned_m = x.velocity_ned_mps + d.wind_kinematic_ned_mps;
  // eq (2) with f^b of (9)/(10): R (rotor force) + R R' m g e3 = R (rotor force) + m g e3.
  dx.velocity_ned_mps =
      (body_to_ned * (model_detail::RotorForceBody(options.force_model, u, tilt) + d.force_body_n) + d.force_ned_n) /
      p.mass_kg;
  dx.velocity_ned_mps.z() += p.gravity_mps2;
  if (options.fuselage_drag) {
    dx.velocity_ned_mps += body_to_ned * FuselageDragBody(options.dynamics, x, d) / p.mass_kg;
  }
  dx.euler_rad = EulerRateMatrix(euler) * x.omega_body_radps;  // eq (3)
  dx.omega_body_radps =
      (-x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);   // eq (4)

  SetActuatorDerivatives(p, options, x, commands, &dx);
  return dx;
}

}  // namespace helitrack
