#pragma once
// The estimator kinds a scenario's `estimator:` section can select with `type:` (src/io/kinds/estimator_kinds.cpp
// holds each kind's reader beside its factory; docs/extending.md says how to add one).
#include <memory>
#include <variant>

#include "helitrack/estimation/error_state_ekf.hpp"
#include "helitrack/estimation/state_estimator.hpp"
#include "helitrack/io/kind_table.hpp"
#include "helitrack/io/kinds/sensor_kinds.hpp"
#include "helitrack/model/plant_state.hpp"
#include "helitrack/sim/sensing.hpp"

namespace helitrack::io {

/// `type: perfect`: the true state. No settings; the simulator runs no sensor (MeasureState).
struct PerfectEstimatorSettings {};

/// One alternative per estimator kind (one row of EstimatorKinds() each).
using EstimatorSettings = std::variant<PerfectEstimatorSettings, ErrorStateEkfSettings>;

/// What an estimator reader gets beside its section: the sensors it is fed (read and checked before it; a filter's
/// sensor figures default to their datasheet numbers), the vehicle's gravity and the flight's initial state.
struct EstimatorReadContext {
  SensorsConfig sensors;
  double gravity_mps2 = 9.81;
  PlantState initial_state;
};

/// Factories get the settings alone (the reader has put everything the estimator needs in them).
using EstimatorKindTable = KindTable<EstimatorSettings, EstimatorReadContext, StateEstimator>;

/// Every estimator kind: perfect (the true state), ekf (the error-state EKF, docs/sensing.md).
const EstimatorKindTable& EstimatorKinds();

struct EstimatorConfig : KindSelection<EstimatorSettings, &EstimatorKinds> {};

/// Reads `estimator:`. The type defaults to the sensor profile's default estimator; a kind other than perfect
/// needs a profile with noise figures (one whose default estimator is not perfect).
EstimatorConfig ReadEstimator(ConfigReader r, const EstimatorReadContext& context);

/// What SimulationSettings::sensing holds for `config`: nothing for perfect (the simulator then feeds the controller
/// the true state and runs no sensor, as before estimators existed), else a factory of the kind held.
EstimatorFactory MakeEstimatorFactory(const EstimatorConfig& config);

}  // namespace helitrack::io
