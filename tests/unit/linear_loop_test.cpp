// The linear closed loop (analysis/linear_loop.hpp): the hold's discretisation against its closed form, and the
// broken-loop responses of the linearised multirate helicopter loop against the sweeps measured on the nonlinear
// loop at the same break points (analysis/loop_break.hpp).
#include "helitrack/analysis/linear_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <random>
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

// The linear model's broken-loop response against the one measured by analyze's default sweep, over the decade
// about the linear model's crossover.
ResponseAgreement CompareWithSweep(const io::Scenario& hover, const LinearLoop& linear, InjectionPoint point,
                                   int channel) {
  io::Scenario sweep_flight = hover;
  sweep_flight.simulation.duration_s = 126.0;
  SweepSettings sweep;  // analyze's default sweep: 0.05-20 Hz over 120 s
  sweep.point = point;
  sweep.chirp.magnitude = DefaultChirpMagnitude(point);
  sweep.chirp.start_frequency_hz = 0.05;
  sweep.chirp.stop_frequency_hz = 20.0;
  sweep.chirp.sweep_s = 120.0;
  sweep.chirp.start_time_s = 5.0;
  const LoopMeasurement m = MeasureLoopBreak(sweep_flight, sweep);
  EXPECT_FALSE(m.flight_failed) << m.failure_reason;
  const std::vector<std::complex<double>> l = BrokenLoopResponse(linear, channel, m.loop.frequency_hz);
  const LoopMargins margins = MarginsOf(m.loop.frequency_hz, l);
  if (!margins.crossover_hz) return {};
  return CompareOverCrossoverDecade(m.loop, l, *margins.crossover_hz);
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
      const ResponseAgreement c = CompareWithSweep(hover, linear, point, channel);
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

TEST(LinearLoop, ChannelGainsOnTheLinearisationGiveTheBrokenLoopsGainMarginAsAPoleBoundary) {
  // WithChannelGains scales a channel where its command enters the plant, the operating point kept: for the
  // single-rate PID the gain at which a pole reaches the unit circle is the broken loop's gain-reduction margin.
  const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
      test::SourcePath("config/analysis/hover_paper.yaml"),
      {{"controller.file=../controllers/cascaded_pid.yaml"}, ""}));
  const LinearLoop nominal = LineariseLoop(hover);
  const std::vector<double> f = LogFrequencies(0.05, 50.0, 2000);
  for (const int channel : {2, 3}) {
    const LoopMargins margins = MarginsOf(f, BrokenLoopResponse(nominal, channel, f));
    ASSERT_TRUE(margins.gain_margin_down_db.has_value());
    const double predicted = std::pow(10.0, *margins.gain_margin_down_db / 20.0);
    double stable = 1.0, unstable = 0.0;
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (stable + unstable);
      Eigen::Vector4d gains = Eigen::Vector4d::Ones();
      gains[channel] = mid;
      (LargestPoleRadius(WithChannelGains(nominal, gains)) < 1.0 ? stable : unstable) = mid;
    }
    EXPECT_NEAR(stable / predicted, 1.0, 2e-3) << channel;
  }
}

TEST(LinearLoop, TheActuatorVectorsDiskMarginHoldsForEveryChannelsGainAtOnce) {
  // The loop broken at all four actuator channels together (Seiler, Packard and Gahinet 2020). Its multiloop disk
  // margin is a guarantee: any gains inside the disk's range on all four channels at once keep the loop stable, so
  // every corner of that box just inside it (16) and random points in it have their poles inside the unit circle.
  // It is at most each channel's own disk margin (one channel perturbed alone is one of its cases) and at least the
  // coupled margin. And the guarantee is not vacuous: all four gains together just beyond the single-channel
  // boundaries destabilise the loop.
  for (const char* controller : {"mpc_backstepping_paper", "cascaded_pid"}) {
    const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
        test::SourcePath("config/analysis/hover_paper.yaml"),
        {{std::string("controller.file=../controllers/") + controller + ".yaml"}, ""}));
    const LinearLoop nominal = LineariseLoop(hover);
    const std::vector<double> f = LogFrequencies(0.05, 20.0, 300);
    const MultiloopDiskMargin mimo = MultiloopDiskMarginOf(f, ActuatorVectorSensitivity(nominal, f));
    double smallest_own = 1e300;
    double boundary = 0.0;  // the highest gain below which one channel alone destabilises the loop
    for (int channel = 0; channel < 4; ++channel) {
      const LoopMargins own = MarginsOf(f, BrokenLoopResponse(nominal, channel, f));
      smallest_own = std::min(smallest_own, own.disk_alpha);
      if (own.gain_margin_down_db) boundary = std::max(boundary, std::pow(10.0, *own.gain_margin_down_db / 20.0));
    }
    std::cout << "[ measured ] " << controller << ": multiloop disk margin " << mimo.alpha << " (gains "
              << mimo.gain_low << "-" << mimo.gain_high << ", +-" << mimo.phase_deg << " deg at "
              << mimo.frequency_hz << " Hz), coupled " << mimo.coupled_alpha << ", smallest loop-at-a-time "
              << smallest_own << "\n";
    EXPECT_LE(mimo.alpha, smallest_own * (1.0 + 1e-9)) << controller;
    EXPECT_LE(mimo.coupled_alpha, mimo.alpha * (1.0 + 1e-9)) << controller;
    ASSERT_GT(mimo.alpha, 0.1) << controller;
    const double low = mimo.gain_low * 1.001, high = std::min(mimo.gain_high, 50.0) * 0.999;
    for (int corner = 0; corner < 16; ++corner) {
      Eigen::Vector4d gains;
      for (int c = 0; c < 4; ++c) gains[c] = (corner >> c) & 1 ? high : low;
      EXPECT_LT(LargestPoleRadius(WithChannelGains(nominal, gains)), 1.0) << controller << " corner " << corner;
    }
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> log_gain(std::log(low), std::log(high));
    for (int sample = 0; sample < 20; ++sample) {
      Eigen::Vector4d gains;
      for (int c = 0; c < 4; ++c) gains[c] = std::exp(log_gain(rng));
      EXPECT_LT(LargestPoleRadius(WithChannelGains(nominal, gains)), 1.0) << controller << " sample " << sample;
    }
    // Beyond: every channel reduced to just below the highest single-channel gain-reduction boundary.
    ASSERT_GT(boundary, 0.0) << controller;
    EXPECT_LT(boundary, mimo.gain_low) << controller;
    EXPECT_GT(LargestPoleRadius(WithChannelGains(nominal, Eigen::Vector4d::Constant(0.98 * boundary))), 1.0)
        << controller;
  }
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

// The smallest delay of channel `channel` alone (whole plant steps, to 0.3 s) at which the linear loop has a pole
// outside the unit circle.
double LinearDelayAtInstability(const io::Scenario& hover, int channel) {
  const double step = hover.simulation.plant_step_s;
  long stable = 0, unstable = static_cast<long>(std::lround(0.3 / step));
  while (unstable - stable > 1) {
    const long mid = (stable + unstable) / 2;
    io::Scenario delayed = hover;
    delayed.simulation.actuators.channel_delay_s[channel] = static_cast<double>(mid) * step;
    (LargestPoleRadius(LineariseLoop(delayed)) < 1.0 ? stable : unstable) = mid;
  }
  return static_cast<double>(unstable) * step;
}

TEST(LinearLoop, TheDelayMarginOfTheBrokenLoopIsTheDelayAtWhichAPoleLeavesTheUnitCircle) {
  // A transport delay of one channel in the linear model (whole periods as delayed-command states, the remainder as
  // a split hold) against the delay margin PM / w_c of that channel's broken loop: two computations that share only
  // the linearisation. They agree to the bisection's resolution (one plant step) for the single-rate PID and for the
  // multirate MPC + backstepping, whose broken loop is the excitation-frequency component of a periodic system: the
  // harmonics of its 20 Hz schedule carry too little to move the boundary.
  for (const char* controller : {"cascaded_pid", "mpc_backstepping_paper"}) {
    const io::Scenario hover = HoverOperatingPoint(io::LoadScenario(
        test::SourcePath("config/analysis/hover_paper.yaml"),
        {{std::string("controller.file=../controllers/") + controller + ".yaml"}, ""}));
    const LinearLoop nominal = LineariseLoop(hover);
    const std::vector<double> f = LogFrequencies(0.05, 50.0, 2000);
    for (const int channel : {2, 3}) {
      const LoopMargins margins = MarginsOf(f, BrokenLoopResponse(nominal, channel, f));
      ASSERT_TRUE(margins.delay_margin_s.has_value());
      const double boundary = LinearDelayAtInstability(hover, channel);
      std::cout << "[ measured ] " << controller << " channel " << channel << ": delay margin "
                << *margins.delay_margin_s << " s (broken loop), " << boundary << " s (poles, this channel alone)\n";
      // The first unstable whole plant step lies in [DM, DM + h).
      EXPECT_GE(boundary, *margins.delay_margin_s) << controller;
      EXPECT_LT(boundary, *margins.delay_margin_s + hover.simulation.plant_step_s) << controller;
    }
  }
}

TEST(LinearLoop, ALoopItCannotLineariseIsRefusedNamingWhy) {
  const io::Scenario sensed = HoverOperatingPoint(io::LoadScenario(
      test::SourcePath("config/analysis/hover_paper.yaml"), {{"sensors.profile=rtk"}, ""}));
  try {
    LineariseLoop(sensed);
    ADD_FAILURE() << "a loop with sensing was linearised";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.profile"), std::string::npos) << e.what();
  }
  EXPECT_THROW(BrokenLoopResponse(LineariseLoop(HoverOperatingPoint(io::LoadScenario(
                                      test::SourcePath("config/analysis/hover_paper.yaml")))),
                                  4, std::vector<double>{1.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace helitrack::analysis
