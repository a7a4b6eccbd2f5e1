#pragma once
// Attitude kinematics of Section II: Euler angles eta = (phi, theta, psi), roll-pitch-yaw (Z-Y-X) sequence.
#include <cmath>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Sines and cosines of the Euler angles, computed once and shared by R(eta) and H(eta) on hot paths. Any scalar
/// type: the plant's exact Jacobians evaluate the same expressions on AutoDiff scalars (model/plant_jacobian.hpp).
template <typename Scalar>
struct EulerTrigOf {
  Scalar sphi, cphi, sth, cth, spsi, cpsi;
  explicit EulerTrigOf(const Vec3Of<Scalar>& euler_rad) {
    using std::cos;  // std:: for double, Eigen's overloads (found by argument) for AutoDiff
    using std::sin;
    sphi = sin(euler_rad.x());
    cphi = cos(euler_rad.x());
    sth = sin(euler_rad.y());
    cth = cos(euler_rad.y());
    spsi = sin(euler_rad.z());
    cpsi = cos(euler_rad.z());
  }
};
using EulerTrig = EulerTrigOf<double>;

/// Eq (5) from precomputed sines and cosines, any scalar type.
template <typename Scalar>
Mat3Of<Scalar> RotationBodyToNedOf(const EulerTrigOf<Scalar>& t) {
  const Scalar &sphi = t.sphi, &cphi = t.cphi, &sth = t.sth, &cth = t.cth, &spsi = t.spsi, &cpsi = t.cpsi;
  Mat3Of<Scalar> r;
  r << cth * cpsi, sphi * sth * cpsi - cphi * spsi, cphi * sth * cpsi + sphi * spsi,  //
      cth * spsi, sphi * sth * spsi + cphi * cpsi, cphi * sth * spsi - sphi * cpsi,    //
      -sth, sphi * cth, cphi * cth;
  return r;
}

/// Eq (6) from precomputed sines and cosines, any scalar type.
template <typename Scalar>
Mat3Of<Scalar> EulerRateMatrixOf(const EulerTrigOf<Scalar>& t) {
  const Scalar &sphi = t.sphi, &cphi = t.cphi, &cth = t.cth;
  const Scalar tth = t.sth / t.cth;
  Mat3Of<Scalar> h;
  h << Scalar(1.0), sphi * tth, cphi * tth,  //
      Scalar(0.0), cphi, -sphi,              //
      Scalar(0.0), sphi / cth, cphi / cth;
  return h;
}

/// Eq (5) from precomputed sines and cosines.
Mat3 RotationBodyToNed(const EulerTrig& trig);
/// Eq (6) from precomputed sines and cosines.
Mat3 EulerRateMatrix(const EulerTrig& trig);

/// Eq (5): rotation from the body frame (x forward, y right, z down) to the NED frame.
Mat3 RotationBodyToNed(const Vec3& euler_rad);

/// Inverse of eq (5) for |theta| < pi/2: (phi, theta, psi) with psi, phi in (-pi, pi].
Vec3 EulerFromRotation(const Mat3& body_to_ned);

/// Eq (6): H(eta), maps body rates omega to Euler-angle rates, eta_dot = H(eta) omega. Singular at theta = +-pi/2.
Mat3 EulerRateMatrix(const Vec3& euler_rad);

/// gamma = H(eta)^-1 (Section IV): omega = gamma(eta) eta_dot. Defined for every attitude.
Mat3 EulerRateMatrixInverse(const Vec3& euler_rad);

/// d/dt gamma(eta) along eta_dot (Section IV, term alpha I gamma_dot eta_err of the torque law).
Mat3 EulerRateMatrixInverseDot(const Vec3& euler_rad, const Vec3& euler_rate_radps);

/// Skew-symmetric matrix with Skew(a) b = a x b.
Mat3 Skew(const Vec3& a);

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle_rad);

}  // namespace helitrack
