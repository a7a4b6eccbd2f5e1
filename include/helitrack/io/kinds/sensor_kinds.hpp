#pragma once
// The sensor profiles a scenario's `sensors:` section can name with `profile:` (src/io/kinds/sensor_kinds.cpp holds
// the table and the section's reader; docs/extending.md says how to add a profile or a sensor). A profile is a named
// set of datasheet numbers for the one sensor suite the simulator flies (sim/sensors.hpp): every profile has the
// same settings, so its row is a name and its numbers rather than a kind with a reader and a factory of its own.
#include <string>
#include <utility>
#include <vector>

#include "helitrack/io/kind_table.hpp"
#include "helitrack/sim/sensors.hpp"

namespace helitrack::io {

/// One row of SensorProfiles().
struct SensorProfile {
  std::string name;             ///< the value of `sensors.profile`
  SensorSettings (*numbers)();  ///< the profile's datasheet numbers (sim/sensor_profiles.hpp)
  /// The estimator flown when the scenario names none (the default of `estimator.type`). `perfect` marks a profile
  /// without noise figures: the simulator does not run its sensors, and no other estimator may fly on them.
  std::string default_estimator;
};

/// Every profile: perfect (noise-free, the default), rtk, standard (docs/sensing.md).
const NameTable<SensorProfile>& SensorProfiles();

/// A `sensors:` section as read: the profile it named and the numbers flown (the profile's, with the keys beside it).
struct SensorsConfig {
  std::string profile = "perfect";
  SensorSettings settings;   ///< the world: what flies (the profile's numbers with the keys beside it)
  SensorSettings datasheet;  ///< the profile's numbers alone: what a filter assumes unless told otherwise
  /// The profile's row (SensorProfiles()).
  const SensorProfile& Profile() const;
};

/// The names of the GNSS fix types as the files write them (`sensors.gnss.fix_type`, `estimator.gnss_alignment_min_fix`):
/// 3d, rtk_float, rtk_fixed.
const std::vector<std::pair<std::string, GnssFixType>>& GnssFixTypeNames();

/// Reads `sensors: {profile, seed, imu: {...}, gnss: {...}, heading: {...}, baro: {...}}`: the profile's numbers,
/// then any key given beside it, checked (ValidateSensorSettings) against the plant step when that is positive (a
/// step that is not is reported by the plant's own check).
SensorsConfig ReadSensors(ConfigReader r, double plant_step_s);

}  // namespace helitrack::io
