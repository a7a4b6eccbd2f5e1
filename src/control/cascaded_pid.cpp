#include "helitrack/control/cascaded_pid.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include <Eigen/LU>

#include "helitrack/math/rotation.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack {
namespace {

Vec3 ClampAbs(const Vec3& v, const Vec3& limit) { return v.cwiseMax(-limit).cwiseMin(limit); }

}  // namespace

// PX4's AttitudeControl::update (Brescianini, Hehn and D'Andrea, "Nonlinear quadrocopter attitude control", ETH
// 2013): the reduced attitude qd_red turns the current thrust axis onto the desired one by the shortest rotation;
// the remaining pure yaw rotation q_mix is scaled by yaw_w = K_yaw / K_roll_pitch before it is added back, and the
// yaw gain becomes K_roll_pitch, so a small yaw error still sees K_yaw while a large one cannot take the rates from
// roll and pitch (or drive the tail rotor into its limit by itself). Error 2 Im(q_e) (canonical), per body axis.
Vec3 AttitudeRateSetpoint(const Mat3& r, const Mat3& r_desired, const Vec3& attitude_p) noexcept {
  const double roll_pitch_gain = 0.5 * (attitude_p.x() + attitude_p.y());
  const double yaw_weight = roll_pitch_gain > 0.0 ? std::clamp(attitude_p.z() / roll_pitch_gain, 0.0, 1.0) : 0.0;
  const Eigen::Quaterniond q(r), qd(r_desired);
  Eigen::Quaterniond qd_red = Eigen::Quaterniond::FromTwoVectors(r.col(2), r_desired.col(2));
  if (std::abs(qd_red.x()) > 1.0 - 1e-5 || std::abs(qd_red.y()) > 1.0 - 1e-5) {
    qd_red = qd;  // thrust axes opposite: the shortest rotation is undefined, use the full attitude
  } else {
    qd_red = qd_red * q;
  }
  Eigen::Quaterniond q_mix = qd_red.inverse() * qd;
  if (q_mix.w() < 0.0) q_mix.coeffs() = -q_mix.coeffs();
  const double mix_w = std::clamp(q_mix.w(), -1.0, 1.0), mix_z = std::clamp(q_mix.z(), -1.0, 1.0);
  const Eigen::Quaterniond yaw_part(std::cos(yaw_weight * std::acos(mix_w)), 0.0, 0.0,
                                    std::sin(yaw_weight * std::asin(mix_z)));
  Eigen::Quaterniond qe = q.inverse() * (qd_red * yaw_part);
  if (qe.w() < 0.0) qe.coeffs() = -qe.coeffs();
  const Vec3 gain(attitude_p.x(), attitude_p.y(), yaw_weight > 0.0 ? roll_pitch_gain : attitude_p.z());
  return gain.cwiseProduct(2.0 * qe.vec());
}

std::optional<std::string> ValidateCascadedPidSettings(const CascadedPidSettings& s) {
  const ScalarRule scalars[] = {
      {"sample_time_s", s.sample_time_s, true},
      {"velocity_integral_limit_mps2", s.velocity_integral_limit_mps2, false},
      {"max_speed_mps", s.max_speed_mps, true},
      {"tilt_max_rad", s.tilt_max_rad, true},
      {"thrust_min_n", s.thrust_min_n, false},
      {"thrust_max_n", s.thrust_max_n, true},
      {"tilt_input_max_rad", s.tilt_input_max_rad, true},
      {"thrust_tail_max_n", s.thrust_tail_max_n, true},
  };
  if (auto error = CheckScalars(scalars)) return error;
  const struct {
    const char* name;
    const Vec3& v;
  } gains[] = {{"position_p", s.position_p}, {"velocity_p", s.velocity_p}, {"velocity_i", s.velocity_i},
               {"velocity_d", s.velocity_d}, {"attitude_p", s.attitude_p}, {"rate_p", s.rate_p},
               {"rate_i", s.rate_i},         {"rate_d", s.rate_d},         {"rate_ff", s.rate_ff}};
  for (const auto& g : gains)
    for (int i = 0; i < 3; ++i)
      if (!(std::isfinite(g.v[i]) && g.v[i] >= 0.0)) return FieldError(ElementName(g.name, i), "non-negative", g.v[i]);
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(s.rate_max_radps[i]) && s.rate_max_radps[i] > 0.0))
      return FieldError(ElementName("rate_max_radps", i), "positive", s.rate_max_radps[i]);
  if (!(s.tilt_max_rad < 0.5 * kPi)) return FieldError("tilt_max_rad", "below pi/2", s.tilt_max_rad);
  if (!(s.tilt_input_max_rad < 0.5 * kPi)) return FieldError("tilt_input_max_rad", "below pi/2", s.tilt_input_max_rad);
  if (!(s.thrust_max_n > s.thrust_min_n)) {
    return FieldError("thrust_max_n", "greater than thrust_min_n (" + FormatNumber(s.thrust_min_n) + ")", s.thrust_max_n);
  }
  return std::nullopt;
}

CascadedPid::CascadedPid(const HelicopterParameters& params, const CascadedPidSettings& settings)
    : params_(params), settings_(settings) {}

void CascadedPid::Reset() noexcept {
  velocity_integral_.setZero();
  rate_integral_.setZero();
  previous_velocity_error_.setZero();
  previous_rate_error_.setZero();
  has_previous_ = false;
}

ControlStatus CascadedPid::Step(const Measurement& m, const ReferenceSample& ref, ControllerOutput* out) noexcept {
  const CascadedPidSettings& s = settings_;
  const double dt = s.sample_time_s;
  const double mass = params_.mass_kg, g = params_.gravity_mps2;
  const bool finite = m.AllFinite() && ref.position_ned_m.allFinite() && ref.velocity_ned_mps.allFinite() &&
                      ref.acceleration_ned_mps2.allFinite() && std::isfinite(ref.yaw_rad) &&
                      std::abs(m.euler_rad.y()) < 0.5 * kPi;
  if (!finite) {
    // Safe output: hover thrust, level rotor, tail thrust balancing the hover reaction torque.
    out->inputs = RotorInputs{params_.WeightN(), -MainRotorReactionTorque(params_, params_.WeightN()) /
                                                     params_.tail_rotor_hub_m.x(), 0.0, 0.0};
    out->euler_desired_rad = Vec3(0.0, 0.0, std::isfinite(ref.yaw_rad) ? ref.yaw_rad : 0.0);
    out->saturated = false;
    out->status = ControlStatus::kInvalidInput;
    return out->status;
  }
  bool saturated = false;

  // Position P with velocity feed-forward, limited speed.
  Vec3 velocity_sp = ref.velocity_ned_mps + s.position_p.cwiseProduct(ref.position_ned_m - m.position_ned_m);
  if (velocity_sp.norm() > s.max_speed_mps) {
    velocity_sp *= s.max_speed_mps / velocity_sp.norm();
    saturated = true;
  }
  // Velocity PID with acceleration feed-forward; derivative on the error, zero on the first sample.
  const Vec3 velocity_error = velocity_sp - m.velocity_ned_mps;
  const Vec3 velocity_error_rate = has_previous_ ? Vec3((velocity_error - previous_velocity_error_) / dt) : Vec3::Zero();
  Vec3 accel_sp = ref.acceleration_ned_mps2 + s.velocity_p.cwiseProduct(velocity_error) + velocity_integral_ +
                  s.velocity_d.cwiseProduct(velocity_error_rate);

  // Thrust vector T b3 = m (g e3 - a_sp), b3 = body z in NED. Vertical priority: the vertical part is limited first,
  // the horizontal part gets what the tilt limit and the thrust ceiling leave (PX4's thrust-vector saturation).
  Vec3 thrust_vector = mass * (Vec3(0.0, 0.0, g) - accel_sp);
  const double t_max = s.thrust_max_n, t_min = std::max(s.thrust_min_n, 1e-3 * params_.WeightN());
  double vertical = std::clamp(thrust_vector.z(), t_min * std::cos(s.tilt_max_rad), t_max);
  bool vertical_saturated = vertical != thrust_vector.z();
  Vec2 horizontal = thrust_vector.head<2>();
  const double horizontal_max =
      std::min(vertical * std::tan(s.tilt_max_rad), std::sqrt(std::max(0.0, t_max * t_max - vertical * vertical)));
  bool horizontal_saturated = false;
  if (horizontal.norm() > horizontal_max) {
    horizontal *= horizontal_max / horizontal.norm();
    horizontal_saturated = true;
  }
  thrust_vector = Vec3(horizontal.x(), horizontal.y(), vertical);
  saturated = saturated || vertical_saturated || horizontal_saturated;

  // Anti-windup: integrate only while the axis' output is not saturated (PX4 freezes the integrator).
  const Vec3 increment = s.velocity_i.cwiseProduct(velocity_error) * dt;
  if (!horizontal_saturated) velocity_integral_.head<2>() += increment.head<2>();
  if (!vertical_saturated) velocity_integral_.z() += increment.z();
  velocity_integral_ = ClampAbs(velocity_integral_, Vec3::Constant(s.velocity_integral_limit_mps2));
  previous_velocity_error_ = velocity_error;

  // Desired attitude: body z along the thrust vector, body x toward the desired yaw.
  const double thrust = thrust_vector.norm();
  const Vec3 b3 = thrust_vector / thrust;
  const Vec3 heading(std::cos(ref.yaw_rad), std::sin(ref.yaw_rad), 0.0);
  const Vec3 b2 = b3.cross(heading).normalized();
  Mat3 r_desired;
  r_desired.col(0) = b2.cross(b3);
  r_desired.col(1) = b2;
  r_desired.col(2) = b3;
  // The outer/inner interface's injection point (zero unless a closed loop injects there), on the attitude the
  // attitude loop tracks and on the thrust command.
  const InnerLoopCommandOffset& offset = inner_loop_command_offset();
  if (!offset.euler_rad.isZero(0.0)) r_desired = RotationBodyToNed(EulerFromRotation(r_desired) + offset.euler_rad);
  const Mat3 r = RotationBodyToNed(m.euler_rad);

  // Attitude P on the rotation error with roll and pitch before yaw, then the body-rate PID with gyroscopic
  // compensation. The yaw feed-forward psi_d_dot is a rate about NED z, R^T e3 in the body frame.
  Vec3 rate_sp = AttitudeRateSetpoint(r, r_desired, s.attitude_p) + r.row(2).transpose() * ref.yaw_rate_radps;
  rate_sp = ClampAbs(rate_sp, s.rate_max_radps);
  const Vec3 rate_error = rate_sp - m.omega_body_radps;
  const Vec3 rate_error_rate = has_previous_ ? Vec3((rate_error - previous_rate_error_) / dt) : Vec3::Zero();
  previous_rate_error_ = rate_error;
  has_previous_ = true;
  const Vec3& inertia = params_.inertia_diag_kgm2;
  // The rate feed-forward holds a rate against the rotor's flapping damping; where the plant damps less than it
  // assumes (eq 10's plant has no flapping), it drives the rate past the setpoint: the steady rate is
  // (rate_ff + rate_p) / rate_p times the setpoint (6 in roll, 3.5 in pitch), and after a large transient (a
  // 165-degree turn of the nose) the input saturates and the attitude loop cannot brake: a limit cycle of +-1.1 rad
  // in pitch at 8 rad/s (docs/comparison.md). An axis whose measured rate is beyond kRunawayFactor times its limit
  // drops the feed-forward, so the P term alone brakes it. Healthy flights stay below (the paper helix's start
  // transient peaks at 3.6 rad/s, 1.2 times the limit): there the law is unchanged.
  constexpr double kRunawayFactor = 1.5;
  Vec3 rate_ff = s.rate_ff;
  for (int i = 0; i < 3; ++i)
    if (std::abs(m.omega_body_radps[i]) > kRunawayFactor * s.rate_max_radps[i]) rate_ff[i] = 0.0;
  const Vec3 angular_accel_sp = rate_ff.cwiseProduct(rate_sp) + s.rate_p.cwiseProduct(rate_error) + rate_integral_ +
                                s.rate_d.cwiseProduct(rate_error_rate);
  const Vec3 torque = inertia.cwiseProduct(angular_accel_sp) +
                      m.omega_body_radps.cross(inertia.cwiseProduct(m.omega_body_radps));

  // Rotor inputs through eq (13), then their limits.
  const double thrust_main = std::clamp(thrust + offset.thrust_main_n, s.thrust_min_n, s.thrust_max_n);
  const TorqueInputMap map = ComputeTorqueInputMap(params_, thrust_main);
  const Vec3 v_c = map.a.partialPivLu().solve(torque - map.b);
  const Vec3 limits(s.tilt_input_max_rad, s.tilt_input_max_rad, s.thrust_tail_max_n);
  const Vec3 v_limited = ClampAbs(v_c, limits);
  const bool input_saturated = (v_limited - v_c).cwiseAbs().maxCoeff() > 0.0;
  if (!input_saturated) rate_integral_ += s.rate_i.cwiseProduct(rate_error) * dt;
  saturated = saturated || input_saturated;

  out->inputs = RotorInputs{thrust_main, v_limited.z(), v_limited.x(), v_limited.y()};
  out->euler_desired_rad = EulerFromRotation(r_desired);
  // Logged unwrapped, as the plant's and the MPC's yaw are: psi_d continues the reference's yaw, not (-pi, pi].
  out->euler_desired_rad.z() = ref.yaw_rad + WrapAngle(out->euler_desired_rad.z() - ref.yaw_rad);
  out->saturated = saturated;
  out->status = saturated ? ControlStatus::kSaturated : ControlStatus::kOk;
  return out->status;
}

// The continuous state in a fixed order: velocity integral, rate integral, previous velocity error, previous rate
// error (3 each).
void CascadedPid::ReadContinuousState(std::span<double> state) const {
  Eigen::Map<Eigen::Matrix<double, 12, 1>> x(state.data());
  x << velocity_integral_, rate_integral_, previous_velocity_error_, previous_rate_error_;
}

void CascadedPid::WriteContinuousState(std::span<const double> state) noexcept {
  const Eigen::Map<const Eigen::Matrix<double, 12, 1>> x(state.data());
  velocity_integral_ = x.segment<3>(0);
  rate_integral_ = x.segment<3>(3);
  previous_velocity_error_ = x.segment<3>(6);
  previous_rate_error_ = x.segment<3>(9);
}

}  // namespace helitrack
