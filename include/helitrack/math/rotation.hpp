#pragma once
// Attitude kinematics of Section II: Euler angles eta = (phi, theta, psi), roll-pitch-yaw (Z-Y-X) sequence.
#include "helitrack/math/types.hpp"

namespace helitrack {

/// Sines and cosines of the Euler angles, computed once and shared by R(eta) and H(eta) on hot paths.
struct EulerTrig {
  double sphi, cphi, sth, cth, spsi, cpsi;
  explicit EulerTrig(const Vec3& euler_rad);
};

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
