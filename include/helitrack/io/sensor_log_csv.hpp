#pragma once
// The sensor log as files (docs/identification.md, "The log"): a folder of CSV files, one per sensor, each with a
// header naming its columns and time_s first, SI units, body axes x forward, y right, z down, NED for GNSS:
//   imu.csv           time_s, gyro_x_radps, gyro_y_radps, gyro_z_radps, accel_x_mps2, accel_y_mps2, accel_z_mps2
//   gnss.csv          time_s (of validity), north_m, east_m, down_m, velocity_north_mps, velocity_east_mps,
//                     velocity_down_mps, and optionally what the receiver reports with the fix: fix_type (0: 3-D,
//                     1: RTK float, 2: RTK fixed), horizontal_accuracy_m, vertical_accuracy_m, speed_accuracy_mps
//                     (UBX-NAV-PVT's hAcc, vAcc, sAcc; 0: not reported)
//   magnetometer.csv  time_s, field_x_t, field_y_t, field_z_t            (if the vehicle has one)
//   yaw.csv           time_s, yaw_rad                                      (dual-antenna heading, if any)
//   baro.csv          time_s, altitude_m                                   (if any)
//   actuators.csv     time_s, thrust_main_n, thrust_tail_n, tilt_lon_rad, tilt_lat_rad, roll_rad, pitch_rad,
//                     yaw_rad (the estimator's attitude), then one column per excitation signal, named
//                     excitation.POINT (POINT an injection point: excitation.actuator.tilt_lat_rad)
// A user's vehicle is logged in the same layout; identification reads nothing else.
#include <cstdint>
#include <filesystem>
#include <string>

#include "helitrack/sim/sensor_log.hpp"

namespace helitrack::io {

/// The largest file of a log read [bytes]: 256 MiB, about an hour of a 200 Hz IMU.
inline constexpr std::uintmax_t kMaxSensorLogFileBytes = std::uintmax_t{256} << 20;

/// Writes the log's files into `folder` (which must exist), each whole or not at all. Sensors without samples
/// (no magnetometer on a dual-antenna vehicle) get no file.
void WriteSensorLog(const std::filesystem::path& folder, const SensorLog& log);

/// Reads a log folder: imu.csv and actuators.csv are required, the others optional. Throws ConfigError naming the
/// file, the line and the column of the first problem (a missing file or column, a value that is not a finite
/// number, a time that does not increase).
SensorLog ReadSensorLog(const std::filesystem::path& folder);

}  // namespace helitrack::io
