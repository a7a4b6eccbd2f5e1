// The estimator kinds: each kind's settings reader beside its factory, and the table that names them.
#include "helitrack/io/kinds/estimator_kinds.hpp"

#include <string>

namespace helitrack::io {
namespace {

// ---- perfect: the true state -----------------------------------------------------------------------------------

void ReadPerfect(ConfigReader&, const EstimatorReadContext&, PerfectEstimatorSettings*) {}

// A PerfectEstimator for a caller that sets its truth; a scenario flies perfect without one (MakeEstimatorFactory).
std::unique_ptr<StateEstimator> MakePerfect(const PerfectEstimatorSettings&) {
  return std::make_unique<PerfectEstimator>();
}

// ---- ekf: the error-state extended Kalman filter (docs/sensing.md) ---------------------------------------------

void ReadEkf(ConfigReader& r, const EstimatorReadContext& context, ErrorStateEkfSettings* f) {
  // The world and the filter apart: the filter assumes its sensors' datasheet (the profile's figures), whatever
  // `sensors.*` makes the world; `estimator.*` keys override what it assumes. It is told how they are installed and
  // clocked (IMU rate and lever arm, heading sensor, GNSS latency) from the sensors flown.
  *f = EkfSettingsFromSensors(context.sensors.datasheet, context.sensors.settings, context.gravity_mps2);
  r.ReadFields(ErrorStateEkfScalarFields(), f);
  r.Read("gnss_position_sigma_m", &f->gnss_position_sigma_m);
  r.Read("gnss_velocity_sigma_mps", &f->gnss_velocity_sigma_mps);
  r.Read("gnss_use_reported_accuracy", &f->gnss_use_reported_accuracy);
  r.ReadEnum("gnss_alignment_min_fix", &f->gnss_alignment_min_fix, GnssFixTypeNames());
  r.Read("magnetic_field_ned_t", &f->magnetic_field_ned_t);
  r.Read("fuse_baro", &f->fuse_baro);
  r.Read("compensate_gnss_delay", &f->compensate_gnss_delay);
  r.Read("gate_probability", &f->gate_probability);
  // Absent: no limit. Given, a finite number (the reader refuses .inf and .nan) checked below.
  if (r.Has("dead_reckoning_limit_s")) r.Read("dead_reckoning_limit_s", &f->dead_reckoning_limit_s);
  // Its own settings, then against the sensors and the start (messages name every key as the file spells it).
  if (const auto error = ValidateEkfWithSensors(*f, context.sensors.settings, context.initial_state))
    throw ConfigError(*error);
}

std::unique_ptr<StateEstimator> MakeEkf(const ErrorStateEkfSettings& s) { return std::make_unique<ErrorStateEkf>(s); }

}  // namespace

const EstimatorKindTable& EstimatorKinds() {
  static const EstimatorKindTable table("estimator", "perfect",
                                        {
                                            EstimatorKindTable::MakeRow("perfect", &ReadPerfect, &MakePerfect),
                                            EstimatorKindTable::MakeRow("ekf", &ReadEkf, &MakeEkf),
                                        });
  return table;
}

EstimatorConfig ReadEstimator(ConfigReader r, const EstimatorReadContext& context) {
  const SensorProfile& profile = context.sensors.Profile();
  EstimatorConfig c;
  c.settings = EstimatorKinds().Read(r, context, profile.default_estimator);
  if (!std::holds_alternative<PerfectEstimatorSettings>(c.settings) && profile.default_estimator == "perfect") {
    std::string with_noise;
    for (const SensorProfile& p : SensorProfiles().rows())
      if (p.default_estimator != "perfect") with_noise += (with_noise.empty() ? "" : "|") + p.name;
    throw ConfigError(FieldError(r.Path("type"),
                                 "perfect with sensors.profile " + profile.name +
                                     " (no noise figures to filter; the profiles with them: " + with_noise + ")",
                                 "'" + c.TypeName() + "'"));
  }
  return c;
}

EstimatorFactory MakeEstimatorFactory(const EstimatorConfig& config) {
  if (std::holds_alternative<PerfectEstimatorSettings>(config.settings)) return {};
  return [settings = config.settings] { return EstimatorKinds().Make(settings); };
}

}  // namespace helitrack::io
