// The sensors:/estimator: sections and the closed loop on estimated state: bad input named by its key (exit 2 from
// the CLI), and the RTK flights of the paper's helix and the full-plant wind scenario, whose estimate beats the raw
// GNSS on every axis.
#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

using test::kRtkScenario;

std::string LoadError(const std::string& assignment, const std::string& scenario = kRtkScenario) {
  try {
    io::LoadScenario(scenario, {{assignment}, ""});
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SensingScenario, BadInputNamesTheKey) {
  EXPECT_NE(LoadError("sensors.profile=fancy").find("sensors.profile"), std::string::npos);
  EXPECT_NE(LoadError("sensors.imu.gyro_noise_density_radps_rthz=-1").find("sensors.imu.gyro_noise_density_radps_rthz"),
            std::string::npos);
  EXPECT_NE(LoadError("sensors.gnss.rate_hz=30").find("sensors.gnss.rate_hz"), std::string::npos);
  EXPECT_NE(LoadError("sensors.imu.rate_hz=300").find("sensors.imu.rate_hz"), std::string::npos);
  EXPECT_NE(LoadError("estimator.fusion_horizon_s=0.01").find("estimator.fusion_horizon_s"), std::string::npos);
  EXPECT_NE(LoadError("initial_state.velocity_ned_mps=[1, 0, 0]").find("initial_state.velocity_ned_mps"),
            std::string::npos);
  EXPECT_EQ(LoadError("sensors.profile=standard"), "");
  // The estimator is a kind of its table: an unknown type names every row, a filter on noise-free sensors is refused
  // naming the profiles with noise figures, and the filter's keys are no setting of the perfect estimator.
  EXPECT_EQ(LoadError("estimator.type=kalman"), "estimator.type must be one of perfect|ekf, got 'kalman'");
  const std::string on_perfect = LoadError("sensors.profile=perfect");
  EXPECT_EQ(on_perfect.rfind("estimator.type must be perfect with sensors.profile perfect", 0), 0u) << on_perfect;
  EXPECT_NE(on_perfect.find("rtk|standard"), std::string::npos) << on_perfect;
  EXPECT_EQ(LoadError("estimator.fusion_horizon_s=0.2", test::kPaperScenario),
            "unknown setting 'estimator.fusion_horizon_s'");
  // Exit code 2 from the CLI, the key on stderr, nothing written.
  const std::string out = ::testing::TempDir() + "/sensing_bad_rate";
  const test::CommandResult r = test::RunCommand(std::string(HELITRACK_CLI) + " run " + kRtkScenario + " --out " + out +
                                                 " --set sensors.gnss.rate_hz=30");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("sensors.gnss.rate_hz"), std::string::npos) << r.output;
}

// The whole 40 s flights of the RTK scenarios, gust included, with both controllers on the same sensor seed
// (docs/sensing.md, "Closed loop on estimated state"): the filter adds what the IMU knows (estimate below 1 cm and
// below the raw GNSS error on every axis), the vehicle tracks the truth to 2 cm over the last 10 s, every input
// inside its limits. The gust is a kinematic velocity step the accelerometer clips: the filter widens its covariance
// by what the clipped sample lost, so the next GNSS solutions are fused and no reset is needed.
struct RtkFlight {
  std::string scenario, controller;
};
void PrintTo(const RtkFlight& f, std::ostream* os) { *os << f.scenario << " with " << f.controller; }

class RtkClosedLoop : public ::testing::TestWithParam<RtkFlight> {};

TEST_P(RtkClosedLoop, EstimateBeatsRawGnssOnEveryAxisAndTracksTheTruth) {
  const io::Scenario sc = io::LoadScenario(test::SourcePath("config/" + GetParam().scenario),
                                           {{}, test::SourcePath("config/controllers/" + GetParam().controller)});
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult result = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  ASSERT_FALSE(result.failed) << result.failure_reason;
  const RunMetrics m = ComputeMetrics(sc.vehicle, sc.simulation, result);
  ASSERT_TRUE(m.estimation.has_value());
  const EstimationMetrics& e = *m.estimation;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(e.position_rms_m[i], e.raw_gnss_position_rms_m[i]) << i;
    EXPECT_LT(e.position_rms_m[i], 0.01) << i;
  }
  EXPECT_GE(e.counters.imu_clipped, 1);  // the gust step
  EXPECT_EQ(e.counters.resets, 0);
  EXPECT_LE(e.counters.gnss_position_rejected + e.counters.gnss_velocity_rejected, 2);
  EXPECT_GT(e.counters.gnss_position_fused, 390);
  EXPECT_TRUE(m.inputs_within_limits);
  EXPECT_LT(m.rms_pos_error_last10s_m, 0.02);
  EXPECT_EQ(result.samples.back().estimate.status, EstimatorStatus::kOk);
}

INSTANTIATE_TEST_SUITE_P(SensingScenario, RtkClosedLoop,
                         ::testing::Values(RtkFlight{"paper_helix_rtk.yaml", "mpc_backstepping_tuned.yaml"},
                                           RtkFlight{"paper_helix_rtk.yaml", "cascaded_pid.yaml"},
                                           RtkFlight{"xcell_full_wind_rtk.yaml", "mpc_backstepping_tuned.yaml"},
                                           RtkFlight{"xcell_full_wind_rtk.yaml", "cascaded_pid.yaml"}),
                         [](const ::testing::TestParamInfo<RtkFlight>& info) {
                           return info.param.scenario.substr(0, info.param.scenario.find('.')) + "_" +
                                  info.param.controller.substr(0, info.param.controller.find('.'));
                         });

}  // namespace
}  // namespace helitrack
