#pragma once
// The sensing loop of the closed-loop simulation (docs/sensing.md): sensors sampled on the plant-step grid at their
// own rates, GNSS delivered after its latency, and the state estimator between them and the controller. Without an
// estimator (the `perfect` one) nothing here runs and the controller sees the true state (MeasureState).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/model/helicopter.hpp"
#include "helitrack/sim/sensors.hpp"

namespace helitrack {

/// Builds the state estimator of one run: every run, and every flight of a study on its own thread, builds its own.
/// The scenario reader makes one from the `estimator:` section (io/kinds/estimator_kinds.hpp); the simulator only
/// calls it, so it knows no estimator kind.
using EstimatorFactory = std::function<std::unique_ptr<StateEstimator>()>;

struct SensingSettings {
  SensorSettings sensors;
  /// The estimator between the sensors and the controller. None (the default): perfect feedback, no sensor runs.
  EstimatorFactory make_estimator;
  [[nodiscard]] bool Active() const { return static_cast<bool>(make_estimator); }
};

/// The filter's settings that describe the sensors. What it assumes of them comes from `datasheet` (the noise
/// densities, bias walks and turn-on sigmas, the clip ranges, the GNSS accuracy, the magnetometer's noise and the
/// field, the yaw and baro noise): the figures a filter is configured with, not the truth of one unit. What it is
/// told of how they are installed and clocked comes from the `installed` (flown) sensors: the IMU's rate and lever
/// arm, which heading sensor there is, and the GNSS latency its fusion horizon covers (plus one IMU period).
ErrorStateEkfSettings EkfSettingsFromSensors(const SensorSettings& datasheet, const SensorSettings& installed,
                                             double gravity_mps2);
/// The same for a filter told its sensors exactly (datasheet = installed).
ErrorStateEkfSettings EkfSettingsFromSensors(const SensorSettings& sensors, double gravity_mps2);

/// One-line message naming the first invalid sensor key ("sensors.*"), or nothing (ValidateSensorSettings). The
/// estimator is checked where it is made: an ErrorStateEkf by ValidateEkfWithSensors.
std::optional<std::string> ValidateSensingSettings(const SensingSettings& settings, double plant_step_s);

/// The error-state EKF against the (valid) sensors it is fed and the start of the flight: its IMU ring holds the
/// GNSS latency, its IMU period is the IMU's, its fusion horizon covers the latency, and the vehicle starts at rest
/// (the filter aligns at rest). A message naming the keys ("estimator.*", "sensors.*", "initial_state.*"), or
/// nothing.
std::optional<std::string> ValidateEkfWithSensors(const ErrorStateEkfSettings& ekf, const SensorSettings& sensors,
                                                  const PlantState& initial_state);

/// Additive offsets on what the sensors output, before the estimator reads it: the sensor injection points of the
/// closed loop (sim/closed_loop.hpp). Units and frames of the samples they offset.
struct SensorOutputOffsets {
  Vec3 accel_mps2 = Vec3::Zero();         ///< IMU specific force, body axes
  Vec3 gyro_radps = Vec3::Zero();         ///< IMU angular rate, body axes
  Vec3 gnss_position_ned_m = Vec3::Zero();
  Vec3 gnss_velocity_ned_mps = Vec3::Zero();
  Vec3 magnetometer_body_t = Vec3::Zero();
  double yaw_rad = 0.0;                   ///< dual-antenna yaw
  double baro_altitude_m = 0.0;
};
/// The offsets at a time: for GNSS the solution's time of validity, for the others the sample's time.
using SensorOutputOffsetsAt = std::function<void(double time_s, SensorOutputOffsets* offsets)>;

/// Sensors + estimator of one run. Setup allocates; Step never does.
class SensingLoop {
 public:
  /// `settings` must be Active(); throws std::invalid_argument if its factory builds no estimator.
  SensingLoop(const SensingSettings& settings, double plant_step_s, double gravity_mps2);

  /// Reseeds every sensor and resets the estimator.
  void Reset();
  /// Whether the IMU samples at plant step `index` (then Step needs the plant derivative).
  [[nodiscard]] bool ImuDue(long index) const { return Due(index, imu_steps_); }
  /// Samples what is due at plant step `index` (time_s = index * plant_step) and feeds the estimator.
  /// `derivative` is the plant's derivative at (time_s, state) and must be given when ImuDue(index).
  void Step(long index, double time_s, const PlantState& state, const Disturbance& disturbance,
            const PlantState* derivative) noexcept;
  /// Runs the sensors with the vehicle at rest at `state` from time -duration to 0 (exclusive), long enough for
  /// the estimator's alignment: the vehicle on its pad before take-off.
  void AlignAtRest(const PlantState& state);
  /// Offsets added to every sample from now on, AlignAtRest's pad included (empty: none, the default).
  void SetOutputOffsets(SensorOutputOffsetsAt offsets_at) { offsets_at_ = std::move(offsets_at); }
  [[nodiscard]] double AlignmentDuration() const;

  [[nodiscard]] EstimatorOutput Estimate() const;
  [[nodiscard]] const EstimatorCounters& counters() const { return estimator_->counters(); }
  /// Sum of squared raw GNSS position errors per NED axis and their count (solutions delivered).
  [[nodiscard]] const Vec3& raw_gnss_error_sq_sum() const { return raw_gnss_error_sq_sum_; }
  [[nodiscard]] long raw_gnss_count() const { return raw_gnss_count_; }

 private:
  static bool Due(long index, long every) { return every > 0 && ((index % every) + every) % every == 0; }
  SensingSettings settings_;
  double plant_step_s_;
  long imu_steps_, gnss_steps_, heading_steps_, baro_steps_;
  ImuSensor imu_;
  GnssSensor gnss_;
  HeadingSensor heading_;
  BaroSensor baro_;
  std::unique_ptr<StateEstimator> estimator_;
  SensorOutputOffsetsAt offsets_at_;
  Vec3 previous_kinematic_wind_ = Vec3::Zero();
  bool has_previous_wind_ = false;
  // Truth at each GNSS time of validity, to score the raw solutions (a ring; sized at construction).
  std::vector<std::pair<double, Vec3>> gnss_truth_;
  std::size_t gnss_truth_next_ = 0;
  Vec3 raw_gnss_error_sq_sum_ = Vec3::Zero();
  long raw_gnss_count_ = 0;
};

}  // namespace helitrack
