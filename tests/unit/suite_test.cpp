// The tracking-cost metrics (against a synthetic run with known inputs), and `helitrack suite`: the shipped suite
// loads, a small suite of 2 short scenarios and 2 controllers writes suite.json and suite.md with one row per flight
// and the median/worst rows, and bad input is exit 2 with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/model/trim.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/study/metric_table.hpp"
#include "test_util.hpp"

namespace helitrack {
namespace {

namespace fs = std::filesystem;
using test::kCli;

// a = a_trim + A sin(w t) over whole periods: RMS from trim A / sqrt(2), travel 4 A per period = 2 A w / pi per
// second; b sits on +tilt_max for the first quarter of the samples; T_T steps once by 2 N.
TEST(TrackingCost, InputCostOfKnownInputs) {
  const HelicopterParameters params;
  SimulationSettings settings;
  settings.gust.enabled = false;
  const HoverTrim trim = SolveHoverTrim(params, ForceModel::kPaper);
  constexpr double kAmplitude = 0.05, kRate = 2.0 * kPi, kStep = 1e-3, kDuration = 10.0;
  SimulationResult result;
  const int n = static_cast<int>(kDuration / kStep) + 1;
  for (int k = 0; k < n; ++k) {
    SimulationSample s;
    s.time_s = k * kStep;
    s.output.inputs = trim.inputs;
    s.output.inputs.tilt_lon_rad += kAmplitude * std::sin(kRate * s.time_s);
    s.output.inputs.tilt_lat_rad = k < n / 4 ? params.tilt_max_rad : 0.0;
    s.output.inputs.thrust_tail_n += k < n / 2 ? 0.0 : 2.0;
    result.samples.push_back(s);
  }
  const RunMetrics m = ComputeMetrics(params, settings, result);
  EXPECT_NEAR(m.tilt_lon.rms_from_trim, kAmplitude / std::sqrt(2.0), 1e-5);
  EXPECT_NEAR(m.tilt_lon.travel_per_s, 2.0 * kAmplitude * kRate / kPi, 1e-5);
  EXPECT_EQ(m.tilt_lon.on_limit_fraction, 0.0);
  EXPECT_NEAR(m.tilt_lat.on_limit_fraction, 0.25, 1e-3);
  EXPECT_NEAR(m.thrust_tail.travel_per_s, 2.0 / kDuration, 1e-12);
  EXPECT_NEAR(m.thrust_main.rms_from_trim, 0.0, 1e-12);
  EXPECT_NEAR(m.thrust_tail.rms_from_trim, std::sqrt(0.5 * 4.0), 1e-3);
  // No gust: the gust metrics do not apply (null in JSON), they are not zero.
  EXPECT_FALSE(m.max_pos_error_after_gust_m.has_value());
  EXPECT_FALSE(m.recovery_time_s.has_value());
  const nlohmann::json j = io::MetricsToJson(m);
  EXPECT_TRUE(j["max_pos_error_after_gust_m"].is_null());
  EXPECT_TRUE(j["recovery_time_s"].is_null());
  EXPECT_FALSE(m.gust_peak_bound_m.has_value());
  EXPECT_TRUE(j["gust_peak_bound_m"].is_null());
  EXPECT_TRUE(j["gust_peak_ratio"].is_null());
  EXPECT_NEAR(j["input_cost"]["a"]["travel_rad_per_s"].get<double>(), m.tilt_lon.travel_per_s, 0.0);
  EXPECT_NEAR(j["input_cost"]["b"]["on_limit_fraction"].get<double>(), m.tilt_lat.on_limit_fraction, 0.0);
}

TEST(Suite, ShippedScenariosLoadWithEveryControllerAndAreDocumented) {
  std::ifstream doc(test::SourcePath("docs/suite.md"));
  const std::string docs((std::istreambuf_iterator<char>(doc)), std::istreambuf_iterator<char>());
  int count = 0;
  for (const auto& entry : fs::directory_iterator(test::SourcePath("config/suite"))) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    for (const char* controller : {"mpc_backstepping_paper.yaml", "mpc_backstepping_tuned.yaml", "cascaded_pid.yaml"})
      EXPECT_NO_THROW(io::LoadScenario(entry.path().string(),
                                       {{}, test::SourcePath(std::string("config/controllers/") + controller)}))
          << entry.path() << " with " << controller;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first.rfind("# ", 0), 0u) << entry.path() << ": the first line says what the scenario is";
    EXPECT_NE(docs.find("`" + entry.path().filename().string() + "`"), std::string::npos)
        << entry.path() << " is not in docs/suite.md";
  }
  EXPECT_GE(count, 10);
}

std::string ShortScenario(const std::string& name, const std::string& trajectory, bool gust) {
  return "name: " + name + "\nduration_s: 2.0\nvehicle: {file: " + test::SourcePath("config/vehicles/xcell60.yaml") +
         "}\ninitial_state: {position_ned_m: [0, 0, -2]}\nwind: {gust: {enabled: " + (gust ? "true" : "false") +
         ", onset_s: 1.0}}\ntrajectory: " + trajectory + "\ncontroller: {file: " +
         test::SourcePath("config/controllers/cascaded_pid.yaml") + "}\n";
}

TEST(SuiteCli, SmallSuiteWritesOneRowPerFlightAndTheSummary) {
  const test::ScratchDir dir("suite_cli");
  dir.Write("suite/a_hover.yaml", ShortScenario("a_hover", "{type: hover, point_ned_m: [0, 0, -2]}", false));
  dir.Write("suite/b_orbit.yaml",
            ShortScenario("b_orbit", "{type: orbit, center_ned_m: [-2, 0, -2], radius_m: 2, angular_rate_radps: 0.2}",
                          true));
  dir.Write("suite/notes.txt", "not a scenario\n");
  const fs::path out = dir.path() / "out";
  const std::string controllers = test::SourcePath("config/controllers/cascaded_pid.yaml") + " " +
                                  test::SourcePath("config/controllers/mpc_backstepping_paper.yaml");
  const test::CommandResult r = test::RunCommand(kCli + " suite " + (dir.path() / "suite").string() +
                                                 " --quiet --controllers " + controllers + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(out / "suite.json");
  const nlohmann::json suite = nlohmann::json::parse(in);
  ASSERT_EQ(suite["flights"].size(), 4u);
  EXPECT_EQ(suite["flights"][0]["scenario"], "a_hover");
  EXPECT_EQ(suite["flights"][0]["controller"], "cascaded_pid");
  EXPECT_EQ(suite["flights"][3]["controller"], "mpc_backstepping_paper");
  EXPECT_TRUE(suite["flights"][0]["metrics"]["recovery_time_s"].is_null());
  EXPECT_FALSE(suite["flights"][2]["metrics"]["max_pos_error_after_gust_m"].is_null());  // b_orbit has the gust
  // Summary: the median of two values is their mean, the worst their maximum; n/a flights are left out.
  const double e0 = suite["flights"][0]["metrics"]["rms_pos_error_m"].get<double>();
  const double e1 = suite["flights"][2]["metrics"]["rms_pos_error_m"].get<double>();
  const nlohmann::json& s = suite["summary"]["cascaded_pid"]["/metrics/rms_pos_error_m"];
  EXPECT_NEAR(s["median"].get<double>(), 0.5 * (e0 + e1), 1e-12);
  EXPECT_NEAR(s["worst"].get<double>(), std::max(e0, e1), 1e-12);
  EXPECT_EQ(suite["summary"]["cascaded_pid"]["/metrics/max_pos_error_after_gust_m"]["count"], 1);
  EXPECT_EQ(suite["summary"]["cascaded_pid"]["/metrics/max_pos_error_after_gust_m"]["worst"],
            suite["flights"][2]["metrics"]["max_pos_error_after_gust_m"]);
  std::ifstream md_in(out / "suite.md");
  const std::string md((std::istreambuf_iterator<char>(md_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("| a_hover | cascaded_pid |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **median** | mpc_backstepping_paper |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **worst** | cascaded_pid |"), std::string::npos) << md;
  EXPECT_NE(md.find("n/a"), std::string::npos) << md;
  for (const study::MetricColumn& c : study::MetricColumns())  // the comparison's columns too (one list)
    EXPECT_NE(md.find(std::string("| ") + c.header + " |"), std::string::npos) << c.header;
  EXPECT_TRUE(suite["flights"][0]["reference_feasibility"]["feasible"].get<bool>());
  EXPECT_TRUE(suite["flights"][0]["timing"].contains("controller_step_us_p50"));
  EXPECT_FALSE(suite["flights"][0].contains("flight"));
}

TEST(SuiteCli, BadInputExitsTwoAndWritesNothing) {
  const test::ScratchDir dir("suite_bad");
  const fs::path out = dir.path() / "out";
  const std::string pid = test::SourcePath("config/controllers/cascaded_pid.yaml");
  struct Case {
    std::string arguments;
    std::string expected;
  };
  dir.Write("empty/readme.txt", "nothing\n");
  dir.Write("bad/a.yaml", ShortScenario("a", "{type: orbit, radius_m: -1}", false));
  dir.Write("infeasible/a.yaml", ShortScenario("a", "{type: orbit, radius_m: 5, angular_rate_radps: 2}", false));
  dir.Write("ok/a.yaml", ShortScenario("a", "{type: hover}", false));
  const Case cases[] = {
      {(dir.path() / "missing").string() + " --controllers " + pid, "not a directory"},
      {(dir.path() / "empty").string() + " --controllers " + pid, "no scenario files"},
      {(dir.path() / "bad").string() + " --controllers " + pid, "trajectory.radius_m"},
      {(dir.path() / "infeasible").string() + " --controllers " + pid, "infeasible at t = 0.00 s"},
      {(dir.path() / "ok").string() + " --controllers /nonexistent/controller.yaml", "controller.yaml"},
      {(dir.path() / "ok").string(), "--controllers"},
  };
  for (const Case& c : cases) {
    const test::CommandResult r = test::RunCommand(kCli + " suite " + c.arguments + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << c.arguments << ": " << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.arguments << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.arguments;
  }
}

}  // namespace
}  // namespace helitrack
