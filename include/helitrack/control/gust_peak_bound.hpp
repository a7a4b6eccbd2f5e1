#pragma once
// A physical lower bound on the peak position error after a step in the kinematic wind (the paper's gust,
// docs/conventions.md, erratum 7): no controller within the vehicle's and its own limits can keep the peak below it
// (docs/gust-bound.md).
//
// The problem. From the onset t0 the ground velocity is Pdot = V + W. With e = P - P_r and dv = V - V_r,
//   e' = W + dv,   dv' = da = T n / m + g e3 - a_r(t),
// T the main-rotor thrust and n the unit thrust direction (up at hover; eq 10, T along body -z). For any unit
// vector u, u.e is a scalar with u.e' = u.W + u.dv and u.dv' >= -sigma_u(t), where sigma_u(t) is an upper bound on
// the counter-acceleration -u.da any admissible input history can produce at time t. Then for every history
//   u.dv(t) >= u.dv0 - V_u(t),   V_u(t) = int_0^t sigma_u,
//   u.e(t)  >= u.e0 + int_0^t (u.W + u.dv0 - V_u(s)) ds =: E_u(t),
// so its peak after the onset is at least max_t E_u(t), and the peak of |e| (|e| >= u.e) is at least
// max_u max_t E_u(t). This is the minimum-time argument of Bryson and Ho, "Applied Optimal Control" (1975), ch. 7
// (and of Pontryagin's bang-bang theorem), in its comparison form: the velocity of the greedy profile that takes the
// most counter-acceleration at every instant lies below that of every admissible profile at every instant, so its
// displacement at the time its velocity reaches zero (where E_u stops growing) lies below every admissible profile's
// displacement then. The bound is the relaxation of that argument in which sigma_u(t) is the pointwise supremum of
// the reachable acceleration (not necessarily reached by one history), which keeps it a lower bound and makes it
// computable; it is exact when the greedy history is admissible (no lag, instantaneous tilt: W^2 / (2 a_max); a pure
// delay tau adds W tau).
//
// sigma_u(t), the chain. Every quantity is an upper bound on a magnitude, nondecreasing in t, from the onset state:
// commands take effect after the delay d; the servo moves the rotor tilt command (a, b) by at most
// min(C, sqrt(2) R_tilt (t - d)) (its rate limit; C = the largest distance of a command in the |a|, |b| <= limit box
// from the tilt at onset); the flapping lag tau_e a' = a_c - a (Gavrilets) moves the realised tilt by Df with
// tau_e Df' = Dy - Df (plus the body rate with flapping_rate_coupling); the roll/pitch torque is within
// |tau0| + K Df + kappa (K the largest gain of eq 13 from (a, b) to (tau_x, tau_y) over the thrust range, kappa the
// largest torque change of the tail rotor and of a thrust change at the onset tilt); the horizontal body rate within
// Omega = omega0 + int alpha with alpha = torque / min(I_xx, I_yy) (the vehicle may yaw to use its faster axis; the
// gyroscopic products omega x I omega are neglected, second order in the rates); the thrust direction within the
// angle Theta = int Omega of its onset direction n0 and, when the controller limits it, within tilt_max of the
// vertical; the thrust within the controller's and the vehicle's range, moved at most R_T (t - d) from T0 by the
// servo. Then, with v = -u, sup v.n over those cones is at most min over the two cones of cos(max(0, angle(v, axis)
// - radius)), and sigma_u(t) = max(T_lo s, T_hi s) / m - g u_z + u.a_r0 + J t, with J a bound on the reference's
// jerk. With eq (9) (plant.fidelity full) the realised rotor tilt also leans the thrust from the body axis (both cones
// widen by it) and the tail rotor's thrust is a side force (its change added to sigma_u).
//
// Numerics: sigma_u is nondecreasing, so right-endpoint sums over a fine grid keep V_u above and E_u below their
// exact values: the computed figure stays a lower bound at every step size. Directions: a spherical Fibonacci set
// refined by a local search around the best; every direction tried gives a valid bound, so the search only tightens.
// Not part of a control step: it allocates (its time grid) and is called once per flight.
#include <limits>
#include <optional>

#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/math/types.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/plant_options.hpp"

namespace helitrack {

/// The limits of the chain from the command to the counter-acceleration, as numbers (see the file comment).
/// GustBoundChainFor fills them from a vehicle, its plant options and a controller's limits; the tests set them.
struct GustBoundChain {
  double mass_kg = 8.2;
  double gravity_mps2 = 9.81;
  double thrust_min_n = 0.0;    ///< T_M range the controller commands within (and the vehicle has) [N]
  double thrust_max_n = 201.105;
  double thrust_rate_limit_nps = std::numeric_limits<double>::infinity();  ///< |dT_M/dt| (servo_dynamics) [N/s]
  /// Limit on the thrust direction's angle from the vertical (the controller's tilt_max_rad); pi: none [rad].
  double thrust_tilt_max_rad = kPi;
  double delay_s = 0.0;                  ///< transport delay before any command acts [s]
  double rotor_tilt_max_rad = 0.17;      ///< |a|, |b| [rad]
  /// |da/dt|, |db/dt| of the servo (servo_dynamics) [rad/s]
  double rotor_tilt_rate_limit_radps = std::numeric_limits<double>::infinity();
  double flapping_time_constant_s = 0.0;  ///< tau_e of the realised tilt's lag; 0: none [s]
  bool flapping_rate_coupling = false;    ///< the flap also moves with -q, -p (Gavrilets)
  double torque_per_rotor_tilt_nm_per_rad = 99.3;  ///< K: largest gain of eq (13) (a, b) -> (tau_x, tau_y)
  double torque_other_nm = 0.0;  ///< kappa: largest roll/pitch torque change from T_T and T_M at fixed tilt [N m]
  double inertia_min_kgm2 = 0.18;  ///< min(I_xx, I_yy) [kg m^2]
  /// Eq (9) (plant.fidelity full): the realised rotor tilt leans the thrust from the body axis, and the tail rotor's
  /// thrust is a side force that may change by side_force_change_max_n; eq (10) has neither.
  bool rotor_tilt_tilts_thrust = false;
  double side_force_change_max_n = 0.0;
};

/// The chain of `vehicle` flown with `plant` options, a transport `delay_s` (the actuator path's delay plus the
/// smallest extra channel delay) and the controller's thrust and tilt `limits` (none: the vehicle's thrust range and
/// no tilt limit, the bound of any controller at all).
GustBoundChain GustBoundChainFor(const HelicopterParameters& vehicle, const PlantOptions& plant, double delay_s,
                                 const std::optional<FeasibilityLimits>& limits);

/// The state at the onset, relative to the reference. Defaults: on the reference, in the trim of its acceleration.
struct GustOnsetState {
  Vec3 gust_ned_mps = Vec3::Zero();            ///< W, the step of the kinematic wind [m/s]
  Vec3 position_error_ned_m = Vec3::Zero();    ///< e0 = P - P_r [m]
  Vec3 velocity_error_ned_mps = Vec3::Zero();  ///< dv0 = V - V_r, the air-relative velocity's error [m/s]
  Vec3 reference_acceleration_ned_mps2 = Vec3::Zero();  ///< a_r(t0)
  double reference_jerk_bound_mps3 = 0.0;  ///< J >= |a_r(t) - a_r(t0)| / (t - t0) over the stop [m/s^3]
  /// The thrust direction n0 (unit) and T0 at the onset; none: those of the reference, T0 n0 = m (a_r - g e3).
  std::optional<Vec3> thrust_direction_ned;
  std::optional<double> thrust_n;
  double body_rate_xy_radps = 0.0;  ///< |(p, q)| at the onset [rad/s]
  double torque_xy_nm = 0.0;        ///< |(tau_x, tau_y)| at the onset (0 at a trim) [N m]
  Vec2 rotor_tilt_rad = Vec2::Zero();  ///< realised (a, b) at the onset [rad]
};

struct GustPeakBoundOptions {
  double time_step_s = 1e-4;  ///< of the right-endpoint sums; any step gives a lower bound, a smaller a tighter one
  double horizon_s = 30.0;    ///< E_u is maximised over [0, horizon] (a bound at any horizon)
  int directions = 256;       ///< spherical Fibonacci directions before the local refinement
};

struct GustPeakBound {
  double peak_m = 0.0;               ///< lower bound on max over t >= t0 of |e(t)| [m]
  Vec3 direction = Vec3::UnitX();    ///< the u that gave it
  double stop_time_s = 0.0;          ///< t - t0 where E_u peaked (u.e stops growing on the greedy profile) [s]
};

/// The lower bound along one unit direction u: max_t E_u(t) (at least u.e0); `stop_time_s` where it peaked.
GustPeakBound GustPeakBoundAlong(const GustBoundChain& chain, const GustOnsetState& onset, const Vec3& direction,
                                 const GustPeakBoundOptions& options = {});

/// The lower bound on the peak of |e| after the onset: the largest of GustPeakBoundAlong over the directions, and
/// at least |e0|. Zero gust and zero error give zero.
GustPeakBound ComputeGustPeakBound(const GustBoundChain& chain, const GustOnsetState& onset,
                                   const GustPeakBoundOptions& options = {});

}  // namespace helitrack
