// Scenario files, `--set` overrides, and `helitrack run`: good input resolves to the paper's Section V, bad input
// gives exit 2 with one line naming the problem and leaves existing results untouched.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <nlohmann/json.hpp>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;
using test::kFullWindScenario;

TEST(Scenario, PaperScenarioResolvesToSectionV) {
  const io::Scenario s = io::LoadScenario(kPaperScenario);
  EXPECT_EQ(s.simulation.initial_state.position_ned_m, Vec3(1.5, 0.0, -1.0));
  EXPECT_EQ(s.simulation.initial_state.euler_rad, Vec3(0.0, 0.0, 0.5));
  EXPECT_EQ(s.simulation.initial_state.velocity_ned_mps, Vec3::Zero());
  EXPECT_EQ(s.simulation.plant.force_model, ForceModel::kPaper);
  EXPECT_DOUBLE_EQ(s.simulation.duration_s, 40.0);
  EXPECT_EQ(s.simulation.gust.velocity_ned_mps, Vec3(1.0, 1.0, 0.5));
  EXPECT_DOUBLE_EQ(s.simulation.gust.onset_s, 15.0);
  // The helix P_d = (2 cos(t/3), 2 sin(t/3), -1 - t) at t = 3 s.
  const auto trajectory = io::MakeTrajectory(s.trajectory);
  const ReferenceSample ref = trajectory->Sample(3.0);
  EXPECT_LT((ref.position_ned_m - Vec3(2.0 * std::cos(1.0), 2.0 * std::sin(1.0), -4.0)).norm(), 1e-12);
  const OuterLoopMpcSettings& o = s.controller.Get<MpcBacksteppingSettings>().outer;
  EXPECT_EQ(o.height.cost_horizon, 5);
  EXPECT_EQ(o.height.control_horizon, 3);
  EXPECT_EQ(o.height.state_weight, Eigen::Vector2d(20.0, 15.0));
  EXPECT_DOUBLE_EQ(o.height.input_weight, 0.05);
  EXPECT_EQ(o.horizontal.cost_horizon, 10);
  EXPECT_EQ(o.horizontal.control_horizon, 6);
  EXPECT_EQ(o.horizontal.state_weight, Eigen::Vector4d(5.0, 15.0, 5.0, 15.0));
  EXPECT_DOUBLE_EQ(o.horizontal.input_weight, 85.0);
  EXPECT_DOUBLE_EQ(s.vehicle.mass_kg, 8.2);
  // The resolved scenario names every setting used, defaults included.
  EXPECT_TRUE(s.resolved["vehicle"].contains("hub_stiffness_nm_per_rad"));
  EXPECT_TRUE(s.resolved["controller"]["outer"].contains("tilt_max_rad"));
  EXPECT_TRUE(s.resolved.contains("divergence_position_error_m"));
}

TEST(Scenario, SetOverridesAnyScalarByDottedPath) {
  const io::Scenario s = io::LoadScenario(
      kPaperScenario, {{"plant.fidelity=full", "duration_s=60", "vehicle.mass_kg=9", "controller.outer.height.input_weight=0.1"}, ""});
  EXPECT_EQ(s.simulation.plant.force_model, ForceModel::kFull);
  EXPECT_DOUBLE_EQ(s.simulation.duration_s, 60.0);
  EXPECT_DOUBLE_EQ(s.vehicle.mass_kg, 9.0);
  EXPECT_DOUBLE_EQ(s.controller.Get<MpcBacksteppingSettings>().outer.height.input_weight, 0.1);
  EXPECT_EQ(s.resolved["plant"]["fidelity"], "full");
}

// Every scenario and controller file shipped in config/ loads (controllers with the paper's scenario), so a broken
// file is caught here rather than by a user.
TEST(Scenario, EveryShippedScenarioAndControllerFileLoads) {
  int scenarios = 0, controllers = 0;
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config"))) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(io::LoadScenario(entry.path().string())) << entry.path();
    ++scenarios;
  }
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config/controllers"))) {
    EXPECT_NO_THROW(io::LoadScenario(kPaperScenario, {{}, entry.path().string()})) << entry.path();
    ++controllers;
  }
  EXPECT_GE(scenarios, 3);
  EXPECT_GE(controllers, 4);
}

// mpc_backstepping_constrained.yaml is the paper's controller plus constraints, nothing else: the resolved settings
// differ from mpc_backstepping_paper.yaml only in the constraint and terminal-weight keys of the outer loop.
TEST(Scenario, ConstrainedControllerIsThePapersWithTheConstraintsOnly) {
  const nlohmann::json paper = io::LoadScenario(kPaperScenario).resolved["controller"];
  const nlohmann::json constrained =
      io::LoadScenario(kPaperScenario, {{}, test::SourcePath("config/controllers/mpc_backstepping_constrained.yaml")})
          .resolved["controller"];
  std::set<std::string> differing;
  for (const auto& op : nlohmann::json::diff(paper, constrained)) differing.insert(op["path"].get<std::string>());
  EXPECT_EQ(differing, (std::set<std::string>{"/file", "/outer/constrained", "/outer/terminal_weight"}));
  EXPECT_EQ(constrained["outer"]["tilt_constraint"], "disk");
}

// The controller rule: a controller chosen on the command line replaces the scenario's whole controller section
// (the scenario's settings beside its own file go with it, and a note says so); --set controller.KEY then applies to
// the controller flown. `run --set controller.file=` and `compare --controllers` resolve the same settings.

TEST(ControllerRule, ScenarioOverridesApplyToTheScenariosOwnController) {
  const io::Scenario s = io::LoadScenario(kFullWindScenario);
  EXPECT_TRUE(s.controller.Get<MpcBacksteppingSettings>().offset_free);  // the scenario's `offset_free: true`
  EXPECT_TRUE(s.notes.empty());
}

TEST(ControllerRule, ACommandLineControllerReplacesTheSectionInRunAndCompareAlike) {
  for (const char* file : {"cascaded_pid.yaml", "mpc_backstepping_paper.yaml"}) {
    const io::Scenario by_set =
        io::LoadScenario(kFullWindScenario, {{std::string("controller.file=controllers/") + file}, ""});
    const io::Scenario by_option =
        io::LoadScenario(kFullWindScenario, {{}, test::SourcePath(std::string("config/controllers/") + file)});
    const io::Scenario alone = io::LoadScenario(
        kPaperScenario, {{}, test::SourcePath(std::string("config/controllers/") + file)});  // no overrides there
    EXPECT_EQ(by_set.resolved["controller"], by_option.resolved["controller"]) << file;
    nlohmann::json expected = alone.resolved["controller"];
    EXPECT_EQ(by_set.resolved["controller"], expected) << file << ": the scenario's offset_free must not apply";
    ASSERT_EQ(by_set.notes.size(), 1u) << file;
    EXPECT_EQ(by_set.notes, by_option.notes) << file;
    EXPECT_NE(by_set.notes[0].find("(offset_free)"), std::string::npos) << by_set.notes[0];
    EXPECT_NE(by_set.notes[0].find("mpc_backstepping_paper.yaml"), std::string::npos) << by_set.notes[0];
  }
  EXPECT_FALSE(io::LoadScenario(kFullWindScenario, {{"controller.file=controllers/mpc_backstepping_paper.yaml"}, ""})
                   .controller.Get<MpcBacksteppingSettings>()
                   .offset_free);
}

TEST(ControllerRule, CommandLineControllerKeysApplyToTheControllerFlownInAnyOrder) {
  for (const auto& overrides : {std::vector<std::string>{"controller.offset_free=true",
                                                         "controller.file=controllers/mpc_backstepping_paper.yaml"},
                                std::vector<std::string>{"controller.file=controllers/mpc_backstepping_paper.yaml",
                                                         "controller.offset_free=true"}}) {
    EXPECT_TRUE(io::LoadScenario(kFullWindScenario, {overrides, ""}).controller.Get<MpcBacksteppingSettings>().offset_free);
  }
  // A key the kind flown does not have is still an error when the user wrote it.
  try {
    io::LoadScenario(kFullWindScenario,
                     {{"controller.file=controllers/cascaded_pid.yaml", "controller.offset_free=true"}, ""});
    ADD_FAILURE() << "an MPC key was accepted for the PID";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "unknown setting 'controller.offset_free' (from --set controller.offset_free)");
  }
}

TEST(ControllerRule, RunAndCompareFlyTheReplacedControllerAndPrintTheNote) {
  const test::ScratchDir dir("controller_rule");
  const std::string note = "helitrack: note: controller controllers/cascaded_pid.yaml replaces";
  const test::CommandResult run = test::RunCommand(kCli + " run " + kFullWindScenario +
                                                   " --set controller.file=controllers/cascaded_pid.yaml"
                                                   " --set duration_s=0.5 --quiet --out " + (dir.path() / "run").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find(note), std::string::npos) << run.output;
  const test::CommandResult compare = test::RunCommand(
      kCli + " compare " + kFullWindScenario + " --controllers " + test::SourcePath("config/controllers/cascaded_pid.yaml") +
      " --set duration_s=0.5 --out " + (dir.path() / "compare").string());
  EXPECT_EQ(compare.exit_code, 0) << compare.output;
  EXPECT_NE(compare.output.find("helitrack: note: controller "), std::string::npos) << compare.output;
  const nlohmann::json flown_by_run = nlohmann::json::parse(std::ifstream(dir.path() / "run" / "summary.json"));
  const nlohmann::json flown_by_compare =
      nlohmann::json::parse(std::ifstream(dir.path() / "compare" / "cascaded_pid" / "summary.json"));
  nlohmann::json run_controller = flown_by_run["scenario"]["controller"], compare_controller =
                                                                              flown_by_compare["scenario"]["controller"];
  run_controller.erase("file");  // the same file, named from the scenario's folder or the working directory
  compare_controller.erase("file");
  EXPECT_EQ(run_controller, compare_controller);
  EXPECT_EQ(flown_by_run["metrics"], flown_by_compare["metrics"]);
  // robustness loads its controllers the same way.
  const test::CommandResult robustness = test::RunCommand(
      kCli + " robustness " + kFullWindScenario + " --scale vehicle.mass_kg=1:1 --samples 1 --controllers " +
      test::SourcePath("config/controllers/cascaded_pid.yaml") + " --set duration_s=0.5 --out " +
      (dir.path() / "robustness").string());
  EXPECT_EQ(robustness.exit_code, 0) << robustness.output;
  EXPECT_NE(robustness.output.find("helitrack: note: controller "), std::string::npos) << robustness.output;
}

struct BadScenarioCase {
  const char* name;
  const char* yaml_or_override;  // a scenario text, or "--set KEY=VALUE" against the paper scenario
  const char* expected_message;
};

const BadScenarioCase kBadScenarios[] = {
    {"unknown_key", "duration: 40\n", "unknown setting 'duration'"},
    {"unknown_nested_key", "plant:\n  fidelty: full\n", "unknown setting 'plant.fidelty'"},
    {"wrong_type", "duration_s: forty\n", "duration_s must be a number, got 'forty'"},
    {"wrong_enum", "plant:\n  fidelity: exact\n", "plant.fidelity must be one of paper|full, got 'exact'"},
    {"negative_duration", "duration_s: -5\n", "duration_s must be positive"},
    {"missing_vehicle_file", "vehicle:\n  file: vehicles/none.yaml\n", "vehicles/none.yaml"},
    {"bad_vehicle_value", "vehicle:\n  mass_kg: -2\n", "vehicle.mass_kg must be positive"},
    {"rate_not_multiple", "plant:\n  step_s: 0.003\n",
     "controller.inner.sample_time_s must be a whole multiple of plant.step_s (0.003 s), got 0.005"},
    {"outer_rate_not_multiple", "controller:\n  inner:\n    sample_time_s: 0.03\n",
     "controller.outer.sample_time_s must be a whole multiple of controller.inner.sample_time_s (0.03 s), got 0.1"},
    {"set_unknown_key", "--set plant.fidelty=full", "unknown setting 'plant.fidelty'"},
    {"set_bad_value", "--set duration_s=abc", "duration_s must be a number, got 'abc'"},
    {"set_without_value", "--set duration_s", "--set expects KEY=VALUE"},
    {"control_horizon_too_long", "--set controller.outer.height.control_horizon=9",
     "controller.outer.height.control_horizon must be in [1, cost_horizon = 5], got 9"},
};

class BadScenario : public ::testing::TestWithParam<BadScenarioCase> {};

// Writes the case's scenario beside a copy of the config tree, so relative file references resolve.
std::string CaseArguments(const test::ScratchDir& dir, const BadScenarioCase& c) {
  const std::string text = c.yaml_or_override;
  if (text.rfind("--set", 0) == 0) return kPaperScenario + " " + text;
  fs::copy(test::SourcePath("config"), dir.path() / "config", fs::copy_options::recursive);
  // The case's keys are merged over the paper scenario, so each case changes exactly one thing.
  YAML::Node base = YAML::LoadFile(kPaperScenario);
  io::MergeInto(base, YAML::Load(text));
  std::ofstream(dir.path() / "config" / "case.yaml") << base;
  return (dir.path() / "config" / "case.yaml").string();
}

TEST_P(BadScenario, CliExitsTwoWithOneLineAndLeavesExistingResults) {
  const test::ScratchDir dir(GetParam().name);
  const fs::path out = dir.path() / "results";
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "previous results\n";
  const test::CommandResult r = test::RunCommand(kCli + " run " + CaseArguments(dir, GetParam()) + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().expected_message), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_TRUE(fs::exists(out / "keep.txt"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  for (const auto& entry : fs::directory_iterator(dir.path()))  // no staging folder left behind
    EXPECT_EQ(entry.path().filename().string().find(".helitrack-"), std::string::npos) << entry.path();
}

INSTANTIATE_TEST_SUITE_P(Cases, BadScenario, ::testing::ValuesIn(kBadScenarios),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(RunCli, WritesTimeseriesAndSummaryWholeAndReplacesOldResults) {
  const test::ScratchDir dir("run_ok");
  const fs::path out = dir.path() / "results";
  fs::create_directories(out);
  io::WriteResultMarker(out, {});  // an earlier result of helitrack's (only those are replaced)
  std::ofstream(out / "stale.txt") << "old\n";
  const test::CommandResult r =
      test::RunCommand(kCli + " run " + kPaperScenario + " --set duration_s=2 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "stale.txt"));  // replaced as a whole, not mixed
  std::ifstream csv(out / "timeseries.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column : {"t_s", "x_m", "x_ref_m", "vx_mps", "phi_rad", "phi_d_rad", "p_radps", "T_M_N", "T_T_N",
                             "a_rad", "b_rad", "wind_x_mps"})
    EXPECT_NE(header.find(column), std::string::npos) << column;
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 401);  // 2 s at the 200 Hz inner loop, both ends included
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  for (const char* key : {"rms_pos_error_m", "max_pos_error_m", "rms_pos_error_last10s_m",
                          "max_pos_error_after_gust_m", "recovery_time_s", "max_abs_a_rad", "max_abs_b_rad",
                          "T_M_min_N", "T_M_max_N", "T_T_min_N", "T_T_max_N", "saturated_fraction", "failed"})
    EXPECT_TRUE(summary["metrics"].contains(key)) << key;
  for (const char* key : {"controller_step_us_p50", "controller_step_us_p99", "wall_s", "realtime_factor"})
    EXPECT_TRUE(summary["timing"].contains(key)) << key;
  EXPECT_DOUBLE_EQ(summary["scenario"]["duration_s"].get<double>(), 2.0);
  EXPECT_FALSE(summary["metrics"]["failed"].get<bool>());
}

TEST(RunCli, DivergedRunWritesWhatItHasMarkedFailedAndExitsOne) {
  // A tiny thrust ceiling cannot hold the weight: the vehicle falls until the divergence bound. The reference check
  // would refuse it before flight; --allow-infeasible flies it anyway.
  const test::ScratchDir dir("run_diverged");
  const fs::path out = dir.path() / "results";
  const test::CommandResult r = test::RunCommand(
      kCli + " run " + kPaperScenario +
      " --allow-infeasible --set controller.outer.thrust_max_n=10 --set divergence_position_error_m=5 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_TRUE(summary["metrics"]["failed"].get<bool>());
  EXPECT_NE(summary["failure_reason"].get<std::string>().find("diverged"), std::string::npos);
}

TEST(RunCli, MissingScenarioFileIsNamed) {
  const test::CommandResult r = test::RunCommand(kCli + " run /nonexistent/scenario.yaml --out /tmp/never_written");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("cannot open file '/nonexistent/scenario.yaml'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists("/tmp/never_written"));
}

TEST(RunCli, HelpAndVersion) {
  EXPECT_EQ(test::RunCommand(kCli + " --help").exit_code, 0);
  const test::CommandResult run_help = test::RunCommand(kCli + " run --help");
  EXPECT_EQ(run_help.exit_code, 0);
  EXPECT_NE(run_help.output.find("--set"), std::string::npos);
  const test::CommandResult version = test::RunCommand(kCli + " --version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.output.find("helitrack 0."), std::string::npos);
  EXPECT_EQ(test::RunCommand(kCli + " fly").exit_code, 2);
}

}  // namespace
}  // namespace helitrack
