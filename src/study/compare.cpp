#include "helitrack/study/compare.hpp"

#include <fmt/core.h>

#include <fstream>
#include <set>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::study {
namespace {

namespace fs = std::filesystem;

std::string MarkdownTable(const std::string& scenario, const nlohmann::json& entries) {
  std::string md = fmt::format("# Comparison on `{}`\n\n", scenario);
  md += "| controller | rms error last 10 s [m] | max error after gust [m] | recovery to 0.1 m [s] | rms error [m] | "
        "max error [m] | max abs a [rad] | max abs b [rad] | T_M range [N] | T_T range [N] | saturated [%] | "
        "inputs within limits | step p50 [us] | failed |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& e : entries) {
    const nlohmann::json& m = e["metrics"];
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {:.2f} .. {:.2f} | {:.2f} .. {:.2f} | {:.1f} | {} | {:.2f} | {} |\n",
                      e["name"].get<std::string>(), FormatCell(m["rms_pos_error_last10s_m"]),
                      FormatCell(m["max_pos_error_after_gust_m"]), FormatCell(m["recovery_time_s"], "{:.2f}"),
                      FormatCell(m["rms_pos_error_m"]), FormatCell(m["max_pos_error_m"]),
                      FormatCell(m["max_abs_a_rad"]), FormatCell(m["max_abs_b_rad"]), m["T_M_min_N"].get<double>(),
                      m["T_M_max_N"].get<double>(), m["T_T_min_N"].get<double>(), m["T_T_max_N"].get<double>(),
                      100.0 * m["saturated_fraction"].get<double>(), FormatCell(m["inputs_within_limits"]),
                      e["timing"]["controller_step_us_p50"].get<double>(), FormatCell(m["failed"]));
  }
  return md;
}

}  // namespace

std::string FormatCell(const nlohmann::json& v, const char* format) {
  if (v.is_null()) return "n/a";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return fmt::format(fmt::runtime(format), v.get<double>());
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
    std::string name = fs::path(file).stem().string();
    for (int k = 2; used.count(name); ++k) name = fs::path(file).stem().string() + "_" + std::to_string(k);
    used.insert(name);
    report.entries.push_back(CompareEntry{name, file, {}});
  }
  if (scenarios.empty()) throw io::ConfigError("--controllers: give at least one controller file");
  report.scenario_name = scenarios.front().name;
  report.out_dir = out_dir.empty() ? fs::path("results") / ("compare_" + report.scenario_name) : out_dir;

  std::vector<std::size_t> todo(scenarios.size());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  RunnerOptions runner = runner_options;
  runner.keep_results = true;  // a comparison keeps every flight whole (few flights)
  RunFlights([&](std::size_t i) { return Flight{scenarios[i], scenarios[i].vehicle}; }, todo, runner,
             [&](FlightOutcome&& outcome) { report.entries[outcome.record.index].outcome = std::move(outcome); });

  nlohmann::json entries = nlohmann::json::array();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const FlightOutcome& r = report.entries[i].outcome;
    entries.push_back({{"name", report.entries[i].name},
                       {"file", report.entries[i].file},
                       {"controller", scenarios[i].resolved["controller"]},
                       {"metrics", r.summary["metrics"]},
                       {"timing", r.summary["timing"]},
                       {"failure_reason", r.record.failure_reason}});
    report.any_failed = report.any_failed || r.record.metrics.failed;
  }
  report.comparison = {{"scenario", report.scenario_name}, {"scenario_file", o.scenario_file},
                       {"overrides", o.overrides}, {"controllers", entries}};
  report.table = MarkdownTable(report.scenario_name, entries);
  io::WriteDirectoryAtomically(report.out_dir, [&](const fs::path& dir) {
    for (const CompareEntry& e : report.entries) WriteFlightFiles(dir / e.name, e.outcome);
    std::ofstream json(dir / "comparison.json", std::ios::binary);
    json << report.comparison.dump(2) << "\n";
    json.close();
    std::ofstream md(dir / "comparison.md", std::ios::binary);
    md << report.table;
    md.close();
    if (!json || !md) throw std::runtime_error("cannot write comparison.json or comparison.md");
  });
  return report;
}

}  // namespace helitrack::study
