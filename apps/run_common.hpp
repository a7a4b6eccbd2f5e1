#pragma once
// Shared by `helitrack run` and `helitrack compare`: fly one resolved scenario and write its files.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::app {

struct RunOutcome {
  SimulationResult result;
  RunMetrics metrics;
  nlohmann::json summary;
};

/// The reference against the selected controller's thrust and tilt limits (trajectories/feasibility.hpp), sampled
/// every 10 ms over the flight. Infeasible and not allowed: throws io::ConfigError (exit 2) with the time and the
/// limit it breaks.
FeasibilityReport CheckScenarioFeasibility(const io::Scenario& scenario, bool allow_infeasible);

/// The report as summary.json's "reference_feasibility" object.
nlohmann::json FeasibilityToJson(const FeasibilityReport& report);

/// Checks feasibility (above), flies, and writes the metrics and the feasibility report into the summary.
RunOutcome FlyScenario(const io::Scenario& scenario, bool allow_infeasible = false);

/// Writes timeseries.csv and summary.json of one run into an existing directory.
void WriteRunFiles(const std::filesystem::path& dir, const RunOutcome& outcome);

}  // namespace helitrack::app
