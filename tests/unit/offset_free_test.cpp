// Offset-free tracking (issue #8): the disturbance observer of control/disturbance_observer.hpp and its use in the
// MPC + backstepping cascade. Tunings and the numbers these tests print: docs/offset-free.md.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "helitrack/control/disturbance_observer.hpp"
#include "helitrack/control/mpc_backstepping_controller.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

constexpr double kObserverPeriodS = 0.005;       // the inner rate the cascade runs the observer at
constexpr double kEigenvalueTolerance = 1e-6;    // a double pole: eigenvalues of a defective matrix ~ sqrt(eps)
constexpr double kConvergedToleranceMps2 = 1e-3;  // after 12 / omega: (1 + omega t) e^(-omega t) ~ 8e-5 of |d|
constexpr double kSideForceN = 4.0;               // about the full model's tail-rotor side force
constexpr double kSteadyErrorM = 0.01;            // issue #8: below 1 cm
constexpr double kSettleTimeS = 20.0;             // ... from this time on (stated in docs/offset-free.md)
constexpr double kEstimateToleranceMps2 = 0.01;   // d_hat.y against F/m in the closed loop
constexpr double kNoDisturbanceChangeM = 0.005;   // issue #8: offset-free changes the paper tracking < 5 mm RMS
constexpr double kAcceptanceRmsM = 0.05;          // rms_pos_error_last10s_m with offset-free on xcell_full_wind
constexpr double kVisibleOffsetM = 0.3;           // ... and without it (0.57 m on main)

// Exact ZOH plant of the observer's model: v(k+1) = v(k) + h (g e3 - T/m n + d) for a constant d.
struct ModelRun {
  Vec3 velocity = Vec3::Zero();
  void Step(const HelicopterParameters& p, double thrust, const Vec3& direction, const Vec3& d) {
    velocity += kObserverPeriodS * (Vec3(0.0, 0.0, p.gravity_mps2) - thrust / p.mass_kg * direction + d);
  }
};

Vec3 SomeDirection(double t) {
  const Vec3 n(0.2 * std::sin(0.7 * t), 0.15 * std::cos(1.3 * t), 1.0);
  return n.normalized();
}

TEST(DisturbanceObserver, GainsPlaceBothErrorPolesAtExpMinusOmegaH) {
  const HelicopterParameters p;
  for (const double omega : {0.3, 1.0, 5.0, 50.0}) {
    const TranslationalDisturbanceObserver o(p, {omega, 3.0}, kObserverPeriodS);
    const double kv = o.velocity_gain(), kd = o.disturbance_gain_per_s(), h = kObserverPeriodS;
    // Error dynamics of (v - v_hat, d - d_hat) derived in the header.
    Eigen::Matrix2d a;
    a << 1.0 - kv, (1.0 - kv) * h, -kd, 1.0 - kd * h;
    const Eigen::Vector2cd eig = a.eigenvalues();
    const double pole = std::exp(-omega * h);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(eig[i].real(), pole, kEigenvalueTolerance) << omega;
      EXPECT_NEAR(eig[i].imag(), 0.0, kEigenvalueTolerance) << omega;
    }
  }
}

TEST(DisturbanceObserver, EstimateConvergesToAConstantDisturbanceUnderAVaryingCommand) {
  const HelicopterParameters p;
  const DisturbanceObserverSettings settings{1.0, 3.0};
  TranslationalDisturbanceObserver o(p, settings, kObserverPeriodS);
  const Vec3 d(0.49, -1.2, 0.3);  // [m/s^2]
  ModelRun plant;
  plant.velocity = Vec3(0.5, -0.2, 0.1);
  double thrust = 0.0;
  Vec3 direction = Vec3::UnitZ();
  bool valid = false;
  const int steps = static_cast<int>(12.0 / settings.bandwidth_radps / kObserverPeriodS);
  for (int k = 0; k < steps; ++k) {
    o.Update(plant.velocity, thrust, direction, valid);
    const double t = k * kObserverPeriodS;
    thrust = p.WeightN() * (1.0 + 0.2 * std::sin(2.0 * t));
    direction = SomeDirection(t);
    valid = true;
    plant.Step(p, thrust, direction, d);
  }
  EXPECT_LT((o.estimate_mps2() - d).norm(), kConvergedToleranceMps2) << o.estimate_mps2().transpose();
  EXPECT_FALSE(o.limited());
}

TEST(DisturbanceObserver, EstimateStaysWithinItsLimitAndDoesNotWindUp) {
  const HelicopterParameters p;
  const DisturbanceObserverSettings settings{1.0, 3.0};
  TranslationalDisturbanceObserver o(p, settings, kObserverPeriodS);
  ModelRun plant;
  const Vec3 huge(40.0, -60.0, 25.0);  // far beyond the limit [m/s^2]
  const int steps = static_cast<int>(12.0 / settings.bandwidth_radps / kObserverPeriodS);
  bool valid = false;
  for (int k = 0; k < steps; ++k) {
    o.Update(plant.velocity, p.WeightN(), Vec3::UnitZ(), valid);
    valid = true;
    EXPECT_LE(o.estimate_mps2().cwiseAbs().maxCoeff(), settings.limit_mps2);
    plant.Step(p, p.WeightN(), Vec3::UnitZ(), huge);
  }
  EXPECT_TRUE(o.limited());
  EXPECT_DOUBLE_EQ(o.estimate_mps2().x(), settings.limit_mps2);
  EXPECT_DOUBLE_EQ(o.estimate_mps2().y(), -settings.limit_mps2);
  // No wind-up: once the disturbance is back in range the estimate converges as fast as from a fresh start.
  const Vec3 small(0.3, 0.2, -0.1);
  for (int k = 0; k < steps; ++k) {
    o.Update(plant.velocity, p.WeightN(), Vec3::UnitZ(), true);
    plant.Step(p, p.WeightN(), Vec3::UnitZ(), small);
  }
  EXPECT_LT((o.estimate_mps2() - small).norm(), kConvergedToleranceMps2) << o.estimate_mps2().transpose();
}

TEST(DisturbanceObserver, NonFiniteInputChangesNothing) {
  const HelicopterParameters p;
  TranslationalDisturbanceObserver o(p, {}, kObserverPeriodS);
  o.Update(Vec3(1.0, 2.0, 3.0), 0.0, Vec3::UnitZ(), false);
  o.Update(Vec3(1.0, 2.0, 3.1), p.WeightN(), Vec3::UnitZ(), true);
  const Vec3 before = o.estimate_mps2();
  EXPECT_EQ(o.Update(Vec3(NAN, 0.0, 0.0), p.WeightN(), Vec3::UnitZ(), true), ControlStatus::kInvalidInput);
  EXPECT_EQ(o.Update(Vec3::Zero(), INFINITY, Vec3::UnitZ(), true), ControlStatus::kInvalidInput);
  EXPECT_EQ(o.estimate_mps2(), before);
  EXPECT_TRUE(ValidateDisturbanceObserverSettings({0.0, 3.0}, kObserverPeriodS).has_value());
  EXPECT_TRUE(ValidateDisturbanceObserverSettings({1.0, -1.0}, kObserverPeriodS).has_value());
  EXPECT_TRUE(ValidateDisturbanceObserverSettings({1000.0, 3.0}, kObserverPeriodS).has_value());  // above pi/h
}

io::Scenario PaperScenario(std::vector<std::string> overrides) {
  return io::LoadScenario(test::SourcePath("config/paper_helix.yaml"), {std::move(overrides), {}});
}

struct SideForceRun {
  double max_error_after_settle_m = 0.0;
  Vec3 final_estimate = Vec3::Zero();
};

SideForceRun HoverWithSideForce(bool offset_free) {
  const io::Scenario sc = PaperScenario({"wind.gust.enabled=false", "duration_s=30"});
  SimulationSettings s = sc.simulation;
  s.external_force_ned_n = Vec3(0.0, kSideForceN, 0.0);
  const Vec3 point(0.0, 0.0, -1.0);
  s.initial_state.position_ned_m = point;
  s.initial_state.euler_rad.setZero();
  MpcBacksteppingSettings settings = sc.controller.Get<MpcBacksteppingSettings>();
  settings.offset_free = offset_free;
  MpcBacksteppingController c(sc.vehicle, settings);
  const HoverTrajectory hold(point, 0.0);
  const SimulationResult r = Simulate(sc.vehicle, s, hold, c);
  EXPECT_FALSE(r.failed) << r.failure_reason;
  SideForceRun out;
  for (const SimulationSample& sample : r.samples)
    if (sample.time_s >= kSettleTimeS)
      out.max_error_after_settle_m =
          std::max(out.max_error_after_settle_m, (sample.state.position_ned_m - point).norm());
  out.final_estimate = c.disturbance_estimate_mps2();
  return out;
}

TEST(OffsetFree, RemovesAConstantSideForceOnThePaperPlant) {
  const io::Scenario sc = PaperScenario({});
  const SideForceRun with = HoverWithSideForce(true);
  const SideForceRun without = HoverWithSideForce(false);
  RecordProperty("max_error_after_20s_with_m", std::to_string(with.max_error_after_settle_m));
  RecordProperty("max_error_after_20s_without_m", std::to_string(without.max_error_after_settle_m));
  EXPECT_LT(with.max_error_after_settle_m, kSteadyErrorM);
  EXPECT_GT(without.max_error_after_settle_m, 10.0 * kSteadyErrorM);
  // The estimate is the force per unit mass (the paper plant has no other unmodelled force in hover).
  EXPECT_NEAR(with.final_estimate.y(), kSideForceN / sc.vehicle.mass_kg, kEstimateToleranceMps2);
  EXPECT_NEAR(with.final_estimate.x(), 0.0, kEstimateToleranceMps2);
  EXPECT_NEAR(with.final_estimate.z(), 0.0, kEstimateToleranceMps2);
  EXPECT_EQ(without.final_estimate, Vec3::Zero());  // off: the observer is not run
}

SimulationResult RunScenario(const io::Scenario& sc) {
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  return Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
}

TEST(OffsetFree, ChangesThePaperTrackingWithoutDisturbanceByLessThan5mmRms) {
  const io::Scenario off = PaperScenario({"wind.gust.enabled=false"});
  const io::Scenario on = PaperScenario({"wind.gust.enabled=false", "controller.offset_free=true"});
  const RunMetrics m_off = ComputeMetrics(off.vehicle, off.simulation, RunScenario(off));
  const RunMetrics m_on = ComputeMetrics(on.vehicle, on.simulation, RunScenario(on));
  ASSERT_FALSE(m_off.failed);
  ASSERT_FALSE(m_on.failed);
  RecordProperty("rms_off_m", std::to_string(m_off.rms_pos_error_m));
  RecordProperty("rms_on_m", std::to_string(m_on.rms_pos_error_m));
  EXPECT_LT(std::abs(m_on.rms_pos_error_m - m_off.rms_pos_error_m), kNoDisturbanceChangeM);
  // Once the start transient is over the observer may only help (it removes the helix's small steady error).
  EXPECT_LE(m_on.rms_pos_error_last10s_m, m_off.rms_pos_error_last10s_m);
  EXPECT_TRUE(m_on.inputs_within_limits);
}

TEST(OffsetFree, XcellFullWindMeetsTheAcceptanceAndShowsTheOffsetWithout) {
  const std::string path = test::SourcePath("config/xcell_full_wind.yaml");
  const io::Scenario with = io::LoadScenario(path);
  const io::Scenario without = io::LoadScenario(path, {{"controller.offset_free=false"}, {}});
  ASSERT_TRUE(with.controller.Get<MpcBacksteppingSettings>().offset_free);
  const RunMetrics m_with = ComputeMetrics(with.vehicle, with.simulation, RunScenario(with));
  const RunMetrics m_without = ComputeMetrics(without.vehicle, without.simulation, RunScenario(without));
  RecordProperty("rms_last10s_with_m", std::to_string(m_with.rms_pos_error_last10s_m));
  RecordProperty("rms_last10s_without_m", std::to_string(m_without.rms_pos_error_last10s_m));
  EXPECT_FALSE(m_with.failed);
  EXPECT_TRUE(m_with.inputs_within_limits);
  EXPECT_LT(m_with.rms_pos_error_last10s_m, kAcceptanceRmsM);
  EXPECT_GT(m_without.rms_pos_error_last10s_m, kVisibleOffsetM);
}

TEST(OffsetFree, ScenarioKeysAreReadStrictlyAndOffInThePaperConfiguration) {
  const io::Scenario paper = PaperScenario({});
  EXPECT_FALSE(paper.controller.Get<MpcBacksteppingSettings>().offset_free);
  const io::Scenario tuned = PaperScenario({"controller.offset_free=true",
                                            "controller.disturbance_observer.bandwidth_radps=2.5",
                                            "controller.disturbance_observer.limit_mps2=1.5"});
  EXPECT_TRUE(tuned.controller.Get<MpcBacksteppingSettings>().offset_free);
  EXPECT_DOUBLE_EQ(tuned.controller.Get<MpcBacksteppingSettings>().disturbance_observer.bandwidth_radps, 2.5);
  EXPECT_DOUBLE_EQ(tuned.controller.Get<MpcBacksteppingSettings>().disturbance_observer.limit_mps2, 1.5);
  EXPECT_THROW(PaperScenario({"controller.disturbance_observer.gain=1"}), io::ConfigError);
  EXPECT_THROW(PaperScenario({"controller.disturbance_observer.bandwidth_radps=-1"}), io::ConfigError);
}

}  // namespace
}  // namespace helitrack
