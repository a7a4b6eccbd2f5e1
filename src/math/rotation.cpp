#include "helitrack/math/rotation.hpp"

#include <algorithm>
#include <cmath>

namespace helitrack {

Mat3 RotationBodyToNed(const Vec3& euler_rad) { return RotationBodyToNed(EulerTrig(euler_rad)); }

Mat3 RotationBodyToNed(const EulerTrig& t) { return RotationBodyToNedOf(t); }

Vec3 EulerFromRotation(const Mat3& r) {
  const double sth = std::clamp(-r(2, 0), -1.0, 1.0);
  return Vec3(std::atan2(r(2, 1), r(2, 2)), std::asin(sth), std::atan2(r(1, 0), r(0, 0)));
}

Mat3 EulerRateMatrix(const Vec3& euler_rad) { return EulerRateMatrix(EulerTrig(euler_rad)); }

Mat3 EulerRateMatrix(const EulerTrig& t) { return EulerRateMatrixOf(t); }

Mat3 EulerRateMatrixInverse(const Vec3& euler_rad) {
  const double sphi = std::sin(euler_rad.x()), cphi = std::cos(euler_rad.x());
  const double sth = std::sin(euler_rad.y()), cth = std::cos(euler_rad.y());
  Mat3 g;
  g << 1.0, 0.0, -sth,       //
      0.0, cphi, sphi * cth,  //
      0.0, -sphi, cphi * cth;
  return g;
}

Mat3 EulerRateMatrixInverseDot(const Vec3& euler_rad, const Vec3& euler_rate_radps) {
  const double sphi = std::sin(euler_rad.x()), cphi = std::cos(euler_rad.x());
  const double sth = std::sin(euler_rad.y()), cth = std::cos(euler_rad.y());
  const double phid = euler_rate_radps.x(), thd = euler_rate_radps.y();
  Mat3 gd;
  gd << 0.0, 0.0, -cth * thd,                                   //
      0.0, -sphi * phid, cphi * cth * phid - sphi * sth * thd,  //
      0.0, -cphi * phid, -sphi * cth * phid - cphi * sth * thd;
  return gd;
}

Mat3 Skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(),  //
      a.z(), 0.0, -a.x(),   //
      -a.y(), a.x(), 0.0;
  return s;
}

double WrapAngle(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace helitrack
