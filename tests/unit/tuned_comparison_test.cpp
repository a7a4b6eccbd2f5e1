// The tuned MPC + backstepping configuration against the baseline users fly today (the cascaded PID), on
// the paper's scenario and on the higher-fidelity X-Cell in wind: it must beat the baseline on each of the three
// figures of merit, inside the input limits.
#include <gtest/gtest.h>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

RunMetrics Fly(const std::string& scenario, const std::string& controller_file) {
  const io::Scenario sc =
      io::LoadScenario(test::SourcePath(scenario), {{}, test::SourcePath("config/controllers/" + controller_file)});
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult r = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  return ComputeMetrics(sc.vehicle, sc.simulation, r);
}

void ExpectTunedBeatsBaseline(const std::string& scenario, const std::string& tuned_file = "mpc_backstepping_tuned.yaml") {
  const RunMetrics tuned = Fly(scenario, tuned_file);
  const RunMetrics pid = Fly(scenario, "cascaded_pid.yaml");
  ASSERT_FALSE(tuned.failed);
  ASSERT_FALSE(pid.failed);
  EXPECT_TRUE(tuned.inputs_within_limits);
  EXPECT_TRUE(pid.inputs_within_limits);
  EXPECT_LT(tuned.rms_pos_error_last10s_m, pid.rms_pos_error_last10s_m);
  ASSERT_TRUE(tuned.max_pos_error_after_gust_m && pid.max_pos_error_after_gust_m);
  EXPECT_LT(*tuned.max_pos_error_after_gust_m, *pid.max_pos_error_after_gust_m);
  // Measured (docs/comparison.md): paper_helix tuned 0.65 mm / 0.308 m / 1.20 s against PID 0.67 mm / 0.346 m /
  // 1.37 s; xcell_full_wind tuned 1.7 mm / 0.485 m / 1.13 s against PID 4.4 mm / 0.495 m / 2.55 s.
  ASSERT_TRUE(tuned.recovery_time_s.has_value());
  ASSERT_TRUE(pid.recovery_time_s.has_value());
  EXPECT_LT(*tuned.recovery_time_s, *pid.recovery_time_s);
}

TEST(TunedComparison, TunedMpcBacksteppingBeatsTheCascadedPidOnThePaperHelix) {
  ExpectTunedBeatsBaseline("config/paper_helix.yaml");
}

TEST(TunedComparison, TunedMpcBacksteppingBeatsTheCascadedPidOnTheFullPlantInWind) {
  ExpectTunedBeatsBaseline("config/xcell_full_wind.yaml");
}

// The robust retuning (docs/robustness.md) keeps the nominal win on both scenarios. Measured: paper_helix 0.5 mm /
// 0.326 m / 1.20 s, xcell_full_wind 1.5 mm / 0.486 m / 2.02 s (the PID as above).
TEST(TunedComparison, RobustTuningBeatsTheCascadedPidOnBothScenarios) {
  ExpectTunedBeatsBaseline("config/paper_helix.yaml", "mpc_backstepping_robust.yaml");
  ExpectTunedBeatsBaseline("config/xcell_full_wind.yaml", "mpc_backstepping_robust.yaml");
}

}  // namespace
}  // namespace helitrack
