#include "helitrack/model/plant_state.hpp"

namespace helitrack {

// A field added to PlantState but not to ForEachField would be silently skipped by the arithmetic: this catches it.
static_assert(sizeof(PlantState) == kPlantStateDimension * sizeof(double),
              "every PlantState field must be listed in ForEachField and counted in kPlantStateDimension");

PlantStateVector PlantStateAsVector(const PlantState& state) {
  PlantStateVector vector;
  Eigen::Index next = 0;
  ForEachField(
      [&](const auto& field) {
        vector.segment(next, field.size()) = field;
        next += field.size();
      },
      state);
  return vector;
}

PlantState PlantStateFromVector(const PlantStateVector& vector) {
  PlantState state;
  Eigen::Index next = 0;
  ForEachField(
      [&](auto& field) {
        field = vector.segment(next, field.size());
        next += field.size();
      },
      state);
  return state;
}

PlantState operator+(const PlantState& x, const PlantState& y) {
  PlantState sum;
  ForEachField([](auto& out, const auto& a, const auto& b) { out = a + b; }, sum, x, y);
  return sum;
}

PlantState operator*(double k, const PlantState& x) {
  PlantState scaled;
  ForEachField([k](auto& out, const auto& a) { out = k * a; }, scaled, x);
  return scaled;
}

}  // namespace helitrack
