#include "helitrack/model/plant_derivative.hpp"

#include "plant_equations.hpp"

namespace helitrack {

PlantState PlantDerivative(const HelicopterParameters& p, const PlantOptions& options, const PlantState& x,
                           const RotorInputs& commands, const Disturbance& d) {
  return model_detail::PlantDerivative(p, options, x, RotorInputsAsVector(commands), d);
}

}  // namespace helitrack
