// `helitrack robustness`: a seeded Monte Carlo of model error and disturbance. Checked: the study is a function of
// its seed, every controller flies the same samples, factors of 1 reproduce `helitrack run`, the controller keeps
// the nominal vehicle (model error, not a retuned controller), bad input is named with nothing written, and the
// physics it is for: offset-free tracking removes the steady error that a mass error leaves in the paper's MPC.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include "helitrack/control/outer_loop_mpc.hpp"
#include "helitrack/control/prediction_model.hpp"
#include "helitrack/io/range_option.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;
using test::kPaperScenario;
using test::kPaperController;
using test::kTunedController;
using test::kRobustController;

using test::ReadFile;

// robustness.csv as rows of column -> text.
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::stringstream cells(line);
    std::string cell;
    for (const std::string& column : header) {
      std::getline(cells, cell, ',');
      row[column] = cell;
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(RobustnessCli, SameSeedGivesTheSameStudyAndEveryControllerFliesTheSameSamples) {
  const test::ScratchDir dir("robustness_seed");
  const std::string common = kCli + " robustness " + kPaperScenario +
                             " --set duration_s=16 --samples 3 --scale vehicle.mass_kg=0.9:1.1"
                             " --scale vehicle.inertia_diag_kgm2=0.8:1.2 --controllers " + kPaperController + " " +
                             test::SourcePath("config/controllers/cascaded_pid.yaml");
  for (const char* name : {"a", "b"}) {
    const test::CommandResult r = test::RunCommand(common + " --seed 7 --out " + (dir.path() / name).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  ASSERT_EQ(test::RunCommand(common + " --seed 8 --out " + (dir.path() / "c").string()).exit_code, 0);
  EXPECT_EQ(ReadFile(dir.path() / "a" / "robustness.csv"), ReadFile(dir.path() / "b" / "robustness.csv"));
  auto rows = ReadCsv(dir.path() / "a" / "robustness.csv");
  auto other_seed = ReadCsv(dir.path() / "c" / "robustness.csv");
  ASSERT_EQ(rows.size(), 6u);  // 3 samples x 2 controllers
  const std::vector<std::string> factors = {"vehicle.mass_kg_factor", "vehicle.inertia_diag_kgm2[0]_factor",
                                            "vehicle.inertia_diag_kgm2[1]_factor",
                                            "vehicle.inertia_diag_kgm2[2]_factor"};
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(rows[k]["controller"], "mpc_backstepping_paper");
    EXPECT_EQ(rows[k + 3]["controller"], "cascaded_pid");
    for (const std::string& f : factors) {
      ASSERT_TRUE(rows[k].count(f)) << f;
      EXPECT_EQ(rows[k][f], rows[k + 3][f]) << "common random numbers: " << f;  // same sample for both
      const double v = std::stod(rows[k][f]);
      EXPECT_GE(v, f == factors[0] ? 0.9 : 0.8);
      EXPECT_LE(v, f == factors[0] ? 1.1 : 1.2);
    }
    EXPECT_NE(rows[k][factors[0]], other_seed[k][factors[0]]);  // another seed, other draws
  }
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(dir.path() / "a" / "robustness.json"));
  EXPECT_EQ(summary["seed"], 7);
  EXPECT_EQ(summary["controllers"].size(), 2u);
  // The journal, what a resumed study trusts: every flight flown once, one line each (docs/scale.md).
  std::ifstream journal(dir.path() / "a" / "flights.jsonl");
  std::set<std::size_t> flights;
  std::size_t lines = 0;
  for (std::string line; std::getline(journal, line); ++lines)
    flights.insert(nlohmann::json::parse(line)["flight"].get<std::size_t>());
  EXPECT_EQ(lines, 6u);
  ASSERT_EQ(flights.size(), 6u);
  EXPECT_EQ(*flights.rbegin(), 5u);
}

TEST(RobustnessCli, UnitFactorsReproduceTheNominalRun) {
  const test::ScratchDir dir("robustness_unit");
  const test::CommandResult study =
      test::RunCommand(kCli + " robustness " + kPaperScenario + " --samples 2 --scale vehicle.mass_kg=1:1 --out " +
                       (dir.path() / "study").string());
  ASSERT_EQ(study.exit_code, 0) << study.output;
  const test::CommandResult run =
      test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --out " + (dir.path() / "run").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(dir.path() / "run" / "summary.json"));
  for (const auto& row : ReadCsv(dir.path() / "study" / "robustness.csv")) {
    EXPECT_DOUBLE_EQ(std::stod(row.at("rms_pos_error_last10s_m")),
                     summary["metrics"]["rms_pos_error_last10s_m"].get<double>());
    EXPECT_DOUBLE_EQ(std::stod(row.at("max_pos_error_after_gust_m")),
                     summary["metrics"]["max_pos_error_after_gust_m"].get<double>());
  }
}

TEST(RobustnessCli, TheControllerKeepsTheNominalVehicle) {
  // 20 % heavier plant: in the study the controller's feed-forward still assumes 8.2 kg; `run --set` changes the
  // vehicle for both, so the two must differ (and the study's steady error is the larger: uncompensated weight).
  const test::ScratchDir dir("robustness_model_error");
  ASSERT_EQ(test::RunCommand(kCli + " robustness " + kPaperScenario + " --samples 1 --scale vehicle.mass_kg=1.2:1.2" +
                             " --out " + (dir.path() / "study").string())
                .exit_code,
            0);
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set vehicle.mass_kg=9.84 --out " +
                             (dir.path() / "run").string())
                .exit_code,
            0);
  const double study = std::stod(ReadCsv(dir.path() / "study" / "robustness.csv")[0].at("rms_pos_error_last10s_m"));
  const double known = nlohmann::json::parse(std::ifstream(dir.path() / "run" / "summary.json"))["metrics"]
                                            ["rms_pos_error_last10s_m"]
                                                .get<double>();
  EXPECT_GT(study, 2.0 * known) << "model error must show: study " << study << " m, known mass " << known << " m";
  // With the world and the design apart in the scenario (`design_vehicle:` the nominal file), `run` flies the
  // study's flight exactly: the heavier world, the controller designed on the nominal vehicle.
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --quiet --set vehicle.mass_kg=" +
                             io::FormatExactNumber(8.2 * 1.2) + " --set design_vehicle.file=vehicles/xcell60.yaml" +
                             " --out " + (dir.path() / "apart").string())
                .exit_code,
            0);
  const double apart = nlohmann::json::parse(std::ifstream(dir.path() / "apart" / "summary.json"))["metrics"]
                                            ["rms_pos_error_last10s_m"]
                                                .get<double>();
  EXPECT_DOUBLE_EQ(apart, study);
}

// An analytic oracle for the model-error path: the paper's height MPC is a proportional-derivative law
// T_M = T_Mr - K (z~, w~) on the error (its first move), and a plant 10 % heavier than the controller's model needs
// 0.1 m g more thrust than the feed-forward gives. In steady climb the loop must supply it from the position error,
// so e_z = 0.1 m g / K_z, K_z the first move's position gain. The study's rms error over the last 10 s (on the
// helix: almost all of it is this height error) must match to 1 %.
TEST(RobustnessCli, MassErrorLeavesTheSteadyHeightErrorOfAProportionalLaw) {
  const HelicopterParameters nominal;
  const OuterLoopMpcSettings paper;  // Section V weights and horizons
  PredictionModel height(HeightPredictionSpec(paper, nominal));
  height.SetConstantInputGain(HeightErrorInputMatrix(paper.sample_time_s, nominal.mass_kg, 1.0));
  height.Update();
  Eigen::VectorXd moves(height.num_moves());
  height.Solve(Eigen::Vector2d(1.0, 0.0), moves);
  const double position_gain = moves(0);  // [N/m]: thrust added per metre below the reference (z~ > 0 in NED)
  ASSERT_GT(position_gain, 0.0);
  const double expected = 0.1 * nominal.WeightN() / position_gain;
  const test::ScratchDir dir("robustness_oracle");
  const test::CommandResult r =
      test::RunCommand(kCli + " robustness " + kPaperScenario + " --samples 1 --scale vehicle.mass_kg=1.1:1.1 --out " +
                       (dir.path() / "study").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double rms = std::stod(ReadCsv(dir.path() / "study" / "robustness.csv")[0].at("rms_pos_error_last10s_m"));
  std::printf("[robustness] 10 %% heavier plant, paper MPC: K_z = %.4f N/m, predicted steady height error %.4f m, "
              "rms error over the last 10 s %.4f m\n", position_gain, expected, rms);
  EXPECT_NEAR(rms, expected, 0.01 * expected);
}

struct BadRobustnessCase {
  const char* name;
  const char* arguments;
  const char* message;  // must appear in the one-line error
};

const BadRobustnessCase kBadRobustness[] = {
    {"UnknownKey", "--scale vehicle.mass=0.9:1.1", "vehicle.mass: no such setting"},
    {"LowAboveHigh", "--scale vehicle.mass_kg=1.1:0.9", "must not exceed"},
    {"NotANumber", "--scale vehicle.mass_kg=heavy:1.1", "'heavy' is not a finite number"},
    {"NoRange", "--scale vehicle.mass_kg", "expected KEY=LOW:HIGH"},
    {"NotNumeric", "--scale name=0.9:1.1", "not a number or a list of numbers"},
    {"ZeroSamples", "--scale vehicle.mass_kg=0.9:1.1 --samples 0", "--samples must be >= 1"},
    {"NonPhysical", "--scale vehicle.mass_kg=-1:-1", "mass_kg"},
};

class BadRobustness : public ::testing::TestWithParam<BadRobustnessCase> {};

TEST_P(BadRobustness, IsNamedInOneLineWithExitTwoAndNothingWritten) {
  const test::ScratchDir dir("robustness_bad");
  const fs::path out = dir.path() / "results";
  const test::CommandResult r =
      test::RunCommand(kCli + " robustness " + kPaperScenario + " " + GetParam().arguments + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(GetParam().message), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

INSTANTIATE_TEST_SUITE_P(Cases, BadRobustness, ::testing::ValuesIn(kBadRobustness),
                         [](const auto& info) { return std::string(info.param.name); });

// The physics a robustness study is for: the paper's MPC has no integral action, so a heavier or lighter vehicle
// than its model leaves a steady height error; the tuned controller's disturbance observer (offset-free tracking,
// docs/offset-free.md) estimates the missing acceleration and removes it. Over +-15 % mass and +-20 % inertia (5
// seeded samples, the same for both) every flight completes inside the input limits, and the offset-free
// controller's worst rms error over the last 10 s is below the paper's best.
TEST(Robustness, OffsetFreeTrackingRemovesTheSteadyErrorOfAMassError) {
  const test::ScratchDir dir("robustness_offset_free");
  const test::CommandResult r = test::RunCommand(
      kCli + " robustness " + kPaperScenario + " --samples 5 --seed 3 --scale vehicle.mass_kg=0.85:1.15" +
      " --scale vehicle.inertia_diag_kgm2=0.8:1.2 --controllers " + kPaperController + " " + kTunedController +
      " --out " + dir.path().string() + "/study");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("[robustness] %s", r.output.c_str());
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(dir.path() / "study" / "robustness.json"));
  ASSERT_EQ(summary["controllers"].size(), 2u);
  for (const auto& c : summary["controllers"]) {
    EXPECT_EQ(c["failed"], 0) << c["name"];
    EXPECT_EQ(c["inputs_outside_limits"], 0) << c["name"];
  }
  double paper_best = 1e9, tuned_worst = 0.0;
  for (const auto& row : ReadCsv(dir.path() / "study" / "robustness.csv")) {
    const double rms = std::stod(row.at("rms_pos_error_last10s_m"));
    if (row.at("controller") == "mpc_backstepping_paper") paper_best = std::min(paper_best, rms);
    if (row.at("controller") == "mpc_backstepping_tuned") tuned_worst = std::max(tuned_worst, rms);
  }
  EXPECT_LT(tuned_worst, paper_best);
}

// docs/robustness.md: under the documented study's ranges (15 % mass, 20 % inertia, 0-2x gust) the tuned file can end
// a flight in a pitch limit cycle with the rotor tilt saturated; the robust retuning (tilt limit 0.4 rad, Q_xy 30,
// R_xy 22) settles on the same samples, to millimetres. Seed 13's three samples hold one such case (sample 1: mass
// x0.885), so the test flies 6 flights instead of the 42 of the documented 21-sample sweep.
TEST(Robustness, TheRobustTuningSettlesWhereTheTunedOneLimitCycles) {
  const test::ScratchDir dir("robustness_limit_cycle");
  const test::CommandResult r = test::RunCommand(
      kCli + " robustness " + kPaperScenario + " --samples 3 --seed 13 --scale vehicle.mass_kg=0.85:1.15" +
      " --scale vehicle.inertia_diag_kgm2=0.8:1.2 --scale wind.gust.velocity_ned_mps=0:2 --controllers " +
      kTunedController + " " + kRobustController + " --out " + (dir.path() / "study").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("[robustness] %s", r.output.c_str());
  double tuned_worst = 0.0, robust_worst = 0.0, tuned_saturated = 0.0;
  for (const auto& row : ReadCsv(dir.path() / "study" / "robustness.csv")) {
    const double rms = std::stod(row.at("rms_pos_error_last10s_m"));
    if (row.at("controller") == "mpc_backstepping_tuned" && rms > tuned_worst) {
      tuned_worst = rms;
      tuned_saturated = std::stod(row.at("saturated_fraction"));
    }
    if (row.at("controller") == "mpc_backstepping_robust") robust_worst = std::max(robust_worst, rms);
  }
  EXPECT_GT(tuned_worst, 0.1);       // the limit cycle (0.243 m)...
  EXPECT_GT(tuned_saturated, 0.3);   // ...on a limit half of the time (48 %)
  EXPECT_LT(robust_worst, 0.01);     // settled everywhere (2.2 mm at most)
}

}  // namespace
}  // namespace helitrack
