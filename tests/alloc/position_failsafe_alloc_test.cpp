// The position failsafe runs in every controller sample of a flight on estimated state: engaging, holding,
// recovering and rejoining allocate nothing.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "helitrack/sim/position_failsafe.hpp"

namespace helitrack {
namespace {

TEST(PositionFailsafeAllocation, EngageHoldRecoverAndRejoinAllocateNothing) {
  PositionFailsafe f;
  double sum = 0.0;
  test::AllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.01 * k;
    Measurement m;
    m.position_ned_m = Vec3(t, 0.5 * t, -1.0 - t);
    ReferenceSample r;
    r.position_ned_m = Vec3(t, 0.0, -1.0 - t);
    r.velocity_ned_mps = Vec3(1.0, 0.0, -1.0);
    sum += f.Apply(t < 2.0 || t >= 5.0, t, &m, &r) ? 1.0 : r.position_ned_m.x();
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_EQ(f.engagements(), 1);
  EXPECT_GT(sum, 0.0);
}

TEST(PositionFailsafeAllocation, ResetCompensationAllocatesNothing) {
  ResetCompensation c;
  EstimatorOutput e;
  double sum = 0.0;
  test::AllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.01 * k;
    if (k % 500 == 100) {  // resets while an earlier shift still decays
      ++e.reset_count;
      e.position_reset_ned_m = Vec3(0.5, -0.2, 0.01);
      e.velocity_reset_ned_mps = Vec3(0.1, 0.2, 0.0);
    }
    ReferenceSample r;
    r.position_ned_m = Vec3(t, 0.0, -1.0 - t);
    c.Apply(e, k % 700 < 50, t, &r);
    sum += r.position_ned_m.x();
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_EQ(c.resets(), 4);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace helitrack
