// `helitrack compare SCENARIO.yaml --controllers A.yaml B.yaml ...`: the same scenario flown by each controller.
#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "run_common.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

std::string Cell(const nlohmann::json& v, const char* format = "{:.4f}") {
  if (v.is_null()) return "n/a";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return fmt::format(fmt::runtime(format), v.get<double>());
}

std::string MarkdownTable(const std::string& scenario, const nlohmann::json& entries) {
  std::string md = fmt::format("# Comparison on `{}`\n\n", scenario);
  md += "| controller | rms error last 10 s [m] | max error after gust [m] | recovery to 0.1 m [s] | rms error [m] | "
        "max error [m] | max abs a [rad] | max abs b [rad] | T_M range [N] | T_T range [N] | saturated [%] | "
        "inputs within limits | step p50 [us] | failed |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& e : entries) {
    const nlohmann::json& m = e["metrics"];
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {:.2f} .. {:.2f} | {:.2f} .. {:.2f} | {:.1f} | {} | {:.2f} | {} |\n",
                      e["name"].get<std::string>(), Cell(m["rms_pos_error_last10s_m"]),
                      Cell(m["max_pos_error_after_gust_m"]), Cell(m["recovery_time_s"], "{:.2f}"),
                      Cell(m["rms_pos_error_m"]), Cell(m["max_pos_error_m"]), Cell(m["max_abs_a_rad"]),
                      Cell(m["max_abs_b_rad"]), m["T_M_min_N"].get<double>(), m["T_M_max_N"].get<double>(),
                      m["T_T_min_N"].get<double>(), m["T_T_max_N"].get<double>(),
                      100.0 * m["saturated_fraction"].get<double>(), Cell(m["inputs_within_limits"]),
                      e["timing"]["controller_step_us_p50"].get<double>(), Cell(m["failed"]));
  }
  return md;
}

}  // namespace

int RunCompare(const CompareCliOptions& o) {
  // Resolve every scenario first: bad input is reported before anything is flown or written.
  std::vector<io::Scenario> scenarios;
  std::vector<std::string> names;
  std::set<std::string> used;
  for (const std::string& file : o.controller_files) {
    scenarios.push_back(io::LoadScenario(o.scenario_file, {o.overrides, file}));
    std::string name = fs::path(file).stem().string();
    for (int k = 2; used.count(name); ++k) name = fs::path(file).stem().string() + "_" + std::to_string(k);
    used.insert(name);
    names.push_back(name);
  }
  for (const io::Scenario& sc : scenarios) CheckScenarioFeasibility(sc, o.allow_infeasible);
  const std::string scenario_name = scenarios.front().name;
  const fs::path out = o.out_dir.empty() ? fs::path("results") / ("compare_" + scenario_name) : fs::path(o.out_dir);

  std::vector<RunOutcome> outcomes;
  nlohmann::json entries = nlohmann::json::array();
  bool any_failed = false;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    outcomes.push_back(FlyScenario(scenarios[i], o.allow_infeasible));
    const RunOutcome& r = outcomes.back();
    entries.push_back({{"name", names[i]},
                       {"file", o.controller_files[i]},
                       {"controller", scenarios[i].resolved["controller"]},
                       {"metrics", r.summary["metrics"]},
                       {"timing", r.summary["timing"]},
                       {"failure_reason", r.result.failure_reason}});
    any_failed = any_failed || r.metrics.failed;
    fmt::print("{:<32} rms last 10 s {:.4f} m, max after gust {}, recovery {}{}\n", names[i],
               r.metrics.rms_pos_error_last10s_m, Cell(r.summary["metrics"]["max_pos_error_after_gust_m"]),
               Cell(r.summary["metrics"]["recovery_time_s"], "{:.2f} s"), r.metrics.failed ? "  FAILED" : "");
  }
  nlohmann::json comparison = {{"scenario", scenario_name}, {"scenario_file", o.scenario_file},
                               {"overrides", o.overrides}, {"controllers", entries}};
  const std::string table = MarkdownTable(scenario_name, entries);
  io::WriteDirectoryAtomically(out, [&](const fs::path& dir) {
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      fs::create_directories(dir / names[i]);
      WriteRunFiles(dir / names[i], outcomes[i]);
    }
    std::ofstream(dir / "comparison.json") << comparison.dump(2) << "\n";
    std::ofstream md(dir / "comparison.md");
    md << table;
    md.close();
    if (!md) throw std::runtime_error("cannot write comparison.md");
  });
  fmt::print("comparison: {}/comparison.md, {}/comparison.json (figures: /usr/bin/python3 tools/plot_compare.py {})\n",
             out.string(), out.string(), out.string());
  return any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
