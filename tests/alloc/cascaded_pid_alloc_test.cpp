// The cascaded PID's per-sample call allocates nothing.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "helitrack/control/cascaded_pid.hpp"

namespace helitrack {
namespace {

TEST(CascadedPidAllocation, StepAllocatesNothing) {
  const HelicopterParameters p;
  CascadedPid pid(p, CascadedPidSettings{});
  Measurement m;
  m.euler_rad = Vec3(0.1, -0.05, 0.3);
  ReferenceSample ref;
  ref.position_ned_m = Vec3(1.0, 2.0, -3.0);
  ControllerOutput out;
  pid.Step(m, ref, &out);
  test::AllocationScope scope;
  for (int i = 0; i < 100; ++i) {
    m.time_s += 0.01;
    pid.Step(m, ref, &out);
  }
  EXPECT_EQ(scope.Allocations(), 0u);
}

}  // namespace
}  // namespace helitrack
