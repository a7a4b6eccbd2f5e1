#include "helitrack/study/runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "helitrack/io/results_io.hpp"
#include "helitrack/io/scenario_flight.hpp"
#include "helitrack/math/statistics.hpp"

namespace helitrack::study {

FlightOutcome FlyFlight(const Flight& flight, std::size_t index, bool keep_result) {
  FlightOutcome outcome;
  outcome.record.index = index;
  const io::Scenario& sc = flight.scenario;
  // The metrics accumulate as the flight goes; the samples are kept only when asked, so a study's memory does not
  // grow with its flights' length.
  MetricsAccumulator metrics(sc.vehicle, sc.simulation);
  metrics.SetControllerLimits(sc.controller.ReferenceLimits());
  SimulateOptions sinks;
  sinks.keep_samples = keep_result;
  sinks.on_sample = [&metrics](const SimulationSample& sample) { metrics.Add(sample); };
  io::ScenarioFlightOptions options;
  options.design_vehicle = &flight.design_vehicle;
  SimulationResult result = io::FlyScenario(sc, sinks, options);
  outcome.record.metrics = metrics.Finish(result);
  outcome.record.failure_reason = result.failure_reason;
  if (keep_result) {
    outcome.summary = io::MakeSummary(sc.resolved, outcome.record.metrics, result);
    outcome.result = std::move(result);
  }
  return outcome;
}

void WriteFlightFiles(const std::filesystem::path& dir, const FlightOutcome& outcome) {
  if (!outcome.result) throw std::logic_error("WriteFlightFiles: the flight's time series was not kept");
  std::filesystem::create_directories(dir);
  io::WriteRunFiles(dir, *outcome.result, outcome.summary);
}

std::string UniqueName(const std::string& stem, std::set<std::string>* used) {
  std::string name = stem;
  for (int k = 2; used->count(name); ++k) name = stem + "_" + std::to_string(k);
  used->insert(name);
  return name;
}

int ResolveJobs(int jobs) {
  if (jobs > 0) return jobs;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void RunFlights(const FlightFactory& make, const std::vector<std::size_t>& todo, const RunnerOptions& options,
                const std::function<void(FlightOutcome&&)>& on_done) {
  const int jobs = std::min<int>(ResolveJobs(options.jobs), static_cast<int>(std::max<std::size_t>(todo.size(), 1)));
  const auto start = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex lock;  // serialises on_done, progress and the first error
  std::exception_ptr error;
  std::size_t done = 0;
  const auto worker = [&] {
    for (;;) {
      if (stop.load()) return;
      const std::size_t slot = next.fetch_add(1);
      if (slot >= todo.size()) return;
      try {
        FlightOutcome outcome = FlyFlight(make(todo[slot]), todo[slot], options.keep_results || options.after_flight);
        if (options.after_flight) options.after_flight(outcome);
        if (!options.keep_results) {
          outcome.result.reset();
          outcome.summary = nullptr;
        }
        const std::lock_guard<std::mutex> guard(lock);
        if (error) return;
        on_done(std::move(outcome));
        ++done;
        if (options.progress) {
          const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          options.progress(Progress{done, todo.size(), elapsed});
        }
      } catch (...) {
        const std::lock_guard<std::mutex> guard(lock);
        if (!error) error = std::current_exception();
        stop = true;
        return;
      }
    }
  };
  if (jobs == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(jobs));
    for (int i = 0; i < jobs; ++i) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

void ParallelFor(std::size_t n, int jobs, const std::function<void(std::size_t)>& fn) {
  const int threads = std::min<int>(ResolveJobs(jobs), static_cast<int>(std::max<std::size_t>(n, 1)));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex lock;
  std::exception_ptr error;
  const auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < n && !stop.load(); i = next.fetch_add(1)) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> guard(lock);
        if (!error) error = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

namespace {

double Number(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) throw std::runtime_error(std::string("record: '") + key + "' missing");
  return j[key].get<double>();
}

}  // namespace

nlohmann::json FlightRecordToJson(const FlightRecord& r) {
  const RunMetrics& m = r.metrics;
  return {{"flight", r.index},
          {"metrics", io::MetricsToJson(m)},
          {"timing", io::TimingToJson(m)},
          {"failure_reason", r.failure_reason}};
}

FlightRecord FlightRecordFromJson(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("flight") || !j["flight"].is_number_unsigned() || !j.contains("metrics") ||
      !j.contains("timing") || !j.contains("failure_reason") || !j["failure_reason"].is_string()) {
    throw std::runtime_error("record: expected {flight, metrics, timing, failure_reason}");
  }
  FlightRecord r;
  r.index = j["flight"].get<std::size_t>();
  r.failure_reason = j["failure_reason"].get<std::string>();
  RunMetrics& m = r.metrics;
  m = io::MetricsFromJson(j["metrics"]);
  const nlohmann::json& tj = j["timing"];
  m.controller_step_us_p50 = Number(tj, "controller_step_us_p50");
  m.controller_step_us_p99 = Number(tj, "controller_step_us_p99");
  m.wall_s = Number(tj, "wall_s");
  m.realtime_factor = Number(tj, "realtime_factor");
  return r;
}

nlohmann::json Distribution(std::vector<double> v) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  return {{"median", QuantileOfSorted(v, 0.5)}, {"p90", QuantileOfSorted(v, 0.9)}, {"max", v.back()}};
}

}  // namespace helitrack::study
