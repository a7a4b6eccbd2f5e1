// `helitrack robustness SCENARIO.yaml --scale KEY=LOW:HIGH ... [--controllers A.yaml B.yaml]`: a seeded Monte
// Carlo study of model error and disturbance (helitrack/study/robustness.hpp); this file prints.
#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/study/robustness.hpp"
#include "notes.hpp"
#include "progress.hpp"
#ifdef HELITRACK_HAVE_MPI
#include "helitrack/study/mpi_runner.hpp"
#endif

namespace helitrack::app {
namespace {

void PrintReport(const RobustnessCliOptions& o, const study::RobustnessPlan& plan, const study::RobustnessRun& run,
                 bool resumed) {
  fmt::print("{}: {} samples, seed {}\n", plan.scenario_name, o.study.samples, o.study.seed);
  if (resumed) {
    fmt::print("resumed: {} of {} flights were in the journal, {} flown now\n", plan.FlightCount() - run.flown,
               plan.FlightCount(), run.flown);
  }
  if (plan.plant_step) {
    fmt::print("plant step {} s (pilot at {} s, tolerance {} m):", plan.plant_step->chosen_step_s,
               plan.plant_step->reference_step_s, o.study.plant_step_tolerance_m);
    for (const auto& [step, difference] : plan.plant_step->candidates) fmt::print(" {} s: {:.3g} m;", step, difference);
    fmt::print("\n");
  }
  for (std::size_t k = 0; k < plan.samples.size(); ++k) {
    const study::RobustnessSample& s = plan.samples[k];
    if (s.redraws > 0) fmt::print("sample {} redrawn {} time(s): {}\n", k, s.redraws, s.rejected_reason);
  }
  for (const study::ControllerSummary& c : run.report.controllers) {
    fmt::print("{:<32} failed {}/{}", c.name, c.failed, o.study.samples);
    const nlohmann::json& rms = c.rms_pos_error_last10s_m;
    const nlohmann::json& peak = c.max_pos_error_after_gust_m;
    if (!rms.is_null()) {
      fmt::print(", rms last 10 s median {:.4f} m p90 {:.4f} m max {:.4f} m", rms["median"].get<double>(),
                 rms["p90"].get<double>(), rms["max"].get<double>());
    }
    if (!peak.is_null()) {
      fmt::print(", peak after gust median {:.4f} m max {:.4f} m", peak["median"].get<double>(),
                 peak["max"].get<double>());
    }
    const nlohmann::json& ratio = c.gust_peak_ratio;
    if (!ratio.is_null()) {
      fmt::print(", peak / bound median {:.2f} p90 {:.2f}", ratio["median"].get<double>(), ratio["p90"].get<double>());
    }
    fmt::print("\n");
  }
  const std::string out = run.out_dir.string();
  fmt::print("robustness: {}/robustness.csv, {}/robustness.json (figure: /usr/bin/python3 tools/plot_robustness.py "
             "{})\n", out, out, out);
}

// Before anything is drawn or flown: the work limits (--samples 1e9 must not exhaust memory drawing samples) and the
// output folder (io::CheckOutputDirectory: not an input, a user's folder, '.', home ...).
void CheckBeforeFlying(const RobustnessCliOptions& o, const std::string& out_dir) {
  if (!o.allow_large_work) study::CheckRobustnessWork(o.study, io::kAllowLargeWorkFlag);
  const io::Scenario nominal = io::LoadScenario(o.study.scenario_file, {o.study.overrides, ""});
  std::vector<std::string> inputs = nominal.input_files;
  for (const std::string& file : o.study.controller_files) {
    const io::Scenario s = io::LoadScenario(o.study.scenario_file, {o.study.overrides, file});
    inputs.insert(inputs.end(), s.input_files.begin(), s.input_files.end());
  }
  if (!o.resume_dir.empty()) return;  // resuming: the study folder's own checks (not a study folder, other settings)
  io::CheckOutputDirectory(out_dir.empty() ? std::filesystem::path("results") / ("robustness_" + nominal.name)
                                           : std::filesystem::path(out_dir),
                           inputs);
}

}  // namespace

int RunRobustness(const RobustnessCliOptions& o) {
  if (o.study.samples < 1) throw io::ConfigError("--samples must be >= 1, got " + std::to_string(o.study.samples));
  CheckBeforeFlying(o, o.resume_dir.empty() ? o.out_dir : o.resume_dir);
  study::RobustnessSettings settings = o.study;
  settings.plant_step_auto = o.plant_step == "auto";
  study::RobustnessRunOptions options;
  options.out_dir = o.out_dir;
  if (!o.resume_dir.empty()) {
    if (!o.out_dir.empty() && o.out_dir != o.resume_dir) {
      throw io::ConfigError("--resume " + o.resume_dir + " and --out " + o.out_dir + ": give one folder");
    }
    options.out_dir = o.resume_dir;
    options.resume = true;
  }
  options.runner.jobs = o.jobs;
#ifdef HELITRACK_HAVE_MPI
  std::optional<study::mpi::Session> session;
  if (o.mpi) {
    session.emplace(nullptr, nullptr);
    if (o.jobs == 0) options.runner.jobs = 1;  // one flight at a time per rank: run one rank per core
  }
#endif
  // Every rank resolves the same plan from the same command line (bad input fails on every rank alike).
  const study::RobustnessPlan plan = study::RobustnessPlan::Prepare(settings, options.runner.jobs);
#ifdef HELITRACK_HAVE_MPI
  if (!session || session->rank() == 0) PrintNotes(plan.notes);
#else
  PrintNotes(plan.notes);
#endif
#ifdef HELITRACK_HAVE_MPI
  bool released = false;
  if (session && session->rank() != 0) {
    study::mpi::ServeFlights([&](std::size_t i) { return plan.MakeFlight(i); },
                             study::TimeseriesWriter(plan, study::StudyDirectory(plan, options.out_dir)));
    return kExitOk;  // rank 0 reports and sets the exit code
  }
  if (session) {
    options.executor = [&released, coordinator = study::mpi::CoordinatorExecutor()](
                           const study::FlightFactory& make, const std::vector<std::size_t>& todo,
                           const study::RunnerOptions& runner,
                           const std::function<void(study::FlightOutcome&&)>& on_done) {
      released = true;  // the coordinator stops every worker, whatever happens
      coordinator(make, todo, runner, on_done);
    };
  }
  struct ReleaseOnError {  // a refused folder before flying: the workers wait for work, tell them there is none
    const std::optional<study::mpi::Session>& session;
    const bool& released;
    ~ReleaseOnError() {
      if (session && !released) study::mpi::ReleaseWorkers();
    }
  } release_on_error{session, released};
#endif
  options.runner.progress = MakeProgressLine(o.quiet);
  const study::RobustnessRun run = study::RunRobustnessStudy(plan, options);
  EndProgressLine(o.quiet);
  if (!o.quiet) PrintReport(o, plan, run, options.resume);
  return run.report.any_failed ? kExitRunFailed : kExitOk;
}

}  // namespace helitrack::app
