// End-to-end tests of the helitrack program: every command and output format with its exit code, checked against
// numbers that do not come from the program (the hover-trim table of docs/conventions.md, the comparison's own
// per-controller runs). `run` and `robustness` have their own files (scenario_test.cpp, robustness_test.cpp); here
// are `trim` (text and JSON), `compare` (0 when every flight completes, 1 when one fails) and the exit codes of bad
// input to each command.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
const std::string kCli = HELITRACK_CLI;
const std::string kPaperScenario = test::SourcePath("config/paper_helix.yaml");
const std::string kPaperController = test::SourcePath("config/controllers/mpc_backstepping_paper.yaml");
const std::string kPidController = test::SourcePath("config/controllers/cascaded_pid.yaml");

/// One row of docs/conventions.md, "Reference numbers: hover trim, checked" (Newton on the exact equations).
struct TrimRow {
  const char* fidelity;
  double t_m, t_t, a, b, phi, theta;
};
constexpr TrimRow kTrimTable[] = {
    {"paper", 80.442000, 4.222402, -2.574199e-4, 4.750141e-3, 0.0, 0.0},
    {"full", 80.351429, 4.216442, -2.568496e-4, 4.744892e-3, 4.769448e-2, 2.565575e-4},
};
/// Half a unit of the table's last printed digit (7 significant digits, or 6 decimals for T_M and T_T).
double TableTol(double value) { return std::max(5e-7 * std::abs(value), 5e-13); }

TEST(TrimCli, JsonMatchesTheConventionsTableWithEveryKeyInItsPlace) {
  for (const TrimRow& row : kTrimTable) {
    const test::CommandResult r = test::RunCommand(kCli + " trim --json --fidelity " + row.fidelity);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(r.output);
    EXPECT_EQ(j.size(), 6u) << r.output;
    EXPECT_NEAR(j.at("T_M").get<double>(), row.t_m, 5e-7) << row.fidelity;
    EXPECT_NEAR(j.at("T_T").get<double>(), row.t_t, 5e-7) << row.fidelity;
    // a is the longitudinal tilt (negative, ~1e-4), b the lateral one (positive, ~5e-3): a swap is off by 20 times.
    EXPECT_NEAR(j.at("a").get<double>(), row.a, TableTol(row.a)) << row.fidelity;
    EXPECT_NEAR(j.at("b").get<double>(), row.b, TableTol(row.b)) << row.fidelity;
    EXPECT_NEAR(j.at("phi").get<double>(), row.phi, TableTol(row.phi) + 1e-12) << row.fidelity;
    EXPECT_NEAR(j.at("theta").get<double>(), row.theta, TableTol(row.theta) + 1e-12) << row.fidelity;
  }
}

TEST(TrimCli, TextPrintsEachQuantityOnItsLabelledLine) {
  for (const TrimRow& row : kTrimTable) {
    const test::CommandResult r = test::RunCommand(kCli + " trim --fidelity " + row.fidelity);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(std::string("hover trim, ") + row.fidelity), std::string::npos) << r.output;
    const auto value_of = [&](const std::string& label) {
      const std::regex line("\\n  " + label + " +=\\s+(\\S+) ");
      std::smatch match;
      EXPECT_TRUE(std::regex_search(r.output, match, line)) << label << " missing in\n" << r.output;
      return match.size() > 1 ? std::stod(match[1].str()) : std::nan("");
    };
    EXPECT_NEAR(value_of("T_M"), row.t_m, 5e-7);
    EXPECT_NEAR(value_of("T_T"), row.t_t, 5e-7);
    EXPECT_NEAR(value_of("a"), row.a, TableTol(row.a));
    EXPECT_NEAR(value_of("b"), row.b, TableTol(row.b));
    EXPECT_NEAR(value_of("phi"), row.phi, TableTol(row.phi) + 1e-12);
    EXPECT_NEAR(value_of("theta"), row.theta, TableTol(row.theta) + 1e-12);
  }
}

TEST(TrimCli, VehicleFileIsUsedAndBadInputExitsTwo) {
  // The shipped vehicle file is the paper's X-Cell 60: the same trim as the defaults.
  const test::CommandResult r =
      test::RunCommand(kCli + " trim --json --vehicle " + test::SourcePath("config/vehicles/xcell60.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(nlohmann::json::parse(r.output).at("T_M").get<double>(), 80.442, 5e-7);
  // A heavier vehicle needs more thrust: T_M = m g exactly for the paper force model.
  const test::ScratchDir dir("trim_vehicle");
  const std::string heavy = dir.Write("heavy.yaml", "mass_kg: 10.0\n");
  const test::CommandResult h = test::RunCommand(kCli + " trim --json --vehicle " + heavy);
  if (h.exit_code == 0) {
    EXPECT_NEAR(nlohmann::json::parse(h.output).at("T_M").get<double>(), 98.1, 1e-9);
  } else {
    EXPECT_EQ(h.exit_code, 2) << h.output;  // a vehicle file that must name every field is bad input, not a crash
  }
  EXPECT_EQ(test::RunCommand(kCli + " trim --fidelity exact").exit_code, 2);
  const test::CommandResult missing = test::RunCommand(kCli + " trim --vehicle /nonexistent/vehicle.yaml");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/vehicle.yaml"), std::string::npos) << missing.output;
}

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

TEST(CompareCli, ExitsZeroWhenEveryFlightCompletesAndWritesEachRunAsRunWould) {
  const test::ScratchDir dir("compare_ok");
  const fs::path out = dir.path() / "cmp";
  const test::CommandResult r = test::RunCommand(kCli + " compare " + kPaperScenario + " --controllers " +
                                                 kPaperController + " " + kPidController +
                                                 " --set duration_s=3 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json cmp = ReadJson(out / "comparison.json");
  ASSERT_EQ(cmp["controllers"].size(), 2u);
  EXPECT_EQ(cmp["controllers"][0]["name"], "mpc_backstepping_paper");
  EXPECT_EQ(cmp["controllers"][1]["name"], "cascaded_pid");
  EXPECT_TRUE(fs::exists(out / "comparison.md"));
  // Each entry is the same flight `helitrack run` makes with that controller.
  const fs::path single = dir.path() / "single";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --set duration_s=3 --quiet --out " + single.string())
                .exit_code,
            0);
  const nlohmann::json run_summary = ReadJson(single / "summary.json");
  const nlohmann::json& compared = cmp["controllers"][0]["metrics"];
  for (const char* key : {"rms_pos_error_m", "max_pos_error_m", "T_M_max_N", "max_abs_a_rad"}) {
    EXPECT_EQ(compared[key], run_summary["metrics"][key]) << key;
  }
  for (const char* name : {"mpc_backstepping_paper", "cascaded_pid"}) {
    EXPECT_TRUE(fs::exists(out / name / "summary.json")) << name;
    EXPECT_TRUE(fs::exists(out / name / "timeseries.csv")) << name;
    EXPECT_FALSE(ReadJson(out / name / "summary.json")["metrics"]["failed"].get<bool>()) << name;
  }
}

TEST(CompareCli, ExitsOneWhenAFlightFailsAndStillWritesEveryRun) {
  // The paper's controller with a thrust ceiling of 10 N cannot hold the 80 N weight: its flight diverges (5 m
  // bound) while the unmodified controller completes. The comparison is still written, the failure marked.
  // (--allow-infeasible: the reference check would refuse the weak controller before flight.)
  const test::ScratchDir dir("compare_fail");
  std::string weak = test::ReadFile(kPaperController);
  const std::string anchor = "  tilt_max_rad:";
  ASSERT_NE(weak.find(anchor), std::string::npos);
  weak.replace(weak.find(anchor), anchor.size(), "  thrust_max_n: 10.0\n" + anchor);
  const std::string weak_file = dir.Write("weak_thrust.yaml", weak);
  const fs::path out = dir.path() / "cmp";
  const test::CommandResult r =
      test::RunCommand(kCli + " compare " + kPaperScenario + " --controllers " + kPaperController + " " + weak_file +
                       " --allow-infeasible --set duration_s=4 --set divergence_position_error_m=5 --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("FAILED"), std::string::npos) << r.output;
  const nlohmann::json cmp = ReadJson(out / "comparison.json");
  ASSERT_EQ(cmp["controllers"].size(), 2u);
  EXPECT_FALSE(cmp["controllers"][0]["metrics"]["failed"].get<bool>());
  EXPECT_TRUE(cmp["controllers"][1]["metrics"]["failed"].get<bool>());
  EXPECT_NE(cmp["controllers"][1]["failure_reason"].get<std::string>().find("diverged"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "weak_thrust" / "summary.json"));
}

TEST(CompareCli, BadInputExitsTwoAndWritesNothing) {
  const test::ScratchDir dir("compare_bad");
  const fs::path out = dir.path() / "cmp";
  const test::CommandResult missing = test::RunCommand(kCli + " compare " + kPaperScenario + " --controllers " +
                                                       "/nonexistent/controller.yaml --out " + out.string());
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/controller.yaml"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(test::RunCommand(kCli + " compare " + kPaperScenario + " --out " + out.string()).exit_code, 2)
      << "--controllers is required";
  EXPECT_FALSE(fs::exists(out));
}

TEST(RunCli, TimeseriesHoldsThePapersHelixAndTheErrorInTheirColumns) {
  // The reference columns against the paper's P_d = (2 cos(t/3), 2 sin(t/3), -1 - t) written out here, and the
  // error column against the position columns: every column is where its header says.
  const test::ScratchDir dir("run_columns");
  const fs::path out = dir.path() / "run";
  ASSERT_EQ(test::RunCommand(kCli + " run " + kPaperScenario + " --set duration_s=2 --quiet --out " + out.string())
                .exit_code,
            0);
  std::ifstream csv(out / "timeseries.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << name;
    return static_cast<std::size_t>(it - header.begin());
  };
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    for (std::stringstream c(line); std::getline(c, line, ',');) cells.push_back(line);
    ASSERT_EQ(cells.size(), header.size());
    const auto at = [&](const std::string& name) { return std::stod(cells[column(name)]); };
    const double t = at("t_s");
    EXPECT_NEAR(at("x_ref_m"), 2.0 * std::cos(t / 3.0), 1e-8) << "t = " << t;
    EXPECT_NEAR(at("y_ref_m"), 2.0 * std::sin(t / 3.0), 1e-8) << "t = " << t;
    EXPECT_NEAR(at("z_ref_m"), -1.0 - t, 1e-8) << "t = " << t;
    EXPECT_NEAR(at("vz_ref_mps"), -1.0, 1e-8);
    const double error = std::hypot(at("x_m") - at("x_ref_m"), at("y_m") - at("y_ref_m"), at("z_m") - at("z_ref_m"));
    EXPECT_NEAR(at("pos_error_m"), error, 1e-7) << "t = " << t;
    ++rows;
  }
  EXPECT_EQ(rows, 401);
  // The initial state of config/paper_helix.yaml: (1.5, 0, -1) m, yaw 0.5 rad.
  std::ifstream again(out / "timeseries.csv");
  std::getline(again, line);
  std::getline(again, line);
  std::vector<std::string> first;
  for (std::stringstream c(line); std::getline(c, line, ',');) first.push_back(line);
  EXPECT_NEAR(std::stod(first[column("x_m")]), 1.5, 1e-9);
  EXPECT_NEAR(std::stod(first[column("psi_rad")]), 0.5, 1e-9);
}

TEST(RobustnessCli, BadScaleExitsTwoAndWritesNothing) {
  const test::ScratchDir dir("robustness_bad");
  const fs::path out = dir.path() / "rob";
  const test::CommandResult r = test::RunCommand(kCli + " robustness " + kPaperScenario +
                                                 " --scale vehicle.mass_kg=1.2 --samples 2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("vehicle.mass_kg"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace helitrack
