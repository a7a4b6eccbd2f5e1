// The higher-fidelity plant and the turbulence generator run once per simulation sample: no heap allocation.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "helitrack/math/rk4.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/sim/turbulence.hpp"

namespace helitrack {
namespace {

TEST(PlantFidelityAllocation, PlantStepWithEveryOptionAndTurbulenceStepDoNotAllocate) {
  const HelicopterParameters p;
  PlantOptions o;
  o.force_model = ForceModel::kFull;
  o.rotor_flapping = o.flapping_rate_coupling = o.servo_dynamics = o.fuselage_drag = true;
  const RotorInputs u{p.WeightN(), 4.2, 0.01, 0.02};
  PlantState x = InitializeActuatorsAtTrim(p, o, PlantState{}, u);
  DrydenTurbulenceOptions turbulence_options;
  DrydenTurbulence turbulence(turbulence_options);
  Disturbance d;
  const auto f = [&](double, const PlantState& s) { return PlantDerivative(p, o, s, u, d); };
  d.wind_air_ned_mps = turbulence.Step(10.0, 0.0);  // warm-up
  x = Rk4Step(f, 0.0, x, 1e-3);
  test::AllocationScope scope;
  for (int i = 0; i < 100; ++i) {
    d.wind_air_ned_mps = turbulence.Step(10.0, x.velocity_ned_mps.norm());
    x = Rk4Step(f, i * 1e-3, x, 1e-3);
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_TRUE(x.AllFinite());
}

}  // namespace
}  // namespace helitrack
