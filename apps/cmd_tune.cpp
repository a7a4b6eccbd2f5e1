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
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/io/work_limits.hpp"
#include "helitrack/tune/tune_study.hpp"
#include "progress.hpp"
#ifdef HELITRACK_HAVE_MPI
#include <optional>

#include "helitrack/study/mpi_runner.hpp"
#endif

namespace helitrack::app {
namespace {

namespace fs = std::filesystem;

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }
bool g_catching = false;

}  // namespace

void CatchStopSignals() {
  if (g_catching) return;  // once: a signal caught since main() is kept
  g_catching = true;
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
}

int RunTune(const TuneCliOptions& o) {
  // Ctrl-C and SIGTERM are caught from the start of the program (main() calls CatchStopSignals for `tune`): at any
  // moment they end the tuning with exit 130 and a folder that says what it holds (none yet, before the folder is
  // made; an interrupted tuning with no evaluation yet; or the best so far).
  CatchStopSignals();
  struct RestoreSignals {
    ~RestoreSignals() {
      std::signal(SIGINT, SIG_DFL);
      std::signal(SIGTERM, SIG_DFL);
      g_catching = false;
      g_stop_signal = 0;
    }
  } restore;
  tune::TuneSettings s = o.study;
  for (const std::string& w : o.weights) tune::SetWeight(w, &s.weights);
#ifdef HELITRACK_HAVE_MPI
  std::optional<study::mpi::Session> session;
  if (o.mpi) session.emplace(nullptr, nullptr);
  const bool coordinator = !session || session->rank() == 0;
  // One flight at a time per rank by default under MPI: run one rank per core.
  const int jobs = study::ResolveJobs(session && o.jobs == 0 ? 1 : o.jobs);
#else
  const int jobs = study::ResolveJobs(o.jobs);
#endif
  // Every rank resolves the same plan from the same command line (bad input fails on every rank alike).
  const tune::TunePlan plan = tune::TunePlan::Prepare(s, jobs);
#ifdef HELITRACK_HAVE_MPI
  if (!coordinator) {  // fly what rank 0 asks for, batch after batch; rank 0 writes and reports
    study::mpi::ServeContextBatches([&](const std::string& context) { return plan.FactoryOf(context); });
    return kExitOk;
  }
  struct ReleaseWorkers {  // whatever ends rank 0's tuning (the end, bad input, an error), the workers return
    bool active;
    ~ReleaseWorkers() {
      if (active) study::mpi::ReleaseContextWorkers();
    }
  } release{static_cast<bool>(session)};
  tune::BatchExecutor executor;
  if (session) executor = study::mpi::CoordinateContextBatch;
#else
  const tune::BatchExecutor executor;
#endif
  if (!o.allow_large_work) tune::CheckTuneWork(plan, io::kAllowLargeWorkFlag);
  std::string command = "helitrack tune --controller " + o.study.controller_file;
  for (const std::string& k : o.study.search) command += " --search " + k;
  command += " --scenarios";
  for (const std::string& f : o.study.scenario_files) command += " " + f;
  if (!o.study.reference_file.empty()) command += " --reference " + o.study.reference_file;
  for (const std::string& k : o.study.scales) command += " --scale " + k;
  for (const std::string& k : o.study.draws) command += " --draw " + k;
  command += fmt::format(" --samples {} --budget {} --seed {}", plan.settings.samples, o.study.budget, o.study.seed);
  for (const std::string& w : o.weights) command += " --weight " + w;
  for (const std::string& v : o.study.overrides) command += " --set " + v;
  const tune::MarginRequirements& margins = o.study.margins;
  if (margins.min_gain_margin_db > 0.0) command += fmt::format(" --min-gain-margin-db {}", margins.min_gain_margin_db);
  if (margins.min_phase_margin_deg > 0.0)
    command += fmt::format(" --min-phase-margin-deg {}", margins.min_phase_margin_deg);
  if (margins.min_delay_margin_s > 0.0) command += fmt::format(" --min-delay-margin-s {}", margins.min_delay_margin_s);

  if (g_stop_signal != 0) {
    fmt::print(stderr, "helitrack: tune interrupted before flying; nothing written\n");
    return 130;
  }
  tune::TuneRunOptions options;
  options.runner.jobs = jobs;
  options.runner.progress = MakeProgressLine(o.quiet);  // the reference's flights
  options.executor = executor;
  options.out_dir = o.out_dir;
  options.command = command;
  options.stop_requested = [] { return g_stop_signal != 0; };
  const bool show_progress = !o.quiet && isatty(STDERR_FILENO);  // as the study progress line (progress.hpp)
  bool reference_flown = false;
  options.on_evaluation = [&](const tune::HistoryRow& row) {
    if (!reference_flown) EndProgressLine(o.quiet);
    reference_flown = true;
    if (show_progress)
      fmt::print(stderr, "\revaluation {}/{} ({}): objective {:.4f}, best {:.4f}   ", row.evaluation, s.budget,
                 tune::StageName(row.stage), row.score.objective, row.best_so_far);
  };
  const tune::TuneRun run = tune::RunTuneStudy(plan, options);
  if (show_progress) fmt::print(stderr, "\n");
  const tune::TuneResult& result = run.result;
  const fs::path& dir = run.out_dir;
  if (result.history.empty()) {  // interrupted before the first evaluation finished
    fmt::print(stderr, "helitrack: tune interrupted before its first evaluation; {}/tune.json says so\n", dir.string());
    return 130;
  }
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
