// The estimator's per-sample calls (IMU propagation, GNSS / magnetometer / baro fusion, output) allocate nothing.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/math/rotation.hpp"

namespace helitrack {
namespace {

TEST(ErrorStateEkfAllocation, FeedAndOutputAllocateNothing) {
  ErrorStateEkfSettings settings;
  settings.imu_position_body_m = Vec3(0.1, 0.0, 0.05);
  ErrorStateEkf ekf(settings);
  const Vec3 field_body = RotationBodyToNed(Vec3(0.0, 0.0, 0.3)).transpose() * settings.magnetic_field_ned_t;
  const auto feed = [&](int k) {
    const double t = k * settings.imu_period_s;
    if (k % 20 == 0) ekf.FeedGnss(GnssSample{t - 0.1, Vec3(0.001 * k, 0.0, -1.0), Vec3(0.2, 0.0, 0.0)});
    if (k % 4 == 0) {
      ekf.FeedMagnetometer(MagnetometerSample{t, field_body});
      ekf.FeedBaro(BaroSample{t, 1.0});
    }
    ImuSample imu;
    imu.time_s = t;
    imu.gyro_radps = Vec3(0.01, -0.02, 0.03);
    imu.accel_mps2 = Vec3(0.05, 0.0, -9.81);
    ekf.FeedImu(imu);
  };
  for (int k = 0; k < 800; ++k) feed(k);  // aligned after 2 s, then fusing
  EstimatorOutput out;
  ASSERT_NE(ekf.Output(&out), EstimatorStatus::kAligning);
  test::AllocationScope scope;
  for (int k = 800; k < 1600; ++k) {
    feed(k);
    ekf.Output(&out);
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_GT(ekf.counters().gnss_position_fused, 0);
}

}  // namespace
}  // namespace helitrack
