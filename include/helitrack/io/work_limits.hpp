#pragma once
// How much work and memory a run or a study will take, estimated from its settings before anything flies, and the
// limits beyond which helitrack refuses to start unless told to (--allow-large-work): a typo such as
// duration_s=1e9 or plant.step_s=1e-9 is reported at once, naming the key, instead of running for hours or
// exhausting memory. docs/output-safety.md states the limits and what they cost.
#include <cstddef>
#include <string>

#include "helitrack/io/scenario_io.hpp"

namespace helitrack::io {

/// Plant steps of one flight (duration_s / plant.step_s): 5e7 is 50 000 s at the 1 ms step, a few minutes of
/// computation with the paper's controller (docs/output-safety.md has the measured rate).
inline constexpr double kMaxPlantSteps = 5e7;
/// Controller samples of one flight (duration_s / the controller period): 2e6 is 10 000 s at 200 Hz. Each is one
/// row of timeseries.csv (about 330 bytes); `run` streams them to disk, `compare` and `robustness --timeseries`
/// hold one SimulationSample (416 bytes) each in memory until they write.
inline constexpr double kMaxControllerSamples = 2e6;
/// MPC cost and control horizons (steps): the prediction matrices grow with N^2 and their set-up with N^3.
inline constexpr int kMaxMpcHorizon = 200;
/// Active-set iterations and disk passes of the constrained MPC, per sample.
inline constexpr int kMaxQpIterations = 10000;
inline constexpr int kMaxQpDiskPasses = 1000;
/// Flights of one study (samples x controllers) and their plant steps in all.
inline constexpr double kMaxStudyFlights = 1e5;
inline constexpr double kMaxStudyPlantSteps = 2e9;

/// The work of one flight.
struct WorkEstimate {
  double plant_steps = 0.0;         ///< RK4 steps of the plant
  double controller_samples = 0.0;  ///< controller steps, one logged sample each
  double sample_memory_bytes = 0.0;  ///< the logged samples, where they are held in memory
  int mpc_horizon = 0;              ///< the longest MPC horizon (0: no MPC)
};

/// The work of one flight of `scenario`.
WorkEstimate EstimateWork(const Scenario& scenario);

/// The flag that lifts the limits, as the CLI spells it.
inline constexpr const char* kAllowLargeWorkFlag = "--allow-large-work";
/// The same as Python spells it.
inline constexpr const char* kAllowLargeWorkArgument = "allow_large_work=True";

/// Throws ConfigError naming the key(s) and value(s) when a flight of `scenario` is beyond a limit above; the
/// message names `lift`, what lifts the limits (the CLI's flag, or Python's argument).
void CheckWorkLimits(const Scenario& scenario, const std::string& lift = kAllowLargeWorkFlag);

/// The same for a study of `flights` flights of `scenario`-like size (the per-flight limits, and the study's).
void CheckStudyLimits(const Scenario& scenario, double flights, const std::string& flights_key,
                      const std::string& lift = kAllowLargeWorkFlag);

}  // namespace helitrack::io
