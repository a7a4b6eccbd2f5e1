#pragma once
// Status reported by every control step. Steps never throw: they return a status and a defined output.

namespace helitrack {

enum class ControlStatus {
  kOk = 0,
  kSaturated,            ///< a limit was applied to the output (reported, not hidden)
  kSolverIterationLimit, ///< an iterative solver hit its cap; the output is its best feasible iterate
  kInfeasible,           ///< the constraints admit no solution; the output is the safe fallback
  kInvalidInput,         ///< a non-finite or out-of-domain input; the output is the safe fallback
};

/// True when the output can be used as computed (kOk or kSaturated).
constexpr bool IsUsable(ControlStatus s) { return s == ControlStatus::kOk || s == ControlStatus::kSaturated; }

const char* ToString(ControlStatus s);

}  // namespace helitrack
