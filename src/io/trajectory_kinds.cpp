#include "trajectory_kinds.hpp"

#include <stdexcept>

#include "helitrack/io/path_csv.hpp"

namespace helitrack::io {
namespace {

void ThrowIf(const ConfigReader& r, const std::optional<std::string>& error) {
  if (error) throw ConfigError(r.Path(*error));
}

void ReadHelix(ConfigReader& r, TrajectoryConfig* t) {
  r.Read("radius_m", &t->helix.radius_m);
  r.Read("angular_rate_radps", &t->helix.angular_rate_radps);
  r.Read("climb_rate_mps", &t->helix.climb_rate_mps);
  r.Read("center_ned_m", &t->helix.center_ned_m);
  r.Read("phase_rad", &t->helix.phase_rad);
  r.Read("yaw_rad", &t->helix.yaw_rad);
}

void ReadPointAndLine(ConfigReader& r, TrajectoryConfig* t) {
  r.Read("point_ned_m", &t->point_ned_m);
  if (t->type == "line") r.Read("velocity_ned_mps", &t->velocity_ned_mps);
  r.Read("yaw_rad", &t->yaw_rad);
}

void ReadLemniscate(ConfigReader& r, TrajectoryConfig* t) {
  LemniscateSettings& s = t->lemniscate;
  r.Read("size_m", &s.size_m);
  r.Read("period_s", &s.period_s);
  r.Read("center_ned_m", &s.center_ned_m);
  r.Read("heading_rad", &s.heading_rad);
  r.Read("phase_rad", &s.phase_rad);
  r.Read("yaw_rad", &s.yaw_rad);
  ThrowIf(r, ValidateLemniscateSettings(s));
}

void ReadOrbit(ConfigReader& r, TrajectoryConfig* t) {
  OrbitSettings& s = t->orbit;
  r.Read("center_ned_m", &s.center_ned_m);
  r.Read("radius_m", &s.radius_m);
  r.Read("angular_rate_radps", &s.angular_rate_radps);
  r.Read("phase_rad", &s.phase_rad);
  ThrowIf(r, ValidateOrbitSettings(s));
}

void ReadPirouette(ConfigReader& r, TrajectoryConfig* t) {
  PirouetteSettings& s = t->pirouette;
  r.Read("start_ned_m", &s.start_ned_m);
  r.Read("velocity_ned_mps", &s.velocity_ned_mps);
  r.Read("initial_yaw_rad", &s.initial_yaw_rad);
  r.Read("yaw_rate_radps", &s.yaw_rate_radps);
  ThrowIf(r, ValidatePirouetteSettings(s));
}

void ReadWaypoints(ConfigReader& r, TrajectoryConfig* t) {
  WaypointSettings& s = t->waypoints;
  r.Read("waypoints_ned_m", &s.waypoints_ned_m);
  r.Read("segment_times_s", &s.segment_times_s);
  r.Read("cruise_speed_mps", &s.cruise_speed_mps);
  r.Read("acceleration_mps2", &s.acceleration_mps2);
  r.Read("start_time_s", &s.start_time_s);
  r.Read("yaw_rad", &s.yaw_rad);
  ThrowIf(r, ValidateWaypointSettings(s));
}

void ReadFile(ConfigReader& r, const std::filesystem::path& base_dir, TrajectoryConfig* t) {
  std::string file;
  r.Read("path", &file);
  if (file.empty()) throw ConfigError(r.Path("path") + ": the CSV file of the path is required");
  t->path_file = (base_dir / file).lexically_normal().string();
  r.Read("yaw_rad", &t->yaw_rad);
  try {
    t->path = ReadPathCsv(t->path_file);
  } catch (const ConfigError& e) {
    throw ConfigError(r.Path("path") + ": " + e.what());
  }
  t->path.default_yaw_rad = t->yaw_rad;
}

void ReadYaw(ConfigReader r, double duration_s, YawSettings* y) {
  r.ReadEnum("mode", &y->mode,
             {{"trajectory", YawMode::kTrajectory},
              {"fixed", YawMode::kFixed},
              {"along_velocity", YawMode::kAlongVelocity},
              {"towards_point", YawMode::kTowardsPoint},
              {"schedule", YawMode::kSchedule}});
  if (y->mode == YawMode::kFixed) r.Read("yaw_rad", &y->yaw_rad);
  if (y->mode == YawMode::kAlongVelocity || y->mode == YawMode::kTowardsPoint) r.Read("yaw_rad", &y->yaw_rad);
  if (y->mode == YawMode::kAlongVelocity) r.Read("min_speed_mps", &y->min_speed_mps);
  if (y->mode == YawMode::kTowardsPoint) {
    r.Read("point_ned_m", &y->point_ned_m);
    r.Read("min_distance_m", &y->min_distance_m);
  }
  if (y->mode == YawMode::kSchedule) {
    r.Read("times_s", &y->schedule_times_s);
    r.Read("yaws_rad", &y->schedule_yaws_rad);
  }
  y->unwrap_horizon_s = duration_s + 1.0;  // the flight and a margin
  if (const auto error = ValidateYawSettings(*y)) throw ConfigError(r.Path("") + *error);
  r.Finish();
}

}  // namespace

void ReadTrajectory(ConfigReader r, const std::filesystem::path& base_dir, double duration_s, TrajectoryConfig* t) {
  r.ReadEnum<std::string>("type", &t->type,
                          {{"helix", "helix"},
                           {"hover", "hover"},
                           {"line", "line"},
                           {"lemniscate", "lemniscate"},
                           {"orbit", "orbit"},
                           {"pirouette", "pirouette"},
                           {"waypoints", "waypoints"},
                           {"file", "file"}});
  if (t->type == "helix") ReadHelix(r, t);
  if (t->type == "hover" || t->type == "line") ReadPointAndLine(r, t);
  if (t->type == "lemniscate") ReadLemniscate(r, t);
  if (t->type == "orbit") ReadOrbit(r, t);
  if (t->type == "pirouette") ReadPirouette(r, t);
  if (t->type == "waypoints") ReadWaypoints(r, t);
  if (t->type == "file") ReadFile(r, base_dir, t);
  if (r.Has("yaw")) ReadYaw(r.Child("yaw"), duration_s, &t->yaw);
  r.Finish();
}

std::unique_ptr<Trajectory> MakeTrajectory(const TrajectoryConfig& c) {
  std::unique_ptr<Trajectory> base;
  if (c.type == "hover") base = std::make_unique<HoverTrajectory>(c.point_ned_m, c.yaw_rad);
  if (c.type == "line") base = std::make_unique<LineTrajectory>(c.point_ned_m, c.velocity_ned_mps, c.yaw_rad);
  if (c.type == "helix") base = std::make_unique<HelixTrajectory>(c.helix);
  if (c.type == "lemniscate") base = std::make_unique<LemniscateTrajectory>(c.lemniscate);
  if (c.type == "orbit") base = std::make_unique<OrbitTrajectory>(c.orbit);
  if (c.type == "pirouette") base = std::make_unique<PirouetteTrajectory>(c.pirouette);
  if (c.type == "waypoints") base = std::make_unique<WaypointTrajectory>(c.waypoints);
  if (c.type == "file") base = std::make_unique<SampledPathTrajectory>(c.path);
  if (!base) throw std::invalid_argument("unknown trajectory type '" + c.type + "'");
  if (c.yaw.mode == YawMode::kTrajectory) return base;
  return std::make_unique<YawedTrajectory>(std::move(base), c.yaw);
}

}  // namespace helitrack::io
