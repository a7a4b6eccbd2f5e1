// `helitrack run SCENARIO.yaml`: one closed-loop flight, results written whole or not at all.
#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/study/feasibility.hpp"
#include "notes.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/run_report.hpp"
#include "report_assets.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/sensor_log_csv.hpp"
#include "helitrack/sim/sensor_log.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::app {
namespace {

std::string Optional(const std::optional<double>& v, const char* unit) {
  return v ? fmt::format("{:.4f} {}", *v, unit) : std::string("n/a");
}

struct StreamedFlight {
  SimulationResult result;  ///< without samples: they went to the file
  RunMetrics metrics;
  nlohmann::json summary;
};

// The flight with every sample written to `timeseries` as it is logged and none kept: memory stays flat however
// long the flight (SimulateOptions::keep_samples = false, MetricsAccumulator).
StreamedFlight FlyStreaming(const io::Scenario& scenario, io::TimeseriesCsvWriter* timeseries, SensorLog* log) {
  MetricsAccumulator metrics(scenario.vehicle, scenario.simulation);
  metrics.SetControllerLimits(scenario.controller.ReferenceLimits());
  SimulateOptions options;
  options.keep_samples = false;
  options.on_sample = [&](const SimulationSample& sample) {
    metrics.Add(sample);
    timeseries->Append(sample);
  };
  StreamedFlight flight;
  flight.result = log != nullptr ? io::FlyScenarioLogged(scenario, options, log) : io::FlyScenario(scenario, options);
  flight.metrics = metrics.Finish(flight.result);
  flight.summary = io::MakeSummary(scenario.resolved, flight.metrics, flight.result);
  return flight;
}

}  // namespace

int RunScenario(const RunCliOptions& o) {
  const io::Scenario scenario = io::LoadScenario(o.scenario_file, {o.overrides, ""});
  if (o.sensor_log && !scenario.simulation.sensing.Active())  // before anything is written
    throw io::ConfigError("run --sensor-log: the scenario has no sensors and estimator (perfect feedback records "
                          "no sensors); set sensors.profile and estimator.type");
  PrintNotes(scenario.notes);
  const std::filesystem::path out =
      o.out_dir.empty() ? std::filesystem::path("results") / scenario.name : std::filesystem::path(o.out_dir);
  if (!o.allow_large_work) io::CheckWorkLimits(scenario);
  if (o.report && !ReportAssetsAvailable())  // before flying: nothing is flown for a report that cannot be written
    throw io::OutputError("run --report: this helitrack was built without the report's libraries (" +
                          std::string(ReportAssetsMissing()) + "); nothing was flown");
  const FeasibilityReport feasibility = study::CheckScenarioFeasibility(scenario, o.allow_infeasible);
  // The output folder is checked and locked before flying: a bad --out costs no flight.
  io::StagedResultDirectory staged(out, "run", scenario.input_files);
  // Streamed: memory stays flat. The estimator columns when sensing is active.
  io::TimeseriesCsvWriter timeseries(staged.path() / "timeseries.csv", scenario.simulation.sensing.Active());
  SensorLog sensor_log;
  StreamedFlight flight = FlyStreaming(scenario, &timeseries, o.sensor_log ? &sensor_log : nullptr);
  timeseries.Close();
  if (o.sensor_log) {
    std::filesystem::create_directory(staged.path() / "sensor_log");
    io::WriteSensorLog(staged.path() / "sensor_log", sensor_log);
  }
  flight.summary["reference_feasibility"] = study::FeasibilityToJson(feasibility);
  io::WriteTextFile(staged.path() / "summary.json", flight.summary.dump(2) + "\n");
  if (o.report) {  // part of the result: written before the folder is swapped in (docs/report.md)
    io::WriteTextFile(staged.path() / io::kReportFile, io::MakeRunReportHtml(staged.path(), EmbeddedReportAssets()));
  }
  staged.Commit();
  const SimulationResult& result = flight.result;
  const RunMetrics& metrics = flight.metrics;
  if (!o.quiet) {
    fmt::print("{}: {} s simulated in {:.3f} s (x{:.0f} real time), {} samples\n", scenario.name,
               scenario.simulation.duration_s, metrics.wall_s, metrics.realtime_factor,
               flight.summary["samples"].get<std::size_t>());
    fmt::print("  rms position error          {:.4f} m (last 10 s: {:.4f} m), max {:.4f} m\n", metrics.rms_pos_error_m,
               metrics.rms_pos_error_last10s_m, metrics.max_pos_error_m);
    fmt::print("  max error after gust onset  {}, recovery to 0.1 m in {}\n",
               Optional(metrics.max_pos_error_after_gust_m, "m"), Optional(metrics.recovery_time_s, "s"));
    if (metrics.gust_peak_bound_m) {
      fmt::print("  gust peak bound             {} (peak / bound {})\n", Optional(metrics.gust_peak_bound_m, "m"),
                 metrics.gust_peak_ratio ? fmt::format("{:.2f}", *metrics.gust_peak_ratio) : std::string("n/a"));
    }
    fmt::print("  inputs: T_M [{:.2f}, {:.2f}] N, T_T [{:.2f}, {:.2f}] N, |a| <= {:.4f}, |b| <= {:.4f} rad; "
               "saturated {:.1f} %\n",
               metrics.T_M_min_N, metrics.T_M_max_N, metrics.T_T_min_N, metrics.T_T_max_N, metrics.max_abs_a_rad,
               metrics.max_abs_b_rad, 100.0 * metrics.saturated_fraction);
    fmt::print("  controller step p50 {:.2f} us, p99 {:.2f} us\n", metrics.controller_step_us_p50,
               metrics.controller_step_us_p99);
    const std::filesystem::path shown = out.has_filename() ? out : out.parent_path();  // `--out dir/`
    fmt::print("  results: {}/timeseries.csv, {}/summary.json{}\n", shown.string(), shown.string(),
               o.report ? fmt::format(", {}/{}", shown.string(), io::kReportFile) : std::string());
  }
  if (metrics.failed) {
    fmt::print(stderr, "helitrack: run failed: {}\n",
               result.failure_reason.empty() ? std::string("non-finite values") : result.failure_reason);
    return kExitRunFailed;
  }
  return kExitOk;
}

}  // namespace helitrack::app
