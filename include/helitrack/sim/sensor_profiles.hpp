#pragma once
// The datasheet numbers of the sensor sets a scenario names with `sensors.profile` (docs/sensing.md gives each
// number's source). The perfect profile is SensorSettings{}: noise-free, and the simulator does not run it. The
// scenario reader knows each set through one row of io::SensorProfiles() (docs/extending.md, "Adding a sensor").
#include "helitrack/sim/sensors.hpp"

namespace helitrack {

/// `rtk`: u-blox ZED-F9P RTK GNSS, TDK ICM-42688-P IMU, PNI RM3100 magnetometer, TE MS5611 barometer.
SensorSettings RtkSensorProfile();

/// `standard`: the same IMU, magnetometer and barometer with a u-blox NEO-M9N (metre-class) GNSS.
SensorSettings StandardSensorProfile();

}  // namespace helitrack
