#include "helitrack/control/status.hpp"

namespace helitrack {

const char* ToString(ControlStatus s) {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kSaturated: return "saturated";
    case ControlStatus::kSolverIterationLimit: return "solver_iteration_limit";
    case ControlStatus::kInfeasible: return "infeasible";
    case ControlStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace helitrack
