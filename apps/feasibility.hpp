#pragma once
// The commands' name for the reference check before flight, which lives in the library
// (helitrack/study/feasibility.hpp).
#include "helitrack/study/feasibility.hpp"

namespace helitrack::app {

using study::CheckScenarioFeasibility;
using study::FeasibilityToJson;

}  // namespace helitrack::app
