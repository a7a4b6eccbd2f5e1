#pragma once
// The study runner: a study is a list of flights (a scenario, a controller, a sample index) flown by one runner and
// summarised. `compare`, `robustness` and `suite` are plans over it (docs/scale.md). Flights are independent, so
// the runner flies them on a pool of threads; each flight's inputs are a function of its index alone, so the
// results do not depend on the number of threads or on the order in which flights finish.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/sim/metrics.hpp"
#include "helitrack/sim/simulation.hpp"

namespace helitrack::study {

/// One flight: the plant's scenario and the vehicle the controller is designed for (the nominal vehicle in a study
/// of model error, else the scenario's own).
struct Flight {
  io::Scenario scenario;
  HelicopterParameters design_vehicle;
};

/// Builds flight `index` of a plan. Called on the runner's threads, concurrently: it must only read shared state.
/// Throws io::ConfigError when the flight's settings are rejected.
using FlightFactory = std::function<Flight(std::size_t index)>;

/// What a study keeps of a flight: its metrics, and why it failed. Small and fixed in size, so a study of any
/// length holds one per flight.
struct FlightRecord {
  std::size_t index = 0;
  RunMetrics metrics;
  std::string failure_reason;  ///< empty when the flight completed
};

/// A flown flight: its record, and the whole time series when the runner was asked to keep it.
struct FlightOutcome {
  FlightRecord record;
  std::optional<SimulationResult> result;
  nlohmann::json summary;  ///< the run's summary.json document (io::MakeSummary), with the result only
};

/// Flies one flight. A run that diverges gives a record marked failed with the reason; settings a constructor
/// rejects (std::invalid_argument) are bad input and propagate.
FlightOutcome FlyFlight(const Flight& flight, std::size_t index, bool keep_result);

/// Writes a kept flight as `helitrack run` does: DIR/timeseries.csv and DIR/summary.json (DIR created if needed).
void WriteFlightFiles(const std::filesystem::path& dir, const FlightOutcome& outcome);

/// The name a study gives a controller or scenario (its folder and table row): `stem`, or stem_2, stem_3 ... when
/// `used` already holds it; the name returned is added to `used`.
std::string UniqueName(const std::string& stem, std::set<std::string>* used);

/// Progress of a running study, passed to RunnerOptions::progress.
struct Progress {
  std::size_t done = 0;   ///< flights finished in this run
  std::size_t total = 0;  ///< flights this run flies
  double elapsed_s = 0.0;
};

struct RunnerOptions {
  int jobs = 0;               ///< worker threads; 0: every core (std::thread::hardware_concurrency)
  bool keep_results = false;  ///< keep every time series in the outcome (compare; robustness --timeseries writes
                              ///< and drops each one in `after_flight`)
  /// Called on the worker thread that flew the flight, before on_done (e.g. to write its time series there).
  std::function<void(const FlightOutcome&)> after_flight;
  /// Called after each flight, serialised with on_done.
  std::function<void(const Progress&)> progress;
};

/// The number of worker threads `jobs` asks for (0: every core, at least 1).
int ResolveJobs(int jobs);

/// Flies the flights `todo` (indices into the plan) on ResolveJobs(options.jobs) threads. `on_done` receives each
/// outcome as its flight ends, one call at a time (under a lock), in completion order. An exception from `make`
/// or FlyFlight (the flight's settings were rejected) or from a callback stops the study: the flights under way finish, no
/// new one starts, and the first exception is rethrown here.
void RunFlights(const FlightFactory& make, const std::vector<std::size_t>& todo, const RunnerOptions& options,
                const std::function<void(FlightOutcome&&)>& on_done);

/// Calls fn(i) for every i in [0, n) on ResolveJobs(jobs) threads; the first exception stops it and is rethrown.
void ParallelFor(std::size_t n, int jobs, const std::function<void(std::size_t)>& fn);

/// The record as one line of JSON (the journal's and the MPI messages' format) and back. Numbers round-trip
/// exactly. FlightRecordFromJson throws std::runtime_error naming the missing or unknown key.
nlohmann::json FlightRecordToJson(const FlightRecord& record);
FlightRecord FlightRecordFromJson(const nlohmann::json& json);

/// Median, 90th percentile (helitrack::Quantile) and maximum of the values; null for no values.
nlohmann::json Distribution(std::vector<double> values);

}  // namespace helitrack::study
