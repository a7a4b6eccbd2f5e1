#pragma once
// Hover trim: the equilibrium of eqs (1)-(12) at zero velocity and zero body rates.
#include "helitrack/model/helicopter.hpp"

namespace helitrack {

struct HoverTrim {
  RotorInputs inputs;          ///< T_M, T_T, a, b at the equilibrium
  double roll_rad = 0.0;       ///< phi
  double pitch_rad = 0.0;      ///< theta
  double residual_norm = 0.0;  ///< |(Vdot, omega_dot)| at the solution [m/s^2, rad/s^2]
  int iterations = 0;
  bool converged = false;
};

struct TrimOptions {
  double yaw_rad = 0.0;          ///< psi: the trim does not depend on it, it is held fixed
  int max_iterations = 50;
  double tolerance = 1e-12;  ///< Newton stops below this residual norm; converged means below 100x it
};

/// Solves (Vdot, omega_dot) = 0 for (T_M, T_T, a, b, phi, theta) with Newton's method on the exact equations
/// (central-difference Jacobian), starting from T_M = m g and zero tilt.
HoverTrim SolveHoverTrim(const HelicopterParameters& params, ForceModel model, const TrimOptions& options = {});

}  // namespace helitrack
