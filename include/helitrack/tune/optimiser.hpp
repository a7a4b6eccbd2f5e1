#pragma once
// The optimiser of `helitrack tune` (docs/tuning.md): NLopt's controlled random search with local mutation (CRS2-LM,
// Kaelo and Ali 2006) over the box, then BOBYQA (Powell 2009) from the best point found, both on the unit cube
// [0, 1]^n into which the tuner maps its search space. The objective is a black box (a batch of closed-loop
// flights), so both stages are derivative-free. Deterministic for a seed: NLopt's generator is seeded before the
// global stage, and nothing else draws from it.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace helitrack::tune {

struct OptimiserSettings {
  int budget = 100;               ///< objective evaluations in all, the start point included; >= dimension + 1
  unsigned long long seed = 1;    ///< NLopt's generator (the global stage's random points)
  double global_fraction = 0.6;   ///< share of the budget (after the start point) given to the global stage
  double local_initial_step = 0.1;  ///< BOBYQA's initial trust radius, in unit-cube coordinates
  double local_xtol = 1e-4;       ///< BOBYQA stops when its trust radius falls below this (unit cube)
};

/// Where an evaluation was asked for.
enum class Stage { kStart, kGlobal, kLocal };
const char* StageName(Stage stage);

/// The objective on the unit cube: the point (every coordinate in [0, 1]) and the stage asking. It must return a
/// finite value; an exception stops the optimisation and is rethrown by Minimise.
using UnitObjective = std::function<double(const std::vector<double>& unit_point, Stage stage)>;

struct OptimiserResult {
  std::vector<double> best_point;  ///< unit cube
  double best_value = 0.0;
  int evaluations = 0;  ///< objective calls made
  bool stopped = false;  ///< ended by stop_requested before the budget
  std::string global_algorithm, local_algorithm;  ///< NLopt's names of the stages run (empty: not run)
};

/// The global stage's budget and population for a dimension and a total budget (the start point excluded): CRS2
/// needs a population of at least n + 1 points; NLopt's default 10 (n + 1) is kept when the stage can afford three
/// generations of it, else the population shrinks to a third of the stage, never below n + 1.
struct StagePlan {
  int global_evaluations = 0;
  int global_population = 0;
  int local_evaluations = 0;  ///< 0: no local stage (BOBYQA needs 2n + 2 evaluations to build its model)
};
StagePlan PlanStages(std::size_t dimension, const OptimiserSettings& settings);

/// Minimises `objective` over [0, 1]^dimension from `start`: one evaluation at the start point, the global stage,
/// then the local stage from the best point so far, within settings.budget evaluations in all. `stop_requested`
/// (may be empty) is polled before each evaluation: when it returns true the optimisation ends with the best so far.
/// Throws std::invalid_argument for a budget below dimension + 1, a start outside the cube or a dimension of 0.
OptimiserResult Minimise(std::size_t dimension, const std::vector<double>& start, const UnitObjective& objective,
                         const OptimiserSettings& settings, const std::function<bool()>& stop_requested = {});

}  // namespace helitrack::tune
