// `helitrack tune --controller BASE.yaml --search KEY=LOW:HIGH[:log] ... --scenarios S1.yaml ...`: controller gains
// found by optimisation (helitrack/tune/tune.hpp, docs/tuning.md); this file writes the folder and prints.
//
// The folder is a result written in place, so that a kill leaves the best so far: it is created whole (staged, then
// swapped in) once the reference flights are flown, holds its lock until the end, and from then on every file in it
// is replaced atomically: history.csv after every evaluation, tuned.yaml and convergence.svg at every improvement.
// Ctrl-C (SIGINT) or SIGTERM ends the search after the evaluation in progress and finishes the folder.
#include <fmt/core.h>

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/tune/tune.hpp"
#include "progress.hpp"

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }

std::string Header(const tune::TunePlan& plan, const tune::TuneResult& r, const std::string& command) {
  const tune::TuneSettings& s = plan.settings;
  std::string h = fmt::format("# Written by helitrack tune (docs/tuning.md): the best of {} evaluations, objective {:.6g} "
                              "(the base controller: {:.6g}; 2 = as good as the reference on mean and tail).\n",
                              r.history.size(), r.best_score.objective, r.start_score.objective);
  h += "# base controller: " + s.controller_file + "; reference: " +
       (s.reference_file.empty() ? s.controller_file : s.reference_file) + "\n";
  for (std::size_t i = 0; i < plan.parameters.size(); ++i)
    h += fmt::format("# searched {} -> {:.6g}\n", plan.parameters[i].text, r.best_values[i]);
  h += "# training scenarios:";
  for (const auto& t : plan.scenarios) h += " " + t.file;
  h += fmt::format("\n# samples per scenario {}, seed {}, budget {}", plan.samples_per_scenario, s.seed, s.budget);
  for (const std::string& scale : s.scales) h += ", --scale " + scale;
  h += "\n# objective weights: " + tune::WeightsToJson(s.weights).dump() + "\n";
  h += "# command: " + command + "\n";
  return h;
}

}  // namespace

int RunTune(const TuneCliOptions& o) {
  tune::TuneSettings s;
  s.controller_file = o.controller_file;
  s.reference_file = o.reference_file;
  s.search = o.search;
  s.scenario_files = o.scenario_files;
  s.scales = o.scales;
  s.samples = o.samples;
  s.budget = o.budget;
  s.seed = o.seed;
  s.overrides = o.overrides;
  s.global_fraction = o.global_fraction;
  for (const std::string& w : o.weights) tune::SetWeight(w, &s.weights);
  const int jobs = study::ResolveJobs(o.jobs);
  const tune::TunePlan plan = tune::TunePlan::Prepare(s, jobs);
  if (!o.allow_large_work) {
    for (const auto& t : plan.scenarios) {
      const io::Scenario sc = io::LoadScenario(t.file, {s.overrides, s.controller_file});
      io::CheckWorkLimits(sc);
      io::CheckStudyLimits(sc, static_cast<double>(plan.samples_per_scenario) * (s.budget + 1) * plan.scenarios.size(),
                           "--budget x --samples x scenarios");
    }
  }
  const fs::path out = o.out_dir.empty() ? fs::path("results") / ("tune_" + fs::path(o.controller_file).stem().string())
                                         : fs::path(o.out_dir);
  std::vector<std::string> inputs = plan.input_files;
  inputs.push_back(o.controller_file);
  if (!o.reference_file.empty()) inputs.push_back(o.reference_file);
  io::StagedResultDirectory staged(out, "tune", inputs);  // checked and locked before any flight

  study::RunnerOptions runner;
  runner.jobs = jobs;
  runner.progress = MakeProgressLine(o.quiet);
  const tune::Evaluator evaluator(plan, runner);  // the reference's flights; refused here, the old folder stays
  EndProgressLine(o.quiet);

  std::string command = "helitrack tune --controller " + o.controller_file;
  for (const std::string& k : o.search) command += " --search " + k;
  command += " --scenarios";
  for (const std::string& f : o.scenario_files) command += " " + f;
  if (!o.reference_file.empty()) command += " --reference " + o.reference_file;
  for (const std::string& k : o.scales) command += " --scale " + k;
  command += fmt::format(" --samples {} --budget {} --seed {}", plan.settings.samples, o.budget, o.seed);
  for (const std::string& w : o.weights) command += " --weight " + w;
  for (const std::string& v : o.overrides) command += " --set " + v;

  nlohmann::json doc = {{"problem", plan.Identity()}, {"command", command}, {"status", "running"}};
  io::WriteTextFile(staged.path() / "tune.json", doc.dump(2) + "\n");
  staged.Commit();
  const fs::path dir = staged.target();  // the lock is held until `staged` goes
  io::WriteResultMarker(dir, {"tune", "in_progress", ""});

  g_stop_signal = 0;
  const auto previous_int = std::signal(SIGINT, OnStopSignal);
  const auto previous_term = std::signal(SIGTERM, OnStopSignal);
  tune::TuneResult partial;
  const auto write_best = [&](const std::vector<tune::HistoryRow>& history) {
    partial.history = history;
    io::WriteFileAtomically(dir / "tuned.yaml", Header(plan, partial, command) +
                                                    plan.TunedControllerYaml(partial.best_values));
    io::WriteFileAtomically(dir / "convergence.svg",
                            tune::ConvergenceSvg(history, "helitrack tune: " + fs::path(o.controller_file).stem().string()));
  };
  const bool show_progress = !o.quiet && isatty(STDERR_FILENO);  // as the study progress line (progress.hpp)
  const auto on_evaluation = [&](const std::vector<tune::HistoryRow>& history, bool improved) {
    const tune::HistoryRow& row = history.back();
    if (row.stage == tune::Stage::kStart) partial.start_score = row.score;
    if (improved) {
      partial.best_values = row.values;
      partial.best_score = row.score;
      write_best(history);
    }
    io::WriteFileAtomically(dir / "history.csv", tune::HistoryCsv(plan, history));
    if (show_progress)
      fmt::print(stderr, "\revaluation {}/{} ({}): objective {:.4f}, best {:.4f}   ", row.evaluation, s.budget,
                 tune::StageName(row.stage), row.score.objective, row.best_so_far);
  };
  tune::TuneResult result;
  try {
    result = tune::RunTune(plan, evaluator, on_evaluation, [] { return g_stop_signal != 0; });
  } catch (...) {
    std::signal(SIGINT, previous_int);
    std::signal(SIGTERM, previous_term);
    throw;
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  if (show_progress) fmt::print(stderr, "\n");
  write_best(result.history);  // the final figure
  doc["status"] = result.optimiser.stopped ? "interrupted" : "finished";
  doc["best"] = {{"values", result.best_values},
                 {"objective", result.best_score.objective},
                 {"mean", result.best_score.mean},
                 {"tail", result.best_score.tail},
                 {"failed_flights", result.best_score.failed_flights}};
  doc["start"] = {{"objective", result.start_score.objective},
                  {"mean", result.start_score.mean},
                  {"tail", result.start_score.tail}};
  doc["evaluations"] = result.history.size();
  doc["algorithms"] = {{"global", result.optimiser.global_algorithm}, {"local", result.optimiser.local_algorithm}};
  io::WriteFileAtomically(dir / "tune.json", doc.dump(2) + "\n");
  io::WriteResultMarker(dir, {"tune", "complete", ""});
  if (!o.quiet) {
    fmt::print("tune: {} evaluations{}, objective {:.4f} (base controller {:.4f})\n", result.history.size(),
               result.optimiser.stopped ? " (interrupted)" : "", result.best_score.objective,
               result.start_score.objective);
    for (std::size_t i = 0; i < plan.parameters.size(); ++i)
      fmt::print("  {:<44} {:.6g}\n", plan.parameters[i].text.substr(0, plan.parameters[i].text.find('=')),
                 result.best_values[i]);
    fmt::print("tune: {}/tuned.yaml, {}/history.csv, {}/convergence.svg\n", dir.string(), dir.string(), dir.string());
  }
  return result.optimiser.stopped ? 130 : kExitOk;
}

}  // namespace helitrack::app
