#pragma once
// Loop breaks measured on the nonlinear closed loop (sim/closed_loop.hpp): a logarithmic chirp added at a break
// point, the broken-loop response L = -S_dc / S_du from the cross-spectra (analysis/spectral.hpp), its coherence
// and its margins; and the stability boundaries the margins predict, found on the nonlinear flight by bisection:
// the smallest transport delay (plant.actuator_delay_s) and the actuator effectiveness at which it loses
// stability. This is what a user does with a real vehicle's sweep, and the check of any linear model.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "helitrack/sim/excitation.hpp"
#include "helitrack/analysis/margins.hpp"
#include "helitrack/analysis/spectral.hpp"
#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/closed_loop.hpp"

namespace helitrack::analysis {

/// The scenario at hover trim: the same vehicle, plant, controller and sensing, the reference a hover at the
/// initial position and heading, the gust and the turbulence off (the resolved settings say so).
io::Scenario HoverOperatingPoint(const io::Scenario& scenario);

/// The break points a sweep can open: the four actuator channels and the outer/inner interface's attitude and
/// thrust commands (InjectionPoint values).
bool IsBreakPoint(InjectionPoint point);

struct SweepSettings {
  InjectionPoint point = InjectionPoint::kActuatorTiltLon;
  /// The excitation; its start time is where it begins in the flight, its hold period is set to the controller's.
  LogChirpSettings chirp;
  /// Window lengths of CIFER's composite [s] (each at most the sweep's record).
  std::vector<double> windows_s = {2.0, 4.0, 8.0, 16.0};
  /// The composite's frequencies: `frequencies` points from the chirp's start to its stop frequency.
  int frequencies = 60;
  /// Points with coherence below this are left out of the margins (they are kept in the response).
  double min_coherence = 0.9;
};

struct LoopMeasurement {
  InjectionPoint point = InjectionPoint::kActuatorTiltLon;
  FrequencyResponse loop;  ///< L(j w), the composite
  LoopMargins margins;     ///< from the points with coherence >= min_coherence
  int coherent_points = 0;
  bool flight_failed = false;
  std::string failure_reason;
};

/// Flies `scenario` with the chirp at the break point and measures the loop there (the others closed). Throws
/// std::invalid_argument for a point that is not a break point, a chirp outside the flight, or a sweep too short
/// for its windows.
LoopMeasurement MeasureLoopBreak(const io::Scenario& scenario, const SweepSettings& settings);

/// How a nonlinear flight is judged stable: a doublet of `kick` on the channel at `kick_time_s`, then the peak
/// body rate in the last quarter of the flight must be below `decay_ratio` times its peak in the second quarter (the
/// response decays; a limit cycle keeps its amplitude) or below `quiet_radps` (it is at rest); a failed (diverged)
/// flight is unstable.
struct StabilityTest {
  InjectionPoint kick_point = InjectionPoint::kActuatorTiltLon;
  double kick = 0.005;
  double kick_time_s = 1.0;
  double kick_length_s = 0.2;
  double quiet_radps = 1e-4;
  double decay_ratio = 0.9;
};

/// Whether the flight of `scenario` is stable by `test` (the scenario's actuator path as it is set).
bool FlightIsStable(const io::Scenario& scenario, const StabilityTest& test);

/// The smallest transport delay (a whole number of plant steps, up to `max_delay_s`) at which the flight is
/// unstable, by bisection, on every channel (`channel` < 0: plant.actuator_delay_s) or on one channel alone (0-3:
/// T_M, T_T, a, b; plant.actuator_channel_delay_s, the check of that loop break's delay margin); nothing when the
/// flight is stable up to max_delay_s (or unstable without delay).
std::optional<double> DelayAtInstability(const io::Scenario& scenario, const StabilityTest& test, double max_delay_s,
                                         int channel = -1);

/// The actuator effectiveness factor on `channel` (0-3: T_M, T_T, a, b) beyond which the flight is unstable,
/// searched above 1 up to `max_factor` (`up`) or below 1 down to 1 / max_factor, by bisection to `relative_tol`;
/// nothing when it is stable over the whole range.
std::optional<double> EffectivenessAtInstability(const io::Scenario& scenario, const StabilityTest& test, int channel,
                                                 bool up, double max_factor, double relative_tol = 0.005);

/// The measurement as JSON: the margins (null where none) and the response (frequency, magnitude in dB, phase in
/// degrees unwrapped, coherence).
nlohmann::json LoopMeasurementToJson(const LoopMeasurement& measurement);

/// A response as a Bode plot reads it: frequency, magnitude in dB, phase in degrees unwrapped and shifted by whole
/// turns so that the phase at the crossover (or the first point) lies in (-360, 0].
nlohmann::json BodeToJson(const std::vector<double>& frequency_hz, const std::vector<std::complex<double>>& loop,
                          const std::optional<double>& crossover_hz);

/// The chirp amplitude `analyze` and the tuner's margin check inject at a break point: small against the hover trim
/// and the limits (1 % of the hover thrust on T_M, 0.1 N on T_T, 0.3 deg of rotor tilt or attitude command), large
/// against nothing (the simulation has no noise).
double DefaultChirpMagnitude(InjectionPoint point);
nlohmann::json MarginsToJson(const LoopMargins& margins);

}  // namespace helitrack::analysis
