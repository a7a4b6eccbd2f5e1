#include "helitrack/estimation/error_state_ekf.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "helitrack/math/chi_square.hpp"
#include "helitrack/math/rotation.hpp"
#include "helitrack/math/second_order_moments.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

using ErrorVector = Eigen::Matrix<double, ErrorStateEkf::kErrorStates, 1>;
using ErrorBy3 = Eigen::Matrix<double, ErrorStateEkf::kErrorStates, 3>;

/// Exp of a rotation vector as a unit quaternion.
Eigen::Quaterniond QuaternionExp(const Vec3& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-12) {
    return Eigen::Quaterniond(1.0, 0.5 * rotation_vector.x(), 0.5 * rotation_vector.y(), 0.5 * rotation_vector.z())
        .normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation_vector / angle));
}

bool Finite(const ImuSample& s) { return std::isfinite(s.time_s) && s.gyro_radps.allFinite() && s.accel_mps2.allFinite(); }

}  // namespace

HeadingSensitivity AzimuthOfRotatedVector(const Vec3& a) {
  // q(x) = Exp(x) a = a + x x a + x x (x x a) / 2 + O(|x|^3), so dq/dx = -[a]x and, with
  // x x (x x a) = x (x . a) - a |x|^2, d2 q_k / dx_i dx_j = (d_ki a_j + d_kj a_i) / 2 - a_k d_ij.
  // psi = atan2(q_y, q_x) has gradient g = (-q_y, q_x, 0) / rho^2 (g . a = 0) and Hessian H_psi below; the chain rule
  // gives gradient [a]x g = a x g and Hessian -[a]x H_psi [a]x + (g a^T + a g^T) / 2.
  const double rho2 = a.x() * a.x() + a.y() * a.y();
  const Vec3 g(-a.y() / rho2, a.x() / rho2, 0.0);
  Mat3 h_psi = Mat3::Zero();
  h_psi(0, 0) = 2.0 * a.x() * a.y() / (rho2 * rho2);
  h_psi(1, 1) = -h_psi(0, 0);
  h_psi(0, 1) = h_psi(1, 0) = (a.y() * a.y() - a.x() * a.x()) / (rho2 * rho2);
  const Mat3 a_skew = Skew(a);
  HeadingSensitivity s;
  s.gradient = a.cross(g);
  s.hessian = -a_skew * h_psi * a_skew + 0.5 * (g * a.transpose() + a * g.transpose());
  return s;
}

HeadingSensitivity MagnetometerHeadingSensitivity(const Vec3& field_ned) {
  // nu = az(m) - az(Exp(-dtheta) m): the azimuth's gradient as is, its Hessian negated.
  HeadingSensitivity s = AzimuthOfRotatedVector(field_ned);
  s.hessian = -s.hessian;
  return s;
}

HeadingSensitivity YawSensitivity(const Mat3& body_to_ned) { return AzimuthOfRotatedVector(body_to_ned.col(0)); }

const char* ToString(GnssFixType f) {
  switch (f) {
    case GnssFixType::kThreeD: return "3d";
    case GnssFixType::kRtkFloat: return "rtk_float";
    case GnssFixType::kRtkFixed: return "rtk_fixed";
  }
  return "unknown";
}

const char* ToString(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kOk: return "ok";
    case EstimatorStatus::kAligning: return "aligning";
    case EstimatorStatus::kDeadReckoning: return "dead_reckoning";
    case EstimatorStatus::kFault: return "fault";
  }
  return "unknown";
}

std::span<const ScalarField<ErrorStateEkfSettings>> ErrorStateEkfScalarFields() {
  // Noise figures may be zero (an ideal sensor: a singular innovation covariance is then rejected, not divided by).
  using S = ErrorStateEkfSettings;
  static const ScalarField<S> fields[] = {
      {"gyro_noise_density_radps_rthz", &S::gyro_noise_density_radps_rthz, false},
      {"accel_noise_density_mps2_rthz", &S::accel_noise_density_mps2_rthz, false},
      {"gyro_bias_random_walk_radps_rts", &S::gyro_bias_random_walk_radps_rts, false},
      {"accel_bias_random_walk_mps2_rts", &S::accel_bias_random_walk_mps2_rts, false},
      {"accel_bias_initial_sigma_mps2", &S::accel_bias_initial_sigma_mps2, false},
      {"accel_clip_sigma_mps2", &S::accel_clip_sigma_mps2, false},
      {"gyro_clip_sigma_radps", &S::gyro_clip_sigma_radps, false},
      {"magnetometer_sigma_t", &S::magnetometer_sigma_t, false},
      {"hard_iron_sigma_t", &S::hard_iron_sigma_t, false},
      {"yaw_sigma_rad", &S::yaw_sigma_rad, false},
      {"baro_sigma_m", &S::baro_sigma_m, false},
      {"baro_drift_random_walk_mrts", &S::baro_drift_random_walk_mrts, false},
      {"fusion_horizon_s", &S::fusion_horizon_s, false},
      {"gnss_timeout_s", &S::gnss_timeout_s, true},
      {"reset_timeout_s", &S::reset_timeout_s, true},
      {"alignment_duration_s", &S::alignment_duration_s, true},
      {"gnss_alignment_max_horizontal_accuracy_m", &S::gnss_alignment_max_horizontal_accuracy_m, true},
      {"gnss_alignment_max_vertical_accuracy_m", &S::gnss_alignment_max_vertical_accuracy_m, true},
      {"gnss_alignment_max_speed_accuracy_mps", &S::gnss_alignment_max_speed_accuracy_mps, true},
  };
  return fields;
}

std::optional<std::string> ValidateErrorStateEkfSettings(const ErrorStateEkfSettings& s) {
  // Gravity and the IMU period come from the vehicle and the sensors, not from the estimator's own keys.
  const ScalarRule derived[] = {{"gravity_mps2", s.gravity_mps2, true}, {"imu_period_s", s.imu_period_s, true}};
  if (const auto error = CheckScalars(derived)) return error;
  if (const auto error = CheckScalarFields(s, ErrorStateEkfScalarFields())) return error;
  // Infinite (the default) is no limit; a finite one must be positive. Not in the scalar list, which asks for finite.
  if (!(s.dead_reckoning_limit_s > 0.0))
    return FieldError("dead_reckoning_limit_s", "positive", s.dead_reckoning_limit_s);
  if (s.alignment_duration_s > 60.0) return FieldError("alignment_duration_s", "at most 60 s", s.alignment_duration_s);
  if (!s.imu_position_body_m.allFinite()) return FieldError("imu_position_body_m", "finite", "a non-finite value");
  if (!s.gnss_position_sigma_m.allFinite() || (s.gnss_position_sigma_m.array() < 0.0).any())
    return FieldError("gnss_position_sigma_m", "non-negative", s.gnss_position_sigma_m.minCoeff());
  if (!s.gnss_velocity_sigma_mps.allFinite() || (s.gnss_velocity_sigma_mps.array() < 0.0).any())
    return FieldError("gnss_velocity_sigma_mps", "non-negative", s.gnss_velocity_sigma_mps.minCoeff());
  if (!s.magnetic_field_ned_t.allFinite() || !(s.magnetic_field_ned_t.head<2>().norm() > 0.0))
    return FieldError("magnetic_field_ned_t", "finite with a horizontal component", "none");
  if (!(s.gate_probability > 0.5 && s.gate_probability < 1.0))
    return FieldError("gate_probability", "in (0.5, 1)", s.gate_probability);
  const double horizon_samples = s.fusion_horizon_s / s.imu_period_s;
  if (horizon_samples + 2.0 > ErrorStateEkf::kImuCapacity)
    return FieldError("fusion_horizon_s", "at most " + std::to_string(ErrorStateEkf::kImuCapacity - 2) +
                                              " IMU periods (the IMU ring)", s.fusion_horizon_s);
  return std::nullopt;
}

ErrorStateEkf::ErrorStateEkf(const ErrorStateEkfSettings& settings)
    : settings_(settings),
      gate_1dof_(ChiSquareQuantile(settings.gate_probability, 1.0)),
      gate_3dof_(ChiSquareQuantile(settings.gate_probability, 3.0)),
      horizon_samples_(static_cast<int>(std::lround(settings.fusion_horizon_s / settings.imu_period_s))),
      magnetometer_sensitivity_(MagnetometerHeadingSensitivity(settings.magnetic_field_ned_t)) {
  Reset();
}

void ErrorStateEkf::Reset() noexcept {
  status_ = EstimatorStatus::kAligning;
  counters_ = EstimatorCounters{};
  imu_.Clear();
  gnss_.Clear();
  mag_.Clear();
  yaw_.Clear();
  baro_.Clear();
  filter_state_ = NavigationState{};
  output_state_ = NavigationState{};
  covariance_.setZero();
  hard_iron_cross_.setZero();
  hard_iron_covariance_.setZero();
  filter_time_s_ = output_time_s_ = 0.0;
  output_rate_body_radps_.setZero();
  has_output_ = false;
  align_gyro_sum_.setZero();
  align_accel_sum_.setZero();
  align_count_ = 0;
  align_start_s_ = 0.0;
  baro_sum_ = 0.0;
  baro_count_ = 0;
  last_gnss_position_fused_s_ = last_gnss_velocity_fused_s_ = 0.0;
  last_position_nis_ = last_velocity_nis_ = 0.0;
  new_nis_ = false;
  last_position_innovation_.setZero();
  last_velocity_innovation_.setZero();
  reset_count_ = 0;
  position_reset_ned_m_.setZero();
  velocity_reset_ned_mps_.setZero();
}

// ---------------------------------------------------------------------------------------------------------------
// Measurement intake
// ---------------------------------------------------------------------------------------------------------------

namespace {
template <class Sample, class RingT>
void Enqueue(const Sample& sample, bool running, double filter_time_s, double half_period_s, RingT* ring,
             EstimatorCounters* counters) {
  if (running && sample.time_s < filter_time_s - half_period_s) {
    ++counters->late_dropped;  // behind the fusion horizon: the state it belongs to is gone
    return;
  }
  if (!ring->Push(sample)) {  // full: the oldest is dropped (only when fed faster than the horizon drains)
    ring->PopFront();
    ring->Push(sample);
    ++counters->late_dropped;
  }
}
}  // namespace

void ErrorStateEkf::FeedGnss(const GnssSample& sample) noexcept {
  if (!std::isfinite(sample.time_s) || !sample.position_ned_m.allFinite() || !sample.velocity_ned_mps.allFinite())
    return;
  GnssSample s = sample;
  // For comparison only: the filter that ignores the latency takes the solution as valid on arrival.
  if (!settings_.compensate_gnss_delay && !imu_.Empty()) s.time_s = imu_.Back().time_s;
  const bool running = status_ != EstimatorStatus::kAligning;
  Enqueue(s, running, filter_time_s_, 0.5 * settings_.imu_period_s, &gnss_, &counters_);
}

void ErrorStateEkf::FeedMagnetometer(const MagnetometerSample& sample) noexcept {
  if (!std::isfinite(sample.time_s) || !sample.field_body_t.allFinite()) return;
  Enqueue(sample, status_ != EstimatorStatus::kAligning, filter_time_s_, 0.5 * settings_.imu_period_s, &mag_,
          &counters_);
}

void ErrorStateEkf::FeedYaw(const YawSample& sample) noexcept {
  if (!std::isfinite(sample.time_s) || !std::isfinite(sample.yaw_rad)) return;
  Enqueue(sample, status_ != EstimatorStatus::kAligning, filter_time_s_, 0.5 * settings_.imu_period_s, &yaw_,
          &counters_);
}

void ErrorStateEkf::FeedBaro(const BaroSample& sample) noexcept {
  if (!std::isfinite(sample.time_s) || !std::isfinite(sample.altitude_m)) return;
  if (status_ == EstimatorStatus::kAligning) {
    baro_sum_ += sample.altitude_m;
    ++baro_count_;
    return;
  }
  if (!settings_.fuse_baro) return;
  Enqueue(sample, true, filter_time_s_, 0.5 * settings_.imu_period_s, &baro_, &counters_);
}

void ErrorStateEkf::FeedImu(const ImuSample& sample) noexcept {
  if (!Finite(sample)) {
    if (status_ != EstimatorStatus::kAligning) status_ = EstimatorStatus::kFault;
    return;
  }
  if (status_ == EstimatorStatus::kAligning) {
    if (align_count_ == 0) align_start_s_ = sample.time_s;
    align_gyro_sum_ += sample.gyro_radps;
    align_accel_sum_ += sample.accel_mps2;
    ++align_count_;
    const bool heading_ready =
        settings_.heading == HeadingAiding::kMagnetometer ? !mag_.Empty() : !yaw_.Empty();
    const bool baro_ready = !settings_.fuse_baro || baro_count_ > 0;
    if (sample.time_s - align_start_s_ >= settings_.alignment_duration_s - 0.5 * settings_.imu_period_s &&
        !gnss_.Empty() && GnssFitForAlignment(gnss_.Back()) && heading_ready && baro_ready) {
      Align(sample);
    }
    return;
  }
  if (status_ == EstimatorStatus::kFault) return;
  for (int i = 0; i < 3; ++i) {
    if (sample.accel_clipped[i] || sample.gyro_clipped[i]) {
      ++counters_.imu_clipped;
      break;
    }
  }
  const ImuSample previous = imu_.Back();
  imu_.Push(sample);  // never full: the filter below keeps at most horizon_samples_ + 1 <= capacity - 1
  PropagateNominal(previous, sample, settings_.gravity_mps2, &output_state_);
  output_time_s_ = sample.time_s;
  bool fused = false;
  // A reset is reported to whoever flies the output (EstimatorOutput::reset_count): a reset to GNSS, or the first
  // GNSS position fused after dead reckoning.
  const bool was_dead_reckoning = status_ == EstimatorStatus::kDeadReckoning;
  const long resets_before = counters_.resets, positions_fused_before = counters_.gnss_position_fused;
  while (imu_.Size() > horizon_samples_ + 1) {
    StepFilter(imu_.Front(), imu_.At(1));
    imu_.PopFront();
    filter_time_s_ = imu_.Front().time_s;
    const long before = counters_.gnss_position_fused + counters_.gnss_velocity_fused + counters_.heading_fused +
                        counters_.baro_fused + counters_.resets;
    FuseDue();
    fused = fused || before != counters_.gnss_position_fused + counters_.gnss_velocity_fused +
                                   counters_.heading_fused + counters_.baro_fused + counters_.resets;
  }
  if (fused) {
    const bool reset = counters_.resets != resets_before ||
                       (was_dead_reckoning && counters_.gnss_position_fused != positions_fused_before);
    Vec3 position_before, velocity_before;
    if (reset) CentreOfMassMotion(output_state_, &position_before, &velocity_before);
    RecomputeOutput();
    if (reset) {
      Vec3 position_after, velocity_after;
      CentreOfMassMotion(output_state_, &position_after, &velocity_after);
      position_reset_ned_m_ = position_after - position_before;
      velocity_reset_ned_mps_ = velocity_after - velocity_before;
      ++reset_count_;
    }
  }
  output_rate_body_radps_ = sample.gyro_radps - output_state_.gyro_bias_radps;
  if (!output_state_.position_ned_m.allFinite() || !filter_state_.attitude.coeffs().allFinite() ||
      !covariance_.allFinite()) {
    status_ = EstimatorStatus::kFault;
    return;
  }
  status_ = filter_time_s_ - last_gnss_position_fused_s_ > settings_.gnss_timeout_s ? EstimatorStatus::kDeadReckoning
                                                                                    : EstimatorStatus::kOk;
}

// ---------------------------------------------------------------------------------------------------------------
// Alignment at rest
// ---------------------------------------------------------------------------------------------------------------

void ErrorStateEkf::Align(const ImuSample& newest) noexcept {
  const double n = static_cast<double>(align_count_);
  const Vec3 f = align_accel_sum_ / n;
  const Vec3& field = settings_.magnetic_field_ned_t;
  const double declination = std::atan2(field.y(), field.x());
  const bool magnetometer = settings_.heading == HeadingAiding::kMagnetometer;
  // The attitude read from a mean specific force at rest and a heading reading (the body field, or a yaw in
  // heading.x()): exact for an unbiased, noise-free pair. At rest f = R^T (-g e3) = -g (-sin theta, sin phi cos theta,
  // cos phi cos theta); the field levelled by roll and pitch is Rz(psi)^T m_ned.
  const auto attitude_read = [&](const Vec3& specific_force, const Vec3& heading) -> Mat3 {
    const double roll = std::atan2(-specific_force.y(), -specific_force.z());
    const double pitch = std::atan2(specific_force.x(), std::hypot(specific_force.y(), specific_force.z()));
    double yaw = heading.x();
    if (magnetometer) {
      const Vec3 level = RotationBodyToNed(Vec3(roll, pitch, 0.0)) * heading;
      yaw = declination + std::atan2(-level.y(), level.x());
    }
    return RotationBodyToNed(Vec3(roll, pitch, WrapAngle(yaw)));
  };
  const Vec3 heading_read = magnetometer ? mag_.Back().field_body_t : Vec3(yaw_.Back().yaw_rad, 0.0, 0.0);
  const Mat3 r_read = attitude_read(f, heading_read);
  const HeadingSensitivity heading = magnetometer ? magnetometer_sensitivity_ : YawSensitivity(r_read);
  // The alignment's errors as an exact function of what it cannot see, x = (accelerometer bias, the mean's noise,
  // the heading reading's noise), for a vehicle at the attitude read: the readings it would take, the attitude it
  // would read from them, that attitude's error dtheta (R_true = Exp(dtheta) R) and the curvature c of the heading
  // a later noise-free sample would show (kHeadingCurvature). The bias tilts the attitude (~1 deg) and, through the
  // magnetic dip, turns the heading (~2 deg); their product is a second-order error of the tilt-bias relation ten
  // times the mean's noise, so the moments are taken to second order (SecondOrderMomentsOf): to first order the
  // filter would take that relation for exact and the bias's later separation from the tilt for precise. A hard-iron
  // offset the filter estimates (hard_iron_sigma_t) is one more unseen input of the heading reading: its
  // cross-covariance with the attitude error is what lets the yawing flight separate the two.
  const Vec3 f_true = r_read.transpose() * Vec3(0.0, 0.0, -settings_.gravity_mps2);
  const Vec3 heading_true = magnetometer ? (r_read.transpose() * field).eval() : heading_read;
  const double yaw_true = std::atan2(r_read(1, 0), r_read(0, 0));
  using Vec12 = Eigen::Matrix<double, 12, 1>;
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  // x = (accelerometer bias, the mean's noise, the heading reading's noise, hard iron).
  const auto errors = [&](const Vec12& x) -> Vec4 {
    const Mat3 r_est = attitude_read(f_true + x.head<3>() + x.segment<3>(3), heading_true + x.segment<3>(6) + x.tail<3>());
    const Eigen::AngleAxisd rotation(Eigen::Quaterniond(r_read * r_est.transpose()));
    const Vec3 dtheta = rotation.angle() * rotation.axis();
    double innovation = 0.0;
    if (magnetometer) {
      const Vec3 predicted = r_est * r_read.transpose() * field;
      innovation = WrapAngle(declination - std::atan2(predicted.y(), predicted.x()));
    } else {
      innovation = WrapAngle(yaw_true - std::atan2(r_est(1, 0), r_est(0, 0)));
    }
    Vec4 y;
    y << dtheta, innovation - heading.gradient.dot(dtheta);
    return y;
  };
  const double fs = 1.0 / settings_.imu_period_s;
  const double accel_mean_sigma = settings_.accel_noise_density_mps2_rthz * std::sqrt(fs / n);
  const double gyro_mean_var = settings_.gyro_noise_density_radps_rthz * settings_.gyro_noise_density_radps_rthz * fs / n;
  const double bias_sigma = settings_.accel_bias_initial_sigma_mps2;
  const double hard_iron_sigma = magnetometer ? settings_.hard_iron_sigma_t : 0.0;
  Vec12 sigma;
  sigma << Vec3::Constant(bias_sigma), Vec3::Constant(accel_mean_sigma),
      magnetometer ? Vec3::Constant(settings_.magnetometer_sigma_t) : Vec3(settings_.yaw_sigma_rad, 0.0, 0.0),
      Vec3::Constant(hard_iron_sigma);
  Eigen::Matrix<double, 4, 12> cross;  // inputs of zero sigma are skipped: without hard iron, the 9 of before
  const SecondOrderMoments<4> moments = SecondOrderMomentsOf<12, 4>(errors, sigma, &cross);

  NavigationState x;
  // The error's mean (second order) taken up by the estimate, so that the error left is zero-mean.
  x.attitude = (QuaternionExp(moments.mean.head<3>()) * Eigen::Quaterniond(r_read)).normalized();
  const Mat3 r = x.attitude.toRotationMatrix();
  x.gyro_bias_radps = align_gyro_sum_ / n;  // at rest the gyro reads its bias (the NED frame here does not rotate)
  x.accel_bias_mps2.setZero();
  const Vec3 lever_to_cm = -settings_.imu_position_body_m;
  x.position_ned_m = gnss_.Back().position_ned_m - r * lever_to_cm;
  x.velocity_ned_mps.setZero();  // at rest
  // Baro offset o = baro - (-z): from the mean baro and the GNSS height, so its error is the height's (do = dz).
  if (baro_count_ > 0) x.baro_offset_m = baro_sum_ / static_cast<double>(baro_count_) + gnss_.Back().position_ned_m.z();

  Covariance& p = covariance_;
  p.setZero();
  p.block<3, 3>(kP, kP) = GnssPositionSigma(gnss_.Back()).array().square().matrix().asDiagonal();
  p.block<3, 3>(kV, kV) = GnssVelocitySigma(gnss_.Back()).array().square().matrix().asDiagonal();
  p.block<3, 3>(kTheta, kTheta) = moments.covariance.topLeftCorner<3, 3>();
  p.block<3, 3>(kTheta, kBa) = cross.topLeftCorner<3, 3>();
  p.block<3, 3>(kBa, kTheta) = cross.topLeftCorner<3, 3>().transpose();
  p.block<3, 3>(kBa, kBa) = Mat3::Identity() * bias_sigma * bias_sigma;
  p.block<3, 1>(kTheta, kHeadingCurvature) = moments.covariance.topRightCorner<3, 1>();
  p.block<1, 3>(kHeadingCurvature, kTheta) = moments.covariance.topRightCorner<3, 1>().transpose();
  p.block<1, 3>(kHeadingCurvature, kBa) = cross.block<1, 3>(3, 0);
  p.block<3, 1>(kBa, kHeadingCurvature) = cross.block<1, 3>(3, 0).transpose();
  p(kHeadingCurvature, kHeadingCurvature) = moments.covariance(3, 3);
  hard_iron_covariance_ = Mat3::Identity() * hard_iron_sigma * hard_iron_sigma;
  hard_iron_cross_.setZero();
  hard_iron_cross_.middleRows<3>(kTheta) = cross.block<3, 3>(0, 9);
  hard_iron_cross_.row(kHeadingCurvature) = cross.block<1, 3>(3, 9);
  // The mean rate has the white noise's sigma^2 / n and lags the bias's random walk by T / 3 of its variance.
  const double align_time = n * settings_.imu_period_s;
  const double gyro_walk_var =
      settings_.gyro_bias_random_walk_radps_rts * settings_.gyro_bias_random_walk_radps_rts * align_time / 3.0;
  p.block<3, 3>(kBg, kBg) = Mat3::Identity() * (gyro_mean_var + gyro_walk_var);
  p(kBaro, kBaro) = p(kP + 2, kP + 2) +
                    (baro_count_ > 0 ? settings_.baro_sigma_m * settings_.baro_sigma_m / static_cast<double>(baro_count_) : 0.0);
  p(kBaro, kP + 2) = p(kP + 2, kBaro) = p(kP + 2, kP + 2);

  filter_state_ = x;
  output_state_ = x;
  filter_time_s_ = output_time_s_ = newest.time_s;
  last_gnss_position_fused_s_ = last_gnss_velocity_fused_s_ = newest.time_s;
  output_rate_body_radps_ = newest.gyro_radps - x.gyro_bias_radps;
  imu_.Clear();
  imu_.Push(newest);
  gnss_.Clear();
  mag_.Clear();
  yaw_.Clear();
  baro_.Clear();
  has_output_ = true;
  status_ = EstimatorStatus::kOk;
}

// ---------------------------------------------------------------------------------------------------------------
// Propagation
// ---------------------------------------------------------------------------------------------------------------

void ErrorStateEkf::PropagateNominal(const ImuSample& s0, const ImuSample& s1, double gravity_mps2,
                                     NavigationState* x) {
  const double dt = s1.time_s - s0.time_s;
  const Vec3 omega = 0.5 * (s0.gyro_radps + s1.gyro_radps) - x->gyro_bias_radps;
  const Vec3 f = 0.5 * (s0.accel_mps2 + s1.accel_mps2) - x->accel_bias_mps2;
  const Mat3 r0 = x->attitude.toRotationMatrix();
  x->attitude = (x->attitude * QuaternionExp(omega * dt)).normalized();  // R' = R [w]x: body-frame increment
  const Mat3 r1 = x->attitude.toRotationMatrix();
  Vec3 a = 0.5 * (r0 + r1) * f;  // trapezoid of R f over the step
  a.z() += gravity_mps2;
  const Vec3 v0 = x->velocity_ned_mps;
  x->velocity_ned_mps += a * dt;
  x->position_ned_m += 0.5 * (v0 + x->velocity_ned_mps) * dt;
}

void ErrorStateEkf::StepFilter(const ImuSample& s0, const ImuSample& s1) noexcept {
  const NavigationState before = filter_state_;
  PropagateNominal(s0, s1, settings_.gravity_mps2, &filter_state_);
  // The velocity error to second order (R_true = Exp(dtheta) R, b_true = b + db, a = R (f - b)):
  //   dv' = [dtheta]x a - R db + [dtheta]x^2 a / 2 - [dtheta]x R db.
  // The quadratic terms' mean, (P_tt - tr(P_tt) I) a / 2 - E[dtheta x R db], is not zero while the tilt and the
  // accelerometer bias are uncertain and correlated (the alignment ties them): the continuous-time Gaussian
  // second-order filter adds it to the mean and leaves the covariance equation as it is (third moments vanish;
  // Gelb 1974, 6.1). E[dtheta x u] = vex(D - D^T) with D = E[dtheta u^T] = P_theta,ba R^T.
  const double dt = s1.time_s - s0.time_s;
  const Mat3 r = before.attitude.toRotationMatrix();
  const Vec3 a = r * (0.5 * (s0.accel_mps2 + s1.accel_mps2) - before.accel_bias_mps2);  // also F's (header)
  const Mat3 p_tt = covariance_.block<3, 3>(kTheta, kTheta);
  const Mat3 d = covariance_.block<3, 3>(kTheta, kBa) * r.transpose();
  const Vec3 mean_accel =
      0.5 * (p_tt * a - p_tt.trace() * a) - Vec3(d(1, 2) - d(2, 1), d(2, 0) - d(0, 2), d(0, 1) - d(1, 0));
  filter_state_.velocity_ned_mps += mean_accel * dt;
  filter_state_.position_ned_m += 0.5 * mean_accel * dt * dt;
  PropagateCovariance(r, a, s0, s1);
}

void ErrorStateEkf::PropagateCovariance(const Mat3& r, const Vec3& specific_force_ned, const ImuSample& s0,
                                        const ImuSample& s1) noexcept {
  const double dt = s1.time_s - s0.time_s;
  // Non-identity blocks of F = I + A dt (header): rows v and theta.
  const Mat3 f_v_theta = -Skew(specific_force_ned) * dt;
  const Mat3 f_v_ba = -r * dt;
  const Mat3 f_theta_bg = -r * dt;
  Covariance& p = covariance_;
  // M = F P: only the rows of p, v and theta change.
  Covariance m = p;
  m.middleRows<3>(kP).noalias() += dt * p.middleRows<3>(kV);
  m.middleRows<3>(kV).noalias() += f_v_theta * p.middleRows<3>(kTheta);
  m.middleRows<3>(kV).noalias() += f_v_ba * p.middleRows<3>(kBa);
  m.middleRows<3>(kTheta).noalias() += f_theta_bg * p.middleRows<3>(kBg);
  // P = M F^T: the same on the columns.
  p = m;
  p.middleCols<3>(kP).noalias() += dt * m.middleCols<3>(kV);
  p.middleCols<3>(kV).noalias() += m.middleCols<3>(kTheta) * f_v_theta.transpose();
  p.middleCols<3>(kV).noalias() += m.middleCols<3>(kBa) * f_v_ba.transpose();
  p.middleCols<3>(kTheta).noalias() += m.middleCols<3>(kBg) * f_theta_bg.transpose();
  // Q: isotropic white noise is unchanged by R, so R Q R^T = Q.
  const double qa = settings_.accel_noise_density_mps2_rthz * settings_.accel_noise_density_mps2_rthz * dt;
  const double qg = settings_.gyro_noise_density_radps_rthz * settings_.gyro_noise_density_radps_rthz * dt;
  const double qba = settings_.accel_bias_random_walk_mps2_rts * settings_.accel_bias_random_walk_mps2_rts * dt;
  const double qbg = settings_.gyro_bias_random_walk_radps_rts * settings_.gyro_bias_random_walk_radps_rts * dt;
  for (int i = 0; i < 3; ++i) {
    p(kV + i, kV + i) += qa;
    p(kTheta + i, kTheta + i) += qg;
    p(kBa + i, kBa + i) += qba;
    p(kBg + i, kBg + i) += qbg;
  }
  p(kBaro, kBaro) += settings_.baro_drift_random_walk_mrts * settings_.baro_drift_random_walk_mrts * dt;
  // The hard iron is constant (F = I on it): its cross-covariance C <- F C, its own B unchanged.
  if (settings_.hard_iron_sigma_t > 0.0) {
    CrossCovariance& c = hard_iron_cross_;
    const CrossCovariance c0 = c;
    c.middleRows<3>(kP).noalias() += dt * c0.middleRows<3>(kV);
    c.middleRows<3>(kV).noalias() += f_v_theta * c0.middleRows<3>(kTheta) + f_v_ba * c0.middleRows<3>(kBa);
    c.middleRows<3>(kTheta).noalias() += f_theta_bg * c0.middleRows<3>(kBg);
  }
  // Clipped axes: the specific force or rate beyond the range is missing from the step's increment. Its variance,
  // (sigma_clip dt)^2 along body axis i, is R e_i e_i^T R^T (sigma_clip dt)^2 in NED (a velocity or attitude error;
  // the cross-covariances follow at the next steps). Only on the rare clipped step, so the common step stays cheap.
  for (int i = 0; i < 3; ++i) {
    if (s0.accel_clipped[i] || s1.accel_clipped[i]) {
      const double sd = settings_.accel_clip_sigma_mps2 * dt;
      p.block<3, 3>(kV, kV).noalias() += (sd * sd) * r.col(i) * r.col(i).transpose();
    }
    if (s0.gyro_clipped[i] || s1.gyro_clipped[i]) {
      const double sd = settings_.gyro_clip_sigma_radps * dt;
      p.block<3, 3>(kTheta, kTheta).noalias() += (sd * sd) * r.col(i) * r.col(i).transpose();
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Fusion
// ---------------------------------------------------------------------------------------------------------------

void ErrorStateEkf::FuseDue() noexcept {
  const double due = filter_time_s_ + 0.5 * settings_.imu_period_s;
  while (!gnss_.Empty() && gnss_.Front().time_s <= due) {
    FuseGnss(gnss_.Front());
    gnss_.PopFront();
  }
  while (!mag_.Empty() && mag_.Front().time_s <= due) {
    FuseMagnetometer(mag_.Front());
    mag_.PopFront();
  }
  while (!yaw_.Empty() && yaw_.Front().time_s <= due) {
    const Mat3 r = filter_state_.attitude.toRotationMatrix();
    FuseYaw(WrapAngle(yaw_.Front().yaw_rad - std::atan2(r(1, 0), r(0, 0))), settings_.yaw_sigma_rad);
    yaw_.PopFront();
  }
  while (!baro_.Empty() && baro_.Front().time_s <= due) {
    FuseBaro(baro_.Front());
    baro_.PopFront();
  }
}

Vec3 ErrorStateEkf::BodyRateAt(const ImuSample& s, const NavigationState& x) const { return s.gyro_radps - x.gyro_bias_radps; }

template <int M>
bool ErrorStateEkf::GatedUpdate(const Eigen::Matrix<double, kErrorStates, M>& p_ht,
                                const Eigen::Matrix<double, 3, M>& b_ht, const Eigen::Matrix<double, M, M>& s,
                                const Eigen::Matrix<double, M, 1>& innovation, double* nis) noexcept {
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(s);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, M, 1> whitened = llt.solve(innovation);
  *nis = innovation.dot(whitened);
  const double gate = M == 1 ? gate_1dof_ : gate_3dof_;
  if (!(*nis <= gate)) return false;
  // K = P H^T S^-1;  dx = K nu;  P <- P - K S K^T = P - (P H^T) S^-1 (P H^T)^T.
  const Eigen::Matrix<double, M, kErrorStates> s_inv_hp = llt.solve(p_ht.transpose());
  const ErrorVector dx = p_ht * whitened;
  // The consider state keeps its variance (Schmidt): with its gain row zero, the Joseph form differs from
  // P - K S K^T only there; its correlations with the estimated states update as usual.
  const double curvature_var = covariance_(kHeadingCurvature, kHeadingCurvature);
  covariance_.noalias() -= p_ht * s_inv_hp;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose()).eval();
  covariance_(kHeadingCurvature, kHeadingCurvature) = curvature_var;
  Vec3 hard_iron_dx = Vec3::Zero();
  if (settings_.hard_iron_sigma_t > 0.0) {
    // The same update on the hard iron's blocks: C <- C - K S K_m^T, B <- B - K_m S K_m^T, dx_m = K_m nu.
    const Eigen::Matrix<double, M, 3> s_inv_bp = llt.solve(b_ht.transpose());
    hard_iron_cross_.noalias() -= p_ht * s_inv_bp;
    hard_iron_covariance_.noalias() -= b_ht * s_inv_bp;
    hard_iron_covariance_ = 0.5 * (hard_iron_covariance_ + hard_iron_covariance_.transpose()).eval();
    hard_iron_dx = b_ht * whitened;
  }
  InjectError(dx, hard_iron_dx);
  return true;
}

void ErrorStateEkf::InjectError(const ErrorVector& dx, const Vec3& hard_iron_dx) noexcept {
  NavigationState& x = filter_state_;
  x.position_ned_m += dx.segment<3>(kP);
  x.velocity_ned_mps += dx.segment<3>(kV);
  x.attitude = (QuaternionExp(dx.segment<3>(kTheta)) * x.attitude).normalized();  // R <- Exp(dtheta) R
  x.accel_bias_mps2 += dx.segment<3>(kBa);
  x.gyro_bias_radps += dx.segment<3>(kBg);
  x.baro_offset_m += dx(kBaro);
  x.hard_iron_body_t += hard_iron_dx;
  // dx(kHeadingCurvature) is not injected: a consider state has no estimate.
  // The reset Jacobian of the attitude block, G = I + [dtheta / 2]x for this global error (Sola 2017, 7.2), is left
  // out: tried with the second-order pieces above it made the early consistency worse, not better (docs/sensing.md,
  // Limitations), so some second-order term it would have to be matched with is still missing.
}

namespace {
// The receiver's reported 1-sigma per NED axis, never below the assumed one (a figure not reported, zero, is the
// assumed one).
Vec3 ReportedPositionSigma(const Vec3& assumed, const GnssSample& g) {
  return assumed.cwiseMax(Vec3(g.horizontal_accuracy_m, g.horizontal_accuracy_m, g.vertical_accuracy_m));
}
Vec3 ReportedVelocitySigma(const Vec3& assumed, const GnssSample& g) {
  return assumed.cwiseMax(Vec3::Constant(g.speed_accuracy_mps));
}
}  // namespace

Vec3 ErrorStateEkf::GnssPositionSigma(const GnssSample& gnss) const noexcept {
  return settings_.gnss_use_reported_accuracy ? ReportedPositionSigma(settings_.gnss_position_sigma_m, gnss)
                                              : settings_.gnss_position_sigma_m;
}

Vec3 ErrorStateEkf::GnssVelocitySigma(const GnssSample& gnss) const noexcept {
  return settings_.gnss_use_reported_accuracy ? ReportedVelocitySigma(settings_.gnss_velocity_sigma_mps, gnss)
                                              : settings_.gnss_velocity_sigma_mps;
}

bool ErrorStateEkf::GnssFitForAlignment(const GnssSample& gnss) const noexcept {
  // EKF2's checks of fix type, horizontal, vertical and speed accuracy (gps_check_fail_flags), on what the receiver
  // reports whether or not the filter weights by it.
  const Vec3 p = ReportedPositionSigma(settings_.gnss_position_sigma_m, gnss);
  const double v = ReportedVelocitySigma(settings_.gnss_velocity_sigma_mps, gnss).maxCoeff();
  return static_cast<int>(gnss.fix_type) >= static_cast<int>(settings_.gnss_alignment_min_fix) &&
         p.head<2>().maxCoeff() <= settings_.gnss_alignment_max_horizontal_accuracy_m &&
         p.z() <= settings_.gnss_alignment_max_vertical_accuracy_m &&
         v <= settings_.gnss_alignment_max_speed_accuracy_mps;
}

void ErrorStateEkf::FuseGnss(const GnssSample& gnss) noexcept {
  const NavigationState& x = filter_state_;
  const Vec3 position_sigma = GnssPositionSigma(gnss);
  const Vec3 velocity_sigma = GnssVelocitySigma(gnss);
  const Mat3 r = x.attitude.toRotationMatrix();
  const Vec3 lever = -settings_.imu_position_body_m;  // IMU -> antenna (at the centre of mass), body axes
  const Vec3 omega = BodyRateAt(imu_.Front(), x);
  const Covariance& p = covariance_;

  // Position: h = p + R r;  H = [I, 0, -[R r]x, 0, 0].
  {
    const Vec3 r_lever = r * lever;
    const Mat3 h_theta = -Skew(r_lever);
    const Vec3 innovation = gnss.position_ned_m - (x.position_ned_m + r_lever);
    const ErrorBy3 p_ht = p.middleCols<3>(kP) + p.middleCols<3>(kTheta) * h_theta.transpose();
    Mat3 s = p_ht.middleRows<3>(kP) + h_theta * p_ht.middleRows<3>(kTheta);
    s.diagonal() += position_sigma.array().square().matrix();
    const Mat3 b_ht = hard_iron_cross_.middleRows<3>(kP).transpose() +
                      hard_iron_cross_.middleRows<3>(kTheta).transpose() * h_theta.transpose();
    last_position_innovation_ = innovation;
    if (GatedUpdate<3>(p_ht, b_ht, s, innovation, &last_position_nis_)) {
      ++counters_.gnss_position_fused;
      last_gnss_position_fused_s_ = filter_time_s_;
    } else {
      ++counters_.gnss_position_rejected;
      if (filter_time_s_ - last_gnss_position_fused_s_ > settings_.reset_timeout_s) {
        // Persistently inconsistent: trust GNSS (EKF2's reset), forget the position's correlations.
        filter_state_.position_ned_m = gnss.position_ned_m - r_lever;
        covariance_.middleRows<3>(kP).setZero();
        covariance_.middleCols<3>(kP).setZero();
        hard_iron_cross_.middleRows<3>(kP).setZero();
        covariance_.block<3, 3>(kP, kP) = position_sigma.array().square().matrix().asDiagonal();
        last_gnss_position_fused_s_ = filter_time_s_;
        ++counters_.resets;
      }
    }
  }
  // Velocity: h = v + R (w x r), w = w_m - b_g;  H = [0, I, -[R (w x r)]x, 0, R [r]x].
  {
    const Mat3 r_now = filter_state_.attitude.toRotationMatrix();
    const Vec3 v_lever = r_now * omega.cross(lever);
    const Mat3 h_theta = -Skew(v_lever);
    const Mat3 h_bg = r_now * Skew(lever);
    const Vec3 innovation = gnss.velocity_ned_mps - (filter_state_.velocity_ned_mps + v_lever);
    const Covariance& pc = covariance_;
    const ErrorBy3 p_ht = pc.middleCols<3>(kV) + pc.middleCols<3>(kTheta) * h_theta.transpose() +
                         pc.middleCols<3>(kBg) * h_bg.transpose();
    Mat3 s = p_ht.middleRows<3>(kV) + h_theta * p_ht.middleRows<3>(kTheta) + h_bg * p_ht.middleRows<3>(kBg);
    s.diagonal() += velocity_sigma.array().square().matrix();
    const Mat3 b_ht = hard_iron_cross_.middleRows<3>(kV).transpose() +
                      hard_iron_cross_.middleRows<3>(kTheta).transpose() * h_theta.transpose() +
                      hard_iron_cross_.middleRows<3>(kBg).transpose() * h_bg.transpose();
    last_velocity_innovation_ = innovation;
    if (GatedUpdate<3>(p_ht, b_ht, s, innovation, &last_velocity_nis_)) {
      ++counters_.gnss_velocity_fused;
      last_gnss_velocity_fused_s_ = filter_time_s_;
    } else {
      ++counters_.gnss_velocity_rejected;
      if (filter_time_s_ - last_gnss_velocity_fused_s_ > settings_.reset_timeout_s) {
        filter_state_.velocity_ned_mps = gnss.velocity_ned_mps - v_lever;
        covariance_.middleRows<3>(kV).setZero();
        covariance_.middleCols<3>(kV).setZero();
        hard_iron_cross_.middleRows<3>(kV).setZero();
        covariance_.block<3, 3>(kV, kV) = velocity_sigma.array().square().matrix().asDiagonal();
        last_gnss_velocity_fused_s_ = filter_time_s_;
        ++counters_.resets;
      }
    }
  }
  new_nis_ = true;
}

void ErrorStateEkf::FuseMagnetometer(const MagnetometerSample& mag) noexcept {
  // Heading from the field: the angle that turns the predicted horizontal field R m_b onto the Earth field's
  // (its declination). With R = Exp(-dtheta) R_true, R m_b = m + [m]x dtheta (m the Earth field, NED), so
  //   nu = dtheta_z - m_D (m_N dtheta_x + m_E dtheta_y) / B_h^2:
  // through the vertical field the heading also sees the tilt. sigma = sigma_mag / B_h.
  // With the hard iron b_m estimated, R (m_b - b_m) = Exp(-dtheta) m + R db_m + noise, so the innovation also has
  // -g^T R db_m, g = (-m_E, m_N, 0) / B_h^2 the azimuth's gradient at m.
  const Vec3& m = settings_.magnetic_field_ned_t;
  const Mat3 r = filter_state_.attitude.toRotationMatrix();
  const Vec3 predicted = filter_state_.attitude * (mag.field_body_t - filter_state_.hard_iron_body_t);
  const double declination = std::atan2(m.y(), m.x());
  const double innovation = WrapAngle(declination - std::atan2(predicted.y(), predicted.x()));
  const double horizontal2 = m.x() * m.x() + m.y() * m.y();
  const Vec3 hard_iron_gradient = -r.transpose() * Vec3(-m.y() / horizontal2, m.x() / horizontal2, 0.0);
  FuseHeading(innovation, magnetometer_sensitivity_, hard_iron_gradient,
              settings_.magnetometer_sigma_t / m.head<2>().norm());
}

void ErrorStateEkf::FuseYaw(double yaw_innovation_rad, double sigma_rad) noexcept {
  // psi = atan2(R10, R00); under R <- (I + [dtheta]x) R:
  // dpsi = (-R00 R20 dtheta_x - R10 R20 dtheta_y + (R00^2 + R10^2) dtheta_z) / (R00^2 + R10^2).
  const Mat3 r = filter_state_.attitude.toRotationMatrix();
  const double c = r(0, 0) * r(0, 0) + r(1, 0) * r(1, 0);
  if (!(c > 1e-6)) return;  // pitch near +-90 deg: yaw undefined
  FuseHeading(yaw_innovation_rad, YawSensitivity(r), Vec3::Zero(), sigma_rad);
}

void ErrorStateEkf::SetHeadingCurvatureVariance(double variance) noexcept {
  // c = dtheta^T Q dtheta / 2 - tr(Q P) / 2 of a zero-mean Gaussian dtheta has variance tr(Q P Q P) / 2 (Isserlis)
  // and no correlation with dtheta (odd moments). As the tilt is learnt the same realisation shrinks: scale c, i.e.
  // its row and column, to the variance of the current P rather than draw a new one.
  const double previous = covariance_(kHeadingCurvature, kHeadingCurvature);
  if (previous > 0.0) {
    const double scale = std::sqrt(variance / previous);
    covariance_.col(kHeadingCurvature) *= scale;
    covariance_.row(kHeadingCurvature) *= scale;
    hard_iron_cross_.row(kHeadingCurvature) *= scale;
  }
  covariance_(kHeadingCurvature, kHeadingCurvature) = variance;
}

void ErrorStateEkf::FuseHeading(double innovation_rad, const HeadingSensitivity& sensitivity,
                                const Vec3& hard_iron_gradient, double sigma_rad) noexcept {
  // To second order nu = h . dtheta + c + tr(Q P) / 2 + n: H = [h on theta, 1 on c] and the innovation's mean
  // tr(Q P) / 2 removed (the Gaussian second-order filter, Gelb 1974, 6.1; its variance term is c's).
  const Mat3 qp = sensitivity.hessian * covariance_.block<3, 3>(kTheta, kTheta);  // unchanged by the scaling below
  SetHeadingCurvatureVariance(0.5 * (qp * qp).trace());
  const Vec3& h_theta = sensitivity.gradient;
  // H = [h on theta, 1 on c] and H_m = hard_iron_gradient on b_m (GatedUpdate); without the hard iron C and B are
  // zero and add exactly 0.
  const ErrorVector p_ht = covariance_.middleCols<3>(kTheta) * h_theta + covariance_.col(kHeadingCurvature) +
                           hard_iron_cross_ * hard_iron_gradient;
  const Vec3 b_ht = hard_iron_cross_.middleRows<3>(kTheta).transpose() * h_theta +
                    hard_iron_cross_.row(kHeadingCurvature).transpose() + hard_iron_covariance_ * hard_iron_gradient;
  Eigen::Matrix<double, 1, 1> s;
  s(0, 0) = h_theta.dot(p_ht.segment<3>(kTheta)) + p_ht(kHeadingCurvature) + hard_iron_gradient.dot(b_ht) +
            sigma_rad * sigma_rad;
  Eigen::Matrix<double, 1, 1> nu;
  nu(0, 0) = innovation_rad - 0.5 * qp.trace();
  double nis = 0.0;
  if (GatedUpdate<1>(p_ht, b_ht, s, nu, &nis)) {
    ++counters_.heading_fused;
  } else {
    ++counters_.heading_rejected;
  }
}

void ErrorStateEkf::FuseBaro(const BaroSample& baro) noexcept {
  // h = -(p + R r)_z + o;  H = [-e3^T, 0, e3^T [R r]x, 0, 0, 1].
  const Mat3 r = filter_state_.attitude.toRotationMatrix();
  const Vec3 r_lever = r * -settings_.imu_position_body_m;
  const Vec3 h_theta = Skew(r_lever).row(2).transpose();
  const ErrorVector p_ht = -covariance_.col(kP + 2) + covariance_.middleCols<3>(kTheta) * h_theta + covariance_.col(kBaro);
  Eigen::Matrix<double, 1, 1> s;
  s(0, 0) = -p_ht(kP + 2) + h_theta.dot(p_ht.segment<3>(kTheta)) + p_ht(kBaro) +
            settings_.baro_sigma_m * settings_.baro_sigma_m;
  const Vec3 b_ht = -hard_iron_cross_.row(kP + 2).transpose() + hard_iron_cross_.middleRows<3>(kTheta).transpose() * h_theta +
                    hard_iron_cross_.row(kBaro).transpose();
  Eigen::Matrix<double, 1, 1> nu;
  nu(0, 0) = baro.altitude_m - (-(filter_state_.position_ned_m.z() + r_lever.z()) + filter_state_.baro_offset_m);
  double nis = 0.0;
  if (GatedUpdate<1>(p_ht, b_ht, s, nu, &nis)) {
    ++counters_.baro_fused;
  } else {
    ++counters_.baro_rejected;
  }
}

bool ErrorStateEkf::TakeGnssNis(double* position_nis, double* velocity_nis) noexcept {
  *position_nis = last_position_nis_;
  *velocity_nis = last_velocity_nis_;
  const bool fresh = new_nis_;
  new_nis_ = false;
  return fresh;
}

// ---------------------------------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------------------------------

void ErrorStateEkf::RecomputeOutput() noexcept {
  output_state_ = filter_state_;
  for (int i = 0; i + 1 < imu_.Size(); ++i) PropagateNominal(imu_.At(i), imu_.At(i + 1), settings_.gravity_mps2, &output_state_);
}

EstimatorStatus ErrorStateEkf::Output(EstimatorOutput* out) const noexcept {
  *out = EstimatorOutput{};
  out->status = status_;
  if (!has_output_) return status_;
  const NavigationState& x = output_state_;
  Measurement& m = out->measurement;
  m.time_s = output_time_s_;
  CentreOfMassMotion(x, &m.position_ned_m, &m.velocity_ned_mps);
  m.euler_rad = EulerFromRotation(x.attitude.toRotationMatrix());
  m.omega_body_radps = output_rate_body_radps_;
  const auto d = covariance_.diagonal().cwiseMax(0.0).cwiseSqrt();
  out->position_sigma_m = d.segment<3>(kP);
  out->velocity_sigma_mps = d.segment<3>(kV);
  out->attitude_sigma_rad = d.segment<3>(kTheta);
  out->accel_bias_mps2 = x.accel_bias_mps2;
  out->gyro_bias_radps = x.gyro_bias_radps;
  out->gnss_position_innovation_m = last_position_innovation_;
  // EKF2 stops reporting its horizontal position valid after EKF2_NOAID_TOUT without aiding; so does this filter, at
  // its horizon's time (the output runs fusion_horizon_s ahead of it on the IMU alone, as the GNSS fused does).
  out->position_valid = !(status_ == EstimatorStatus::kDeadReckoning &&
                          filter_time_s_ - last_gnss_position_fused_s_ > settings_.dead_reckoning_limit_s);
  out->reset_count = reset_count_;
  out->position_reset_ned_m = position_reset_ned_m_;
  out->velocity_reset_ned_mps = velocity_reset_ned_mps_;
  return status_;
}

void ErrorStateEkf::CentreOfMassMotion(const NavigationState& x, Vec3* position_ned_m,
                                       Vec3* velocity_ned_mps) const noexcept {
  const Mat3 r = x.attitude.toRotationMatrix();
  const Vec3 lever = -settings_.imu_position_body_m;  // IMU -> centre of mass
  *position_ned_m = x.position_ned_m + r * lever;
  *velocity_ned_mps = x.velocity_ned_mps + r * output_rate_body_radps_.cross(lever);
}

}  // namespace helitrack
