// The sensor profiles and the reader of the `sensors:` section.
#include "helitrack/io/kinds/sensor_kinds.hpp"

#include <cmath>
#include <limits>

#include "helitrack/sim/sensor_profiles.hpp"

namespace helitrack::io {
namespace {

SensorSettings PerfectSensors() { return SensorSettings{}; }

void ReadImu(ConfigReader r, ImuSensorSettings* imu) {
  r.ReadFields(ImuScalarFields(), imu);
  r.Read("position_body_m", &imu->position_body_m);
  r.Finish();
}

// A window's start as the file writes it: -1 (or any negative) for none.
void ReadWindowStart(ConfigReader& r, const std::string& key, double* start_s) {
  double start = std::isfinite(*start_s) ? *start_s : -1.0;
  r.Read(key, &start);
  *start_s = start >= 0.0 ? start : std::numeric_limits<double>::infinity();
}

void ReadGnss(ConfigReader r, GnssSensorSettings* g) {
  const auto& fix_types = GnssFixTypeNames();
  r.ReadFields(GnssScalarFields(), g);
  r.Read("position_sigma_m", &g->position_sigma_m);
  r.Read("velocity_sigma_mps", &g->velocity_sigma_mps);
  // White unless a correlation time is given; one that is given must be positive (0 would be white by another name).
  if (r.Has("correlation_time_s")) {
    r.Read("correlation_time_s", &g->correlation_time_s);
    if (!(g->correlation_time_s > 0.0))
      throw ConfigError(FieldError(r.Path("correlation_time_s"), "positive (leave it out for white noise)",
                                   g->correlation_time_s));
  }
  r.Read("time_stamp_error_s", &g->time_stamp_error_s);  // signed: ValidateSensorSettings bounds it
  r.ReadEnum("fix_type", &g->fix_type, fix_types);
  ReadWindowStart(r, "fix_loss_start_s", &g->fix_loss_start_s);
  r.ReadEnum("fix_loss_fix_type", &g->fix_loss_fix_type, fix_types);
  r.Read("fix_loss_position_sigma_m", &g->fix_loss_position_sigma_m);
  ReadWindowStart(r, "outage_start_s", &g->outage_start_s);
  r.Finish();
}

void ReadHeading(ConfigReader r, HeadingSensorSettings* h) {
  // Both heading sensors are one model (sim/sensors.hpp, HeadingSensor) feeding one aiding switch of the filter, so
  // their type is an option, not a kind of its own (docs/extending.md, "Adding a sensor").
  r.ReadEnum("type", &h->type,
             {{"magnetometer", HeadingSensorType::kMagnetometer}, {"gnss_yaw", HeadingSensorType::kGnssYaw}});
  r.ReadFields(HeadingScalarFields(), h);
  r.Read("field_ned_t", &h->field_ned_t);
  r.Read("hard_iron_body_t", &h->hard_iron_body_t);
  r.Finish();
}

void ReadBaro(ConfigReader r, BaroSensorSettings* b) {
  r.ReadFields(BaroScalarFields(), b);
  r.Read("datum_offset_m", &b->datum_offset_m);
  r.Finish();
}

}  // namespace

const std::vector<std::pair<std::string, GnssFixType>>& GnssFixTypeNames() {
  static const std::vector<std::pair<std::string, GnssFixType>> names = {
      {ToString(GnssFixType::kThreeD), GnssFixType::kThreeD},
      {ToString(GnssFixType::kRtkFloat), GnssFixType::kRtkFloat},
      {ToString(GnssFixType::kRtkFixed), GnssFixType::kRtkFixed}};
  return names;
}

const NameTable<SensorProfile>& SensorProfiles() {
  static const NameTable<SensorProfile> table("sensors profile", "profile", "perfect",
                                              {
                                                  {"perfect", &PerfectSensors, "perfect"},
                                                  {"rtk", &RtkSensorProfile, "ekf"},
                                                  {"standard", &StandardSensorProfile, "ekf"},
                                              });
  return table;
}

const SensorProfile& SensorsConfig::Profile() const {
  const SensorProfile* row = SensorProfiles().Find(profile);
  if (row == nullptr) throw std::logic_error("sensors: profile '" + profile + "' is no row");
  return *row;
}

SensorsConfig ReadSensors(ConfigReader r, double plant_step_s) {
  SensorsConfig c;
  const SensorProfile& profile = SensorProfiles().Read(r);
  c.profile = profile.name;
  SensorSettings& s = c.settings;
  s = profile.numbers();
  c.datasheet = s;
  int seed = static_cast<int>(s.seed);
  r.Read("seed", &seed);
  if (seed < 0) throw ConfigError(FieldError(r.Path("seed"), "non-negative", seed));
  s.seed = static_cast<std::uint64_t>(seed);
  ReadImu(r.Child("imu"), &s.imu);
  ReadGnss(r.Child("gnss"), &s.gnss);
  ReadHeading(r.Child("heading"), &s.heading);
  ReadBaro(r.Child("baro"), &s.baro);
  r.Finish();
  if (plant_step_s > 0.0)
    if (const auto error = ValidateSensorSettings(s, plant_step_s)) throw ConfigError(*error);
  return c;
}

}  // namespace helitrack::io
