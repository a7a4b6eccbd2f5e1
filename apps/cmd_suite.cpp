// `helitrack suite DIR --controllers A.yaml B.yaml`: every scenario of DIR flown by every controller, one table
// (helitrack/study/suite.hpp, docs/suite.md); this file prints.
#include <fmt/core.h>

#include <string>

#include "commands.hpp"
#include "helitrack/study/suite.hpp"
#include "progress.hpp"

namespace helitrack::app {

int RunSuite(const SuiteCliOptions& o) {
  study::SuiteSettings settings;
  settings.suite_dir = o.suite_dir;
  settings.controller_files = o.controller_files;
  settings.overrides = o.overrides;
  settings.allow_infeasible = o.allow_infeasible;
  settings.check_work_limits = !o.allow_large_work;
  settings.timeseries = o.timeseries;
  const study::SuitePlan plan = study::SuitePlan::Prepare(settings);  // every flight resolved and checked

  study::SuiteRunOptions options;
  options.runner.jobs = o.jobs;
  options.runner.progress = MakeProgressLine(o.quiet);
  options.out_dir = o.out_dir;
  options.command = "helitrack suite " + o.suite_dir + " --controllers";
  for (const std::string& c : o.controller_files) options.command += " " + c;
  for (const std::string& set : o.overrides) options.command += " --set " + set;
  const study::SuiteRun run = study::RunSuiteStudy(plan, options);
  EndProgressLine(o.quiet);
  if (!o.quiet) {
    for (const auto& f : run.suite["flights"]) {
      const auto& m = f["metrics"];
      fmt::print("{:<20} {:<32} rms {:.4f} m, max {:.3f} m{}\n", f["scenario"].get<std::string>(),
                 f["controller"].get<std::string>(), m["rms_pos_error_m"].get<double>(),
                 m["max_pos_error_m"].get<double>(), m["failed"].get<bool>() ? "  FAILED" : "");
    }
    const std::string out = run.out_dir.string();
    fmt::print("suite: {}/suite.md, {}/suite.json (figures: /usr/bin/python3 tools/plot_suite.py {})\n", out, out, out);
  }
  return run.any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
