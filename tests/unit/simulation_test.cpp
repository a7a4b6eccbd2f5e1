// The closed-loop simulator: multi-rate zero-order hold, the gust's timing and kinematic entry, divergence
// detection, and the metrics against hand-computed values.
#include <gtest/gtest.h>

#include <vector>

#include "helitrack/model/trim.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack {
namespace {

// Holds fixed rotor inputs and records when it was called.
class FixedInputController final : public TrackingController {
 public:
  FixedInputController(const RotorInputs& inputs, double period) : inputs_(inputs), period_(period) {}
  double SamplePeriod() const override { return period_; }
  void Reset() noexcept override { call_times.clear(); }
  ControlStatus Step(const Measurement& m, const ReferenceSample&, ControllerOutput* out) noexcept override {
    call_times.push_back(m.time_s);
    measured_velocity.push_back(m.velocity_ned_mps);
    out->inputs = inputs_;
    out->status = ControlStatus::kOk;
    return ControlStatus::kOk;
  }
  std::vector<double> call_times;
  std::vector<Vec3> measured_velocity;

 private:
  RotorInputs inputs_;
  double period_;
};

SimulationSettings HoverSettings(const HoverTrim& trim) {
  SimulationSettings s;
  s.duration_s = 10.0;
  s.initial_state.euler_rad = Vec3(trim.roll_rad, trim.pitch_rad, 0.0);
  s.gust.enabled = false;
  return s;
}

TEST(Simulation, TrimInputsHoldTheVehicleAtRest) {
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  FixedInputController controller(trim.inputs, 0.01);
  const HoverTrajectory hold(Vec3::Zero(), 0.0);
  const SimulationResult r = Simulate(p, HoverSettings(trim), hold, controller);
  ASSERT_FALSE(r.failed);
  EXPECT_LT(r.samples.back().state.position_ned_m.norm(), 1e-9);
  EXPECT_LT(r.samples.back().state.euler_rad.norm(), 1e-9);
}

TEST(Simulation, ControllerIsSampledAtItsPeriodWithAZeroOrderHold) {
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  FixedInputController controller(trim.inputs, 0.02);
  const HoverTrajectory hold(Vec3::Zero(), 0.0);
  const SimulationResult r = Simulate(p, HoverSettings(trim), hold, controller);
  ASSERT_EQ(controller.call_times.size(), 501u);  // 0, 0.02, ..., 10.0
  for (std::size_t k = 0; k < controller.call_times.size(); ++k)
    EXPECT_NEAR(controller.call_times[k], 0.02 * static_cast<double>(k), 1e-12);
  EXPECT_EQ(r.samples.size(), 501u);
}

TEST(Simulation, GustSwitchesOnAtOnsetAndMovesTheVehicleAtTheWindVelocity) {
  // With the trim held, forces do not depend on a kinematic wind: P(t) = (t - onset) V_wind after the onset.
  const HelicopterParameters p;
  const HoverTrim trim = SolveHoverTrim(p, ForceModel::kPaper);
  SimulationSettings s = HoverSettings(trim);
  s.gust = GustSettings{true, Vec3(1.0, 1.0, 0.5), 4.0};
  FixedInputController controller(trim.inputs, 0.01);
  const HoverTrajectory hold(Vec3::Zero(), 0.0);
  const SimulationResult r = Simulate(p, s, hold, controller);
  for (const SimulationSample& sample : r.samples) {
    const double exposed = std::max(0.0, sample.time_s - 4.0);
    EXPECT_LT((sample.state.position_ned_m - exposed * s.gust.velocity_ned_mps).norm(), 1e-9) << sample.time_s;
    const Vec3 expected_wind = sample.time_s >= 4.0 ? s.gust.velocity_ned_mps : Vec3::Zero();
    EXPECT_EQ(sample.wind_ned_mps, expected_wind);
  }
  // The controller measures the ground velocity Pdot = V + V_wind, as a GPS/INS does.
  EXPECT_LT((controller.measured_velocity.back() - s.gust.velocity_ned_mps).norm(), 1e-9);
  EXPECT_LT(controller.measured_velocity.front().norm(), 1e-12);
}

TEST(Simulation, FreeFallIsDetectedAsDivergence) {
  const HelicopterParameters p;
  SimulationSettings s;
  s.duration_s = 20.0;
  s.gust.enabled = false;
  FixedInputController controller(RotorInputs{}, 0.01);
  const HoverTrajectory hold(Vec3::Zero(), 0.0);
  const SimulationResult r = Simulate(p, s, hold, controller);
  EXPECT_TRUE(r.failed);
  EXPECT_NE(r.failure_reason.find("diverged"), std::string::npos);
  // 1/2 g t^2 = 50 m at t = sqrt(100 / 9.81) = 3.19 s: the run stops within one sample of that.
  EXPECT_NEAR(r.samples.back().time_s, std::sqrt(2.0 * 50.0 / p.gravity_mps2), 0.011);
  EXPECT_TRUE(ComputeMetrics(p, s, r).failed);
}

TEST(Simulation, RejectsRatesThatAreNotIntegerMultiples) {
  SimulationSettings s;
  EXPECT_FALSE(ValidateSimulationSettings(s, 0.01).has_value());
  const auto error = ValidateSimulationSettings(s, 0.0125 + 0.0003);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(*error, "plant_step_s must be a whole fraction of the controller period (0.0128 s), got 0.001");
  s.duration_s = -1.0;
  EXPECT_NE(ValidateSimulationSettings(s, 0.01)->find("duration_s must be positive"), std::string::npos);
}

TEST(Metrics, MatchHandComputedValues) {
  // Synthetic run: error 0.3 m before t = 20 s, 0.05 m after; gust at 10 s; 1 s samples from 0 to 30 s.
  const HelicopterParameters p;
  SimulationSettings s;
  s.gust = GustSettings{true, Vec3(1, 1, 0.5), 10.0};
  SimulationResult r;
  for (int k = 0; k <= 30; ++k) {
    SimulationSample sample;
    sample.time_s = k;
    sample.state.position_ned_m = Vec3(k < 20 ? 0.3 : 0.05, 0.0, 0.0);
    sample.output.inputs = RotorInputs{80.0 + k, -1.0 + 0.1 * k, 0.01 * (k % 3 == 0 ? -1 : 1), 0.02};
    sample.output.saturated = (k % 10 == 0);
    r.samples.push_back(sample);
    r.controller_step_us.push_back(k);
  }
  r.wall_s = 0.5;
  const RunMetrics m = ComputeMetrics(p, s, r);
  EXPECT_NEAR(m.rms_pos_error_m, std::sqrt((20 * 0.09 + 11 * 0.0025) / 31.0), 1e-12);
  EXPECT_NEAR(m.max_pos_error_m, 0.3, 1e-12);
  EXPECT_NEAR(m.rms_pos_error_last10s_m, 0.05, 1e-12);  // samples 20..30
  ASSERT_TRUE(m.max_pos_error_after_gust_m.has_value());
  EXPECT_NEAR(*m.max_pos_error_after_gust_m, 0.3, 1e-12);
  ASSERT_TRUE(m.recovery_time_s.has_value());
  EXPECT_NEAR(*m.recovery_time_s, 10.0, 1e-12);  // below 0.1 m from t = 20 s on
  EXPECT_NEAR(m.T_M_min_N, 80.0, 1e-12);
  EXPECT_NEAR(m.T_M_max_N, 110.0, 1e-12);
  EXPECT_NEAR(m.T_T_min_N, -1.0, 1e-12);
  EXPECT_NEAR(m.T_T_max_N, 2.0, 1e-12);
  EXPECT_NEAR(m.max_abs_a_rad, 0.01, 1e-15);
  EXPECT_NEAR(m.max_abs_b_rad, 0.02, 1e-15);
  EXPECT_NEAR(m.saturated_fraction, 4.0 / 31.0, 1e-12);
  EXPECT_NEAR(m.controller_step_us_p50, 15.0, 1e-12);
  EXPECT_NEAR(m.realtime_factor, 60.0, 1e-12);
  EXPECT_TRUE(m.inputs_within_limits);
  EXPECT_FALSE(m.failed);
}

TEST(Metrics, NoRecoveryWhenTheErrorStaysAboveTheThreshold) {
  const HelicopterParameters p;
  SimulationSettings s;
  s.gust = GustSettings{true, Vec3(1, 1, 0.5), 1.0};
  SimulationResult r;
  for (int k = 0; k <= 5; ++k) {
    SimulationSample sample;
    sample.time_s = k;
    sample.state.position_ned_m = Vec3(0.2, 0.0, 0.0);
    sample.output.inputs = RotorInputs{p.thrust_main_max_n + 1.0, 0.0, 0.0, 0.0};  // over the limit
    r.samples.push_back(sample);
  }
  const RunMetrics m = ComputeMetrics(p, s, r);
  EXPECT_FALSE(m.recovery_time_s.has_value());
  EXPECT_FALSE(m.inputs_within_limits);
}

}  // namespace
}  // namespace helitrack
