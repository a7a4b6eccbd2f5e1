#pragma once
// A path file for the `file` trajectory: CSV with a header naming the columns, `time_s,x_m,y_m,z_m[,yaw_rad]` in
// any order (NED, SI; lines starting with '#' are comments). Times strictly increasing, every value finite, at
// least 4 rows (the natural septic spline needs them).
#include <string>

#include "helitrack/control/trajectories/sampled_path.hpp"

namespace helitrack::io {

/// Reads and checks the file. Throws ConfigError naming the file, the line and the column of the first problem.
PathSamples ReadPathCsv(const std::string& file);

}  // namespace helitrack::io
