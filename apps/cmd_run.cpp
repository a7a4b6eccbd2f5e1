// `helitrack run SCENARIO.yaml`: one closed-loop flight, results written whole or not at all.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "feasibility.hpp"
#include "notes.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::app {
namespace {

std::string Optional(const std::optional<double>& v, const char* unit) {
  return v ? fmt::format("{:.4f} {}", *v, unit) : std::string("n/a");
}

}  // namespace

int RunScenario(const RunCliOptions& o) {
  const io::Scenario scenario = io::LoadScenario(o.scenario_file, {o.overrides, ""});
  PrintNotes(scenario.notes);
  const std::filesystem::path out =
      o.out_dir.empty() ? std::filesystem::path("results") / scenario.name : std::filesystem::path(o.out_dir);
  const FeasibilityReport feasibility = CheckScenarioFeasibility(scenario, o.allow_infeasible);
  study::FlightOutcome outcome = study::FlyFlight({scenario, scenario.vehicle}, 0, /*keep_result=*/true);
  outcome.summary["reference_feasibility"] = FeasibilityToJson(feasibility);
  const SimulationResult& result = *outcome.result;
  const RunMetrics& metrics = outcome.record.metrics;
  io::WriteDirectoryAtomically(out, [&](const std::filesystem::path& dir) { study::WriteFlightFiles(dir, outcome); });
  if (!o.quiet) {
    fmt::print("{}: {} s simulated in {:.3f} s (x{:.0f} real time), {} samples\n", scenario.name,
               scenario.simulation.duration_s, metrics.wall_s, metrics.realtime_factor, result.samples.size());
    fmt::print("  rms position error          {:.4f} m (last 10 s: {:.4f} m), max {:.4f} m\n", metrics.rms_pos_error_m,
               metrics.rms_pos_error_last10s_m, metrics.max_pos_error_m);
    fmt::print("  max error after gust onset  {}, recovery to 0.1 m in {}\n",
               Optional(metrics.max_pos_error_after_gust_m, "m"), Optional(metrics.recovery_time_s, "s"));
    fmt::print("  inputs: T_M [{:.2f}, {:.2f}] N, T_T [{:.2f}, {:.2f}] N, |a| <= {:.4f}, |b| <= {:.4f} rad; "
               "saturated {:.1f} %\n",
               metrics.T_M_min_N, metrics.T_M_max_N, metrics.T_T_min_N, metrics.T_T_max_N, metrics.max_abs_a_rad,
               metrics.max_abs_b_rad, 100.0 * metrics.saturated_fraction);
    fmt::print("  controller step p50 {:.2f} us, p99 {:.2f} us\n", metrics.controller_step_us_p50,
               metrics.controller_step_us_p99);
    fmt::print("  results: {}/timeseries.csv, {}/summary.json\n", out.string(), out.string());
  }
  if (metrics.failed) {
    fmt::print(stderr, "helitrack: run failed: {}\n",
               result.failure_reason.empty() ? std::string("non-finite values") : result.failure_reason);
    return kExitRunFailed;
  }
  return kExitOk;
}

}  // namespace helitrack::app
