#pragma once
// Dryden turbulence of MIL-F-8785C, low-altitude model (h < 1000 ft), as seeded, exactly discretised shaping
// filters driven by white noise at a fixed sample time (docs/plant-fidelity.md).
//
// Scales (h in FEET, W20 = wind speed at 20 ft):
//   L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2,
//   sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4.
// Temporal form at airspeed V (Taylor's frozen turbulence, T = L / V), unit-intensity white-noise input:
//   H_u(s) = sigma_u sqrt(2 T_u) / (1 + T_u s),                      R_u(tau) = sigma_u^2 e^{-tau/T_u}
//   H_v(s) = sigma_v sqrt(T_v) (1 + sqrt(3) T_v s) / (1 + T_v s)^2,  R_v(tau) = sigma_v^2 (1 - tau/(2T_v)) e^{-tau/T_v}
// and w as v with (sigma_w, L_w). These are the MIL-F-8785C spectra Phi_u = sigma^2 (2L/pi) / (1 + (L Omega)^2),
// Phi_v = sigma^2 (L/pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2 written in time.
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "helitrack/math/types.hpp"

namespace helitrack {

/// Turbulence intensity levels of MIL-F-8785C: W20 = 15 / 30 / 45 kt.
enum class TurbulenceSeverity { kLight, kModerate, kSevere };

inline constexpr double kFeetToMeters = 0.3048;
inline constexpr double kKnotsToMps = 1852.0 / 3600.0;
/// Validity range of the low-altitude model: the formulas are used for 10 ft <= h <= 1000 ft; outside, the altitude
/// is clamped to this range (below 10 ft the scales would vanish, above 1000 ft MIL-F-8785C switches to its
/// medium/high-altitude model, not implemented) [m].
inline constexpr double kDrydenMinAltitudeM = 10.0 * kFeetToMeters;
inline constexpr double kDrydenMaxAltitudeM = 1000.0 * kFeetToMeters;

/// W20, the wind speed 20 ft above ground that defines the severity [m/s].
double WindSpeedAt20FtMps(TurbulenceSeverity severity);

/// Intensities and scale lengths at one altitude.
struct DrydenScales {
  double altitude_used_m = 0.0;   ///< the altitude after clamping to [kDrydenMinAltitudeM, kDrydenMaxAltitudeM] [m]
  Vec3 sigma_mps = Vec3::Zero();  ///< (sigma_u, sigma_v, sigma_w) [m/s]
  Vec3 length_m = Vec3::Zero();   ///< (L_u, L_v, L_w) [m]
};

/// MIL-F-8785C low-altitude scales; `altitude_m` is height above ground (clamped, see kDrydenMinAltitudeM).
DrydenScales ComputeDrydenScales(TurbulenceSeverity severity, double altitude_m);

struct DrydenTurbulenceOptions {
  TurbulenceSeverity severity = TurbulenceSeverity::kLight;
  double sample_time_s = 0.01;  ///< fixed step of the filters; call Step once per sample [s]
  /// Floor of the airspeed in T = L / V. The spectra assume the vehicle flies through frozen turbulence; a hovering
  /// helicopter sees it convected past by the mean wind, so V should be at least the mean wind speed. Without a floor
  /// T -> infinity as V -> 0 and the turbulence would freeze [m/s].
  double min_airspeed_mps = 5.0;
  /// Horizontal direction of the turbulence u axis (the mean-wind direction of MIL-F-8785C's low-altitude axes),
  /// clockwise from north [rad]. v is horizontal, 90 deg clockwise from u; w is down.
  double mean_wind_azimuth_rad = 0.0;
  /// Start from the stationary distribution (true) or from still air (false, the turbulence builds up over ~L/V).
  bool start_stationary = true;
  std::uint64_t seed = 1;
};

/// Returns a message naming the first invalid option, or nothing.
std::optional<std::string> ValidateDrydenTurbulenceOptions(const DrydenTurbulenceOptions& options);

/// Dryden gust generator. Each filter state is normalised to unit stationary variance, so a change of airspeed or
/// altitude between steps changes the correlation time and intensity without a transient. The discretisation is
/// exact: at the sample instants the sequence has exactly the continuous process's autocorrelation. Reproducible for
/// a given seed with one standard library (std::normal_distribution is implementation-defined). Step never allocates.
class DrydenTurbulence {
 public:
  /// `options` must pass ValidateDrydenTurbulenceOptions.
  explicit DrydenTurbulence(const DrydenTurbulenceOptions& options);

  /// Restarts the sequence from `seed` (the options' start_stationary applies).
  void Reset(std::uint64_t seed);

  /// Advances one sample at height above ground `altitude_m` [m] and airspeed `airspeed_mps` [m/s] (floored at
  /// min_airspeed_mps) and returns the gust velocity in NED [m/s]. Non-finite inputs are replaced by the floor
  /// airspeed / the minimum altitude.
  Vec3 Step(double altitude_m, double airspeed_mps) noexcept;

  /// The gust velocity (u, v, w) in the turbulence axes of the last Step, zero before the first [m/s].
  [[nodiscard]] const Vec3& gust_turbulence_axes_mps() const { return gust_uvw_mps_; }
  /// The same in NED [m/s].
  [[nodiscard]] Vec3 gust_ned_mps() const;
  [[nodiscard]] const DrydenTurbulenceOptions& options() const { return options_; }

 private:
  DrydenTurbulenceOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double u_state_ = 0.0;         ///< normalised u filter state, unit stationary variance
  Vec2 v_state_ = Vec2::Zero();  ///< normalised v filter states, unit stationary covariance
  Vec2 w_state_ = Vec2::Zero();
  Vec3 gust_uvw_mps_ = Vec3::Zero();

  /// Exact one-step transition z+ = phi z + chol_q n of a normalised filter at one (altitude, airspeed).
  struct SecondOrderStep {
    Mat2 phi = Mat2::Identity();
    Mat2 chol_q = Mat2::Zero();  ///< lower Cholesky factor of Q = I - phi phi^T
  };
  struct Coefficients {
    double altitude_m = -1.0;  ///< the (clamped altitude, floored airspeed) they were computed for; -1: none yet
    double airspeed_mps = -1.0;
    Vec3 sigma_mps = Vec3::Zero();
    double u_phi = 1.0, u_noise = 0.0;
    SecondOrderStep v, w;
  };
  Coefficients coefficients_;  ///< recomputed only when the altitude or airspeed changes
  void UpdateCoefficients(double altitude_m, double airspeed_mps);
};

}  // namespace helitrack
