#include "helitrack/io/work_limits.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <variant>

#include "helitrack/io/config_reader.hpp"

namespace helitrack::io {
namespace {

std::string Beyond(const std::string& lift) { return fmt::format(" (give {} to run it anyway)", lift); }

std::string PeriodKey(const ControllerConfig& c) { return "controller." + c.SamplePeriodKey(); }

// The MPC of the controller, when it has one.
const OuterLoopMpcSettings* Mpc(const ControllerConfig& c) {
  const auto* mpc = std::get_if<MpcBacksteppingSettings>(&c.settings);
  return mpc ? &mpc->outer : nullptr;
}

}  // namespace

WorkEstimate EstimateWork(const Scenario& s) {
  WorkEstimate e;
  const double duration = s.simulation.duration_s;
  e.plant_steps = duration / s.simulation.plant_step_s;
  e.controller_samples = std::floor(duration / s.controller.SamplePeriod()) + 1.0;
  e.sample_memory_bytes = e.controller_samples * static_cast<double>(sizeof(SimulationSample) + sizeof(double));
  if (const OuterLoopMpcSettings* mpc = Mpc(s.controller)) {
    const OuterLoopMpcSettings& o = *mpc;
    e.mpc_horizon = std::max({o.height.cost_horizon, o.height.control_horizon, o.horizontal.cost_horizon,
                              o.horizontal.control_horizon});
  }
  return e;
}

namespace {

void CheckWorkLimitsOf(const Scenario& s, const std::string& lift);

}  // namespace

// The messages name the settings' places (LocateSettings): the limits are checks on values read from files.
void CheckWorkLimits(const Scenario& s, const std::string& lift) {
  try {
    CheckWorkLimitsOf(s, lift);
  } catch (const ConfigError& e) {
    throw ConfigError(LocateSettings(s, e.what()));
  }
}

namespace {

void CheckWorkLimitsOf(const Scenario& s, const std::string& lift) {
  const WorkEstimate e = EstimateWork(s);
  const double duration = s.simulation.duration_s;
  if (e.plant_steps > kMaxPlantSteps)
    throw ConfigError(fmt::format("duration_s = {:g} s at plant.step_s = {:g} s is {:.3g} plant steps, beyond the "
                                  "limit of {:.3g}{}",
                                  duration, s.simulation.plant_step_s, e.plant_steps, kMaxPlantSteps, Beyond(lift)));
  if (e.controller_samples > kMaxControllerSamples)
    throw ConfigError(fmt::format("duration_s = {:g} s at {} = {:g} s is {:.3g} controller samples, beyond the limit "
                                  "of {:.3g}{}",
                                  duration, PeriodKey(s.controller), s.controller.SamplePeriod(), e.controller_samples,
                                  kMaxControllerSamples, Beyond(lift)));
  const OuterLoopMpcSettings* mpc = Mpc(s.controller);
  if (mpc == nullptr) return;
  const OuterLoopMpcSettings& o = *mpc;
  const std::pair<const char*, int> horizons[] = {{"height.cost_horizon", o.height.cost_horizon},
                                                  {"height.control_horizon", o.height.control_horizon},
                                                  {"horizontal.cost_horizon", o.horizontal.cost_horizon},
                                                  {"horizontal.control_horizon", o.horizontal.control_horizon}};
  for (const auto& [key, value] : horizons) {
    if (value > kMaxMpcHorizon)
      throw ConfigError(fmt::format("controller.outer.{} = {} is beyond the limit of {} steps{}", key, value,
                                    kMaxMpcHorizon, Beyond(lift)));
  }
  if (o.qp_max_iterations > kMaxQpIterations)
    throw ConfigError(fmt::format("controller.outer.qp_max_iterations = {} is beyond the limit of {}{}",
                                  o.qp_max_iterations, kMaxQpIterations, Beyond(lift)));
  if (o.qp_max_disk_passes > kMaxQpDiskPasses)
    throw ConfigError(fmt::format("controller.outer.qp_max_disk_passes = {} is beyond the limit of {}{}",
                                  o.qp_max_disk_passes, kMaxQpDiskPasses, Beyond(lift)));
}

}  // namespace

void CheckStudyLimits(const Scenario& s, double flights, const std::string& flights_key, const std::string& lift) {
  CheckWorkLimits(s, lift);
  if (flights > kMaxStudyFlights)
    throw ConfigError(fmt::format("{} makes {:.3g} flights, beyond the limit of {:.3g}{}", flights_key, flights,
                                  kMaxStudyFlights, Beyond(lift)));
  const double steps = flights * EstimateWork(s).plant_steps;
  if (steps > kMaxStudyPlantSteps)
    throw ConfigError(fmt::format("{} makes {:.3g} flights of {:.3g} plant steps each (duration_s / plant.step_s), "
                                  "{:.3g} in all, beyond the limit of {:.3g}{}",
                                  flights_key, flights, EstimateWork(s).plant_steps, steps, kMaxStudyPlantSteps,
                                  Beyond(lift)));
}

}  // namespace helitrack::io
