#include "helitrack/model/fuselage_drag.hpp"

#include "plant_equations.hpp"

namespace helitrack {

Vec3 FuselageDragBody(const PlantDynamicsParameters& f, const PlantState& x, const Disturbance& d) {
  return model_detail::FuselageDragBody(f, x, d);
}

}  // namespace helitrack
