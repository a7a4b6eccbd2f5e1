#include "helitrack/tune/tune_study.hpp"

#include <fmt/core.h>

#include <memory>
#include <vector>

#include "helitrack/io/results_io.hpp"

namespace helitrack::tune {

namespace fs = std::filesystem;

namespace {

// tune.json's account of the tuning so far: the best candidate, the start point and the evaluations made.
void RecordOutcome(const TuneResult& r, nlohmann::json* doc) {
  (*doc)["best"] = {{"values", r.best_values},
                    {"objective", r.best_score.objective},
                    {"mean", r.best_score.mean},
                    {"tail", r.best_score.tail},
                    {"failed_flights", r.best_score.failed_flights}};
  const auto optional = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  (*doc)["best"]["margins"] = {{"gain_margin_db", optional(r.best_score.gain_margin_db)},
                               {"phase_margin_deg", optional(r.best_score.phase_margin_deg)},
                               {"delay_margin_s", optional(r.best_score.delay_margin_s)},
                               {"shortfall", r.best_score.margin_shortfall}};
  (*doc)["start"] = {{"objective", r.start_score.objective},
                     {"mean", r.start_score.mean},
                     {"tail", r.start_score.tail}};
  (*doc)["evaluations"] = r.history.size();
}

}  // namespace

fs::path TuneDirectory(const TunePlan& plan, const fs::path& out_dir) {
  return out_dir.empty() ? fs::path("results") / ("tune_" + fs::path(plan.settings.controller_file).stem().string())
                         : out_dir;
}

std::string TunedFileHeader(const TunePlan& plan, const TuneResult& r, const std::string& command) {
  const TuneSettings& s = plan.settings;
  std::string h = fmt::format("# Written by helitrack tune (docs/tuning.md): the best of {} evaluations, objective {:.6g} "
                              "(the base controller: {:.6g}; 2 = as good as the reference on mean and tail).\n",
                              r.history.size(), r.best_score.objective, r.start_score.objective);
  h += "# base controller: " + s.controller_file + "; reference: " +
       (s.reference_file.empty() ? s.controller_file : s.reference_file) + "\n";
  for (std::size_t i = 0; i < plan.parameters.size() && i < r.best_values.size(); ++i)
    h += fmt::format("# searched {} -> {:.6g}\n", plan.parameters[i].text, r.best_values[i]);
  h += "# training scenarios:";
  for (const auto& t : plan.scenarios) h += " " + t.file;
  h += fmt::format("\n# samples per scenario {}, seed {}, budget {}", plan.samples_per_scenario, s.seed, s.budget);
  for (const std::string& scale : s.scales) h += ", --scale " + scale;
  for (const std::string& draw : s.draws) h += ", --draw " + draw;
  h += "\n# objective weights: " + WeightsToJson(s.weights).dump() + "\n";
  if (!command.empty()) h += "# command: " + command + "\n";
  return h;
}

TuneRun RunTuneStudy(const TunePlan& plan, const TuneRunOptions& options) {
  std::vector<std::string> inputs = plan.input_files;
  inputs.push_back(plan.settings.controller_file);
  if (!plan.settings.reference_file.empty()) inputs.push_back(plan.settings.reference_file);
  io::StagedResultDirectory staged(TuneDirectory(plan, options.out_dir), "tune", inputs);  // before any flight
  const Evaluator evaluator(plan, options.runner, options.executor);  // refused here: the old folder stays

  TuneRun run;
  nlohmann::json& doc = run.document;
  doc = {{"problem", plan.Identity()}, {"command", options.command}, {"status", "running"}};
  io::WriteTextFile(staged.path() / "tune.json", doc.dump(2) + "\n");
  // Published in progress; the lock stays with this call until the tuning is written (a second tuning, a run or a
  // study on the folder meanwhile is refused).
  const std::unique_ptr<io::OutputLock> lock = staged.CommitAndKeepLock("in_progress");
  const fs::path dir = staged.target();
  run.out_dir = dir;

  const std::string title = "helitrack tune: " + fs::path(plan.settings.controller_file).stem().string();
  const auto write_best = [&](const TuneResult& so_far) {
    io::WriteFileAtomically(dir / "tuned.yaml", TunedFileHeader(plan, so_far, options.command) +
                                                    plan.TunedControllerYaml(so_far.best_values));
    io::WriteFileAtomically(dir / "convergence.svg", ConvergenceSvg(so_far.history, title));
  };
  const auto on_evaluation = [&](const TuneResult& so_far, bool improved) {
    if (improved) write_best(so_far);
    io::WriteFileAtomically(dir / "history.csv", HistoryCsv(plan, so_far.history));
    RecordOutcome(so_far, &doc);  // what tune.json says if the tuning fails after this evaluation
    if (options.on_evaluation) options.on_evaluation(so_far.history.back());
  };
  try {
    run.result = RunTune(plan, evaluator, on_evaluation, options.stop_requested);
  } catch (const std::exception& e) {
    // The tuning did not finish (a flight's batch or a write failed): tuned.yaml, convergence.svg and history.csv
    // stay the best so far, whole (each only ever replaced atomically); tune.json and the marker say it failed,
    // and why. Written under the lock, which is released as the error propagates.
    doc["status"] = "failed";
    doc["error"] = e.what();
    if (!doc.contains("evaluations")) doc["evaluations"] = 0;  // failed in the start point's batch
    try {
      io::WriteFileAtomically(dir / "tune.json", doc.dump(2) + "\n");
      io::WriteResultMarker(dir, {"tune", "failed", ""});
    } catch (const std::exception&) {  // e.g. the disk that failed the tuning: the first error is the one to report
    }
    throw;
  }
  const TuneResult& result = run.result;
  if (result.history.empty()) {
    // Stopped before the first evaluation finished (an interrupt during the reference's flights): nothing tuned,
    // no tuned.yaml; tune.json says so.
    doc["status"] = "interrupted";
    doc["evaluations"] = 0;
    doc["best"] = nullptr;
    io::WriteFileAtomically(dir / "tune.json", doc.dump(2) + "\n");
    io::WriteResultMarker(dir, {"tune", "complete", ""});
    return run;
  }
  write_best(result);  // the final figure
  doc["status"] = result.optimiser.stopped ? "interrupted" : "finished";
  RecordOutcome(result, &doc);
  doc["algorithms"] = {{"global", result.optimiser.global_algorithm}, {"local", result.optimiser.local_algorithm}};
  io::WriteFileAtomically(dir / "tune.json", doc.dump(2) + "\n");
  io::WriteResultMarker(dir, {"tune", "complete", ""});
  return run;
}

}  // namespace helitrack::tune
