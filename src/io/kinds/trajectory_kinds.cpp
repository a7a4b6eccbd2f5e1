// The trajectory kinds: each kind's settings reader beside its factory, and the table that names them.
#include "helitrack/io/kinds/trajectory_kinds.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/path_csv.hpp"

namespace helitrack::io {
namespace {

// How far the spline may pass from a row, relative to the row's distance from the origin (at least 1 m): far above
// the solve's rounding on well-spaced rows (below 1e-12, docs/trajectories.md), far below any path's scale.
constexpr double kPathSplineToleranceM = 1e-6;

// ---- helix: the ascending helix of Section V ------------------------------------------------------------------

void ReadHelix(ConfigReader& r, const TrajectoryReadContext&, HelixSettings* s) {
  r.Read("radius_m", &s->radius_m);
  r.Read("angular_rate_radps", &s->angular_rate_radps);
  r.Read("climb_rate_mps", &s->climb_rate_mps);
  r.Read("center_ned_m", &s->center_ned_m);
  r.Read("phase_rad", &s->phase_rad);
  r.Read("yaw_rad", &s->yaw_rad);
}

std::unique_ptr<Trajectory> MakeHelix(const HelixSettings& s) { return std::make_unique<HelixTrajectory>(s); }

// ---- hover: hold a point -----------------------------------------------------------------------------------------

void ReadHover(ConfigReader& r, const TrajectoryReadContext&, HoverSettings* s) {
  r.Read("point_ned_m", &s->point_ned_m);
  r.Read("yaw_rad", &s->yaw_rad);
}

std::unique_ptr<Trajectory> MakeHover(const HoverSettings& s) {
  return std::make_unique<HoverTrajectory>(s.point_ned_m, s.yaw_rad);
}

// ---- line: constant velocity -------------------------------------------------------------------------------------

void ReadLine(ConfigReader& r, const TrajectoryReadContext&, LineSettings* s) {
  r.Read("point_ned_m", &s->point_ned_m);
  r.Read("velocity_ned_mps", &s->velocity_ned_mps);
  r.Read("yaw_rad", &s->yaw_rad);
}

std::unique_ptr<Trajectory> MakeLine(const LineSettings& s) {
  return std::make_unique<LineTrajectory>(s.point_ned_m, s.velocity_ned_mps, s.yaw_rad);
}

void ThrowIf(const ConfigReader& r, const std::optional<std::string>& error) {
  if (error) throw ConfigError(r.Path(*error));
}

// ---- lemniscate: figure eight of Gerono ------------------------------------------------------------------------

void ReadLemniscate(ConfigReader& r, const TrajectoryReadContext&, LemniscateSettings* s) {
  r.Read("size_m", &s->size_m);
  r.Read("period_s", &s->period_s);
  r.Read("center_ned_m", &s->center_ned_m);
  r.Read("heading_rad", &s->heading_rad);
  r.Read("phase_rad", &s->phase_rad);
  r.Read("yaw_rad", &s->yaw_rad);
  ThrowIf(r, ValidateLemniscateSettings(*s));
}

std::unique_ptr<Trajectory> MakeLemniscate(const LemniscateSettings& s) {
  return std::make_unique<LemniscateTrajectory>(s);
}

// ---- orbit: a circle with the nose on the centre ---------------------------------------------------------------

void ReadOrbit(ConfigReader& r, const TrajectoryReadContext&, OrbitSettings* s) {
  r.Read("center_ned_m", &s->center_ned_m);
  r.Read("radius_m", &s->radius_m);
  r.Read("angular_rate_radps", &s->angular_rate_radps);
  r.Read("phase_rad", &s->phase_rad);
  ThrowIf(r, ValidateOrbitSettings(*s));
}

std::unique_ptr<Trajectory> MakeOrbit(const OrbitSettings& s) { return std::make_unique<OrbitTrajectory>(s); }

// ---- pirouette: translation at a constant yaw rate -------------------------------------------------------------

void ReadPirouette(ConfigReader& r, const TrajectoryReadContext&, PirouetteSettings* s) {
  r.Read("start_ned_m", &s->start_ned_m);
  r.Read("velocity_ned_mps", &s->velocity_ned_mps);
  r.Read("initial_yaw_rad", &s->initial_yaw_rad);
  r.Read("yaw_rate_radps", &s->yaw_rate_radps);
  ThrowIf(r, ValidatePirouetteSettings(*s));
}

std::unique_ptr<Trajectory> MakePirouette(const PirouetteSettings& s) {
  return std::make_unique<PirouetteTrajectory>(s);
}

// ---- waypoints: minimum-snap route -----------------------------------------------------------------------------

// The route's knot times as WaypointTrajectory sums them, each finite and later than the one before (a start of
// 1e308 s plus a segment of 3 s is 1e308 s again), named by the keys that set them; then the route is built once,
// so a solve that fails is bad input naming the section, not a failure at flight time.
void CheckRouteTimes(const ConfigReader& r, const WaypointSettings& s) {
  const bool given = !s.segment_times_s.empty();
  const std::vector<double> durations =
      given ? s.segment_times_s : AllocateSegmentTimes(s.waypoints_ned_m, s.cruise_speed_mps, s.acceleration_mps2);
  double time = s.start_time_s;
  for (std::size_t i = 0; i < durations.size(); ++i) {
    const double next = time + durations[i];
    if (!std::isfinite(next) || !(next > time)) {
      const std::string keys = given ? r.Path("segment_times_s") + "[" + std::to_string(i) + "]"
                                     : r.Path("cruise_speed_mps") + " and " + r.Path("acceleration_mps2");
      throw ConfigError("the time of waypoint " + std::to_string(i + 1) + ", " + FormatNumber(next) + " s (from " +
                        r.Path("start_time_s") + " and " + keys + "), must be finite and after waypoint " +
                        std::to_string(i) + "'s, " + FormatNumber(time) + " s");
    }
    time = next;
  }
  try {
    const WaypointTrajectory route(s);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.Path("waypoints_ned_m") + " and " +
                      (given ? r.Path("segment_times_s") : r.Path("cruise_speed_mps")) +
                      ": the route cannot be built: " + e.what());
  }
}

void ReadWaypoints(ConfigReader& r, const TrajectoryReadContext&, WaypointSettings* s) {
  // A scenario's route holds its first waypoint for 1 s by default: the start is a snap discontinuity (rest, then the
  // septic's snap), kept apart from t = 0 where the flight and its initial transient begin.
  s->start_time_s = 1.0;
  r.Read("waypoints_ned_m", &s->waypoints_ned_m);
  r.Read("segment_times_s", &s->segment_times_s);
  r.Read("cruise_speed_mps", &s->cruise_speed_mps);
  r.Read("acceleration_mps2", &s->acceleration_mps2);
  r.Read("start_time_s", &s->start_time_s);
  r.Read("yaw_rad", &s->yaw_rad);
  ThrowIf(r, ValidateWaypointSettings(*s));
  CheckRouteTimes(r, *s);
}

std::unique_ptr<Trajectory> MakeWaypoints(const WaypointSettings& s) {
  return std::make_unique<WaypointTrajectory>(s);
}

// ---- file: a CSV path ------------------------------------------------------------------------------------------

// The spline through the rows, built once at load: rows it cannot be built through, or does not pass through (a
// solve that lost its precision), are bad input naming the file and the row, not a failure at flight time.
void CheckSplinesThroughTheRows(const std::string& key, const PathFileSettings& s) {
  const std::string where = key + ": path file '" + s.file + "'";
  try {
    const SampledPathTrajectory splined(s.samples);
    for (std::size_t i = 0; i < s.samples.times_s.size(); ++i) {
      const Vec3& row = s.samples.positions_ned_m[i];
      const double miss = (splined.Sample(s.samples.times_s[i]).position_ned_m - row).norm();
      if (!(miss <= kPathSplineToleranceM * std::max(1.0, row.norm())))
        throw ConfigError(where + ": the spline through the rows misses data row " + std::to_string(i + 1) + " by " +
                          FormatNumber(miss) + " m (rows too unevenly spaced in time)");
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(where + ": the rows cannot be splined: " + e.what());
  }
}

void ReadPathFile(ConfigReader& r, const TrajectoryReadContext& context, PathFileSettings* s) {
  std::string file;
  r.Read("path", &file);
  if (file.empty()) throw ConfigError(r.Path("path") + ": the CSV file of the path is required");
  s->file = (context.base_dir / file).lexically_normal().string();
  double yaw = 0.0;
  r.Read("yaw_rad", &yaw);
  try {
    s->samples = ReadPathCsv(s->file);
  } catch (const ConfigError& e) {
    throw ConfigError(r.Path("path") + ": " + e.what());
  }
  s->samples.default_yaw_rad = yaw;
  CheckSplinesThroughTheRows(r.Path("path"), *s);
}

std::unique_ptr<Trajectory> MakePathFile(const PathFileSettings& s) {
  return std::make_unique<SampledPathTrajectory>(s.samples);
}

}  // namespace

void ReadYawSettings(ConfigReader r, double duration_s, YawSettings* y) {
  r.ReadEnum("mode", &y->mode,
             {{"trajectory", YawMode::kTrajectory},
              {"fixed", YawMode::kFixed},
              {"along_velocity", YawMode::kAlongVelocity},
              {"towards_point", YawMode::kTowardsPoint},
              {"schedule", YawMode::kSchedule}});
  if (y->mode == YawMode::kFixed || y->mode == YawMode::kAlongVelocity || y->mode == YawMode::kTowardsPoint)
    r.Read("yaw_rad", &y->yaw_rad);
  if (y->mode == YawMode::kAlongVelocity || y->mode == YawMode::kTowardsPoint)
    r.Read("max_rate_radps", &y->max_rate_radps);
  if (y->mode == YawMode::kAlongVelocity) r.Read("min_speed_mps", &y->min_speed_mps);
  if (y->mode == YawMode::kTowardsPoint) {
    r.Read("point_ned_m", &y->point_ned_m);
    r.Read("min_distance_m", &y->min_distance_m);
  }
  if (y->mode == YawMode::kSchedule) {
    r.Read("times_s", &y->schedule_times_s);
    r.Read("yaws_rad", &y->schedule_yaws_rad);
  }
  y->unwrap_horizon_s = std::max(duration_s, 0.0) + 1.0;  // the flight and a margin
  if (const auto error = ValidateYawSettings(*y)) throw ConfigError(r.Path("") + *error);
  r.Finish();
}

const TrajectoryKindTable& TrajectoryKinds() {
  static const TrajectoryKindTable table("trajectory", "helix",
                                         {
                                             TrajectoryKindTable::MakeRow("helix", &ReadHelix, &MakeHelix),
                                             TrajectoryKindTable::MakeRow("hover", &ReadHover, &MakeHover),
                                             TrajectoryKindTable::MakeRow("line", &ReadLine, &MakeLine),
                                             TrajectoryKindTable::MakeRow("lemniscate", &ReadLemniscate,
                                                                          &MakeLemniscate),
                                             TrajectoryKindTable::MakeRow("orbit", &ReadOrbit, &MakeOrbit),
                                             TrajectoryKindTable::MakeRow("pirouette", &ReadPirouette,
                                                                          &MakePirouette),
                                             TrajectoryKindTable::MakeRow("waypoints", &ReadWaypoints,
                                                                          &MakeWaypoints),
                                             TrajectoryKindTable::MakeRow("file", &ReadPathFile, &MakePathFile),
                                         });
  return table;
}

}  // namespace helitrack::io
