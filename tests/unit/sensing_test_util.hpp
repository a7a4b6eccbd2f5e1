#pragma once
// An analytic rigid-body flight for the sensor and estimator tests: every component of position and Euler angle is
// c (1 - cos(w t)) for t >= 0 and at rest before, so velocity and body rate start at zero and acceleration,
// omega and omega_dot are exact closed forms (no integration error in the truth). omega = gamma(eta) eta_dot and
// omega_dot = gamma_dot eta_dot + gamma eta_ddot (Section IV's gamma = H^-1).
#include <cmath>

#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/sensors.hpp"

namespace helitrack::test {

struct RigidBodyTruth {
  Vec3 position_ned_m;
  Vec3 velocity_ned_mps;
  Vec3 acceleration_ned_mps2;
  Vec3 euler_rad;
  Mat3 body_to_ned;
  Vec3 omega_body_radps;
  Vec3 omega_dot_body_radps2;
};

struct AnalyticFlight {
  Vec3 start_position_ned_m = Vec3(1.0, -2.0, -5.0);
  Vec3 start_euler_rad = Vec3(0.02, -0.03, 0.4);
  Vec3 position_amplitude_m = Vec3(3.0, 2.0, 1.0);
  Vec3 position_rate_radps = Vec3(0.5, 0.35, 0.6);
  Vec3 euler_amplitude_rad = Vec3(0.12, -0.1, 1.0);
  Vec3 euler_rate_radps = Vec3(0.8, 0.6, 0.3);

  [[nodiscard]] RigidBodyTruth At(double t) const {
    RigidBodyTruth s;
    const double tp = std::max(t, 0.0);
    Vec3 p, v, a, e, ed, edd;
    for (int i = 0; i < 3; ++i) {
      const double w = position_rate_radps[i], c = position_amplitude_m[i];
      p[i] = start_position_ned_m[i] + c * (1.0 - std::cos(w * tp));
      v[i] = t > 0.0 ? c * w * std::sin(w * tp) : 0.0;
      a[i] = t >= 0.0 ? c * w * w * std::cos(w * tp) : 0.0;
      const double we = euler_rate_radps[i], ce = euler_amplitude_rad[i];
      e[i] = start_euler_rad[i] + ce * (1.0 - std::cos(we * tp));
      ed[i] = t > 0.0 ? ce * we * std::sin(we * tp) : 0.0;
      edd[i] = t >= 0.0 ? ce * we * we * std::cos(we * tp) : 0.0;
    }
    s.position_ned_m = p;
    s.velocity_ned_mps = v;
    s.acceleration_ned_mps2 = a;
    s.euler_rad = e;
    s.body_to_ned = RotationBodyToNed(e);
    s.omega_body_radps = EulerRateMatrixInverse(e) * ed;
    s.omega_dot_body_radps2 = EulerRateMatrixInverseDot(e, ed) * ed + EulerRateMatrixInverse(e) * edd;
    return s;
  }
};

inline ImuTruth ToImuTruth(const RigidBodyTruth& s) {
  ImuTruth t;
  t.body_to_ned = s.body_to_ned;
  t.acceleration_ned_mps2 = s.acceleration_ned_mps2;
  t.omega_body_radps = s.omega_body_radps;
  t.omega_dot_body_radps2 = s.omega_dot_body_radps2;
  return t;
}

}  // namespace helitrack::test
