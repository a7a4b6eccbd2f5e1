#pragma once
// A tuning written as a result folder (docs/tuning.md): what `helitrack tune` and the Python module's tune() run.
// The folder is checked and locked before any flight, created whole once the reference has flown, then written in
// place, every file replaced atomically: history.csv after every evaluation, tuned.yaml and convergence.svg at every
// improvement, tune.json and the marker at the end. A kill leaves the best tuned.yaml so far.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "helitrack/tune/tune.hpp"

namespace helitrack::tune {

struct TuneRunOptions {
  study::RunnerOptions runner;   ///< threads; `progress` is shown for the reference's flights
  BatchExecutor executor;        ///< empty: this process's threads
  std::filesystem::path out_dir;  ///< empty: results/tune_<controller file stem>
  std::string command;           ///< the command line, recorded in tuned.yaml and tune.json
  std::function<bool()> stop_requested;  ///< polled before each evaluation (Ctrl-C): finish with the best so far
  std::function<void(const HistoryRow& row)> on_evaluation;  ///< after each evaluation's files are written
};

struct TuneRun {
  TuneResult result;
  std::filesystem::path out_dir;
  nlohmann::json document;  ///< tune.json
};

/// The folder a tuning writes: out_dir, or results/tune_<controller file stem> when it is empty.
std::filesystem::path TuneDirectory(const TunePlan& plan, const std::filesystem::path& out_dir);

/// The header of tuned.yaml: objective, base and reference controllers, searched ranges and values, training
/// scenarios, samples, seed, budget, weights and the command.
std::string TunedFileHeader(const TunePlan& plan, const TuneResult& result, const std::string& command);

/// Flies the reference, optimises and writes the folder. Throws io::OutputError (the folder may not be written),
/// io::ConfigError (the reference refused or failing), or what fails once the folder exists (a batch's flights, the
/// executor, a write): then tune.json says status "failed" with the message in "error", the marker's state is
/// "failed", and tuned.yaml, convergence.svg and history.csv stay the best so far.
TuneRun RunTuneStudy(const TunePlan& plan, const TuneRunOptions& options);

}  // namespace helitrack::tune
