#pragma once
// The seam between the sensors and the controllers: a state estimator takes IMU samples at the IMU rate and the
// slower, possibly delayed aiding measurements (GNSS, heading, barometric altitude) and outputs the `Measurement`
// every controller already takes, plus its uncertainty and a status (docs/sensing.md). PerfectEstimator passes the
// true state through (the behaviour before estimators existed); ErrorStateEkf (error_state_ekf.hpp) is the filter.
#include <array>
#include <cstdint>

#include "helitrack/math/types.hpp"
#include "helitrack/model/measurement.hpp"

namespace helitrack {

/// One IMU sample: body-axis angular rate and specific force (what an accelerometer measures, f = a - g, body
/// axes; at rest and level it reads (0, 0, -g)) at the instant time_s.
struct ImuSample {
  double time_s = 0.0;
  Vec3 gyro_radps = Vec3::Zero();
  Vec3 accel_mps2 = Vec3::Zero();
  /// Axes that read at full scale, as an IMU driver flags them (PX4's delta_vel_clipping): the true value lies
  /// beyond the range by an amount the sample does not tell.
  std::array<bool, 3> gyro_clipped{};
  std::array<bool, 3> accel_clipped{};
};

/// The kind of fix a receiver reports, from worst to best (u-blox UBX-NAV-PVT: fixType 3 is a 3-D fix, carrSoln 1 a
/// float and 2 a fixed carrier-phase, RTK, solution).
enum class GnssFixType { kThreeD = 0, kRtkFloat = 1, kRtkFixed = 2 };

const char* ToString(GnssFixType f);

/// One GNSS solution. time_s is its time of validity (when the antenna was where it says), not its arrival.
struct GnssSample {
  double time_s = 0.0;
  Vec3 position_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< ground velocity
  GnssFixType fix_type = GnssFixType::kThreeD;
  /// The receiver's own 1-sigma accuracy estimates of this solution, as UBX-NAV-PVT reports them: hAcc (per
  /// horizontal axis), vAcc (down) and sAcc (per velocity axis). Zero: not reported (the estimator then assumes its
  /// own figures) [m], [m], [m/s].
  double horizontal_accuracy_m = 0.0;
  double vertical_accuracy_m = 0.0;
  double speed_accuracy_mps = 0.0;
};

/// A magnetometer sample: the magnetic field in body axes [T] at time_s.
struct MagnetometerSample {
  double time_s = 0.0;
  Vec3 field_body_t = Vec3::Zero();
};

/// A direct yaw measurement (dual-antenna GNSS heading) [rad] valid at time_s.
struct YawSample {
  double time_s = 0.0;
  double yaw_rad = 0.0;
};

/// Barometric altitude (up, relative to an arbitrary datum the estimator calibrates at alignment) [m].
struct BaroSample {
  double time_s = 0.0;
  double altitude_m = 0.0;
};

enum class EstimatorStatus {
  kOk = 0,
  kAligning,       ///< not yet aligned: the output is not a navigation solution (zeros, or the last truth)
  kDeadReckoning,  ///< no GNSS fused for longer than the outage timeout: IMU-only, covariance growing
  kFault,          ///< a non-finite input or state: the output holds the last good solution
};

/// True when the output may be flown on (kOk, or kDeadReckoning whose covariance says how far to trust it).
constexpr bool IsUsable(EstimatorStatus s) { return s == EstimatorStatus::kOk || s == EstimatorStatus::kDeadReckoning; }

const char* ToString(EstimatorStatus s);

/// Counters of what the estimator did with its aiding measurements since Reset.
struct EstimatorCounters {
  long gnss_position_fused = 0;
  long gnss_position_rejected = 0;  ///< failed the chi-square innovation gate
  long gnss_velocity_fused = 0;
  long gnss_velocity_rejected = 0;
  long heading_fused = 0;
  long heading_rejected = 0;
  long baro_fused = 0;
  long baro_rejected = 0;
  long late_dropped = 0;  ///< older than the fusion horizon when they arrived (not fused)
  long resets = 0;        ///< position/velocity reset to GNSS after persistent rejection
  long imu_clipped = 0;   ///< IMU samples with an axis at full scale (their lost part widens the covariance)
};

/// What an estimator outputs at one instant.
struct EstimatorOutput {
  Measurement measurement;                 ///< position, ground velocity, Euler angles, body rates of the vehicle
  Vec3 position_sigma_m = Vec3::Zero();    ///< 1-sigma, NED
  Vec3 velocity_sigma_mps = Vec3::Zero();  ///< 1-sigma, NED
  Vec3 attitude_sigma_rad = Vec3::Zero();  ///< 1-sigma of the attitude error about the NED axes
  Vec3 gyro_bias_radps = Vec3::Zero();     ///< estimated
  Vec3 accel_bias_mps2 = Vec3::Zero();     ///< estimated
  Vec3 gnss_position_innovation_m = Vec3::Zero();  ///< of the last GNSS solution fused or rejected, NED
  EstimatorStatus status = EstimatorStatus::kAligning;
  /// false: dead-reckoned past the estimator's limit (ErrorStateEkfSettings::dead_reckoning_limit_s); the position
  /// and horizontal velocity are not to be flown on, the sigmas above say how far they have drifted. The attitude,
  /// rates and the baro-aided height stay usable.
  bool position_valid = true;
  /// Steps of the estimate that are no motion of the vehicle, for whoever flies it to take out (PX4 EKF2's
  /// xy_reset_counter / delta_xy and vxy_reset_counter / delta_vxy in vehicle_local_position, which its position
  /// controller adds to its setpoints): a reset to GNSS after persistent rejection, and the first GNSS position
  /// fused after dead reckoning, which corrects at once what the dead reckoning accumulated. Counted since Reset;
  /// the deltas are the last one's steps of measurement.position_ned_m and velocity_ned_mps [m], [m/s].
  long reset_count = 0;
  Vec3 position_reset_ned_m = Vec3::Zero();
  Vec3 velocity_reset_ned_mps = Vec3::Zero();
};

/// A state estimator. Every Feed/Output call never allocates and never throws. Measurements may be fed in any
/// order relative to the IMU as long as each arrives no later than the estimator's fusion horizon allows.
class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  virtual void Reset() noexcept = 0;
  virtual void FeedImu(const ImuSample& sample) noexcept = 0;
  virtual void FeedGnss(const GnssSample& sample) noexcept = 0;
  virtual void FeedMagnetometer(const MagnetometerSample& sample) noexcept = 0;
  virtual void FeedYaw(const YawSample& sample) noexcept = 0;
  virtual void FeedBaro(const BaroSample& sample) noexcept = 0;
  /// The estimate at the time of the latest IMU sample.
  virtual EstimatorStatus Output(EstimatorOutput* output) const noexcept = 0;
  virtual const EstimatorCounters& counters() const noexcept = 0;
  /// How long the vehicle must sit at rest before take-off for the output to be flown on: the estimator's alignment
  /// and whatever it runs behind the newest sample [s]. The simulator runs the sensors that long, and a little more,
  /// before t = 0 (SensingLoop::AlignAtRest).
  [[nodiscard]] virtual double AlignmentTimeS() const noexcept { return 0.0; }
};

/// Perfect feedback: the true state, set by the simulator with SetTruth, passed through unchanged with zero
/// covariance. Ignores every sensor sample.
class PerfectEstimator final : public StateEstimator {
 public:
  void Reset() noexcept override { truth_ = Measurement{}; }
  void SetTruth(const Measurement& truth) noexcept { truth_ = truth; }
  void FeedImu(const ImuSample&) noexcept override {}
  void FeedGnss(const GnssSample&) noexcept override {}
  void FeedMagnetometer(const MagnetometerSample&) noexcept override {}
  void FeedYaw(const YawSample&) noexcept override {}
  void FeedBaro(const BaroSample&) noexcept override {}
  EstimatorStatus Output(EstimatorOutput* output) const noexcept override {
    *output = EstimatorOutput{};
    output->measurement = truth_;
    output->status = EstimatorStatus::kOk;
    return output->status;
  }
  const EstimatorCounters& counters() const noexcept override { return counters_; }

 private:
  Measurement truth_;
  EstimatorCounters counters_;
};

}  // namespace helitrack
