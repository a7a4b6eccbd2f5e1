// The closed loop's plant step allocates nothing once the loop is built: with turbulence, a transport delay,
// signals at every kind of injection point and a sink subscribed (the controller's step-time log is reserved).
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/sim/closed_loop.hpp"

namespace helitrack {
namespace {

TEST(ClosedLoopAllocation, PlantStepsWithInjectionsDelayTurbulenceAndASinkAllocateNothing) {
  const HelicopterParameters p;
  SimulationSettings s;
  s.duration_s = 1.0;
  s.plant.servo_dynamics = s.plant.rotor_flapping = s.plant.fuselage_drag = true;
  s.turbulence.enabled = true;
  s.actuators.delay_s = 0.005;
  s.actuators.effectiveness = Vec4(0.9, 1.0, 1.0, 0.95);
  s.initial_state.position_ned_m = Vec3(0.0, 0.0, -10.0);
  const HoverTrajectory hover(Vec3(0.0, 0.0, -10.0), 0.0);
  CascadedPid pid(p, CascadedPidSettings{});
  ClosedLoop loop(p, s, hover, pid);
  for (const InjectionPoint point : {InjectionPoint::kActuatorTiltLon, InjectionPoint::kCommandRoll,
                                     InjectionPoint::kReferenceNorth, InjectionPoint::kForceBodyY,
                                     InjectionPoint::kFeedbackYaw}) {
    ASSERT_EQ(loop.Inject(point, [](double t) { return 1e-3 * std::sin(10.0 * t); }), InjectionError::kNone);
  }
  double sum = 0.0;
  loop.Subscribe([&sum](const SimulationSample& sample) { sum += sample.state.position_ned_m.z(); });
  loop.Step();  // warm-up
  test::AllocationScope scope;
  for (int i = 0; i < 500 && loop.Step(); ++i) {
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_FALSE(loop.failed()) << loop.failure_reason();
  EXPECT_LT(sum, 0.0);
}

}  // namespace
}  // namespace helitrack
