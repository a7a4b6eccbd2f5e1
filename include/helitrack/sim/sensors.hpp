#pragma once
// Seeded, deterministic sensor models between the plant and the estimator (docs/sensing.md): a strapdown IMU,
// a GNSS receiver with latency, a heading sensor (magnetometer or dual-antenna GNSS yaw) and a barometer. Each
// sensor owns a std::mt19937_64 seeded from the scenario's sensor seed, so a seed gives bit-identical streams (with
// one standard library: std::normal_distribution is implementation-defined). The datasheet numbers of the shipped
// sensor sets are in sim/sensor_profiles.hpp (docs/sensing.md names each source).
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/math/validation.hpp"
#include "helitrack/model/helicopter.hpp"

namespace helitrack {

struct ImuSensorSettings {
  double rate_hz = 200.0;
  double gyro_noise_density_radps_rthz = 0.0;   ///< white rate noise [rad/s/sqrt(Hz)]
  double accel_noise_density_mps2_rthz = 0.0;   ///< white specific-force noise [m/s^2/sqrt(Hz)]
  double gyro_bias_turn_on_sigma_radps = 0.0;   ///< constant bias drawn at Reset, 1-sigma per axis [rad/s]
  double accel_bias_turn_on_sigma_mps2 = 0.0;   ///< [m/s^2]
  double gyro_bias_random_walk_radps_rts = 0.0; ///< bias random walk [rad/s/sqrt(s)]
  double accel_bias_random_walk_mps2_rts = 0.0; ///< [m/s^2/sqrt(s)]
  Vec3 position_body_m = Vec3::Zero();          ///< IMU position relative to the centre of mass, body axes [m]
  double gyro_range_radps = 0.0;                ///< saturation, 0 = none [rad/s]
  double accel_range_mps2 = 0.0;                ///< saturation, 0 = none [m/s^2]
  double gyro_resolution_radps = 0.0;           ///< quantisation step, 0 = none [rad/s]
  double accel_resolution_mps2 = 0.0;           ///< [m/s^2]
};

struct GnssSensorSettings {
  double rate_hz = 10.0;
  double latency_s = 0.1;  ///< delivered this long after its time of validity [s]
  /// The time of validity each solution is stamped with minus the true one: 0 for a receiver whose delay is known
  /// exactly; 0.05 is a solution 0.05 s older than stamped, as with PX4's EKF2_GPS_DELAY set 0.05 s short of the
  /// true latency. The filter, which fuses at the stamp, is never told it; its horizon covers the latency the stamps
  /// show, latency_s - time_stamp_error_s (at least 0) [s].
  double time_stamp_error_s = 0.0;
  /// Position error 1-sigma per NED axis, in the nominal fix [m]: white, or a first-order Gauss-Markov process
  /// of this steady-state sigma (correlation_time_s).
  Vec3 position_sigma_m = Vec3::Zero();
  Vec3 velocity_sigma_mps = Vec3::Zero();   ///< white, per NED axis [m/s]
  /// Correlation time T of the position error, e_k+1 = exp(-dt / T) e_k + sqrt(1 - exp(-2 dt / T)) sigma w_k (a
  /// multipath-like error; its autocorrelation at lag tau is exp(-|tau| / T)). 0: white, the limit T -> 0 (the
  /// reader accepts only a positive value; the key absent is white) [s].
  double correlation_time_s = 0.0;
  GnssFixType fix_type = GnssFixType::kThreeD;  ///< the nominal fix, as reported
  /// Fix loss and recovery: in [start, start + duration) the receiver reports fix_loss_fix_type and its position
  /// error has the sigma fix_loss_position_sigma_m (the same unit process scaled: the solution jumps when the fix
  /// is lost and back when it recovers) [s], [m].
  double fix_loss_start_s = std::numeric_limits<double>::infinity();
  double fix_loss_duration_s = 0.0;
  GnssFixType fix_loss_fix_type = GnssFixType::kThreeD;
  Vec3 fix_loss_position_sigma_m = Vec3::Zero();
  double outage_start_s = std::numeric_limits<double>::infinity();  ///< no solutions in [start, start + duration)
  double outage_duration_s = 0.0;
};

enum class HeadingSensorType { kMagnetometer, kGnssYaw };

struct HeadingSensorSettings {
  HeadingSensorType type = HeadingSensorType::kMagnetometer;
  double rate_hz = 50.0;
  Vec3 field_ned_t = Vec3(2.5e-5, 0.0, 4.33e-5);  ///< Earth field at the site, NED [T]
  double magnetometer_noise_t = 0.0;               ///< white, per axis [T]
  Vec3 hard_iron_body_t = Vec3::Zero();            ///< residual hard-iron offset after calibration [T]
  double yaw_noise_rad = 0.0;                      ///< dual-antenna yaw, white [rad]
};

struct BaroSensorSettings {
  double rate_hz = 50.0;
  double noise_m = 0.0;                  ///< white altitude noise [m]
  double drift_random_walk_mrts = 0.0;   ///< slow drift as a random walk [m/sqrt(s)]
  double datum_offset_m = 0.0;           ///< constant: the barometer's altitude of the NED origin [m]
};

/// The sensors of a run. The defaults are noise-free (the `perfect` profile, whose sensors the simulator does not run).
struct SensorSettings {
  std::uint64_t seed = 1;
  ImuSensorSettings imu;
  GnssSensorSettings gnss;
  HeadingSensorSettings heading;
  BaroSensorSettings baro;
};

/// The scalar settings of each sensor with their sign rules, named as the scenario file writes them under
/// `sensors.imu.`, `sensors.gnss.`, `sensors.heading.`, `sensors.baro.`: the scenario reader reads and
/// ValidateSensorSettings checks the same lists.
std::span<const ScalarField<ImuSensorSettings>> ImuScalarFields();
std::span<const ScalarField<GnssSensorSettings>> GnssScalarFields();
std::span<const ScalarField<HeadingSensorSettings>> HeadingScalarFields();
std::span<const ScalarField<BaroSensorSettings>> BaroScalarFields();

/// One-line message naming the first invalid field (keys as in the scenario file, "sensors.imu.rate_hz ..."), or
/// nothing. Every sensor period must be an integer multiple of the plant step.
std::optional<std::string> ValidateSensorSettings(const SensorSettings& settings, double plant_step_s);

/// What the IMU measures at its location: the true motion of the rigid body.
struct ImuTruth {
  Mat3 body_to_ned = Mat3::Identity();
  Vec3 acceleration_ned_mps2 = Vec3::Zero();  ///< inertial (ground) acceleration of the centre of mass
  Vec3 omega_body_radps = Vec3::Zero();
  Vec3 omega_dot_body_radps2 = Vec3::Zero();
};

/// Truth from the plant's pure derivative at the sample: Vdot and omega_dot from PlantDerivative (no
/// differencing), plus the acceleration of a kinematic wind (Pdot = V + V_wind), given as its change over the last
/// IMU period divided by the period: a gust switched on as a step is a velocity step the IMU sees as an impulse.
ImuTruth ImuTruthFromPlant(const PlantState& state, const PlantState& derivative,
                           const Vec3& kinematic_wind_acceleration_ned_mps2);

/// Strapdown IMU: f_b = R^T (a - g e3) + omega_dot x r + omega x (omega x r) (r = position_body_m), then bias, white
/// noise of standard deviation density * sqrt(rate), saturation and quantisation.
class ImuSensor {
 public:
  ImuSensor(const ImuSensorSettings& settings, double gravity_mps2);
  void Reset(std::uint64_t seed);
  /// One sample at time_s; advances the bias random walk by one period.
  ImuSample Sample(double time_s, const ImuTruth& truth) noexcept;
  /// The ideal (noise- and bias-free) reading of the same truth.
  [[nodiscard]] ImuSample Ideal(double time_s, const ImuTruth& truth) const noexcept;
  [[nodiscard]] const Vec3& gyro_bias_radps() const { return gyro_bias_; }
  [[nodiscard]] const Vec3& accel_bias_mps2() const { return accel_bias_; }
  [[nodiscard]] const ImuSensorSettings& settings() const { return settings_; }

 private:
  Vec3 Gaussian3() noexcept;
  ImuSensorSettings settings_;
  double gravity_mps2_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vec3 gyro_bias_ = Vec3::Zero();
  Vec3 accel_bias_ = Vec3::Zero();
};

/// GNSS receiver: position (white or Gauss-Markov error) and ground velocity (white error), sampled on its own grid
/// and delivered `latency_s` later, stamped with the time of validity, with the fix type and the 1-sigma accuracies
/// it reports (UBX-NAV-PVT hAcc, vAcc, sAcc: the sigma it flies). Solutions wait in a ring sized at construction.
class GnssSensor {
 public:
  explicit GnssSensor(const GnssSensorSettings& settings);
  void Reset(std::uint64_t seed);
  /// Takes a solution valid at time_s (call on the receiver's grid).
  void Sample(double time_s, const Vec3& position_ned_m, const Vec3& ground_velocity_ned_mps) noexcept;
  /// The oldest solution that has arrived by time_s, if any.
  bool PopArrived(double time_s, GnssSample* out) noexcept;
  /// The position error of the last solution taken (during an outage too), NED [m].
  [[nodiscard]] Vec3 position_error_m() const { return position_error_m_; }

 private:
  GnssSensorSettings settings_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Vec3 unit_error_ = Vec3::Zero();  ///< the unit-variance Gauss-Markov state the position error scales
  Vec3 position_error_m_ = Vec3::Zero();
  double previous_time_s_ = 0.0;
  bool has_error_ = false;
  std::vector<GnssSample> queue_;  ///< ring, capacity fixed at construction
  std::size_t head_ = 0, size_ = 0;
};

/// Heading: a magnetometer (body field R^T B + hard iron + noise) or a dual-antenna GNSS yaw (yaw + noise).
class HeadingSensor {
 public:
  explicit HeadingSensor(const HeadingSensorSettings& settings);
  void Reset(std::uint64_t seed);
  MagnetometerSample SampleMagnetometer(double time_s, const Mat3& body_to_ned) noexcept;
  YawSample SampleYaw(double time_s, double yaw_rad) noexcept;
  [[nodiscard]] HeadingSensorType type() const { return settings_.type; }

 private:
  HeadingSensorSettings settings_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Barometric altitude: -z + datum offset + drift (random walk) + white noise.
class BaroSensor {
 public:
  explicit BaroSensor(const BaroSensorSettings& settings);
  void Reset(std::uint64_t seed);
  /// One sample; advances the drift by one period.
  BaroSample Sample(double time_s, double down_m) noexcept;
  [[nodiscard]] double drift_m() const { return drift_m_; }

 private:
  BaroSensorSettings settings_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double drift_m_ = 0.0;
};

/// Independent, reproducible seeds for the sensors of one run: SplitMix64 of (seed, index).
std::uint64_t SensorSeed(std::uint64_t seed, int index);

}  // namespace helitrack
