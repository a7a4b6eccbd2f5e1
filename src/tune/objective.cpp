// The robust objective: a flight's score against the reference flight, the weights, and the evaluator that flies a candidate's batch and scores it (docs/tuning.md).
#include "helitrack/tune/tune.hpp"

#include "helitrack/analysis/loop_break.hpp"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/range_option.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/math/statistics.hpp"

#include "tune_internal.hpp"

namespace helitrack::tune {
namespace {

// Recovery time with "never recovered" counted as the rest of the flight.
double RecoveryOrRest(const RunMetrics& m, double time_after_onset_s) {
  return m.recovery_time_s ? *m.recovery_time_s : time_after_onset_s;
}

double Ratio(double candidate, double reference, double floor) { return candidate / std::max(reference, floor); }

}  // namespace

void SetWeight(const std::string& assignment, ObjectiveWeights* w) {
  const std::size_t eq = assignment.find('=');
  const std::string name = assignment.substr(0, eq);
  if (eq == std::string::npos) throw io::ConfigError("--weight '" + assignment + "': expected NAME=VALUE");
  const double value = io::ParseFiniteNumber(assignment.substr(eq + 1), "--weight " + name);
  const std::map<std::string, double*> fields = {
      {"rms_last10s", &w->rms_last10s},       {"peak_after_gust", &w->peak_after_gust}, {"recovery", &w->recovery},
      {"travel", &w->travel},                 {"saturation", &w->saturation},
      {"outside_limits", &w->outside_limits}, {"failure", &w->failure},                 {"tail_weight", &w->tail_weight},
      {"tail_quantile", &w->tail_quantile}};
  const auto it = fields.find(name);
  if (it == fields.end()) {
    std::string known;
    for (const auto& entry : fields) {
      if (!known.empty()) known.append(", ");
      known.append(entry.first);
    }
    throw io::ConfigError("--weight " + name + ": unknown weight (known: " + known + ")");
  }
  if (value < 0.0) throw io::ConfigError(fmt::format("--weight {}: must not be negative, got {}", name, value));
  if (name == "tail_quantile" && value > 1.0)
    throw io::ConfigError(fmt::format("--weight tail_quantile: a quantile lies in [0, 1], got {}", value));
  *it->second = value;
}

nlohmann::json WeightsToJson(const ObjectiveWeights& w) {
  return {{"rms_last10s", w.rms_last10s},   {"peak_after_gust", w.peak_after_gust}, {"recovery", w.recovery},
          {"travel", w.travel},             {"saturation", w.saturation},           {"outside_limits", w.outside_limits},
          {"failure", w.failure},           {"tail_weight", w.tail_weight},         {"tail_quantile", w.tail_quantile}};
}

double FlightScore(const RunMetrics& c, const RunMetrics& r, const ObjectiveWeights& w, bool gust,
                   double time_after_onset_s) {
  if (c.failed) return w.failure;
  // Floors keep a near-perfect reference from making the ratio explode: 0.1 mm, 1 mm, 50 ms.
  double weighted = w.rms_last10s * Ratio(c.rms_pos_error_last10s_m, r.rms_pos_error_last10s_m, 1e-4);
  double total = w.rms_last10s;
  if (gust) {
    weighted += w.peak_after_gust *
                Ratio(c.max_pos_error_after_gust_m.value_or(0.0), r.max_pos_error_after_gust_m.value_or(0.0), 1e-3);
    weighted += w.recovery *
                Ratio(RecoveryOrRest(c, time_after_onset_s), RecoveryOrRest(r, time_after_onset_s), 0.05);
    total += w.peak_after_gust + w.recovery;
  }
  const double travel = 0.25 * (Ratio(c.thrust_main.travel_per_s, r.thrust_main.travel_per_s, 1e-6) +
                                Ratio(c.thrust_tail.travel_per_s, r.thrust_tail.travel_per_s, 1e-6) +
                                Ratio(c.tilt_lon.travel_per_s, r.tilt_lon.travel_per_s, 1e-6) +
                                Ratio(c.tilt_lat.travel_per_s, r.tilt_lat.travel_per_s, 1e-6));
  weighted += w.travel * travel;
  total += w.travel;
  double score = total > 0.0 ? weighted / total : 0.0;
  // Saturation against the reference's (so that the reference scores 1); leaving the limits is absolute.
  score += w.saturation * (c.saturated_fraction - r.saturated_fraction);
  if (!c.inputs_within_limits) score += w.outside_limits;
  return score;
}

void Evaluator::Fly(const std::string& context, const std::function<void(study::FlightOutcome&&)>& on_done) const {
  std::vector<std::size_t> todo(plan_.FlightCount());
  for (std::size_t i = 0; i < todo.size(); ++i) todo[i] = i;
  const study::FlightFactory make = plan_.FactoryOf(context);
  if (executor_) {
    executor_(context, make, todo, runner_, on_done);
  } else {
    study::RunFlights(make, todo, runner_, on_done);
  }
}

Evaluator::Evaluator(const TunePlan& plan, const study::RunnerOptions& runner, BatchExecutor executor)
    : plan_(plan), runner_(runner), executor_(std::move(executor)) {
  runner_.keep_results = false;
  runner_.after_flight = nullptr;
  reference_.resize(plan.FlightCount());
  Fly(TunePlan::BatchContext({}, true), [&](study::FlightOutcome&& o) { reference_[o.record.index] = o.record; });
  for (std::size_t i = 0; i < reference_.size(); ++i) {
    if (reference_[i].metrics.failed) {
      const auto& t = plan.scenarios[i / plan.samples_per_scenario];
      throw io::ConfigError(fmt::format("--reference: the reference controller fails {} sample {} ({}); choose "
                                        "another reference or narrower --scale ranges",
                                        t.name, i % plan.samples_per_scenario, reference_[i].failure_reason));
    }
  }
  runner_.progress = nullptr;  // the reference flights are the only ones worth a progress line
}

CandidateScore Evaluator::Score(const std::vector<double>& values) const {
  const std::vector<std::string> overrides = plan_.Overrides(values);
  std::vector<double> scores(plan_.FlightCount(), 0.0);
  CandidateScore result;
  const ObjectiveWeights& w = plan_.settings.weights;
  // The controller's refusal of the candidate's settings is found here, on this process, before any flight: the
  // same message whichever process would have flown the flight. Only that refusal is a rejected candidate; an error
  // while the batch flies (the runner, an MPI rank, a write) is not the candidate's and ends the tuning.
  bool refused = false;
  try {
    (void)plan_.MakeFlight(0, overrides, false);
  } catch (const io::ConfigError& e) {
    refused = true;
    result.rejected = e.what();
  } catch (const std::invalid_argument& e) {  // a settings constructor's refusal
    refused = true;
    result.rejected = e.what();
  }
  if (refused) {
    result.failed_flights = static_cast<int>(plan_.FlightCount());
    std::fill(scores.begin(), scores.end(), w.failure);
  } else {
    Fly(TunePlan::BatchContext(overrides, false), [&](study::FlightOutcome&& o) {
      const std::size_t i = o.record.index;
      const auto& t = plan_.scenarios[i / plan_.samples_per_scenario];
      scores[i] = FlightScore(o.record.metrics, reference_[i].metrics, w, t.gust, t.time_after_onset_s);
      if (o.record.metrics.failed) ++result.failed_flights;
    });
  }
  double sum = 0.0;
  for (double v : scores) sum += v;  // index order: the same sum whatever the threads
  result.mean = sum / static_cast<double>(scores.size());
  result.tail = Quantile(scores, w.tail_quantile);
  result.objective = result.mean + w.tail_weight * result.tail;
  if (!refused && plan_.settings.margins.Any()) {
    std::vector<std::string> nominal = plan_.settings.overrides;
    nominal.insert(nominal.end(), overrides.begin(), overrides.end());
    MeasureCandidateMargins(io::LoadScenario(plan_.scenarios.front().file, {nominal, plan_.settings.controller_file}),
                            plan_.settings.margins, &result);
    result.objective += w.failure * result.margin_shortfall;
  }
  return result;
}

void MeasureCandidateMargins(const io::Scenario& scenario, const MarginRequirements& requirements,
                             CandidateScore* score) {
  io::Scenario hover = analysis::HoverOperatingPoint(scenario);
  hover.simulation.duration_s = 66.0;
  score->gain_margin_db.reset();
  score->phase_margin_deg.reset();
  score->delay_margin_s.reset();
  const auto worst = [](std::optional<double>* into, const std::optional<double>& value) {
    if (value && (!*into || *value < **into)) *into = value;
  };
  for (const InjectionPoint point : {InjectionPoint::kActuatorThrustMain, InjectionPoint::kActuatorThrustTail,
                                     InjectionPoint::kActuatorTiltLon, InjectionPoint::kActuatorTiltLat}) {
    analysis::SweepSettings sweep;
    sweep.point = point;
    sweep.chirp.magnitude = analysis::DefaultChirpMagnitude(point);  // as `helitrack analyze` (docs/margins.md)
    sweep.chirp.start_frequency_hz = 0.05;
    sweep.chirp.stop_frequency_hz = 20.0;
    sweep.chirp.sweep_s = 60.0;
    sweep.chirp.start_time_s = 5.0;
    const analysis::LoopMeasurement m = analysis::MeasureLoopBreak(hover, sweep);
    if (m.flight_failed || m.coherent_points < 2) {  // a loop that diverges under a small sweep has no margin
      score->margin_shortfall = 1.0;
      return;
    }
    std::optional<double> gm = m.margins.gain_margin_up_db;
    if (m.margins.gain_margin_down_db && (!gm || -*m.margins.gain_margin_down_db < *gm))
      gm = -*m.margins.gain_margin_down_db;
    worst(&score->gain_margin_db, gm);
    worst(&score->phase_margin_deg, m.margins.phase_margin_deg);
    worst(&score->delay_margin_s, m.margins.delay_margin_s);
  }
  const auto shortfall = [](const std::optional<double>& value, double required) {
    if (!(required > 0.0) || !value) return 0.0;  // no requirement, or no crossover to fall short at
    return std::max(0.0, (required - *value) / required);
  };
  score->margin_shortfall = std::max({shortfall(score->gain_margin_db, requirements.min_gain_margin_db),
                                      shortfall(score->phase_margin_deg, requirements.min_phase_margin_deg),
                                      shortfall(score->delay_margin_s, requirements.min_delay_margin_s)});
}

TuneResult RunTune(const TunePlan& plan, const Evaluator& evaluator,
                   const std::function<void(const TuneResult& so_far, bool improved)>& on_evaluation,
                   const std::function<bool()>& stop_requested) {
  TuneResult result;
  std::map<std::vector<double>, CandidateScore> scored;
  double best = std::numeric_limits<double>::infinity();
  const UnitObjective objective = [&](const std::vector<double>& unit, Stage stage) {
    HistoryRow row;
    row.evaluation = static_cast<int>(result.history.size()) + 1;
    row.stage = stage;
    row.values = plan.Values(unit);
    const auto it = scored.find(row.values);
    row.cached = it != scored.end();
    row.score = row.cached ? it->second : evaluator.Score(row.values);
    if (!row.cached) scored.emplace(row.values, row.score);
    const bool improved = row.score.objective < best;
    if (improved) {
      best = row.score.objective;
      result.best_values = row.values;
      result.best_score = row.score;
    }
    if (stage == Stage::kStart) result.start_score = row.score;
    row.best_so_far = best;
    result.history.push_back(row);
    if (on_evaluation) on_evaluation(result, improved);
    return row.score.objective;
  };
  OptimiserSettings o;
  o.budget = plan.settings.budget;
  o.seed = plan.settings.seed;
  o.global_fraction = plan.settings.global_fraction;
  result.optimiser = Minimise(plan.Dimension(), plan.StartPoint(), objective, o, stop_requested);
  return result;
}

}  // namespace helitrack::tune
