#include "helitrack/model/plant_jacobian.hpp"

#include <unsupported/Eigen/AutoDiff>

#include "plant_equations.hpp"

namespace helitrack {

namespace {

// One derivative direction per state and per input: the whole Jacobian in one evaluation, on the stack.
constexpr int kDirections = kPlantStateDimension + kRotorInputDimension;
using Directions = Eigen::Matrix<double, kDirections, 1>;
using Jet = Eigen::AutoDiffScalar<Directions>;

}  // namespace

PlantJacobians PlantJacobiansAt(const HelicopterParameters& params, const PlantOptions& options,
                                const PlantState& state, const RotorInputs& commands, const Disturbance& disturbance) {
  PlantStateOf<Jet> x;
  int direction = 0;
  ForEachField(
      [&direction](auto& seeded, const auto& value) {
        for (int i = 0; i < value.size(); ++i) seeded[i] = Jet(value[i], kDirections, direction++);
      },
      x, state);
  const Vec4 command_values = RotorInputsAsVector(commands);
  model_detail::InputsOf<Jet> u;
  for (int i = 0; i < kRotorInputDimension; ++i) u[i] = Jet(command_values[i], kDirections, direction++);

  const PlantStateOf<Jet> x_dot = model_detail::PlantDerivative(params, options, x, u, disturbance);
  PlantJacobians jacobians;
  int row = 0;
  ForEachField(
      [&row, &jacobians](const auto& derivative) {
        for (int i = 0; i < derivative.size(); ++i, ++row) {
          const Directions& d = derivative[i].derivatives();
          jacobians.state.row(row) = d.head<kPlantStateDimension>().transpose();
          jacobians.input.row(row) = d.tail<kRotorInputDimension>().transpose();
        }
      },
      x_dot);
  return jacobians;
}

}  // namespace helitrack
