#include "helitrack/control/gust_peak_bound.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "helitrack/model/rotor_forces.hpp"

namespace helitrack {

namespace {

// Largest gain of eq (13)'s (a, b) -> (tau_x, tau_y) block at thrust T (its largest singular value).
double RotorTiltTorqueGain(const HelicopterParameters& vehicle, double thrust_n) {
  const Mat3 a = ComputeTorqueInputMap(vehicle, thrust_n).a;
  const Eigen::Matrix2d block = a.topLeftCorner<2, 2>();
  return std::sqrt((block.transpose() * block).eigenvalues().real().maxCoeff());
}

double AngleBetween(const Vec3& x, const Vec3& y) {
  return std::atan2(x.cross(y).norm(), x.dot(y));
}

// The upper bounds of the file comment at one instant, stepped on a fixed grid with right-endpoint values (every one
// is nondecreasing in t, so the value at the end of a step bounds the whole step).
class ReachableChain {
 public:
  ReachableChain(const GustBoundChain& chain, const GustOnsetState& onset, double thrust0_n, double step_s)
      : chain_(chain), step_(step_s), thrust0_(thrust0_n) {
    const double limit = chain.rotor_tilt_max_rad;
    command_reach_ = std::hypot(limit + std::abs(onset.rotor_tilt_rad.x()), limit + std::abs(onset.rotor_tilt_rad.y()));
    flap_decay_ = chain.flapping_time_constant_s > 0.0 ? std::exp(-step_s / chain.flapping_time_constant_s) : 0.0;
    rate_ = onset.body_rate_xy_radps;
    rotor_tilt0_ = onset.rotor_tilt_rad.norm();
    // The torque at the onset persists; after the delay the command adds K Df, the tail rotor and the thrust
    // change add kappa, and a thrust change at the onset tilt f0 moves M(T) f0 by at most 2 K |f0|.
    torque0_ = onset.torque_xy_nm;
    torque_other_ = chain.torque_other_nm + 2.0 * chain.torque_per_rotor_tilt_nm_per_rad * onset.rotor_tilt_rad.norm();
  }

  /// Advances to t = (k + 1) step.
  void Step() {
    time_ += step_;
    const double acting = std::max(0.0, time_ - chain_.delay_s);  // time the commands have acted
    const bool active = time_ > chain_.delay_s;
    // Servo: rate limited per channel, sqrt(2) R on the (a, b) vector; at most the box's reach.
    double servo = 0.0;
    if (active) {
      servo = std::isinf(chain_.rotor_tilt_rate_limit_radps)
                  ? command_reach_
                  : std::min(command_reach_, std::sqrt(2.0) * chain_.rotor_tilt_rate_limit_radps * acting);
    }
    // Flapping: tau_e Df' = Dy - Df with Dy at the step's end (its upper value); the rate coupling adds |(q, p)|.
    if (chain_.flapping_time_constant_s > 0.0) {
      flap_ = servo + (flap_ - servo) * flap_decay_;
      // The rate at the step's start: O(step^2) below the end's, as the rate moves continuously.
      if (chain_.flapping_rate_coupling) flap_ += rate_ * step_;
    } else {
      flap_ = servo;
    }
    const double torque =
        torque0_ + (active ? chain_.torque_per_rotor_tilt_nm_per_rad * flap_ + torque_other_ : 0.0);
    const double acceleration = torque / chain_.inertia_min_kgm2;
    rate_ += acceleration * step_;
    tilt_ += rate_ * step_;
    // Thrust reach from T0: the servo's rate limit, within [thrust_min, thrust_max] (T0 itself always reachable).
    const double swing = !active ? 0.0
                         : std::isinf(chain_.thrust_rate_limit_nps) ? std::numeric_limits<double>::infinity()
                                                                    : chain_.thrust_rate_limit_nps * acting;
    thrust_lo_ = std::min(thrust0_, std::max(chain_.thrust_min_n, thrust0_ - swing));
    thrust_hi_ = std::max(thrust0_, std::min(chain_.thrust_max_n, thrust0_ + swing));
  }

  double time() const { return time_; }
  /// Theta: the angle of the thrust direction from n0; with rotor_tilt_tilts_thrust the realised rotor tilt's too.
  double tilt() const { return tilt_ + rotor_tilt(); }
  /// Upper bound on the realised rotor tilt's angle from the body axis when it tilts the thrust (eq 9), else 0.
  double rotor_tilt() const { return chain_.rotor_tilt_tilts_thrust ? rotor_tilt0_ + flap_ : 0.0; }
  double side_force_n() const { return time_ > chain_.delay_s ? chain_.side_force_change_max_n : 0.0; }
  double thrust_lo() const { return thrust_lo_; }
  double thrust_hi() const { return thrust_hi_; }

 private:
  const GustBoundChain& chain_;
  double step_;
  double thrust0_;
  double command_reach_ = 0.0, rotor_tilt0_ = 0.0, flap_decay_ = 0.0, torque0_ = 0.0, torque_other_ = 0.0;
  double time_ = 0.0, flap_ = 0.0, rate_ = 0.0, tilt_ = 0.0;
  double thrust_lo_ = 0.0, thrust_hi_ = 0.0;
};

struct OnsetThrust {
  Vec3 direction;
  double thrust_n;
};

OnsetThrust ThrustAtOnset(const GustBoundChain& chain, const GustOnsetState& onset) {
  // T0 n0 = m (a_r - g e3): the thrust that flies the reference's acceleration.
  const Vec3 force = chain.mass_kg * (onset.reference_acceleration_ned_mps2 - chain.gravity_mps2 * Vec3::UnitZ());
  OnsetThrust t{force.norm() > 0.0 ? Vec3(force.normalized()) : Vec3(-Vec3::UnitZ()), force.norm()};
  if (onset.thrust_direction_ned) t.direction = onset.thrust_direction_ned->normalized();
  if (onset.thrust_n) t.thrust_n = *onset.thrust_n;
  return t;
}

GustPeakBound BoundAlong(const GustBoundChain& chain, const GustOnsetState& onset, const OnsetThrust& thrust0,
                         const Vec3& direction, const GustPeakBoundOptions& options) {
  const Vec3 u = direction.normalized();
  const Vec3 v = -u;
  const Vec3 up = -Vec3::UnitZ();
  // sup v.n over the cone of radius Theta about n0 is cos(max(0, angle(v, n0) - Theta)); over the tilt cone, fixed.
  const double angle_from_onset = AngleBetween(v, thrust0.direction);
  const double angle_from_up = AngleBetween(v, up);
  const double w = u.dot(onset.gust_ned_mps) + u.dot(onset.velocity_error_ned_mps);
  const double e0 = u.dot(onset.position_error_ned_m);
  const double gravity_term = -chain.gravity_mps2 * u.z() + u.dot(onset.reference_acceleration_ned_mps2);

  GustPeakBound best{e0, u, 0.0};
  ReachableChain reach(chain, onset, thrust0.thrust_n, options.time_step_s);
  double velocity = 0.0;  // V_u: upper bound on the counter-velocity
  double error = e0;      // E_u: lower bound on u.e
  const long steps = static_cast<long>(std::ceil(options.horizon_s / options.time_step_s));
  for (long k = 0; k < steps; ++k) {
    reach.Step();
    const double tilt_cone =
        std::cos(std::max(0.0, angle_from_up - chain.thrust_tilt_max_rad - reach.rotor_tilt()));
    const double s = std::min(std::cos(std::max(0.0, angle_from_onset - reach.tilt())), tilt_cone);
    const double sigma =
        (std::max(reach.thrust_lo() * s, reach.thrust_hi() * s) + reach.side_force_n()) / chain.mass_kg +
        gravity_term + onset.reference_jerk_bound_mps3 * reach.time();
    velocity += sigma * options.time_step_s;
    const double rate = w - velocity;  // lower bound on u.e' over the step
    error += rate * options.time_step_s;
    if (error > best.peak_m) {
      best.peak_m = error;
      best.stop_time_s = reach.time();
    }
    // sigma is nondecreasing: once it is >= 0 and the rate < 0, E_u only falls.
    if (rate < 0.0 && sigma >= 0.0) break;
  }
  return best;
}

}  // namespace

GustBoundChain GustBoundChainFor(const HelicopterParameters& vehicle, const PlantOptions& plant, double delay_s,
                                 const std::optional<FeasibilityLimits>& limits) {
  GustBoundChain c;
  c.mass_kg = vehicle.mass_kg;
  c.gravity_mps2 = vehicle.gravity_mps2;
  c.thrust_min_n = std::max(0.0, limits ? limits->thrust_min_n : 0.0);
  c.thrust_max_n = std::max(c.thrust_min_n, std::min(vehicle.thrust_main_max_n,
                                                     limits ? limits->thrust_max_n : vehicle.thrust_main_max_n));
  c.thrust_tilt_max_rad = limits ? limits->tilt_max_rad : kPi;
  c.delay_s = std::max(0.0, delay_s);
  c.rotor_tilt_max_rad = vehicle.tilt_max_rad;
  if (plant.servo_dynamics) {
    c.thrust_rate_limit_nps = plant.dynamics.servo_rate_limit_thrust_main_nps;
    c.rotor_tilt_rate_limit_radps = plant.dynamics.servo_rate_limit_tilt_radps;
  }
  if (plant.rotor_flapping) {
    c.flapping_time_constant_s = plant.dynamics.flapping_time_constant_s;
    c.flapping_rate_coupling = plant.flapping_rate_coupling;
  }
  // K over the vehicle's whole thrust range: the singular value of [[-Q, c'], [c', Q]] is sqrt(Q^2 + c'^2), convex
  // in T, so its largest value is at an end; the grid covers other hub offsets.
  c.torque_per_rotor_tilt_nm_per_rad = 0.0;
  constexpr int kGrid = 64;
  for (int i = 0; i <= kGrid; ++i) {
    const double thrust = vehicle.thrust_main_max_n * i / kGrid;
    c.torque_per_rotor_tilt_nm_per_rad =
        std::max(c.torque_per_rotor_tilt_nm_per_rad, RotorTiltTorqueGain(vehicle, thrust));
  }
  // kappa: the tail rotor's roll/pitch torque column of eq (13) over a T_T swing of 2 T_T,max, and the thrust
  // moment B(T) = (-y_m T, x_m T) over the thrust range.
  const TorqueInputMap map = ComputeTorqueInputMap(vehicle, 0.0);
  const double tail = map.a.block<2, 1>(0, 2).norm() * 2.0 * vehicle.thrust_tail_max_n;
  const double hub_offset = std::hypot(vehicle.main_rotor_hub_m.x(), vehicle.main_rotor_hub_m.y());
  c.torque_other_nm = tail + hub_offset * vehicle.thrust_main_max_n;
  if (plant.force_model == ForceModel::kFull) {
    // Eq (9): the thrust leans with the rotor tilt, and the tail rotor's thrust is a side force.
    c.rotor_tilt_tilts_thrust = true;
    c.side_force_change_max_n = 2.0 * vehicle.thrust_tail_max_n;
  }
  c.inertia_min_kgm2 = std::min(vehicle.inertia_diag_kgm2.x(), vehicle.inertia_diag_kgm2.y());
  return c;
}

GustPeakBound GustPeakBoundAlong(const GustBoundChain& chain, const GustOnsetState& onset, const Vec3& direction,
                                 const GustPeakBoundOptions& options) {
  return BoundAlong(chain, onset, ThrustAtOnset(chain, onset), direction, options);
}

GustPeakBound ComputeGustPeakBound(const GustBoundChain& chain, const GustOnsetState& onset,
                                   const GustPeakBoundOptions& options) {
  const OnsetThrust thrust0 = ThrustAtOnset(chain, onset);
  GustPeakBound best{onset.position_error_ned_m.norm(), Vec3::UnitX(), 0.0};
  if (best.peak_m > 0.0) best.direction = onset.position_error_ned_m.normalized();
  const auto consider = [&](const Vec3& u) {
    if (!(u.norm() > 0.0)) return false;
    const GustPeakBound b = BoundAlong(chain, onset, thrust0, u, options);
    if (b.peak_m <= best.peak_m) return false;
    best = b;
    return true;
  };
  const Vec3 drift = onset.gust_ned_mps + onset.velocity_error_ned_mps;
  consider(drift);
  // Spherical Fibonacci directions (Gonzalez, "Measurement of areas on a sphere using Fibonacci and latitude-longitude
  // lattices", Math. Geosci. 2010).
  const int n = std::max(1, options.directions);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    consider(Vec3(r * std::cos(golden * i), r * std::sin(golden * i), z));
  }
  // Local refinement about the best: a compass search on the sphere with a halving step.
  for (double step = 0.2; step > 1e-3;) {
    const Vec3 u = best.direction;
    const Vec3 t1 = u.unitOrthogonal();
    const Vec3 t2 = u.cross(t1);
    bool moved = false;
    for (const Vec3& t : {t1, Vec3(-t1), t2, Vec3(-t2)}) moved = consider((u + step * t).normalized()) || moved;
    if (!moved) step *= 0.5;
  }
  return best;
}

}  // namespace helitrack
