// Sensor models: noise statistics against the datasheet densities (chi-square bounds on sample variances), the
// specific force against rigid-body kinematics and against a finite difference of the integrated plant, GNSS latency,
// saturation and quantisation, determinism, and bad settings.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "helitrack/math/chi_square.hpp"
#include "helitrack/math/rk4.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/sensing.hpp"
#include "helitrack/sim/sensor_profiles.hpp"
#include "helitrack/sim/sensors.hpp"
#include "sensing_test_util.hpp"

namespace helitrack {
namespace {

constexpr double kG = 9.81;
// Two-sided bounds of the chi-square tests: 99.9 %, so the handful of independent checks in this file rarely
// fail by chance (each draw is seeded: a pass is reproducible).
constexpr double kChiSquareLow = 0.0005;
constexpr double kChiSquareHigh = 0.9995;

// (n - 1) s^2 / sigma^2 ~ chi2(n - 1) for a Gaussian sample of variance sigma^2.
void ExpectVarianceConsistent(const std::vector<double>& x, double sigma, const char* what) {
  const double n = static_cast<double>(x.size());
  double mean = 0.0;
  for (double v : x) mean += v / n;
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double statistic = ss / (sigma * sigma);
  EXPECT_GT(statistic, ChiSquareQuantile(kChiSquareLow, n - 1.0)) << what;
  EXPECT_LT(statistic, ChiSquareQuantile(kChiSquareHigh, n - 1.0)) << what;
}

ImuSensorSettings WhiteOnlyImu() {
  ImuSensorSettings s = RtkSensorProfile().imu;
  s.gyro_bias_turn_on_sigma_radps = s.accel_bias_turn_on_sigma_mps2 = 0.0;
  s.gyro_bias_random_walk_radps_rts = s.accel_bias_random_walk_mps2_rts = 0.0;
  s.gyro_resolution_radps = s.accel_resolution_mps2 = 0.0;
  return s;
}

TEST(ChiSquare, QuantilesMatchTables) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963985, 1e-8);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306, 1e-8);
  // Tables (Abramowitz & Stegun 26.8): Wilson-Hilferty to 0.1 % at 60 dof, 0.5 % at 3 dof.
  EXPECT_NEAR(ChiSquareQuantile(0.975, 60.0), 83.2977, 0.08);
  EXPECT_NEAR(ChiSquareQuantile(0.025, 60.0), 40.4817, 0.05);
  EXPECT_NEAR(ChiSquareQuantile(0.95, 3.0), 7.8147, 0.04);
  EXPECT_NEAR(ChiSquareQuantile(0.5, 300.0), 299.333, 0.01);
}

TEST(ImuSensor, WhiteNoiseVarianceIsDensitySquaredTimesRate) {
  const ImuSensorSettings s = WhiteOnlyImu();
  ImuSensor imu(s, kG);
  imu.Reset(SensorSeed(7, 0));
  ImuTruth rest;
  constexpr int kSamples = 4000;
  std::vector<std::vector<double>> gyro(3), accel(3);
  for (int k = 0; k < kSamples; ++k) {
    const ImuSample m = imu.Sample(k / s.rate_hz, rest);
    for (int i = 0; i < 3; ++i) {
      gyro[i].push_back(m.gyro_radps[i]);
      accel[i].push_back(m.accel_mps2[i] - (i == 2 ? -kG : 0.0));
    }
  }
  for (int i = 0; i < 3; ++i) {
    ExpectVarianceConsistent(gyro[i], s.gyro_noise_density_radps_rthz * std::sqrt(s.rate_hz), "gyro");
    ExpectVarianceConsistent(accel[i], s.accel_noise_density_mps2_rthz * std::sqrt(s.rate_hz), "accel");
  }
}

TEST(ImuSensor, BiasRandomWalkVarianceGrowsAsDensitySquaredTimesTime) {
  ImuSensorSettings s = WhiteOnlyImu();
  s.gyro_noise_density_radps_rthz = s.accel_noise_density_mps2_rthz = 0.0;
  s.gyro_bias_random_walk_radps_rts = 4e-5;
  constexpr int kRuns = 200, kSamples = 400;  // 2 s each
  std::vector<double> final_bias;
  for (int run = 0; run < kRuns; ++run) {
    ImuSensor imu(s, kG);
    imu.Reset(SensorSeed(100 + run, 0));
    for (int k = 0; k < kSamples; ++k) imu.Sample(k / s.rate_hz, ImuTruth{});
    for (int i = 0; i < 3; ++i) final_bias.push_back(imu.gyro_bias_radps()[i]);
  }
  // Each axis: b(T) ~ N(0, q^2 T), T = kSamples / rate; sum b^2 / (q^2 T) ~ chi2(3 kRuns).
  const double variance = s.gyro_bias_random_walk_radps_rts * s.gyro_bias_random_walk_radps_rts * kSamples / s.rate_hz;
  double statistic = 0.0;
  for (double b : final_bias) statistic += b * b / variance;
  const double dof = static_cast<double>(final_bias.size());
  EXPECT_GT(statistic, ChiSquareQuantile(kChiSquareLow, dof));
  EXPECT_LT(statistic, ChiSquareQuantile(kChiSquareHigh, dof));
}

TEST(ImuSensor, SpecificForceIncludesGravityAndTheLeverArm) {
  ImuSensorSettings s;
  s.position_body_m = Vec3(0.2, -0.1, 0.05);
  const ImuSensor imu(s, kG);
  // Level, at rest: the accelerometer reads the reaction to gravity, (0, 0, -g).
  ImuTruth rest;
  EXPECT_NEAR((imu.Ideal(0.0, rest).accel_mps2 - Vec3(0.0, 0.0, -kG)).norm(), 0.0, 1e-12);
  // Spinning at constant yaw rate r: the lever arm's centripetal -r^2 (x, y, 0); spinning up at rdot: rdot (-y, x, 0).
  ImuTruth spin;
  spin.omega_body_radps = Vec3(0.0, 0.0, 2.0);
  spin.omega_dot_body_radps2 = Vec3(0.0, 0.0, 3.0);
  const Vec3& r = s.position_body_m;
  const Vec3 expected(-4.0 * r.x() - 3.0 * r.y(), -4.0 * r.y() + 3.0 * r.x(), -kG);
  EXPECT_NEAR((imu.Ideal(0.0, spin).accel_mps2 - expected).norm(), 0.0, 1e-12);
  // Banked by phi at rest: f = -g R^T e3 = (0, -g sin phi, -g cos phi).
  ImuTruth banked;
  banked.body_to_ned = RotationBodyToNed(Vec3(0.3, 0.0, 0.0));
  EXPECT_NEAR((ImuSensor(ImuSensorSettings{}, kG).Ideal(0.0, banked).accel_mps2 -
               Vec3(0.0, -kG * std::sin(0.3), -kG * std::cos(0.3)))
                  .norm(),
              0.0, 1e-12);
}

TEST(ImuSensor, PlantTruthMatchesAFiniteDifferenceOfTheIntegratedPlant) {
  // The IMU's acceleration comes from PlantDerivative at the sample; check it against the central difference of the
  // velocity integrated by RK4 under a constant off-trim input (O(h^2) agreement).
  const HelicopterParameters params;
  const PlantOptions options;
  PlantState x;
  x.euler_rad = Vec3(0.1, -0.05, 0.3);
  x.omega_body_radps = Vec3(0.2, -0.1, 0.05);
  RotorInputs u = SolveHoverTrim(params, options.force_model).inputs;
  u.thrust_main_n *= 1.1;
  u.tilt_lon_rad += 0.02;
  const auto f = [&](double, const PlantState& s) { return PlantDerivative(params, options, s, u, Disturbance{}); };
  constexpr double kH = 1e-4;
  const PlantState ahead = Rk4Step(f, 0.0, x, kH);
  const PlantState behind = Rk4Step(f, 0.0, x, -kH);
  const ImuTruth truth = ImuTruthFromPlant(x, f(0.0, x), Vec3::Zero());
  const Vec3 fd_accel = (ahead.velocity_ned_mps - behind.velocity_ned_mps) / (2.0 * kH);
  const Vec3 fd_omega_dot = (ahead.omega_body_radps - behind.omega_body_radps) / (2.0 * kH);
  EXPECT_NEAR((truth.acceleration_ned_mps2 - fd_accel).norm(), 0.0, 1e-6);
  EXPECT_NEAR((truth.omega_dot_body_radps2 - fd_omega_dot).norm(), 0.0, 1e-6);
}

TEST(ImuSensor, SaturatesAndQuantises) {
  ImuSensorSettings s = WhiteOnlyImu();
  s.gyro_noise_density_radps_rthz = s.accel_noise_density_mps2_rthz = 0.0;
  s.gyro_range_radps = 1.0;
  s.gyro_resolution_radps = 0.01;
  s.accel_resolution_mps2 = 0.05;
  ImuSensor imu(s, kG);
  ImuTruth t;
  t.omega_body_radps = Vec3(3.0, -0.123, 0.5);
  const ImuSample m = imu.Sample(0.0, t);
  EXPECT_DOUBLE_EQ(m.gyro_radps.x(), 1.0);
  EXPECT_NEAR(m.gyro_radps.y(), -0.12, 1e-12);
  EXPECT_NEAR(m.accel_mps2.z(), -9.8, 1e-12);  // -9.81 to the nearest 0.05
  // The axis at full scale is flagged (what the filter widens its covariance by), the others are not.
  EXPECT_EQ(m.gyro_clipped, (std::array<bool, 3>{true, false, false}));
  EXPECT_EQ(m.accel_clipped, (std::array<bool, 3>{false, false, false}));
  ImuSensorSettings a = s;
  a.accel_range_mps2 = 9.0;
  ImuSensor accel(a, kG);
  const ImuSample level = accel.Sample(0.0, ImuTruth{});  // reads (0, 0, -g), beyond 9 m/s^2 on z
  EXPECT_EQ(level.accel_clipped, (std::array<bool, 3>{false, false, true}));
  EXPECT_DOUBLE_EQ(level.accel_mps2.z(), -9.0);
  EXPECT_EQ(level.gyro_clipped, (std::array<bool, 3>{false, false, false}));
}

TEST(GnssSensor, DeliversAfterTheLatencyStampedWithTheTimeOfValidity) {
  GnssSensorSettings s;
  s.rate_hz = 10.0;
  s.latency_s = 0.11;
  GnssSensor gnss(s);
  gnss.Reset(3);
  const test::AnalyticFlight flight;
  constexpr double kStep = 0.001;
  int delivered = 0;
  for (long k = 0; k <= 3000; ++k) {
    const double t = k * kStep;
    if (k % 100 == 0) {
      const test::RigidBodyTruth truth = flight.At(t);
      gnss.Sample(t, truth.position_ned_m, truth.velocity_ned_mps);
    }
    GnssSample g;
    while (gnss.PopArrived(t, &g)) {
      ++delivered;
      EXPECT_NEAR(t - g.time_s, s.latency_s, 1e-9);  // arrives exactly one latency after its validity
      const test::RigidBodyTruth at_validity = flight.At(g.time_s);
      EXPECT_EQ((g.position_ned_m - at_validity.position_ned_m).norm(), 0.0);  // noise-free: the truth then
      EXPECT_EQ((g.velocity_ned_mps - at_validity.velocity_ned_mps).norm(), 0.0);
    }
  }
  EXPECT_EQ(delivered, 29);  // validity 0.0 ... 2.8 s; 2.9 s arrives at 3.01 s, after the end
}

// Every solution of a receiver at rest at the origin, `count` samples on its grid, delivered without latency.
template <class OnSolution>
void ForEachSolutionAtRest(GnssSensorSettings s, std::uint64_t seed, int count, OnSolution on_solution) {
  s.latency_s = 0.0;
  GnssSensor gnss(s);
  gnss.Reset(seed);
  for (int k = 0; k < count; ++k) {
    const double t = k / s.rate_hz;
    gnss.Sample(t, Vec3::Zero(), Vec3::Zero());
    GnssSample g;
    while (gnss.PopArrived(t, &g)) on_solution(g);
  }
}

TEST(GnssSensor, NoiseVarianceMatchesTheProfileAndOutagesDropSolutions) {
  GnssSensorSettings s = StandardSensorProfile().gnss;
  s.outage_start_s = 10.0;
  s.outage_duration_s = 5.0;
  std::vector<double> north, down_velocity;
  int in_outage = 0;
  ForEachSolutionAtRest(s, 11, 3000, [&](const GnssSample& g) {
    north.push_back(g.position_ned_m.x());
    down_velocity.push_back(g.velocity_ned_mps.z());
    if (g.time_s >= 10.0 && g.time_s < 15.0) ++in_outage;
  });
  EXPECT_EQ(in_outage, 0);
  EXPECT_EQ(north.size(), 3000u - 50u);
  ExpectVarianceConsistent(north, s.position_sigma_m.x(), "gnss north");
  ExpectVarianceConsistent(down_velocity, s.velocity_sigma_mps.z(), "gnss down velocity");
}

// The position errors of a receiver at rest at the origin, one row per solution.
std::vector<Vec3> GnssPositionErrors(const GnssSensorSettings& settings, std::uint64_t seed, int count) {
  std::vector<Vec3> errors;
  errors.reserve(static_cast<std::size_t>(count));
  ForEachSolutionAtRest(settings, seed, count, [&](const GnssSample& g) { errors.push_back(g.position_ned_m); });
  return errors;
}

// The sample autocorrelation at lag m of the unit error z = e / sigma, pooled over the three axes (known zero mean):
// r_m = sum z_k z_k+m / sum z_k^2.
double PooledAutocorrelation(const std::vector<Vec3>& e, const Vec3& sigma, int lag) {
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k + lag < e.size(); ++k) {
    const Vec3 z0 = e[k].cwiseQuotient(sigma), z1 = e[k + lag].cwiseQuotient(sigma);
    num += z0.dot(z1);
    den += z0.squaredNorm();
  }
  return num / den;
}

// A first-order Gauss-Markov error of correlation time T sampled every dt is AR(1) with phi = exp(-dt / T): its
// autocorrelation at lag tau = m dt is exp(-tau / T) and its variance sigma^2. Sampling bounds (N solutions, three
// independent axes pooled): Bartlett's formula for AR(1), Var r_m = [(1 + phi^2)(1 - phi^2m) / (1 - phi^2) -
// 2 m phi^2m] / N, and Var s^2 = 2 sigma^4 (1 + phi^2) / (1 - phi^2) / N, each divided by 3, at 3.29 sigma (99.9 %).
// Without a correlation time (the profile's default) the error is white: r_1 within 3.29 / sqrt(3 N) of 0.
// Records when each GNSS solution reaches the estimator and what time of validity it is stamped with.
class GnssStampRecorder final : public StateEstimator {
 public:
  GnssStampRecorder(const double* now_s, std::vector<std::pair<double, double>>* fed) : now_s_(now_s), fed_(fed) {}
  void Reset() noexcept override {}
  void FeedImu(const ImuSample&) noexcept override {}
  void FeedGnss(const GnssSample& sample) noexcept override { fed_->emplace_back(*now_s_, sample.time_s); }
  void FeedMagnetometer(const MagnetometerSample&) noexcept override {}
  void FeedYaw(const YawSample&) noexcept override {}
  void FeedBaro(const BaroSample&) noexcept override {}
  EstimatorStatus Output(EstimatorOutput* output) const noexcept override {
    *output = EstimatorOutput{};
    return output->status;
  }
  const EstimatorCounters& counters() const noexcept override { return counters_; }

 private:
  const double* now_s_;
  std::vector<std::pair<double, double>>* fed_;
  EstimatorCounters counters_;
};

// A GNSS time stamp error (GnssSensorSettings::time_stamp_error_s) moves the stamp the estimator is given, not the
// arrival: solutions valid at k / 10 Hz still arrive one latency (0.11 s) later, stamped 0.05 s late; the filter's
// horizon covers the latency the stamps show (0.06 s) plus one IMU period.
TEST(Sensors, AGnssTimeStampErrorShiftsTheStampNotTheArrival) {
  constexpr double kStep = 0.001, kStampError = 0.05;
  SensingSettings settings;
  settings.sensors = RtkSensorProfile();
  settings.sensors.gnss.time_stamp_error_s = kStampError;
  double now = 0.0;
  std::vector<std::pair<double, double>> fed;
  settings.make_estimator = [&]() { return std::make_unique<GnssStampRecorder>(&now, &fed); };
  SensingLoop loop(settings, kStep, kG);
  const PlantState at_rest{};
  for (long j = 0; j < 2000; ++j) {
    now = static_cast<double>(j) * kStep;
    loop.Step(j, now, at_rest, Disturbance{}, &at_rest);
  }
  ASSERT_GE(fed.size(), 18u);
  const double latency = settings.sensors.gnss.latency_s;
  for (const auto& [arrival, stamp] : fed) {
    const double validity = stamp - kStampError;
    EXPECT_NEAR(arrival - validity, latency, 1e-9) << stamp;
    EXPECT_NEAR(validity * settings.sensors.gnss.rate_hz, std::round(validity * settings.sensors.gnss.rate_hz), 1e-6);
  }
  const SensorSettings datasheet = RtkSensorProfile();
  EXPECT_NEAR(EkfSettingsFromSensors(datasheet, settings.sensors, kG).fusion_horizon_s,
              latency - kStampError + 1.0 / datasheet.imu.rate_hz, 1e-12);
  EXPECT_NEAR(EkfSettingsFromSensors(datasheet, kG).fusion_horizon_s, latency + 1.0 / datasheet.imu.rate_hz, 1e-12);
}

TEST(GnssSensor, GaussMarkovErrorHasExponentialAutocorrelationAndTheProfileSigma) {
  constexpr int kSolutions = 100000;
  constexpr double kBound = 3.29;  // two-sided 99.9 %
  GnssSensorSettings s = RtkSensorProfile().gnss;
  s.correlation_time_s = 1.0;
  const std::vector<Vec3> e = GnssPositionErrors(s, 21, kSolutions);
  ASSERT_EQ(e.size(), static_cast<std::size_t>(kSolutions));
  const double n = 3.0 * kSolutions;
  const double dt = 1.0 / s.rate_hz;
  const double phi = std::exp(-dt / s.correlation_time_s);
  for (const int lag : {1, 5, 10, 20}) {
    const double tau = lag * dt;
    const double p2m = std::pow(phi, 2.0 * lag);
    const double sd = std::sqrt(((1.0 + phi * phi) * (1.0 - p2m) / (1.0 - phi * phi) - 2.0 * lag * p2m) / n);
    const double r = PooledAutocorrelation(e, s.position_sigma_m, lag);
    EXPECT_NEAR(r, std::exp(-tau / s.correlation_time_s), kBound * sd) << "lag " << tau << " s";
    RecordProperty("autocorrelation_lag_" + std::to_string(lag), std::to_string(r));
  }
  double unit_variance = 0.0;
  for (const Vec3& x : e) unit_variance += x.cwiseQuotient(s.position_sigma_m).squaredNorm() / n;
  EXPECT_NEAR(unit_variance, 1.0, kBound * std::sqrt(2.0 * (1.0 + phi * phi) / (1.0 - phi * phi) / n));

  const GnssSensorSettings white = RtkSensorProfile().gnss;
  ASSERT_EQ(white.correlation_time_s, 0.0);
  const std::vector<Vec3> w = GnssPositionErrors(white, 21, kSolutions);
  EXPECT_NEAR(PooledAutocorrelation(w, white.position_sigma_m, 1), 0.0, kBound / std::sqrt(n));
  // Deterministic for a seed: the same stream again, another seed another.
  EXPECT_EQ(GnssPositionErrors(s, 21, 50), std::vector<Vec3>(e.begin(), e.begin() + 50));
  EXPECT_NE(GnssPositionErrors(s, 22, 50), std::vector<Vec3>(e.begin(), e.begin() + 50));
}

// The receiver reports the fix and the 1-sigma it flies (UBX-NAV-PVT fixType / carrSoln, hAcc, vAcc, sAcc); in a fix
// loss window it reports the fallback fix with its accuracy, and its error has that sigma (chi-square, 99.9 %); after
// the window it recovers the nominal fix.
TEST(GnssSensor, ReportsItsFixAndAccuracyAndLosesAndRecoversTheFix) {
  GnssSensorSettings s = RtkSensorProfile().gnss;
  s.fix_loss_start_s = 10.0;
  s.fix_loss_duration_s = 50.0;
  std::vector<double> lost_north, lost_down;
  int fixed = 0, lost = 0;
  ForEachSolutionAtRest(s, 4, 1000, [&](const GnssSample& g) {
    const bool in_loss = g.time_s >= 10.0 - 1e-9 && g.time_s < 60.0 - 1e-9;
    const Vec3& sigma = in_loss ? s.fix_loss_position_sigma_m : s.position_sigma_m;
    EXPECT_EQ(g.fix_type, in_loss ? GnssFixType::kThreeD : GnssFixType::kRtkFixed) << g.time_s;
    EXPECT_EQ(g.horizontal_accuracy_m, std::max(sigma.x(), sigma.y())) << g.time_s;
    EXPECT_EQ(g.vertical_accuracy_m, sigma.z()) << g.time_s;
    EXPECT_EQ(g.speed_accuracy_mps, s.velocity_sigma_mps.maxCoeff()) << g.time_s;
    if (in_loss) {
      ++lost;
      lost_north.push_back(g.position_ned_m.x());
      lost_down.push_back(g.position_ned_m.z());
    } else {
      ++fixed;
    }
  });
  EXPECT_EQ(lost, 500);
  EXPECT_EQ(fixed, 500);
  EXPECT_GT(s.fix_loss_position_sigma_m.x(), 100.0 * s.position_sigma_m.x());  // the RTK profile's fallback
  ExpectVarianceConsistent(lost_north, s.fix_loss_position_sigma_m.x(), "gnss north after a fix loss");
  ExpectVarianceConsistent(lost_down, s.fix_loss_position_sigma_m.z(), "gnss down after a fix loss");
}

TEST(HeadingSensor, MagnetometerReadsTheEarthFieldInBodyAxesPlusHardIron) {
  HeadingSensorSettings s;
  s.hard_iron_body_t = Vec3(1e-6, -2e-6, 0.5e-6);
  HeadingSensor mag(s);
  const Mat3 r = RotationBodyToNed(Vec3(0.1, 0.2, 1.2));
  const MagnetometerSample m = mag.SampleMagnetometer(0.0, r);
  EXPECT_NEAR((m.field_body_t - (r.transpose() * s.field_ned_t + s.hard_iron_body_t)).norm(), 0.0, 1e-18);
}

TEST(BaroSensor, NoiseAndDriftStatistics) {
  BaroSensorSettings s = RtkSensorProfile().baro;
  s.drift_random_walk_mrts = 0.0;
  BaroSensor baro(s);
  baro.Reset(5);
  std::vector<double> altitude;
  for (int k = 0; k < 3000; ++k) altitude.push_back(baro.Sample(k / s.rate_hz, -10.0).altitude_m - 10.0);
  ExpectVarianceConsistent(altitude, s.noise_m, "baro");
}

TEST(Sensors, SameSeedGivesBitIdenticalStreamsAndAnotherSeedDoesNot) {
  const SensorSettings s = RtkSensorProfile();
  const test::AnalyticFlight flight;
  const auto stream = [&](std::uint64_t seed) {
    ImuSensor imu(s.imu, kG);
    GnssSensor gnss(s.gnss);
    HeadingSensor mag(s.heading);
    BaroSensor baro(s.baro);
    imu.Reset(SensorSeed(seed, 0));
    gnss.Reset(SensorSeed(seed, 1));
    mag.Reset(SensorSeed(seed, 2));
    baro.Reset(SensorSeed(seed, 3));
    std::vector<double> out;
    for (int k = 0; k < 400; ++k) {
      const double t = k * 0.005;
      const test::RigidBodyTruth truth = flight.At(t);
      const ImuSample m = imu.Sample(t, test::ToImuTruth(truth));
      out.insert(out.end(), {m.gyro_radps.x(), m.accel_mps2.y()});
      if (k % 20 == 0) gnss.Sample(t, truth.position_ned_m, truth.velocity_ned_mps);
      GnssSample g;
      while (gnss.PopArrived(t, &g)) out.push_back(g.position_ned_m.x());
      if (k % 4 == 0) {
        out.push_back(mag.SampleMagnetometer(t, truth.body_to_ned).field_body_t.z());
        out.push_back(baro.Sample(t, truth.position_ned_m.z()).altitude_m);
      }
    }
    return out;
  };
  const std::vector<double> a = stream(42), b = stream(42), c = stream(43);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;  // bit for bit
  int differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differing += a[i] != c[i];
  EXPECT_GT(differing, static_cast<int>(a.size()) / 2);
}

TEST(Sensors, BadSettingsNameTheKey) {
  SensorSettings s = RtkSensorProfile();
  EXPECT_FALSE(ValidateSensorSettings(s, 0.001).has_value());
  s.imu.gyro_noise_density_radps_rthz = -1.0;
  EXPECT_NE(ValidateSensorSettings(s, 0.001).value_or("").find("sensors.imu.gyro_noise_density_radps_rthz"),
            std::string::npos);
  s = RtkSensorProfile();
  s.gnss.rate_hz = 30.0;  // 33.3 ms is no multiple of 1 ms
  EXPECT_NE(ValidateSensorSettings(s, 0.001).value_or("").find("sensors.gnss.rate_hz"), std::string::npos);
  s = RtkSensorProfile();
  s.imu.rate_hz = 300.0;
  EXPECT_NE(ValidateSensorSettings(s, 0.001).value_or("").find("sensors.imu.rate_hz"), std::string::npos);
}

}  // namespace
}  // namespace helitrack
