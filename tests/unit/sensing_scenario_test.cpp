// The sensors:/estimator: sections and the closed loop on estimated state: bad input named by its key (exit 2 from
// the CLI), and the RTK flights of the paper's helix and the full-plant wind scenario, whose estimate beats the raw
// GNSS on every axis.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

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
  EXPECT_EQ(LoadError("estimator.type=kalman"),
            "estimator.type must be one of perfect|ekf, got 'kalman' (from --set estimator.type)");
  const std::string on_perfect = LoadError("sensors.profile=perfect");
  EXPECT_EQ(on_perfect.rfind("estimator.type must be perfect with sensors.profile perfect", 0), 0u) << on_perfect;
  EXPECT_NE(on_perfect.find("rtk|standard"), std::string::npos) << on_perfect;
  EXPECT_EQ(LoadError("estimator.fusion_horizon_s=0.2", test::kPaperScenario),
            "unknown setting 'estimator.fusion_horizon_s' (from --set estimator.fusion_horizon_s)");
  // What the filter assumes: a negative or non-finite noise figure, a correlation time that is not positive, a
  // pre-flight limit that is not positive, an unknown fix type; each named with its place.
  EXPECT_EQ(LoadError("estimator.gyro_noise_density_radps_rthz=-1"),
            "estimator.gyro_noise_density_radps_rthz must be non-negative, got -1 (from --set "
            "estimator.gyro_noise_density_radps_rthz)");
  EXPECT_EQ(LoadError("estimator.gnss_position_sigma_m=[0.01, -0.01, 0.02]"),
            "estimator.gnss_position_sigma_m must be non-negative, got -0.01 (from --set estimator.gnss_position_sigma_m)");
  EXPECT_EQ(LoadError("estimator.magnetometer_sigma_t=.nan"),
            "estimator.magnetometer_sigma_t must be a finite number, got '.nan' (from --set estimator.magnetometer_sigma_t)");
  EXPECT_EQ(LoadError("estimator.gnss_alignment_max_horizontal_accuracy_m=0"),
            "estimator.gnss_alignment_max_horizontal_accuracy_m must be positive, got 0 (from --set "
            "estimator.gnss_alignment_max_horizontal_accuracy_m)");
  EXPECT_EQ(LoadError("estimator.gnss_alignment_min_fix=dgps"),
            "estimator.gnss_alignment_min_fix must be one of 3d|rtk_float|rtk_fixed, got 'dgps' (from --set "
            "estimator.gnss_alignment_min_fix)");
  EXPECT_EQ(LoadError("sensors.gnss.correlation_time_s=0"),
            "sensors.gnss.correlation_time_s must be positive (leave it out for white noise), got 0 (from --set "
            "sensors.gnss.correlation_time_s)");
  EXPECT_NE(LoadError("sensors.gnss.correlation_time_s=-2").find("sensors.gnss.correlation_time_s must be positive"),
            std::string::npos);
  EXPECT_NE(LoadError("sensors.gnss.fix_loss_position_sigma_m=[1, 1, -1]")
                .find("sensors.gnss.fix_loss_position_sigma_m must be non-negative"),
            std::string::npos);
  EXPECT_EQ(LoadError("sensors.gnss.correlation_time_s=1.5"), "");
  // The dead-reckoning limit: positive, finite, and no shorter than the GNSS period (0.1 s at the rtk's 10 Hz).
  EXPECT_EQ(LoadError("estimator.dead_reckoning_limit_s=0"),
            "estimator.dead_reckoning_limit_s must be positive, got 0 (from --set estimator.dead_reckoning_limit_s)");
  EXPECT_NE(LoadError("estimator.dead_reckoning_limit_s=-3").find("estimator.dead_reckoning_limit_s must be positive"),
            std::string::npos);
  EXPECT_NE(LoadError("estimator.dead_reckoning_limit_s=.inf").find("estimator.dead_reckoning_limit_s must be a finite"),
            std::string::npos);
  EXPECT_EQ(LoadError("estimator.dead_reckoning_limit_s=0.05"),
            "estimator.dead_reckoning_limit_s must be at least the GNSS period 1 / sensors.gnss.rate_hz (0.1 s), got "
            "0.05 (estimator.dead_reckoning_limit_s: from --set estimator.dead_reckoning_limit_s)");
  EXPECT_EQ(LoadError("estimator.dead_reckoning_limit_s=0.1"), "");
  // Exit code 2 from the CLI, the key on stderr, nothing written.
  const std::string out = ::testing::TempDir() + "/sensing_bad_rate";
  const test::CommandResult r = test::RunCommand(std::string(HELITRACK_CLI) + " run " + kRtkScenario + " --out " + out +
                                                 " --set sensors.gnss.rate_hz=30");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("sensors.gnss.rate_hz"), std::string::npos) << r.output;
  const test::CommandResult assumed = test::RunCommand(std::string(HELITRACK_CLI) + " run " + kRtkScenario +
                                                       " --out " + out + " --set estimator.baro_sigma_m=-0.1");
  EXPECT_EQ(assumed.exit_code, 2) << assumed.output;
  EXPECT_NE(assumed.output.find("estimator.baro_sigma_m must be non-negative"), std::string::npos) << assumed.output;
  const test::CommandResult correlation = test::RunCommand(std::string(HELITRACK_CLI) + " run " + kRtkScenario +
                                                           " --out " + out + " --set sensors.gnss.correlation_time_s=0");
  EXPECT_EQ(correlation.exit_code, 2) << correlation.output;
  EXPECT_NE(correlation.output.find("sensors.gnss.correlation_time_s"), std::string::npos) << correlation.output;
  const test::CommandResult limit = test::RunCommand(std::string(HELITRACK_CLI) + " run " + kRtkScenario + " --out " +
                                                     out + " --set estimator.dead_reckoning_limit_s=0.05");
  EXPECT_EQ(limit.exit_code, 2) << limit.output;
  EXPECT_NE(limit.output.find("estimator.dead_reckoning_limit_s"), std::string::npos) << limit.output;
}

// Every noise figure the filter assumes (estimator.*), negative or not a finite number, is refused naming its key and
// where it came from; so is a GNSS time stamp error the filter could not be run on (sim/sensors.hpp).
TEST(SensingScenario, EveryAssumedNoiseFigureNegativeOrNotFiniteNamesItsKey) {
  const char* scalars[] = {"gyro_noise_density_radps_rthz", "accel_noise_density_mps2_rthz",
                           "gyro_bias_random_walk_radps_rts", "accel_bias_random_walk_mps2_rts",
                           "accel_bias_initial_sigma_mps2", "magnetometer_sigma_t", "hard_iron_sigma_t",
                           "yaw_sigma_rad", "baro_sigma_m", "baro_drift_random_walk_mrts"};
  for (const std::string key : scalars) {
    const std::string name = "estimator." + key;
    const std::string place = " (from --set " + name + ")";
    EXPECT_EQ(LoadError(name + "=-1"), name + " must be non-negative, got -1" + place);
    for (const std::string bad : {".nan", ".inf", "-.inf"})
      EXPECT_EQ(LoadError(name + "=" + bad), name + " must be a finite number, got '" + bad + "'" + place);
    EXPECT_EQ(LoadError(name + "=0"), "") << name;  // an ideal sensor is a figure the filter can take
  }
  for (const std::string key : {"gnss_position_sigma_m", "gnss_velocity_sigma_mps"}) {
    const std::string name = "estimator." + key;
    EXPECT_EQ(LoadError(name + "=[0.01, -1, 0.02]"), name + " must be non-negative, got -1 (from --set " + name + ")");
    EXPECT_EQ(LoadError(name + "=[0.01, .nan, 0.02]").rfind(name, 0), 0u) << LoadError(name + "=[0.01, .nan, 0.02]");
  }
  // The stamp: no later than the arrival (0.11 s after validity with the rtk receiver), no more than 1 s early.
  EXPECT_EQ(LoadError("sensors.gnss.time_stamp_error_s=0.2"),
            "sensors.gnss.time_stamp_error_s must be at most sensors.gnss.latency_s (0.11 s), got 0.2 "
            "(sensors.gnss.time_stamp_error_s: from --set sensors.gnss.time_stamp_error_s)");
  EXPECT_NE(LoadError("sensors.gnss.time_stamp_error_s=-2").find("sensors.gnss.time_stamp_error_s must be at least -1"),
            std::string::npos);
  EXPECT_NE(LoadError("sensors.gnss.time_stamp_error_s=.nan").find("sensors.gnss.time_stamp_error_s must be a finite"),
            std::string::npos);
  EXPECT_EQ(LoadError("sensors.gnss.time_stamp_error_s=0.05"), "");
  EXPECT_EQ(LoadError("sensors.gnss.time_stamp_error_s=-0.05"), "");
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

// The world and the filter apart in closed loop: paper_helix_rtk with the tuned MPC, the receiver's noise three
// times the datasheet (sensors.gnss.*), the filter assuming the datasheet, seeds 1-3. Weighted by what the receiver
// reports it rejects fewer than 2 % of the solutions and never resets; told nothing (gnss_use_reported_accuracy
// false) it rejects many and resets, as a filter that assumes its datasheet did before the receiver reported.
struct MismatchOutcome {
  double rejected_fraction = 0.0;
  long resets = 0;
  double tracking_rms_last10s_m = 0.0;
};

MismatchOutcome FlyNoiseTimesThree(int seed, bool use_reported_accuracy) {
  const io::Scenario sc = io::LoadScenario(
      test::kRtkScenario,
      {{"sensors.seed=" + std::to_string(seed), "sensors.gnss.position_sigma_m=[0.02548, 0.02548, 0.04448]",
        "sensors.gnss.velocity_sigma_mps=[0.1274, 0.1274, 0.1274]",
        std::string("estimator.gnss_use_reported_accuracy=") + (use_reported_accuracy ? "true" : "false")},
       test::kTunedController});
  const auto trajectory = io::MakeTrajectory(sc.trajectory);
  const auto controller = io::MakeController(sc.vehicle, sc.controller);
  const SimulationResult result = Simulate(sc.vehicle, sc.simulation, *trajectory, *controller);
  const RunMetrics m = ComputeMetrics(sc.vehicle, sc.simulation, result);
  const EstimatorCounters& c = m.estimation->counters;
  MismatchOutcome out;
  out.rejected_fraction = static_cast<double>(c.gnss_position_rejected + c.gnss_velocity_rejected) /
                          static_cast<double>(c.gnss_position_fused + c.gnss_position_rejected +
                                              c.gnss_velocity_fused + c.gnss_velocity_rejected);
  out.resets = c.resets;
  out.tracking_rms_last10s_m = m.rms_pos_error_last10s_m;
  return out;
}

TEST(SensingScenario, GnssNoiseThreeTimesTheDatasheetIsWeightedByWhatTheReceiverReports) {
  for (int seed = 1; seed <= 3; ++seed) {
    const MismatchOutcome weighted = FlyNoiseTimesThree(seed, true);
    const MismatchOutcome assumed = FlyNoiseTimesThree(seed, false);
    EXPECT_LT(weighted.rejected_fraction, 0.02) << "seed " << seed;
    EXPECT_EQ(weighted.resets, 0) << "seed " << seed;
    EXPECT_LT(weighted.tracking_rms_last10s_m, 0.03) << "seed " << seed;  // the mismatch target for RTK
    EXPECT_GT(assumed.rejected_fraction, 0.1) << "seed " << seed;
    EXPECT_GT(assumed.resets, 0) << "seed " << seed;
    const std::string s = std::to_string(seed);
    RecordProperty("weighted_rejected_fraction_seed" + s, std::to_string(weighted.rejected_fraction));
    RecordProperty("weighted_tracking_rms_last10s_mm_seed" + s, std::to_string(1e3 * weighted.tracking_rms_last10s_m));
    RecordProperty("assumed_rejected_fraction_seed" + s, std::to_string(assumed.rejected_fraction));
    RecordProperty("assumed_resets_seed" + s, std::to_string(assumed.resets));
    RecordProperty("assumed_tracking_rms_last10s_mm_seed" + s, std::to_string(1e3 * assumed.tracking_rms_last10s_m));
  }
}

// `helitrack compare` and `robustness` with sensors on fly every controller, and every sample, on the same sensor
// noise (common random numbers through sensors.seed). A flight's raw GNSS error is the receiver's noise alone (the
// solution minus the truth at its time of validity, on the same grid), so it is the same to rounding in every flight
// of a study, and another seed changes it (the check can fail).
Vec3 RawGnssRms(const nlohmann::json& flight) {  // a summary.json or a flights.jsonl record
  const auto v = flight.at("metrics").at("estimation").at("raw_gnss_position_rms_ned_m").get<std::vector<double>>();
  return Vec3(v.at(0), v.at(1), v.at(2));
}
Vec3 RawGnssRms(const std::filesystem::path& summary) { return RawGnssRms(nlohmann::json::parse(std::ifstream(summary))); }

TEST(SensingScenario, CompareAndRobustnessFlyEveryControllerOnTheSameSensorNoise) {
  const test::ScratchDir dir("sensing_crn");
  const std::string controllers = " --controllers " + test::kTunedController + " " + test::kPidController;
  const auto compare = [&](const std::string& name, const std::string& extra) {
    const std::filesystem::path out = dir.path() / name;
    const test::CommandResult r = test::RunCommand(test::kCli + " compare " + kRtkScenario + controllers + " --out " +
                                                   out.string() + " --set duration_s=3" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return std::vector<Vec3>{RawGnssRms(out / "mpc_backstepping_tuned" / "summary.json"),
                             RawGnssRms(out / "cascaded_pid" / "summary.json")};
  };
  const std::vector<Vec3> seed1 = compare("seed1", "");
  const double tol = 1e-12 * seed1[0].norm();
  EXPECT_LT((seed1[0] - seed1[1]).norm(), tol);
  const std::vector<Vec3> seed2 = compare("seed2", " --set sensors.seed=2");
  EXPECT_LT((seed2[0] - seed2[1]).norm(), tol);
  EXPECT_GT((seed2[0] - seed1[0]).norm(), 1e-4);

  const std::filesystem::path out = dir.path() / "robustness";
  const test::CommandResult r =
      test::RunCommand(test::kCli + " robustness " + kRtkScenario + controllers +
                       " --samples 2 --scale vehicle.mass_kg=0.9:1.1 --set duration_s=3 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream flights(out / "flights.jsonl");
  int count = 0;
  for (std::string line; std::getline(flights, line); ++count) {
    EXPECT_LT((RawGnssRms(nlohmann::json::parse(line)) - seed1[0]).norm(), tol) << line.substr(0, 40);
  }
  EXPECT_EQ(count, 4);  // 2 samples x 2 controllers
}

// The world and the filter apart: a `sensors.*` override changes the sensors flown, not what the filter assumes
// (their datasheet, the profile's figures); an `estimator.*` key changes the assumption; how the sensors are
// installed and clocked (the IMU rate) the filter is told.
TEST(SensingScenario, ASensorsOverrideChangesTheWorldAndAnEstimatorOverrideTheAssumption) {
  const auto filter_of = [](const std::vector<std::string>& overrides) {
    const io::Scenario sc = io::LoadScenario(test::kRtkScenario, {overrides, ""});
    return std::make_pair(sc.simulation.sensing.sensors, std::get<ErrorStateEkfSettings>(sc.estimator.settings));
  };
  const auto [datasheet_world, datasheet_filter] = filter_of({});
  const auto [noisy_world, noisy_filter] = filter_of({"sensors.gnss.position_sigma_m=[0.05,0.05,0.09]",
                                                      "sensors.imu.gyro_noise_density_radps_rthz=0.001"});
  EXPECT_EQ(noisy_world.gnss.position_sigma_m, Vec3(0.05, 0.05, 0.09));
  EXPECT_EQ(noisy_filter.gnss_position_sigma_m, datasheet_filter.gnss_position_sigma_m);
  EXPECT_EQ(noisy_filter.gnss_position_sigma_m, datasheet_world.gnss.position_sigma_m);
  EXPECT_EQ(noisy_filter.gyro_noise_density_radps_rthz, datasheet_filter.gyro_noise_density_radps_rthz);
  const auto [told_world, told_filter] = filter_of({"estimator.gnss_position_sigma_m=[0.05,0.05,0.09]"});
  EXPECT_EQ(told_filter.gnss_position_sigma_m, Vec3(0.05, 0.05, 0.09));
  EXPECT_EQ(told_world.gnss.position_sigma_m, datasheet_world.gnss.position_sigma_m);
  const auto [fast_world, fast_filter] = filter_of({"sensors.imu.rate_hz=500"});
  EXPECT_DOUBLE_EQ(fast_filter.imu_period_s, 1.0 / 500.0);
  (void)fast_world;
  // The receiver's error model and the Earth field are the world's; the field the filter refers its heading to, and
  // whether it weights by the receiver's report, are its own.
  const auto [receiver_world, receiver_filter] =
      filter_of({"sensors.gnss.correlation_time_s=1", "sensors.gnss.fix_type=rtk_float",
                 "sensors.heading.field_ned_t=[2.0e-5, 1.0e-6, 4.0e-5]"});
  EXPECT_EQ(receiver_world.gnss.correlation_time_s, 1.0);
  EXPECT_EQ(receiver_world.gnss.fix_type, GnssFixType::kRtkFloat);
  EXPECT_EQ(datasheet_world.gnss.correlation_time_s, 0.0);  // the profile's receiver is white
  EXPECT_EQ(datasheet_world.gnss.fix_type, GnssFixType::kRtkFixed);
  EXPECT_EQ(receiver_world.heading.field_ned_t, Vec3(2.0e-5, 1.0e-6, 4.0e-5));
  EXPECT_EQ(receiver_filter.magnetic_field_ned_t, datasheet_filter.magnetic_field_ned_t);
  EXPECT_TRUE(receiver_filter.gnss_use_reported_accuracy);
  const auto [field_world, field_filter] =
      filter_of({"estimator.magnetic_field_ned_t=[2.0e-5, 1.0e-6, 4.0e-5]", "estimator.gnss_use_reported_accuracy=false",
                 "estimator.gnss_alignment_min_fix=rtk_fixed"});
  EXPECT_EQ(field_filter.magnetic_field_ned_t, Vec3(2.0e-5, 1.0e-6, 4.0e-5));
  EXPECT_EQ(field_world.heading.field_ned_t, datasheet_world.heading.field_ned_t);
  EXPECT_FALSE(field_filter.gnss_use_reported_accuracy);
  EXPECT_EQ(field_filter.gnss_alignment_min_fix, GnssFixType::kRtkFixed);
}

}  // namespace
}  // namespace helitrack
