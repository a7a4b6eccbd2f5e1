#pragma once
// An error-state (multiplicative) extended Kalman filter for a GNSS-aided strapdown IMU, in the form PX4's EKF2 and
// ArduPilot's EKF3 give their controllers (Sola, "Quaternion kinematics for the error-state Kalman filter", 2017,
// sections 5-7; docs/sensing.md).
//
// Nominal state: IMU position p and ground velocity v in NED, attitude quaternion q (body to NED), accelerometer
// and gyro biases b_a, b_g, the barometer's offset o (its altitude of the NED origin, drifting) and the
// magnetometer's hard-iron offset b_m (body axes, constant). Error state (19 estimated): dx = (dp, dv, dtheta, db_a,
// db_g, do, c, db_m) with the attitude error about the NED axes, R_true = Exp(dtheta) R, and c the heading's
// consider state (below). b_m is estimated only when the filter is given a prior spread for it
// (hard_iron_sigma_t > 0); otherwise its covariance stays zero and the magnetometer is taken as calibrated. Its
// block is kept beside the 17x17 covariance of the others (their cross-covariance C, 17x3, and its own, 3x3), so
// that the filter without it computes exactly what it did before it existed.
// The 16th state is there because the baro's datum is only known as well as the GNSS height at alignment and then
// drifts: treated as exact, it biases the height and makes the filter overconfident (EKF2 estimates it apart).
// With f = f_m - b_a and w = w_m - b_g:
//   p' = v,  v' = R f + g e3,  R' = R [w]x,  b_a' = n_ba,  b_g' = n_bg,  o' = n_o
//   dp' = dv,  dv' = -[R f]x dtheta - R db_a - R n_a,  dtheta' = -R db_g - R n_g.
// The nominal state is integrated with the trapezoidal rule over consecutive IMU samples; the covariance with
// F = I + A dt applied block by block (F P F^T in 3x16 strips: about 900 multiply-adds instead of a dense 8200).
//
// Delayed measurements (EKF2's fusion time horizon): the filter's state and covariance live `fusion_horizon_s`
// behind the newest IMU sample. IMU samples wait in a fixed-capacity ring; aiding measurements wait in their own
// rings and are fused when the filter reaches their time of validity. The output is the delayed state propagated
// through the buffered IMU samples to the newest one (recomputed only after a fusion, otherwise one step per
// sample), so it is exactly what fusing at the time of validity and re-propagating would give; its covariance is
// the filter's, at the horizon.
//
// Innovation gating: a vector innovation nu with covariance S is fused only when nu^T S^-1 nu is below the
// chi-square quantile of `gate_probability`; rejections are counted. Persistent rejection of GNSS for longer than
// `reset_timeout_s` resets position and velocity to GNSS (EKF2's reset). Start-up: alignment at rest (roll and pitch
// from the mean specific force, gyro bias from the mean rate, yaw from the heading sensor, position from GNSS).
#include <array>
#include <limits>
#include <optional>
#include <span>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {

/// Where the filter takes its heading from.
enum class HeadingAiding { kMagnetometer, kGnssYaw };

/// Filter settings. The noise figures describe the sensors (docs/sensing.md gives each one's datasheet source); by
/// default the simulator copies them from the sensor profile, i.e. the filter knows its sensors' datasheets.
struct ErrorStateEkfSettings {
  double gravity_mps2 = 9.81;
  double imu_period_s = 0.005;  ///< nominal IMU sample period [s]
  /// IMU position relative to the centre of mass, body axes. The GNSS antenna and the output are at the centre
  /// of mass (docs/sensing.md) [m].
  Vec3 imu_position_body_m = Vec3::Zero();

  // IMU (continuous-time densities)
  double gyro_noise_density_radps_rthz = 8.6e-5;    ///< [rad/s/sqrt(Hz)]
  double accel_noise_density_mps2_rthz = 6.9e-4;    ///< [m/s^2/sqrt(Hz)]
  double gyro_bias_random_walk_radps_rts = 4e-5;    ///< [rad/s/sqrt(s)]
  double accel_bias_random_walk_mps2_rts = 4e-4;    ///< [m/s^2/sqrt(s)]
  /// Turn-on accelerometer bias, 1-sigma per axis. At rest it cannot be told from tilt: the alignment gives the
  /// attitude the matching correlated uncertainty. The gyro bias starts at the mean rate of the alignment [m/s^2].
  double accel_bias_initial_sigma_mps2 = 0.196;
  /// A clipped axis (ImuSample::accel_clipped, gyro_clipped) lost what lies beyond the range; the filter widens
  /// that axis's process noise by this 1-sigma over every step that uses the sample (EKF2 does the same with a
  /// fixed 4.9 m/s^2). Default: the range itself, i.e. the lost part is taken to be as large as the part read.
  /// Zero: clipping is ignored [m/s^2], [rad/s].
  double accel_clip_sigma_mps2 = 156.9;
  double gyro_clip_sigma_radps = 34.9;

  // Aiding
  Vec3 gnss_position_sigma_m = Vec3(0.0085, 0.0085, 0.0148);
  Vec3 gnss_velocity_sigma_mps = Vec3(0.05, 0.05, 0.05);
  /// Weight each GNSS solution by the 1-sigma its receiver reports (GnssSample: UBX-NAV-PVT hAcc, vAcc, sAcc), never
  /// below the figures above, as EKF2 does (its position noise is max(hAcc, EKF2_GPS_P_NOISE)). false: the figures
  /// above alone, whatever the receiver reports.
  bool gnss_use_reported_accuracy = true;
  /// Pre-flight checks (EKF2's, in their simplest form: on the solution aligned on, not held over a time): the
  /// filter aligns only on a fix at least this good whose reported accuracies (the figures above where it reports
  /// none) are within the limits below; until then it keeps aligning.
  GnssFixType gnss_alignment_min_fix = GnssFixType::kThreeD;
  double gnss_alignment_max_horizontal_accuracy_m = 3.0;  ///< EKF2_REQ_EPH's default [m]
  double gnss_alignment_max_vertical_accuracy_m = 5.0;    ///< EKF2_REQ_EPV's default [m]
  double gnss_alignment_max_speed_accuracy_mps = 0.5;     ///< EKF2_REQ_SACC's default [m/s]
  HeadingAiding heading = HeadingAiding::kMagnetometer;
  /// Earth field the magnetometer heading is referred to, NED [T] (only its horizontal direction and strength).
  Vec3 magnetic_field_ned_t = Vec3(2.5e-5, 0.0, 4.33e-5);
  double magnetometer_sigma_t = 1.5e-8;  ///< per axis [T]
  /// Prior 1-sigma per body axis of the magnetometer's hard-iron offset, which the filter then estimates in flight
  /// as three states (the heading sees it through R (m_b - b_m); yawing and tilting make it observable). 0: the
  /// magnetometer is taken as calibrated (no estimate) [T].
  double hard_iron_sigma_t = 0.0;
  double yaw_sigma_rad = 0.0070;         ///< dual-antenna yaw [rad]
  bool fuse_baro = true;
  double baro_sigma_m = 0.10;
  double baro_drift_random_walk_mrts = 0.005;  ///< of the baro offset state [m/sqrt(s)]

  // Fusion
  double fusion_horizon_s = 0.15;      ///< the filter runs this far behind the newest IMU sample [s]
  bool compensate_gnss_delay = true;   ///< false: fuse GNSS as if valid on arrival (for comparison only)
  double gate_probability = 0.9999;    ///< chi-square gate of every innovation
  double gnss_timeout_s = 1.0;         ///< no GNSS fused for longer: kDeadReckoning [s]
  /// How long the position may be dead-reckoned on the IMU alone: past this time since the last GNSS position fused,
  /// the output's position_valid is false until GNSS is fused again (PX4 EKF2's EKF2_NOAID_TOUT, ArduPilot's EKF
  /// failsafe). Infinite, the default: never declared invalid [s].
  double dead_reckoning_limit_s = std::numeric_limits<double>::infinity();
  double reset_timeout_s = 2.0;        ///< GNSS rejected for longer: reset position/velocity to it [s]
  double alignment_duration_s = 2.0;   ///< at rest, before the first solution [s]
};

/// The scalar settings a scenario's `estimator:` section may set, with their sign rules (names relative to
/// "estimator."): the reader reads and ValidateErrorStateEkfSettings checks the same list.
std::span<const ScalarField<ErrorStateEkfSettings>> ErrorStateEkfScalarFields();

/// One-line message naming the first invalid setting (relative to "estimator."), or nothing.
std::optional<std::string> ValidateErrorStateEkfSettings(const ErrorStateEkfSettings& settings);

/// The filter's nominal state.
struct NavigationState {
  Vec3 position_ned_m = Vec3::Zero();    ///< of the IMU
  Vec3 velocity_ned_mps = Vec3::Zero();  ///< of the IMU, ground
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  ///< body to NED
  Vec3 accel_bias_mps2 = Vec3::Zero();
  Vec3 gyro_bias_radps = Vec3::Zero();
  double baro_offset_m = 0.0;  ///< barometric altitude of the NED origin (datum + drift)
  Vec3 hard_iron_body_t = Vec3::Zero();  ///< magnetometer hard-iron offset, body axes [T]
};

/// Fixed-capacity FIFO ring (no allocation).
template <class T, int Capacity>
class Ring {
 public:
  bool Push(const T& value) {
    if (size_ == Capacity) return false;
    data_[(head_ + size_) % Capacity] = value;
    ++size_;
    return true;
  }
  void PopFront() {
    head_ = (head_ + 1) % Capacity;
    --size_;
  }
  const T& Front() const { return data_[head_]; }
  const T& At(int i) const { return data_[(head_ + i) % Capacity]; }
  const T& Back() const { return data_[(head_ + size_ - 1) % Capacity]; }
  int Size() const { return size_; }
  bool Empty() const { return size_ == 0; }
  void Clear() { head_ = size_ = 0; }

 private:
  std::array<T, Capacity> data_{};
  int head_ = 0;
  int size_ = 0;
};

/// A heading measurement to second order in the attitude error dtheta (R_true = Exp(dtheta) R):
/// innovation = gradient . dtheta + dtheta^T hessian dtheta / 2 + noise.
struct HeadingSensitivity {
  Vec3 gradient = Vec3::Zero();
  Mat3 hessian = Mat3::Zero();
};

/// The azimuth atan2(q_y, q_x) of q(x) = Exp(x) a, to second order in the rotation vector x at 0 (a with a
/// horizontal part). Both heading aids are such an azimuth: the magnetometer's of the Earth field seen through the
/// estimated attitude (a = m, x = -dtheta), the dual-antenna yaw's of the body x axis (a = R e1, x = dtheta).
HeadingSensitivity AzimuthOfRotatedVector(const Vec3& a);

/// The magnetometer's heading innovation nu = az(m) - az(R m_b) with R m_b = Exp(-dtheta) m (m the Earth field, NED).
HeadingSensitivity MagnetometerHeadingSensitivity(const Vec3& field_ned);

/// The dual-antenna yaw innovation nu = az(R_true e1) - az(R e1) with R_true e1 = Exp(dtheta) R e1.
HeadingSensitivity YawSensitivity(const Mat3& body_to_ned);

class ErrorStateEkf final : public StateEstimator {
 public:
  /// 16 estimated error states and one consider state (kHeadingCurvature, below) in covariance(); the hard-iron
  /// offset's three beside them (hard_iron_covariance, hard_iron_cross_covariance).
  static constexpr int kErrorStates = 17;
  static constexpr int kImuCapacity = 256;  ///< IMU samples in the horizon ring
  static constexpr int kAidingCapacity = 64;
  using Covariance = Eigen::Matrix<double, kErrorStates, kErrorStates>;
  // Offsets of the error-state blocks.
  static constexpr int kP = 0, kV = 3, kTheta = 6, kBa = 9, kBg = 12, kBaro = 15;
  /// The heading measurement's second-order error in the attitude error, c = dtheta^T Q dtheta / 2 - tr(Q P) / 2
  /// (HeadingSensitivity): a consider state (Schmidt), never estimated nor injected. It persists while the tilt is
  /// uncertain, so fusing the heading 50 times a second as if its error were white would take the heading for
  /// known far beyond what the tilt allows; its variance is tr(Q P Q P) / 2 at every heading update.
  static constexpr int kHeadingCurvature = 16;
  using CrossCovariance = Eigen::Matrix<double, kErrorStates, 3>;

  /// `settings` must pass ValidateErrorStateEkfSettings.
  explicit ErrorStateEkf(const ErrorStateEkfSettings& settings);

  void Reset() noexcept override;
  void FeedImu(const ImuSample& sample) noexcept override;
  void FeedGnss(const GnssSample& sample) noexcept override;
  void FeedMagnetometer(const MagnetometerSample& sample) noexcept override;
  void FeedYaw(const YawSample& sample) noexcept override;
  void FeedBaro(const BaroSample& sample) noexcept override;
  EstimatorStatus Output(EstimatorOutput* output) const noexcept override;
  const EstimatorCounters& counters() const noexcept override { return counters_; }
  /// The alignment at rest, then the fusion horizon the filter runs behind the newest IMU sample.
  [[nodiscard]] double AlignmentTimeS() const noexcept override {
    return settings_.alignment_duration_s + settings_.fusion_horizon_s;
  }

  // The filter at its fusion horizon (for consistency tests and logs).
  [[nodiscard]] double filter_time_s() const { return filter_time_s_; }
  [[nodiscard]] const NavigationState& filter_state() const { return filter_state_; }
  [[nodiscard]] const Covariance& covariance() const { return covariance_; }
  /// The hard-iron offset's covariance (body axes) and its cross-covariance with the other error states (zero
  /// unless hard_iron_sigma_t > 0) [T^2], [.. T].
  [[nodiscard]] const Mat3& hard_iron_covariance() const { return hard_iron_covariance_; }
  [[nodiscard]] const CrossCovariance& hard_iron_cross_covariance() const { return hard_iron_cross_; }
  /// Normalised innovation squared of the last gated GNSS position / velocity innovation (3 dof each) and whether
  /// it was a new one since the previous call of TakeGnssNis.
  bool TakeGnssNis(double* position_nis, double* velocity_nis) noexcept;
  [[nodiscard]] const ErrorStateEkfSettings& settings() const { return settings_; }
  /// Innovations of the last fused or rejected GNSS sample, NED [m], [m/s].
  [[nodiscard]] const Vec3& last_gnss_position_innovation() const { return last_position_innovation_; }
  [[nodiscard]] const Vec3& last_gnss_velocity_innovation() const { return last_velocity_innovation_; }

  /// One step of the nominal state from sample s0 to s1 (trapezoidal). Public for the benchmark and tests.
  static void PropagateNominal(const ImuSample& s0, const ImuSample& s1, double gravity_mps2, NavigationState* x);

 private:
  void Align(const ImuSample& newest) noexcept;
  void StepFilter(const ImuSample& s0, const ImuSample& s1) noexcept;
  void PropagateCovariance(const Mat3& r, const Vec3& specific_force_ned, const ImuSample& s0,
                           const ImuSample& s1) noexcept;
  void FuseDue() noexcept;
  void FuseGnss(const GnssSample& gnss) noexcept;
  /// The 1-sigma a solution is weighted by: the receiver's report, never below the assumed figures (or those alone
  /// without gnss_use_reported_accuracy).
  [[nodiscard]] Vec3 GnssPositionSigma(const GnssSample& gnss) const noexcept;
  [[nodiscard]] Vec3 GnssVelocitySigma(const GnssSample& gnss) const noexcept;
  /// The pre-flight checks on the solution the alignment would take.
  [[nodiscard]] bool GnssFitForAlignment(const GnssSample& gnss) const noexcept;
  void FuseMagnetometer(const MagnetometerSample& mag) noexcept;
  void FuseYaw(double yaw_innovation_rad, double sigma_rad) noexcept;
  /// `hard_iron_gradient`: d innovation / d b_m (zero for the dual-antenna yaw).
  void FuseHeading(double innovation_rad, const HeadingSensitivity& sensitivity, const Vec3& hard_iron_gradient,
                   double sigma_rad) noexcept;
  void SetHeadingCurvatureVariance(double variance) noexcept;
  void FuseBaro(const BaroSample& baro) noexcept;
  /// p_ht = P H^T + C H_m^T and b_ht = C^T H^T + B H_m^T of a measurement with Jacobian H on the 17 states and
  /// H_m on the hard iron (covariance [[P, C], [C^T, B]]); s = H p_ht + H_m b_ht + R.
  template <int M>
  bool GatedUpdate(const Eigen::Matrix<double, kErrorStates, M>& p_ht, const Eigen::Matrix<double, 3, M>& b_ht,
                   const Eigen::Matrix<double, M, M>& s, const Eigen::Matrix<double, M, 1>& innovation,
                   double* nis) noexcept;
  void InjectError(const Eigen::Matrix<double, kErrorStates, 1>& dx, const Vec3& hard_iron_dx) noexcept;
  void RecomputeOutput() noexcept;
  /// The output's position and ground velocity at the centre of mass (the measurement's) of a nominal state.
  void CentreOfMassMotion(const NavigationState& x, Vec3* position_ned_m, Vec3* velocity_ned_mps) const noexcept;
  [[nodiscard]] Vec3 BodyRateAt(const ImuSample& s, const NavigationState& x) const;

  ErrorStateEkfSettings settings_;
  double gate_1dof_ = 0.0, gate_3dof_ = 0.0;
  int horizon_samples_ = 0;
  HeadingSensitivity magnetometer_sensitivity_;  ///< of the Earth field, constant in the NED error frame

  EstimatorStatus status_ = EstimatorStatus::kAligning;
  EstimatorCounters counters_;
  Ring<ImuSample, kImuCapacity> imu_;  ///< from the filter time (front) to the newest sample (back)
  Ring<GnssSample, kAidingCapacity> gnss_;
  Ring<MagnetometerSample, kAidingCapacity> mag_;
  Ring<YawSample, kAidingCapacity> yaw_;
  Ring<BaroSample, kAidingCapacity> baro_;

  NavigationState filter_state_;
  Covariance covariance_ = Covariance::Zero();
  CrossCovariance hard_iron_cross_ = CrossCovariance::Zero();  ///< C = E[dx db_m^T]
  Mat3 hard_iron_covariance_ = Mat3::Zero();                   ///< B = E[db_m db_m^T]
  double filter_time_s_ = 0.0;
  NavigationState output_state_;
  Vec3 output_rate_body_radps_ = Vec3::Zero();
  double output_time_s_ = 0.0;
  bool has_output_ = false;

  // Alignment accumulators
  Vec3 align_gyro_sum_ = Vec3::Zero();
  Vec3 align_accel_sum_ = Vec3::Zero();
  long align_count_ = 0;
  double align_start_s_ = 0.0;
  double baro_sum_ = 0.0;
  long baro_count_ = 0;

  double last_gnss_position_fused_s_ = 0.0;
  double last_gnss_velocity_fused_s_ = 0.0;
  double last_position_nis_ = 0.0, last_velocity_nis_ = 0.0;
  bool new_nis_ = false;
  Vec3 last_position_innovation_ = Vec3::Zero();
  Vec3 last_velocity_innovation_ = Vec3::Zero();
  // EstimatorOutput's reset count and the last reset's steps.
  long reset_count_ = 0;
  Vec3 position_reset_ned_m_ = Vec3::Zero();
  Vec3 velocity_reset_ned_mps_ = Vec3::Zero();
};

}  // namespace helitrack
