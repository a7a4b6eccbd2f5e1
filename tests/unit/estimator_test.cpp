// The error-state EKF against an analytic flight (sensing_test_util.hpp) with the RTK profile's sensors:
// Monte Carlo consistency (NEES of position, velocity, attitude and NIS of the GNSS innovations inside their 95 %
// chi-square intervals), bias convergence, delayed-measurement handling, innovation gating, GNSS outage, alignment.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/math/chi_square.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/sensing.hpp"
#include "helitrack/sim/sensor_profiles.hpp"
#include "helitrack/sim/sensors.hpp"
#include "sensing_test_util.hpp"

namespace helitrack {
namespace {

constexpr double kG = 9.81;
constexpr double kImuPeriodS = 0.005;
constexpr double kAlignS = 2.0;

// The filter knows its sensors' datasheets (EkfSettingsFromSensors, as the simulator builds it).
ErrorStateEkfSettings FilterFor(const SensorSettings& s) {
  ErrorStateEkfSettings f = EkfSettingsFromSensors(s, kG);
  f.fusion_horizon_s = std::max(0.15, s.gnss.latency_s + kImuPeriodS);
  f.alignment_duration_s = kAlignS;
  return f;
}

SensorSettings RtkSensors() { return RtkSensorProfile(); }

SensorSettings WithLeverArm(SensorSettings s) {
  s.imu.position_body_m = Vec3(0.1, -0.05, 0.15);  // the lever arm is part of the model being checked
  return s;
}

struct Errors {
  Vec3 position, velocity, attitude;
};

// Error of the filter's state (at its fusion horizon) against the truth at that time: IMU point, NED attitude error
// R_true = Exp(dtheta) R.
Errors FilterErrors(const ErrorStateEkf& ekf, const test::AnalyticFlight& flight, const Vec3& imu_position_body) {
  const test::RigidBodyTruth t = flight.At(ekf.filter_time_s());
  const NavigationState& x = ekf.filter_state();
  Errors e;
  e.position = t.position_ned_m + t.body_to_ned * imu_position_body - x.position_ned_m;
  e.velocity = t.velocity_ned_mps + t.body_to_ned * t.omega_body_radps.cross(imu_position_body) - x.velocity_ned_mps;
  const Eigen::AngleAxisd d(Eigen::Quaterniond(t.body_to_ned) * x.attitude.conjugate());
  e.attitude = d.angle() * d.axis();
  return e;
}

double Nees(const Vec3& e, const Mat3& p) { return e.dot(p.ldlt().solve(e)); }

// The filter's NEES of position, velocity and attitude (3 dof each) against the analytic flight, at its horizon.
Vec3 FilterNees(const ErrorStateEkf& ekf, const Vec3& imu_position_body) {
  const Errors e = FilterErrors(ekf, test::AnalyticFlight{}, imu_position_body);
  const auto& p = ekf.covariance();
  return Vec3(Nees(e.position, p.block<3, 3>(0, 0)), Nees(e.velocity, p.block<3, 3>(3, 3)),
              Nees(e.attitude, p.block<3, 3>(6, 6)));
}

struct RunOptions {
  std::uint64_t seed = 1;
  double duration_s = 20.0;
  SensorSettings sensors = RtkSensors();
  std::function<void(ErrorStateEkfSettings*)> tune_filter;
  /// Alters a GNSS solution before the filter sees it (fault injection); may drop it by returning false.
  std::function<bool(GnssSample*)> corrupt_gnss;
  /// Called after every IMU sample once aligned.
  std::function<void(ErrorStateEkf&, double)> observe;
  /// Alters the truth at time t before the sensors sample it (e.g. a velocity step).
  std::function<void(double, test::RigidBodyTruth*)> alter_truth;
};

// Flies the analytic flight: at rest for the alignment, then moving from t = 0; sensors on their grids (multiples of
// the IMU period), GNSS delivered after its latency.
void FlyFilter(const RunOptions& o, const test::AnalyticFlight& flight = test::AnalyticFlight{}) {
  const SensorSettings& s = o.sensors;
  ImuSensor imu(s.imu, kG);
  GnssSensor gnss(s.gnss);
  HeadingSensor heading(s.heading);
  BaroSensor baro(s.baro);
  imu.Reset(SensorSeed(o.seed, 0));
  gnss.Reset(SensorSeed(o.seed, 1));
  heading.Reset(SensorSeed(o.seed, 2));
  baro.Reset(SensorSeed(o.seed, 3));
  ErrorStateEkfSettings fs = FilterFor(s);
  if (o.tune_filter) o.tune_filter(&fs);
  ErrorStateEkf ekf(fs);
  const long start = -std::lround(kAlignS / kImuPeriodS) - 2;
  const long end = std::lround(o.duration_s / kImuPeriodS);
  const long gnss_every = std::lround(1.0 / (s.gnss.rate_hz * kImuPeriodS));
  const long heading_every = std::lround(1.0 / (s.heading.rate_hz * kImuPeriodS));
  const long baro_every = std::lround(1.0 / (s.baro.rate_hz * kImuPeriodS));
  for (long k = start; k <= end; ++k) {
    const double t = k * kImuPeriodS;
    test::RigidBodyTruth truth = flight.At(t);
    if (o.alter_truth) o.alter_truth(t, &truth);
    if (k % gnss_every == 0) gnss.Sample(t, truth.position_ned_m, truth.velocity_ned_mps);
    GnssSample g;
    while (gnss.PopArrived(t, &g)) {
      if (!o.corrupt_gnss || o.corrupt_gnss(&g)) ekf.FeedGnss(g);
    }
    if (k % heading_every == 0) {
      if (s.heading.type == HeadingSensorType::kMagnetometer) {
        ekf.FeedMagnetometer(heading.SampleMagnetometer(t, truth.body_to_ned));
      } else {
        ekf.FeedYaw(heading.SampleYaw(t, truth.euler_rad.z()));
      }
    }
    if (k % baro_every == 0) ekf.FeedBaro(baro.Sample(t, truth.position_ned_m.z()));
    ekf.FeedImu(imu.Sample(t, test::ToImuTruth(truth)));
    EstimatorOutput out;
    if (o.observe && ekf.Output(&out) != EstimatorStatus::kAligning) o.observe(ekf, t);
  }
}

TEST(ErrorStateEkf, AlignsAtRestThenReportsOk) {
  const SensorSettings s = RtkSensors();
  ImuSensor imu(s.imu, kG);
  imu.Reset(9);
  HeadingSensor heading(s.heading);
  ErrorStateEkf ekf(FilterFor(s));
  const test::AnalyticFlight flight;
  const test::RigidBodyTruth rest = flight.At(-1.0);
  EstimatorOutput out;
  for (int k = 0; k < 300; ++k) {  // 1.5 s: shorter than the alignment
    ekf.FeedMagnetometer(heading.SampleMagnetometer(k * kImuPeriodS, rest.body_to_ned));
    ekf.FeedBaro(BaroSample{k * kImuPeriodS, 5.0});
    ekf.FeedImu(imu.Sample(k * kImuPeriodS, test::ToImuTruth(rest)));
  }
  EXPECT_EQ(ekf.Output(&out), EstimatorStatus::kAligning);  // and no GNSS yet
  for (int k = 300; k < 500; ++k) ekf.FeedImu(imu.Sample(k * kImuPeriodS, test::ToImuTruth(rest)));
  EXPECT_EQ(ekf.Output(&out), EstimatorStatus::kAligning);  // 2.5 s, still no GNSS
  ekf.FeedGnss(GnssSample{2.4, rest.position_ned_m, Vec3::Zero()});
  ekf.FeedImu(imu.Sample(2.5, test::ToImuTruth(rest)));
  ASSERT_EQ(ekf.Output(&out), EstimatorStatus::kOk);
  // Roll and pitch from the mean specific force: off by the accelerometer bias over g, which the filter's attitude
  // covariance says (correlated with its bias covariance).
  const Vec3 tilt_error = (out.measurement.euler_rad - rest.euler_rad).head<3>();
  EXPECT_LT(std::abs(tilt_error.x()), 4.0 * out.attitude_sigma_rad.x());
  EXPECT_LT(std::abs(tilt_error.y()), 4.0 * out.attitude_sigma_rad.y());
  EXPECT_LT(std::abs(WrapAngle(tilt_error.z())), 4.0 * out.attitude_sigma_rad.z());  // read through the tilt
  EXPECT_NEAR((out.gyro_bias_radps - imu.gyro_bias_radps()).norm(), 0.0, 2e-4);
}

// Average NEES over Monte Carlo runs at fixed times, and the GNSS NIS over all updates from the alignment on. With N
// runs, N * ANEES ~ chi2(N k) if the filter is consistent (Bar-Shalom, Li, Kirubarajan 2001, 5.4.2). The NEES here
// over the long run, 8 to 19.5 s; ConsistentFromAlignment* below check the first 8 s with 32 runs.
TEST(ErrorStateEkf, MonteCarloNeesAndNisInsideTheir95PercentIntervals) {
  constexpr int kRuns = 16;
  constexpr double kDuration = 20.0;
  const std::vector<double> checks = {8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 19.5};
  const SensorSettings sensors = WithLeverArm(RtkSensors());
  std::vector<Vec3> nees_sum(checks.size(), Vec3::Zero());  // (position, velocity, attitude)
  double nis_position_sum = 0.0, nis_velocity_sum = 0.0;
  long nis_count = 0;
  for (int run = 0; run < kRuns; ++run) {
    RunOptions o;
    o.seed = 1000 + run;
    o.duration_s = kDuration;
    o.sensors = sensors;
    std::size_t next = 0;
    o.observe = [&](ErrorStateEkf& ekf, double) {
      double pn = 0.0, vn = 0.0;
      if (ekf.TakeGnssNis(&pn, &vn)) {
        nis_position_sum += pn;
        nis_velocity_sum += vn;
        ++nis_count;
      }
      if (next < checks.size() && ekf.filter_time_s() >= checks[next] - 1e-9) {
        nees_sum[next] += FilterNees(ekf, sensors.imu.position_body_m);
        ++next;
      }
    };
    FlyFilter(o);
    ASSERT_EQ(next, checks.size());
  }
  const double low = ChiSquareQuantile(0.025, 3.0 * kRuns) / kRuns;
  const double high = ChiSquareQuantile(0.975, 3.0 * kRuns) / kRuns;
  int outside = 0;
  Vec3 mean = Vec3::Zero();
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const Vec3 anees = nees_sum[i] / kRuns;
    mean += anees / static_cast<double>(checks.size());
    for (int j = 0; j < 3; ++j) outside += anees[j] < low || anees[j] > high;
    RecordProperty("anees_t" + std::to_string(i), std::to_string(anees.x()) + " " + std::to_string(anees.y()) +
                                                      " " + std::to_string(anees.z()));
  }
  // At each time the interval holds with 95 %: of 21 checks expect ~1 outside; allow 3 (P(>3) ~ 2 %).
  EXPECT_LE(outside, 3) << "ANEES (pos, vel, att) averaged over time: " << mean.transpose() << ", interval [" << low
                        << ", " << high << "]";
  for (int j = 0; j < 3; ++j) {
    EXPECT_GT(mean[j], low) << j;
    EXPECT_LT(mean[j], high) << j;
  }
  // Innovations: sum of NIS over M updates ~ chi2(3 M).
  const double m = static_cast<double>(nis_count);
  EXPECT_GT(nis_position_sum, ChiSquareQuantile(0.025, 3.0 * m));
  EXPECT_LT(nis_position_sum, ChiSquareQuantile(0.975, 3.0 * m));
  EXPECT_GT(nis_velocity_sum, ChiSquareQuantile(0.025, 3.0 * m));
  EXPECT_LT(nis_velocity_sum, ChiSquareQuantile(0.975, 3.0 * m));
}

// Consistency from the alignment on, with the datasheet's 20 mg turn-on accelerometer bias. At rest the bias tilts
// the aligned attitude by ~1 deg and, through the magnetic dip, the heading by ~2 deg; their product and the
// heading's curvature in the tilt (~1e-3 rad) are larger than the magnetometer's heading noise (6e-4 rad, fused 50
// times a second). To first order the attitude ANEES was 17 at 0.2 s, 48 at 1 s and 6.5 at 6 s
// against [2.21, 3.91]; the second-order alignment, the heading-curvature consider state and the velocity's
// second-order mean (error_state_ekf.cpp) are what this test holds. Each case's ANEES is recorded
// (--gtest_output=xml) for docs/sensing.md.
std::vector<Vec3> AneesFromAlignment(const SensorSettings& sensors, const std::vector<double>& checks, int runs) {
  std::vector<Vec3> sum(checks.size(), Vec3::Zero());
  for (int run = 0; run < runs; ++run) {
    RunOptions o;
    o.seed = 2000 + run;
    o.duration_s = checks.back() + 0.5;  // the filter runs its fusion horizon behind
    o.sensors = sensors;
    std::size_t next = 0;
    o.observe = [&](ErrorStateEkf& ekf, double) {
      if (next < checks.size() && ekf.filter_time_s() >= checks[next] - 1e-9) {
        sum[next] += FilterNees(ekf, sensors.imu.position_body_m) / runs;
        ++next;
      }
    };
    FlyFilter(o);
  }
  return sum;
}

// ANEES of (position, velocity, attitude) at every check, 32 runs: of the 3 x 10 checks at 95 % each expect 1.5
// outside; at most 3 may be (P(> 3) ~ 6 %). HELITRACK_NEES_RUNS=N runs N instead (the intervals narrow as 1 / sqrt N;
// docs/sensing.md quotes 128).
void ExpectConsistentFromAlignment(const SensorSettings& sensors, const std::string& name) {
  const char* runs_env = std::getenv("HELITRACK_NEES_RUNS");
  const int kRuns = runs_env != nullptr ? std::max(1, std::atoi(runs_env)) : 32;
  const std::vector<double> checks = {0.2, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0};
  const std::vector<Vec3> anees = AneesFromAlignment(sensors, checks, kRuns);
  const double low = ChiSquareQuantile(0.025, 3.0 * kRuns) / kRuns;
  const double high = ChiSquareQuantile(0.975, 3.0 * kRuns) / kRuns;
  int outside = 0;
  std::string table;
  for (std::size_t i = 0; i < checks.size(); ++i) {
    for (int j = 0; j < 3; ++j) outside += anees[i][j] < low || anees[i][j] > high;
    char row[96];
    std::snprintf(row, sizeof(row), "%.1f s: %.2f %.2f %.2f; ", checks[i], anees[i].x(), anees[i].y(), anees[i].z());
    table += row;
    // Far outside at any one check is a defect whatever the count: 1.5 x the bound is P < 1e-6 for a consistent
    // filter.
    EXPECT_LT(anees[i].maxCoeff(), 1.5 * high) << name << " at " << checks[i] << " s";
  }
  ::testing::Test::RecordProperty("anees_" + name, table);
  EXPECT_LE(outside, 3) << name << ": interval [" << low << ", " << high << "]; " << table;
}

TEST(ErrorStateEkf, ConsistentFromAlignmentWithTheTurnOnAccelBias) {
  ExpectConsistentFromAlignment(WithLeverArm(RtkSensors()), "magnetometer_20mg");
}

TEST(ErrorStateEkf, ConsistentFromAlignmentWithoutATurnOnAccelBias) {
  SensorSettings no_bias = WithLeverArm(RtkSensors());
  no_bias.imu.accel_bias_turn_on_sigma_mps2 = 0.0;  // the filter still assumes its 20 mg spread
  ExpectConsistentFromAlignment(no_bias, "magnetometer_no_bias");
}

TEST(ErrorStateEkf, ConsistentFromAlignmentWithADualAntennaYaw) {
  // The heading read directly (no dip): its curvature in the tilt is the yaw's of a tilted x axis.
  SensorSettings yaw = WithLeverArm(RtkSensors());
  yaw.heading.type = HeadingSensorType::kGnssYaw;
  yaw.heading.yaw_noise_rad = 0.0070;  // the filter's default yaw_sigma_rad
  ExpectConsistentFromAlignment(yaw, "gnss_yaw_20mg");
}

TEST(ErrorStateEkf, BiasEstimatesConvergeToTheInjectedBiases) {
  SensorSettings sensors = RtkSensors();
  sensors.imu.gyro_bias_random_walk_radps_rts = sensors.imu.accel_bias_random_walk_mps2_rts = 0.0;
  RunOptions o;
  o.seed = 77;
  o.duration_s = 40.0;
  o.sensors = sensors;
  ImuSensor reference(sensors.imu, kG);  // the same seed draws the same turn-on biases
  reference.Reset(SensorSeed(o.seed, 0));
  const Vec3 gyro_bias = reference.gyro_bias_radps(), accel_bias = reference.accel_bias_mps2();
  ASSERT_GT(accel_bias.norm(), 0.05);  // a bias worth finding (20 mg class)
  Vec3 gyro_estimate, accel_estimate, gyro_sigma, accel_sigma;
  o.observe = [&](ErrorStateEkf& ekf, double) {
    gyro_estimate = ekf.filter_state().gyro_bias_radps;
    accel_estimate = ekf.filter_state().accel_bias_mps2;
    gyro_sigma = ekf.covariance().diagonal().segment<3>(12).cwiseSqrt();
    accel_sigma = ekf.covariance().diagonal().segment<3>(9).cwiseSqrt();
  };
  FlyFilter(o);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(accel_estimate[i] - accel_bias[i]), 3.0 * accel_sigma[i]) << i;
    EXPECT_LT(std::abs(gyro_estimate[i] - gyro_bias[i]), 3.0 * gyro_sigma[i]) << i;
    // Converged: the uncertainty is a tenth of the turn-on spread and the error a tenth of the bias.
    EXPECT_LT(accel_sigma[i], 0.1 * sensors.imu.accel_bias_turn_on_sigma_mps2) << i;
  }
  EXPECT_LT((accel_estimate - accel_bias).norm(), 0.1 * accel_bias.norm());
  EXPECT_LT((gyro_estimate - gyro_bias).norm(), 0.05 * gyro_bias.norm());
}

double PositionRmsWithLatency(bool compensate, double latency_s) {
  SensorSettings sensors = RtkSensors();
  sensors.gnss.latency_s = latency_s;
  RunOptions o;
  o.seed = 5;
  o.duration_s = 20.0;
  o.sensors = sensors;
  o.tune_filter = [&](ErrorStateEkfSettings* f) {
    f->compensate_gnss_delay = compensate;
    f->fusion_horizon_s = compensate ? latency_s + 0.01 : 0.0;
  };
  double sum = 0.0;
  long n = 0;
  const test::AnalyticFlight flight;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    if (t < 2.0) return;
    EstimatorOutput out;
    ekf.Output(&out);
    sum += (out.measurement.position_ned_m - flight.At(t).position_ned_m).squaredNorm();
    ++n;
  };
  FlyFilter(o, flight);
  return std::sqrt(sum / static_cast<double>(n));
}

TEST(ErrorStateEkf, DelayedGnssFusedAtItsTimeOfValidityBeatsFusingItAsCurrent) {
  const double delayed = PositionRmsWithLatency(true, 0.2);
  const double as_current = PositionRmsWithLatency(false, 0.2);
  // Fused as current, each solution is ~0.2 s x (up to 1.5 m/s) behind: decimetres, and mostly rejected.
  EXPECT_LT(delayed, 0.02);
  EXPECT_GT(as_current, 5.0 * delayed);
}

TEST(ErrorStateEkf, A50MetreGnssJumpIsRejectedAndCounted) {
  RunOptions o;
  o.seed = 21;
  o.duration_s = 14.0;
  int corrupted = 0;
  o.corrupt_gnss = [&](GnssSample* g) {
    if (g->time_s >= 8.0 && g->time_s < 9.0) {  // ten solutions 50 m off
      g->position_ned_m.x() += 50.0;
      ++corrupted;
    }
    return true;
  };
  double worst_error = 0.0;
  long rejected = 0, resets = 0;
  const test::AnalyticFlight flight;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    EstimatorOutput out;
    ekf.Output(&out);
    if (t > 1.0) worst_error = std::max(worst_error, (out.measurement.position_ned_m - flight.At(t).position_ned_m).norm());
    rejected = ekf.counters().gnss_position_rejected;
    resets = ekf.counters().resets;
  };
  FlyFilter(o, flight);
  EXPECT_EQ(corrupted, 10);
  EXPECT_GE(rejected, 10);
  EXPECT_LE(rejected, 12);  // the clean ones are not (at most a chance rejection or two at the 1e-4 gate)
  EXPECT_EQ(resets, 0);
  EXPECT_LT(worst_error, 0.05);
}

TEST(ErrorStateEkf, RecoversFromATenSecondGnssOutageWithBoundedCovarianceGrowth) {
  RunOptions o;
  o.seed = 33;
  o.duration_s = 30.0;
  o.sensors.gnss.outage_start_s = 10.0;
  o.sensors.gnss.outage_duration_s = 10.0;
  std::vector<std::pair<double, EstimatorStatus>> status;
  double sigma_before = 0.0, sigma_end_of_outage = 0.0, sigma_after = 0.0, worst_normalised = 0.0;
  const test::AnalyticFlight flight;
  o.observe = [&](ErrorStateEkf& ekf, double) {
    const double tf = ekf.filter_time_s();
    EstimatorOutput out;
    const EstimatorStatus st = ekf.Output(&out);
    status.emplace_back(tf, st);
    const double sigma = std::sqrt(ekf.covariance().block<3, 3>(0, 0).trace());
    const Errors e = FilterErrors(ekf, flight, Vec3::Zero());
    if (tf > 2.0) worst_normalised = std::max(worst_normalised, e.position.norm() / sigma);
    if (std::abs(tf - 9.9) < 1e-6) sigma_before = sigma;
    if (std::abs(tf - 19.95) < 1e-6) sigma_end_of_outage = sigma;  // the last step before GNSS returns
    if (std::abs(tf - 25.0) < 1e-6) sigma_after = sigma;
  };
  FlyFilter(o, flight);
  const auto status_at = [&](double t) {
    for (const auto& [time, st] : status)
      if (time >= t - 1e-9) return st;
    return EstimatorStatus::kFault;
  };
  EXPECT_EQ(status_at(9.0), EstimatorStatus::kOk);
  EXPECT_EQ(status_at(12.0), EstimatorStatus::kDeadReckoning);  // > 1 s without GNSS
  EXPECT_EQ(status_at(19.9), EstimatorStatus::kDeadReckoning);
  EXPECT_EQ(status_at(21.0), EstimatorStatus::kOk);
  // Growth over 10 s of dead reckoning on a calibrated ICM-42688-P: from ~1 cm to below a metre, and the error
  // stays within its covariance (no overconfidence); back to the pre-outage level after it.
  EXPECT_GT(sigma_end_of_outage, 5.0 * sigma_before);
  EXPECT_LT(sigma_end_of_outage, 1.0);
  EXPECT_LT(worst_normalised, 4.0);
  EXPECT_LT(sigma_after, 2.0 * sigma_before);
}

// The dead-reckoning limit (estimator.dead_reckoning_limit_s, EKF2's EKF2_NOAID_TOUT): the same 10 s outage with a
// 3 s limit. The status says dead reckoning from the 1 s timeout; the position is valid until 3 s after the last GNSS
// position fused and invalid from then to the end of the outage, while the reported sigma keeps growing; the first
// fused solution after it makes it valid again.
TEST(ErrorStateEkf, DeclaresThePositionInvalidPastTheDeadReckoningLimitAndRecovers) {
  constexpr double kLimitS = 3.0, kOutageStartS = 10.0, kOutageS = 10.0;
  constexpr double kGnssPeriodS = 0.1;  // the rtk receiver's 10 Hz: the last solution before the outage is within it
  RunOptions o;
  o.seed = 33;
  o.duration_s = 25.0;
  o.sensors.gnss.outage_start_s = kOutageStartS;
  o.sensors.gnss.outage_duration_s = kOutageS;
  o.tune_filter = [](ErrorStateEkfSettings* f) { f->dead_reckoning_limit_s = kLimitS; };
  double first_invalid_s = -1.0, last_invalid_s = -1.0, sigma_first_invalid = 0.0, sigma_last_invalid = 0.0;
  bool invalid_while_not_dead_reckoning = false;
  o.observe = [&](ErrorStateEkf& ekf, double) {
    const double tf = ekf.filter_time_s();
    EstimatorOutput out;
    const EstimatorStatus st = ekf.Output(&out);
    const double sigma = out.position_sigma_m.head<2>().norm();
    if (!out.position_valid) {
      if (first_invalid_s < 0.0) {
        first_invalid_s = tf;
        sigma_first_invalid = sigma;
      }
      last_invalid_s = tf;
      sigma_last_invalid = sigma;
      invalid_while_not_dead_reckoning = invalid_while_not_dead_reckoning || st != EstimatorStatus::kDeadReckoning;
    }
  };
  FlyFilter(o, test::AnalyticFlight{});
  // Invalid once more than the limit has passed since the last fix fused (within one GNSS period before the outage).
  EXPECT_GT(first_invalid_s, kOutageStartS - kGnssPeriodS + kLimitS);
  EXPECT_LT(first_invalid_s, kOutageStartS + kLimitS + 0.01);
  // Valid again once the outage ends (the first solution after it fused at the filter's time of validity).
  EXPECT_LT(last_invalid_s, kOutageStartS + kOutageS + kGnssPeriodS);
  EXPECT_GT(last_invalid_s, kOutageStartS + kOutageS - 0.01);
  EXPECT_FALSE(invalid_while_not_dead_reckoning);
  // The horizontal sigma keeps growing past the limit: from 3 s to 10 s of dead reckoning at least as t^(1/2) would.
  EXPECT_GT(sigma_last_invalid, 1.5 * sigma_first_invalid);
}

// The world and the filter apart: the receiver's noise three times the datasheet's (white, or with a correlation
// time), the filter assuming the datasheet. Told the receiver's reported accuracy (hAcc, vAcc, sAcc) it weights each
// solution by it; not told, it weights by the datasheet.
struct ReceiverOutcome {
  double position_nis_sum = 0.0, velocity_nis_sum = 0.0;
  long nis_count = 0;
  long fused = 0, rejected = 0, resets = 0;
  [[nodiscard]] double RejectedFraction() const { return static_cast<double>(rejected) / (fused + rejected); }
};

constexpr double kNisFromS = 5.0;

ReceiverOutcome FlyNoisyReceiver(double noise_scale, bool use_reported_accuracy, double correlation_time_s, int runs) {
  const SensorSettings datasheet = RtkSensors();
  ReceiverOutcome out;
  for (int run = 0; run < runs; ++run) {
    RunOptions o;
    o.seed = 3000 + run;
    o.duration_s = 20.0;
    o.sensors = datasheet;
    o.sensors.gnss.position_sigma_m *= noise_scale;
    o.sensors.gnss.velocity_sigma_mps *= noise_scale;
    o.sensors.gnss.correlation_time_s = correlation_time_s;
    o.tune_filter = [&](ErrorStateEkfSettings* f) {
      f->gnss_position_sigma_m = datasheet.gnss.position_sigma_m;
      f->gnss_velocity_sigma_mps = datasheet.gnss.velocity_sigma_mps;
      f->gnss_use_reported_accuracy = use_reported_accuracy;
    };
    EstimatorCounters counters;
    o.observe = [&](ErrorStateEkf& ekf, double) {
      double pn = 0.0, vn = 0.0;
      // From 5 s on: the alignment gives the vehicle at rest the GNSS velocity's variance, which the solutions
      // take a few seconds to shrink to the true error's (conservative, so early velocity NIS run low).
      if (ekf.TakeGnssNis(&pn, &vn) && ekf.filter_time_s() >= kNisFromS) {
        out.position_nis_sum += pn;
        out.velocity_nis_sum += vn;
        ++out.nis_count;
      }
      counters = ekf.counters();
    };
    FlyFilter(o);
    out.fused += counters.gnss_position_fused;
    out.rejected += counters.gnss_position_rejected;
    out.resets += counters.resets;
  }
  return out;
}

// The NIS of every GNSS solution from 5 s on, summed over M updates of 16 runs, is chi2(3 M) when the filter's S
// holds the receiver's true noise. Position: inside the 95 % interval when the filter weights by the reported
// accuracy, far above it when it assumes the datasheet (the innovations are three times what it expects). Velocity:
// the matched filter's (receiver at its datasheet) runs 4 % low (2.88 per 3 dof; see docs/sensing.md), so the told
// filter's is held to the matched one's, within 3.29 sigma of the difference of two means of 3 M dof. Weighted, it
// rejects fewer than 2 % of the solutions and never resets, also with a 1 s correlation time (each solution's NIS is
// still chi2(3); the correlation makes the filter average fewer independent errors than it counts).
TEST(ErrorStateEkf, GnssNisIsChiSquareWhenWeightedByTheReceiversReportedAccuracy) {
  constexpr int kRuns = 16;
  const ReceiverOutcome told = FlyNoisyReceiver(3.0, true, 0.0, kRuns);
  const double m = static_cast<double>(told.nis_count);
  ASSERT_GT(m, 16.0 * 140.0);
  EXPECT_GT(told.position_nis_sum, ChiSquareQuantile(0.025, 3.0 * m));
  EXPECT_LT(told.position_nis_sum, ChiSquareQuantile(0.975, 3.0 * m));
  const ReceiverOutcome matched = FlyNoisyReceiver(1.0, true, 0.0, kRuns);
  const double told_velocity = told.velocity_nis_sum / m;
  const double matched_velocity = matched.velocity_nis_sum / static_cast<double>(matched.nis_count);
  EXPECT_NEAR(told_velocity / matched_velocity, 1.0, 3.29 * std::sqrt(2.0 * 2.0 / (3.0 * m)));
  EXPECT_LT(told.RejectedFraction(), 0.02);
  EXPECT_EQ(told.resets, 0);
  RecordProperty("told_mean_position_nis", std::to_string(told.position_nis_sum / m));
  RecordProperty("told_mean_velocity_nis", std::to_string(told_velocity));
  RecordProperty("matched_mean_position_nis",
                 std::to_string(matched.position_nis_sum / static_cast<double>(matched.nis_count)));
  RecordProperty("matched_mean_velocity_nis", std::to_string(matched_velocity));
  RecordProperty("told_rejected_fraction", std::to_string(told.RejectedFraction()));

  const ReceiverOutcome not_told = FlyNoisyReceiver(3.0, false, 0.0, kRuns);
  const double mn = static_cast<double>(not_told.nis_count);
  EXPECT_GT(not_told.position_nis_sum, ChiSquareQuantile(0.975, 3.0 * mn));
  EXPECT_GT(not_told.velocity_nis_sum / mn, 2.0 * matched_velocity);
  EXPECT_GT(not_told.RejectedFraction(), 0.02);
  RecordProperty("not_told_mean_position_nis", std::to_string(not_told.position_nis_sum / mn));
  RecordProperty("not_told_mean_velocity_nis", std::to_string(not_told.velocity_nis_sum / mn));
  RecordProperty("not_told_rejected_fraction", std::to_string(not_told.RejectedFraction()));

  const ReceiverOutcome correlated = FlyNoisyReceiver(3.0, true, 1.0, kRuns);
  EXPECT_LT(correlated.RejectedFraction(), 0.02);
  EXPECT_EQ(correlated.resets, 0);
  RecordProperty("correlated_rejected_fraction", std::to_string(correlated.RejectedFraction()));
  RecordProperty("correlated_mean_position_nis",
                 std::to_string(correlated.position_nis_sum / static_cast<double>(correlated.nis_count)));
}

// An RTK fix lost in flight for 5 s (the receiver falls back to its 1.3 m standalone solution, and says so) and
// recovered: weighted by the reported accuracy the filter fuses the fallback solutions as the metre-class fixes they
// are, needs no reset, and is back to centimetres after the recovery. Assuming the RTK figures throughout, it rejects
// them, and resets to one of them after 2 s.
struct FixLossOutcome {
  long rejected = 0, resets = 0;
  double worst_after_recovery_m = 0.0;  ///< output position error from 2 s after the recovery on
};

FixLossOutcome FlyFixLoss(bool use_reported_accuracy) {
  RunOptions o;
  o.seed = 8;
  o.duration_s = 24.0;
  o.sensors.gnss.fix_loss_start_s = 10.0;
  o.sensors.gnss.fix_loss_duration_s = 5.0;
  o.tune_filter = [&](ErrorStateEkfSettings* f) { f->gnss_use_reported_accuracy = use_reported_accuracy; };
  const test::AnalyticFlight flight;
  FixLossOutcome out;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    EstimatorOutput e;
    ekf.Output(&e);
    if (t > 17.0)
      out.worst_after_recovery_m =
          std::max(out.worst_after_recovery_m, (e.measurement.position_ned_m - flight.At(t).position_ned_m).norm());
    out.rejected = ekf.counters().gnss_position_rejected;
    out.resets = ekf.counters().resets;
  };
  FlyFilter(o, flight);
  return out;
}

TEST(ErrorStateEkf, ARtkFixLostAndRecoveredIsWeightedByTheReportedAccuracy) {
  const FixLossOutcome weighted = FlyFixLoss(true);
  EXPECT_EQ(weighted.resets, 0);
  EXPECT_LE(weighted.rejected, 2);  // of 240 (a chance rejection or two at the 1e-4 gate)
  EXPECT_LT(weighted.worst_after_recovery_m, 0.03);
  const FixLossOutcome assumed = FlyFixLoss(false);
  EXPECT_GE(assumed.resets, 1);
  EXPECT_GT(assumed.rejected, 10);
}

// EKF2's pre-flight checks in their simplest form: the filter aligns only on a solution whose fix type and reported
// accuracies pass. A vehicle at rest whose receiver reports a poor fix until t = 1 s: the filter keeps aligning
// until the first good solution arrives (valid at 1 s, delivered 0.11 s later) and then starts centimetres from the
// truth; without the check it aligns on the poor fix, a metre off.
struct AlignmentOutcome {
  double aligned_at_s = 1e9;
  double error_at_alignment_m = 0.0;
};

AlignmentOutcome AlignThroughAPoorFix(const Vec3& poor_sigma_m, const std::function<void(ErrorStateEkfSettings*)>& tune) {
  test::AnalyticFlight at_rest;
  at_rest.position_amplitude_m.setZero();
  at_rest.euler_amplitude_rad.setZero();
  RunOptions o;
  o.seed = 5;
  o.duration_s = 3.0;
  o.sensors.gnss.fix_loss_start_s = -10.0;
  o.sensors.gnss.fix_loss_duration_s = 11.0;  // lost until t = 1 s
  o.sensors.gnss.fix_loss_position_sigma_m = poor_sigma_m;
  o.tune_filter = tune;
  AlignmentOutcome out;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    if (t >= out.aligned_at_s) return;
    EstimatorOutput e;
    ekf.Output(&e);
    out.aligned_at_s = t;
    out.error_at_alignment_m = (e.measurement.position_ned_m - at_rest.At(t).position_ned_m).norm();
  };
  FlyFilter(o, at_rest);
  return out;
}

TEST(ErrorStateEkf, RefusesToAlignOnAPoorFixAndAlignsOnTheFirstGoodOne) {
  const Vec3 standalone = RtkSensors().gnss.fix_loss_position_sigma_m;  // a 3-D fix, 1.3 m: within EKF2's 3 m
  const auto require_rtk = [](ErrorStateEkfSettings* f) { f->gnss_alignment_min_fix = GnssFixType::kRtkFixed; };
  const auto no_check = [](ErrorStateEkfSettings* f) {
    f->gnss_alignment_max_horizontal_accuracy_m = f->gnss_alignment_max_vertical_accuracy_m = 1e3;
  };
  const double first_good_arrival = 1.0 + RtkSensors().gnss.latency_s;
  // The fix type: an RTK fix required, a 3-D one reported.
  const AlignmentOutcome by_fix = AlignThroughAPoorFix(standalone, require_rtk);
  EXPECT_GE(by_fix.aligned_at_s, first_good_arrival - 1e-9);
  EXPECT_LT(by_fix.aligned_at_s, first_good_arrival + 0.02);
  EXPECT_LT(by_fix.error_at_alignment_m, 0.05);
  const AlignmentOutcome any_fix = AlignThroughAPoorFix(standalone, nullptr);
  EXPECT_LT(any_fix.aligned_at_s, 0.5);
  EXPECT_GT(any_fix.error_at_alignment_m, 0.3);
  // The accuracy: hAcc 5 m, above EKF2's 3 m.
  const AlignmentOutcome by_accuracy = AlignThroughAPoorFix(Vec3(5.0, 5.0, 4.0), nullptr);
  EXPECT_GE(by_accuracy.aligned_at_s, first_good_arrival - 1e-9);
  EXPECT_LT(by_accuracy.error_at_alignment_m, 0.05);
  const AlignmentOutcome unchecked = AlignThroughAPoorFix(Vec3(5.0, 5.0, 4.0), no_check);
  EXPECT_LT(unchecked.aligned_at_s, 0.5);
  EXPECT_GT(unchecked.error_at_alignment_m, 0.3);
}

// A hard-iron offset the filter does not know, 5 uT along one body axis (a fifth of the 25 uT horizontal field: up
// to 0.2 rad of heading), flown on the analytic flight (yaw sweeping 2 rad, tilts of 0.2 rad). Taken as calibrated,
// the filter's heading is off by what the offset turns; estimating it from a 5 uT prior (hard_iron_sigma_t), the
// yawing flight separates offset from heading: the heading error RMS from 20 to 40 s and the estimate's error.
struct HardIronOutcome {
  double heading_rms_rad = 0.0;
  Vec3 hard_iron_error_t = Vec3::Zero();
  Vec3 hard_iron_sigma_t = Vec3::Zero();  ///< the filter's 1-sigma of it at the end
  double worst_normalised_heading = 0.0;   ///< max |heading error| / its sigma over the whole flight
};

HardIronOutcome FlyHardIron(const Vec3& hard_iron_t, double filter_sigma_t) {
  RunOptions o;
  o.seed = 12;
  o.duration_s = 40.0;
  o.sensors.heading.hard_iron_body_t = hard_iron_t;
  o.tune_filter = [&](ErrorStateEkfSettings* f) { f->hard_iron_sigma_t = filter_sigma_t; };
  const test::AnalyticFlight flight;
  double sum = 0.0;
  long count = 0;
  HardIronOutcome out;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    // The filter's own heading error (at its horizon), about NED z, against its sigma: from the alignment on.
    const double heading_error = FilterErrors(ekf, flight, Vec3::Zero()).attitude.z();
    out.worst_normalised_heading = std::max(out.worst_normalised_heading,
                                            std::abs(heading_error) / std::sqrt(ekf.covariance()(8, 8)));
    if (t < 20.0) return;
    EstimatorOutput e;
    ekf.Output(&e);
    const double error = WrapAngle(e.measurement.euler_rad.z() - flight.At(t).euler_rad.z());
    sum += error * error;
    ++count;
    out.hard_iron_error_t = ekf.filter_state().hard_iron_body_t - hard_iron_t;
    out.hard_iron_sigma_t = ekf.hard_iron_covariance().diagonal().cwiseSqrt();
  };
  FlyFilter(o, flight);
  out.heading_rms_rad = std::sqrt(sum / static_cast<double>(count));
  return out;
}

TEST(ErrorStateEkf, AnUnknownHardIronIsEstimatedSoTheHeadingStaysWithin10Mrad) {
  constexpr double kHardIronT = 5e-6;
  constexpr double kHeadingRmsTarget = 0.010;
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3 hard_iron = kHardIronT * Vec3::Unit(axis);
    const HardIronOutcome estimated = FlyHardIron(hard_iron, kHardIronT);
    const HardIronOutcome calibrated = FlyHardIron(hard_iron, 0.0);
    EXPECT_LT(estimated.heading_rms_rad, kHeadingRmsTarget) << "axis " << axis;
    // Consistent from the alignment on (the offset's cross-covariance with the aligned heading is what holds this):
    // within 4 sigma at every sample of the flight.
    EXPECT_LT(estimated.worst_normalised_heading, 4.0) << "axis " << axis;
    EXPECT_LT(estimated.hard_iron_error_t.norm(), 0.2 * kHardIronT) << "axis " << axis;
    // Within its own 3.29 sigma per axis (99.9 %), and the sigma well below the prior: it was learnt.
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(estimated.hard_iron_error_t[i]), 3.29 * estimated.hard_iron_sigma_t[i]) << axis << " " << i;
      EXPECT_LT(estimated.hard_iron_sigma_t[i], 0.2 * kHardIronT) << axis << " " << i;
    }
    const std::string a = std::to_string(axis);
    RecordProperty("heading_rms_estimated_mrad_axis" + a, std::to_string(1e3 * estimated.heading_rms_rad));
    RecordProperty("heading_rms_calibrated_mrad_axis" + a, std::to_string(1e3 * calibrated.heading_rms_rad));
    RecordProperty("hard_iron_error_nt_axis" + a, std::to_string(1e9 * estimated.hard_iron_error_t.norm()));
    RecordProperty("hard_iron_sigma_nt_axis" + a, std::to_string(1e9 * estimated.hard_iron_sigma_t.maxCoeff()));
    RecordProperty("worst_normalised_heading_axis" + a, std::to_string(estimated.worst_normalised_heading));
    if (axis < 2) {
      EXPECT_GT(calibrated.heading_rms_rad, 2.0 * kHeadingRmsTarget) << "axis " << axis;
    }
  }
  // No hard iron: estimating it costs the heading next to nothing.
  const double without = FlyHardIron(Vec3::Zero(), kHardIronT).heading_rms_rad;
  EXPECT_LT(without, 0.005);
  RecordProperty("heading_rms_estimated_mrad_no_hard_iron", std::to_string(1e3 * without));
}

TEST(ErrorStateEkf, InvalidSettingsNameTheField) {
  ErrorStateEkfSettings s;
  EXPECT_FALSE(ValidateErrorStateEkfSettings(s).has_value());
  s.accel_noise_density_mps2_rthz = -1.0;
  EXPECT_NE(ValidateErrorStateEkfSettings(s).value_or("").find("accel_noise_density_mps2_rthz"), std::string::npos);
  s = ErrorStateEkfSettings{};
  s.fusion_horizon_s = 10.0;
  EXPECT_NE(ValidateErrorStateEkfSettings(s).value_or("").find("fusion_horizon_s"), std::string::npos);
}

// The paper's gust is kinematic (docs/conventions.md): a step of the ground velocity, which the accelerometer reads
// as one sample of dv / T, beyond its +-16 g. The sample is clipped and flagged; the filter widens the velocity
// covariance by what the clipped axes lost, so the next GNSS solutions are fused at once. Without that (clip sigma
// 0, the filter before) the solutions fail the gate for 2 s until the reset, and the estimate is off meanwhile.
struct StepOutcome {
  long clipped = 0, resets = 0, velocity_rejected = 0;
  double max_position_error_m = 0.0;  ///< output position after the step
  double settled_position_error_m = 0.0;  ///< the same from 0.5 s after the step on
};

StepOutcome FlyVelocityStep(double clip_sigma_scale) {
  constexpr double kStepS = 6.0;
  const Vec3 step(1.0, 1.0, 0.5);  // the paper's gust
  const test::AnalyticFlight flight;
  RunOptions o;
  o.seed = 4;
  o.duration_s = 10.0;
  o.tune_filter = [clip_sigma_scale](ErrorStateEkfSettings* f) { f->accel_clip_sigma_mps2 *= clip_sigma_scale; };
  o.alter_truth = [&](double t, test::RigidBodyTruth* x) {
    if (t < kStepS - 1e-9) return;
    x->position_ned_m += step * (t - kStepS);
    x->velocity_ned_mps += step;
    if (t < kStepS + 1e-9) x->acceleration_ned_mps2 += step / kImuPeriodS;  // the step, seen over one period
  };
  StepOutcome out;
  o.observe = [&](ErrorStateEkf& ekf, double t) {
    EstimatorOutput e;
    ekf.Output(&e);
    test::RigidBodyTruth x = flight.At(t);
    o.alter_truth(t, &x);
    const double error = (e.measurement.position_ned_m - x.position_ned_m).norm();
    if (t > kStepS) out.max_position_error_m = std::max(out.max_position_error_m, error);
    if (t > kStepS + 0.5) out.settled_position_error_m = std::max(out.settled_position_error_m, error);
    out.clipped = ekf.counters().imu_clipped;
    out.resets = ekf.counters().resets;
    out.velocity_rejected = ekf.counters().gnss_velocity_rejected;
  };
  FlyFilter(o, flight);
  return out;
}

TEST(ErrorStateEkf, AClippedVelocityStepWidensTheCovarianceSoTheNextGnssIsFused) {
  const StepOutcome widened = FlyVelocityStep(1.0);
  EXPECT_EQ(widened.clipped, 1);
  EXPECT_EQ(widened.resets, 0);
  EXPECT_LE(widened.velocity_rejected, 1);
  // Until the first solution valid after the step is fused (at most one GNSS period plus the latency, 0.21 s) the
  // output coasts on the clipped increment: the lost part (up to ~0.6 m/s on the axes beyond 16 g here) times 0.21 s.
  EXPECT_LT(widened.max_position_error_m, 0.25);
  EXPECT_LT(widened.settled_position_error_m, 0.05);
  const StepOutcome ignored = FlyVelocityStep(0.0);
  EXPECT_EQ(ignored.clipped, 1);
  EXPECT_GE(ignored.resets, 1);
  EXPECT_GT(ignored.velocity_rejected, 10);
  EXPECT_GT(ignored.settled_position_error_m, 0.3);
  RecordProperty("position_error_m", std::to_string(widened.max_position_error_m) + " max, " +
                                         std::to_string(widened.settled_position_error_m) + " from 0.5 s (ignored: " +
                                         std::to_string(ignored.settled_position_error_m) + ")");
}

TEST(PerfectEstimator, PassesTheTruthThrough) {
  PerfectEstimator perfect;
  Measurement truth;
  truth.position_ned_m = Vec3(1.0, 2.0, 3.0);
  truth.euler_rad = Vec3(0.1, 0.2, 0.3);
  perfect.SetTruth(truth);
  EstimatorOutput out;
  EXPECT_EQ(perfect.Output(&out), EstimatorStatus::kOk);
  EXPECT_EQ(out.measurement.position_ned_m, truth.position_ned_m);
  EXPECT_EQ(out.measurement.euler_rad, truth.euler_rad);
}

}  // namespace
}  // namespace helitrack
