#pragma once
// A path file for the `file` trajectory: CSV with a header naming the columns, `time_s,x_m,y_m,z_m[,yaw_rad]` in
// any order (NED, SI; lines starting with '#' are comments). Times strictly increasing, at least kMinPathRowIntervalS
// apart and within +-kMaxPathTimeS, every value finite, at least 4 rows (the natural septic spline needs them).
#include <cstdint>
#include <string>
#include <vector>

#include "helitrack/control/trajectories/sampled_path.hpp"

namespace helitrack::io {

/// The largest path file read [bytes]: 32 MiB, about half a million rows at a millisecond (a flight of 8 minutes
/// logged at 1 kHz); a larger log is decimated before use. Bounds the memory and the spline's construction.
inline constexpr std::uintmax_t kMaxPathFileBytes = std::uintmax_t{32} << 20;

/// The shortest time between two rows [s]: 0.1 ms, a log at 10 kHz. Closer rows (a clock's duplicate stamps, a
/// jump written as rows microseconds apart) ask for accelerations no vehicle has, and the spline through them loses
/// the precision of its solve (its segment costs scale as T^-7).
inline constexpr double kMinPathRowIntervalS = 1e-4;

/// The largest |time| of a row [s]: about 11.6 days. A log stamped with its clock's epoch (1.7e9 s) is shifted to
/// start near 0 first; farther times leave the spline's knots without the resolution of kMinPathRowIntervalS.
inline constexpr double kMaxPathTimeS = 1e6;

/// One line of a CSV file as its fields, each trimmed of blanks (a trailing comma is one more, empty, field). The
/// strict CSV readers (this one, the sensor log's) split with it.
std::vector<std::string> SplitCsvFields(const std::string& line);

/// Reads and checks the file (a regular file of at most kMaxPathFileBytes). Throws ConfigError naming the file, the line and the column of the first problem.
PathSamples ReadPathCsv(const std::string& file);

}  // namespace helitrack::io
