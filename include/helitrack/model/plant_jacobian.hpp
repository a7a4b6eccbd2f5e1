#pragma once
// The plant linearised: exact Jacobians of its right-hand side (eqs 1-4 with the rotor force and torque of eqs 7-12
// and the optional servo, flapping and drag dynamics), for the linear analysis of the closed loop (docs/margins.md).
#include <Eigen/Core>

#include "helitrack/model/disturbance.hpp"
#include "helitrack/model/parameters.hpp"
#include "helitrack/model/plant_options.hpp"
#include "helitrack/model/plant_state.hpp"
#include "helitrack/model/rotor_inputs.hpp"

namespace helitrack {

inline constexpr int kRotorInputDimension = 4;

/// d(x_dot) = state d(x) + input d(u) about (x, u): the partial derivatives of PlantDerivative. Rows and the state
/// columns in PlantStateAsVector's order, input columns in ServoChannel order (T_M, T_T, a, b).
struct PlantJacobians {
  Eigen::Matrix<double, kPlantStateDimension, kPlantStateDimension> state;
  Eigen::Matrix<double, kPlantStateDimension, kRotorInputDimension> input;
};

/// Exact to rounding: forward-mode automatic differentiation (Eigen's AutoDiff module) of the very expressions
/// PlantDerivative evaluates, not a finite difference. At a point where the plant is not differentiable (a servo on
/// its rate or position limit, a thrust of exactly zero) it is the derivative of the branch the point takes. The
/// actuator states of options that are off have zero rows and columns.
PlantJacobians PlantJacobiansAt(const HelicopterParameters& params, const PlantOptions& options,
                                const PlantState& state, const RotorInputs& commands, const Disturbance& disturbance);

}  // namespace helitrack
