// `helitrack compare SCENARIO.yaml --controllers A.yaml B.yaml ...`: the same scenario flown by each controller
// (helitrack/study/compare.hpp); this file prints.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/study/compare.hpp"
#include "notes.hpp"
#include "progress.hpp"

namespace helitrack::app {

int RunCompare(const CompareCliOptions& o) {
  {  // Before flying: the work limits and the output folder (io::CheckOutputDirectory). Every controller's
     // reference limits are checked by the study before anything is flown.
    const study::CompareSettings settings{o.scenario_file, o.controller_files, o.overrides, o.allow_infeasible};
    if (!o.allow_large_work) study::CheckCompareWork(settings, io::kAllowLargeWorkFlag);
    std::vector<std::string> inputs;
    std::string name;
    for (const std::string& file : o.controller_files) {
      const io::Scenario s = io::LoadScenario(o.scenario_file, {o.overrides, file});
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
      study::RunCompareStudy({o.scenario_file, o.controller_files, o.overrides, o.allow_infeasible}, runner, o.out_dir);
  EndProgressLine(o.quiet);
  PrintNotes(report.notes);
  if (o.quiet) return report.any_failed ? kExitRunFailed : kExitOk;
  for (const study::CompareEntry& e : report.entries) {
    const nlohmann::json& m = e.outcome.summary["metrics"];
    const RunMetrics& r = e.outcome.record.metrics;
    fmt::print("{:<32} rms last 10 s {:.4f} m, max after gust {} ({} x the bound), recovery {}; "
               "a/b on limit {:.1f}/{:.1f} %, "
               "a/b travel {:.3f}/{:.3f} rad/s, T_M rms from trim {:.2f} N; reference {}{}\n",
               e.name, r.rms_pos_error_last10s_m, study::FormatCell(m["max_pos_error_after_gust_m"], "{:.4f} m"),
               study::FormatCell(m["gust_peak_ratio"], "{:.2f}"),
               study::FormatCell(m["recovery_time_s"], "{:.2f} s"), 100.0 * r.tilt_lon.on_limit_fraction,
               100.0 * r.tilt_lat.on_limit_fraction, r.tilt_lon.travel_per_s, r.tilt_lat.travel_per_s,
               r.thrust_main.rms_from_trim, e.feasibility.feasible ? "feasible" : "INFEASIBLE (flown)",
               r.failed ? "  FAILED" : "");
  }
  fmt::print("comparison: {}/comparison.md, {}/comparison.json (figures: /usr/bin/python3 tools/plot_compare.py {})\n",
             report.out_dir.string(), report.out_dir.string(), report.out_dir.string());
  return report.any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
