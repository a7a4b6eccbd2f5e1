// The dead-reckoning limit and the position failsafe (docs/sensing.md, "Dead-reckoning limit and failsafe"): the
// failsafe's reference and measurement as mathematics (zero horizontal error while engaged, a rejoin whose
// velocity and acceleration are the derivatives of its position and continuous at recovery), then flown: a 10 s GNSS
// outage over the gust on paper_helix_rtk with a 3 s limit, for both controller kinds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/position_failsafe.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

// ---- the failsafe alone ----------------------------------------------------------------------------------------

ReferenceSample Helix(double t) {
  // P_d = (2 cos(t/3), 2 sin(t/3), -1 - t): the scenario's helix, differentiated by hand.
  constexpr double w = 1.0 / 3.0;
  ReferenceSample r;
  r.position_ned_m = Vec3(2.0 * std::cos(w * t), 2.0 * std::sin(w * t), -1.0 - t);
  r.velocity_ned_mps = Vec3(-2.0 * w * std::sin(w * t), 2.0 * w * std::cos(w * t), -1.0);
  r.acceleration_ned_mps2 = Vec3(-2.0 * w * w * std::cos(w * t), -2.0 * w * w * std::sin(w * t), 0.0);
  r.jerk_ned_mps3 = Vec3(2.0 * w * w * w * std::sin(w * t), -2.0 * w * w * w * std::cos(w * t), 0.0);
  return r;
}

// A reference's velocity, acceleration and jerk against central differences of the samples at t +- h.
void ExpectDerivativesAreCentralDifferences(const ReferenceSample& r, const ReferenceSample& plus,
                                            const ReferenceSample& minus, double h, double tolerance, double t) {
  EXPECT_LT((r.velocity_ned_mps - (plus.position_ned_m - minus.position_ned_m) / (2 * h)).norm(), tolerance) << t;
  EXPECT_LT((r.acceleration_ned_mps2 - (plus.velocity_ned_mps - minus.velocity_ned_mps) / (2 * h)).norm(), tolerance)
      << t;
  EXPECT_LT((r.jerk_ned_mps3 - (plus.acceleration_ned_mps2 - minus.acceleration_ned_mps2) / (2 * h)).norm(), tolerance)
      << t;
}

TEST(PositionFailsafe, HoldsWithZeroHorizontalErrorAndRejoinsWithContinuousDerivatives) {
  constexpr double kDt = 0.01, kInvalidFrom = 5.0, kValidFrom = 12.0;
  constexpr double kFdTolerance = 1e-5;  // central differences at 1 ms on a quintic: O(h^2 |s'''| d)
  PositionFailsafe f;
  const Vec3 drift(0.3, -0.2, 0.05);  // what the dead-reckoned estimate has drifted by (the measurement's error)
  Vec3 last_valid = Vec3::Zero();
  ReferenceSample before_recovery;
  for (double t = 0.0; t < kValidFrom + PositionFailsafe::kRejoinS + 1.0; t += kDt) {
    const bool valid = t < kInvalidFrom - 1e-9 || t >= kValidFrom - 1e-9;
    Measurement m;
    m.position_ned_m = Helix(t).position_ned_m + (valid ? Vec3::Zero() : drift);
    ReferenceSample r = Helix(t);
    const bool engaged = f.Apply(valid, t, &m, &r);
    ASSERT_EQ(engaged, !valid) << t;
    if (valid && t < kInvalidFrom) {
      last_valid = m.position_ned_m;
      EXPECT_EQ(r.position_ned_m, Helix(t).position_ned_m);  // untouched before
    }
    if (!valid) {
      EXPECT_EQ(r.position_ned_m, last_valid) << t;  // the hover at the last valid position
      EXPECT_EQ(r.velocity_ned_mps, Vec3::Zero());
      EXPECT_EQ((m.position_ned_m - r.position_ned_m).head<2>().norm(), 0.0);  // no drifting position flown
      EXPECT_DOUBLE_EQ(m.position_ned_m.z(), Helix(t).position_ned_m.z() + drift.z());  // the height as estimated
      before_recovery = r;
    }
    if (std::abs(t - kValidFrom) < 0.5 * kDt) {
      // At recovery: the reference starts at the recovered estimate horizontally, at the held height, at rest.
      EXPECT_NEAR((r.position_ned_m - m.position_ned_m).head<2>().norm(), 0.0, 1e-12);
      EXPECT_NEAR(r.position_ned_m.z(), before_recovery.position_ned_m.z(), 1e-12);
      EXPECT_NEAR(r.velocity_ned_mps.norm(), 0.0, 1e-12);
      EXPECT_NEAR(r.acceleration_ned_mps2.norm(), 0.0, 1e-12);
    }
    if (t > kValidFrom + 0.1 && t < kValidFrom + PositionFailsafe::kRejoinS - 0.1) {
      // The rejoin's velocity and acceleration are its position's derivatives (a copy of the failsafe at t +- h).
      constexpr double h = 1e-3;
      const auto at = [&](double tt) {
        PositionFailsafe g = f;
        Measurement mm = m;
        ReferenceSample rr = Helix(tt);
        g.Apply(true, tt, &mm, &rr);
        return rr;
      };
      ExpectDerivativesAreCentralDifferences(r, at(t + h), at(t - h), h, kFdTolerance, t);
    }
    if (t > kValidFrom + PositionFailsafe::kRejoinS + 1e-9) {
      EXPECT_EQ(r.position_ned_m, Helix(t).position_ned_m) << t;  // back on the trajectory
    }
  }
  EXPECT_EQ(f.engagements(), 1);
}

// ---- a reset taken out of the reference (ResetCompensation) -------------------------------------------------------

TEST(ResetCompensation, ShiftsTheReferenceByTheStepSoTheErrorIsContinuousThenDecaysSmoothly) {
  constexpr double kDt = 0.02, kResetAt = 3.0;
  constexpr double kFdTolerance = 1e-5;  // central differences at 1 ms of a quintic times a line: O(h^2)
  const Vec3 dp(0.4, -0.3, 0.05), dv(0.2, 0.1, -0.05);
  ResetCompensation c;
  EstimatorOutput e;
  e.reset_count = 2;  // resets before the first sample (the alignment's) are no step in flight
  ReferenceSample r = Helix(0.0);
  c.Apply(e, false, 0.0, &r);
  EXPECT_EQ(r.position_ned_m, Helix(0.0).position_ned_m);
  Vec3 error_before = Vec3::Zero(), velocity_error_before = Vec3::Zero();
  for (double t = kDt; t < kResetAt + ResetCompensation::kBlendS + 1.0; t += kDt) {
    // A vehicle exactly on the helix, its estimate off by dp + dv (t - t_reset) after the reset (a step of dp and a
    // velocity step of dv of the estimate that the truth did not make) is what the controller would fly.
    const bool after = t >= kResetAt - 1e-9;
    if (after) {
      e.reset_count = 3;
      e.position_reset_ned_m = dp;
      e.velocity_reset_ned_mps = dv;
    }
    ReferenceSample rr = Helix(t);
    c.Apply(e, false, t, &rr);
    const Vec3 estimate = Helix(t).position_ned_m + (after ? Vec3(dp + dv * (t - kResetAt)) : Vec3::Zero());
    const Vec3 velocity = Helix(t).velocity_ned_mps + (after ? dv : Vec3::Zero());
    if (!after) {
      EXPECT_EQ(rr.position_ned_m, Helix(t).position_ned_m) << t;
      error_before = estimate - rr.position_ned_m;
      velocity_error_before = velocity - rr.velocity_ned_mps;
    }
    if (std::abs(t - kResetAt) < 0.5 * kDt) {
      // The controller's position and velocity errors do not jump, and the reference's acceleration is the helix's.
      EXPECT_NEAR((estimate - rr.position_ned_m - error_before).norm(), 0.0, 1e-12);
      EXPECT_NEAR((velocity - rr.velocity_ned_mps - velocity_error_before).norm(), 0.0, 1e-12);
      EXPECT_NEAR((rr.acceleration_ned_mps2 - Helix(t).acceleration_ned_mps2).norm(), 0.0, 1e-12);
    }
    if (after && t > kResetAt + 0.05 && t < kResetAt + ResetCompensation::kBlendS - 0.05) {
      constexpr double h = 1e-3;
      const auto at = [&](double tt) {
        ResetCompensation g = c;
        ReferenceSample x = Helix(tt);
        g.Apply(e, false, tt, &x);
        return x;
      };
      ExpectDerivativesAreCentralDifferences(rr, at(t + h), at(t - h), h, kFdTolerance, t);
    }
    if (t > kResetAt + ResetCompensation::kBlendS + 1e-9) {
      EXPECT_EQ(rr.position_ned_m, Helix(t).position_ned_m) << t;  // decayed: the trajectory again
      EXPECT_EQ(rr.velocity_ned_mps, Helix(t).velocity_ned_mps) << t;
    }
  }
  EXPECT_EQ(c.resets(), 1);
  // While the failsafe flies (or has just rejoined from the estimate after the step) its horizontal position stands:
  // the reset shifts the height and the velocity only.
  ResetCompensation f;
  EstimatorOutput g;
  ReferenceSample hold = Helix(0.0);
  f.Apply(g, true, 0.0, &hold);
  g.reset_count = 1;
  g.position_reset_ned_m = dp;
  g.velocity_reset_ned_mps = dv;
  hold = Helix(1.0);
  f.Apply(g, true, 1.0, &hold);
  EXPECT_NEAR((hold.position_ned_m - Helix(1.0).position_ned_m - Vec3(0.0, 0.0, dp.z())).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hold.velocity_ned_mps - Helix(1.0).velocity_ned_mps - dv).norm(), 0.0, 1e-12);
}

// ---- flown -----------------------------------------------------------------------------------------------------

// paper_helix_rtk, the GNSS out over [12, 22) s (the gust at 15 s inside it), the limit 3 s. The bounds are stated
// here and measured figures are in docs/sensing.md.
constexpr double kOutageStartS = 12.0, kOutageS = 10.0, kLimitS = 3.0;
constexpr double kTimeoutS = 1.0, kHorizonS = 0.115;  // the filter's gnss_timeout_s and fusion_horizon_s (rtk)
constexpr double kGnssPeriodS = 0.1, kControlPeriodS = 0.02;
constexpr double kMaxTiltRad = 0.8;  // roll and pitch of the truth while it flies: it engages at the gust's onset
constexpr double kMaxHeightErrorM = 0.5;    // the truth's height against the held height while it flies
constexpr double kMaxHorizontalDriftM = 3.0;  // the truth against the hold point at recovery
// The command's largest change per sample over 1 s from recovery: what remains is the fused GNSS correcting the
// dead-reckoned velocity; a reference that jumped to the trajectory (metres away by then) would saturate it.
constexpr double kMaxTiltJumpRad = 0.3;
constexpr double kMaxThrustJumpN = 5.0;
constexpr double kMaxTrackingLast5sM = 0.1;  // RMS over the last 5 s: back on the helix after the rejoin

struct OutageFlight {
  std::vector<SimulationSample> samples;
  RunMetrics metrics;
  long engagements = 0;
};

// `extra`: more --set overrides (a seed, a shorter flight).
OutageFlight FlyOutage(const std::string& controller, double limit_s, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> set = {"sensors.gnss.outage_start_s=" + std::to_string(kOutageStartS),
                                   "sensors.gnss.outage_duration_s=" + std::to_string(kOutageS)};
  if (std::isfinite(limit_s)) set.push_back("estimator.dead_reckoning_limit_s=" + std::to_string(limit_s));
  set.insert(set.end(), extra.begin(), extra.end());
  const io::Scenario sc =
      io::LoadScenario(test::kRtkScenario, {set, test::SourcePath("config/controllers/" + controller)});
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto c = io::MakeController(sc.vehicle, sc.controller);
  SimulationResult result = Simulate(sc.vehicle, sc.simulation, *trajectory, *c);
  EXPECT_FALSE(result.failed) << result.failure_reason;
  OutageFlight f;
  f.metrics = ComputeMetrics(sc.vehicle, sc.simulation, result);
  f.engagements = result.sensing.failsafe_engagements;
  f.samples = std::move(result.samples);
  return f;
}

class OutageFailsafe : public ::testing::TestWithParam<std::string> {};

TEST_P(OutageFailsafe, DeadReckonsThenFliesTheFailsafeAtTheLimitWithinItsBoundAndRecoversWithoutAKick) {
  const OutageFlight f = FlyOutage(GetParam(), kLimitS);
  ASSERT_FALSE(f.samples.empty());
  double first_dr = -1.0, first_invalid = -1.0, first_failsafe = -1.0, recovered = -1.0;
  double max_tilt = 0.0, max_height_error = 0.0, drift_at_recovery = 0.0;
  bool failsafe_matches_invalid = true;
  Vec3 hold = Vec3::Zero();
  for (const SimulationSample& s : f.samples) {
    if (first_dr < 0.0 && s.estimate.status == EstimatorStatus::kDeadReckoning) first_dr = s.time_s;
    if (first_invalid < 0.0 && !s.estimate.position_valid) first_invalid = s.time_s;
    if (first_failsafe < 0.0 && s.failsafe) first_failsafe = s.time_s;
    if (first_invalid >= 0.0 && recovered < 0.0 && s.estimate.position_valid) {
      recovered = s.time_s;
      drift_at_recovery = (s.state.position_ned_m - hold).head<2>().norm();
    }
    failsafe_matches_invalid = failsafe_matches_invalid && s.failsafe == !s.estimate.position_valid;
    if (s.failsafe) {
      hold = s.reference.position_ned_m;
      max_tilt = std::max({max_tilt, std::abs(s.state.euler_rad.x()), std::abs(s.state.euler_rad.y())});
      max_height_error = std::max(max_height_error, std::abs(s.state.position_ned_m.z() - hold.z()));
    }
  }
  // Dead reckoning from the timeout on (the filter runs its horizon behind), invalid and the failsafe at the limit.
  const double last_fix = kOutageStartS - kGnssPeriodS;
  EXPECT_GT(first_dr, last_fix + kTimeoutS) << first_dr;
  EXPECT_LT(first_dr, kOutageStartS + kTimeoutS + kHorizonS + 2 * kControlPeriodS) << first_dr;
  EXPECT_GT(first_invalid, last_fix + kLimitS + kHorizonS) << first_invalid;
  EXPECT_LT(first_invalid, kOutageStartS + kLimitS + kHorizonS + 2 * kControlPeriodS) << first_invalid;
  EXPECT_EQ(first_failsafe, first_invalid);
  EXPECT_TRUE(failsafe_matches_invalid);
  EXPECT_EQ(f.engagements, 1);
  ASSERT_GT(recovered, kOutageStartS + kOutageS);
  EXPECT_LT(recovered, kOutageStartS + kOutageS + kHorizonS + 2 * kGnssPeriodS);
  EXPECT_GT(f.metrics.estimation->failsafe_fraction, 0.0);
  // The bound while it flies.
  EXPECT_LT(max_tilt, kMaxTiltRad);
  EXPECT_LT(max_height_error, kMaxHeightErrorM);
  EXPECT_LT(drift_at_recovery, kMaxHorizontalDriftM);
  // No kick: the command's largest change from one sample to the next over the first second after recovery.
  double tilt_jump = 0.0, thrust_jump = 0.0;
  for (std::size_t k = 1; k < f.samples.size(); ++k) {
    const double t = f.samples[k].time_s;
    if (t < recovered - 1e-9 || t > recovered + kRecoveryStepWindowS + 1e-9) continue;  // metrics.hpp's window
    const RotorInputs& u = f.samples[k].output.inputs;
    const RotorInputs& v = f.samples[k - 1].output.inputs;
    tilt_jump = std::max({tilt_jump, std::abs(u.tilt_lon_rad - v.tilt_lon_rad), std::abs(u.tilt_lat_rad - v.tilt_lat_rad)});
    thrust_jump = std::max(thrust_jump, std::abs(u.thrust_main_n - v.thrust_main_n));
  }
  EXPECT_LT(tilt_jump, kMaxTiltJumpRad);
  EXPECT_LT(thrust_jump, kMaxThrustJumpN);
  // summary.json's figures of the same flight (sim/metrics.hpp) are these.
  const EstimationMetrics& e = *f.metrics.estimation;
  ASSERT_TRUE(e.dead_reckoning_first_s && e.failsafe_first_s && e.gnss_recovery_s);
  EXPECT_EQ(*e.dead_reckoning_first_s, first_dr);
  EXPECT_EQ(*e.failsafe_first_s, first_failsafe);
  EXPECT_EQ(*e.gnss_recovery_s, recovered);
  EXPECT_EQ(e.gnss_recovery_tilt_step_max_rad, tilt_jump);
  EXPECT_EQ(e.gnss_recovery_thrust_step_max_n, thrust_jump);
  double deviation = 0.0, worst_normalised = 0.0;
  for (const SimulationSample& s : f.samples) {
    if (s.failsafe) deviation = std::max(deviation, (s.state.position_ned_m - s.reference.position_ned_m).norm());
    if (s.estimate.status == EstimatorStatus::kDeadReckoning)
      worst_normalised = std::max(worst_normalised, ((s.estimate.measurement.position_ned_m - s.state.position_ned_m)
                                                         .cwiseQuotient(s.estimate.position_sigma_m))
                                                        .cwiseAbs()
                                                        .maxCoeff());
  }
  EXPECT_EQ(e.failsafe_max_deviation_m, deviation);
  EXPECT_DOUBLE_EQ(e.dead_reckoning_normalised_error_max, worst_normalised);
  EXPECT_GT(worst_normalised, 0.5);  // the dead reckoning's error is of the order of its sigma, not zero
  double sq = 0.0;
  int n = 0;
  for (const SimulationSample& s : f.samples)
    if (s.time_s > f.samples.back().time_s - 5.0) {
      sq += (s.state.position_ned_m - s.reference.position_ned_m).squaredNorm();
      ++n;
    }
  EXPECT_LT(std::sqrt(sq / n), kMaxTrackingLast5sM);
  std::printf("[ figures ] %s: dead reckoning %.2f s, invalid %.2f s, failsafe %.2f s, valid %.2f s; tilt %.3f rad, "
              "height %.3f m, drift %.2f m; jumps %.4f rad %.3f N; last 5 s %.3f m\n",
              GetParam().c_str(), first_dr, first_invalid, first_failsafe, recovered, max_tilt, max_height_error,
              drift_at_recovery, tilt_jump, thrust_jump, std::sqrt(sq / n));
}

INSTANTIATE_TEST_SUITE_P(SensingScenario, OutageFailsafe,
                         ::testing::Values("mpc_backstepping_tuned.yaml", "cascaded_pid.yaml"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param.substr(0, info.param.find('.'));
                         });

// The default (no limit) flies the outage as before: never invalid, no failsafe.
TEST(OutageFailsafe, WithoutALimitThePositionStaysValidAndNoFailsafeFlies) {
  const OutageFlight f = FlyOutage("mpc_backstepping_tuned.yaml", std::numeric_limits<double>::infinity());
  for (const SimulationSample& s : f.samples) {
    ASSERT_TRUE(s.estimate.position_valid) << s.time_s;
    ASSERT_FALSE(s.failsafe) << s.time_s;
  }
  EXPECT_EQ(f.engagements, 0);
}

// Recovery without a kick, over seeds: when GNSS returns the filter's first fix corrects the dead-reckoned position
// and velocity at once (a reset, EstimatorOutput::reset_count), and the closed loop takes the step out of the
// reference (ResetCompensation). Measured with the step flown into the controller instead (the compensation
// removed): a tilt step of 0.1-0.2 rad at recovery (docs/sensing.md, "Over seeds"). The flight ends 2 s after the
// recovery; seeds 1-6 (2 in the sanitizer build, ~5x slower).
#if defined(HELITRACK_TEST_SANITIZED)
constexpr int kRecoverySeeds = 2;
#else
constexpr int kRecoverySeeds = 6;
#endif
constexpr double kRecoveryFlightS = kOutageStartS + kOutageS + 2.0;
// The command's largest change per controller sample within 1 s of recovery. With the failsafe: stated from the
// measured 20-seed figures (docs/sensing.md, 0.048 rad at p90) with a margin. Without a limit the dead-reckoned
// position (1.7-2.8 m off by then) is flown, and the reference, shifted by the reset, brings the vehicle back over
// ResetCompensation::kBlendS: its outer loop's 10 Hz steps while it accelerates back are up to 0.093 rad over the
// 6 seeds, the bound 0.15 rad. With the compensation removed both are far above (docs/sensing.md).
constexpr double kMaxRecoveryTiltStepWithFailsafeRad = 0.08;
constexpr double kMaxRecoveryTiltStepDeadReckoningFlownRad = 0.15;
// The reported step against the estimate's own step at the reset sample less the truth's over that sample: what
// is left is one controller period of the estimate's motion error, millimetres.
constexpr double kResetStepToleranceM = 0.01, kResetVelocityStepToleranceMps = 0.05;

class OutageRecovery : public ::testing::TestWithParam<double> {};

TEST_P(OutageRecovery, TheFirstFixAfterTheOutageIsAResetTheControllerDoesNotKickOn) {
  const double limit_s = GetParam();
  double worst = 0.0;
  for (int seed = 1; seed <= kRecoverySeeds; ++seed) {
    const OutageFlight f = FlyOutage("mpc_backstepping_tuned.yaml", limit_s,
                                     {"sensors.seed=" + std::to_string(seed),
                                      "duration_s=" + std::to_string(kRecoveryFlightS)});
    ASSERT_TRUE(f.metrics.estimation);
    const EstimationMetrics& e = *f.metrics.estimation;
    ASSERT_TRUE(e.gnss_recovery_s) << seed;
    EXPECT_GT(*e.gnss_recovery_s, kOutageStartS + kOutageS) << seed;
    EXPECT_LT(*e.gnss_recovery_s, kOutageStartS + kOutageS + kHorizonS + 2 * kGnssPeriodS) << seed;
    // Exactly one reset, at the recovery, and its reported step is the estimate's jump there.
    int resets = 0;
    for (std::size_t k = 1; k < f.samples.size(); ++k) {
      const SimulationSample& s = f.samples[k];
      const SimulationSample& p = f.samples[k - 1];
      if (s.estimate.reset_count == p.estimate.reset_count) continue;
      ++resets;
      EXPECT_NEAR(s.time_s, *e.gnss_recovery_s, 1e-9) << seed;
      const Vec3 jump = (s.estimate.measurement.position_ned_m - p.estimate.measurement.position_ned_m) -
                        (s.state.position_ned_m - p.state.position_ned_m);
      const Vec3 velocity_jump = (s.estimate.measurement.velocity_ned_mps - p.estimate.measurement.velocity_ned_mps) -
                                 (s.ground_velocity_ned_mps - p.ground_velocity_ned_mps);
      EXPECT_LT((jump - s.estimate.position_reset_ned_m).norm(), kResetStepToleranceM) << seed;
      EXPECT_LT((velocity_jump - s.estimate.velocity_reset_ned_mps).norm(), kResetVelocityStepToleranceMps) << seed;
      EXPECT_GT(s.estimate.position_reset_ned_m.norm(), 10 * kResetStepToleranceM) << seed;  // a real step
    }
    EXPECT_EQ(resets, 1) << seed;
    EXPECT_LT(e.gnss_recovery_tilt_step_max_rad, std::isfinite(limit_s) ? kMaxRecoveryTiltStepWithFailsafeRad
                                                                         : kMaxRecoveryTiltStepDeadReckoningFlownRad)
        << seed;
    worst = std::max(worst, e.gnss_recovery_tilt_step_max_rad);
  }
  std::printf("[ figures ] limit %g s: largest tilt step within 1 s of recovery over %d seeds %.4f rad\n", limit_s,
              kRecoverySeeds, worst);
}

INSTANTIATE_TEST_SUITE_P(SensingScenario, OutageRecovery,
                         ::testing::Values(kLimitS, std::numeric_limits<double>::infinity()),
                         [](const ::testing::TestParamInfo<double>& info) {
                           return std::isfinite(info.param) ? std::string("WithTheFailsafe")
                                                            : std::string("DeadReckoningFlown");
                         });

}  // namespace
}  // namespace helitrack
