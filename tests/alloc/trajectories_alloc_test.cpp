// Sampling a reference allocates nothing, for every trajectory and yaw mode (construction may).
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "allocation_counter.hpp"
#include "helitrack/control/trajectories/lemniscate.hpp"
#include "helitrack/control/trajectories/orbit.hpp"
#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/control/trajectories/sampled_path.hpp"
#include "helitrack/control/trajectories/waypoints.hpp"
#include "helitrack/control/trajectories/yaw.hpp"

namespace helitrack {
namespace {

TEST(TrajectoryAllocation, SampleAllocatesNothing) {
  std::vector<std::unique_ptr<Trajectory>> all;
  all.push_back(std::make_unique<LemniscateTrajectory>(LemniscateSettings{}));
  all.push_back(std::make_unique<OrbitTrajectory>(OrbitSettings{}));
  all.push_back(std::make_unique<PirouetteTrajectory>(PirouetteSettings{}));
  WaypointSettings route;
  route.waypoints_ned_m = {Vec3(0, 0, -2), Vec3(5, 0, -2), Vec3(5, 5, -2)};
  all.push_back(std::make_unique<WaypointTrajectory>(route));
  PathSamples samples;
  for (int i = 0; i < 10; ++i) {
    samples.times_s.push_back(i);
    samples.positions_ned_m.push_back(Vec3(i, 0.1 * i * i, -2));
    samples.yaws_rad.push_back(0.5 * i);
  }
  all.push_back(std::make_unique<SampledPathTrajectory>(samples));
  for (const YawMode mode : {YawMode::kFixed, YawMode::kAlongVelocity, YawMode::kTowardsPoint, YawMode::kSchedule}) {
    YawSettings yaw;
    yaw.mode = mode;
    yaw.unwrap_horizon_s = 30.0;
    yaw.schedule_times_s = {1.0, 2.0, 5.0};
    yaw.schedule_yaws_rad = {0.0, 4.0, 1.0};
    yaw.point_ned_m = Vec3(1.0, 1.0, 0.0);
    all.push_back(std::make_unique<YawedTrajectory>(std::make_unique<LemniscateTrajectory>(LemniscateSettings{}), yaw));
  }
  double sum = 0.0;
  test::AllocationScope scope;
  for (const auto& trajectory : all)
    for (int k = -10; k < 400; ++k) sum += trajectory->Sample(0.1 * k).position_ned_m.x() + trajectory->Sample(0.1 * k).yaw_rad;
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace helitrack
