#include "run_common.hpp"

#include <fmt/core.h>

#include <fstream>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"

namespace helitrack::app {

FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible) {
  const bool pid = scenario.controller.type == "cascaded_pid";
  FeasibilityLimits limits;
  std::string prefix;
  if (pid) {
    const CascadedPidSettings& c = scenario.controller.cascaded_pid;
    limits = {c.thrust_min_n, c.thrust_max_n, c.tilt_max_rad};
    prefix = "controller.";
  } else {
    const OuterLoopMpcSettings& c = scenario.controller.mpc_backstepping.outer;
    limits = {c.thrust_min_n, c.thrust_max_n, c.tilt_max_rad};
    prefix = "controller.outer.";
  }
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const FeasibilityReport report =
      CheckFeasibility(*trajectory, scenario.vehicle, limits, 0.0, scenario.simulation.duration_s);
  if (!report.feasible && !allow_infeasible) {
    const char* what = report.violated_limit == "tilt_max_rad" ? "the tilt of the thrust vector it needs"
                                                                : "the main-rotor thrust it needs";
    throw io::ConfigError(fmt::format(
        "trajectory: infeasible at t = {:.2f} s: {} ({:.4g}) breaks {}{} = {:.4g} (--allow-infeasible flies it "
        "anyway)",
        report.violation_time_s, what, report.violation_value, prefix, report.violated_limit, report.limit_value));
  }
  return report;
}

nlohmann::json FeasibilityToJson(const FeasibilityReport& r) {
  nlohmann::json j = {{"feasible", r.feasible},
                      {"peak_acceleration_mps2", r.peak_acceleration_mps2},
                      {"peak_tilt_rad", r.peak_tilt_rad},
                      {"peak_thrust_n", r.peak_thrust_n},
                      {"min_thrust_n", r.min_thrust_n},
                      {"peak_yaw_rate_radps", r.peak_yaw_rate_radps}};
  if (!r.feasible) {
    j["flown_infeasible"] = true;
    j["violation"] = {{"time_s", r.violation_time_s},
                      {"limit", r.violated_limit},
                      {"value", r.violation_value},
                      {"limit_value", r.limit_value}};
  }
  return j;
}

RunOutcome FlyScenario(const io::Scenario& scenario, bool allow_infeasible) {
  const FeasibilityReport feasibility = CheckScenarioFeasibility(scenario, allow_infeasible);
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const auto controller = io::MakeController(scenario.vehicle, scenario.controller);
  RunOutcome outcome;
  outcome.result = Simulate(scenario.vehicle, scenario.simulation, *trajectory, *controller);
  outcome.metrics = ComputeMetrics(scenario.vehicle, scenario.simulation, outcome.result);
  outcome.summary = io::MakeSummary(scenario.resolved, outcome.metrics, outcome.result);
  outcome.summary["reference_feasibility"] = FeasibilityToJson(feasibility);
  return outcome;
}

void WriteRunFiles(const std::filesystem::path& dir, const RunOutcome& outcome) {
  io::WriteTimeseriesCsv(dir / "timeseries.csv", outcome.result);
  std::ofstream json(dir / "summary.json");
  json << outcome.summary.dump(2) << "\n";
  json.close();
  if (!json) throw std::runtime_error("cannot write '" + (dir / "summary.json").string() + "'");
}

}  // namespace helitrack::app
