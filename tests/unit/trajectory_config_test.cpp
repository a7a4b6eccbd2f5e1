// The new trajectory kinds in scenario files: each type loads into the trajectory it names, the yaw modes wrap any
// of them, CSV path files are checked row by row and column by column, and an infeasible reference is refused
// before flight (exit 2, naming the time and the limit) unless --allow-infeasible, which marks summary.json.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "helitrack/control/trajectories/orbit.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/path_csv.hpp"
#include "helitrack/study/feasibility.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

using test::kCli;

std::string Scenario(const std::string& trajectory) {
  return "duration_s: 4.0\n"
         "vehicle: {file: " + test::SourcePath("config/vehicles/xcell60.yaml") + "}\n"
         "initial_state: {position_ned_m: [0, 0, -2]}\n"
         "wind: {gust: {enabled: false}}\n"
         "trajectory: " + trajectory + "\n"
         "controller: {file: " + test::SourcePath("config/controllers/cascaded_pid.yaml") + "}\n";
}

std::unique_ptr<Trajectory> Load(const test::ScratchDir& dir, const std::string& trajectory) {
  const io::Scenario sc = io::LoadScenario(dir.Write("s.yaml", Scenario(trajectory)));
  return io::MakeTrajectory(sc.trajectory);
}

std::string LoadError(const test::ScratchDir& dir, const std::string& trajectory) {
  try {
    Load(dir, trajectory);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TrajectoryConfig, EveryTypeLoadsIntoTheTrajectoryItNames) {
  const test::ScratchDir dir("trajectory_config");
  const auto orbit = Load(dir, "{type: orbit, center_ned_m: [1, 2, -3], radius_m: 4, angular_rate_radps: 0.5}");
  OrbitSettings o;
  o.center_ned_m = Vec3(1, 2, -3);
  o.radius_m = 4;
  o.angular_rate_radps = 0.5;
  EXPECT_LT((orbit->Sample(3.0).position_ned_m - OrbitTrajectory(o).Sample(3.0).position_ned_m).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(orbit->Sample(3.0).yaw_rad, 1.5 + kPi);

  const auto eight = Load(dir, "{type: lemniscate, size_m: 2, period_s: 8, center_ned_m: [0, 0, -2]}");
  EXPECT_NEAR(eight->Sample(2.0).position_ned_m.x(), 2.0, 1e-12);  // a quarter period: the tip of the eight
  const auto pirouette = Load(dir, "{type: pirouette, yaw_rate_radps: -1, initial_yaw_rad: 3}");
  EXPECT_DOUBLE_EQ(pirouette->Sample(2.0).yaw_rad, 1.0);
  const auto route = Load(dir, "{type: waypoints, waypoints_ned_m: [[0, 0, -2], [4, 0, -2], [4, 4, -2]], "
                               "segment_times_s: [3, 3], yaw: {mode: along_velocity}}");
  EXPECT_LT((route->Sample(4.0).position_ned_m - Vec3(4, 0, -2)).norm(), 1e-9);  // held 1 s, then 3 s a leg
  EXPECT_NEAR(route->Sample(2.5).yaw_rad, 0.0, 0.3);      // flying north (curving a little towards the corner)
  EXPECT_NEAR(route->Sample(5.5).yaw_rad, kPi / 2, 0.3);  // then east, after the corner

  dir.Write("path.csv", "# a logged path\ntime_s,x_m,y_m,z_m,yaw_rad\n0,0,0,-2,3.1\n1,1,0,-2,-3.1\n2,2,0,-2,-3.0\n"
                        "3,3,0,-2,-2.9\n");
  const auto path = Load(dir, "{type: file, path: path.csv}");
  EXPECT_NEAR(path->Sample(1.0).yaw_rad, 2.0 * kPi - 3.1, 1e-12);  // unwrapped across pi
  EXPECT_NEAR(path->Sample(1.5).velocity_ned_mps.x(), 1.0, 1e-9);  // a line is reproduced

  const auto scheduled = Load(dir, "{type: hover, yaw: {mode: schedule, times_s: [0, 2], yaws_rad: [0, 7]}}");
  EXPECT_DOUBLE_EQ(scheduled->Sample(3.0).yaw_rad, 7.0);
}

TEST(TrajectoryConfig, BadSettingsNameTheirKey) {
  const test::ScratchDir dir("trajectory_config_bad");
  EXPECT_NE(LoadError(dir, "{type: orbit, radius_m: -1}").find("trajectory.radius_m"), std::string::npos);
  EXPECT_NE(LoadError(dir, "{type: waypoints, waypoints_ned_m: [[0, 0, -2]]}").find("trajectory.waypoints_ned_m"),
            std::string::npos);
  EXPECT_NE(LoadError(dir, "{type: waypoints, waypoints_ned_m: [[0, 0, -2], [1, 0]]}").find("waypoints_ned_m[1]"),
            std::string::npos);
  EXPECT_NE(LoadError(dir, "{type: orbit, size_m: 3}").find("unknown setting 'trajectory.size_m'"),
            std::string::npos);
  EXPECT_NE(LoadError(dir, "{type: hover, yaw: {mode: schedule, times_s: [1, 0], yaws_rad: [0, 1]}}")
                .find("trajectory.yaw.schedule"),
            std::string::npos);
  EXPECT_NE(LoadError(dir, "{type: hover, yaw: {mode: sideways}}").find("trajectory.yaw.mode"), std::string::npos);
}

struct CsvCase {
  const char* name;
  const char* text;
  const char* expected;  // in the one-line message
};

const CsvCase kBadCsv[] = {
    {"unknown_column", "time_s,x_m,y_m,z_m,speed\n0,0,0,0,1\n", "line 1 column 5: unknown column 'speed'"},
    {"missing_column", "time_s,x_m,z_m\n0,0,0\n", "lacks the column 'y_m'"},
    {"nan", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,nan,0,-2\n2,0,0,-2\n3,0,0,-2\n", "line 3 column x_m: expected a finite"},
    {"text", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0,zero,-2\n", "line 3 column y_m: expected a number, got 'zero'"},
    {"non_monotone", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0,0,-2\n1,0,0,-2\n3,0,0,-2\n", "line 4 column time_s"},
    {"too_few", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0,0,-2\n2,0,0,-2\n", "3 data rows"},
    {"short_row", "time_s,x_m,y_m,z_m\n0,0,0\n", "line 2: expected 4 values, got 3"},
    // Rows closer than the spline can resolve, and clocks far from the flight's: refused at the row, not splined.
    {"rows_too_close", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1e-12,0.02,0,-2\n2e-12,0.04,0,-2\n3e-12,0.06,0,-2\n",
     "line 3 column time_s: time 1e-12 is 1e-12 s after the previous row; rows must be at least 0.0001 s apart"},
    {"absurd_first_time", "time_s,x_m,y_m,z_m\n-1e300,0,0,-2\n0,0,0,-2\n1,0,0,-2\n2,0,0,-2\n",
     "line 2 column time_s: time -1e+300 is outside [-1000000, 1000000] s"},
    {"absurd_last_time", "time_s,x_m,y_m,z_m\n0,0,0,-2\n1,0,0,-2\n2,0,0,-2\n1e308,0,0,-2\n",
     "line 5 column time_s: time 1e+308 is outside"},
};

TEST(TrajectoryConfig, BadPathFilesExitTwoNamingTheRowAndColumn) {
  for (const CsvCase& c : kBadCsv) {
    const test::ScratchDir dir(std::string("csv_") + c.name);
    dir.Write("path.csv", c.text);
    const std::string scenario = dir.Write("s.yaml", Scenario("{type: file, path: path.csv}"));
    const test::CommandResult r =
        test::RunCommand(kCli + " run " + scenario + " --out " + (dir.path() / "out").string());
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find("trajectory.path"), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "out")) << c.name;
  }
}

// A field of 1 MB is echoed cut (io::CutValue): the message stays one short line.
TEST(TrajectoryConfig, AHugeCsvFieldIsEchoedCut) {
  const test::ScratchDir dir("csv_huge_field");
  dir.Write("path.csv", "time_s,x_m,y_m,z_m\n0," + std::string(1000000, 'a') + ",0,-2\n");
  const std::string scenario = dir.Write("s.yaml", Scenario("{type: file, path: path.csv}"));
  const test::CommandResult r = test::RunCommand(kCli + " run " + scenario + " --out " + (dir.path() / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 300);
  EXPECT_NE(r.output.find("line 2 column x_m: expected a number, got '" + std::string(60, 'a') + "... (1000000 bytes)'"),
            std::string::npos)
      << r.output.substr(0, 300);
  EXPECT_LT(r.output.size(), 600u);
}

// A path whose rows are all closer than the feasibility grid's 10 ms: a 0.58 m smooth step over 30 rows 0.1 ms apart,
// between two grid samples. The grid alone sees the held ends (peak acceleration 0, "feasible"); the check samples
// every row interval and finds the ~3e5 m/s^2 the step asks for.
TEST(TrajectoryConfig, APathWithRowsCloserThanTheGridIsCheckedInEveryRowInterval) {
  const test::ScratchDir dir("csv_dense");
  std::string csv = "time_s,x_m,y_m,z_m\n";
  for (int k = 0; k < 30; ++k)
    csv += std::to_string(1.0005 + 1e-4 * k) + "," + std::to_string(0.29 * (1.0 - std::cos(kPi * k / 29.0))) +
           ",0,-2\n";
  dir.Write("path.csv", csv);
  const std::string scenario = dir.Write("s.yaml", Scenario("{type: file, path: path.csv}"));
  const FeasibilityReport report = study::CheckReferenceFeasibility(io::LoadScenario(scenario));
  EXPECT_FALSE(report.feasible);
  EXPECT_GT(report.peak_acceleration_mps2, 1e5);
  EXPECT_GE(report.violation_time_s, 1.0005);
  EXPECT_LE(report.violation_time_s, 1.0005 + 29e-4);
  const test::CommandResult r = test::RunCommand(kCli + " run " + scenario + " --out " + (dir.path() / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("infeasible at t = 1.00 s"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out"));
}

// Route times whose sum has no resolution left (1e308 s + 3 s is 1e308 s) name the keys that set them, not a knot.
TEST(TrajectoryConfig, RouteTimesThatCannotIncreaseNameTheirKeys) {
  const test::ScratchDir dir("route_times");
  const std::string route = "type: waypoints, waypoints_ned_m: [[0, 0, -2], [1, 0, -2], [2, 0, -2]]";
  const std::string late = LoadError(dir, "{" + route + ", segment_times_s: [3, 3], start_time_s: 1e308}");
  EXPECT_NE(late.find("the time of waypoint 1"), std::string::npos) << late;
  EXPECT_NE(late.find("trajectory.start_time_s"), std::string::npos) << late;
  EXPECT_NE(late.find("trajectory.segment_times_s[0]"), std::string::npos) << late;
  const std::string huge = LoadError(dir, "{" + route + ", segment_times_s: [1e308, 1e308]}");
  EXPECT_NE(huge.find("the time of waypoint 2, inf s"), std::string::npos) << huge;
  EXPECT_NE(huge.find("trajectory.segment_times_s[1]"), std::string::npos) << huge;
}

TEST(TrajectoryConfig, APathThatIsNotARegularFileOrTooLargeIsRefusedBeforeReading) {
  // /dev/zero would read without end; a file beyond the limit (sparse: no disk used) would fill the memory.
  const test::ScratchDir dir("csv_bounds");
  const std::filesystem::path big = dir.path() / "big.csv";
  { std::ofstream(big) << "time_s,x_m,y_m,z_m\n"; }
  std::filesystem::resize_file(big, io::kMaxPathFileBytes + 1);
  for (const auto& [path, expected] :
       {std::pair<std::string, std::string>{"/dev/zero", "not a regular file"},
        std::pair<std::string, std::string>{big.string(), "bytes; a path file may hold at most"}}) {
    const std::string scenario = dir.Write("s.yaml", Scenario("{type: file, path: " + path + "}"));
    const test::CommandResult r =
        test::RunCommand(kCli + " run " + scenario + " --out " + (dir.path() / "out").string());
    EXPECT_EQ(r.exit_code, 2) << path << ": " << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << path << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "out")) << path;
  }
}

TEST(TrajectoryConfig, InfeasibleReferenceIsRefusedOrFlownAndMarked) {
  const test::ScratchDir dir("infeasible");
  // 5 m at 2 rad/s needs |a| = 20 m/s^2: tilt atan(20/9.81) = 1.11 rad > the PID's 0.5.
  const std::string scenario =
      dir.Write("s.yaml", Scenario("{type: orbit, center_ned_m: [0, 0, -2], radius_m: 5, angular_rate_radps: 2}"));
  const std::string out = (dir.path() / "out").string();
  test::CommandResult r = test::RunCommand(kCli + " run " + scenario + " --out " + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("infeasible at t = 0.00 s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controller.tilt_max_rad = 0.5"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = test::RunCommand(kCli + " run " + scenario + " --quiet --allow-infeasible --set duration_s=1 --out " + out);
  EXPECT_NE(r.exit_code, 2) << r.output;
  std::ifstream in(std::filesystem::path(out) / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_FALSE(summary["reference_feasibility"]["feasible"].get<bool>());
  EXPECT_TRUE(summary["reference_feasibility"]["flown_infeasible"].get<bool>());
  EXPECT_EQ(summary["reference_feasibility"]["violation"]["limit"], "tilt_max_rad");
  EXPECT_NEAR(summary["reference_feasibility"]["peak_tilt_rad"].get<double>(), std::atan(20.0 / 9.81), 1e-9);
}

}  // namespace
}  // namespace helitrack
