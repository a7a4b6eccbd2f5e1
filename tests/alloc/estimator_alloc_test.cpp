// The estimator's per-sample calls (IMU propagation, GNSS / magnetometer / baro fusion, output) allocate nothing.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/sim/sensor_profiles.hpp"
#include "helitrack/sim/sensors.hpp"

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

// The receiver's per-solution path (Gauss-Markov error, fix loss with its reported fix and accuracy) and the filter
// weighting by the report, checking it before the alignment, and estimating the magnetometer's hard iron.
TEST(ErrorStateEkfAllocation, ReceiverWithCorrelatedErrorAndFixLossAndWeightedFusionAllocateNothing) {
  GnssSensorSettings receiver = RtkSensorProfile().gnss;
  receiver.latency_s = 0.1;
  receiver.correlation_time_s = 1.0;
  receiver.fix_loss_start_s = 5.0;
  receiver.fix_loss_duration_s = 1.0;
  GnssSensor gnss(receiver);
  gnss.Reset(3);
  ErrorStateEkfSettings settings;
  settings.gnss_alignment_min_fix = GnssFixType::kRtkFixed;
  settings.hard_iron_sigma_t = 5e-6;  // and the hard-iron block beside the covariance
  ErrorStateEkf ekf(settings);
  const Vec3 field_body = RotationBodyToNed(Vec3(0.0, 0.0, 0.3)).transpose() * settings.magnetic_field_ned_t;
  const auto feed = [&](int k) {
    const double t = k * settings.imu_period_s;
    if (k % 20 == 0) gnss.Sample(t, Vec3(0.0, 0.0, -1.0), Vec3::Zero());
    GnssSample g;
    while (gnss.PopArrived(t, &g)) ekf.FeedGnss(g);
    if (k % 4 == 0) {
      ekf.FeedMagnetometer(MagnetometerSample{t, field_body});
      ekf.FeedBaro(BaroSample{t, 1.0});
    }
    ImuSample imu;
    imu.time_s = t;
    imu.accel_mps2 = Vec3(0.0, 0.0, -9.81);
    ekf.FeedImu(imu);
  };
  for (int k = 0; k < 800; ++k) feed(k);
  EstimatorOutput out;
  ASSERT_NE(ekf.Output(&out), EstimatorStatus::kAligning);
  test::AllocationScope scope;
  for (int k = 800; k < 1600; ++k) {  // 4 to 8 s: through the fix loss and the recovery
    feed(k);
    ekf.Output(&out);
  }
  EXPECT_EQ(scope.Allocations(), 0u);
  EXPECT_GT(ekf.counters().gnss_position_fused, 30);
}

}  // namespace
}  // namespace helitrack
