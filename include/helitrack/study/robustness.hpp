#pragma once
// The robustness study (docs/robustness.md): one scenario flown many times with settings scaled by seeded random
// factors, every controller on the same samples (common random numbers), each controller designed for the nominal
// vehicle (model error). A plan over the study runner (helitrack/study/runner.hpp).
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <utility>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/study/runner.hpp"

namespace helitrack::study {

struct RobustnessSettings {
  std::string scenario_file;
  std::vector<std::string> scales;  ///< "KEY=LOW:HIGH": factors drawn uniformly per sample
  /// "KEY=LOW:HIGH": values drawn uniformly from [LOW, HIGH) per sample, set absolutely (a gust's azimuth, which a
  /// factor cannot give); drawn after every sample's factors, in this order.
  std::vector<std::string> draws;
  int samples = 20;
  unsigned long long seed = 1;
  std::vector<std::string> controller_files;  ///< empty: the scenario's own controller
  std::vector<std::string> overrides;         ///< "KEY=VALUE", applied to every flight before the factors
  bool timeseries = false;                    ///< also write every flight's timeseries.csv and summary.json
  /// Choose the plant's RK4 step: the coarsest of kPlantStepCandidates x the scenario's step whose metrics, on the
  /// nominal flight of every controller, stay within plant_step_tolerance_m of a pilot at the scenario's own step.
  bool plant_step_auto = false;
  double plant_step_tolerance_m = 1e-4;  ///< on rms last 10 s, peak after the gust and max error [m]
};

/// The work limits of io/work_limits.hpp for the study (samples x controllers flights) and each controller's
/// flight, before anything is drawn or flown: ConfigError naming the key and `lift` (the CLI's flag or Python's
/// argument).
void CheckRobustnessWork(const RobustnessSettings& settings, const std::string& lift);

/// The coarser steps tried by plant_step_auto, as multiples of the scenario's step (coarsest first). A step must
/// divide every controller period (LoadScenario checks it).
inline constexpr double kPlantStepCandidates[] = {10.0, 5.0, 2.5, 2.0};

/// The pilot of plant_step_auto: each candidate's largest metric difference from the reference step.
struct PlantStepChoice {
  double reference_step_s = 0.0;
  double chosen_step_s = 0.0;
  std::vector<std::pair<double, double>> candidates;  ///< (step [s], largest difference [m]; NaN: not allowed)
};

/// A setting scaled by the study.
struct ScaledSetting {
  std::string key;  ///< dotted path, as for --set
  double low = 1.0, high = 1.0;
  nlohmann::json nominal;  ///< the resolved value: a number or an array of numbers
  std::size_t Size() const { return nominal.is_number() ? 1 : nominal.size(); }
};

/// A setting drawn by the study (--draw): its value itself, uniform in [low, high).
struct DrawnSetting {
  std::string key;  ///< dotted path, as for --set; a number setting
  double low = 0.0, high = 0.0;
};

/// One sample: its factors and drawn values, and the --set assignments they give.
struct RobustnessSample {
  std::vector<std::vector<double>> factors;  ///< per scaled setting, per element
  std::vector<double> drawn;                 ///< per drawn setting
  std::vector<std::string> overrides;        ///< the study's overrides, then one per scaled, then per drawn setting
  int redraws = 0;                           ///< times the sample was redrawn because it was not physical
  std::string rejected_reason;               ///< why its first draw was not physical (when redrawn)
};

struct StudyController {
  std::string name;  ///< unique: the file's stem (or the scenario's controller type), _2, _3 ... when repeated
  std::string file;  ///< empty: the scenario's own
  HelicopterParameters design_vehicle;  ///< the nominal vehicle the controller is built for
  nlohmann::json resolved;              ///< the nominal scenario with this controller, as resolved
};

/// Times a sample may be redrawn before the study is refused (its ranges leave almost nothing physical).
inline constexpr int kMaxRedraws = 100;

/// A resolved study: every sample drawn and checked, nothing flown. Flight index = controller * samples + sample.
class RobustnessPlan {
 public:
  /// Resolves the scenario, the scales and the controllers and draws every sample; `jobs` threads check the
  /// samples. Throws io::ConfigError (bad input) naming the option or key.
  static RobustnessPlan Prepare(const RobustnessSettings& settings, int jobs = 1);

  std::size_t FlightCount() const { return controllers.size() * samples.size(); }
  std::size_t ControllerOf(std::size_t flight) const { return flight / samples.size(); }
  std::size_t SampleOf(std::size_t flight) const { return flight % samples.size(); }
  /// Builds a flight (thread-safe: reads the plan only).
  Flight MakeFlight(std::size_t flight) const;
  /// What the study is, for its study.json: version, settings and the resolved scenarios. A study folder is resumed
  /// only by a plan of the same identity.
  nlohmann::json Identity() const;

  RobustnessSettings settings;
  std::string scenario_name;
  std::vector<ScaledSetting> scales;
  std::vector<DrawnSetting> draws;
  std::vector<RobustnessSample> samples;
  std::vector<StudyController> controllers;
  std::optional<PlantStepChoice> plant_step;  ///< with settings.plant_step_auto
  std::vector<std::string> notes;             ///< the nominal scenarios' io::Scenario::notes, for the user
  std::vector<std::string> input_files;       ///< every file the study reads (io::Scenario::input_files)
};

struct ControllerSummary {
  std::string name, file;
  int failed = 0;
  int inputs_outside_limits = 0;
  nlohmann::json rms_pos_error_last10s_m;     ///< Distribution (median, p90, max) over completed flights, or null
  nlohmann::json max_pos_error_after_gust_m;  ///< the same
  nlohmann::json recovery_time_s;             ///< the same, over the flights that recovered within the run
  int not_recovered = 0;                      ///< flights with a gust whose error never stayed below 0.1 m
  nlohmann::json gust_peak_ratio;             ///< Distribution of peak / gust_peak_bound_m, or null
};

/// The study's result: what robustness.csv and robustness.json hold.
struct RobustnessReport {
  std::vector<ControllerSummary> controllers;
  std::string csv;           ///< robustness.csv
  nlohmann::json summary;    ///< robustness.json
  bool any_failed = false;   ///< a flight failed (diverged)
};

/// Summarises the records (one per flight, indexed by flight).
RobustnessReport Summarise(const RobustnessPlan& plan, const std::vector<FlightRecord>& records);

/// How a plan's flights are flown: RunFlights (threads) by default; the MPI runner distributes them over ranks.
using FlightExecutor = std::function<void(const FlightFactory& make, const std::vector<std::size_t>& todo,
                                          const RunnerOptions& options,
                                          const std::function<void(FlightOutcome&&)>& on_done)>;

struct RobustnessRunOptions {
  RunnerOptions runner;
  std::filesystem::path out_dir;  ///< empty: results/robustness_<scenario name>
  bool resume = false;            ///< finish the study in out_dir: fly only the flights its journal lacks
  FlightExecutor executor;        ///< empty: RunFlights
};

struct RobustnessRun {
  RobustnessReport report;
  std::filesystem::path out_dir;
  std::size_t flown = 0;  ///< flights flown by this call
};

/// The folder a study writes: out_dir, or results/robustness_<scenario name> when it is empty.
std::filesystem::path StudyDirectory(const RobustnessPlan& plan, const std::filesystem::path& out_dir);

/// With settings.timeseries, the runner's after_flight that writes each flight under dir/<controller>/sample_<k>/
/// (as `helitrack run` does); else an empty function.
std::function<void(const FlightOutcome&)> TimeseriesWriter(const RobustnessPlan& plan,
                                                           const std::filesystem::path& dir);

/// Flies and writes a study in out_dir, in place, as a journal (helitrack/study/journal.hpp): each flight's record
/// is appended to flights.jsonl as it ends (with settings.timeseries its files under <controller>/sample_<k>/),
/// then robustness.csv and robustness.json are written. With options.resume, the flights already in the journal
/// are not flown again; the final files equal those of an uninterrupted study. Throws StudyFolderError for a folder
/// that may not be written or resumed.
RobustnessRun RunRobustnessStudy(const RobustnessPlan& plan, const RobustnessRunOptions& options);

}  // namespace helitrack::study
