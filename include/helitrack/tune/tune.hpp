#pragma once
// `helitrack tune` (docs/tuning.md): controller gains found by optimisation on a robust objective. A candidate (one
// value per searched setting) is scored by flying every training scenario on every Monte Carlo sample of model
// error (common random numbers: the same samples for every candidate and for the reference controller) and
// comparing its metrics with the reference controller's on the same flight; the score is the mean plus a tail term
// over the flights. The optimiser (tune/optimiser.hpp) minimises it over the box the --search options give.
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "helitrack/model/parameters.hpp"
#include "helitrack/study/robustness.hpp"
#include "helitrack/study/runner.hpp"
#include "helitrack/tune/optimiser.hpp"

namespace helitrack::tune {

/// One searched setting of the controller file: `KEY=LOW:HIGH[:log]`, KEY a dotted path in the controller file
/// (`outer.horizontal.input_weight`, with or without a leading `controller.`), optionally with element indices
/// `KEY[0]` or tied elements `KEY[0,2]` (one value for both). Whole-number settings (horizons) are searched on the
/// real line and rounded to the nearest integer in the objective.
struct SearchParameter {
  std::string text;  ///< as given
  std::string key;   ///< dotted path inside the controller section, without `controller.` and the indices
  std::vector<std::size_t> indices;  ///< elements set (empty: the setting is a number)
  double low = 0.0, high = 0.0;
  bool log = false;      ///< searched on log(value): LOW > 0
  bool integer = false;  ///< the setting is a whole number (from the base controller's resolved value)
  double base = 0.0;     ///< the base controller's value (first index), clamped into [low, high] as the start
};

/// Parses `KEY=LOW:HIGH[:log]` (syntax only; Prepare checks the key against the controller). Throws io::ConfigError.
SearchParameter ParseSearch(const std::string& text);

/// The objective (docs/tuning.md): per flight, a weighted mean of the candidate's metrics divided by the
/// reference controller's on the same flight (1 = as good as the reference), plus the saturated fraction above the
/// reference's and a penalty for leaving the input limits; over the flights, mean + tail_weight * the
/// tail_quantile quantile (2 with the default weights = as good as the reference).
struct ObjectiveWeights {
  double rms_last10s = 1.0;      ///< rms position error over the last 10 s
  double peak_after_gust = 1.0;  ///< max position error after the gust onset (scenarios with a gust)
  double recovery = 1.0;         ///< recovery time to 0.1 m (never recovered: the time from onset to the end)
  double travel = 0.1;           ///< servo travel per second, the mean ratio over the four inputs
  double saturation = 1.0;       ///< added: per unit of the saturated fraction above the reference's (below: less)
  double outside_limits = 1.0;   ///< added when a commanded input left the vehicle's limits
  double failure = 100.0;        ///< the score of a flight that diverged or of a candidate the controller refuses
  double tail_weight = 1.0;      ///< weight of the tail term
  double tail_quantile = 0.9;    ///< the tail term's quantile (helitrack::Quantile)
};

/// Sets one weight from `NAME=VALUE` (the names of ObjectiveWeights' fields). Throws io::ConfigError.
void SetWeight(const std::string& assignment, ObjectiveWeights* weights);
nlohmann::json WeightsToJson(const ObjectiveWeights& weights);

/// Stability margins every candidate must have (docs/margins.md, MIL-F-9490D asks 6 dB and 45 deg): measured at
/// hover trim of the first training scenario (nominal vehicle, the candidate's settings) on the four actuator loop
/// breaks, the worst of them. 0: no requirement. A candidate below one scores its objective plus `failure` times the
/// largest relative shortfall (a 10 % shortfall adds a tenth of a failed flight's score), so the search is pushed
/// back into the feasible set without a cliff.
struct MarginRequirements {
  double min_gain_margin_db = 0.0;    ///< on the smaller of the upward and the (negated) downward gain margin
  double min_phase_margin_deg = 0.0;
  double min_delay_margin_s = 0.0;
  [[nodiscard]] bool Any() const {
    return min_gain_margin_db > 0.0 || min_phase_margin_deg > 0.0 || min_delay_margin_s > 0.0;
  }
};

struct TuneSettings {
  std::string controller_file;               ///< the base controller: its file is the template of tuned.yaml
  std::string reference_file;                ///< the normaliser (empty: the base controller)
  std::vector<std::string> search;           ///< KEY=LOW:HIGH[:log]
  std::vector<std::string> scenario_files;   ///< training scenarios
  std::vector<std::string> scales;           ///< KEY=LOW:HIGH model error, as `robustness --scale` (may be empty)
  std::vector<std::string> draws;            ///< KEY=LOW:HIGH drawn values, as `robustness --draw` (may be empty)
  int samples = 0;  ///< Monte Carlo samples per scenario; 0: 4 with scales or draws, else 1 (nominal)
  int budget = 100;                          ///< objective evaluations
  unsigned long long seed = 1;               ///< the samples' and the optimiser's
  std::vector<std::string> overrides;        ///< KEY=VALUE applied to every scenario (before the candidate)
  ObjectiveWeights weights;
  double global_fraction = 0.6;
  MarginRequirements margins;
};

class TunePlan;
/// The work limits of io/work_limits.hpp for every flight of the tuning (budget + 1 evaluations of every scenario
/// and sample): ConfigError naming the key and `lift` (the CLI's flag or Python's argument).
void CheckTuneWork(const TunePlan& plan, const std::string& lift);

/// One flight's score against the reference flight (ObjectiveWeights). `gust`: the scenario has a gust within it.
double FlightScore(const RunMetrics& candidate, const RunMetrics& reference, const ObjectiveWeights& weights,
                   bool gust, double time_after_onset_s);

/// A candidate's score.
struct CandidateScore {
  double objective = 0.0;
  double mean = 0.0;
  double tail = 0.0;
  int failed_flights = 0;
  std::string rejected;  ///< why the controller refused the candidate's settings (scored as a failure)
  /// With margin requirements: the worst measured margins of the four actuator loops (none: no crossover) and the
  /// largest relative shortfall (0: all met).
  std::optional<double> gain_margin_db, phase_margin_deg, delay_margin_s;
  double margin_shortfall = 0.0;
};

/// The worst margins of the four actuator loops of `scenario` at hover trim (analysis::MeasureLoopBreak with a
/// 60 s chirp from 0.05 to 20 Hz) and the shortfall against `requirements`, into `score`.
void MeasureCandidateMargins(const io::Scenario& scenario, const MarginRequirements& requirements,
                             CandidateScore* score);

/// The resolved tuning problem: scenarios, samples and parameters checked, nothing flown.
class TunePlan {
 public:
  /// Throws io::ConfigError naming the option or key (a key that does not exist or is not a number, LOW > HIGH,
  /// a budget below the parameters + 1, a scenario the base controller cannot fly).
  static TunePlan Prepare(const TuneSettings& settings, int jobs);

  std::size_t Dimension() const { return parameters.size(); }
  std::size_t FlightCount() const { return scenarios.size() * samples_per_scenario; }
  /// The settings' values of a unit-cube point: log scale where asked, whole-number settings rounded, the others
  /// to six significant digits.
  std::vector<double> Values(const std::vector<double>& unit_point) const;
  /// The unit-cube point of the base controller's values (clamped into the box).
  std::vector<double> StartPoint() const;
  /// The `controller.KEY=VALUE` overrides of a candidate.
  std::vector<std::string> Overrides(const std::vector<double>& values) const;
  /// The flight `index` (scenario-major) with a candidate's overrides (empty: the base controller) or with the
  /// reference controller. Throws io::ConfigError when the candidate's settings are refused.
  study::Flight MakeFlight(std::size_t index, const std::vector<std::string>& candidate, bool reference) const;
  /// A batch of flights named by a text (a candidate's overrides, or the reference), and the factory it names: the
  /// same function of the text on every process, so that MPI ranks build the flights rank 0 asks for.
  static std::string BatchContext(const std::vector<std::string>& candidate, bool reference);
  study::FlightFactory FactoryOf(const std::string& context) const;
  /// The base controller file with the candidate's values set, as YAML text (the file's own keys kept; the header
  /// not included).
  std::string TunedControllerYaml(const std::vector<double>& values) const;
  /// What the tuning is (settings, parameters, scenarios): tune.json's "problem".
  nlohmann::json Identity() const;

  struct TrainingScenario {
    std::string file, name;
    HelicopterParameters design_vehicle;  ///< nominal: the controller is designed for it
    bool gust = false;
    double time_after_onset_s = 0.0;
    std::vector<std::vector<std::string>> sample_overrides;  ///< per sample: the settings' overrides then the factors
  };

  TuneSettings settings;
  std::vector<SearchParameter> parameters;
  std::vector<TrainingScenario> scenarios;
  std::size_t samples_per_scenario = 1;
  std::vector<std::string> input_files;  ///< every file read (a result folder may not hold them)
  nlohmann::json base_controller;        ///< the base controller resolved (on the first scenario)
};

/// How a batch of flights is flown: `context` names it (TunePlan::FactoryOf), `make` builds its flights here. Empty:
/// study::RunFlights on this process's threads; the MPI coordinator distributes the batch over ranks.
using BatchExecutor = std::function<void(const std::string& context, const study::FlightFactory& make,
                                         const std::vector<std::size_t>& todo, const study::RunnerOptions& options,
                                         const std::function<void(study::FlightOutcome&&)>& on_done)>;

/// Scores candidates: flies the reference once, then each candidate's flights on the study runner.
class Evaluator {
 public:
  /// Flies the reference controller on every flight. Throws when it is refused or fails a flight.
  Evaluator(const TunePlan& plan, const study::RunnerOptions& runner, BatchExecutor executor = {});
  /// A candidate the controller refuses (its first flight does not load) scores as a failure with the reason in
  /// `rejected`, and nothing is flown; an error while its batch flies (the runner, the executor) propagates.
  CandidateScore Score(const std::vector<double>& values) const;
  /// Per flight, the reference's record.
  const std::vector<study::FlightRecord>& reference() const { return reference_; }

 private:
  void Fly(const std::string& context, const std::function<void(study::FlightOutcome&&)>& on_done) const;

  const TunePlan& plan_;
  study::RunnerOptions runner_;
  BatchExecutor executor_;
  std::vector<study::FlightRecord> reference_;
};

/// One row of history.csv.
struct HistoryRow {
  int evaluation = 0;
  Stage stage = Stage::kStart;
  std::vector<double> values;
  CandidateScore score;
  bool cached = false;  ///< the same rounded values were scored before: nothing flown
  double best_so_far = 0.0;
};

struct TuneResult {
  OptimiserResult optimiser;
  std::vector<HistoryRow> history;
  std::vector<double> best_values;  ///< the settings' values of the best candidate
  CandidateScore best_score;
  CandidateScore start_score;       ///< the base controller's (clamped into the box)
};

/// Minimises the plan's objective (Minimise from the base controller's point). After every evaluation,
/// `on_evaluation(so_far, improved)` is called on this thread with the result so far: the history up to this
/// evaluation, the best and start scores (`optimiser` is filled at the end), e.g. to rewrite history.csv and, when
/// improved, tuned.yaml. Candidates whose rounded values were scored before are not flown again (cached rows).
TuneResult RunTune(const TunePlan& plan, const Evaluator& evaluator,
                   const std::function<void(const TuneResult& so_far, bool improved)>& on_evaluation,
                   const std::function<bool()>& stop_requested = {});

/// history.csv: evaluation, stage, one column per parameter, objective, mean, tail, failed flights, cached,
/// best so far, rejected.
std::string HistoryCsv(const TunePlan& plan, const std::vector<HistoryRow>& rows);
/// The convergence figure: best objective so far against evaluations, an SVG drawn here (no plotting dependency).
std::string ConvergenceSvg(const std::vector<HistoryRow>& rows, const std::string& title);

}  // namespace helitrack::tune
