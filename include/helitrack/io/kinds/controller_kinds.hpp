#pragma once
// The controller kinds a scenario's `controller:` section can select with `type:` (src/io/kinds/controller_kinds.cpp
// holds each kind's reader beside its factory; docs/extending.md says how to add one).
#include <memory>
#include <string>
#include <variant>

#include "helitrack/control/cascaded_pid.hpp"
#include "helitrack/control/controller.hpp"
#include "helitrack/control/mpc_backstepping_controller.hpp"
#include "helitrack/control/trajectories/feasibility.hpp"
#include "helitrack/io/kind_table.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack::io {

/// One alternative per controller kind (one row of ControllerKinds() each).
using ControllerSettings = std::variant<MpcBacksteppingSettings, CascadedPidSettings>;

/// Readers get the vehicle (its limits are the defaults of the controller's); factories the vehicle the controller
/// is designed for (the nominal one in a robustness study, where the plant's is perturbed).
using ControllerKindTable = KindTable<ControllerSettings, HelicopterParameters, TrackingController, HelicopterParameters>;

/// Every controller kind: mpc_backstepping (the paper's), cascaded_pid (the baseline).
const ControllerKindTable& ControllerKinds();

struct ControllerConfig : KindSelection<ControllerSettings, &ControllerKinds> {
  /// The period at which the simulator samples the controller [s].
  double SamplePeriod() const;
  /// The key of that period in the controller section ("inner.sample_time_s").
  std::string SamplePeriodKey() const;
  /// The thrust, tilt and yaw limits the kind commands within, against which a reference is checked before flight
  /// (trajectories/feasibility.hpp).
  FeasibilityLimits ReferenceLimits() const;
  /// Where one of those limits (FeasibilityReport::violated_limit) comes from, as a message names it
  /// ("controller.outer.tilt_max_rad", "controller.rate_max_radps[2]").
  std::string ReferenceLimitKey(const std::string& limit) const;
};

}  // namespace helitrack::io
