#pragma once
// The trajectory kinds of a scenario file: one reader per `type:` and the factory (private to src/io/).
#include <filesystem>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/scenario_io.hpp"

namespace helitrack::io {

/// Reads the `trajectory:` section. Files it names (type file) are relative to `base_dir`; the yaw-unwrap table is
/// sized to `duration_s`.
void ReadTrajectory(ConfigReader r, const std::filesystem::path& base_dir, double duration_s, TrajectoryConfig* t);

}  // namespace helitrack::io
