#include "helitrack/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "helitrack/math/rotation.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

double Quantise(double value, double step) { return step > 0.0 ? step * std::round(value / step) : value; }
double Saturate(double value, double range) { return range > 0.0 ? std::clamp(value, -range, range) : value; }
bool AtFullScale(double value, double range) { return range > 0.0 && std::abs(value) >= range; }

}  // namespace

std::span<const ScalarField<ImuSensorSettings>> ImuScalarFields() {
  using S = ImuSensorSettings;
  static const ScalarField<S> fields[] = {
      {"rate_hz", &S::rate_hz, true},
      {"gyro_noise_density_radps_rthz", &S::gyro_noise_density_radps_rthz, false},
      {"accel_noise_density_mps2_rthz", &S::accel_noise_density_mps2_rthz, false},
      {"gyro_bias_turn_on_sigma_radps", &S::gyro_bias_turn_on_sigma_radps, false},
      {"accel_bias_turn_on_sigma_mps2", &S::accel_bias_turn_on_sigma_mps2, false},
      {"gyro_bias_random_walk_radps_rts", &S::gyro_bias_random_walk_radps_rts, false},
      {"accel_bias_random_walk_mps2_rts", &S::accel_bias_random_walk_mps2_rts, false},
      {"gyro_range_radps", &S::gyro_range_radps, false},
      {"accel_range_mps2", &S::accel_range_mps2, false},
      {"gyro_resolution_radps", &S::gyro_resolution_radps, false},
      {"accel_resolution_mps2", &S::accel_resolution_mps2, false},
  };
  return fields;
}

std::span<const ScalarField<GnssSensorSettings>> GnssScalarFields() {
  using S = GnssSensorSettings;
  static const ScalarField<S> fields[] = {
      {"rate_hz", &S::rate_hz, true},
      {"latency_s", &S::latency_s, false},
      {"fix_loss_duration_s", &S::fix_loss_duration_s, false},
      {"outage_duration_s", &S::outage_duration_s, false},
  };
  return fields;
}

std::span<const ScalarField<HeadingSensorSettings>> HeadingScalarFields() {
  using S = HeadingSensorSettings;
  static const ScalarField<S> fields[] = {
      {"rate_hz", &S::rate_hz, true},
      {"magnetometer_noise_t", &S::magnetometer_noise_t, false},
      {"yaw_noise_rad", &S::yaw_noise_rad, false},
  };
  return fields;
}

std::span<const ScalarField<BaroSensorSettings>> BaroScalarFields() {
  using S = BaroSensorSettings;
  static const ScalarField<S> fields[] = {
      {"rate_hz", &S::rate_hz, true},
      {"noise_m", &S::noise_m, false},
      {"drift_random_walk_mrts", &S::drift_random_walk_mrts, false},
  };
  return fields;
}

std::optional<std::string> ValidateSensorSettings(const SensorSettings& s, double plant_step_s) {
  if (auto error = CheckScalarFields(s.imu, ImuScalarFields(), "sensors.imu.")) return error;
  if (auto error = CheckScalarFields(s.gnss, GnssScalarFields(), "sensors.gnss.")) return error;
  if (auto error = CheckScalarFields(s.heading, HeadingScalarFields(), "sensors.heading.")) return error;
  if (auto error = CheckScalarFields(s.baro, BaroScalarFields(), "sensors.baro.")) return error;
  if (!s.imu.position_body_m.allFinite()) return "sensors.imu.position_body_m must be finite";
  if (!s.gnss.position_sigma_m.allFinite() || (s.gnss.position_sigma_m.array() < 0.0).any())
    return "sensors.gnss.position_sigma_m must be non-negative";
  if (!s.gnss.velocity_sigma_mps.allFinite() || (s.gnss.velocity_sigma_mps.array() < 0.0).any())
    return "sensors.gnss.velocity_sigma_mps must be non-negative";
  if (!s.gnss.fix_loss_position_sigma_m.allFinite() || (s.gnss.fix_loss_position_sigma_m.array() < 0.0).any())
    return "sensors.gnss.fix_loss_position_sigma_m must be non-negative";
  // 0 is white (the reader refuses a given value that is not positive: "absent" is the only way to say white).
  if (auto error = CheckScalar("sensors.gnss.correlation_time_s", s.gnss.correlation_time_s, false)) return error;
  if (!s.heading.field_ned_t.allFinite() || !(s.heading.field_ned_t.head<2>().norm() > 0.0))
    return "sensors.heading.field_ned_t must be finite with a horizontal component";
  if (!s.heading.hard_iron_body_t.allFinite()) return "sensors.heading.hard_iron_body_t must be finite";
  if (!std::isfinite(s.baro.datum_offset_m)) return "sensors.baro.datum_offset_m must be finite";
  const std::pair<const char*, double> rates[] = {{"sensors.imu.rate_hz", s.imu.rate_hz},
                                                  {"sensors.gnss.rate_hz", s.gnss.rate_hz},
                                                  {"sensors.heading.rate_hz", s.heading.rate_hz},
                                                  {"sensors.baro.rate_hz", s.baro.rate_hz}};
  for (const auto& [key, rate] : rates) {
    if (IntegerPeriodRatio(1.0 / rate, plant_step_s) == 0)
      return FieldError(key, "a rate whose period is a whole multiple of plant.step_s (" + FormatNumber(plant_step_s) +
                                 " s)", rate);
  }
  if (s.gnss.latency_s > 1.0) return FieldError("sensors.gnss.latency_s", "at most 1 s", s.gnss.latency_s);
  // A stamp after the solution's arrival would be a solution from the future; one more than 1 s early, a clock fault.
  if (!std::isfinite(s.gnss.time_stamp_error_s))
    return FieldError("sensors.gnss.time_stamp_error_s", "finite", s.gnss.time_stamp_error_s);
  if (s.gnss.time_stamp_error_s > s.gnss.latency_s)
    return FieldError("sensors.gnss.time_stamp_error_s",
                      "at most sensors.gnss.latency_s (" + FormatNumber(s.gnss.latency_s) + " s)",
                      s.gnss.time_stamp_error_s);
  if (s.gnss.time_stamp_error_s < -1.0)
    return FieldError("sensors.gnss.time_stamp_error_s", "at least -1 s", s.gnss.time_stamp_error_s);
  if (s.gnss.latency_s > 0.0 && IntegerPeriodRatio(s.gnss.latency_s, plant_step_s) == 0)
    return FieldError("sensors.gnss.latency_s", "a whole multiple of plant.step_s (" + FormatNumber(plant_step_s) + " s)",
                      s.gnss.latency_s);
  return std::nullopt;
}

std::uint64_t SensorSeed(std::uint64_t seed, int index) {
  // SplitMix64 (Steele, Lea, Flood 2014) of seed + index * golden gamma: decorrelated streams per sensor.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

ImuTruth ImuTruthFromPlant(const PlantState& state, const PlantState& derivative,
                           const Vec3& kinematic_wind_acceleration_ned_mps2) {
  ImuTruth t;
  t.body_to_ned = RotationBodyToNed(state.euler_rad);
  t.acceleration_ned_mps2 = derivative.velocity_ned_mps + kinematic_wind_acceleration_ned_mps2;
  t.omega_body_radps = state.omega_body_radps;
  t.omega_dot_body_radps2 = derivative.omega_body_radps;
  return t;
}

// ---------------------------------------------------------------------------------------------------------------

ImuSensor::ImuSensor(const ImuSensorSettings& settings, double gravity_mps2)
    : settings_(settings), gravity_mps2_(gravity_mps2) {
  Reset(1);
}

Vec3 ImuSensor::Gaussian3() noexcept {
  const double x = normal_(rng_);
  const double y = normal_(rng_);
  const double z = normal_(rng_);
  return Vec3(x, y, z);
}

void ImuSensor::Reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  gyro_bias_ = settings_.gyro_bias_turn_on_sigma_radps * Gaussian3();
  accel_bias_ = settings_.accel_bias_turn_on_sigma_mps2 * Gaussian3();
}

ImuSample ImuSensor::Ideal(double time_s, const ImuTruth& truth) const noexcept {
  const Vec3& r = settings_.position_body_m;
  const Vec3& w = truth.omega_body_radps;
  Vec3 gravity_ned(0.0, 0.0, gravity_mps2_);
  ImuSample s;
  s.time_s = time_s;
  s.gyro_radps = w;
  // Specific force at the IMU: the centre of mass's plus the rigid-body terms of the lever arm.
  s.accel_mps2 = truth.body_to_ned.transpose() * (truth.acceleration_ned_mps2 - gravity_ned) +
                 truth.omega_dot_body_radps2.cross(r) + w.cross(w.cross(r));
  return s;
}

ImuSample ImuSensor::Sample(double time_s, const ImuTruth& truth) noexcept {
  ImuSample s = Ideal(time_s, truth);
  const double rate_rt = std::sqrt(settings_.rate_hz);
  const Vec3 gyro_noise = settings_.gyro_noise_density_radps_rthz * rate_rt * Gaussian3();
  const Vec3 accel_noise = settings_.accel_noise_density_mps2_rthz * rate_rt * Gaussian3();
  s.gyro_radps += gyro_bias_ + gyro_noise;
  s.accel_mps2 += accel_bias_ + accel_noise;
  for (int i = 0; i < 3; ++i) {
    s.gyro_clipped[i] = AtFullScale(s.gyro_radps[i], settings_.gyro_range_radps);
    s.accel_clipped[i] = AtFullScale(s.accel_mps2[i], settings_.accel_range_mps2);
    s.gyro_radps[i] = Quantise(Saturate(s.gyro_radps[i], settings_.gyro_range_radps), settings_.gyro_resolution_radps);
    s.accel_mps2[i] =
        Quantise(Saturate(s.accel_mps2[i], settings_.accel_range_mps2), settings_.accel_resolution_mps2);
  }
  const double period_rt = 1.0 / rate_rt;  // sqrt of the period
  gyro_bias_ += settings_.gyro_bias_random_walk_radps_rts * period_rt * Gaussian3();
  accel_bias_ += settings_.accel_bias_random_walk_mps2_rts * period_rt * Gaussian3();
  return s;
}

// ---------------------------------------------------------------------------------------------------------------

GnssSensor::GnssSensor(const GnssSensorSettings& settings) : settings_(settings) {
  // Solutions in flight at once: latency / period, plus the one being delivered and a margin.
  const auto in_flight = static_cast<std::size_t>(std::ceil(settings.latency_s * settings.rate_hz)) + 4;
  queue_.resize(in_flight);
  Reset(1);
}

void GnssSensor::Reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  head_ = size_ = 0;
  unit_error_.setZero();
  position_error_m_.setZero();
  previous_time_s_ = 0.0;
  has_error_ = false;
}

void GnssSensor::Sample(double time_s, const Vec3& position_ned_m, const Vec3& ground_velocity_ned_mps) noexcept {
  const double n0 = normal_(rng_), n1 = normal_(rng_), n2 = normal_(rng_);
  const double n3 = normal_(rng_), n4 = normal_(rng_), n5 = normal_(rng_);
  // The unit position error z: z = w on the first solution (the stationary distribution) and when white; else the
  // exact discretisation of the first-order Gauss-Markov process dz = -z / T dt + sqrt(2 / T) dW over the time since
  // the last solution, so that E[z_k z_k+m] = exp(-m dt / T) and Var z = 1 at every step.
  const Vec3 w(n0, n1, n2);
  if (!has_error_ || !(settings_.correlation_time_s > 0.0)) {
    unit_error_ = w;
  } else {
    const double phi = std::exp(-(time_s - previous_time_s_) / settings_.correlation_time_s);
    unit_error_ = phi * unit_error_ + std::sqrt(1.0 - phi * phi) * w;
  }
  has_error_ = true;
  previous_time_s_ = time_s;
  const bool fix_lost =
      time_s >= settings_.fix_loss_start_s && time_s < settings_.fix_loss_start_s + settings_.fix_loss_duration_s;
  const Vec3& position_sigma = fix_lost ? settings_.fix_loss_position_sigma_m : settings_.position_sigma_m;
  position_error_m_ = position_sigma.cwiseProduct(unit_error_);
  // Noise is drawn, and the error evolves, even during an outage so that the streams after it do not depend on its
  // length.
  if (time_s >= settings_.outage_start_s && time_s < settings_.outage_start_s + settings_.outage_duration_s) return;
  GnssSample g;
  g.time_s = time_s;
  g.position_ned_m = position_ned_m + position_error_m_;
  g.velocity_ned_mps = ground_velocity_ned_mps + settings_.velocity_sigma_mps.cwiseProduct(Vec3(n3, n4, n5));
  // What the receiver reports is the sigma it flies; the larger horizontal axis as hAcc (one figure for both).
  g.fix_type = fix_lost ? settings_.fix_loss_fix_type : settings_.fix_type;
  g.horizontal_accuracy_m = std::max(position_sigma.x(), position_sigma.y());
  g.vertical_accuracy_m = position_sigma.z();
  g.speed_accuracy_mps = settings_.velocity_sigma_mps.maxCoeff();
  if (size_ == queue_.size()) {  // cannot happen on the receiver's grid; keep the newest
    head_ = (head_ + 1) % queue_.size();
    --size_;
  }
  queue_[(head_ + size_) % queue_.size()] = g;
  ++size_;
}

bool GnssSensor::PopArrived(double time_s, GnssSample* out) noexcept {
  if (size_ == 0) return false;
  const GnssSample& oldest = queue_[head_];
  // Arrival on the plant-step grid: a half-microsecond tolerance absorbs the rounding of time_s = k h.
  if (oldest.time_s + settings_.latency_s > time_s + 5e-7) return false;
  *out = oldest;
  head_ = (head_ + 1) % queue_.size();
  --size_;
  return true;
}

// ---------------------------------------------------------------------------------------------------------------

HeadingSensor::HeadingSensor(const HeadingSensorSettings& settings) : settings_(settings) { Reset(1); }

void HeadingSensor::Reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
}

MagnetometerSample HeadingSensor::SampleMagnetometer(double time_s, const Mat3& body_to_ned) noexcept {
  const double n0 = normal_(rng_), n1 = normal_(rng_), n2 = normal_(rng_);
  MagnetometerSample m;
  m.time_s = time_s;
  m.field_body_t = body_to_ned.transpose() * settings_.field_ned_t + settings_.hard_iron_body_t +
                   settings_.magnetometer_noise_t * Vec3(n0, n1, n2);
  return m;
}

YawSample HeadingSensor::SampleYaw(double time_s, double yaw_rad) noexcept {
  YawSample y;
  y.time_s = time_s;
  y.yaw_rad = WrapAngle(yaw_rad + settings_.yaw_noise_rad * normal_(rng_));
  return y;
}

// ---------------------------------------------------------------------------------------------------------------

BaroSensor::BaroSensor(const BaroSensorSettings& settings) : settings_(settings) { Reset(1); }

void BaroSensor::Reset(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  drift_m_ = 0.0;
}

BaroSample BaroSensor::Sample(double time_s, double down_m) noexcept {
  BaroSample b;
  b.time_s = time_s;
  b.altitude_m = -down_m + settings_.datum_offset_m + drift_m_ + settings_.noise_m * normal_(rng_);
  drift_m_ += settings_.drift_random_walk_mrts * std::sqrt(1.0 / settings_.rate_hz) * normal_(rng_);
  return b;
}

}  // namespace helitrack
