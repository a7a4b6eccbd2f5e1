#pragma once
// The reference of a scenario against its controller's limits before flight (run, compare, suite).
#include <nlohmann/json.hpp>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::study {

/// The reference against the selected controller's thrust and tilt limits (ControllerConfig::ReferenceLimits,
/// trajectories/feasibility.hpp), sampled every 10 ms over the flight and, where knots (a path file's rows, a route's
/// waypoints, a yaw schedule's times) are closer than 80 ms, 8 times in each knot interval: no row is stepped over.
FeasibilityReport CheckReferenceFeasibility(const io::Scenario& scenario);

/// CheckReferenceFeasibility; infeasible and not allowed: throws io::ConfigError (exit 2) with the time and the
/// limit it breaks.
FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible);

/// The report as summary.json's "reference_feasibility" object (`flown_infeasible` when it was flown anyway).
nlohmann::json FeasibilityToJson(const FeasibilityReport& report);

}  // namespace helitrack::study
