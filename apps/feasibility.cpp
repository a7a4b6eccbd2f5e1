#include "feasibility.hpp"

#include <fmt/core.h>

#include <string>
#include <variant>

#include "helitrack/io/config_reader.hpp"

namespace helitrack::app {

FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible) {
  // The limits the controller commands within: the thrust-vector tilt and the main-rotor thrust (a kind without
  // such limits is checked against the vehicle's thrust alone).
  FeasibilityLimits limits;
  limits.thrust_max_n = scenario.vehicle.thrust_main_max_n;
  limits.tilt_max_rad = 0.5 * kPi;
  std::string prefix = "vehicle.";
  const io::ControllerSettings& settings = scenario.controller.settings;
  if (const auto* pid = std::get_if<CascadedPidSettings>(&settings)) {
    limits = {pid->thrust_min_n, pid->thrust_max_n, pid->tilt_max_rad};
    prefix = "controller.";
  } else if (const auto* mpc = std::get_if<MpcBacksteppingSettings>(&settings)) {
    limits = {mpc->outer.thrust_min_n, mpc->outer.thrust_max_n, mpc->outer.tilt_max_rad};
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

}  // namespace helitrack::app
