#include "helitrack/model/helicopter.hpp"

#include <algorithm>
#include <cmath>

#include "helitrack/math/rotation.hpp"

namespace helitrack {

bool PlantState::AllFinite() const {
  return position_ned_m.allFinite() && velocity_ned_mps.allFinite() && euler_rad.allFinite() &&
         omega_body_radps.allFinite();
}

PlantState operator+(const PlantState& x, const PlantState& y) {
  PlantState s;
  s.position_ned_m = x.position_ned_m + y.position_ned_m;
  s.velocity_ned_mps = x.velocity_ned_mps + y.velocity_ned_mps;
  s.euler_rad = x.euler_rad + y.euler_rad;
  s.omega_body_radps = x.omega_body_radps + y.omega_body_radps;
  return s;
}

PlantState operator*(double k, const PlantState& x) {
  PlantState s;
  s.position_ned_m = k * x.position_ned_m;
  s.velocity_ned_mps = k * x.velocity_ned_mps;
  s.euler_rad = k * x.euler_rad;
  s.omega_body_radps = k * x.omega_body_radps;
  return s;
}

double MainRotorReactionTorque(const HelicopterParameters& p, double thrust_main_n) {
  const double t = std::max(thrust_main_n, 0.0);
  return p.rotor_torque_coeff_m_per_sqrt_n * t * std::sqrt(t) + p.rotor_torque_offset_nm;
}

Vec3 MainRotorThrustBody(const RotorInputs& u) {
  const double sa = std::sin(u.tilt_lon_rad), ca = std::cos(u.tilt_lon_rad);
  const double sb = std::sin(u.tilt_lat_rad), cb = std::cos(u.tilt_lat_rad);
  return u.thrust_main_n * Vec3(-sa * cb, ca * sb, -ca * cb);  // eq (7)
}

Vec3 BodyForce(const HelicopterParameters& p, ForceModel model, const Vec3& euler_rad, const RotorInputs& u) {
  const Vec3 gravity_body = RotationBodyToNed(euler_rad).transpose() * Vec3(0.0, 0.0, p.WeightN());
  if (model == ForceModel::kPaper) {
    return Vec3(0.0, 0.0, -u.thrust_main_n) + gravity_body;  // eq (10)
  }
  return MainRotorThrustBody(u) + Vec3(0.0, -u.thrust_tail_n, 0.0) + gravity_body;  // eqs (8)-(9)
}

Vec3 BodyTorque(const HelicopterParameters& p, const RotorInputs& u) {
  const double q_m = MainRotorReactionTorque(p, u.thrust_main_n);
  const double sa = std::sin(u.tilt_lon_rad), ca = std::cos(u.tilt_lon_rad);
  const double sb = std::sin(u.tilt_lat_rad), cb = std::cos(u.tilt_lat_rad);
  const double c_m = p.hub_stiffness_nm_per_rad;
  // eq (12): hub moment tau_M = (R_M, M_M, N_M).
  const Vec3 hub(c_m * u.tilt_lat_rad - q_m * sa * cb, c_m * u.tilt_lon_rad + q_m * sb * ca, -q_m * ca * cb);
  // eq (11): tau = tau_M + h_M x T_M + h_T x T_T.
  const Vec3 tail_thrust(0.0, -u.thrust_tail_n, 0.0);  // eq (8)
  return hub + p.main_rotor_hub_m.cross(MainRotorThrustBody(u)) + p.tail_rotor_hub_m.cross(tail_thrust);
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

PlantState PlantDerivative(const HelicopterParameters& p, const PlantOptions& options, const PlantState& x,
                           const RotorInputs& u, const Disturbance& d) {
  PlantState dx;
  const Mat3 body_to_ned = RotationBodyToNed(x.euler_rad);
  const Vec3 force_body = BodyForce(p, options.force_model, x.euler_rad, u);
  const Vec3& inertia = p.inertia_diag_kgm2;
  const Vec3 angular_momentum = inertia.cwiseProduct(x.omega_body_radps);
  const Vec3 torque = BodyTorque(p, u) + d.torque_body_nm;

  dx.position_ned_m = x.velocity_ned_mps + d.wind_kinematic_ned_mps;                  // eq (1), notes item 7
  dx.velocity_ned_mps = (body_to_ned * force_body + d.force_ned_n) / p.mass_kg;        // eq (2)
  dx.euler_rad = EulerRateMatrix(x.euler_rad) * x.omega_body_radps;                     // eq (3)
  dx.omega_body_radps =
      (-x.omega_body_radps.cross(angular_momentum) + torque).cwiseQuotient(inertia);   // eq (4)
  return dx;
}

}  // namespace helitrack
