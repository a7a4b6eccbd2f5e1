#pragma once
// The trajectory kinds a scenario's `trajectory:` section can select with `type:` (src/io/kinds/trajectory_kinds.cpp
// holds each kind's reader beside its factory; docs/extending.md says how to add one).
#include <filesystem>
#include <memory>
#include <string>
#include <variant>

#include "helitrack/control/reference.hpp"
#include "helitrack/control/trajectories/lemniscate.hpp"
#include "helitrack/control/trajectories/orbit.hpp"
#include "helitrack/control/trajectories/pirouette.hpp"
#include "helitrack/control/trajectories/sampled_path.hpp"
#include "helitrack/control/trajectories/waypoints.hpp"
#include "helitrack/control/trajectories/yaw.hpp"
#include "helitrack/io/kind_table.hpp"

namespace helitrack::io {

/// `type: hover`: hold a point with a fixed yaw.
struct HoverSettings {
  Vec3 point_ned_m = Vec3(0.0, 0.0, -1.0);
  double yaw_rad = 0.0;
};

/// `type: line`: constant velocity from a start point, fixed yaw.
struct LineSettings {
  Vec3 point_ned_m = Vec3(0.0, 0.0, -1.0);  ///< the start
  Vec3 velocity_ned_mps = Vec3(1.0, 0.0, 0.0);
  double yaw_rad = 0.0;
};

/// `type: file`: a CSV path (io/path_csv.hpp) read when the scenario is loaded, splined by SampledPathTrajectory.
struct PathFileSettings {
  std::string file;  ///< as resolved: relative to the scenario's folder
  PathSamples samples;
};

/// One alternative per trajectory kind (one row of TrajectoryKinds() each).
using TrajectorySettings = std::variant<HelixSettings, HoverSettings, LineSettings, LemniscateSettings, OrbitSettings,
                                        PirouetteSettings, WaypointSettings, PathFileSettings>;

/// What a trajectory reader gets beside its section: the folder files are relative to (`file`).
struct TrajectoryReadContext {
  std::filesystem::path base_dir;
};

using TrajectoryKindTable = KindTable<TrajectorySettings, TrajectoryReadContext, Trajectory>;

/// Every trajectory kind: helix (Section V), hover, line, lemniscate, orbit, pirouette, waypoints, file
/// (docs/trajectories.md).
const TrajectoryKindTable& TrajectoryKinds();

/// Reads a trajectory section's `yaw:` subsection (any kind; docs/trajectories.md); the unwrap table spans the
/// flight, `duration_s` and a margin.
void ReadYawSettings(ConfigReader r, double duration_s, YawSettings* yaw);

struct TrajectoryConfig : KindSelection<TrajectorySettings, &TrajectoryKinds> {
  YawSettings yaw;  ///< mode trajectory (default) keeps the kind's own yaw
};

}  // namespace helitrack::io
