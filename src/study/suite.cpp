#include "helitrack/study/suite.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <optional>
#include <set>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/math/statistics.hpp"
#include "helitrack/study/feasibility.hpp"
#include "helitrack/study/metric_table.hpp"

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

// Median and worst (largest: every column is a cost) over the suite's scenarios for one controller; flights where
// the metric does not apply (n/a) are left out.
nlohmann::json Summary(const nlohmann::json& flights, const std::string& controller) {
  nlohmann::json summary = nlohmann::json::object();
  for (const MetricColumn& c : MetricColumns()) {
    std::vector<double> values;
    for (const auto& f : flights)
      if (f["controller"] == controller)
        if (const auto v = ColumnValue(f, c)) values.push_back(*v);
    if (values.empty()) {
      summary[c.pointer] = {{"median", nullptr}, {"worst", nullptr}, {"count", 0}};
    } else {
      summary[c.pointer] = {{"median", Quantile(values, 0.5)},
                            {"worst", *std::max_element(values.begin(), values.end())},
                            {"count", values.size()}};
    }
  }
  int failed = 0;
  for (const auto& f : flights)
    if (f["controller"] == controller && f["metrics"]["failed"].get<bool>()) ++failed;
  summary["failed_flights"] = failed;
  return summary;
}

std::string MarkdownTable(const nlohmann::json& flights, const std::vector<std::string>& controllers,
                          const nlohmann::json& summaries, const std::string& command) {
  std::string md = "# Scenario suite\n\n`" + command + "`\n\n| scenario | controller |" + ColumnHeaders() +
                   " failed |\n|---|---|" + ColumnRule() + "---|\n";
  for (const auto& f : flights) {
    md += fmt::format("| {} | {} |", f["scenario"].get<std::string>(), f["controller"].get<std::string>());
    md += ColumnCells(f);
    md += f["metrics"]["failed"].get<bool>() ? " yes |\n" : " no |\n";
  }
  for (const std::string& name : controllers) {
    for (const char* statistic : {"median", "worst"}) {
      md += fmt::format("| **{}** | {} |", statistic, name);
      for (const MetricColumn& c : MetricColumns()) {
        const nlohmann::json& s = summaries[name][c.pointer][statistic];
        md += fmt::format(" {} |", ColumnCell(s.is_null() ? std::nullopt : std::optional<double>(s.get<double>()), c));
      }
      const bool worst = statistic == std::string("worst");
      md += worst ? fmt::format(" {} failed |\n", summaries[name]["failed_flights"].get<int>()) : std::string(" |\n");
    }
  }
  md += "\nmedian: the quantile 0.5 with linear interpolation between order statistics; worst: the largest value. "
        "n/a: no gust in the scenario, or never recovered within it.\n";
  return md;
}

}  // namespace

SuitePlan SuitePlan::Prepare(const SuiteSettings& s) {
  if (!fs::is_directory(s.suite_dir)) throw io::ConfigError("suite '" + s.suite_dir + "': not a directory");
  if (s.controller_files.empty()) throw io::ConfigError("--controllers: give at least one controller file");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(s.suite_dir))
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw io::ConfigError("suite '" + s.suite_dir + "': no scenario files (*.yaml)");
  SuitePlan plan;
  plan.settings = s;
  std::set<std::string> used_controllers;
  for (const std::string& c : s.controller_files)
    plan.controller_names.push_back(UniqueName(fs::path(c).stem().string(), &used_controllers));
  std::set<std::string> used_scenarios;
  plan.input_files = s.controller_files;
  for (const fs::path& file : files) {
    const std::string scenario_name = UniqueName(file.stem().string(), &used_scenarios);
    for (std::size_t k = 0; k < s.controller_files.size(); ++k) {
      io::Scenario sc = io::LoadScenario(file.string(), {s.overrides, s.controller_files[k]});
      if (s.check_work_limits) io::CheckWorkLimits(sc);
      plan.input_files.insert(plan.input_files.end(), sc.input_files.begin(), sc.input_files.end());
      const FeasibilityReport feasibility = CheckScenarioFeasibility(sc, s.allow_infeasible);
      plan.flights.push_back({scenario_name, plan.controller_names[k], std::move(sc), feasibility});
    }
  }
  return plan;
}

fs::path SuiteDirectory(const SuitePlan& plan, const fs::path& out_dir) {
  return out_dir.empty() ? fs::path("results") / ("suite_" + fs::path(plan.settings.suite_dir).filename().string())
                         : out_dir;
}

SuiteRun RunSuiteStudy(const SuitePlan& plan, const SuiteRunOptions& options) {
  const std::vector<SuiteFlight>& flights = plan.flights;
  SuiteRun run;
  run.out_dir = io::NormalizeOutputPath(SuiteDirectory(plan, options.out_dir));
  // Checked and locked before anything is flown (a bad --out costs no flight); flown inside the staging folder so
  // that the time series of each flight are written there as it ends.
  io::StagedResultDirectory staged(SuiteDirectory(plan, options.out_dir), "suite", plan.input_files);
  std::vector<std::optional<FlightRecord>> records(flights.size());
  std::vector<std::size_t> todo(flights.size());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  RunnerOptions runner = options.runner;
  if (plan.settings.timeseries) {
    runner.after_flight = [&](const FlightOutcome& outcome) {
      const SuiteFlight& f = flights[outcome.record.index];
      FlightOutcome marked = outcome;
      marked.summary["reference_feasibility"] = FeasibilityToJson(f.feasibility);
      WriteFlightFiles(staged.path() / f.scenario_name / f.controller_name, marked);
    };
  }
  RunFlights([&](std::size_t i) { return Flight{flights[i].scenario, flights[i].scenario.vehicle}; }, todo, runner,
             [&](FlightOutcome&& outcome) { records[outcome.record.index] = outcome.record; });

  nlohmann::json entries = nlohmann::json::array();
  for (std::size_t i = 0; i < flights.size(); ++i) {
    const SuiteFlight& flight = flights[i];
    const FlightRecord& r = *records[i];
    // The record as the study runner writes it (metrics, timing, failure_reason), named and with its reference.
    nlohmann::json entry = FlightRecordToJson(r);
    entry.erase("flight");
    entry.update({{"scenario", flight.scenario_name},
                  {"controller", flight.controller_name},
                  {"scenario_file", flight.scenario.source_path},
                  {"reference_feasibility", FeasibilityToJson(flight.feasibility)}});
    entries.push_back(std::move(entry));
    run.any_failed = run.any_failed || r.metrics.failed;
  }
  nlohmann::json summaries = nlohmann::json::object();
  for (const std::string& name : plan.controller_names) summaries[name] = Summary(entries, name);
  run.suite = {{"suite_dir", plan.settings.suite_dir}, {"controllers", plan.settings.controller_files},
               {"controller_names", plan.controller_names}, {"overrides", plan.settings.overrides},
               {"flights", entries}, {"summary", summaries}};
  run.markdown = MarkdownTable(entries, plan.controller_names, summaries, options.command);
  io::WriteTextFile(staged.path() / "suite.json", run.suite.dump(2) + "\n");
  io::WriteTextFile(staged.path() / "suite.md", run.markdown);
  staged.Commit();
  return run;
}

}  // namespace helitrack::study
