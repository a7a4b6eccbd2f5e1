#pragma once
// The scenario suite (docs/suite.md): every scenario file of a folder flown with every controller, one table. A
// plan over the study runner (helitrack/study/runner.hpp): the flights are (scenario, controller) pairs, resolved
// and their references checked before anything is flown; the results do not depend on the number of threads.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::study {

struct SuiteSettings {
  std::string suite_dir;                      ///< a folder of scenario files (*.yaml), flown in name order
  std::vector<std::string> controller_files;  ///< each replaces every scenario's controller section
  std::vector<std::string> overrides;         ///< KEY=VALUE, applied to every flight
  bool allow_infeasible = false;              ///< fly references beyond a controller's limits (marked)
  bool check_work_limits = true;              ///< io::CheckWorkLimits on every flight (false: --allow-large-work)
  bool timeseries = false;                    ///< also write each flight's files under <scenario>/<controller>/
};

struct SuiteFlight {
  std::string scenario_name;    ///< the file's stem (_2, _3 ... when repeated)
  std::string controller_name;  ///< the controller file's stem (the same rule)
  io::Scenario scenario;        ///< resolved, with the controller in place
  FeasibilityReport feasibility;
};

/// A resolved suite: every flight loaded and checked, nothing flown. Flight index = scenario * controllers +
/// controller.
struct SuitePlan {
  /// Throws io::ConfigError naming the folder, file or key (not a folder, no scenario files, a bad setting, a
  /// reference beyond a controller's limits without allow_infeasible, work beyond the limits).
  static SuitePlan Prepare(const SuiteSettings& settings);

  SuiteSettings settings;
  std::vector<SuiteFlight> flights;
  std::vector<std::string> controller_names;
  std::vector<std::string> input_files;  ///< every file read (the result folder may not hold them)
};

struct SuiteRunOptions {
  RunnerOptions runner;
  std::filesystem::path out_dir;  ///< empty: results/suite_<folder name>
  std::string command;            ///< shown at the top of suite.md
};

struct SuiteRun {
  nlohmann::json suite;    ///< suite.json: settings, every flight's entry, per controller median and worst
  std::string markdown;    ///< suite.md
  std::filesystem::path out_dir;
  bool any_failed = false;
};

/// The folder a suite writes: out_dir, or results/suite_<folder name> when it is empty.
std::filesystem::path SuiteDirectory(const SuitePlan& plan, const std::filesystem::path& out_dir);

/// Flies the plan and writes suite.json and suite.md (and, with settings.timeseries, every flight's files) as one
/// result folder, whole or not at all (io::StagedResultDirectory, checked and locked before any flight).
SuiteRun RunSuiteStudy(const SuitePlan& plan, const SuiteRunOptions& options);

}  // namespace helitrack::study
