#include "helitrack/tune/optimiser.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

namespace helitrack::tune {

const char* StageName(Stage stage) {
  switch (stage) {
    case Stage::kStart:
      return "start";
    case Stage::kGlobal:
      return "global";
    case Stage::kLocal:
      return "local";
  }
  return "?";
}

StagePlan PlanStages(std::size_t dimension, const OptimiserSettings& settings) {
  const int n = static_cast<int>(dimension);
  const int after_start = settings.budget - 1;
  StagePlan plan;
  int local = static_cast<int>(std::lround((1.0 - settings.global_fraction) * after_start));
  if (local < 2 * n + 2) local = 0;  // BOBYQA's quadratic model needs 2n + 1 points before its first step
  plan.global_evaluations = after_start - local;
  if (plan.global_evaluations < n + 1) {  // too little for a population: everything to the global stage
    plan.global_evaluations = after_start;
    local = 0;
  }
  plan.local_evaluations = local;
  const int full_population = 10 * (n + 1);
  plan.global_population =
      3 * full_population <= plan.global_evaluations ? full_population : std::max(n + 1, plan.global_evaluations / 3);
  return plan;
}

namespace {

// What the NLopt callbacks share: the user's objective, the budget, the best point, the first exception.
struct Run {
  const UnitObjective* objective = nullptr;
  const std::function<bool()>* stop_requested = nullptr;
  int budget = 0;
  int evaluations = 0;
  Stage stage = Stage::kStart;
  std::vector<double> best_point;
  double best_value = std::numeric_limits<double>::infinity();
  bool stopped = false;
  std::exception_ptr error;
  nlopt::opt* active = nullptr;

  // Returns the value for NLopt, or forces the stage to stop (budget spent, stop requested, an exception).
  double Evaluate(const std::vector<double>& x) {
    if (error || evaluations >= budget || stopped) {
      if (active) active->force_stop();
      return best_value;
    }
    if (*stop_requested && (*stop_requested)()) {
      stopped = true;
      if (active) active->force_stop();
      return best_value;
    }
    std::vector<double> point(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) point[i] = std::clamp(x[i], 0.0, 1.0);  // NLopt may step a hair out
    double value = 0.0;
    try {
      value = (*objective)(point, stage);
      if (!std::isfinite(value)) throw std::runtime_error("the objective returned a value that is not finite");
    } catch (...) {
      error = std::current_exception();
      if (active) active->force_stop();
      return best_value;
    }
    ++evaluations;
    if (value < best_value) {  // the first of equal values is kept: the result does not depend on later ties
      best_value = value;
      best_point = point;
    }
    return value;
  }
};

double Callback(const std::vector<double>& x, std::vector<double>& gradient, void* data) {
  (void)gradient;  // derivative-free algorithms only
  return static_cast<Run*>(data)->Evaluate(x);
}

// Runs one NLopt stage from `x`; NLopt's own result codes (maximum evaluations, forced stop, round-off) all end the
// stage the same way: the best point is tracked by Run, not taken from NLopt.
void RunStage(Run* run, nlopt::algorithm algorithm, std::size_t dimension, std::vector<double> x, int evaluations,
              int population, double initial_step, double xtol) {
  nlopt::opt opt(algorithm, static_cast<unsigned>(dimension));
  opt.set_lower_bounds(std::vector<double>(dimension, 0.0));
  opt.set_upper_bounds(std::vector<double>(dimension, 1.0));
  opt.set_min_objective(Callback, run);
  opt.set_maxeval(evaluations);
  if (population > 0) opt.set_population(static_cast<unsigned>(population));
  if (initial_step > 0.0) opt.set_initial_step(initial_step);
  if (xtol > 0.0) opt.set_xtol_abs(xtol);
  run->active = &opt;
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const nlopt::forced_stop&) {
  } catch (const nlopt::roundoff_limited&) {
  } catch (const std::runtime_error&) {
    // NLopt's generic failure (e.g. a stage that cannot start from the point): the best point so far stands,
    // unless our own objective threw, which Minimise rethrows.
  }
  run->active = nullptr;
}

}  // namespace

OptimiserResult Minimise(std::size_t dimension, const std::vector<double>& start, const UnitObjective& objective,
                         const OptimiserSettings& settings, const std::function<bool()>& stop_requested) {
  if (dimension == 0) throw std::invalid_argument("nothing to search: give at least one parameter");
  if (settings.budget < static_cast<int>(dimension) + 1) {
    throw std::invalid_argument("a budget of " + std::to_string(settings.budget) + " evaluations cannot search " +
                                std::to_string(dimension) + " parameters: it needs at least " +
                                std::to_string(dimension + 1) + " (the start point and one per parameter)");
  }
  if (start.size() != dimension ||
      std::any_of(start.begin(), start.end(), [](double u) { return !(u >= 0.0 && u <= 1.0); })) {
    throw std::invalid_argument("the start point must lie in the unit cube");
  }
  const std::function<bool()> never = [] { return false; };
  Run run;
  run.objective = &objective;
  run.stop_requested = stop_requested ? &stop_requested : &never;
  run.budget = settings.budget;
  run.Evaluate(start);

  const StagePlan plan = PlanStages(dimension, settings);
  OptimiserResult result;
  if (!run.error && !run.stopped && plan.global_evaluations > 0) {
    nlopt::srand(settings.seed);
    run.stage = Stage::kGlobal;
    RunStage(&run, nlopt::GN_CRS2_LM, dimension, run.best_point, plan.global_evaluations, plan.global_population, 0.0,
             0.0);
    result.global_algorithm = nlopt::algorithm_name(nlopt::GN_CRS2_LM);
  }
  if (!run.error && !run.stopped && plan.local_evaluations > 0 && run.evaluations < run.budget) {
    run.stage = Stage::kLocal;
    RunStage(&run, nlopt::LN_BOBYQA, dimension, run.best_point, run.budget - run.evaluations, 0,
             settings.local_initial_step, settings.local_xtol);
    result.local_algorithm = nlopt::algorithm_name(nlopt::LN_BOBYQA);
  }
  if (run.error) std::rethrow_exception(run.error);
  result.best_point = run.best_point;
  result.best_value = run.best_value;
  result.evaluations = run.evaluations;
  result.stopped = run.stopped;
  return result;
}

}  // namespace helitrack::tune
