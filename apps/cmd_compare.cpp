// `helitrack compare SCENARIO.yaml --controllers A.yaml B.yaml ...`: the same scenario flown by each controller
// (helitrack/study/compare.hpp); this file prints.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "feasibility.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/study/compare.hpp"
#include "notes.hpp"
#include "progress.hpp"

namespace helitrack::app {

int RunCompare(const CompareCliOptions& o) {
  {  // Before flying: the work limits and the output folder (io::CheckOutputDirectory).
    std::vector<std::string> inputs;
    std::string name;
    for (const std::string& file : o.controller_files) {
      const io::Scenario s = io::LoadScenario(o.scenario_file, {o.overrides, file});
      if (!o.allow_large_work) io::CheckWorkLimits(s);
      // Every controller's reference limits before anything is flown.
      CheckScenarioFeasibility(s, o.allow_infeasible);
      inputs.insert(inputs.end(), s.input_files.begin(), s.input_files.end());
      name = s.name;
    }
    if (!o.controller_files.empty()) {
      io::CheckOutputDirectory(o.out_dir.empty() ? std::filesystem::path("results") / ("compare_" + name)
                                                 : std::filesystem::path(o.out_dir),
                               inputs);
    }
  }
  study::RunnerOptions runner;
  runner.jobs = o.jobs;
  runner.progress = MakeProgressLine(o.quiet);
  const study::CompareReport report =
      study::RunCompareStudy({o.scenario_file, o.controller_files, o.overrides}, runner, o.out_dir);
  EndProgressLine(o.quiet);
  PrintNotes(report.notes);
  if (o.quiet) return report.any_failed ? kExitRunFailed : kExitOk;
  for (const study::CompareEntry& e : report.entries) {
    const nlohmann::json& m = e.outcome.summary["metrics"];
    fmt::print("{:<32} rms last 10 s {:.4f} m, max after gust {}, recovery {}{}\n", e.name,
               e.outcome.record.metrics.rms_pos_error_last10s_m, study::FormatCell(m["max_pos_error_after_gust_m"]),
               study::FormatCell(m["recovery_time_s"], "{:.2f} s"), e.outcome.record.metrics.failed ? "  FAILED" : "");
  }
  fmt::print("comparison: {}/comparison.md, {}/comparison.json (figures: /usr/bin/python3 tools/plot_compare.py {})\n",
             report.out_dir.string(), report.out_dir.string(), report.out_dir.string());
  return report.any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
