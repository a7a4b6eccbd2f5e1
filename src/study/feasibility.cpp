#include "helitrack/study/feasibility.hpp"

#include <fmt/core.h>

#include <string>

#include "helitrack/io/config_reader.hpp"

namespace helitrack::study {

FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible) {
  const auto trajectory = io::MakeTrajectory(scenario.trajectory);
  const FeasibilityReport report = CheckFeasibility(*trajectory, scenario.vehicle, scenario.controller.ReferenceLimits(),
                                                    0.0, scenario.simulation.duration_s);
  if (!report.feasible && !allow_infeasible) {
    const char* what = report.violated_limit == "tilt_max_rad" ? "the tilt of the thrust vector it needs"
                                                                : "the main-rotor thrust it needs";
    throw io::ConfigError(fmt::format(
        "trajectory: infeasible at t = {:.2f} s: {} ({:.4g}) breaks {}{} = {:.4g} (--allow-infeasible flies it "
        "anyway)",
        report.violation_time_s, what, report.violation_value, scenario.controller.ReferenceLimitsKeyPrefix(),
        report.violated_limit, report.limit_value));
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

}  // namespace helitrack::study
