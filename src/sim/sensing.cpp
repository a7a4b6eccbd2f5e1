#include "helitrack/sim/sensing.hpp"

#include <cmath>
#include <stdexcept>

#include "helitrack/math/rotation.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

long StepsPer(double rate_hz, double plant_step_s) { return std::max(1L, IntegerPeriodRatio(1.0 / rate_hz, plant_step_s)); }

}  // namespace

ErrorStateEkfSettings EkfSettingsFromSensors(const SensorSettings& s, const SensorSettings& installed,
                                             double gravity_mps2) {
  ErrorStateEkfSettings f;
  f.gravity_mps2 = gravity_mps2;
  // Installed and clocked: the filter is told these.
  f.imu_period_s = 1.0 / installed.imu.rate_hz;
  f.imu_position_body_m = installed.imu.position_body_m;
  f.heading = installed.heading.type == HeadingSensorType::kMagnetometer ? HeadingAiding::kMagnetometer
                                                                          : HeadingAiding::kGnssYaw;
  // The latency the stamps show (sim/sensors.hpp, time_stamp_error_s): the filter knows no other.
  f.fusion_horizon_s = installed.gnss.latency_s - installed.gnss.time_stamp_error_s + f.imu_period_s;
  // Assumed: the datasheet's figures.
  f.gyro_noise_density_radps_rthz = s.imu.gyro_noise_density_radps_rthz;
  f.accel_noise_density_mps2_rthz = s.imu.accel_noise_density_mps2_rthz;
  f.gyro_bias_random_walk_radps_rts = s.imu.gyro_bias_random_walk_radps_rts;
  f.accel_bias_random_walk_mps2_rts = s.imu.accel_bias_random_walk_mps2_rts;
  f.accel_bias_initial_sigma_mps2 = s.imu.accel_bias_turn_on_sigma_mps2;
  f.accel_clip_sigma_mps2 = s.imu.accel_range_mps2;  // zero range: no clipping
  f.gyro_clip_sigma_radps = s.imu.gyro_range_radps;
  f.gnss_position_sigma_m = s.gnss.position_sigma_m;
  f.gnss_velocity_sigma_mps = s.gnss.velocity_sigma_mps;
  f.magnetic_field_ned_t = s.heading.field_ned_t;
  f.magnetometer_sigma_t = s.heading.magnetometer_noise_t;
  f.yaw_sigma_rad = s.heading.yaw_noise_rad;
  f.baro_sigma_m = s.baro.noise_m;
  f.baro_drift_random_walk_mrts = s.baro.drift_random_walk_mrts;
  return f;
}

ErrorStateEkfSettings EkfSettingsFromSensors(const SensorSettings& s, double gravity_mps2) {
  return EkfSettingsFromSensors(s, s, gravity_mps2);
}

std::optional<std::string> ValidateSensingSettings(const SensingSettings& s, double plant_step_s) {
  return ValidateSensorSettings(s.sensors, plant_step_s);
}

std::optional<std::string> ValidateEkfWithSensors(const ErrorStateEkfSettings& ekf, const SensorSettings& sensors,
                                                  const PlantState& initial_state) {
  const double horizon_capacity_s = (ErrorStateEkf::kImuCapacity - 3) / sensors.imu.rate_hz;
  const double stamped_latency_s = sensors.gnss.latency_s - sensors.gnss.time_stamp_error_s;
  if (stamped_latency_s > horizon_capacity_s)
    return FieldError("sensors.gnss.latency_s",
                      "at most " + FormatNumber(horizon_capacity_s) +
                          " s with sensors.gnss.time_stamp_error_s subtracted (the estimator's IMU ring at "
                          "sensors.imu.rate_hz)",
                      stamped_latency_s);
  if (const auto error = ValidateErrorStateEkfSettings(ekf)) return "estimator." + *error;
  if (std::abs(ekf.imu_period_s - 1.0 / sensors.imu.rate_hz) > 1e-12)
    return "estimator.imu_period_s must be 1 / sensors.imu.rate_hz";
  if (ekf.fusion_horizon_s + 1e-12 < stamped_latency_s && ekf.compensate_gnss_delay)
    return FieldError("estimator.fusion_horizon_s",
                      "at least sensors.gnss.latency_s - sensors.gnss.time_stamp_error_s (" +
                          FormatNumber(stamped_latency_s) + " s)",
                      ekf.fusion_horizon_s);
  // A limit below the GNSS period would declare the position invalid between two solutions received on time.
  if (ekf.dead_reckoning_limit_s < 1.0 / sensors.gnss.rate_hz)
    return FieldError("estimator.dead_reckoning_limit_s",
                      "at least the GNSS period 1 / sensors.gnss.rate_hz (" + FormatNumber(1.0 / sensors.gnss.rate_hz) +
                          " s)",
                      ekf.dead_reckoning_limit_s);
  if (initial_state.velocity_ned_mps.norm() > 0.0)
    return FieldError("initial_state.velocity_ned_mps", "zero: estimator.type ekf aligns at rest",
                      initial_state.velocity_ned_mps.norm());
  if (initial_state.omega_body_radps.norm() > 0.0)
    return FieldError("initial_state.omega_body_radps", "zero: estimator.type ekf aligns at rest",
                      initial_state.omega_body_radps.norm());
  return std::nullopt;
}

SensingLoop::SensingLoop(const SensingSettings& settings, double plant_step_s, double gravity_mps2)
    : settings_(settings),
      plant_step_s_(plant_step_s),
      imu_steps_(StepsPer(settings.sensors.imu.rate_hz, plant_step_s)),
      gnss_steps_(StepsPer(settings.sensors.gnss.rate_hz, plant_step_s)),
      heading_steps_(StepsPer(settings.sensors.heading.rate_hz, plant_step_s)),
      baro_steps_(StepsPer(settings.sensors.baro.rate_hz, plant_step_s)),
      imu_(settings.sensors.imu, gravity_mps2),
      gnss_(settings.sensors.gnss),
      heading_(settings.sensors.heading),
      baro_(settings.sensors.baro) {
  if (settings.make_estimator) estimator_ = settings.make_estimator();
  if (estimator_ == nullptr) throw std::invalid_argument("sensing: the estimator factory built no estimator");
  gnss_truth_.resize(static_cast<std::size_t>(std::ceil(settings.sensors.gnss.latency_s *
                                                        settings.sensors.gnss.rate_hz)) + 4);
  Reset();
}

void SensingLoop::Reset() {
  const std::uint64_t seed = settings_.sensors.seed;
  imu_.Reset(SensorSeed(seed, 0));
  gnss_.Reset(SensorSeed(seed, 1));
  heading_.Reset(SensorSeed(seed, 2));
  baro_.Reset(SensorSeed(seed, 3));
  estimator_->Reset();
  previous_kinematic_wind_.setZero();
  has_previous_wind_ = false;
  for (auto& entry : gnss_truth_) entry = {-1e300, Vec3::Zero()};
  gnss_truth_next_ = 0;
  raw_gnss_error_sq_sum_.setZero();
  raw_gnss_count_ = 0;
}

double SensingLoop::AlignmentDuration() const {
  const double wanted = estimator_->AlignmentTimeS() + 0.5;
  const double imu_period = static_cast<double>(imu_steps_) * plant_step_s_;
  return std::ceil(wanted / imu_period - 1e-9) * imu_period;
}

void SensingLoop::AlignAtRest(const PlantState& state) {
  const long steps = std::lround(AlignmentDuration() / plant_step_s_);
  const PlantState at_rest{};  // zero derivative: on the pad, nothing moves
  for (long index = -steps; index < 0; ++index) {
    Step(index, static_cast<double>(index) * plant_step_s_, state, Disturbance{}, &at_rest);
  }
}

void SensingLoop::Step(long index, double time_s, const PlantState& state, const Disturbance& disturbance,
                       const PlantState* derivative) noexcept {
  const Vec3 ground_velocity = GroundVelocity(state, disturbance);
  SensorOutputOffsets offsets;
  if (offsets_at_) offsets_at_(time_s, &offsets);
  if (Due(index, gnss_steps_)) {
    gnss_.Sample(time_s, state.position_ned_m, ground_velocity);
    gnss_truth_[gnss_truth_next_] = {time_s, state.position_ned_m};
    gnss_truth_next_ = (gnss_truth_next_ + 1) % gnss_truth_.size();
  }
  GnssSample gnss;
  while (gnss_.PopArrived(time_s, &gnss)) {
    for (const auto& [t, p] : gnss_truth_) {
      if (std::abs(t - gnss.time_s) < 0.5 * plant_step_s_) {
        raw_gnss_error_sq_sum_ += (gnss.position_ned_m - p).cwiseAbs2();
        ++raw_gnss_count_;
      }
    }
    if (offsets_at_) {
      SensorOutputOffsets at_validity;
      offsets_at_(gnss.time_s, &at_validity);
      gnss.position_ned_m += at_validity.gnss_position_ned_m;
      gnss.velocity_ned_mps += at_validity.gnss_velocity_ned_mps;
    }
    gnss.time_s += settings_.sensors.gnss.time_stamp_error_s;  // what the receiver stamps (0 by default)
    estimator_->FeedGnss(gnss);
  }
  const Mat3 body_to_ned = RotationBodyToNed(state.euler_rad);
  if (Due(index, heading_steps_)) {
    if (heading_.type() == HeadingSensorType::kMagnetometer) {
      MagnetometerSample sample = heading_.SampleMagnetometer(time_s, body_to_ned);
      sample.field_body_t += offsets.magnetometer_body_t;
      estimator_->FeedMagnetometer(sample);
    } else {
      YawSample sample = heading_.SampleYaw(time_s, state.euler_rad.z());
      sample.yaw_rad += offsets.yaw_rad;
      estimator_->FeedYaw(sample);
    }
  }
  if (Due(index, baro_steps_)) {
    BaroSample sample = baro_.Sample(time_s, state.position_ned_m.z());
    sample.altitude_m += offsets.baro_altitude_m;
    estimator_->FeedBaro(sample);
  }
  if (Due(index, imu_steps_) && derivative != nullptr) {
    // The kinematic wind's acceleration over the last IMU period: a gust step is seen as an impulse (header).
    const double imu_period = static_cast<double>(imu_steps_) * plant_step_s_;
    const Vec3 wind_acceleration = has_previous_wind_
                                       ? Vec3((disturbance.wind_kinematic_ned_mps - previous_kinematic_wind_) / imu_period)
                                       : Vec3::Zero();
    previous_kinematic_wind_ = disturbance.wind_kinematic_ned_mps;
    has_previous_wind_ = true;
    ImuSample sample = imu_.Sample(time_s, ImuTruthFromPlant(state, *derivative, wind_acceleration));
    sample.accel_mps2 += offsets.accel_mps2;
    sample.gyro_radps += offsets.gyro_radps;
    estimator_->FeedImu(sample);
  }
}

EstimatorOutput SensingLoop::Estimate() const {
  EstimatorOutput out;
  estimator_->Output(&out);
  return out;
}

}  // namespace helitrack
