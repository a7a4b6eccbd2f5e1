#pragma once
// The comparison study: one scenario flown by each of several controllers (each file replaces the scenario's
// controller section), the flights kept whole. A plan over the study runner (helitrack/study/runner.hpp).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/study/runner.hpp"

namespace helitrack::study {

struct CompareSettings {
  std::string scenario_file;
  std::vector<std::string> controller_files;
  std::vector<std::string> overrides;  ///< "KEY=VALUE", applied to every flight
};

struct CompareEntry {
  std::string name;  ///< the file's stem, _2, _3 ... when repeated
  std::string file;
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

/// A metric as the comparison table shows it: "n/a" for none, yes/no for a flag, else `format` (fmt syntax).
std::string FormatCell(const nlohmann::json& value, const char* format = "{:.4f}");

/// Resolves every scenario (throws io::ConfigError before anything is flown), flies them on the runner and writes
/// out_dir (empty: results/compare_<scenario name>) whole or not at all: <controller>/timeseries.csv and
/// summary.json, comparison.json, comparison.md.
CompareReport RunCompareStudy(const CompareSettings& settings, const RunnerOptions& runner,
                              const std::filesystem::path& out_dir);

}  // namespace helitrack::study
