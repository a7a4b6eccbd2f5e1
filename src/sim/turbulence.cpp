#include "helitrack/sim/turbulence.hpp"
#include "helitrack/math/validation.hpp"

#include <algorithm>
#include <cmath>

namespace helitrack {
namespace {


// sqrt(3) / 2: weight of the second normalised state in the v, w output y = sigma (z1 + sqrt(3) z2) / 2.
constexpr double kHalfSqrt3 = 0.86602540378443864676;

}  // namespace

double WindSpeedAt20FtMps(TurbulenceSeverity severity) {
  switch (severity) {
    case TurbulenceSeverity::kLight:
      return 15.0 * kKnotsToMps;
    case TurbulenceSeverity::kModerate:
      return 30.0 * kKnotsToMps;
    case TurbulenceSeverity::kSevere:
      return 45.0 * kKnotsToMps;
  }
  return 15.0 * kKnotsToMps;
}

DrydenScales ComputeDrydenScales(TurbulenceSeverity severity, double altitude_m) {
  DrydenScales scales;
  scales.altitude_used_m = std::clamp(altitude_m, kDrydenMinAltitudeM, kDrydenMaxAltitudeM);
  // The MIL-F-8785C formulas are empirical in feet: convert, evaluate, convert back.
  const double h_ft = scales.altitude_used_m / kFeetToMeters;
  const double base = 0.177 + 0.000823 * h_ft;
  const double length_uv_ft = h_ft / std::pow(base, 1.2);
  const double sigma_w = 0.1 * WindSpeedAt20FtMps(severity);  // ratio of speeds: unit-free
  const double sigma_uv = sigma_w / std::pow(base, 0.4);
  scales.sigma_mps = Vec3(sigma_uv, sigma_uv, sigma_w);
  scales.length_m = Vec3(length_uv_ft, length_uv_ft, h_ft) * kFeetToMeters;
  return scales;
}

std::optional<std::string> ValidateDrydenTurbulenceOptions(const DrydenTurbulenceOptions& o) {
  if (!std::isfinite(o.sample_time_s) || !(o.sample_time_s > 0.0))
    return FieldError("sample_time_s", "positive and finite", o.sample_time_s);
  if (!std::isfinite(o.min_airspeed_mps) || !(o.min_airspeed_mps > 0.0))
    return FieldError("min_airspeed_mps", "positive and finite", o.min_airspeed_mps);
  if (!std::isfinite(o.mean_wind_azimuth_rad))
    return FieldError("mean_wind_azimuth_rad", "finite", o.mean_wind_azimuth_rad);
  switch (o.severity) {
    case TurbulenceSeverity::kLight:
    case TurbulenceSeverity::kModerate:
    case TurbulenceSeverity::kSevere:
      return std::nullopt;
  }
  return FieldError("severity", "light, moderate or severe", static_cast<double>(o.severity));
}

DrydenTurbulence::DrydenTurbulence(const DrydenTurbulenceOptions& options) : options_(options) { Reset(options.seed); }

void DrydenTurbulence::Reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  gust_uvw_mps_ = Vec3::Zero();
  coefficients_ = Coefficients{};
  if (options_.start_stationary) {
    // The normalised states have unit stationary covariance: draw them from N(0, I).
    // One draw per statement (a call's arguments are evaluated in an unspecified order, which would make the
    // turbulence depend on the compiler); the second component first, as GCC drew them before.
    u_state_ = normal_(rng_);
    v_state_.y() = normal_(rng_);
    v_state_.x() = normal_(rng_);
    w_state_.y() = normal_(rng_);
    w_state_.x() = normal_(rng_);
  } else {
    u_state_ = 0.0;
    v_state_ = Vec2::Zero();
    w_state_ = Vec2::Zero();
  }
}

void DrydenTurbulence::UpdateCoefficients(double altitude_m, double airspeed_mps) {
  Coefficients& k = coefficients_;
  if (altitude_m == k.altitude_m && airspeed_mps == k.airspeed_mps) return;
  k.altitude_m = altitude_m;
  k.airspeed_mps = airspeed_mps;
  const DrydenScales scales = ComputeDrydenScales(options_.severity, altitude_m);
  const double h = options_.sample_time_s;
  k.sigma_mps = scales.sigma_mps;
  // u: first-order Gauss-Markov, z' = -z/T + sqrt(2/T) w. Exact: z+ = e^{-r} z + sqrt(1 - e^{-2r}) n, r = h/T.
  const double r_u = h * airspeed_mps / scales.length_m[0];
  k.u_phi = std::exp(-r_u);
  k.u_noise = std::sqrt(-std::expm1(-2.0 * r_u));
  // v, w: the Dryden second-order filter in states normalised to unit covariance,
  // z' = (1/T) [[0, 1], [-1, -2]] z + (0, 2/sqrt(T)) w, so z+ = Phi z + chol(Q) n with
  // Phi = e^{-r} [[1 + r, r], [-r, 1 - r]] (the matrix has the double eigenvalue -1/T) and Q = I - Phi Phi^T.
  const auto second_order = [h, airspeed_mps](double length_m) {
    const double r = h * airspeed_mps / length_m;
    const double e = std::exp(-r), e2 = std::exp(-2.0 * r);
    SecondOrderStep step;
    step.phi << e * (1.0 + r), e * r, -e * r, e * (1.0 - r);
    // Q entries with expm1 to keep the O(r^3) q11 accurate for small steps.
    const double q11 = -std::expm1(-2.0 * r) - e2 * (2.0 * r + 2.0 * r * r);
    const double q12 = 2.0 * r * r * e2;
    const double q22 = -std::expm1(-2.0 * r) + e2 * (2.0 * r - 2.0 * r * r);
    const double l11 = std::sqrt(std::max(q11, 0.0));
    const double l21 = l11 > 0.0 ? q12 / l11 : 0.0;
    step.chol_q << l11, 0.0, l21, std::sqrt(std::max(q22 - l21 * l21, 0.0));
    return step;
  };
  k.v = second_order(scales.length_m[1]);
  k.w = second_order(scales.length_m[2]);
}

Vec3 DrydenTurbulence::Step(double altitude_m, double airspeed_mps) noexcept {
  const double altitude = std::clamp(std::isfinite(altitude_m) ? altitude_m : kDrydenMinAltitudeM, kDrydenMinAltitudeM,
                                     kDrydenMaxAltitudeM);
  const double speed = std::isfinite(airspeed_mps) ? std::max(std::abs(airspeed_mps), options_.min_airspeed_mps)
                                                   : options_.min_airspeed_mps;
  UpdateCoefficients(altitude, speed);
  const Coefficients& k = coefficients_;
  // Noise drawn in a fixed order (u, v1, v2, w1, w2): part of the reproducibility contract.
  u_state_ = k.u_phi * u_state_ + k.u_noise * normal_(rng_);
  const double n_v1 = normal_(rng_), n_v2 = normal_(rng_);
  v_state_ = k.v.phi * v_state_ + k.v.chol_q * Vec2(n_v1, n_v2);
  const double n_w1 = normal_(rng_), n_w2 = normal_(rng_);
  w_state_ = k.w.phi * w_state_ + k.w.chol_q * Vec2(n_w1, n_w2);
  // Output of the normalised second-order filter: y = sigma (z1 + sqrt(3) z2) / 2.
  gust_uvw_mps_ = Vec3(k.sigma_mps[0] * u_state_, k.sigma_mps[1] * (0.5 * v_state_[0] + kHalfSqrt3 * v_state_[1]),
                       k.sigma_mps[2] * (0.5 * w_state_[0] + kHalfSqrt3 * w_state_[1]));
  return gust_ned_mps();
}

Vec3 DrydenTurbulence::gust_ned_mps() const {
  const double c = std::cos(options_.mean_wind_azimuth_rad), s = std::sin(options_.mean_wind_azimuth_rad);
  const Vec3& g = gust_uvw_mps_;
  return Vec3(c * g[0] - s * g[1], s * g[0] + c * g[1], g[2]);
}

}  // namespace helitrack
