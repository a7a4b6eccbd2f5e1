// Dryden turbulence of MIL-F-8785C (low altitude): scales, and the statistics of the generated sequence against the
// spectra's closed-form autocorrelations.
#include "helitrack/sim/turbulence.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

namespace helitrack {
namespace {

// Sample variance over D = kRunLengthInTu * T_u: relative standard error about sqrt(2 T / D) = 1.4 % for u; the
// tolerance is ~7 standard errors.
constexpr double kVarianceRelTol = 0.10;
constexpr double kCorrelationTimeRelTol = 0.10;
constexpr double kRunLengthInTu = 10000.0;
constexpr double kScaleRelTol = 1e-6;              // against independently computed values quoted to 7 digits
constexpr double kCoarseLagCorrelationTol = 0.02;  // lag-1 correlation coefficient, 200 000 samples
constexpr double kMeanTolInSigma = 0.1;

// Autocorrelation of the Dryden spectra, normalised by sigma^2, as a function of x = tau / T (header).
double FirstOrderCorrelation(double x) { return std::exp(-x); }
double SecondOrderCorrelation(double x) { return (1.0 - 0.5 * x) * std::exp(-x); }

// x at which the correlation falls to 1/e (bisection on the closed form; decreasing on [0, 2]).
template <class F>
double OneOverECrossing(F correlation) {
  double lo = 0.0, hi = 2.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (correlation(mid) > std::exp(-1.0) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct Series {
  std::vector<double> u, v, w;
};

Series Generate(const DrydenTurbulenceOptions& options, double altitude_m, double airspeed_mps, std::size_t n) {
  DrydenTurbulence turbulence(options);
  Series s;
  s.u.reserve(n);
  s.v.reserve(n);
  s.w.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    turbulence.Step(altitude_m, airspeed_mps);
    const Vec3& g = turbulence.gust_turbulence_axes_mps();
    s.u.push_back(g[0]);
    s.v.push_back(g[1]);
    s.w.push_back(g[2]);
  }
  return s;
}

double Mean(const std::vector<double>& x) {
  double sum = 0.0;
  for (double xi : x) sum += xi;
  return sum / static_cast<double>(x.size());
}

// Autocovariance at lag k (in samples of stride `stride`) about the known zero mean, over the sub-series
// x[0], x[stride], ... (exact samples of the same process at stride * dt).
double Autocovariance(const std::vector<double>& x, std::size_t k, std::size_t stride = 1) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i + k * stride < x.size(); i += stride, ++count) sum += x[i] * x[i + k * stride];
  return sum / static_cast<double>(count);
}

// Lag [s] at which the sample autocorrelation first falls below 1/e, linearly interpolated between lags of
// stride * dt. A stride of ~T / (20 dt) keeps the interpolation bias below 1e-3 of T and the cost low.
double OneOverELag(const std::vector<double>& x, double dt, std::size_t stride) {
  const double c0 = Autocovariance(x, 0, stride);
  double previous = 1.0;
  for (std::size_t k = 1; k * stride < x.size() / 2; ++k) {
    const double rho = Autocovariance(x, k, stride) / c0;
    if (rho < std::exp(-1.0)) {
      const double fraction = (previous - std::exp(-1.0)) / (previous - rho);
      return (static_cast<double>(k - 1) + fraction) * static_cast<double>(stride) * dt;
    }
    previous = rho;
  }
  return std::nan("");
}

TEST(DrydenScales, MatchTheLowAltitudeFormulasInFeet) {
  // Independently computed (Python, the formulas in feet then x 0.3048; 1 kt = 1852/3600 m/s) at h = 100 ft:
  // L_u = L_v = 153.975613 m, L_w = 30.48 m, sigma_u = sigma_v = 1.324063 m/s (light), sigma_w = 0.1 W20.
  const DrydenScales s = ComputeDrydenScales(TurbulenceSeverity::kLight, 100.0 * kFeetToMeters);
  EXPECT_NEAR(s.length_m[0], 153.975613, kScaleRelTol * 153.975613);
  EXPECT_EQ(s.length_m[0], s.length_m[1]);  // MIL-F-8785C: L_u = L_v (MIL-HDBK-1797's L_u = 2 L_v is a different set)
  EXPECT_NEAR(s.length_m[2], 30.48, kScaleRelTol * 30.48);
  EXPECT_NEAR(s.sigma_mps[0], 1.324063, kScaleRelTol * 1.324063);
  EXPECT_EQ(s.sigma_mps[0], s.sigma_mps[1]);
  EXPECT_NEAR(s.sigma_mps[2], 0.771667, kScaleRelTol * 0.771667);
  EXPECT_NEAR(WindSpeedAt20FtMps(TurbulenceSeverity::kLight), 7.716667, kScaleRelTol * 7.716667);
  // At 1000 ft the base (0.177 + 0.823) is 1: every length is h and every sigma is sigma_w.
  const DrydenScales top = ComputeDrydenScales(TurbulenceSeverity::kSevere, kDrydenMaxAltitudeM);
  EXPECT_NEAR(top.length_m[0], 304.8, 1e-9);
  EXPECT_NEAR(top.length_m[2], 304.8, 1e-9);
  EXPECT_NEAR(top.sigma_mps[0], top.sigma_mps[2], 1e-12);
  EXPECT_NEAR(top.sigma_mps[2], 0.1 * 45.0 * kKnotsToMps, 1e-12);
  std::cout << "[ measured ] h = 100 ft light: L_u " << s.length_m[0] << " m, L_w " << s.length_m[2] << " m, sigma_u "
            << s.sigma_mps[0] << " m/s, sigma_w " << s.sigma_mps[2] << " m/s\n";
}

TEST(DrydenScales, AltitudeIsClampedToTheValidityRange) {
  for (const TurbulenceSeverity sev :
       {TurbulenceSeverity::kLight, TurbulenceSeverity::kModerate, TurbulenceSeverity::kSevere}) {
    const DrydenScales ground = ComputeDrydenScales(sev, 0.0);
    const DrydenScales ten_ft = ComputeDrydenScales(sev, kDrydenMinAltitudeM);
    EXPECT_EQ(ground.altitude_used_m, kDrydenMinAltitudeM);
    EXPECT_EQ(ground.length_m, ten_ft.length_m);
    EXPECT_EQ(ground.sigma_mps, ten_ft.sigma_mps);
    EXPECT_GT(ground.length_m.minCoeff(), 3.0);  // L_w = 10 ft = 3.048 m: never a zero scale length
    const DrydenScales high = ComputeDrydenScales(sev, 5000.0);
    EXPECT_EQ(high.altitude_used_m, kDrydenMaxAltitudeM);
    EXPECT_EQ(high.length_m, ComputeDrydenScales(sev, kDrydenMaxAltitudeM).length_m);
  }
}

TEST(DrydenScales, SigmasIncreaseFromLightToModerateToSevere) {
  for (const double h : {kDrydenMinAltitudeM, 30.0, 100.0, kDrydenMaxAltitudeM}) {
    const DrydenScales light = ComputeDrydenScales(TurbulenceSeverity::kLight, h);
    const DrydenScales moderate = ComputeDrydenScales(TurbulenceSeverity::kModerate, h);
    const DrydenScales severe = ComputeDrydenScales(TurbulenceSeverity::kSevere, h);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(light.sigma_mps[i], moderate.sigma_mps[i]);
      EXPECT_LT(moderate.sigma_mps[i], severe.sigma_mps[i]);
      // W20 = 15 / 30 / 45 kt and sigma is proportional to W20.
      EXPECT_NEAR(moderate.sigma_mps[i], 2.0 * light.sigma_mps[i], 1e-12);
      EXPECT_NEAR(severe.sigma_mps[i], 3.0 * light.sigma_mps[i], 1e-12);
    }
    // The lengths do not depend on the severity.
    EXPECT_EQ(light.length_m, severe.length_m);
  }
}

TEST(DrydenTurbulence, VarianceAndCorrelationTimeMatchTheSpectra) {
  const double altitude_m = 100.0 * kFeetToMeters, airspeed_mps = 30.0;
  const DrydenScales scales = ComputeDrydenScales(TurbulenceSeverity::kModerate, altitude_m);
  const Vec3 correlation_time_s = scales.length_m / airspeed_mps;  // T = L / V: 5.13, 5.13, 1.02 s
  DrydenTurbulenceOptions options;
  options.severity = TurbulenceSeverity::kModerate;
  options.sample_time_s = correlation_time_s[2] / 20.0;
  options.seed = 20240601;
  const auto n = static_cast<std::size_t>(kRunLengthInTu * correlation_time_s[0] / options.sample_time_s);
  const Series s = Generate(options, altitude_m, airspeed_mps, n);
  const std::vector<double>* components[] = {&s.u, &s.v, &s.w};
  const double crossing_second_order = OneOverECrossing(SecondOrderCorrelation);  // 0.6253 T
  EXPECT_NEAR(OneOverECrossing(FirstOrderCorrelation), 1.0, 1e-12);
  const char* names[] = {"u", "v", "w"};
  for (int c = 0; c < 3; ++c) {
    const std::vector<double>& x = *components[c];
    const double sigma = scales.sigma_mps[c];
    const double variance = Autocovariance(x, 0);
    const double crossing = c == 0 ? 1.0 : crossing_second_order;
    const auto stride =
        static_cast<std::size_t>(std::max(1.0, std::floor(correlation_time_s[c] / (20.0 * options.sample_time_s))));
    const double measured_time_s = OneOverELag(x, options.sample_time_s, stride) / crossing;
    std::cout << "[ measured ] " << names[c] << ": variance / sigma^2 = " << variance / (sigma * sigma)
              << ", correlation time " << measured_time_s << " s vs L/V = " << correlation_time_s[c] << " s (ratio "
              << measured_time_s / correlation_time_s[c] << "), mean / sigma " << Mean(x) / sigma << ", " << n
              << " samples\n";
    EXPECT_NEAR(variance, sigma * sigma, kVarianceRelTol * sigma * sigma) << names[c];
    EXPECT_NEAR(measured_time_s, correlation_time_s[c], kCorrelationTimeRelTol * correlation_time_s[c]) << names[c];
    EXPECT_LT(std::abs(Mean(x)), kMeanTolInSigma * sigma) << names[c];
  }
  // The second-order shape is there: at lag T the v correlation is (1 - 1/2) e^-1 = 0.184, not e^-1 = 0.368.
  const auto lag_t = static_cast<std::size_t>(std::lround(correlation_time_s[1] / options.sample_time_s));
  EXPECT_NEAR(Autocovariance(s.v, lag_t) / Autocovariance(s.v, 0), 0.5 * std::exp(-1.0), 0.05);
}

TEST(DrydenTurbulence, DiscretisationIsExactAtACoarseSampleTime) {
  // Sample time = T_w: an Euler or Tustin filter would be far off here; the exact discretisation keeps the variance
  // and reproduces the lag-one autocorrelation R(dt) / sigma^2 of the continuous process.
  const double altitude_m = 100.0 * kFeetToMeters, airspeed_mps = 30.0;
  const DrydenScales scales = ComputeDrydenScales(TurbulenceSeverity::kSevere, altitude_m);
  const Vec3 correlation_time_s = scales.length_m / airspeed_mps;
  DrydenTurbulenceOptions options;
  options.severity = TurbulenceSeverity::kSevere;
  options.sample_time_s = correlation_time_s[2];
  options.seed = 7;
  const Series s = Generate(options, altitude_m, airspeed_mps, 200000);
  const std::vector<double>* components[] = {&s.u, &s.v, &s.w};
  for (int c = 0; c < 3; ++c) {
    const double x = options.sample_time_s / correlation_time_s[c];
    const double expected = c == 0 ? FirstOrderCorrelation(x) : SecondOrderCorrelation(x);
    const double c0 = Autocovariance(*components[c], 0);
    const double rho1 = Autocovariance(*components[c], 1) / c0;
    std::cout << "[ measured ] dt = T_w, component " << c << ": lag-1 correlation " << rho1 << " (exact " << expected
              << "), variance / sigma^2 " << c0 / (scales.sigma_mps[c] * scales.sigma_mps[c]) << "\n";
    EXPECT_NEAR(rho1, expected, kCoarseLagCorrelationTol) << c;
    EXPECT_NEAR(c0, scales.sigma_mps[c] * scales.sigma_mps[c],
                kVarianceRelTol * scales.sigma_mps[c] * scales.sigma_mps[c]);
  }
}

TEST(DrydenTurbulence, SameSeedSameSequenceOtherSeedOtherSequence) {
  DrydenTurbulenceOptions options;
  options.seed = 42;
  DrydenTurbulence a(options), b(options);
  options.seed = 43;
  DrydenTurbulence c(options);
  int differing = 0;
  std::vector<Vec3> first;
  for (int i = 0; i < 1000; ++i) {
    const double altitude = 5.0 + 0.01 * i, speed = 2.0 + 0.02 * i;  // varying conditions, same for all
    const Vec3 ga = a.Step(altitude, speed), gb = b.Step(altitude, speed), gc = c.Step(altitude, speed);
    EXPECT_EQ(ga, gb) << i;
    if (ga != gc) ++differing;
    first.push_back(ga);
  }
  EXPECT_EQ(differing, 1000);
  // Reset(seed) restarts the same sequence.
  a.Reset(42);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(a.Step(5.0 + 0.01 * i, 2.0 + 0.02 * i), first[i]) << i;
}

TEST(DrydenTurbulence, OutputScalesWithTheSeverityForTheSameSeed) {
  // sigma is proportional to W20 and the normalised filter states do not depend on it.
  DrydenTurbulenceOptions options;
  options.seed = 5;
  DrydenTurbulence light(options);
  options.severity = TurbulenceSeverity::kSevere;
  DrydenTurbulence severe(options);
  for (int i = 0; i < 500; ++i) {
    const Vec3 gl = light.Step(20.0, 10.0), gs = severe.Step(20.0, 10.0);
    EXPECT_LT((gs - 3.0 * gl).norm(), 1e-12 * std::max(1.0, gs.norm())) << i;
  }
}

TEST(DrydenTurbulence, HoverUsesTheAirspeedFloorAndNonFiniteInputsAreSafe) {
  DrydenTurbulenceOptions options;
  options.min_airspeed_mps = 4.0;
  DrydenTurbulence hover(options), floor(options), odd(options);
  for (int i = 0; i < 200; ++i) {
    const Vec3 g = hover.Step(3.0, 0.0);
    EXPECT_EQ(g, floor.Step(3.0, 4.0)) << i;  // V = max(|V|, floor)
    EXPECT_EQ(g, odd.Step(3.0, std::nan(""))) << i;
    EXPECT_TRUE(g.allFinite());
  }
  DrydenTurbulence nan_altitude(options), low(options);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(nan_altitude.Step(std::nan(""), 5.0), low.Step(0.0, 5.0)) << i;
}

TEST(DrydenTurbulence, NedOutputRotatesTheHorizontalAxesByTheMeanWindAzimuth) {
  DrydenTurbulenceOptions options;
  options.mean_wind_azimuth_rad = 0.5 * kPi;  // u axis toward east, v toward south
  DrydenTurbulence t(options);
  for (int i = 0; i < 20; ++i) {
    const Vec3 ned = t.Step(30.0, 10.0);
    const Vec3& uvw = t.gust_turbulence_axes_mps();
    EXPECT_NEAR(ned.x(), -uvw.y(), 1e-12);
    EXPECT_NEAR(ned.y(), uvw.x(), 1e-12);
    EXPECT_EQ(ned.z(), uvw.z());
    EXPECT_NEAR(ned.norm(), uvw.norm(), 1e-12);
  }
}

TEST(DrydenTurbulence, StationaryStartVersusStillAirStart) {
  // Over many seeds, the first sample has variance sigma^2 from a stationary start and sigma^2 (1 - e^{-2 dt/T}) for
  // u from still air (one exact step of the Gauss-Markov process from zero).
  const double altitude_m = 30.0, airspeed_mps = 10.0;
  const DrydenScales scales = ComputeDrydenScales(TurbulenceSeverity::kLight, altitude_m);
  const int seeds = 4000;
  for (const bool stationary : {true, false}) {
    DrydenTurbulenceOptions options;
    options.start_stationary = stationary;
    options.sample_time_s = 0.5;
    double sum_sq = 0.0;
    for (int seed = 0; seed < seeds; ++seed) {
      options.seed = static_cast<std::uint64_t>(seed) + 1000;
      DrydenTurbulence t(options);
      const double u = t.Step(altitude_m, airspeed_mps).x();
      sum_sq += u * u;
    }
    const double r = options.sample_time_s * airspeed_mps / scales.length_m[0];
    const double expected = scales.sigma_mps[0] * scales.sigma_mps[0] * (stationary ? 1.0 : -std::expm1(-2.0 * r));
    EXPECT_NEAR(sum_sq / seeds, expected, kVarianceRelTol * expected) << (stationary ? "stationary" : "still air");
  }
}

TEST(DrydenTurbulence, OptionsValidationNamesTheField) {
  EXPECT_FALSE(ValidateDrydenTurbulenceOptions(DrydenTurbulenceOptions{}).has_value());
  DrydenTurbulenceOptions o;
  o.sample_time_s = 0.0;
  ASSERT_TRUE(ValidateDrydenTurbulenceOptions(o).has_value());
  EXPECT_EQ(ValidateDrydenTurbulenceOptions(o)->rfind("sample_time_s must be", 0), 0u) << *ValidateDrydenTurbulenceOptions(o);
  o = {};
  o.min_airspeed_mps = -1.0;
  ASSERT_TRUE(ValidateDrydenTurbulenceOptions(o).has_value());
  EXPECT_EQ(ValidateDrydenTurbulenceOptions(o)->rfind("min_airspeed_mps must be", 0), 0u);
  o = {};
  o.mean_wind_azimuth_rad = std::nan("");
  ASSERT_TRUE(ValidateDrydenTurbulenceOptions(o).has_value());
  EXPECT_EQ(ValidateDrydenTurbulenceOptions(o)->rfind("mean_wind_azimuth_rad must be", 0), 0u);
}

}  // namespace
}  // namespace helitrack
