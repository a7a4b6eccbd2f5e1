// The attitude controller of Section IV: the Lyapunov identity W2dot = -alpha e' K_eta e, closed-loop
// settling through the torque map (13), its limits and the full plant, yaw wrapping, the feed-forward extension,
// the discretised gains and the invalid-input fallback. Figures quoted in docs/inner-loop.md come from here.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "helitrack/control/backstepping.hpp"
#include "helitrack/math/rk4.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/model/helicopter.hpp"
#include "test_util.hpp"

// Under AddressSanitizer the plant integration runs many times slower; the closed-loop sweeps then simulate every
// kSanitizerStride-th of the same seeded initial states, so the suite stays fast. Release runs all of them.

namespace helitrack {
namespace {

#if defined(HELITRACK_TEST_SANITIZED)
constexpr int kSweepStride = 10;
#else
constexpr int kSweepStride = 1;
#endif

constexpr int kSweepRuns = 1000;
constexpr double kSettledErrorRad = 1e-3;  // settled: attitude error below 1e-3 rad
// Settling time through the map (13), the limits, the full plant at 1 ms and the controller through a ZOH at
// 200 Hz, from |phi|, |theta| < 0.5 rad, any yaw, |p|, |q|, |r| < 1 rad/s. Measured worst case of the 1,000 runs:
// 1.36 s (printed as settling_time_max_s); the bound leaves 10 % margin.
constexpr double kSettlingTimeS = 1.5;
constexpr double kPlantStepS = 1e-3;
constexpr int kPlantStepsPerSample = 5;  // 200 Hz = kBacksteppingRecommendedSamplePeriodS / 1 ms

// Central differences of W2 along the flow with h = eps^(1/3): truncation and rounding both ~1e-10 relative.
constexpr double kW2DotTol = 1e-6;
// One RK4 step of the continuous closed loop may raise W2 by its local truncation error, O(h^5) relative.
constexpr double kW2StepRelTol = 1e-9;
constexpr double kW2StepAbsTol = 1e-12;  // [J] rounding floor near W2 = 0
constexpr double kMapTol = 1e-9;         // A v_c + B = tau, relative to |tau - B| (LU solve, rounding only)
constexpr double kReferenceTrimRelTol = 1e-4;  // reference hover trim (docs/conventions.md), four figures

HelicopterParameters Paper() { return HelicopterParameters{}; }

/// A measured figure, to four significant digits.
std::string Figure(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

/// Records a measured figure (XML output) and prints it, so the gtest filter quoted in docs/inner-loop.md shows it.
void Report(const std::string& key, const std::string& value) {
  ::testing::Test::RecordProperty(key, value);
  std::printf("[  figure  ] %s = %s\n", key.c_str(), value.c_str());
}
void Report(const std::string& key, int value) { Report(key, std::to_string(value)); }

/// The rigid body (3)-(4) with a body torque [N m]: the state's euler and omega only.
PlantState RigidBodyDerivative(const HelicopterParameters& p, const PlantState& s, const Vec3& torque) {
  const Vec3& inertia = p.inertia_diag_kgm2;
  PlantState dx;
  dx.euler_rad = EulerRateMatrix(s.euler_rad) * s.omega_body_radps;
  dx.omega_body_radps =
      (-s.omega_body_radps.cross(inertia.cwiseProduct(s.omega_body_radps)) + torque).cwiseQuotient(inertia);
  return dx;
}

AttitudeMeasurement Measure(const PlantState& s) { return AttitudeMeasurement{s.euler_rad, s.omega_body_radps}; }

/// eta - eta_d, yaw wrapped: written out here from Section IV, independent of the controller.
Vec3 ErrorOf(const Vec3& eta, const Vec3& eta_d) {
  Vec3 e = eta - eta_d;
  e.z() = std::remainder(e.z(), 2.0 * kPi);
  return e;
}

/// W2 = 1/2 e' K e + 1/2 z1' I z1 from the definitions of Section IV, z1 = omega - omega_d with
/// omega_d = gamma (eta_d_dot_ff - alpha e) (eta_d_dot_ff = 0 in the paper configuration).
double W2Oracle(const HelicopterParameters& p, const BacksteppingSettings& s, const PlantState& x, const Vec3& eta_d,
                const Vec3& eta_d_dot_ff) {
  const Vec3 e = ErrorOf(x.euler_rad, eta_d);
  const Vec3 omega_d = EulerRateMatrix(x.euler_rad).inverse() * (eta_d_dot_ff - s.alpha * e);
  const Vec3 z1 = x.omega_body_radps - omega_d;
  return 0.5 * e.dot(s.k_eta.cwiseProduct(e)) + 0.5 * z1.dot(p.inertia_diag_kgm2.cwiseProduct(z1));
}

Vec3 RandomInitialAttitude(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> tilt(-0.5, 0.5), yaw(-kPi, kPi);
  return test::DrawLastFirst<Vec3>([&](int i) { return i < 2 ? tilt(rng) : yaw(rng); });
}

// ---------------------------------------------------------------------------------------------------------------
// Settings

TEST(BacksteppingSettings, DefaultsAreThePaperConfigurationCriticallyDamped) {
  const HelicopterParameters p = Paper();
  const BacksteppingSettings s = PaperBacksteppingSettings(p);
  const BacksteppingSettings defaults;
  EXPECT_LT((s.k_eta - defaults.k_eta).norm(), 1e-12 * s.k_eta.norm());
  EXPECT_EQ(s.alpha, defaults.alpha);
  EXPECT_FALSE(s.feedforward_euler_rate);
  EXPECT_EQ(s.k_z, Vec3::Zero());
  EXPECT_EQ(s.tilt_max_rad, p.tilt_max_rad);
  EXPECT_EQ(s.thrust_tail_max_n, p.thrust_tail_max_n);
  for (int i = 0; i < 3; ++i) {
    // lambda^2 + alpha lambda + K_i / I_i = 0 has a double root at -alpha/2 iff alpha^2 = 4 K_i / I_i.
    const double discriminant = s.alpha * s.alpha - 4.0 * s.k_eta[i] / p.inertia_diag_kgm2[i];
    EXPECT_NEAR(discriminant, 0.0, 1e-12 * s.alpha * s.alpha) << "axis " << i;
  }
  EXPECT_FALSE(ValidateBacksteppingSettings(s).has_value());
}

TEST(BacksteppingSettings, InvalidSettingsAreNamedAndRejectedAtConstruction) {
  BacksteppingSettings s = PaperBacksteppingSettings(Paper());
  s.alpha = 0.0;
  ASSERT_TRUE(ValidateBacksteppingSettings(s).has_value());
  EXPECT_NE(ValidateBacksteppingSettings(s)->find("alpha"), std::string::npos);
  EXPECT_THROW(BacksteppingAttitude(Paper(), s), std::invalid_argument);
  s = PaperBacksteppingSettings(Paper());
  s.k_eta.y() = -1.0;
  ASSERT_TRUE(ValidateBacksteppingSettings(s).has_value());
  EXPECT_NE(ValidateBacksteppingSettings(s)->find("k_eta[1]"), std::string::npos);
  s = PaperBacksteppingSettings(Paper());
  s.k_z.z() = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(ValidateBacksteppingSettings(s).has_value());
  EXPECT_NE(ValidateBacksteppingSettings(s)->find("k_z[2]"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------------------------
// The law and its Lyapunov identity

TEST(BacksteppingLaw, TorqueIsThePrintedLawOfSectionFour) {
  // tau = omega x I omega - alpha I gamma eta_dot - alpha I gamma_dot eta_err - H' K_eta eta_err, written out here.
  const HelicopterParameters p = Paper();
  const BacksteppingSettings s = PaperBacksteppingSettings(p);
  const BacksteppingAttitude controller(p, s);
  const Mat3 inertia = p.inertia_diag_kgm2.asDiagonal();
  const Mat3 k_eta = s.k_eta.asDiagonal();
  std::mt19937_64 rng(401);
  for (int i = 0; i < 200; ++i) {
    const Vec3 eta = test::RandomVec3(rng, -1.0, 1.0), eta_d = test::RandomVec3(rng, -1.0, 1.0);
    const Vec3 omega = test::RandomVec3(rng, -2.0, 2.0);
    const Mat3 h = EulerRateMatrix(eta), gamma = h.inverse();
    const Vec3 eta_dot = h * omega;
    // gamma_dot by central differences of gamma along eta_dot: independent of EulerRateMatrixInverseDot.
    const double step = test::FiniteDifferenceStep();
    const Mat3 gamma_dot =
        (EulerRateMatrix(eta + step * eta_dot).inverse() - EulerRateMatrix(eta - step * eta_dot).inverse()) /
        (2.0 * step);
    const Vec3 e = ErrorOf(eta, eta_d);
    const Vec3 expected = omega.cross(inertia * omega) - s.alpha * inertia * gamma * eta_dot -
                          s.alpha * inertia * gamma_dot * e - h.transpose() * k_eta * e;
    AttitudeCommand cmd;
    cmd.euler_desired_rad = eta_d;
    cmd.thrust_main_n = p.WeightN();
    BacksteppingOutput out;
    controller.Update({eta, omega}, cmd, &out);
    ASSERT_TRUE(IsUsable(out.status));
    // gamma_dot by differences carries ~1e-10 relative error, times alpha I e.
    EXPECT_LT((out.torque_requested_nm - expected).norm(), 1e-7 * std::max(1.0, expected.norm()));
  }
}

struct LyapunovCase {
  const char* name;
  bool feedforward;
  Vec3 k_z;
  bool moving_reference;
};

TEST(BacksteppingLyapunov, W2DerivativeAlongTheRigidBodyIsMinusAlphaErrorKError) {
  // dW2/dt by central differences along the closed-loop rigid body (3)-(4) with the requested torque applied.
  // Paper law, constant eta_d: W2dot = -alpha e' K_eta e. With damping: -z1' K_z z1 more. With feed-forward of
  // eta_d_dot and eta_d_ddot the same identity holds for a moving eta_d (docs/inner-loop.md, derivation).
  const HelicopterParameters p = Paper();
  const LyapunovCase cases[] = {
      {"paper", false, Vec3::Zero(), false},
      {"damping", false, Vec3(0.5, 0.8, 0.6), false},
      {"feedforward_moving_reference", true, Vec3::Zero(), true},
      {"feedforward_and_damping_moving_reference", true, Vec3(0.5, 0.8, 0.6), true},
  };
  std::mt19937_64 rng(402);
  std::uniform_real_distribution<double> tilt(-1.0, 1.0), yaw(-kPi, kPi);
  double worst_error = 0.0, largest_fd = -std::numeric_limits<double>::infinity();
  for (const LyapunovCase& c : cases) {
    BacksteppingSettings s = PaperBacksteppingSettings(p);
    s.feedforward_euler_rate = c.feedforward;
    s.k_z = c.k_z;
    const BacksteppingAttitude controller(p, s);
    for (int i = 0; i < 500; ++i) {
      PlantState x;
      x.euler_rad = test::DrawLastFirst<Vec3>([&](int i) { return i < 2 ? tilt(rng) : yaw(rng); });
      x.omega_body_radps = test::RandomVec3(rng, -2.0, 2.0);
      const Vec3 eta_d = test::DrawLastFirst<Vec3>([&](int i) { return i < 2 ? tilt(rng) : yaw(rng); });
      const Vec3 eta_d_dot = c.moving_reference ? test::RandomVec3(rng, -1.0, 1.0) : Vec3::Zero();
      const Vec3 eta_d_ddot = c.moving_reference ? test::RandomVec3(rng, -3.0, 3.0) : Vec3::Zero();
      // Keep away from the yaw wrap, where e (and so W2) is discontinuous.
      if (std::abs(ErrorOf(x.euler_rad, eta_d).z()) > kPi - 0.05) continue;
      AttitudeCommand cmd;
      cmd.euler_desired_rad = eta_d;
      cmd.euler_rate_desired_radps = eta_d_dot;
      cmd.euler_accel_desired_radps2 = eta_d_ddot;
      cmd.thrust_main_n = p.WeightN();
      BacksteppingOutput out;
      controller.Update(Measure(x), cmd, &out);
      ASSERT_TRUE(IsUsable(out.status));
      const PlantState f = RigidBodyDerivative(p, x, out.torque_requested_nm);
      const double h = test::FiniteDifferenceStep();
      const auto w2_at = [&](double t) {
        const Vec3 eta_d_t = eta_d + t * eta_d_dot + 0.5 * t * t * eta_d_ddot;
        const Vec3 rate_t = eta_d_dot + t * eta_d_ddot;
        return W2Oracle(p, s, x + t * f, eta_d_t, c.feedforward ? rate_t : Vec3::Zero());
      };
      const double fd = (w2_at(h) - w2_at(-h)) / (2.0 * h);
      const Vec3 e = ErrorOf(x.euler_rad, eta_d);
      const Vec3 z1 = x.omega_body_radps - EulerRateMatrix(x.euler_rad).inverse() *
                                               ((c.feedforward ? eta_d_dot : Vec3::Zero()) - s.alpha * e);
      const double identity = -s.alpha * e.dot(s.k_eta.cwiseProduct(e)) - z1.dot(s.k_z.cwiseProduct(z1));
      const double scale = std::max(1.0, std::abs(identity));
      EXPECT_NEAR(fd, identity, kW2DotTol * scale) << c.name << " trial " << i;
      EXPECT_LE(fd, kW2DotTol * scale) << c.name << " trial " << i;  // never positive
      // The controller's own W2 is the one of Section IV.
      EXPECT_NEAR(controller.W2(Measure(x), cmd), w2_at(0.0), 1e-12 * std::max(1.0, w2_at(0.0)));
      worst_error = std::max(worst_error, std::abs(fd - identity) / scale);
      largest_fd = std::max(largest_fd, fd);
    }
  }
  Report("w2dot_fd_worst_rel_error", Figure(worst_error));
  Report("w2dot_fd_max", Figure(largest_fd));  // the least negative W2dot
}

TEST(BacksteppingLyapunov, W2IsNonIncreasingAlongTheClosedLoopRigidBody) {
  // 1,000 seeded initial states, torque applied directly (no map, no limits), RK4 of the continuous closed loop.
  // W2 may rise across a yaw wrap, where e_psi jumps from +-pi to -+pi (W2 is a Lyapunov function on each chart of
  // the wrapped error, not across its cut): such steps restart the comparison and are counted. The random states
  // seldom reach the cut, so four more start just short of it with a yaw rate that carries them across: those
  // must wrap exactly once, and settle on the other side (the short way from there).
  const HelicopterParameters p = Paper();
  const BacksteppingSettings s = PaperBacksteppingSettings(p);
  const BacksteppingAttitude controller(p, s);
  AttitudeCommand cmd;
  cmd.thrust_main_n = p.WeightN();
  const double settled_w2 = 0.5 * s.k_eta.minCoeff() * kSettledErrorRad * kSettledErrorRad;
  constexpr double kStepS = 5e-3;
  constexpr double kHorizonS = 3.0;
  double largest_rise = -std::numeric_limits<double>::infinity();  // max over steps of (W2+ - W2) / W2
  // Flies one initial state; returns the number of steps that crossed the yaw cut.
  const auto fly = [&](PlantState x, int run) {
    int wraps = 0;
    const auto closed_loop = [&](double, const PlantState& y) {
      BacksteppingOutput out;
      controller.Update(Measure(y), cmd, &out);
      return RigidBodyDerivative(p, y, out.torque_requested_nm);
    };
    double w2 = W2Oracle(p, s, x, cmd.euler_desired_rad, Vec3::Zero());
    double t = 0.0;
    for (; t < kHorizonS && w2 > settled_w2; t += kStepS) {
      const double yaw_error_before = ErrorOf(x.euler_rad, cmd.euler_desired_rad).z();
      x = Rk4Step(closed_loop, t, x, kStepS);
      const double yaw_error_after = ErrorOf(x.euler_rad, cmd.euler_desired_rad).z();
      const double next = W2Oracle(p, s, x, cmd.euler_desired_rad, Vec3::Zero());
      if (std::abs(yaw_error_after - yaw_error_before) > kPi) {
        ++wraps;
      } else {
        EXPECT_LE(next, w2 * (1.0 + kW2StepRelTol) + kW2StepAbsTol) << "run " << run << " t " << t;
        largest_rise = std::max(largest_rise, (next - w2) / w2);
      }
      w2 = next;
    }
    EXPECT_LE(w2, settled_w2) << "run " << run << " did not settle in " << kHorizonS << " s";
    return wraps;
  };
  std::mt19937_64 rng(403);
  int runs = 0, wraps = 0;
  for (int run = 0; run < kSweepRuns; ++run) {
    PlantState x;
    x.euler_rad = RandomInitialAttitude(rng);
    x.omega_body_radps = test::RandomVec3(rng, -1.0, 1.0);
    if (run % kSweepStride != 0) continue;
    ++runs;
    wraps += fly(x, run);
  }
  // Across the cut: psi 2 mrad short of +-pi, turning toward it at 3 rad/s. The loop decelerates the yaw at about
  // (K_psi pi / I_z + alpha r) = 350 rad/s^2, so it coasts 9 / 700 = 13 mrad before reversing: across the cut.
  for (const double side : {1.0, -1.0}) {
    for (const double tilt : {0.0, 0.3}) {
      PlantState x;
      x.euler_rad = Vec3(tilt, -tilt, side * (kPi - 0.002));
      x.omega_body_radps = Vec3(0.0, 0.0, side * 3.0);
      EXPECT_EQ(fly(x, -1), 1) << "side " << side << " tilt " << tilt;
    }
  }
  Report("runs", runs);
  Report("yaw_wraps_random_runs", wraps);
  Report("largest_relative_w2_rise", Figure(largest_rise));
}

// ---------------------------------------------------------------------------------------------------------------
// Closed loop through (13), the limits and the plant

TEST(BacksteppingClosedLoop, SettlesThroughTheRotorMapLimitsAndPlantWithAZeroOrderHold) {
  // Plant: PlantDerivative (paper force model) with the rotor inputs, T_M held at m g, Rk4Step at 1 ms; the
  // controller samples at 200 Hz and its output is held (ZOH). Settled: W2 <= 1/2 min(K_eta) (1e-3)^2, which
  // implies |eta_err| <= 1e-3 rad (W1 <= W2), and inside that level set no limit is active, so W2 keeps falling.
  const HelicopterParameters p = Paper();
  const BacksteppingSettings s = PaperBacksteppingSettings(p);
  const BacksteppingAttitude controller(p, s);
  ASSERT_NEAR(kPlantStepsPerSample * kPlantStepS, kBacksteppingRecommendedSamplePeriodS, 1e-15);
  AttitudeCommand cmd;
  cmd.thrust_main_n = p.WeightN();
  const double settled_w2 = 0.5 * s.k_eta.minCoeff() * kSettledErrorRad * kSettledErrorRad;
  std::mt19937_64 rng(404);
  double worst = 0.0, sum = 0.0;
  int runs = 0, saturated_runs = 0;
  for (int run = 0; run < kSweepRuns; ++run) {
    PlantState x;
    x.euler_rad = RandomInitialAttitude(rng);
    x.omega_body_radps = test::RandomVec3(rng, -1.0, 1.0);
    if (run % kSweepStride != 0) continue;
    ++runs;
    double t = 0.0;
    bool saturated = false, settled = false;
    BacksteppingOutput out;
    while (t <= kSettlingTimeS) {
      if (controller.W2(Measure(x), cmd) <= settled_w2) {
        settled = true;
        break;
      }
      controller.Update(Measure(x), cmd, &out);
      ASSERT_TRUE(IsUsable(out.status)) << "run " << run;
      ASSERT_LE(std::max(std::abs(out.inputs.tilt_lon_rad), std::abs(out.inputs.tilt_lat_rad)),
                s.tilt_max_rad * (1.0 + 1e-12));
      ASSERT_LE(std::abs(out.inputs.thrust_tail_n), s.thrust_tail_max_n);
      saturated = saturated || out.saturated;
      const auto plant = [&](double, const PlantState& y) { return PlantDerivative(p, {}, y, out.inputs, {}); };
      for (int k = 0; k < kPlantStepsPerSample; ++k) {
        x = Rk4Step(plant, t, x, kPlantStepS);
        t += kPlantStepS;
      }
    }
    ASSERT_TRUE(settled) << "run " << run << " from " << x.euler_rad.transpose() << " not settled in "
                         << kSettlingTimeS << " s";
    EXPECT_LT(BacksteppingAttitude::EulerError(x.euler_rad, cmd.euler_desired_rad).norm(), kSettledErrorRad);
    EXPECT_EQ(controller.Update(Measure(x), cmd, &out), ControlStatus::kOk);  // settled: no limit active
    worst = std::max(worst, t);
    sum += t;
    saturated_runs += saturated ? 1 : 0;
  }
  Report("runs", runs);
  Report("settling_time_max_s", Figure(worst));
  Report("settling_time_mean_s", Figure(sum / runs));
  Report("runs_with_saturation", saturated_runs);
}

TEST(BacksteppingClosedLoop, LinearisedLoopDiscretisedAtTheRecommendedRateKeepsItsPoles) {
  // Per axis, near hover: e'' = u / I_i with u = -K_i e - alpha I_i e' held over T (ZOH). Since K_i / I_i =
  // alpha^2 / 4 on every axis, x+ = (Phi - Gamma [alpha^2/4, alpha]) x with Phi = [1 T; 0 1], Gamma = [T^2/2; T].
  // The continuous loop has a double pole at -alpha/2; its sampled equivalent s = ln(z) / T must stay real and
  // close: natural frequency within 5 % at 200 Hz (recommended; 10 % at 100 Hz), damping ratio >= 1 (no ringing).
  const BacksteppingSettings s = PaperBacksteppingSettings(Paper());
  const double alpha = s.alpha;
  // Continuous loop gain L(s) = (alpha s + alpha^2/4) / s^2: crossover |L(j w_c)| = 1 and phase margin; a ZOH at
  // period T costs about w_c T / 2 of it.
  const double wc = std::sqrt(0.5 * (alpha * alpha + std::sqrt(std::pow(alpha, 4) + std::pow(alpha, 4) / 4.0)));
  const double phase_margin_deg = std::atan(alpha * wc / (0.25 * alpha * alpha)) * 180.0 / kPi;
  EXPECT_NEAR(std::abs(std::complex<double>(0.25 * alpha * alpha, alpha * wc)) / (wc * wc), 1.0, 1e-12);
  Report("crossover_radps", Figure(wc));
  Report("phase_margin_continuous_deg", Figure(phase_margin_deg));
  for (const double rate_hz : {1000.0, 200.0, 100.0, 50.0}) {
    const double t = 1.0 / rate_hz;
    Eigen::Matrix2d a;
    a << 1.0 - 0.125 * alpha * alpha * t * t, t - 0.5 * alpha * t * t,  //
        -0.25 * alpha * alpha * t, 1.0 - alpha * t;
    const Eigen::Vector2cd z = a.eigenvalues();
    const std::complex<double> s1 = std::log(z[0]) / t, s2 = std::log(z[1]) / t;
    const double wn = std::sqrt(s1.real() * s2.real()), zeta = -(s1.real() + s2.real()) / (2.0 * wn);
    const std::string tag = std::to_string(static_cast<int>(rate_hz)) + "hz";
    Report("sampled_poles_radps_" + tag, Figure(s1.real()) + " " + Figure(s2.real()));
    Report("sampled_wn_radps_" + tag, Figure(wn));
    Report("sampled_zeta_" + tag, Figure(zeta));
    Report("zoh_phase_loss_deg_" + tag, Figure(0.5 * wc * t * 180.0 / kPi));
    if (rate_hz < 100.0) continue;  // recorded for comparison only
    EXPECT_LT(std::abs(s1.imag()) + std::abs(s2.imag()), 1e-12) << tag;  // real poles
    EXPECT_NEAR(wn / (0.5 * alpha), 1.0, rate_hz >= 200.0 ? 0.05 : 0.10) << tag;
    EXPECT_GE(zeta, 1.0) << tag;
  }
  EXPECT_NEAR(1.0 / kBacksteppingRecommendedSamplePeriodS, 200.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------------------------
// The torque-to-input map (13) and its limits

TEST(BacksteppingInputs, UnsaturatedInputsReproduceTheRequestedTorqueThroughEq13) {
  const HelicopterParameters p = Paper();
  const BacksteppingSettings s = PaperBacksteppingSettings(p);
  const BacksteppingAttitude controller(p, s);
  std::mt19937_64 rng(405);
  std::uniform_real_distribution<double> thrust(0.5 * p.WeightN(), 2.0 * p.WeightN());
  int unsaturated = 0, tail_only = 0, tilt_only = 0;
  for (int i = 0; i < 2000; ++i) {
    // Errors from small (unsaturated) to large (saturated); every third sample has a large yaw error only, which
    // clips T_T while the tilt stays inside its limit.
    const double size = std::pow(10.0, std::uniform_real_distribution<double>(-3.0, 0.0)(rng));
    AttitudeMeasurement m{size * test::RandomVec3(rng, -1.0, 1.0), size * test::RandomVec3(rng, -2.0, 2.0)};
    if (i % 3 == 0) {
      m.euler_rad = Vec3(0.05 * m.euler_rad.x(), 0.05 * m.euler_rad.y(), 3.0 * m.euler_rad.z());
      m.omega_body_radps.head<2>() *= 0.05;
    }
    AttitudeCommand cmd;
    cmd.thrust_main_n = thrust(rng);
    BacksteppingOutput out;
    const ControlStatus status = controller.Update(m, cmd, &out);
    ASSERT_TRUE(IsUsable(status));
    ASSERT_EQ(status, out.status);
    const TorqueInputMap map = ComputeTorqueInputMap(p, cmd.thrust_main_n);
    const Vec3 v(out.inputs.tilt_lon_rad, out.inputs.tilt_lat_rad, out.inputs.thrust_tail_n);
    const Vec3 predicted = map.a * v + map.b;
    EXPECT_LT((predicted - out.torque_commanded_nm).norm(), kMapTol * std::max(1.0, predicted.norm()));
    EXPECT_EQ(out.inputs.thrust_main_n, cmd.thrust_main_n);
    // The unconstrained solution (full-pivot LU, independent of the controller's solve) decides saturation.
    const Vec3 free = map.a.fullPivLu().solve(out.torque_requested_nm - map.b);
    const bool tail_over = std::abs(free.z()) > s.thrust_tail_max_n;
    const bool tilt_over = free.head<2>().lpNorm<Eigen::Infinity>() > s.tilt_max_rad;
    EXPECT_LE(v.head<2>().lpNorm<Eigen::Infinity>(), s.tilt_max_rad * (1.0 + 1e-12));
    EXPECT_LE(std::abs(v.z()), s.thrust_tail_max_n);
    if (!out.saturated) {
      ++unsaturated;
      EXPECT_EQ(status, ControlStatus::kOk);
      EXPECT_FALSE(tail_over || tilt_over);
      const Vec3 scale = (out.torque_requested_nm - map.b).cwiseAbs();
      EXPECT_LT((predicted - out.torque_requested_nm).norm(), kMapTol * std::max(1.0, scale.norm()));
    } else {
      EXPECT_EQ(status, ControlStatus::kSaturated);
      EXPECT_TRUE(tail_over || tilt_over);
      if (tail_over && (v.head<2>().lpNorm<Eigen::Infinity>() < s.tilt_max_rad * (1.0 - 1e-12))) {
        // T_T clipped, (a, b) re-solved: roll and pitch torque as requested.
        ++tail_only;
        EXPECT_NEAR(std::abs(v.z()), s.thrust_tail_max_n, 1e-12);
        EXPECT_LT((predicted - out.torque_requested_nm).head<2>().norm(),
                  kMapTol * std::max(1.0, out.torque_requested_nm.norm()));
      }
      if (tilt_over && !tail_over) {
        // (a, b) scaled uniformly onto the limit: parallel to the unconstrained tilt.
        ++tilt_only;
        EXPECT_NEAR(v.head<2>().lpNorm<Eigen::Infinity>(), s.tilt_max_rad, 1e-12);
        const double cross = v.x() * free.y() - v.y() * free.x();
        EXPECT_LT(std::abs(cross), 1e-12 * free.head<2>().norm());
        EXPECT_GT(v.head<2>().dot(free.head<2>()), 0.0);
        EXPECT_NEAR(v.z(), free.z(), 1e-12 * std::max(1.0, std::abs(free.z())));
      }
    }
  }
  // The sample exercises every branch.
  EXPECT_GT(unsaturated, 100);
  EXPECT_GT(tail_only, 10);
  EXPECT_GT(tilt_only, 10);
  Report("unsaturated", unsaturated);
  Report("tail_clipped_only", tail_only);
  Report("tilt_scaled_only", tilt_only);
}

TEST(BacksteppingInputs, AtRestOnTargetTheInputsAreTheLinearisedHoverTrim) {
  // Zero error and rate at T_M = m g: tau = 0, so v_c = -A^-1 B, the hover trim of the linear map (13). It differs from
  // the exact trim (docs/conventions.md: a = -2.574e-4, b = 4.750e-3, T_T = 4.2224) by the O(tilt^2) terms of (11)-(12).
  const HelicopterParameters p = Paper();
  const BacksteppingAttitude controller(p, PaperBacksteppingSettings(p));
  for (const double yaw : {0.0, 1.0, -2.5}) {
    AttitudeCommand cmd;
    cmd.euler_desired_rad = Vec3(0.0, 0.0, yaw);
    cmd.thrust_main_n = p.WeightN();
    BacksteppingOutput out;
    ASSERT_EQ(controller.Update({Vec3(0.0, 0.0, yaw), Vec3::Zero()}, cmd, &out), ControlStatus::kOk);
    EXPECT_EQ(out.torque_requested_nm, Vec3::Zero());
    EXPECT_NEAR(out.inputs.tilt_lon_rad, -2.574e-4, 1e-6);
    EXPECT_NEAR(out.inputs.tilt_lat_rad, 4.750e-3, 1e-6);
    EXPECT_NEAR(out.inputs.thrust_tail_n, 4.2224, 1e-3);
    // And the exact plant torque there is of the order of the neglected terms, Q_M b^2 / 2 ~ 5e-5 N m.
    EXPECT_LT(BodyTorque(p, out.inputs).norm(), 1e-4);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Yaw wrapping

TEST(BacksteppingYaw, ErrorIsWrappedSoTheShortWayIsTaken) {
  const HelicopterParameters p = Paper();
  const BacksteppingAttitude controller(p, PaperBacksteppingSettings(p));
  struct Case {
    double psi, psi_d, expected_error;
  };
  const Case cases[] = {{kPi - 0.01, -kPi + 0.01, -0.02}, {-kPi + 0.01, kPi - 0.01, 0.02}, {3.0, -3.0, 6.0 - 2 * kPi},
                        {0.3, -0.2, 0.5}, {kPi, 0.0, kPi}, {-kPi, 0.0, kPi}};
  for (const Case& c : cases) {
    AttitudeCommand cmd;
    cmd.euler_desired_rad = Vec3(0.0, 0.0, c.psi_d);
    cmd.thrust_main_n = p.WeightN();
    BacksteppingOutput out;
    ASSERT_TRUE(IsUsable(controller.Update({Vec3(0.0, 0.0, c.psi), Vec3::Zero()}, cmd, &out)));
    EXPECT_NEAR(out.euler_error_rad.z(), c.expected_error, 1e-12) << c.psi << " vs " << c.psi_d;
    // At rest and level, tau_z = -K_psi e_psi: it turns the nose toward the target the short way.
    EXPECT_NEAR(out.torque_requested_nm.z(), -controller.settings().k_eta.z() * c.expected_error, 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Feed-forward extension

struct TrackingResult {
  double max_error_rad = 0.0;
  bool saturated = false;
};

TrackingResult TrackSinusoid(bool feedforward, bool with_acceleration) {
  // eta_d(t) = A sin(w t + phase), through the full plant at 1 ms and the controller at 200 Hz (ZOH), T_M = m g.
  // Starts on the reference (eta = eta_d(0), omega = gamma eta_d_dot(0)); the error is measured after 2 s.
  const HelicopterParameters p = Paper();
  BacksteppingSettings s = PaperBacksteppingSettings(p);
  s.feedforward_euler_rate = feedforward;
  const BacksteppingAttitude controller(p, s);
  const Vec3 amplitude(0.1, 0.1, 0.2), phase(0.0, 1.0, 2.0);
  constexpr double kW = 2.0;  // [rad/s], twice the outer loop's position bandwidth
  const auto reference = [&](double t, int derivative) {
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
      const double arg = kW * t + phase[i];
      const double values[] = {std::sin(arg), kW * std::cos(arg), -kW * kW * std::sin(arg)};
      r[i] = amplitude[i] * values[derivative];
    }
    return r;
  };
  PlantState x;
  x.euler_rad = reference(0.0, 0);
  x.omega_body_radps = EulerRateMatrixInverse(x.euler_rad) * reference(0.0, 1);
  TrackingResult result;
  double t = 0.0;
  BacksteppingOutput out;
  for (int sample = 0; t < 2.0 + 2.0 * kPi / kW; ++sample) {
    AttitudeCommand cmd;
    cmd.euler_desired_rad = reference(t, 0);
    cmd.euler_rate_desired_radps = reference(t, 1);
    cmd.euler_accel_desired_radps2 = with_acceleration ? reference(t, 2) : Vec3::Zero();
    cmd.thrust_main_n = p.WeightN();
    controller.Update(Measure(x), cmd, &out);
    result.saturated = result.saturated || out.saturated;
    if (t >= 2.0) result.max_error_rad = std::max(result.max_error_rad, out.euler_error_rad.lpNorm<Eigen::Infinity>());
    const auto plant = [&](double, const PlantState& y) { return PlantDerivative(p, {}, y, out.inputs, {}); };
    for (int k = 0; k < kPlantStepsPerSample; ++k) {
      x = Rk4Step(plant, t, x, kPlantStepS);
      t += kPlantStepS;
    }
  }
  return result;
}

TEST(BacksteppingFeedforward, TrackingASinusoidalAttitudeLagsLessWithEulerRateFeedforward) {
  // Linearised (docs/inner-loop.md): e = G(s) eta_d with G = -(s^2 + alpha s) / (s^2 + alpha s + alpha^2/4) for the
  // paper's law, -s^2 / (...) with eta_d_dot feed-forward, 0 with eta_d_dot and eta_d_ddot. At w = 2 rad/s:
  // |G| = 0.387 and 0.0385: the yaw axis (amplitude 0.2) sets the max error, 0.077 and 0.0077 rad.
  const TrackingResult paper = TrackSinusoid(false, false);
  const TrackingResult rate = TrackSinusoid(true, false);
  const TrackingResult full = TrackSinusoid(true, true);
  Report("max_error_paper_rad", Figure(paper.max_error_rad));
  Report("max_error_rate_feedforward_rad", Figure(rate.max_error_rad));
  Report("max_error_rate_and_accel_feedforward_rad", Figure(full.max_error_rad));
  EXPECT_FALSE(paper.saturated || rate.saturated || full.saturated);  // a linear-regime comparison
  const std::complex<double> jw(0.0, 2.0);
  const double alpha = kBacksteppingRecommendedAlpha;
  const std::complex<double> den = jw * jw + alpha * jw + 0.25 * alpha * alpha;
  const double paper_linear = 0.2 * std::abs((jw * jw + alpha * jw) / den);
  const double rate_linear = 0.2 * std::abs(jw * jw / den);
  Report("max_error_paper_linear_theory_rad", Figure(paper_linear));
  Report("max_error_rate_feedforward_linear_theory_rad", Figure(rate_linear));
  Report("ratio_paper_to_rate_feedforward", Figure(paper.max_error_rad / rate.max_error_rad));
  Report("ratio_rate_to_rate_and_accel_feedforward", Figure(rate.max_error_rad / full.max_error_rad));
  EXPECT_NEAR(paper.max_error_rad, paper_linear, 0.1 * paper_linear);
  EXPECT_NEAR(rate.max_error_rad, rate_linear, 0.2 * rate_linear);
  // Ordering and the measured ratios (10.1 and 200, docs/inner-loop.md) with margin.
  EXPECT_LT(rate.max_error_rad, paper.max_error_rad);
  EXPECT_LT(full.max_error_rad, rate.max_error_rad);
  EXPECT_GT(paper.max_error_rad / rate.max_error_rad, 8.0);
  EXPECT_GT(rate.max_error_rad / full.max_error_rad, 100.0);
}

// ---------------------------------------------------------------------------------------------------------------
// Invalid input

TEST(BacksteppingInvalidInput, NonFiniteInputGivesTheHoverTrimSafeOutput) {
  const HelicopterParameters p = Paper();
  BacksteppingSettings s = PaperBacksteppingSettings(p);
  s.feedforward_euler_rate = true;  // so that the rate and acceleration fields are read
  const BacksteppingAttitude controller(p, s);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  AttitudeMeasurement good_m{Vec3(0.1, -0.2, 0.3), Vec3(0.2, 0.1, -0.1)};
  AttitudeCommand good_c;
  good_c.thrust_main_n = 90.0;
  for (const double bad : {nan, inf, -inf}) {
    for (int field = 0; field < 5; ++field) {
      for (int axis = 0; axis < 3; ++axis) {
        AttitudeMeasurement m = good_m;
        AttitudeCommand c = good_c;
        switch (field) {
          case 0: m.euler_rad[axis] = bad; break;
          case 1: m.omega_body_radps[axis] = bad; break;
          case 2: c.euler_desired_rad[axis] = bad; break;
          case 3: c.euler_rate_desired_radps[axis] = bad; break;
          case 4: c.euler_accel_desired_radps2[axis] = bad; break;
        }
        BacksteppingOutput out;
        EXPECT_EQ(controller.Update(m, c, &out), ControlStatus::kInvalidInput) << field << " " << axis;
        EXPECT_EQ(out.status, ControlStatus::kInvalidInput);
        EXPECT_FALSE(out.saturated);
        // Safe output: the paper plant's reference hover trim (docs/conventions.md), commanded T_M as it is valid.
        EXPECT_NEAR(out.inputs.tilt_lon_rad, -2.574e-4, kReferenceTrimRelTol * 2.574e-4 + 0.5e-7);
        EXPECT_NEAR(out.inputs.tilt_lat_rad, 4.750e-3, kReferenceTrimRelTol * 4.750e-3 + 0.5e-6);
        EXPECT_NEAR(out.inputs.thrust_tail_n, 4.2224, kReferenceTrimRelTol * 4.2224);
        EXPECT_EQ(out.inputs.thrust_main_n, 90.0);
      }
    }
    AttitudeCommand c = good_c;
    c.thrust_main_n = bad;
    BacksteppingOutput out;
    EXPECT_EQ(controller.Update(good_m, c, &out), ControlStatus::kInvalidInput);
    EXPECT_EQ(out.inputs.thrust_main_n, p.WeightN());
    EXPECT_NEAR(out.inputs.thrust_tail_n, 4.2224, kReferenceTrimRelTol * 4.2224);
  }
  // The safe output at m g is an equilibrium of the exact plant torque (11)-(12).
  EXPECT_LT(BodyTorque(p, controller.safe_inputs()).norm(), 1e-9);
  EXPECT_EQ(controller.safe_inputs().thrust_main_n, p.WeightN());
}

TEST(BacksteppingInvalidInput, OutOfDomainInputIsInvalidAndUnusedFieldsAreIgnored) {
  const HelicopterParameters p = Paper();
  const BacksteppingAttitude controller(p, PaperBacksteppingSettings(p));  // feed-forward off
  AttitudeCommand c;
  c.thrust_main_n = p.WeightN();
  BacksteppingOutput out;
  // H of eq (6) is singular at theta = +-pi/2.
  EXPECT_EQ(controller.Update({Vec3(0.0, 0.5 * kPi, 0.0), Vec3::Zero()}, c, &out), ControlStatus::kInvalidInput);
  EXPECT_EQ(controller.Update({Vec3(0.0, -2.0, 0.0), Vec3::Zero()}, c, &out), ControlStatus::kInvalidInput);
  // A negative thrust magnitude is out of domain: safe output with m g.
  c.thrust_main_n = -1.0;
  EXPECT_EQ(controller.Update({}, c, &out), ControlStatus::kInvalidInput);
  EXPECT_EQ(out.inputs.thrust_main_n, p.WeightN());
  // Feed-forward off: the rate and acceleration fields are not read.
  c.thrust_main_n = p.WeightN();
  c.euler_rate_desired_radps.x() = std::numeric_limits<double>::quiet_NaN();
  c.euler_accel_desired_radps2.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(IsUsable(controller.Update({Vec3(0.1, 0.0, 0.0), Vec3::Zero()}, c, &out)));
  EXPECT_TRUE(out.torque_requested_nm.allFinite());
  EXPECT_EQ(controller.Update({}, c, nullptr), ControlStatus::kInvalidInput);
}

}  // namespace
}  // namespace helitrack
