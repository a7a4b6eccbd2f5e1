// MpcBacksteppingController::Step, the whole cascade, allocates nothing: the samples that run the MPC (every 20th
// in the paper configuration) and the inner-only samples between them, for both outer-loop solvers and the
// invalid-input path. Construction may allocate; it happens before the scope.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "allocation_counter.hpp"
#include "helitrack/control/mpc_backstepping_controller.hpp"
#include "helitrack/control/reference.hpp"

namespace helitrack {
namespace {

TEST(MpcBacksteppingAllocation, StepAllocatesNothingOnMpcAndInnerOnlySamples) {
  const HelicopterParameters params;
  const HelixTrajectory helix(HelixSettings{});
  for (const OuterLoopSolver solver : {OuterLoopSolver::kScaledGain, OuterLoopSolver::kTextbook}) {
    MpcBacksteppingSettings settings;
    settings.outer.solver = solver;
    settings.inner = PaperBacksteppingSettings(params);
    settings.inner_sample_time_s = kBacksteppingRecommendedSamplePeriodS;
    MpcBacksteppingController controller(params, settings);
    const int steps_per_mpc = static_cast<int>(std::lround(settings.outer.sample_time_s / settings.inner_sample_time_s));
    ASSERT_GT(steps_per_mpc, 1);  // so that the loop below sees inner-only samples
    std::mt19937_64 rng(66);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Measurement m;
    ControllerOutput out;
    controller.Step(m, helix.Sample(0.0), &out);  // warm-up
    test::AllocationScope scope;
    for (int k = 1; k <= 10 * steps_per_mpc; ++k) {  // 10 MPC samples, 190 inner-only samples
      const double t = k * settings.inner_sample_time_s;
      const ReferenceSample ref = helix.Sample(t);
      m.time_s = t;
      m.position_ned_m = ref.position_ned_m + Vec3(u(rng), u(rng), u(rng));
      m.velocity_ned_mps = ref.velocity_ned_mps + Vec3(u(rng), u(rng), u(rng));
      m.euler_rad = Vec3(0.1 * u(rng), 0.1 * u(rng), ref.yaw_rad + 0.1 * u(rng));
      m.omega_body_radps = Vec3(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
      controller.Step(m, ref, &out);
      if (k % 37 == 0) {  // the invalid-input path too
        Measurement bad = m;
        bad.euler_rad.x() = std::numeric_limits<double>::quiet_NaN();
        controller.Step(bad, ref, &out);
      }
    }
    EXPECT_EQ(scope.Allocations(), 0u);
    controller.Reset();
  }
}

}  // namespace
}  // namespace helitrack
