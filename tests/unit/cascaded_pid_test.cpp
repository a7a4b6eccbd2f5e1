// The cascaded PID baseline: hover, the paper's helix, and rejection of a constant side force by its
// velocity integrator; plus its saturation handling.
#include <gtest/gtest.h>

#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

CascadedPidSettings DefaultPid() {
  return io::LoadScenario(test::SourcePath("config/paper_helix.yaml"),
                          {{}, test::SourcePath("config/controllers/cascaded_pid.yaml")})
      .controller.Get<CascadedPidSettings>();
}

TEST(CascadedPid, HoldsHoverFromAnOffsetStart) {
  const HelicopterParameters p;
  SimulationSettings s;
  s.duration_s = 15.0;
  s.gust.enabled = false;
  s.initial_state.position_ned_m = Vec3(1.0, -1.0, -0.5);
  s.initial_state.euler_rad = Vec3(0.0, 0.0, 0.5);
  CascadedPid pid(p, DefaultPid());
  const HoverTrajectory hold(Vec3(0.0, 0.0, -1.0), 0.0);
  const SimulationResult r = Simulate(p, s, hold, pid);
  ASSERT_FALSE(r.failed);
  const SimulationSample& last = r.samples.back();
  // Measured: 7.1e-4 m at 15 s, still decaying (it halves about every 2.5 s from 1.8 cm at 5 s).
  EXPECT_LT((last.state.position_ned_m - Vec3(0.0, 0.0, -1.0)).norm(), 1e-3);
  EXPECT_LT(std::abs(WrapAngle(last.state.euler_rad.z())), 1e-3);
  EXPECT_TRUE(ComputeMetrics(p, s, r).inputs_within_limits);
}

RunMetrics FlyPid(const std::string& scenario) {
  const io::Scenario sc = io::LoadScenario(test::SourcePath(scenario),
                                           {{}, test::SourcePath("config/controllers/cascaded_pid.yaml")});
  CascadedPid pid(sc.vehicle, sc.controller.Get<CascadedPidSettings>());
  const auto helix = io::MakeTrajectory(sc.trajectory);
  const SimulationResult r = Simulate(sc.vehicle, sc.simulation, *helix, pid);
  return ComputeMetrics(sc.vehicle, sc.simulation, r);
}

TEST(CascadedPid, TracksThePaperHelixThroughTheGust) {
  // Stated figures (measured, docs/comparison.md): 0.7 mm RMS over the last 10 s, 0.346 m peak after the gust onset,
  // recovery to 0.1 m in 1.37 s, 0.1 % of the samples saturated.
  const RunMetrics m = FlyPid("config/paper_helix.yaml");
  ASSERT_FALSE(m.failed);
  EXPECT_LT(m.rms_pos_error_last10s_m, 0.002);
  ASSERT_TRUE(m.max_pos_error_after_gust_m.has_value());
  EXPECT_LT(*m.max_pos_error_after_gust_m, 0.40);
  ASSERT_TRUE(m.recovery_time_s.has_value());
  EXPECT_LT(*m.recovery_time_s, 2.0);
  EXPECT_TRUE(m.inputs_within_limits);
}

TEST(CascadedPid, TracksTheHelixOnTheFullPlantWithFlappingWithoutLivingOnItsLimits) {
  // The full plant: rotor flapping lag tau_e = 0.1 s with rate coupling, servos, drag, tail-rotor side force.
  // The old defaults (rate_p 30, attitude_p 8, no rate feed-forward) saturate 78 % of the time and track to
  // 5.4 cm; the retuned ones (rate loop below 1/tau_e, rate feed-forward = flapping damping) measure 4.4 mm RMS,
  // 0.495 m peak, 2.55 s recovery, 0.35 % saturated (docs/comparison.md: its compare and its PID sweep).
  const RunMetrics m = FlyPid("config/xcell_full_wind.yaml");
  ASSERT_FALSE(m.failed);
  EXPECT_LT(m.rms_pos_error_last10s_m, 0.01);
  ASSERT_TRUE(m.max_pos_error_after_gust_m.has_value());
  EXPECT_LT(*m.max_pos_error_after_gust_m, 0.55);
  ASSERT_TRUE(m.recovery_time_s.has_value());
  EXPECT_LT(*m.recovery_time_s, 3.5);
  EXPECT_LT(m.saturated_fraction, 0.05);
  EXPECT_TRUE(m.inputs_within_limits);
}

TEST(CascadedPid, IntegratorRejectsAConstantSideForce) {
  // 4 N toward east, about the tail-rotor thrust the paper model (10) neglects: the velocity integrator must
  // learn a_i = F/m = 0.49 m/s^2 and remove the steady error.
  const HelicopterParameters p;
  SimulationSettings s;
  s.duration_s = 30.0;
  s.gust.enabled = false;
  s.external_force_ned_n = Vec3(0.0, 4.0, 0.0);
  s.initial_state.position_ned_m = Vec3(0.0, 0.0, -1.0);
  CascadedPid pid(p, DefaultPid());
  const HoverTrajectory hold(Vec3(0.0, 0.0, -1.0), 0.0);
  const SimulationResult r = Simulate(p, s, hold, pid);
  ASSERT_FALSE(r.failed);
  const Vec3 final_error = r.samples.back().state.position_ned_m - Vec3(0.0, 0.0, -1.0);
  EXPECT_LT(final_error.norm(), 1e-3);
  // The integral term holds the force: acceleration of -F/m in y (NED acceleration per unit mass).
  EXPECT_NEAR(pid.velocity_integral().y(), -4.0 / p.mass_kg, 0.01);
  // Without the integrator the same force leaves a steady offset: F = m Kp_v Kp_p e.
  CascadedPidSettings no_i = DefaultPid();
  no_i.velocity_i.setZero();
  CascadedPid p_only(p, no_i);
  const SimulationResult r2 = Simulate(p, s, hold, p_only);
  const double offset = std::abs(r2.samples.back().state.position_ned_m.y());
  EXPECT_NEAR(offset, 4.0 / (p.mass_kg * no_i.velocity_p.y() * no_i.position_p.y()), 0.01);
}

TEST(CascadedPid, TiltNeverExceedsItsLimitAndVerticalHasPriority) {
  const HelicopterParameters p;
  CascadedPidSettings settings = DefaultPid();
  settings.tilt_max_rad = 0.3;
  CascadedPid pid(p, settings);
  Measurement m;  // at rest at the origin; a reference 100 m away asks for far more than the tilt limit
  ReferenceSample far;
  far.position_ned_m = Vec3(100.0, 50.0, 0.0);
  ControllerOutput out;
  pid.Step(m, far, &out);
  EXPECT_TRUE(out.saturated);
  const Mat3 r = RotationBodyToNed(out.euler_desired_rad);
  const double tilt = std::acos(std::clamp(r(2, 2), -1.0, 1.0));
  EXPECT_LE(tilt, 0.3 + 1e-12);
  // Vertical priority: the vertical thrust still holds the weight.
  EXPECT_GE(out.inputs.thrust_main_n * std::cos(tilt), p.WeightN() - 1e-9);
}

TEST(CascadedPid, NonFiniteMeasurementGivesTheSafeOutput) {
  const HelicopterParameters p;
  CascadedPid pid(p, DefaultPid());
  Measurement m;
  m.position_ned_m.x() = std::nan("");
  ControllerOutput out;
  EXPECT_EQ(pid.Step(m, ReferenceSample{}, &out), ControlStatus::kInvalidInput);
  EXPECT_DOUBLE_EQ(out.inputs.thrust_main_n, p.WeightN());
  EXPECT_TRUE(std::isfinite(out.inputs.thrust_tail_n));
  EXPECT_EQ(out.inputs.tilt_lon_rad, 0.0);
}

}  // namespace
}  // namespace helitrack
