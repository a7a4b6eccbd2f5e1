#pragma once
// What `helitrack analyze` and Python's helitrack.analyze compute (docs/margins.md): at hover trim, each break point's
// loop measured by a sweep of the nonlinear loop, the linear model's margins and poles beside it, and on request the
// stability boundaries of the nonlinear flight. One document, the content of analysis.json.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helitrack/io/scenario_io.hpp"
#include "helitrack/sim/closed_loop.hpp"

namespace helitrack::analysis {

struct AnalyzeSettings {
  std::vector<InjectionPoint> breaks;  ///< empty: the four actuator channels
  double from_hz = 0.05, to_hz = 20.0, sweep_s = 120.0;  ///< the chirp
  double magnitude = 0.0;                                ///< 0: DefaultChirpMagnitude of each break point
  bool bisect = false;  ///< also the delay and effectiveness boundaries of the nonlinear flight
  double max_delay_s = 0.5, max_factor = 20.0;  ///< their search ranges
};

/// The break points named (InjectionPointName), or io::ConfigError naming one that is none.
std::vector<InjectionPoint> BreakPointsNamed(const std::vector<std::string>& names);

/// The hover operating point of `scenario` flown as long as the sweep needs (5 s to settle, the sweep, 1 s): the
/// flight whose work the caller checks. io::ConfigError for a chirp that is not 0 < from < to with a positive sweep.
io::Scenario AnalysisFlight(const io::Scenario& scenario, const AnalyzeSettings& settings);

/// The analysis document of `scenario` (analysis.json's content).
nlohmann::json Analyze(const io::Scenario& scenario, const AnalyzeSettings& settings);

}  // namespace helitrack::analysis
