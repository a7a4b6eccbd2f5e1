#pragma once
// Classical fixed-step fourth-order Runge-Kutta, over any state type that forms a vector space with `+` and
// scalar `*` (Eigen vectors, helitrack::PlantState, plain doubles).
#include <utility>

namespace helitrack {

/// One RK4 step of x' = f(t, x) from (t, x) over h. `f` is called four times and must not keep references.
template <class State, class Derivative>
State Rk4Step(Derivative&& f, double t, const State& x, double h) {
  const State k1 = f(t, x);
  const State k2 = f(t + 0.5 * h, x + (0.5 * h) * k1);
  const State k3 = f(t + 0.5 * h, x + (0.5 * h) * k2);
  const State k4 = f(t + h, x + h * k3);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace helitrack
