#pragma once
// The reference of a scenario against its controller's limits before flight (run, compare, suite).
#include <nlohmann/json.hpp>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::app {

/// The reference against the selected controller's thrust and tilt limits (trajectories/feasibility.hpp), sampled
/// every 10 ms over the flight. Infeasible and not allowed: throws io::ConfigError (exit 2) with the time and the
/// limit it breaks.
FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible);

/// The report as summary.json's "reference_feasibility" object (`flown_infeasible` when it was flown anyway).
nlohmann::json FeasibilityToJson(const FeasibilityReport& report);

}  // namespace helitrack::app
