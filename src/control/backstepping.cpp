#include "helitrack/control/backstepping.hpp"
#include "helitrack/math/validation.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "helitrack/math/rotation.hpp"
#include "helitrack/model/trim.hpp"

namespace helitrack {
namespace {


bool CommandFinite(const AttitudeCommand& c, bool feedforward) {
  const bool base = c.euler_desired_rad.allFinite() && std::isfinite(c.thrust_main_n);
  if (!feedforward) return base;  // the rate and acceleration fields are unused: garbage there is harmless
  return base && c.euler_rate_desired_radps.allFinite() && c.euler_accel_desired_radps2.allFinite();
}

}  // namespace

BacksteppingSettings PaperBacksteppingSettings(const HelicopterParameters& params) {
  BacksteppingSettings s;
  s.alpha = kBacksteppingRecommendedAlpha;
  // Critical damping of eta'' + alpha eta' + I^-1 K_eta eta = 0 on each axis: alpha^2 = 4 K_i / I_i.
  s.k_eta = 0.25 * s.alpha * s.alpha * params.inertia_diag_kgm2;
  s.feedforward_euler_rate = false;
  s.k_z = Vec3::Zero();
  s.tilt_max_rad = params.tilt_max_rad;
  s.thrust_tail_max_n = params.thrust_tail_max_n;
  return s;
}

std::optional<std::string> ValidateBacksteppingSettings(const BacksteppingSettings& s) {
  for (int i = 0; i < 3; ++i) {
    const std::string k_eta = ElementName("k_eta", i);
    if (!std::isfinite(s.k_eta[i])) return FieldError(k_eta, "finite", s.k_eta[i]);
    if (!(s.k_eta[i] > 0.0)) return FieldError(k_eta, "positive (K_eta positive definite)", s.k_eta[i]);
    const std::string k_z = ElementName("k_z", i);
    if (!std::isfinite(s.k_z[i])) return FieldError(k_z, "finite", s.k_z[i]);
    if (s.k_z[i] < 0.0) return FieldError(k_z, "non-negative", s.k_z[i]);
  }
  if (!std::isfinite(s.alpha) || !(s.alpha > 0.0)) return FieldError("alpha", "positive and finite", s.alpha);
  if (!std::isfinite(s.tilt_max_rad) || !(s.tilt_max_rad > 0.0))
    return FieldError("tilt_max_rad", "positive and finite", s.tilt_max_rad);
  if (!std::isfinite(s.thrust_tail_max_n) || !(s.thrust_tail_max_n > 0.0))
    return FieldError("thrust_tail_max_n", "positive and finite", s.thrust_tail_max_n);
  return std::nullopt;
}

BacksteppingAttitude::BacksteppingAttitude(const HelicopterParameters& params, const BacksteppingSettings& settings)
    : params_(params), settings_(settings) {
  if (const auto error = ValidateParameters(params)) throw std::invalid_argument("BacksteppingAttitude: " + *error);
  if (const auto error = ValidateBacksteppingSettings(settings))
    throw std::invalid_argument("BacksteppingAttitude: " + *error);
  const HoverTrim trim = SolveHoverTrim(params_, ForceModel::kPaper);
  safe_inputs_ = trim.inputs;
  safe_inputs_.thrust_main_n = params_.WeightN();
  if (!trim.converged) safe_inputs_ = RotorInputs{params_.WeightN(), 0.0, 0.0, 0.0};
}

Vec3 BacksteppingAttitude::EulerError(const Vec3& euler_rad, const Vec3& euler_desired_rad) {
  Vec3 e = euler_rad - euler_desired_rad;
  e.z() = WrapAngle(e.z());
  return e;
}

double BacksteppingAttitude::W1(const Vec3& e) const { return 0.5 * e.dot(settings_.k_eta.cwiseProduct(e)); }

Vec3 BacksteppingAttitude::VirtualRate(const Vec3& euler_rad, const Vec3& e, const AttitudeCommand& command) const {
  // omega_d makes W1dot = -alpha e' K_eta e: H omega_d = eta_d_dot - alpha e (the paper drops eta_d_dot).
  const Vec3 reference_rate = settings_.feedforward_euler_rate ? command.euler_rate_desired_radps : Vec3::Zero();
  return EulerRateMatrixInverse(euler_rad) * (reference_rate - settings_.alpha * e);
}

double BacksteppingAttitude::W2(const AttitudeMeasurement& m, const AttitudeCommand& command) const {
  const Vec3 e = EulerError(m.euler_rad, command.euler_desired_rad);
  const Vec3 z1 = m.omega_body_radps - VirtualRate(m.euler_rad, e, command);
  return W1(e) + 0.5 * z1.dot(params_.inertia_diag_kgm2.cwiseProduct(z1));
}

ControlStatus BacksteppingAttitude::Update(const AttitudeMeasurement& m, const AttitudeCommand& command,
                                           BacksteppingOutput* out) const noexcept {
  if (out == nullptr) return ControlStatus::kInvalidInput;
  const bool feedforward = settings_.feedforward_euler_rate;
  const double thrust = command.thrust_main_n;
  const bool thrust_valid = std::isfinite(thrust) && thrust >= 0.0;
  auto fail = [&]() noexcept {
    out->inputs = safe_inputs_;
    out->inputs.thrust_main_n = thrust_valid ? thrust : params_.WeightN();
    out->torque_requested_nm = Vec3::Zero();
    out->torque_commanded_nm = Vec3::Zero();
    out->euler_error_rad = Vec3::Zero();
    out->saturated = false;
    out->status = ControlStatus::kInvalidInput;
    return out->status;
  };
  if (!m.euler_rad.allFinite() || !m.omega_body_radps.allFinite() || !CommandFinite(command, feedforward) ||
      !thrust_valid || !(std::cos(m.euler_rad.y()) > kMinCosPitch)) {
    return fail();
  }

  const Vec3& inertia = params_.inertia_diag_kgm2;
  const Vec3& omega = m.omega_body_radps;
  const Vec3 e = EulerError(m.euler_rad, command.euler_desired_rad);
  const Mat3 h = EulerRateMatrix(m.euler_rad);          // eq (6)
  const Mat3 gamma = EulerRateMatrixInverse(m.euler_rad);  // gamma = H^-1
  const Vec3 euler_rate = h * omega;                     // eq (3), from the measurement
  const Mat3 gamma_dot = EulerRateMatrixInverseDot(m.euler_rad, euler_rate);
  const Vec3 reference_rate = feedforward ? command.euler_rate_desired_radps : Vec3::Zero();
  const Vec3 reference_accel = feedforward ? command.euler_accel_desired_radps2 : Vec3::Zero();
  const Vec3 error_rate = euler_rate - reference_rate;  // paper: eta_dot (constant eta_d)

  // omega_d = gamma (eta_d_dot - alpha e); its exact time derivative along the measured motion.
  const Vec3 omega_d = gamma * (reference_rate - settings_.alpha * e);
  const Vec3 omega_d_dot = gamma_dot * (reference_rate - settings_.alpha * e) +
                           gamma * (reference_accel - settings_.alpha * error_rate);
  const Vec3 z1 = omega - omega_d;
  // Section IV: tau = omega x I omega + I omega_d_dot - H' K_eta e; with feed-forward off,
  // I omega_d_dot = -alpha I gamma eta_dot - alpha I gamma_dot e exactly as printed. Extension: - K_z z1.
  const Vec3 tau = omega.cross(inertia.cwiseProduct(omega)) + inertia.cwiseProduct(omega_d_dot) -
                   h.transpose() * settings_.k_eta.cwiseProduct(e) - settings_.k_z.cwiseProduct(z1);

  // Eq (13): v_c = A^-1(T_M) (tau - B(T_M)).
  const TorqueInputMap map = ComputeTorqueInputMap(params_, thrust);
  Vec3 v = map.a.partialPivLu().solve(tau - map.b);
  bool saturated = false;
  const double tail_max = settings_.thrust_tail_max_n;
  if (std::abs(v.z()) > tail_max) {
    // Clip T_T and keep the roll and pitch torque: re-solve rows 0-1 of (13) for (a, b) with the clipped T_T.
    v.z() = std::clamp(v.z(), -tail_max, tail_max);
    const Vec2 rhs = (tau - map.b).head<2>() - map.a.block<2, 1>(0, 2) * v.z();
    v.head<2>() = map.a.block<2, 2>(0, 0).partialPivLu().solve(rhs);
    saturated = true;
  }
  const double tilt = v.head<2>().lpNorm<Eigen::Infinity>();
  if (tilt > settings_.tilt_max_rad) {
    v.head<2>() *= settings_.tilt_max_rad / tilt;  // uniform scaling keeps the roll/pitch torque's direction
    saturated = true;
  }

  RotorInputs inputs;
  inputs.thrust_main_n = thrust;
  inputs.tilt_lon_rad = v.x();
  inputs.tilt_lat_rad = v.y();
  inputs.thrust_tail_n = v.z();
  const Vec3 commanded = map.a * v + map.b;
  if (!v.allFinite() || !tau.allFinite()) return fail();  // overflow on extreme (finite) inputs

  out->inputs = inputs;
  out->torque_requested_nm = tau;
  out->torque_commanded_nm = commanded;
  out->euler_error_rad = e;
  out->saturated = saturated;
  out->status = saturated ? ControlStatus::kSaturated : ControlStatus::kOk;
  return out->status;
}

}  // namespace helitrack
