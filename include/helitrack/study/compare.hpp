#pragma once
// The comparison study: one scenario flown by each of several controllers (each file replaces the scenario's
// controller section), the flights kept whole. A plan over the study runner (helitrack/study/runner.hpp).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/study/metric_table.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::study {

struct CompareSettings {
  std::string scenario_file;
  std::vector<std::string> controller_files;
  std::vector<std::string> overrides;  ///< "KEY=VALUE", applied to every flight
  bool allow_infeasible = false;       ///< fly a reference outside a controller's limits (marked), not refuse it
};

struct CompareEntry {
  std::string name;  ///< the file's stem, _2, _3 ... when repeated
  std::string file;
  FeasibilityReport feasibility;  ///< the reference against this controller's limits (study/feasibility.hpp)
  FlightOutcome outcome;
};

struct CompareReport {
  std::string scenario_name;
  std::vector<CompareEntry> entries;  ///< in the order of the controller files
  nlohmann::json comparison;          ///< comparison.json
  std::string table;                  ///< comparison.md
  std::vector<std::string> notes;     ///< the scenarios' io::Scenario::notes, for the user
  std::filesystem::path out_dir;
  bool any_failed = false;
};

/// The work limits of io/work_limits.hpp for every flight of the comparison, before anything flies: ConfigError
/// naming the key and `lift` (what lifts the limits: the CLI's flag or Python's argument).
void CheckCompareWork(const CompareSettings& settings, const std::string& lift);

/// Resolves every scenario and checks its reference against the controller's limits (throws io::ConfigError before
/// anything is flown), flies them on the runner and writes out_dir (empty: results/compare_<scenario name>) whole or
/// not at all: <controller>/timeseries.csv and summary.json, comparison.json, comparison.md. Each controller's
/// entry and summary.json carry its reference_feasibility; the table has the columns of MetricColumns() (the
/// suite's: tracking error and the input cost), then the thrust ranges, the feasibility and the step time.
CompareReport RunCompareStudy(const CompareSettings& settings, const RunnerOptions& runner,
                              const std::filesystem::path& out_dir);

}  // namespace helitrack::study
