// The linear closed loop (analysis/linear_loop.hpp): the hold's discretisation against its closed form, and the
// broken-loop responses of the linearised multirate helicopter loop against the sweeps measured on the nonlinear
// loop at the same break points (analysis/loop_break.hpp).
#include "helitrack/analysis/linear_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <string>
#include <vector>

#include "helitrack/analysis/loop_break.hpp"
#include "helitrack/analysis/margins.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "test_util.hpp"

namespace helitrack::analysis {
namespace {

TEST(LinearLoop, TheZeroOrderHoldOfADoubleIntegratorAndOfALagIsTheirClosedForm) {
  const double t = 0.05;
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << 0.0, 1.0, 0.0, 0.0;
  b << 0.0, 1.0;
  const DiscreteSystem d = ZeroOrderHold(a, b, t);
  Eigen::MatrixXd phi(2, 2), gamma(2, 1);
  phi << 1.0, t, 0.0, 1.0;
  gamma << 0.5 * t * t, t;
  EXPECT_LT((d.transition - phi).norm(), 1e-15);
  EXPECT_LT((d.input - gamma).norm(), 1e-15);
  // x' = -x / tau + u / tau: exp(-T / tau) and 1 - exp(-T / tau).
  const double tau = 0.1;
  const DiscreteSystem lag = ZeroOrderHold(Eigen::MatrixXd::Constant(1, 1, -1.0 / tau),
                                           Eigen::MatrixXd::Constant(1, 1, 1.0 / tau), t);
  EXPECT_NEAR(lag.transition(0, 0), std::exp(-t / tau), 1e-15);
  EXPECT_NEAR(lag.input(0, 0), 1.0 - std::exp(-t / tau), 1e-15);
}

struct Comparison {
  double max_db = 0.0, max_deg = 0.0;
  int points = 0;
};

// The linear model's broken-loop response against the measured one, at the measured frequencies with coherence of
// at least 0.9 within the decade about the crossover (f_c / sqrt 10 to f_c sqrt 10).
Comparison CompareWithSweep(const io::Scenario& hover, const LinearLoop& linear, InjectionPoint point, int channel) {
  io::Scenario sweep_flight = hover;
  sweep_flight.simulation.duration_s = 126.0;
  SweepSettings sweep;  // analyze's default sweep: 0.05-20 Hz over 120 s
  sweep.point = point;
  sweep.chirp.magnitude = channel == 0 ? 0.8 : (channel == 1 ? 0.1 : 0.005);
  sweep.chirp.start_frequency_hz = 0.05;
  sweep.chirp.stop_frequency_hz = 20.0;
  sweep.chirp.sweep_s = 120.0;
  sweep.chirp.start_time_s = 5.0;
  const LoopMeasurement m = MeasureLoopBreak(sweep_flight, sweep);
  EXPECT_FALSE(m.flight_failed) << m.failure_reason;
  const std::vector<std::complex<double>> l = BrokenLoopResponse(linear, channel, m.loop.frequency_hz);
  const LoopMargins margins = MarginsOf(m.loop.frequency_hz, l);
  Comparison c;
  if (!margins.crossover_hz) return c;
  const double fc = *margins.crossover_hz;
  for (std::size_t i = 0; i < m.loop.size(); ++i) {
    const double f = m.loop.frequency_hz[i];
    if (m.loop.coherence[i] < 0.9 || f < fc / std::sqrt(10.0) || f > fc * std::sqrt(10.0)) continue;
    const double db = 20.0 * std::log10(std::abs(l[i]) / std::abs(m.loop.response[i]));
    const double deg = std::arg(l[i] / m.loop.response[i]) * 180.0 / kPi;
    c.max_db = std::max(c.max_db, std::abs(db));
    c.max_deg = std::max(c.max_deg, std::abs(deg));
    ++c.points;
  }
  return c;
}

TEST(LinearLoop, TheLinearisedLoopMatchesTheSweepOfTheNonlinearLoopOverTheCrossoverDecade) {
  struct Case {
    const char* controller;
    const char* fidelity;
  };
  for (const Case& k : {Case{"mpc_backstepping_paper", "paper"}, Case{"mpc_backstepping_paper", "full"},
                        Case{"cascaded_pid", "paper"}}) {
    const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
        test::SourcePath("config/analysis/hover_paper.yaml"),
        {{std::string("plant.fidelity=") + k.fidelity,
          std::string("controller.file=../controllers/") + k.controller + ".yaml"},
         ""}));
    const LinearLoop linear = LineariseLoop(hover);
    EXPECT_FALSE(linear.saturated_at_point) << k.controller;
    for (const auto& [point, channel] : {std::pair{InjectionPoint::kActuatorTiltLon, 2},
                                         std::pair{InjectionPoint::kActuatorTiltLat, 3},
                                         std::pair{InjectionPoint::kActuatorThrustMain, 0},
                                         std::pair{InjectionPoint::kActuatorThrustTail, 1}}) {
      const Comparison c = CompareWithSweep(hover, linear, point, channel);
      std::cout << "[ measured ] " << k.controller << " " << k.fidelity << " channel " << channel << ": "
                << c.points << " points, max " << c.max_db << " dB, " << c.max_deg << " deg\n";
      EXPECT_GE(c.points, 5);
      EXPECT_LT(c.max_db, 1.0);
      EXPECT_LT(c.max_deg, 5.0);
    }
  }
}

double LargestPoleRadius(const LinearLoop& loop) {
  double radius = 0.0;
  for (const ClosedLoopPole& pole : ClosedLoopPoles(loop)) radius = std::max(radius, std::abs(pole.z));
  return radius;
}

TEST(LinearLoop, TheGainMarginOfTheBrokenLoopIsWhereAPoleOfTheClosedLoopReachesTheUnitCircle) {
  // Two computations that share only the linearisation: the margin from the broken-loop response (a steady state
  // solved per frequency) and the poles (eigenvalues of the loop's transition) with the channel's effectiveness
  // scaled. For the single-rate PID they must agree to the bisection's resolution: the margin is exact there.
  const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
      test::SourcePath("config/analysis/hover_paper.yaml"),
      {{"controller.file=../controllers/cascaded_pid.yaml"}, ""}));
  const LinearLoop nominal = LineariseLoop(hover);
  ASSERT_EQ(nominal.schedule_length, 1);
  ASSERT_LT(LargestPoleRadius(nominal), 1.0);
  const std::vector<double> f = LogFrequencies(0.05, 50.0, 2000);
  const LoopMargins margins = MarginsOf(f, BrokenLoopResponse(nominal, 2, f));
  ASSERT_TRUE(margins.gain_margin_down_db.has_value());
  const double predicted = std::pow(10.0, *margins.gain_margin_down_db / 20.0);
  double stable = 1.0, unstable = 0.0;  // the effectiveness of channel a
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (stable + unstable);
    io::Scenario scaled = hover;
    scaled.simulation.actuators.effectiveness[2] = mid;
    (LargestPoleRadius(LineariseLoop(scaled)) < 1.0 ? stable : unstable) = mid;
  }
  std::cout << "[ measured ] gain reduction margin " << predicted << " (broken loop), " << stable << " (poles)\n";
  EXPECT_NEAR(stable / predicted, 1.0, 2e-3);
}

TEST(LinearLoop, EveryShippedControllerIsStableAtHoverAndItsLimitsAreInactive) {
  for (const char* controller : {"mpc_backstepping_paper", "mpc_backstepping_tuned", "mpc_backstepping_robust",
                                 "mpc_backstepping_constrained", "cascaded_pid"}) {
    for (const char* fidelity : {"paper", "full"}) {
      const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
          test::SourcePath("config/analysis/hover_paper.yaml"),
          {{std::string("plant.fidelity=") + fidelity,
            std::string("controller.file=../controllers/") + controller + ".yaml"},
           ""}));
      const LinearLoop loop = LineariseLoop(hover);
      EXPECT_FALSE(loop.saturated_at_point) << controller << " " << fidelity;
      EXPECT_LT(LargestPoleRadius(loop), 1.0) << controller << " " << fidelity;
    }
  }
}

TEST(LinearLoop, ALoopItCannotLineariseIsRefusedNamingWhy) {
  io::Scenario hover = HoverOperatingPoint(io::LoadScenario(test::SourcePath("config/analysis/hover_paper.yaml")));
  hover.simulation.actuators.delay_s = 0.01;
  EXPECT_THROW(LineariseLoop(hover), std::invalid_argument);
  EXPECT_THROW(BrokenLoopResponse(LineariseLoop(HoverOperatingPoint(io::LoadScenario(
                                      test::SourcePath("config/analysis/hover_paper.yaml")))),
                                  4, std::vector<double>{1.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace helitrack::analysis
