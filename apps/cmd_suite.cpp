// `helitrack suite DIR --controllers A.yaml B.yaml`: every scenario of DIR flown by every controller, one table.
// The flights are a list of (scenario, controller) pairs flown by the study runner (helitrack/study/runner.hpp,
// --jobs); the results do not depend on the number of threads.
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/math/statistics.hpp"
#include "feasibility.hpp"
#include "helitrack/study/runner.hpp"
#include "progress.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

struct SuiteFlight {
  std::string scenario_name;
  std::string controller_name;
  io::Scenario scenario;  // resolved, with the controller in place
  FeasibilityReport feasibility;
};

// The table's columns: name, unit scale, JSON pointer into a flight entry.
struct Column {
  const char* header;
  const char* pointer;
  double scale;
  const char* format;
};

const std::vector<Column> kColumns = {
    {"rms error [m]", "/metrics/rms_pos_error_m", 1.0, "{:.4f}"},
    {"rms last 10 s [m]", "/metrics/rms_pos_error_last10s_m", 1.0, "{:.4f}"},
    {"max error [m]", "/metrics/max_pos_error_m", 1.0, "{:.3f}"},
    {"max after gust [m]", "/metrics/max_pos_error_after_gust_m", 1.0, "{:.3f}"},
    {"recovery [s]", "/metrics/recovery_time_s", 1.0, "{:.2f}"},
    {"saturated [%]", "/metrics/saturated_fraction", 100.0, "{:.1f}"},
    {"T_M rms from trim [N]", "/metrics/input_cost/T_M/rms_from_trim_N", 1.0, "{:.2f}"},
    {"T_M travel [N/s]", "/metrics/input_cost/T_M/travel_N_per_s", 1.0, "{:.1f}"},
    {"T_T travel [N/s]", "/metrics/input_cost/T_T/travel_N_per_s", 1.0, "{:.1f}"},
    {"a travel [rad/s]", "/metrics/input_cost/a/travel_rad_per_s", 1.0, "{:.3f}"},
    {"b travel [rad/s]", "/metrics/input_cost/b/travel_rad_per_s", 1.0, "{:.3f}"},
    {"a on limit [%]", "/metrics/input_cost/a/on_limit_fraction", 100.0, "{:.1f}"},
    {"b on limit [%]", "/metrics/input_cost/b/on_limit_fraction", 100.0, "{:.1f}"},
    {"T_T on limit [%]", "/metrics/input_cost/T_T/on_limit_fraction", 100.0, "{:.1f}"},
};

std::optional<double> Value(const nlohmann::json& entry, const Column& c) {
  const nlohmann::json::json_pointer pointer(c.pointer);
  if (!entry.contains(pointer) || entry.at(pointer).is_null()) return std::nullopt;
  return c.scale * entry.at(pointer).get<double>();
}

std::string Cell(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("n/a");
}

// Median and worst (largest: every column is a cost) over the suite's scenarios for one controller; flights where the
// metric does not apply (n/a) are left out.
nlohmann::json Summary(const nlohmann::json& flights, const std::string& controller) {
  nlohmann::json summary = nlohmann::json::object();
  for (const Column& c : kColumns) {
    std::vector<double> values;
    for (const auto& f : flights)
      if (f["controller"] == controller)
        if (const auto v = Value(f, c)) values.push_back(*v);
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
  std::string md = "# Scenario suite\n\n`" + command + "`\n\n| scenario | controller |";
  std::string rule = "|---|---|";
  for (const Column& c : kColumns) {
    md += fmt::format(" {} |", c.header);
    rule += "---|";
  }
  md += " failed |\n" + rule + "---|\n";
  for (const auto& f : flights) {
    md += fmt::format("| {} | {} |", f["scenario"].get<std::string>(), f["controller"].get<std::string>());
    for (const Column& c : kColumns) md += fmt::format(" {} |", Cell(Value(f, c), c.format));
    md += f["metrics"]["failed"].get<bool>() ? " yes |\n" : " no |\n";
  }
  for (const std::string& name : controllers) {
    for (const char* statistic : {"median", "worst"}) {
      md += fmt::format("| **{}** | {} |", statistic, name);
      for (const Column& c : kColumns) {
        const nlohmann::json& s = summaries[name][c.pointer][statistic];
        const std::string cell = s.is_null() ? std::string("n/a") : fmt::format(fmt::runtime(c.format), s.get<double>());
        md += fmt::format(" {} |", cell);
      }
      const bool worst = statistic == std::string("worst");
      md += worst ? fmt::format(" {} failed |\n", summaries[name]["failed_flights"].get<int>()) : std::string(" |\n");
    }
  }
  md += "\nmedian: the quantile 0.5 with linear interpolation between order statistics; worst: the largest value. "
        "n/a: no gust in the scenario, or never recovered within it.\n";
  return md;
}

std::string UniqueName(const std::string& stem, std::set<std::string>* used) {
  std::string name = stem;
  for (int k = 2; used->count(name); ++k) name = stem + "_" + std::to_string(k);
  used->insert(name);
  return name;
}

}  // namespace

int RunSuite(const SuiteCliOptions& o) {
  if (!fs::is_directory(o.suite_dir)) throw io::ConfigError("suite '" + o.suite_dir + "': not a directory");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(o.suite_dir))
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw io::ConfigError("suite '" + o.suite_dir + "': no scenario files (*.yaml)");

  // Resolve every flight (and check every reference) before anything is flown or written.
  std::vector<SuiteFlight> flights;
  std::vector<std::string> controller_names;
  std::set<std::string> used_controllers;
  for (const std::string& c : o.controller_files) controller_names.push_back(UniqueName(fs::path(c).stem().string(), &used_controllers));
  std::set<std::string> used_scenarios;
  std::vector<std::string> inputs = o.controller_files;
  for (const fs::path& file : files) {
    const std::string scenario_name = UniqueName(file.stem().string(), &used_scenarios);
    for (std::size_t k = 0; k < o.controller_files.size(); ++k) {
      io::Scenario sc = io::LoadScenario(file.string(), {o.overrides, o.controller_files[k]});
      if (!o.allow_large_work) io::CheckWorkLimits(sc);
      inputs.insert(inputs.end(), sc.input_files.begin(), sc.input_files.end());
      const FeasibilityReport feasibility = CheckScenarioFeasibility(sc, o.allow_infeasible);
      flights.push_back({scenario_name, controller_names[k], std::move(sc), feasibility});
    }
  }
  const fs::path out = o.out_dir.empty() ? fs::path("results") / ("suite_" + fs::path(o.suite_dir).filename().string())
                                         : fs::path(o.out_dir);

  // Flown inside the staging folder so that --timeseries writes each flight there as it ends.
  std::vector<std::optional<study::FlightRecord>> records(flights.size());
  std::vector<std::size_t> todo(flights.size());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  const auto fly = [&](const fs::path& dir) {
    study::RunnerOptions runner;
    runner.jobs = o.jobs;
    runner.progress = MakeProgressLine(o.quiet);
    if (o.timeseries)
      runner.after_flight = [&](const study::FlightOutcome& outcome) {
        const SuiteFlight& f = flights[outcome.record.index];
        study::FlightOutcome marked = outcome;
        marked.summary["reference_feasibility"] = FeasibilityToJson(f.feasibility);
        study::WriteFlightFiles(dir / f.scenario_name / f.controller_name, marked);
      };
    study::RunFlights([&](std::size_t i) { return study::Flight{flights[i].scenario, flights[i].scenario.vehicle}; },
                      todo, runner, [&](study::FlightOutcome&& outcome) { records[outcome.record.index] = outcome.record; });
    EndProgressLine(o.quiet);
  };

  nlohmann::json entries = nlohmann::json::array();
  bool any_failed = false;
  const auto tabulate = [&] {
    for (std::size_t i = 0; i < flights.size(); ++i) {
      const SuiteFlight& flight = flights[i];
      const study::FlightRecord& r = *records[i];
      const RunMetrics& m = r.metrics;
      entries.push_back({{"scenario", flight.scenario_name},
                         {"controller", flight.controller_name},
                         {"scenario_file", flight.scenario.source_path},
                         {"metrics", io::MetricsToJson(m)},
                         {"timing",
                          {{"controller_step_us_p50", m.controller_step_us_p50},
                           {"controller_step_us_p99", m.controller_step_us_p99},
                           {"wall_s", m.wall_s},
                           {"realtime_factor", m.realtime_factor}}},
                         {"reference_feasibility", FeasibilityToJson(flight.feasibility)},
                         {"failure_reason", r.failure_reason}});
      any_failed = any_failed || m.failed;
      if (!o.quiet)
        fmt::print("{:<20} {:<32} rms {:.4f} m, max {:.3f} m{}\n", flight.scenario_name, flight.controller_name,
                   m.rms_pos_error_m, m.max_pos_error_m, m.failed ? "  FAILED" : "");
    }
  };
  std::string command = "helitrack suite " + o.suite_dir + " --controllers";
  for (const std::string& c : o.controller_files) command += " " + c;
  for (const std::string& set : o.overrides) command += " --set " + set;
  // Checked and locked before anything is flown: a bad --out costs no flight.
  io::WriteDirectoryAtomically(out, [&](const fs::path& dir) {
    fly(dir);
    tabulate();
    nlohmann::json summaries = nlohmann::json::object();
    for (const std::string& name : controller_names) summaries[name] = Summary(entries, name);
    const nlohmann::json suite = {{"suite_dir", o.suite_dir},         {"controllers", o.controller_files},
                                  {"controller_names", controller_names}, {"overrides", o.overrides},
                                  {"flights", entries},               {"summary", summaries}};
    io::WriteTextFile(dir / "suite.json", suite.dump(2) + "\n");
    io::WriteTextFile(dir / "suite.md", MarkdownTable(entries, controller_names, summaries, command));
  }, "suite", inputs);
  if (!o.quiet)
    fmt::print("suite: {}/suite.md, {}/suite.json (figures: /usr/bin/python3 tools/plot_suite.py {})\n", out.string(),
               out.string(), out.string());
  return any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
