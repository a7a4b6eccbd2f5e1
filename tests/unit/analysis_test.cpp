// The analysis room (docs/margins.md): margins from a frequency response against a loop whose margins are known in
// closed form, the disk margin against brute force, Welch's estimate against a filter's exact response, the broken
// loop measured in closed loop against the loop it was built from (with noise inside the loop, where the direct
// estimate is biased), the chirp's shape, and the margins measured on the nonlinear helicopter loop against the
// stability boundaries found on the nonlinear flight.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <complex>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "helitrack/sim/excitation.hpp"
#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/analysis/margins.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "test_util.hpp"

namespace helitrack::analysis {
namespace {

constexpr double kPi = 3.14159265358979323846;
using C = std::complex<double>;

// L(s) = (kp + kd s) e^{-s tau} / s^2: a double integrator under PD control behind a pure delay.
C PdDelayLoop(double w, double kp, double kd, double tau) {
  const C s(0.0, w);
  return (kp + kd * s) * std::exp(-s * tau) / (s * s);
}

// Bisection for the root of f on [a, b] (f(a), f(b) of opposite signs): the oracle's own solver.
template <class F>
double Root(F f, double a, double b) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    ((f(a) < 0.0) == (f(m) < 0.0) ? a : b) = m;
  }
  return 0.5 * (a + b);
}

TEST(Margins, APdControlledDoubleIntegratorWithADelayHasItsClosedFormMargins) {
  const double kp = 1.0, kd = 1.2, tau = 0.1;
  // Gain crossover: |kp + j kd w| = w^2, so w^2 = (kd^2 + sqrt(kd^4 + 4 kp^2)) / 2.
  const double wc = std::sqrt(0.5 * (kd * kd + std::sqrt(std::pow(kd, 4) + 4.0 * kp * kp)));
  const double pm = std::atan2(kd * wc, kp) - wc * tau;  // 180 deg + arg L at wc [rad]
  // Phase crossover: atan(kd w / kp) = w tau; the gain margin is 1 / |L| there.
  const double wp = Root([&](double w) { return std::atan2(kd * w, kp) - w * tau; }, 2.0, 100.0);
  const double gm_db = -20.0 * std::log10(std::abs(PdDelayLoop(wp, kp, kd, tau)));
  std::vector<double> f;
  std::vector<C> l;
  for (const double hz : LogFrequencies(0.01, 10.0, 400)) {
    f.push_back(hz);
    l.push_back(PdDelayLoop(2.0 * kPi * hz, kp, kd, tau));
  }
  const LoopMargins m = MarginsOf(f, l);
  ASSERT_TRUE(m.phase_margin_deg && m.crossover_hz && m.delay_margin_s && m.gain_margin_up_db);
  EXPECT_NEAR(*m.crossover_hz, wc / (2.0 * kPi), 1e-3 * wc);
  EXPECT_NEAR(*m.phase_margin_deg, pm * 180.0 / kPi, 0.05);
  EXPECT_NEAR(*m.delay_margin_s, pm / wc, 1e-3);
  EXPECT_NEAR(*m.gain_margin_up_hz, wp / (2.0 * kPi), 2e-3 * wp);
  EXPECT_NEAR(*m.gain_margin_up_db, gm_db, 0.05);
  // The delay margin is the delay that closes the phase margin: with it added the loop is at the boundary.
  std::vector<C> delayed;
  for (std::size_t k = 0; k < f.size(); ++k) delayed.push_back(PdDelayLoop(2.0 * kPi * f[k], kp, kd, tau + pm / wc));
  EXPECT_NEAR(*MarginsOf(f, delayed).phase_margin_deg, 0.0, 0.1);
}

TEST(Margins, TheDiskMarginIsTheBruteForcePeakOfSMinusAHalfAndLiesInsideTheClassicalMargins) {
  const double kp = 2.0, kd = 1.5, tau = 0.05;
  std::vector<double> f;
  std::vector<C> l;
  for (const double hz : LogFrequencies(0.01, 20.0, 2000)) {
    f.push_back(hz);
    l.push_back(PdDelayLoop(2.0 * kPi * hz, kp, kd, tau));
  }
  const LoopMargins m = MarginsOf(f, l);
  double peak = 0.0;
  for (double w = 2.0 * kPi * 0.01; w < 2.0 * kPi * 20.0; w *= 1.0001)
    peak = std::max(peak, std::abs(1.0 / (1.0 + PdDelayLoop(w, kp, kd, tau)) - 0.5));
  EXPECT_NEAR(m.disk_alpha, 1.0 / peak, 2e-3 / peak);
  // Disk margins are conservative: a disk's gain and phase ranges lie within the one-at-a-time margins.
  ASSERT_TRUE(m.gain_margin_up_db && m.phase_margin_deg);
  EXPECT_LE(20.0 * std::log10(m.disk_gain_high), *m.gain_margin_up_db + 1e-9);
  EXPECT_LE(m.disk_phase_deg, *m.phase_margin_deg + 1e-9);
  EXPECT_NEAR(m.disk_gain_low * m.disk_gain_high, 1.0, 1e-12);  // balanced: symmetric in dB
}

// mu by brute force from below: for a diagonal complex perturbation mu(M) = max over unitary diagonal Q of the
// spectral radius of Q M (Doyle 1982), the first phase held at 0. A grid of `steps` per angle, then a grid ten times
// finer about the best point, twice.
double BruteForceMu(const Eigen::MatrixXcd& m, int steps) {
  const Eigen::Index n = m.rows();
  auto radius = [&](const Eigen::VectorXd& phase) {
    Eigen::MatrixXcd q = m;
    for (Eigen::Index i = 0; i < n; ++i) q.row(i) *= std::polar(1.0, phase[i]);
    return Eigen::ComplexEigenSolver<Eigen::MatrixXcd>(q, false).eigenvalues().cwiseAbs().maxCoeff();
  };
  Eigen::VectorXd best = Eigen::VectorXd::Zero(n);
  double best_value = radius(best);
  double width = 2.0 * kPi;
  for (int round = 0; round < 3; ++round) {
    const Eigen::VectorXd centre = best;
    const double step = width / steps;
    const long total = static_cast<long>(std::pow(steps, n - 1));
    for (long index = 0; index < total; ++index) {
      Eigen::VectorXd phase = centre;
      long rest = index;
      for (Eigen::Index i = 1; i < n; ++i) {
        phase[i] += (round == 0 ? 0.0 : -0.5 * width) + step * static_cast<double>(rest % steps);
        rest /= steps;
      }
      const double value = radius(phase);
      if (value > best_value) {
        best_value = value;
        best = phase;
      }
    }
    width = 2.0 * step;
  }
  return best_value;
}

Eigen::MatrixXcd RandomComplexMatrix(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXcd m(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) m(i, j) = C(normal(rng), normal(rng)) * (i == j ? 1.0 : 0.5 * (i + 1.0) / (j + 1.0));
  }
  return m;
}

TEST(Margins, TheStructuredSingularValueBoundIsMuByBruteForceForUpToThreeChannels) {
  // For up to three complex scalar blocks the D-scaled bound is mu itself (Doyle 1982), so the optimiser must reach
  // the brute-force maximum of rho(Q M); for four it is an upper bound. Always rho(M) <= mu <= sigma_max(M), and the
  // bound does not change under a diagonal similarity (it is an infimum over all of them).
  std::mt19937_64 rng(20201);
  for (const int n : {2, 3}) {
    for (int trial = 0; trial < (n == 2 ? 12 : 4); ++trial) {
      const Eigen::MatrixXcd m = RandomComplexMatrix(rng, n);
      Eigen::VectorXd scaling;
      const double bound = StructuredSingularValueUpperBound(m, &scaling);
      const double mu = BruteForceMu(m, n == 2 ? 360 : 72);
      EXPECT_GE(bound, mu * (1.0 - 1e-9)) << n << " " << trial;
      EXPECT_LE(bound, mu * (1.0 + 1e-4)) << n << " " << trial;
      EXPECT_LE(bound, Eigen::JacobiSVD<Eigen::MatrixXcd>(m).singularValues()(0) * (1.0 + 1e-12));
      Eigen::VectorXd d(n);
      for (int i = 0; i < n; ++i) d[i] = std::exp(1.5 * (i - 1.0));
      const Eigen::MatrixXcd similar = d.asDiagonal() * m * d.cwiseInverse().asDiagonal();
      Eigen::VectorXd fresh;
      EXPECT_NEAR(StructuredSingularValueUpperBound(similar, &fresh), bound, 1e-6 * bound) << n << " " << trial;
    }
  }
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::MatrixXcd m = RandomComplexMatrix(rng, 4);
    Eigen::VectorXd scaling;
    EXPECT_GE(StructuredSingularValueUpperBound(m, &scaling), BruteForceMu(m, 16) * (1.0 - 1e-9)) << trial;
  }
}

TEST(Margins, TheMultiloopDiskMarginOfDecoupledLoopsIsTheSmallestOfTheirOwn) {
  // Two loops that do not interact: S is diagonal, mu(S - I/2) = max_i |S_i - 1/2|, so the multiloop (and the
  // coupled) disk margin is the smaller of the two loops' own; coupling them through an off-diagonal term of S can
  // only lower it.
  std::vector<double> f;
  std::vector<C> l1, l2;
  std::vector<Eigen::MatrixXcd> s, coupled;
  for (const double hz : LogFrequencies(0.01, 20.0, 2000)) {
    f.push_back(hz);
    l1.push_back(PdDelayLoop(2.0 * kPi * hz, 2.0, 1.5, 0.05));
    l2.push_back(PdDelayLoop(2.0 * kPi * hz, 1.0, 1.2, 0.12));
    Eigen::MatrixXcd m = Eigen::MatrixXcd::Zero(2, 2);
    m(0, 0) = 1.0 / (1.0 + l1.back());
    m(1, 1) = 1.0 / (1.0 + l2.back());
    s.push_back(m);
    m(0, 1) = 0.3 * m(0, 0) * m(1, 1);
    m(1, 0) = 0.3 * m(0, 0) * m(1, 1);
    coupled.push_back(m);
  }
  const double own = std::min(MarginsOf(f, l1).disk_alpha, MarginsOf(f, l2).disk_alpha);
  const MultiloopDiskMargin m = MultiloopDiskMarginOf(f, s);
  EXPECT_NEAR(m.alpha, own, 1e-9 * own);
  EXPECT_NEAR(m.coupled_alpha, own, 1e-9 * own);
  const MultiloopDiskMargin c = MultiloopDiskMarginOf(f, coupled);
  EXPECT_LT(c.alpha, own);
  EXPECT_LE(c.coupled_alpha, c.alpha * (1.0 + 1e-12));
  EXPECT_NEAR(c.gain_low * c.gain_high, 1.0, 1e-12);
}

TEST(Margins, TheBandwidthsOfAnIntegratorLoopAreItsCrossover) {
  // L = w_c / s: S = s / (s + w_c) and T = w_c / (s + w_c), so |S| = |T| = 1/sqrt(2) exactly at w_c. A
  // second-order loop L = w_n^2 / (s (s + 2 zeta w_n)) with little damping: its bandwidths are checked by their
  // definitions on the closed forms of S and T, and they straddle the crossover (w_B < w_c < w_BT, Skogestad and
  // Postlethwaite 2.4.5).
  const double wc = 2.0 * kPi * 1.3;
  std::vector<double> f;
  std::vector<C> l;
  for (const double hz : LogFrequencies(0.01, 100.0, 3000)) {
    f.push_back(hz);
    l.push_back(wc / C(0.0, 2.0 * kPi * hz));
  }
  const LoopMargins m = MarginsOf(f, l);
  ASSERT_TRUE(m.sensitivity_bandwidth_hz && m.complementary_bandwidth_hz);
  EXPECT_NEAR(*m.sensitivity_bandwidth_hz, 1.3, 1e-4);
  EXPECT_NEAR(*m.complementary_bandwidth_hz, 1.3, 1e-4);
  const double wn = 2.0 * kPi * 0.8, zeta = 0.3;
  std::vector<C> second;
  for (const double hz : f) {
    const C s(0.0, 2.0 * kPi * hz);
    second.push_back(wn * wn / (s * (s + 2.0 * zeta * wn)));
  }
  const LoopMargins q = MarginsOf(f, second);
  ASSERT_TRUE(q.sensitivity_bandwidth_hz && q.complementary_bandwidth_hz);
  const auto s_at = [&](double hz) {
    const C s(0.0, 2.0 * kPi * hz);
    return std::abs(s * (s + 2.0 * zeta * wn) / (s * s + 2.0 * zeta * wn * s + wn * wn));
  };
  const auto t_at = [&](double hz) {
    const C s(0.0, 2.0 * kPi * hz);
    return std::abs(wn * wn / (s * s + 2.0 * zeta * wn * s + wn * wn));
  };
  EXPECT_NEAR(s_at(*q.sensitivity_bandwidth_hz), std::sqrt(0.5), 1e-4);
  EXPECT_NEAR(t_at(*q.complementary_bandwidth_hz), std::sqrt(0.5), 1e-4);
  // A resonant loop: |S| reaches 1/sqrt(2) before |T| falls to it (w_B < w_c < w_BT).
  ASSERT_TRUE(q.crossover_hz);
  EXPECT_LT(*q.sensitivity_bandwidth_hz, *q.crossover_hz);
  EXPECT_GT(*q.complementary_bandwidth_hz, *q.crossover_hz);
}

TEST(Margins, DiskRangesOfKnownAlphas) {
  double low = 0.0, high = 0.0, phase = 0.0;
  DiskRanges(0.5, &low, &high, &phase);
  EXPECT_NEAR(low, 0.6, 1e-12);
  EXPECT_NEAR(high, 1.0 / 0.6, 1e-12);
  EXPECT_NEAR(phase, 2.0 * std::atan(0.25) * 180.0 / kPi, 1e-12);
  DiskRanges(2.0, &low, &high, &phase);
  EXPECT_EQ(low, 0.0);
  EXPECT_TRUE(std::isinf(high));
  EXPECT_NEAR(phase, 90.0, 1e-12);
}

// y[k] = 0.3 x[k] + 0.2 x[k-1] + 0.7 y[k-1]: H(z) = (0.3 + 0.2 z^-1) / (1 - 0.7 z^-1).
C FilterResponse(double f_hz, double dt) {
  const C z1 = std::exp(C(0.0, -2.0 * kPi * f_hz * dt));
  return (0.3 + 0.2 * z1) / (1.0 - 0.7 * z1);
}

TEST(Spectral, WelchRecoversAKnownFilterAndItsCoherenceIsOneWithoutNoise) {
  const double dt = 0.01;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> x(20000), y(20000);
  double y_prev = 0.0, x_prev = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = n(rng);
    y[k] = 0.3 * x[k] + 0.2 * x_prev + 0.7 * y_prev;
    x_prev = x[k];
    y_prev = y[k];
  }
  const FrequencyResponse r = FrequencyResponseOf(x, y, dt, 512);
  ASSERT_EQ(r.size(), 256u);
  for (std::size_t k = 2; k < r.size(); k += 17) {
    const C exact = FilterResponse(r.frequency_hz[k], dt);
    EXPECT_NEAR(20.0 * std::log10(std::abs(r.response[k]) / std::abs(exact)), 0.0, 0.1) << r.frequency_hz[k];
    EXPECT_NEAR(std::arg(r.response[k] / exact) * 180.0 / kPi, 0.0, 1.0) << r.frequency_hz[k];
    EXPECT_GT(r.coherence[k], 0.99) << r.frequency_hz[k];
  }
}

TEST(Spectral, CoherenceFallsAsNoiseIsAddedToTheOutput) {
  // White x through a unit gain plus white noise of equal power: gamma^2 = 1 / (1 + 1) = 0.5 at every frequency.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> x(200000), y(200000);
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = n(rng);
    y[k] = x[k] + n(rng);
  }
  const FrequencyResponse r = FrequencyResponseOf(x, y, 0.01, 256);
  double mean = 0.0;
  for (const double g : r.coherence) mean += g / static_cast<double>(r.size());
  EXPECT_NEAR(mean, 0.5, 0.02);
}

// A discrete loop with noise inside it: u = c + d, c = -K * (P u + v), v white noise, d the excitation. The direct
// estimate -c/u mixes in the noise path; the broken-loop estimate from d recovers L = K P.
TEST(Spectral, TheBrokenLoopFromTheExcitationRecoversTheLoopDespiteNoiseInsideIt) {
  const double dt = 0.01;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::size_t count = 200000;
  std::vector<double> d(count), u(count), c(count);
  // P: y[k] = 0.9 y[k-1] + 0.1 u[k-1] (a lag); K: a gain of 2 with a one-sample delay (causal loop).
  double y = 0.0, u_prev = 0.0, y_prev = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    y = 0.9 * y + 0.1 * u_prev;
    const double v = 0.3 * n(rng);
    d[k] = n(rng);
    c[k] = -2.0 * (y_prev + v);
    u[k] = c[k] + d[k];
    u_prev = u[k];
    y_prev = y;
  }
  const FrequencyResponse r = BrokenLoopResponseOf(d, u, c, dt, 1024);
  const FrequencyResponse direct = FrequencyResponseOf(u, c, dt, 1024);  // -c/u, biased by the noise
  double worst_direct = 0.0;
  for (std::size_t k = 5; k < 200; k += 23) {
    const C z1 = std::exp(C(0.0, -2.0 * kPi * r.frequency_hz[k] * dt));
    const C exact = 2.0 * (0.1 * z1 / (1.0 - 0.9 * z1)) * z1;  // K P with K's one-sample delay
    // Within three times CIFER's random error of the estimate (its coherence falls where |L| is small against
    // the noise the loop carries), and within 5 % where the coherence is high.
    const double error = std::abs(r.response[k] / exact - 1.0);
    EXPECT_LT(error, 3.0 * r.random_error[k] + 0.01) << r.frequency_hz[k] << " Hz, coherence " << r.coherence[k];
    if (r.coherence[k] > 0.8) {
      EXPECT_LT(error, 0.05) << r.frequency_hz[k];
    }
    worst_direct = std::max(worst_direct, std::abs(-direct.response[k] / exact - 1.0));
  }
  EXPECT_GT(worst_direct, 0.2) << "the direct estimate should show the noise's bias (else the test proves nothing)";
}

TEST(Excitation, TheLogChirpHoldsThenSweepsFromStartToStopWithinItsFades) {
  LogChirpSettings s;
  s.magnitude = 0.2;
  s.start_frequency_hz = 0.5;
  s.stop_frequency_hz = 8.0;
  s.hold_s = 4.0;
  s.sweep_s = 20.0;
  s.fade_in_s = 1.0;
  s.fade_out_s = 2.0;
  s.start_time_s = 3.0;
  ASSERT_FALSE(ValidateLogChirp(s).has_value());
  const LogChirp chirp(s);
  EXPECT_EQ(chirp(2.99), 0.0);
  EXPECT_EQ(chirp(3.0 + 24.01), 0.0);
  EXPECT_DOUBLE_EQ(chirp.FrequencyHz(3.0 + 2.0), 0.5);
  EXPECT_NEAR(chirp.FrequencyHz(3.0 + 4.0 + 10.0), std::sqrt(0.5 * 8.0), 1e-12);  // halfway in log
  EXPECT_NEAR(chirp.FrequencyHz(3.0 + 24.0), 8.0, 1e-12);
  double peak = 0.0;
  for (double t = 3.0; t < 27.0; t += 1e-3) peak = std::max(peak, std::abs(chirp(t)));
  EXPECT_NEAR(peak, 0.2, 1e-3);
  // The phase is continuous at the end of the hold: no step in the value there (a hold of 3.3 cycles, so that a
  // phase restarted at zero would show).
  LogChirpSettings odd = s;
  odd.hold_s = 6.6;
  const LogChirp held(odd);
  ASSERT_GT(std::abs(held(3.0 + 6.6)), 0.1);
  EXPECT_NEAR(held(3.0 + 6.6 - 1e-7), held(3.0 + 6.6 + 1e-7), 1e-5);
  s.stop_frequency_hz = 0.4;
  EXPECT_TRUE(ValidateLogChirp(s).has_value());
}

// The paper's helicopter at hover: the delay margin measured from the tilt loops' sweeps predicts the transport
// delay at which the nonlinear flight loses stability, and the tilt loop's gain-reduction margin the effectiveness,
// within 10 %, for both force models.
TEST(LoopBreak, MeasuredMarginsPredictTheNonlinearStabilityBoundaries) {
  for (const char* fidelity : {"paper", "full"}) {
    const io::Scenario scenario = HoverOperatingPoint(io::LoadScenario(
        test::SourcePath("config/analysis/hover_paper.yaml"), {{std::string("plant.fidelity=") + fidelity}, ""}));
    io::Scenario sweep_flight = scenario;
    sweep_flight.simulation.duration_s = 76.0;
    SweepSettings sweep;
    sweep.point = InjectionPoint::kActuatorTiltLon;
    sweep.chirp.magnitude = 0.005;
    sweep.chirp.start_frequency_hz = 0.05;
    sweep.chirp.stop_frequency_hz = 20.0;
    sweep.chirp.sweep_s = 70.0;
    sweep.chirp.start_time_s = 5.0;
    const LoopMeasurement m = MeasureLoopBreak(sweep_flight, sweep);
    ASSERT_FALSE(m.flight_failed) << m.failure_reason;
    ASSERT_TRUE(m.margins.delay_margin_s && m.margins.gain_margin_down_db) << fidelity;
    io::Scenario flight = scenario;
    flight.simulation.duration_s = 12.0;
    const StabilityTest test;
    const auto delay = DelayAtInstability(flight, test, 0.5);
    ASSERT_TRUE(delay.has_value()) << fidelity;
    EXPECT_NEAR(*m.margins.delay_margin_s / *delay, 1.0, 0.10) << fidelity << ": measured " << *m.margins.delay_margin_s
                                                               << " s, nonlinear " << *delay << " s";
    // The tilt channel delayed alone: past the margin the nonlinear loop settles into a limit cycle, which the
    // stability test must read as unstable (it once read 80-126 ms here).
    StabilityTest kick_tilt = test;
    kick_tilt.kick_point = InjectionPoint::kActuatorTiltLon;
    const auto alone = DelayAtInstability(flight, kick_tilt, 0.5, 2);
    ASSERT_TRUE(alone.has_value()) << fidelity;
    EXPECT_NEAR(*m.margins.delay_margin_s / *alone, 1.0, 0.10) << fidelity << ": measured " << *m.margins.delay_margin_s
                                                               << " s, nonlinear (tilt channel alone) " << *alone << " s";
    const auto factor = EffectivenessAtInstability(flight, test, 2, false, 20.0);
    ASSERT_TRUE(factor.has_value()) << fidelity;
    const double predicted = std::pow(10.0, *m.margins.gain_margin_down_db / 20.0);
    EXPECT_NEAR(predicted / *factor, 1.0, 0.10) << fidelity << ": measured factor " << predicted << ", nonlinear "
                                                << *factor;
  }
}

TEST(LoopBreak, AnUnknownBreakPointOrAChirpOutsideTheFlightIsRefused) {
  const io::Scenario scenario = HoverOperatingPoint(io::LoadScenario(test::SourcePath("config/analysis/hover_paper.yaml")));
  SweepSettings sweep;
  sweep.point = InjectionPoint::kReferenceNorth;
  EXPECT_THROW(MeasureLoopBreak(scenario, sweep), std::invalid_argument);
  sweep.point = InjectionPoint::kActuatorTiltLat;
  sweep.chirp.sweep_s = 100.0;  // the flight is 20 s
  EXPECT_THROW(MeasureLoopBreak(scenario, sweep), std::invalid_argument);
}

}  // namespace
}  // namespace helitrack::analysis

namespace helitrack::analysis {
namespace {

TEST(AnalyzeCli, WritesEveryActuatorLoopsMarginsAndTheNonlinearBoundariesIntoAResultFolder) {
  const test::ScratchDir dir("analyze_cli");
  const std::string out = (dir.path() / "a").string();
  const test::CommandResult r = test::RunCommand(test::kCli + " analyze " +
                                                 test::SourcePath("config/analysis/hover_paper.yaml") +
                                                 " --sweep 60 --bisect --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(test::ReadFile(std::filesystem::path(out) / "analysis.json"));
  ASSERT_EQ(doc["loops"].size(), 4u);
  for (const auto& loop : doc["loops"]) {
    EXPECT_GT(loop["coherent_points"].get<int>(), 10) << loop["break"];
    EXPECT_TRUE(loop["margins"]["phase_margin_deg"].is_number()) << loop["break"];
    EXPECT_EQ(loop["response"]["frequency_hz"].size(), loop["response"]["coherence"].size());
  }
  EXPECT_TRUE(doc["nonlinear_boundaries"]["delay_at_instability_s"].is_number());
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / ".helitrack-result"));
}

TEST(AnalyzeCli, AnUnknownBreakPointIsExitTwoNamingItAndWritesNothing) {
  const test::ScratchDir dir("analyze_bad");
  const std::string out = (dir.path() / "a").string();
  for (const char* bad_text : {"--break reference.north_m", "--break actuator.tilt", "--from 5 --to 1"}) {
    const std::string bad = bad_text;
    const test::CommandResult r = test::RunCommand(test::kCli + " analyze " +
                                                   test::SourcePath("config/analysis/hover_paper.yaml") + " " + bad +
                                                   " --out " + out);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(bad.substr(0, bad.find(' '))), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << bad;
  }
}

}  // namespace
}  // namespace helitrack::analysis
