#include "helitrack/study/compare.hpp"

#include <fmt/core.h>

#include <fstream>
#include <set>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/study/feasibility.hpp"

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

std::string MarkdownTable(const std::string& scenario, const nlohmann::json& entries) {
  std::string md = fmt::format("# Comparison on `{}`\n\n", scenario);
  md += "| controller |" + ColumnHeaders() +
        " T_M range [N] | T_T range [N] | reference feasible | inputs within limits | step p50 [us] | failed |\n";
  md += "|---|" + ColumnRule() + "---|---|---|---|---|---|\n";
  for (const auto& e : entries) {
    const nlohmann::json& m = e["metrics"];
    const bool feasible = e["reference_feasibility"]["feasible"].get<bool>();
    md += fmt::format("| {} |{} {:.2f} .. {:.2f} | {:.2f} .. {:.2f} | {} | {} | {:.2f} | {} |\n",
                      e["name"].get<std::string>(), ColumnCells(e), m["T_M_min_N"].get<double>(),
                      m["T_M_max_N"].get<double>(), m["T_T_min_N"].get<double>(), m["T_T_max_N"].get<double>(),
                      feasible ? "yes" : "no (flown)", FormatCell(m["inputs_within_limits"]),
                      e["timing"]["controller_step_us_p50"].get<double>(), FormatCell(m["failed"]));
  }
  md += "\nn/a: no gust in the scenario, or never recovered within it. Travel: total variation of the input per second "
        "(servo wear); on limit: fraction of the samples on the input's limit.\n";
  return md;
}

}  // namespace

void CheckCompareWork(const CompareSettings& settings, const std::string& lift) {
  for (const std::string& file : settings.controller_files)
    io::CheckWorkLimits(io::LoadScenario(settings.scenario_file, {settings.overrides, file}), lift);
}

CompareReport RunCompareStudy(const CompareSettings& o, const RunnerOptions& runner_options,
                              const fs::path& out_dir) {
  // Resolve every scenario first: bad input is reported before anything is flown or written.
  std::vector<io::Scenario> scenarios;
  CompareReport report;
  std::set<std::string> used;
  for (const std::string& file : o.controller_files) {
    scenarios.push_back(io::LoadScenario(o.scenario_file, {o.overrides, file}));
    report.notes.insert(report.notes.end(), scenarios.back().notes.begin(), scenarios.back().notes.end());
    const std::string name = UniqueName(fs::path(file).stem().string(), &used);
    // The reference against this controller's limits, before anything is flown.
    report.entries.push_back(
        CompareEntry{name, file, CheckScenarioFeasibility(scenarios.back(), o.allow_infeasible), {}});
  }
  if (scenarios.empty()) throw io::ConfigError("--controllers: give at least one controller file");
  report.scenario_name = scenarios.front().name;
  report.out_dir = out_dir.empty() ? fs::path("results") / ("compare_" + report.scenario_name) : out_dir;

  std::vector<std::size_t> todo(scenarios.size());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  RunnerOptions runner = runner_options;
  runner.keep_results = true;  // a comparison keeps every flight whole (few flights)
  RunFlights([&](std::size_t i) { return Flight{scenarios[i], scenarios[i].vehicle}; }, todo, runner,
             [&](FlightOutcome&& outcome) {
               CompareEntry& entry = report.entries[outcome.record.index];
               entry.outcome = std::move(outcome);
               entry.outcome.summary["reference_feasibility"] = FeasibilityToJson(entry.feasibility);
             });

  nlohmann::json entries = nlohmann::json::array();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const FlightOutcome& r = report.entries[i].outcome;
    entries.push_back({{"name", report.entries[i].name},
                       {"file", report.entries[i].file},
                       {"controller", scenarios[i].resolved["controller"]},
                       {"metrics", r.summary["metrics"]},
                       {"timing", r.summary["timing"]},
                       {"reference_feasibility", r.summary["reference_feasibility"]},
                       {"failure_reason", r.record.failure_reason}});
    report.any_failed = report.any_failed || r.record.metrics.failed;
  }
  report.comparison = {{"scenario", report.scenario_name}, {"scenario_file", o.scenario_file},
                       {"overrides", o.overrides}, {"controllers", entries}};
  report.table = MarkdownTable(report.scenario_name, entries);
  std::vector<std::string> inputs;
  for (const io::Scenario& s : scenarios) inputs.insert(inputs.end(), s.input_files.begin(), s.input_files.end());
  io::WriteDirectoryAtomically(
      report.out_dir,
      [&](const fs::path& dir) {
        for (const CompareEntry& e : report.entries) WriteFlightFiles(dir / e.name, e.outcome);
        io::WriteTextFile(dir / "comparison.json", report.comparison.dump(2) + "\n");
        io::WriteTextFile(dir / "comparison.md", report.table);
      },
      "compare", inputs);
  return report;
}

}  // namespace helitrack::study
